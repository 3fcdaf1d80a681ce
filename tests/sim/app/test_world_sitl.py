"""fc --world over real Zenoh with real processes: follow, bad payloads counted on MAVLink, Hold on stream loss.

Topology as deployed: the publisher (this test's session, or a publisher process) LISTENS on a free port and
the fc connects to it with --zenoh-connect. Publishing is paced on received telemetry (one sample per
LOCAL_POSITION_NED), never on sleeps; every read is bounded in wall time. Latencies are measured in fc
time (time_boot_ms): the last sample was published after telemetry stamped X was received, so the fc got
it at X or later; Hold happened before the first telemetry that follows the "Target lost" STATUSTEXT
(stamped H, sent in the same tick or later), so the Hold latency is at most H - X (an upper bound).
"""

from __future__ import annotations

import json
import math
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import zenoh

from fc.contracts.types import Obstacle, WorldSnapshot
from fc.contracts.world_codec import (
    DROP_NAMES,
    NAMED_VALUE_NAMES,
    OK_GCS_ALIVE,
    OK_TARGET,
    TOTAL_NAME,
    Drop,
    encode_obstacles,
    encode_target,
    obstacles_key,
    target_key,
)
from fc.links.world_link import zenoh_config
from gcs.links.world_publisher import WorldPublisher
from sim.app.harness import ROOT, Gcs, free_port, running_stack

ARM, TAKEOFF, SET_MODE, SET_MESSAGE_INTERVAL = 400, 22, 176, 511
FOLLOW, HOLD = (4 << 16) | (8 << 24), (4 << 16) | (3 << 24)
LOCAL_POSITION_NED_ID = 32
TARGET = (5.0, 3.0, -4.0)
PERIOD_S = 0.002  # the fc's control period (500 Hz)
# Measurement slack of the upper bound H - X in lockstep (~8x): delivery of the last sample (a few steps)
# plus the tick granularity of the telemetry (2 ms of wall time, ~16 ms of fc time), with margin for a
# loaded machine. The exact figure on the control grid is 1.002 s (tests/fc/contracts/test_world_codec.py).
MEASURE_SLACK_S = 0.15

PUBLISHER = """
import sys
import zenoh
from fc.contracts.types import Obstacle, WorldSnapshot
from fc.links.world_link import zenoh_config
from gcs.links.world_publisher import WorldPublisher
session = zenoh.open(zenoh_config("peer", listen=[sys.argv[1]]))
pub = WorldPublisher(session, vehicle=1)
print("ready", flush=True)
for line in sys.stdin:
    t, x, y, z, ack = line.split()
    seq = pub.publish(WorldSnapshot(float(t), Obstacle("target", (float(x), float(y), float(z)))))
    if ack == "1":
        print(seq, flush=True)
"""


class PublisherProcess:
    """A gcs-like publisher process listening on `endpoint`; one target sample per stdin line."""

    def __init__(self, endpoint: str):
        self.proc = subprocess.Popen([sys.executable, "-c", PUBLISHER, endpoint], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, env={**os.environ, "PYTHONPATH": str(ROOT)})
        self._buf = b""
        self.t_s = 0.0
        assert self.readline(20.0) == "ready"

    def readline(self, timeout_s: float) -> str:
        """One line of its stdout within `timeout_s` of wall time (select on the pipe, our own buffer)."""
        deadline = time.monotonic() + timeout_s
        fd = self.proc.stdout.fileno()
        while b"\n" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise TimeoutError(f"publisher said nothing within {timeout_s} s")
            chunk = os.read(fd, 4096)
            if not chunk:
                raise EOFError("publisher exited")
            self._buf += chunk
        line, _, self._buf = self._buf.partition(b"\n")
        return line.decode()

    def publish(self, target: tuple[float, float, float] = TARGET, ack: bool = False) -> None:
        self.t_s += 0.02
        self.proc.stdin.write(f"{self.t_s:.3f} {target[0]} {target[1]} {target[2]} {int(ack)}\n".encode())
        self.proc.stdin.flush()
        if ack:
            self.readline(5.0)  # published (put returned) before we go on

    def kill(self) -> None:
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=10)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)
        for f in (self.proc.stdin, self.proc.stdout):
            try:
                f.close()
            except OSError:
                pass


