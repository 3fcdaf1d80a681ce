"""The simulator process (`python -m sim`) against a fake fc over real TCP sockets on 127.0.0.1.

The sim listens on an ephemeral port (`--port 0`, read back from its "listening on" log line). The fake fc
uses the fast codec; tests block on socket reads with timeouts, never sleep to synchronise, and every
child process is killed in a `finally`.
"""

from __future__ import annotations

import itertools
import math
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from fc.contracts.hil_codec import (
    MSG_ID_HIL_GPS,
    MSG_ID_HIL_SENSOR,
    MSG_ID_HIL_STATE_QUATERNION,
    Frame,
    HilStreamParser,
    encode_hil_actuator_controls,
)
from sim.app.harness import LineReader
from sim.links.sim_link import MOTORS_OFF, SimServer, motors_from_controls

ROOT = Path(__file__).resolve().parents[2]
HOVER = 1.0 / math.sqrt(2.0)
ARMED = 128 | 1
HOME_ALT_MM = 488_000
IO_TIMEOUT_S = 10.0  # generous bound for any single blocking read (a hung sim fails the test, never hangs it)

# SensorIndex into HIL_SENSOR fields (pymavlink fieldnames order)
S_TIME, S_ZACC = 0, 3
# HIL_STATE_QUATERNION fields
Q_TIME, Q_ALT, Q_VZ = 0, 7, 10


