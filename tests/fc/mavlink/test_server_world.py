"""World-stream counters on the ground-station links: NAMED_VALUE_INT on change and each fc second, STATUSTEXT."""

import pytest

from fc.config.tree import load_config
from fc.contracts.types import VehicleState
from fc.contracts.world_codec import NAMED_VALUE_NAMES, Drop, drop_summary
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.links.udp import MavUdpLink
from fc.mavlink.server import GcsServer
from sim.app.harness import Gcs, free_port

SENTINEL = b"-- sentinel --"
ZERO = {d.value: 0 for d in Drop} | {"gcs_alive": 0, "target_held": 0, "obstacles_held": 0, "target_accepted": 0}


class WorldBench:
    """A GcsServer with two links (gcs, api) whose world counters the test sets; a client on each link."""

    def __init__(self):
        self.counters = dict(ZERO)
        self.fc = FlightController(load_config())
        ports = [free_port(2) for _ in range(2)]
        self.links = [MavUdpLink(name, ("127.0.0.1", free_port(2)), ("127.0.0.1", port), 1)
                      for name, port in zip(("gcs", "api"), ports)]
        self.server = GcsServer(self.fc, self.links, HomeOrigin(), 1, world_counters=lambda: self.counters)
        self.clients = [Gcs(port) for port in ports]
        self.server._hb_due = float("inf")  # no heartbeats either
        for ls in self.server.links:  # telemetry off: only what this test is about
            for s in ls.streams.values():
                s.interval_s = 0.0

    def state(self, t_s):
        return VehicleState(t_s, (0.0, 0.0, -5.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    def world_tick(self, t_s, wall_s):
        """One tick of the world part at fc time t_s and wall time wall_s; what each client got from it."""
        self.server.view.state = self.state(t_s)
        self.server.report_world(t_s, wall_s)
        return self.received()

    def received(self):
        """Per client, the NAMED_VALUE_INT {name: (time_boot_ms, value)} and STATUSTEXT sent so far."""
        out = []
        for link, gcs in zip(self.links, self.clients):
            link.send(link.mav.statustext_encode(6, SENTINEL))  # everything sent before it has arrived
            values, texts = {}, []
            while True:
                m = gcs.wait(("NAMED_VALUE_INT", "STATUSTEXT"), timeout_s=5.0)
                if m.get_type() == "STATUSTEXT" and m.text == SENTINEL.decode():
                    break
                if m.get_type() == "NAMED_VALUE_INT":
                    values[m.name] = (m.time_boot_ms, m.value)
                else:
                    texts.append(m)
            out.append((values, texts))
        return out

    def close(self):
        for g in self.clients:
            g.close()
        for link in self.links:
            link.close()


@pytest.fixture
def bench():
    b = WorldBench()
    yield b
    b.close()


def test_every_counter_at_start_then_only_the_changed_ones_then_all_each_fc_second(bench):
    for values, texts in bench.world_tick(10.0, 100.0):  # both links
        assert set(values) == set(NAMED_VALUE_NAMES) and all(v == (10000, 0) for v in values.values())
        assert texts == []
    bench.counters.update(not_json=2, gcs_alive=1, target_held=1, target_accepted=50)
    for values, _texts in bench.world_tick(10.2, 100.1):
        assert values == {"WD_NOTJSON": (10200, 2), "WD_TOTAL": (10200, 2), "WORLD_OK": (10200, 3)}
    bench.counters.update(target_accepted=60)  # not a ground-station value: nothing sent
    for values, _texts in bench.world_tick(10.4, 100.2):
        assert values == {}
    for values, _texts in bench.world_tick(11.0, 100.3):  # 1 s of fc time: all again, for a late gcs
        assert set(values) == set(NAMED_VALUE_NAMES) and values["WD_NOTJSON"] == (11000, 2)
    for values, _texts in bench.world_tick(11.5, 100.4):
        assert values == {}


def test_drop_statustext_at_most_once_per_wall_second_and_the_late_change_is_told(bench):
    bench.world_tick(0.0, 50.0)
    bench.counters.update(not_json=2, stale=1)
    for _values, texts in bench.world_tick(0.1, 50.1):
        assert [(t.severity, t.text) for t in texts] == [(5, "World: 3 dropped (not_json 2, stale 1)")]
    bench.counters.update(stale=2)
    for values, texts in bench.world_tick(0.2, 50.5):  # inside the second: the values go, the text waits
        assert values["WD_STALE"][1] == 2 and texts == []
    for _values, texts in bench.world_tick(0.25, 51.0):
        assert texts == []
    for values, texts in bench.world_tick(0.3, 51.15):
        assert values == {} and [t.text for t in texts] == ["World: 4 dropped (not_json 2, stale 2)"]
    for _values, texts in bench.world_tick(5.0, 60.0):  # no change: no text
        assert texts == []


def test_a_long_drop_text_goes_in_mavlink2_chunks(bench):
    bench.world_tick(0.0, 0.0)
    bench.counters.update(oversize=1, not_json=2, non_finite=3, wrong_type=4, stale=5, non_increasing_seq=6)
    want = drop_summary(bench.counters)
    assert len(want) > 50
    for _values, texts in bench.world_tick(0.1, 10.0):
        assert len({t.id for t in texts}) == 1 and texts[0].id > 0
        assert [t.chunk_seq for t in texts] == list(range(len(texts)))
        assert "".join(t.text for t in texts) == want
        assert texts[0].text.startswith("World: 21 dropped (")


def test_tick_sends_the_world_values_on_the_fc_clock_and_without_a_world_nothing(bench):
    bench.server.tick(bench.state(3.0))
    for values, _texts in bench.received():
        assert set(values) == set(NAMED_VALUE_NAMES) and values["WD_TOTAL"] == (3000, 0)
    bench.counters.update(oversize=2**40)  # clipped to int32, never an exception in the loop
    bench.server.tick(bench.state(3.1))
    for values, _texts in bench.received():
        assert values["WD_OVRSIZE"] == (3100, 2**31 - 1)
    plain = GcsServer(FlightController(load_config()), bench.links, HomeOrigin(), 1)  # no --world
    plain._hb_due = float("inf")
    for ls in plain.links:
        for s in ls.streams.values():
            s.interval_s = 0.0
    plain.tick(bench.state(4.0))
    for values, texts in bench.received():
        assert values == {} and texts == []