class Watch:
    """Reads the ground-station link, keeping the latest world NAMED_VALUE_INTs and what was seen."""

    def __init__(self, gcs: Gcs):
        self.gcs = gcs
        self.values: dict[str, int] = {}
        self.modes: list[int] = []
        self.texts: list[str] = []
        self.positions: list[Any] = []

    def next(self, timeout_s: float = 10.0) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = self.gcs.recv(min(1.0, max(0.01, deadline - time.monotonic())))
            if m is None or m.get_type() == "BAD_DATA":
                continue
            t = m.get_type()
            if t == "NAMED_VALUE_INT":
                self.values[m.name] = m.value
            elif t == "HEARTBEAT" and m.get_srcComponent() == 1:
                self.modes.append(m.custom_mode)
            elif t == "STATUSTEXT":
                self.texts.append(m.text)
            elif t == "LOCAL_POSITION_NED":
                self.positions.append(m)
            return m
        raise TimeoutError(f"nothing on the ground-station link within {timeout_s} s")

    def until(self, cond: Callable[[Any], bool], timeout_s: float = 30.0, each: Callable[[Any], None] | None = None,
              what: str = "condition") -> Any:
        """Read until cond(message); `each(message)` runs for every message first (e.g. publish on telemetry)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = self.next(max(0.01, deadline - time.monotonic()))
            if each is not None:
                each(m)
            if cond(m):
                return m
        raise AssertionError(f"{what} not reached within {timeout_s} s")

    def fresh_position(self) -> Any:
        """The next LOCAL_POSITION_NED after dropping the backlog: its time is close to the fc's now."""
        self.gcs.drain()
        return self.until(lambda m: m.get_type() == "LOCAL_POSITION_NED", 10.0, what="telemetry")


def on_telemetry(publish: Callable[[], None]) -> Callable[[Any], None]:
    return lambda m: publish() if m.get_type() == "LOCAL_POSITION_NED" else None


def is_text(part: str) -> Callable[[Any], bool]:
    return lambda m: m.get_type() == "STATUSTEXT" and part in m.text


def take_off_and_follow(gcs: Gcs, w: Watch, publish: Callable[[], None]) -> None:
    """Arm, take off, stream the target, Follow-target, until within 0.3 m of it."""
    gcs.wait_armable()
    assert gcs.command(SET_MESSAGE_INTERVAL, LOCAL_POSITION_NED_ID, 4000).result == 0  # 250 Hz: a fine clock
    assert gcs.command(ARM, 1).result == 0
    assert gcs.command(TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan).result == 0
    gcs.wait("LOCAL_POSITION_NED", lambda m: m.z < -2.3, 60.0)
    w.until(lambda m: m.get_type() == "LOCAL_POSITION_NED", each=on_telemetry(publish))
    assert gcs.command(SET_MODE, 1, 4, 8).result == 0  # AUTO.FOLLOW_TARGET
    w.until(lambda m: m.get_type() == "LOCAL_POSITION_NED" and math.dist((m.x, m.y, m.z), TARGET) < 0.3, 120.0,
            each=on_telemetry(publish), what="follow within 0.3 m")


def hold_latency(w: Watch, x_ms: int) -> float:
    """Read to the "Target lost" STATUSTEXT and the telemetry after it; H - X [s] of fc time."""
    w.until(is_text("Target lost: holding"), 30.0, what="Target lost")
    h = w.until(lambda m: m.get_type() == "LOCAL_POSITION_NED", 10.0, what="telemetry")
    return (h.time_boot_ms - x_ms) / 1000.0


def resume(w: Watch, publish: Callable[[], None]) -> None:
    """Stream until the fc says it follows again and a heartbeat (1 Hz wall) shows Follow-target."""
    w.until(is_text("Target back: following"), 60.0, each=on_telemetry(publish), what="Target back")
    w.until(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and m.custom_mode == FOLLOW,
            10.0, each=on_telemetry(publish), what="Follow-target heartbeat")


def fc_args(endpoint: str) -> tuple[str, ...]:
    return ("--world", "--zenoh-connect", endpoint)


