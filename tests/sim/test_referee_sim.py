"""`python -m sim --world` against a test-owned Zenoh session and a fake fc: referee reports over the wire.

The test's session LISTENS on a free port and the sim connects to it (as it connects to the gcs). The
vehicle rests on the ground at the origin (motors off), so its true position is known exactly. Waiting is
always on a socket read (the fake fc) or on the report queue with a wall-clock bound, never a sleep; every
obstacle set is re-published while waiting, so the moment the Zenoh link comes up does not matter.
"""

from __future__ import annotations

import itertools
import math
import queue
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator

import pytest
import zenoh
from test_sim_process import IO_TIMEOUT_S, ROOT, FakeFc, sim_process

from fc.contracts.referee_codec import Report, decode_report, referee_key
from fc.contracts.types import Obstacle, WorldSnapshot
from fc.contracts.world_codec import obstacles_key
from fc.links.world_link import zenoh_config
from gcs.links.world_publisher import WorldPublisher
from sim.app.harness import free_port

ARMED = 128 | 1
RADIUS_M = 0.5
PHASE_WALL_S = 30.0  # bound on each phase (a hung sim fails the test, never hangs it)
FAR = (Obstacle("o1", (3.0, 4.0, 0.0), radius_m=1.0),)  # 5 m from the vehicle: clearance 5 - 1 - 0.5
ON_TOP = (*FAR, Obstacle("o2", (0.0, 0.0, -0.1), radius_m=0.2))  # 0.1 m from it: clearance 0.1 - 0.2 - 0.5


class Referee:
    """The test's side: a listening session, the world publisher, the decoded reports in arrival order."""

    def __init__(self, session: zenoh.Session) -> None:
        self.reports: queue.Queue[Report | None] = queue.Queue()
        self.seen: list[Report] = []
        self.sub = session.declare_subscriber(
            referee_key(1), lambda s: self.reports.put(decode_report(s.payload.to_bytes())))
        self.world = WorldPublisher(session, 1)
        self.garbage = session.declare_publisher(obstacles_key(1))
        self.t_s = 0.0

    def publish(self, obstacles: tuple[Obstacle, ...]) -> None:
        self.t_s += 0.02
        self.world.publish(WorldSnapshot(self.t_s, None, obstacles))

    def take(self) -> list[Report]:
        """The reports that have arrived (without waiting)."""
        out = []
        while True:
            try:
                r = self.reports.get_nowait()
            except queue.Empty:
                break
            assert r is not None, "a report the strict decoder rejected"
            out.append(r)
        self.seen.extend(out)
        return out

    def wait_seq(self, seq: int, timeout_s: float = IO_TIMEOUT_S) -> None:
        """Block until report `seq` arrived."""
        deadline = time.monotonic() + timeout_s
        while not any(r.seq == seq for r in self.seen):
            r = self.reports.get(timeout=max(0.0, deadline - time.monotonic()))
            assert r is not None
            self.seen.append(r)

    def close(self) -> None:
        self.world.close()
        self.garbage.undeclare()
        self.sub.undeclare()


def _off_armed(_t: int) -> tuple[float, float, float, float]:
    return (0.0, 0.0, 0.0, 0.0)  # armed with every motor at 0: saturated, the vehicle stays on the ground


def fly_until(fc: FakeFc, ref: Referee, publish: Callable[[], None], cond: Callable[[Report], bool]) -> Report:
    """Publish, fly 10 periods, repeat until a report satisfies `cond` (bounded by PHASE_WALL_S)."""
    deadline = time.monotonic() + PHASE_WALL_S
    while time.monotonic() < deadline:
        publish()
        fc.fly(10, _off_armed)  # the fake fc answers armed (mode 128 | 1)
        for r in ref.take():
            if cond(r):
                return r
    raise AssertionError(f"no report satisfying the condition; last {ref.seen[-3:]}")


@pytest.fixture
def referee() -> Iterator[tuple[Referee, int]]:
    port = free_port()
    session = zenoh.open(zenoh_config("peer", listen=[f"tcp/127.0.0.1:{port}"]))
    ref = Referee(session)
    try:
        yield ref, port
    finally:
        ref.close()
        session.close()


