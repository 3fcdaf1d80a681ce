"""`quadsitl bench`: the performance figures of interfaces.md 7, measured on this machine. I/O shell.

Speed belongs here, not in timed tests. The in-process figures fly the full FlightController (modes,
APF at 50 Hz, reference generator, cascade) hovering in Hold with NT-ST-SMC at 500 Hz, two 1 kHz
physics steps per control step; `inprocess_cascade_steps_per_s` is the same with the cascade alone.
Figures that need later parts of the stack are added by the issues that build those parts.
"""

from __future__ import annotations

import json
import logging
import math
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.contracts.types import Reference
from fc.flight.commands import Arm, Takeoff
from fc.flight.controller import FlightController
from fc.platform import accel
from sim.app.benchmarks.apf import bench_apf_us
from sim.app.benchmarks.campaign import campaign_flights_per_s
from sim.app.benchmarks.estimate_error import estimate_errors
from sim.app.benchmarks.estimator import estimator_us, inprocess_ekf_steps_per_s
from sim.app.benchmarks.planner import bench_planner_us
from sim.app.scenarios import Scenario, build_sim
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

_HOVER = Reference((0.0, 0.0, -10.0))


def hovering_fc() -> tuple[FlightController, InProcessSim]:
    """A FlightController hovering in Hold at 10 m over the in-process plant."""
    cfg = load_config(overrides={"controller": "nt_st_smc"})
    fc = FlightController(cfg)
    sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
    for _ in range(5000):  # the land detector confirms the ground, then arm and climb
        sim.advance(fc.step(sim.state()))
        if fc.prearm_ok():
            break
    if fc.command(Arm()) or fc.command(Takeoff(10.0)):
        raise RuntimeError("bench: arm or takeoff refused")
    for _ in range(60 * 500):
        sim.advance(fc.step(sim.state()))
        if fc.mode is Mode.HOLD:
            break
    for _ in range(2500):
        sim.advance(fc.step(sim.state()))
    return fc, sim


def inprocess_steps_per_s(steps: int = 20_000) -> float:
    """Control steps per wall second of the full FlightController hovering."""
    fc, sim = hovering_fc()
    step, advance, state = fc.step, sim.advance, sim.state
    t0 = time.perf_counter()
    for _ in range(steps):
        advance(step(state()))
    return steps / (time.perf_counter() - t0)


def inprocess_cascade_steps_per_s(steps: int = 20_000) -> float:
    """The same with the Cascade alone tracking a fixed reference."""
    rig = build_sim(Scenario("hover", 1.0, lambda _t: _HOVER, {}), "nt_st_smc", "physical")
    rig.sim.plant.set_state(p_ned_m=(0.0, 0.0, -10.0), q_wxyz=(1.0, 0.0, 0.0, 0.0))
    for _ in range(500):
        rig.step(_HOVER)
    t0 = time.perf_counter()
    for _ in range(steps):
        rig.step(_HOVER)
    return steps / (time.perf_counter() - t0)


def fc_step_us(steps: int = 20_000) -> tuple[float, float]:
    """p50 and p99 of one FlightController.step alone [us], hovering (APF every 10th step)."""
    fc, sim = hovering_fc()
    samples = np.empty(steps)
    clock = time.perf_counter_ns
    for i in range(steps):
        st = sim.state()
        t0 = clock()
        out = fc.step(st)
        samples[i] = clock() - t0
        sim.advance(out)
    us = samples / 1000.0
    return float(np.percentile(us, 50)), float(np.percentile(us, 99))


def _airborne(gcs: Any) -> None:
    """Arm and take off to MIS_TAKEOFF_ALT through the ground-station link; returns once climbing is done."""
    gcs.wait_armable()
    if (gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result != mav.MAV_RESULT_ACCEPTED
            or gcs.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, *(math.nan,) * 4).result != mav.MAV_RESULT_ACCEPTED):
        raise RuntimeError("bench: arm or takeoff refused")
    gcs.wait("LOCAL_POSITION_NED", lambda m: m.z < -2.3, 60.0)