class TargetStream:
    """Calling it publishes the fixed target one 20 ms step of mission time later than the previous call."""

    def __init__(self, pub: WorldPublisher) -> None:
        self.pub = pub
        self.t_s = 0.0

    def __call__(self) -> None:
        self.t_s += 0.02
        self.pub.publish(WorldSnapshot(self.t_s, Obstacle("target", TARGET)))


def test_stream_stops_with_the_token_kept_hold_after_1_s_of_fc_time_then_resume(tmp_path):
    ep = f"tcp/127.0.0.1:{free_port()}"
    with zenoh.open(zenoh_config("peer", listen=[ep])) as session, WorldPublisher(session, vehicle=1) as pub, \
            running_stack(tmp_path, fc_args=fc_args(ep)) as (_stack, gcs):
        w = Watch(gcs)
        publish = TargetStream(pub)

        take_off_and_follow(gcs, w, publish)
        x = w.fresh_position()
        publish()  # the last sample; the session and its liveliness token stay
        latency = hold_latency(w, x.time_boot_ms)
        print(f"\nstream stopped, token kept: Hold within {latency:.3f} s of fc time (upper bound)")
        assert 1.0 <= latency <= 1.0 + PERIOD_S + MEASURE_SLACK_S
        assert w.values.get("WORLD_OK", OK_GCS_ALIVE) & OK_GCS_ALIVE  # the token never went away
        w.until(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and m.custom_mode == HOLD,
                10.0, what="Hold heartbeat")
        resume(w, publish)


def test_publisher_killed_holds_at_once_and_a_new_one_resumes(tmp_path):
    ep = f"tcp/127.0.0.1:{free_port()}"
    pub = PublisherProcess(ep)
    try:
        with running_stack(tmp_path, fc_args=fc_args(ep)) as (_stack, gcs):
            w = Watch(gcs)
            take_off_and_follow(gcs, w, pub.publish)
            x = w.fresh_position()
            pub.publish(ack=True)  # the last sample is out
            pub.kill()  # SIGKILL: the liveliness token goes with the process
            latency = hold_latency(w, x.time_boot_ms)
            print(f"\npublisher SIGKILLed: Hold within {latency:.3f} s of fc time (upper bound)")
            assert latency < 1.0
            w.until(lambda m: m.get_type() == "NAMED_VALUE_INT" and m.name == "WORLD_OK"
                    and not m.value & (OK_GCS_ALIVE | OK_TARGET), 10.0, what="WORLD_OK without gcs and target")
            pub.close()
            pub = PublisherProcess(ep)  # a new gcs on the same endpoint: the fc reconnects by itself
            resume(w, pub.publish)
    finally:
        pub.close()


def bad_payloads(seq: int, t_s: float) -> list[tuple[str, bytes, Drop]]:
    """Two payloads of every drop class, one per key; `seq` / `t_s`: the publisher's next seq, last t."""
    tk, ok = target_key(1), obstacles_key(1)
    tgt = Obstacle("target", TARGET)
    nan_target = (b'{"seq":%d,"t":%.3f,"id":"target","p_ned_m":[NaN,0,0],"v_ned_m_s":[0,0,0]}' % (seq, t_s))
    inf_obstacle = (b'{"seq":%d,"t":%.3f,"obstacles":[{"id":"o","p_ned_m":[1e400,0,0],"v_ned_m_s":[0,0,0],'
                    b'"radius_m":1}]}' % (seq, t_s))
    return [
        (tk, b" " * 70_000, Drop.OVERSIZE),  # over 64 KiB, under the 128 KiB transport cap
        (ok, b"[" * 66_000, Drop.OVERSIZE),
        (tk, b"{not json", Drop.NOT_JSON),
        (ok, b"\xff\xfe{}", Drop.NOT_JSON),
        (tk, nan_target, Drop.NON_FINITE),
        (ok, inf_obstacle, Drop.NON_FINITE),
        (tk, b'{"seq":%d,"t":%.3f,"id":"target","p_ned_m":[0,0],"v_ned_m_s":[0,0,0]}' % (seq, t_s), Drop.WRONG_TYPE),
        (ok, b'{"seq":%d,"t":%.3f,"obstacles":[{"id":"x"}]}' % (seq, t_s), Drop.WRONG_TYPE),
        (tk, encode_target(seq, t_s - 5.0, tgt), Drop.STALE),  # new seq, the mission clock 5 s back
        (ok, encode_obstacles(seq, t_s - 5.0, ()), Drop.STALE),
        (tk, encode_target(0, t_s, tgt), Drop.NON_INCREASING_SEQ),
        (ok, encode_obstacles(0, t_s, ()), Drop.NON_INCREASING_SEQ),
    ]