def test_reports_are_contiguous_exact_and_flag_contact_once(referee):
    ref, port = referee
    with sim_process("--lockstep", "--no-noise", "--world", "--zenoh-connect", f"tcp/127.0.0.1:{port}",
                     "--spawn", "0", "0", "0", "--radius-m", str(RADIUS_M)) as sim:
        fc = FakeFc(sim.port)
        try:
            # a malformed obstacle payload is dropped and counted (also: the Zenoh link is up)
            r = fly_until(fc, ref, lambda: ref.garbage.put(b"{not json"), lambda r: r.drops >= 1)
            assert r.min_clearance_m is None and r.nearest_id is None and not r.contact
            # an obstacle 5 m away: clearance exact, no contact
            far = fly_until(fc, ref, lambda: ref.publish(FAR), lambda r: r.min_clearance_m is not None)
            far = fly_until(fc, ref, lambda: ref.publish(FAR), lambda r: r.seq > far.seq)  # a whole interval
            assert far.min_clearance_m == pytest.approx(5.0 - 1.0 - RADIUS_M, abs=1e-3)
            assert far.nearest_id == "o1" and not far.contact and not far.collided
            assert far.p_ned_m == (0.0, 0.0, 0.0) and far.max_tilt_deg == 0.0
            assert far.periods == 10 and far.saturated_periods == 10  # armed, every motor at 0
            # an obstacle on the vehicle: contact, collided, one CRASH line for the whole contact
            hit = fly_until(fc, ref, lambda: ref.publish(ON_TOP), lambda r: r.contact)
            assert hit.collided and hit.nearest_id == "o2"
            assert hit.min_clearance_m == pytest.approx(0.1 - 0.2 - RADIUS_M, abs=1e-3)
            for _ in range(5):  # still in contact for 5 more reports: no new onset
                hit = fly_until(fc, ref, lambda: ref.publish(ON_TOP), lambda r, s=hit.seq: r.seq > s)
                assert hit.contact
            # the obstacle moves away again: no contact, but collided stays
            after = fly_until(fc, ref, lambda: ref.publish(FAR), lambda r: r.nearest_id == "o1" and not r.contact)
            after = fly_until(fc, ref, lambda: ref.publish(FAR), lambda r: r.seq > after.seq)
            assert after.collided and not after.contact
            fc.fly(3, _off_armed)  # stop in the middle of an interval: the final report has 3 periods
            fc.read_period()
            sim.proc.send_signal(signal.SIGTERM)
            assert sim.proc.wait(timeout=IO_TIMEOUT_S) == 0
        finally:
            fc.close()
        sim.rest()
        log = "".join(sim.log)
    final_line = next(line for line in log.splitlines() if "referee: final report" in line)
    final_seq = int(final_line.split("final report ", 1)[1].split(" ", 1)[0])
    ref.wait_seq(final_seq)
    _check_stream(ref.seen, final_seq)
    final = ref.seen[-1]
    assert final.periods == 3 and final.collided and not final.contact and final.drops == after.drops >= 1
    assert final.t1_s - final.t0_s == pytest.approx(0.006, abs=1e-9)
    crashes = [line for line in log.splitlines() if "CRASH" in line]
    assert len(crashes) == 1, crashes
    assert "WARNING" in crashes[0]
    assert "CRASH: contact with obstacle o2 at t = " in crashes[0] and "(clearance -0.600 m)" in crashes[0]
    t_crash = float(crashes[0].split(" at t = ", 1)[1].split(" s", 1)[0])
    first_contact = next(r for r in ref.seen if r.contact)
    assert first_contact.t0_s <= t_crash <= first_contact.t1_s
    drop_warnings = [line for line in log.splitlines() if "obstacle payload dropped (not_json)" in line]
    assert len(drop_warnings) == 1, drop_warnings  # further drops of the class at debug level only


def _check_stream(seen: list[Report], final_seq: int) -> None:
    """Consecutive seq from the first report received to the final one, contiguous 20 ms intervals."""
    reports = sorted(seen, key=lambda r: r.seq)
    seqs = [r.seq for r in reports]
    assert seqs == list(range(seqs[0], final_seq + 1))
    for a, b in itertools.pairwise(reports):
        assert b.t0_s == a.t1_s
        assert b.collided >= a.collided  # sticky
    for r in reports[:-1]:
        assert r.periods == 10
        assert math.isclose(r.t1_s - r.t0_s, 0.02, abs_tol=1e-9)
        assert round(r.t1_s * 1e6) % 20_000 == 0


def test_without_world_no_zenoh_session_is_opened():
    with sim_process("--lockstep", "--no-noise", "--duration-s", "0.02") as sim:
        fc = FakeFc(sim.port)
        try:
            fc.fly(10, _off_armed)
        finally:
            fc.close()
        assert sim.proc.wait(timeout=IO_TIMEOUT_S) == 0
        sim.rest()
        log = "".join(sim.log)
    assert "referee" not in log


def test_mission_sets_spawn_and_radius_and_excludes_spawn(tmp_path):
    mission = str(ROOT / "missions" / "paper-m4.yaml")  # ENU spawn (-10, -20, 0), radius 0.4 m
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nbogus: 1\n")
    for args in (["--mission", mission, "--spawn", "0", "0", "0"], ["--mission", str(bad)]):
        res = subprocess.run([sys.executable, "-m", "sim", *args], cwd=ROOT, capture_output=True, text=True,
                             timeout=30)
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1 and "error" in lines[0], res.stderr
    assert "bad.yaml: bogus: unknown key" in lines[0]
    nobody = f"tcp/127.0.0.1:{free_port()}"  # no gcs: the sim runs and keeps trying to connect
    with sim_process("--lockstep", "--no-noise", "--mission", mission, "--world", "--zenoh-connect", nobody) as sim:
        line = next(s for s in sim.log if "listening on" in s)
        sim.proc.send_signal(signal.SIGTERM)
        assert sim.proc.wait(timeout=IO_TIMEOUT_S) == 0
        sim.rest()
        log = "".join(sim.log)
    assert "spawn NED (-20.0, -10.0, 0.0) m" in line
    assert "(radius 0.400 m)" in log and "referee: final report 0 " in log