def sitl_lockstep_steps_per_s(wall_s: float = 5.0) -> float:
    """sim + fc as two processes over TCP in lockstep, hovering: sim seconds per wall second x 500.

    The fc sends all its telemetry; the ground station reads none of it during the window (as one on
    another machine costs this one nothing), then takes the first LOCAL_POSITION_NED after it.
    """
    from sim.app.harness import running_stack

    with tempfile.TemporaryDirectory() as tmp, running_stack(Path(tmp)) as (_stack, gcs):
        _airborne(gcs)
        m0 = gcs.wait("LOCAL_POSITION_NED")
        w0 = time.monotonic()
        time.sleep(wall_s)  # the measurement window: nothing of ours runs
        gcs.drain()
        m1 = gcs.wait("LOCAL_POSITION_NED")
        w1 = time.monotonic()
    return (m1.time_boot_ms - m0.time_boot_ms) * 1e-3 / (w1 - w0) * 500.0


_ECHO_CHILD = """
import socket, sys
sys.path.insert(0, sys.argv[2])
from fc.contracts.spin_link import spin_recv
s = socket.create_connection(("127.0.0.1", int(sys.argv[1])))
s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
answer = bytes(60)
while spin_recv(s, 4096, 1.0) not in (None, b""):
    s.sendall(answer)
"""


def loopback_rtt_us(rounds: int = 20_000) -> tuple[float, float]:
    """p50 / p99 [us] of a lockstep period's transport alone: 150 bytes out, 60 back, over loopback TCP.

    Two processes, TCP_NODELAY, both busy-polling as the lockstep does (fc.contracts.spin_link.spin_recv), no work in
    between: the floor under `sitl_lockstep_steps_per_s` that no codec or control speed-up can lower.
    """
    import socket
    import subprocess
    import sys

    from fc.contracts.spin_link import spin_recv

    root = str(Path(__file__).resolve().parents[2])
    with socket.create_server(("127.0.0.1", 0)) as srv:
        child = subprocess.Popen([sys.executable, "-c", _ECHO_CHILD, str(srv.getsockname()[1]), root])
        try:
            srv.settimeout(30.0)
            conn, _ = srv.accept()
            with conn:
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                frame, clock = bytes(150), time.perf_counter_ns
                samples = np.empty(rounds)
                for i in range(rounds + 500):
                    t0 = clock()
                    conn.sendall(frame)
                    if not spin_recv(conn, 4096, 5.0):
                        raise RuntimeError("bench: the echo process went away")
                    if i >= 500:  # warm-up rounds left out
                        samples[i - 500] = clock() - t0
        finally:
            child.wait(timeout=10)
    us = samples / 1000.0
    return float(np.percentile(us, 50)), float(np.percentile(us, 99))


def realtime_jitter_ms_p99(wall_s: float = 5.0) -> float:
    """The fc's control-period error p99 [ms] at 500 Hz in real time (sim --speed 1), hovering."""
    from sim.app.harness import running_stack

    with tempfile.TemporaryDirectory() as tmp:
        stats = Path(tmp) / "fc-stats.json"
        with running_stack(Path(tmp), lockstep=False, speed=1.0, fc_args=("--stats-out", str(stats))) as (st, gcs):
            _airborne(gcs)
            w0 = time.monotonic()
            while time.monotonic() - w0 < wall_s:
                gcs.wait("HEARTBEAT")
            st.stop()
        return float(json.loads(stats.read_text())["period_error_ms_p99"])


def command_ack_ms(n: int = 200) -> tuple[float, float]:
    """COMMAND_LONG -> COMMAND_ACK round trip [ms] p50 / p99 against the fc in real time (sim --speed 1)."""
    from sim.app.harness import running_stack

    samples = []
    with tempfile.TemporaryDirectory() as tmp, running_stack(Path(tmp), lockstep=False, speed=1.0) as (_st, gcs):
        gcs.wait_armable()
        for _ in range(n):
            gcs.drain()
            t0 = time.perf_counter()
            gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, 100000)  # a harmless command
            samples.append((time.perf_counter() - t0) * 1e3)
    return float(np.percentile(samples, 50)), float(np.percentile(samples, 99))