class SimProcess:
    """A running `python -m sim` child and its stderr lines."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.proc = proc
        assert proc.stderr is not None
        self.reader = LineReader(proc.stderr)
        self.port = 0

    @property
    def log(self) -> list[str]:
        return self.reader.seen

    def wait_line(self, needle: str, timeout_s: float = IO_TIMEOUT_S) -> str:
        return self.reader.wait_line(needle, timeout_s)

    def rest(self, timeout_s: float = IO_TIMEOUT_S) -> list[str]:
        """All further stderr lines until the process closed stderr."""
        return self.reader.rest(timeout_s)


@contextmanager
def sim_process(*args: str) -> Iterator[SimProcess]:
    cmd = [sys.executable, "-m", "sim", "--port", "0", "--log-level", "info", *args]
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    sim = SimProcess(proc)
    try:
        line = sim.wait_line("listening on")
        sim.port = int(line.split("listening on ", 1)[1].split(" ", 1)[0].rsplit(":", 1)[1])
        yield sim
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=IO_TIMEOUT_S)


class FakeFc:
    """A minimal fc on the simulator link: reads periods, answers with HIL_ACTUATOR_CONTROLS."""

    def __init__(self, port: int) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=IO_TIMEOUT_S)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.parser = HilStreamParser()
        self.pending: list[Frame] = []
        self.seq = 0

    def close(self) -> None:
        self.sock.close()

    def _frames(self) -> Iterator[Frame]:
        while True:
            while self.pending:
                yield self.pending.pop(0)
            data = self.sock.recv(65536)
            if not data:
                raise EOFError("sim closed the connection")
            self.pending.extend(self.parser.feed(data))

    def read_period(self) -> list[Frame]:
        """Frames up to and including the next HIL_SENSOR."""
        out = []
        for fr in self._frames():
            out.append(fr)
            if fr.msgid == MSG_ID_HIL_SENSOR:
                return out
        raise AssertionError("unreachable")

    def answer(self, time_usec: int, motors: tuple[float, float, float, float], mode: int = ARMED) -> None:
        controls = [*motors] + [0.0] * 12
        self.sock.sendall(encode_hil_actuator_controls(self.seq, 1, 1, time_usec, controls, mode, 1))
        self.seq = (self.seq + 1) & 0xFF

    def fly(self, periods: int, command: Callable[[int], tuple[float, float, float, float]]) -> list[list[Frame]]:
        """Answer `periods` HIL_SENSORs with command(time_usec); returns the frames of each period."""
        out = []
        for _ in range(periods):
            frames = self.read_period()
            t = frames[-1].fields[S_TIME]
            self.answer(t, command(t))
            out.append(frames)
        return out


def state_of(period: list[Frame]) -> tuple:
    states = [f.fields for f in period if f.msgid == MSG_ID_HIL_STATE_QUATERNION]
    assert len(states) == 1
    return states[0]


def hover(_t: int) -> tuple[float, float, float, float]:
    return (HOVER,) * 4


def off(_t: int) -> tuple[float, float, float, float]:
    return MOTORS_OFF


# -------------------------------------------------------------------------------------------------- lockstep


def test_hover_holds_altitude_and_each_hil_sensor_advances_2000_us():
    with sim_process("--lockstep", "--no-noise", "--spawn", "0", "0", "-10") as sim:
        fc = FakeFc(sim.port)
        try:
            periods = fc.fly(1000, hover)  # 2 s of sim time
        finally:
            fc.close()
    times = [p[-1].fields[S_TIME] for p in periods]
    assert times[0] == 0
    assert all(b - a == 2000 for a, b in itertools.pairwise(times))
    for p in periods:
        # state first, HIL_SENSOR last, both for the same instant
        assert p[0].msgid == MSG_ID_HIL_STATE_QUATERNION and p[-1].msgid == MSG_ID_HIL_SENSOR
        assert state_of(p)[Q_TIME] == p[-1].fields[S_TIME]
        assert p[0].sysid == 1 and p[0].compid == 51
    # Exact hover thrust: no vertical acceleration once the 30 ms motor lag has settled, so the altitude is
    # a straight line in time. Its slope is the sink speed picked up while the motors spun up, plus any
    # motors-off freewheel periods before our first answer reached the sim (wall-clock dependent), so the
    # slope is only bounded; the straightness is exact.
    pts = [(state_of(p)[Q_TIME] * 1e-6, state_of(p)[Q_ALT]) for p in periods]
    pts = [(t, a) for t, a in pts if t >= 0.3]
    n = len(pts)
    tm = sum(t for t, _ in pts) / n
    am = sum(a for _, a in pts) / n
    slope = sum((t - tm) * (a - am) for t, a in pts) / sum((t - tm) ** 2 for t, _ in pts)  # mm/s
    assert max(abs(a - (am + slope * (t - tm))) for t, a in pts) <= 2  # mm: no acceleration
    assert -200 <= slope <= 0  # mm/s: sinking slowly at most, never climbing
    assert abs(pts[0][1] - (HOME_ALT_MM + 10_000)) <= 100  # mm
    assert periods[-1][-1].fields[S_ZACC] == pytest.approx(-9.81, abs=0.01)


def test_lockstep_with_a_speed_limit_is_the_same_flight_never_faster_than_the_limit():
    """`--lockstep --speed X` (PX4_SIM_SPEED_FACTOR): the sim still waits for the fc every period, and its time
    runs at most X times the wall clock (a lower bound on the wall time: no timing assumption about the fc)."""
    def flight(*clock):
        with sim_process(*clock, "--no-noise", "--spawn", "0", "0", "-10") as sim:
            fc = FakeFc(sim.port)
            try:
                fc.fly(10, hover)  # the freewheel and the first answers: lockstep from here
                t0 = time.monotonic()
                periods = fc.fly(250, hover)  # 0.5 s of sim time
                wall_s = time.monotonic() - t0
            finally:
                fc.close()
        return [[f.fields for f in p] for p in periods], wall_s, sim.log

    limited, wall_s, log = flight("--lockstep", "--speed", "2")
    assert any("lockstep, at most x2 real time" in line for line in log)
    assert wall_s >= 0.5 / 2 - 0.004  # the last period's deadline is met before its frames go out
    unlimited, _, _ = flight("--lockstep")
    t = [p[-1][S_TIME] for p in limited]
    assert all(b - a == 2000 for a, b in itertools.pairwise(t))
    # the same flight from the same instant on (the freewheel before lockstep is wall-clock dependent)
    by_time = {p[-1][S_TIME]: p for p in unlimited}
    common = [p for p in limited if p[-1][S_TIME] in by_time]
    assert common and all(len(p) == len(by_time[p[-1][S_TIME]]) for p in common)


def test_zero_commands_free_fall_then_rest_on_the_ground():
    with sim_process("--lockstep", "--no-noise", "--spawn", "0", "0", "-10") as sim:
        fc = FakeFc(sim.port)
        try:
            periods = fc.fly(1500, off)  # 3 s: a 10 m fall takes 1.43 s
        finally:
            fc.close()
    alts = [state_of(p)[Q_ALT] for p in periods]
    zacc = [p[-1].fields[S_ZACC] for p in periods]
    assert alts[0] == HOME_ALT_MM + 10_000
    assert all(b <= a for a, b in itertools.pairwise(alts))  # never climbs
    # free fall once the rotors have spun down (tau 30 ms): the accelerometer reads ~0 (drag only)
    assert abs(zacc[150]) < 0.5
    # at t = 1 s: g t^2 / 2 = 4.905 m, less ~0.15 m of thrust while the rotors spin down (tau/2 of hover
    # thrust) and ~0.15 m of drag (g t^3 K_d / 6 m, K_d = 0.3 N s/m, m = 3.23 kg)
    assert alts[500] == pytest.approx(HOME_ALT_MM + 10_000 - 4605, abs=50)
    # landed and at rest: home altitude, -g on the accelerometer, no velocity
    assert alts[-1] == HOME_ALT_MM
    assert state_of(periods[-1])[Q_VZ] == 0
    # the accelerometer also carries the resting contact's impulses (sim.plant.Plant.imu_specific_force_frd): -g
    # to 1e-4 g, where it was -g exactly before the IMU saw touchdowns
    assert zacc[-1] == pytest.approx(-9.81, abs=1e-3)


def test_hil_gps_arrives_at_10_hz_of_sim_time():
    with sim_process("--lockstep", "--no-noise") as sim:
        fc = FakeFc(sim.port)
        try:
            periods = fc.fly(1000, off)
        finally:
            fc.close()
    gps = [(f, p[-1].fields[S_TIME]) for p in periods for f in p if f.msgid == MSG_ID_HIL_GPS]
    assert len(gps) == 20
    assert [f.fields[0] for f, _ in gps] == [k * 100_000 for k in range(20)]
    assert all(f.fields[0] == t for f, t in gps)  # stamped with the period it rides in
    for p in periods:  # order: state, [gps], sensor
        assert [f.msgid for f in p] in ([115, 107], [115, 113, 107])
    g = gps[0][0].fields
    assert (g[1], g[4], g[12]) == (3, HOME_ALT_MM, 10)  # 3D fix, alt mm AMSL, satellites


def test_sim_waits_for_the_fc_and_keeps_its_state_for_the_next_fc():
    with sim_process("--lockstep", "--no-noise", "--spawn", "0", "0", "-10") as sim:
        fc = FakeFc(sim.port)
        try:
            fc.fly(100, hover)
            last = fc.read_period()  # not answered
            t_wait = last[-1].fields[S_TIME]
            # Then nothing more arrives while the fc has not answered (the one timeout-based negative check)
            fc.sock.settimeout(0.3)
            with pytest.raises(TimeoutError):
                fc.sock.recv(65536)
        finally:
            fc.close()
        sim.wait_line("fc disconnected")
        # a second fc (an fc restart): the sim re-sends the same instant, state kept
        fc2 = FakeFc(sim.port)
        try:
            again = fc2.read_period()
            assert again[-1].fields[S_TIME] == t_wait
            assert state_of(again) == state_of(last)
            fc2.answer(t_wait, hover(t_wait))
            more = fc2.fly(50, hover)
        finally:
            fc2.close()
    assert [p[-1].fields[S_TIME] for p in more] == [t_wait + 2000 * k for k in range(1, 51)]
    assert abs(state_of(more[-1])[Q_ALT] - (HOME_ALT_MM + 10_000)) <= 30


def _climb_and_turn(t: int) -> tuple[float, float, float, float]:
    # 0 for the first 10 periods, so a slow first answer (a freewheeling period) cannot change the run
    if t < 20_000:
        return MOTORS_OFF
    s = 0.02 * math.sin(t * 1e-6 * 3.0)
    return (0.75 + s, 0.75 - s, 0.75 + s, 0.74 - s)


def _recorded_run(seed: str) -> tuple[bytes, bytes]:
    with sim_process("--lockstep", "--seed", seed) as sim:
        fc = FakeFc(sim.port)
        try:
            periods = fc.fly(600, _climb_and_turn)
        finally:
            fc.close()
    states = b"".join(f.raw for p in periods for f in p if f.msgid == MSG_ID_HIL_STATE_QUATERNION)
    sensors = b"".join(f.raw for p in periods for f in p if f.msgid == MSG_ID_HIL_SENSOR)
    return states, sensors


def test_same_seed_and_commands_give_identical_byte_streams():
    a_states, a_sensors = _recorded_run("7")
    b_states, b_sensors = _recorded_run("7")
    assert a_states == b_states
    assert a_sensors == b_sensors  # noise on, same seed
    _, c_sensors = _recorded_run("8")
    assert c_sensors != a_sensors


def test_sigterm_exits_0_promptly_while_waiting_for_the_fc_and_while_waiting_in_accept():
    with sim_process("--lockstep") as sim:  # no fc: blocked in accept
        sim.proc.send_signal(signal.SIGTERM)
        assert sim.proc.wait(timeout=5) == 0
    with sim_process("--lockstep") as sim:  # fc connected, not answering: blocked in recv
        fc = FakeFc(sim.port)
        try:
            fc.fly(5, hover)
            fc.read_period()
            t0 = time.monotonic()
            sim.proc.send_signal(signal.SIGTERM)
            assert sim.proc.wait(timeout=5) == 0
            assert time.monotonic() - t0 < 2.0
        finally:
            fc.close()
    with sim_process("--lockstep") as sim:
        sim.proc.send_signal(signal.SIGINT)
        assert sim.proc.wait(timeout=5) == 0
        assert "Traceback" not in "".join(sim.rest())


@pytest.mark.parametrize("args", [
    ["--rate-hz", "0"],
    ["--rate-hz", "300"],  # 3333.3 us: not a whole number of microseconds
    ["--physics-hz", "750"],
    ["--speed", "-1"],
    ["--lockstep", "--speed", "0"],  # a limit must be > 0 too
    ["--profile", "nonexistent"],
    ["--spawn", "0", "0", "5"],
    ["--home", "95", "0", "0"],
    ["--duration-s", "0"],
    ["--instance", "-1"],
    ["--bogus"],
    ["--seed", "x"],
])  # fmt: skip
def test_bad_arguments_exit_2_with_one_line_on_stderr(args):
    res = subprocess.run([sys.executable, "-m", "sim", *args], cwd=ROOT, capture_output=True, text=True,
                         timeout=30)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0], res.stderr


def test_duration_stops_after_that_much_sim_time():
    with sim_process("--lockstep", "--no-noise", "--duration-s", "0.1") as sim:
        fc = FakeFc(sim.port)
        try:
            periods = fc.fly(50, hover)
            with pytest.raises(EOFError):
                fc.read_period()
        finally:
            fc.close()
        assert sim.proc.wait(timeout=IO_TIMEOUT_S) == 0
    assert periods[-1][-1].fields[S_TIME] == 98_000


# -------------------------------------------------------------------------------------------------- real time


def test_real_time_cuts_the_motors_half_a_second_after_the_fc_goes_quiet():
    # Given the sim at 5x real time on the ground and an fc commanding a climb (thrust 1.125 weight)
    with sim_process("--speed", "5", "--no-noise") as sim:
        fc = FakeFc(sim.port)
        try:
            climb = (0.75,) * 4
            zacc_climb = None
            while True:  # answer until the vehicle is climbing
                p = fc.read_period()
                t = p[-1].fields[S_TIME]
                fc.answer(t, climb)
                zacc_climb = p[-1].fields[S_ZACC]
                if zacc_climb < -10.5 and state_of(p)[Q_ALT] > HOME_ALT_MM + 100:
                    break
            # When the fc stops sending (but stays connected and reads)
            t_quiet_wall = time.monotonic()
            t_quiet_sim = t
            alts, cut = [], None
            while cut is None:
                p = fc.read_period()
                alts.append(state_of(p)[Q_ALT])
                if p[-1].fields[S_ZACC] > -5.0:  # thrust gone: free fall
                    cut = (time.monotonic() - t_quiet_wall, p[-1].fields[S_TIME] - t_quiet_sim)
                    break
            for _ in range(1500):  # ~0.6 s wall: the vehicle decelerates and the altitude starts dropping
                p = fc.read_period()
                alts.append(state_of(p)[Q_ALT])
        finally:
            fc.close()
    wall_s, sim_us = cut
    # Then the motors are cut ~0.5 s of wall time later (2.5 s of sim time at 5x), not before
    assert 0.45 <= wall_s <= 1.2
    assert 2.0e6 <= sim_us <= 6.0e6
    assert zacc_climb == pytest.approx(-9.81 * (0.75 / HOVER) ** 2, abs=0.05)
    top = max(alts)
    assert alts[-1] < top  # altitude dropping after the cut


def test_real_time_keeps_stepping_with_no_fc():
    # Given no fc for a while (physics runs with the motors off), a late fc sees a clock well past 0
    with sim_process("--speed", "5", "--no-noise") as sim:
        fc = FakeFc(sim.port)
        try:
            t_first = fc.read_period()[-1].fields[S_TIME]
            t_next = fc.read_period()[-1].fields[S_TIME]
        finally:
            fc.close()
    assert t_first > 0
    assert t_next == t_first + 2000


# -------------------------------------------------------------------------------------------------- link unit


def test_motor_commands_are_clipped_nan_is_zero_and_disarmed_is_off():
    assert motors_from_controls([0.5, 1.5, -0.2, math.nan] + [0.0] * 12, ARMED) == (0.5, 1.0, 0.0, 0.0)
    assert motors_from_controls([0.5] * 16, 1) == MOTORS_OFF  # not armed
    assert motors_from_controls([0.1, 0.2, 0.3, 0.4] + [9.0] * 12, ARMED) == (0.1, 0.2, 0.3, 0.4)


def test_stale_answers_are_not_taken_for_the_current_one_and_other_messages_go_to_pymavlink():
    from pymavlink.dialects.v20 import common as mavlink2

    link = SimServer("127.0.0.1", 0, 1)
    client = socket.create_connection(link.address, timeout=IO_TIMEOUT_S)
    try:
        assert link.accept(IO_TIMEOUT_S)
        assert link.send(b"", 0) and link.send(b"", 2000) and link.send(b"", 4000)
        mav = mavlink2.MAVLink(None, 1, 1)
        hb = mavlink2.MAVLink_heartbeat_message(2, 12, 128, 0, 3, 3).pack(mav)
        act = [encode_hil_actuator_controls(i, 1, 1, t, [0.6] * 16, ARMED, 1) for i, t in enumerate((0, 2000))]
        client.sendall(hb + act[0] + act[1] + b"\x00garbage")
        while link.stats.bytes_received < len(hb + act[0] + act[1]) + 8:
            assert link.receive(IO_TIMEOUT_S)
        assert link.answer is None  # both echo older HIL_SENSORs
        assert link.stats.stale_answers == 2 and link.stats.other_msgs == 1
        assert link.latest is not None and link.latest.motors == pytest.approx((0.6,) * 4)
        client.sendall(encode_hil_actuator_controls(2, 1, 1, 4000, [0.7] * 16, ARMED, 1))
        ans = link.wait_answer(time.monotonic() + IO_TIMEOUT_S)
        assert ans is not None and ans.time_usec == 4000 and ans.motors == pytest.approx((0.7,) * 4) and ans.armed
        assert link.drops()["garbage_bytes"] == 8
        assert link.send(b"", 6000)
        client.close()
        assert link.wait_answer(None) is None and not link.connected  # EOF: disconnected
    finally:
        client.close()
        link.close()


# ------------------------------------------------------------------------------------------ lockstep busy-poll


def test_spin_policy_backs_off_after_misses_resets_on_a_hit_and_never_spins_when_crowded():
    # Given a policy on an uncrowded two-core machine, when waits miss, then it stops spinning for 1, 2,
    # 4, ... waits; a hit brings the spin back at once; a crowded machine (more runnable tasks than
    # cores) or a one-core one gets no spin at all
    import fc.contracts.spin_link as fsl

    running = [1]
    pol = fsl.SpinPolicy(1e-4, runnable=lambda: running[0])
    pol._cores = 2
    assert pol.budget_s() == 1e-4
    skipped = []
    for _ in range(4):
        pol.miss()
        n = 0
        while pol.budget_s() == 0.0:
            n += 1
        skipped.append(n)
    assert skipped == [1, 2, 4, 8]
    pol.hit()  # the back-off restarts: the next miss skips one wait again
    pol.miss()
    assert [pol.budget_s() for _ in range(2)] == [0.0, 1e-4]
    assert (pol.hits, pol.misses) == (1, 5)
    running[0] = 3  # crowded: seen at the next check
    pol._check_in = 0
    assert all(pol.budget_s() == 0.0 for _ in range(fsl.SPIN_CHECK_EVERY))
    running[0] = 2
    pol._check_in = 0
    assert pol.budget_s() == 1e-4
    pol._cores = 1
    pol._check_in = 0
    assert pol.budget_s() == 0.0
    assert fsl.SpinPolicy(0.0).budget_s() == 0.0


def test_spin_recv_returns_waiting_data_eof_or_none_when_the_budget_runs_out():
    from fc.contracts.spin_link import spin_recv

    a, b = socket.socketpair()
    try:
        assert spin_recv(a, 100, 1e-4) is None
        b.sendall(b"xyz")
        assert spin_recv(a, 100, 0.0) == b"xyz"  # already waiting: found by the first poll
        b.close()
        assert spin_recv(a, 100, IO_TIMEOUT_S) == b""
    finally:
        a.close()
        b.close()


def test_the_fc_link_reads_with_and_without_a_spin_and_sees_eof():
    # SimClient (the fc's end) against a SimServer: a wait with a spin policy, a plain poll, EOF
    from fc.contracts.spin_link import SpinPolicy
    from fc.links.sim_link import SimClient

    server = SimServer("127.0.0.1", 0, 1)
    client = SimClient(*server.address, 1)
    try:
        assert client.try_connect(IO_TIMEOUT_S) and server.accept(IO_TIMEOUT_S)
        assert client.recv(0.0) == []  # nothing yet: a poll returns at once
        pol = SpinPolicy(1e-4)
        for k in range(3):
            server.send(server.encode(k * 2000, *_ideal_samples()), k * 2000)
            frames: list[Frame] = []
            while not any(f.msgid == MSG_ID_HIL_SENSOR for f in frames):
                got = client.recv(IO_TIMEOUT_S, pol)
                assert got is not None
                frames += got
            assert client.send_actuators(k * 2000, (HOVER,) * 4, True, True)
            ans = server.wait_answer(time.monotonic() + IO_TIMEOUT_S)
            assert ans is not None and ans.time_usec == k * 2000 and ans.armed
        server.disconnect("test")
        while client.connected:
            assert client.recv(IO_TIMEOUT_S) in ([], None)
    finally:
        client.close()
        server.close()


def _ideal_samples() -> tuple:
    from sim.plant.sensors import SensorConfig, Sensors

    s = Sensors(SensorConfig(enabled=False), 500.0)
    q, w, f = (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -9.80665)
    return s.truth((0.0, 0.0, -10.0), (0.0, 0.0, 0.0), q, w, f), None, s.imu(q, w, f, 498.0)
