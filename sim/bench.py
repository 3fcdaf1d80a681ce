"""`quadsitl bench`: the performance figures of interfaces.md 7, measured on this machine. I/O shell.

Speed belongs here, not in timed tests. The in-process figures fly the full FlightController (modes,
APF at 50 Hz, reference generator, cascade) hovering in Hold with NT-ST-SMC at 500 Hz, two 1 kHz
physics steps per control step; `inprocess_cascade_steps_per_s` is the same with the cascade alone.
Figures that need later parts of the stack are added by the issues that build those parts.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from fc.apf import bench_apf_us
from fc.config import load_config
from fc.controller import FlightController
from fc.modes import Arm, Mode, Takeoff
from fc.types import Reference
from sim.inprocess import InProcessSim
from sim.params import load_profile
from sim.plant import Plant
from sim.scenarios import Scenario, build_sim

_HOVER = Reference((0.0, 0.0, -10.0))


def hovering_fc() -> tuple[FlightController, InProcessSim]:
    """A FlightController hovering in Hold at 10 m over the in-process plant."""
    cfg = load_config(overrides={"controller": "nt_st_smc"})
    fc = FlightController(cfg)
    sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
    fc.step(sim.state())
    fc.command(Arm())
    fc.command(Takeoff(10.0))
    while fc.mode is not Mode.HOLD:
        sim.advance(fc.step(sim.state()))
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


def run_bench(quick: bool = False) -> dict[str, Any]:
    """All figures this build can measure, keys as interfaces.md 7."""
    n = 4_000 if quick else 20_000
    p50, p99 = fc_step_us(n)
    reps = 200 if quick else 2000
    return {
        "inprocess_steps_per_s": inprocess_steps_per_s(n),
        "inprocess_cascade_steps_per_s": inprocess_cascade_steps_per_s(n),
        "fc_step_us_p50": p50,
        "fc_step_us_p99": p99,
        "apf_us": {str(k): bench_apf_us(k, reps if k < 1000 else reps // 4) for k in (6, 100, 1000)},
    }