def mavsdk_healthy_s() -> tuple[float, float] | None:
    """Seconds from starting sim + fc to MAVSDK "connected" and to "healthy" (None without mavsdk)."""
    try:
        import mavsdk
        from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    except ImportError:
        return None
    import asyncio

    mavsdk_log = logging.getLogger("mavsdk")

    def to_logging(level: Any, message: str, _file: str | None, _line: int) -> bool:
        """MAVSDK's own log lines go through logging (debug, warnings as warnings), not onto stderr."""
        mavsdk_log.log(logging.WARNING if level.name in ("WARN", "ERROR") else logging.DEBUG, "%s", message)
        return True

    mavsdk.log_subscribe(to_logging)

    from sim.app.harness import Stack

    async def connect(port: int, t0: float) -> tuple[float, float]:
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            await m.add_any_connection(f"udpin://127.0.0.1:{port}")
            system = await m.first_autopilot(timeout_s=30.0)
            t_conn = time.monotonic() - t0
            async for h in TelemetryAsync(system).subscribe_health():
                if h.is_armable and h.is_local_position_ok and h.is_global_position_ok and h.is_home_position_ok:
                    return t_conn, time.monotonic() - t0
            raise RuntimeError("health stream ended")
        finally:
            m.destroy()

    import os
    import sys

    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)  # the native library logs to stdout: keep stdout for the one JSON object
    try:
        with tempfile.TemporaryDirectory() as tmp:
            stack = Stack(Path(tmp))
            t0 = time.monotonic()
            stack.start_sim()
            stack.start_fc()
            try:
                return asyncio.run(asyncio.wait_for(connect(stack.ports.api_remote, t0), 60.0))
            finally:
                stack.stop()
    finally:
        mavsdk.log_unsubscribe()
        os.dup2(saved, 1)
        os.close(saved)


def run_bench(quick: bool = False, sitl: bool = True) -> dict[str, Any]:
    """All figures this build can measure, keys as interfaces.md 7."""
    n = 4_000 if quick else 20_000
    p50, p99 = fc_step_us(n)
    reps = 200 if quick else 2000
    out: dict[str, Any] = {}
    if sitl:
        lock = sitl_lockstep_steps_per_s(2.0 if quick else 5.0)
        a50, a99 = command_ack_ms(50 if quick else 200)
        r50, r99 = loopback_rtt_us(4_000 if quick else 20_000)
        out = {"sitl_lockstep_steps_per_s": lock, "sitl_rtf_500hz": lock / 500.0,
               "loopback_rtt_us_p50": r50, "loopback_rtt_us_p99": r99,
               "realtime_jitter_ms_p99": realtime_jitter_ms_p99(2.0 if quick else 5.0),
               "command_ack_ms_p50": a50, "command_ack_ms_p99": a99}
        healthy = mavsdk_healthy_s()
        if healthy is not None:
            out["mavsdk_connected_s"], out["mavsdk_healthy_s"] = healthy
    e50, e99 = estimator_us(800 if quick else 4000)
    return out | {
        "compiled_cores": all(accel.compiled().values()),  # fc.platform.accel: mypyc-compiled, or pure Python
        "inprocess_steps_per_s": inprocess_steps_per_s(n),  # on the truth: the control path alone
        "inprocess_ekf_steps_per_s": inprocess_ekf_steps_per_s(n),
        "estimate_error": estimate_errors(quick),  # the EKF against the truth per flight (hover, S2, S3, M1-M4)
        "estimator_us_p50": e50,
        "estimator_us_p99": e99,
        "inprocess_cascade_steps_per_s": inprocess_cascade_steps_per_s(n),
        "fc_step_us_p50": p50,
        "fc_step_us_p99": p99,
        "apf_us": {str(k): bench_apf_us(k, reps if k < 1000 else reps // 4) for k in (6, 100, 1000)},
        "campaign_flights_per_s": campaign_flights_per_s(4 if quick else 10),  # local pool vs loopback cluster
    } | dict(zip(("planner_us_p50", "planner_us_p99"), bench_planner_us(1 if quick else 3), strict=True))