def test_bad_payloads_while_following_are_counted_on_mavlink_and_change_nothing(tmp_path):
    ep = f"tcp/127.0.0.1:{free_port()}"
    stats = tmp_path / "stats.json"
    with zenoh.open(zenoh_config("peer", listen=[ep])) as session, WorldPublisher(session, vehicle=1) as pub, \
            running_stack(tmp_path, fc_args=(*fc_args(ep), "--stats-out", str(stats))) as (_stack, gcs):
        w = Watch(gcs)
        publish = TargetStream(pub)

        take_off_and_follow(gcs, w, publish)
        # the values as they are now: every name comes at least once a second of fc time
        w.until(lambda m: set(NAMED_VALUE_NAMES) <= set(w.values), 30.0, each=on_telemetry(publish),
                what="all world values")
        before = dict(w.values)
        n_modes, n_texts, n_pos = len(w.modes), len(w.texts), len(w.positions)
        injected = dict.fromkeys(DROP_NAMES.values(), 0)
        for i in range(12):
            key, payload, drop = bad_payloads(pub.seq, publish.t_s)[i]  # built on the stream as it is now
            name = DROP_NAMES[drop]
            # BLOCK: under load a large put with the default DROP may be lost before it leaves this process
            session.put(key, payload, congestion_control=zenoh.CongestionControl.BLOCK)
            injected[name] += 1
            # no good sample until the fc has counted this one (a newer sample would replace it in the ring)
            w.until(lambda m, n=name: w.values[n] >= before[n] + injected[n], 10.0, what=f"{name} counted")
            for _ in range(3):  # good ones in between: the vehicle keeps following
                w.until(lambda m: m.get_type() == "LOCAL_POSITION_NED", each=on_telemetry(publish))
        # the next full set (1 Hz of fc time) has every counter up by exactly what was injected
        w.values.clear()
        w.until(lambda m: set(NAMED_VALUE_NAMES) <= set(w.values), 30.0, each=on_telemetry(publish),
                what="all world values")
        for name, n in injected.items():  # 2 of each class injected here; the classes not injected here stay
            assert w.values[name] - before[name] == n, name
        assert sorted(n for n in injected.values() if n) == [2] * 6
        assert w.values[TOTAL_NAME] - before[TOTAL_NAME] == sum(injected.values()) == 12
        assert w.values["WORLD_OK"] & OK_GCS_ALIVE and w.values["WORLD_OK"] & OK_TARGET
        w.until(lambda m: any(t.startswith("World: ") for t in w.texts[n_texts:]), 30.0,
                each=on_telemetry(publish), what="World: STATUSTEXT")
        # and it never stopped following, close to the target (heartbeats come at 1 Hz of wall time)
        w.until(lambda m: len(w.modes) > n_modes, 10.0, each=on_telemetry(publish), what="a heartbeat")
        assert set(w.modes[n_modes:]) == {FOLLOW}
        assert not any("Target lost" in t for t in w.texts[n_texts:])
        worst = max(math.dist((m.x, m.y, m.z), TARGET) for m in w.positions[n_pos:])
        print(f"\n12 bad payloads while following: worst distance to the target {worst:.3f} m")
        assert worst < 0.5
    out = json.loads(stats.read_text())
    world = out["world"]  # the fc's --stats-out at exit has the counters too
    est = out["estimator"]  # and the EKF's (it flew on it: the default)
    assert est["cycles"] > 1000 and est["restarts"] == 0
    assert est["fused"]["gps"] > 100 and est["fused"]["baro"] > 100 and est["fused"]["mag"] > 100
    assert sum(est["bad_samples"].values()) == sum(est["stuck_samples"].values()) == 0
    for drop in Drop:
        n = injected[DROP_NAMES[drop]]
        assert world[drop.value] >= n if drop is Drop.STALE else world[drop.value] == n, drop
    assert world["target_accepted"] > 100 and world["gcs_alive"] == 1
