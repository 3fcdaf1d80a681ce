"""`quadsitl bench`: the performance figures of interfaces.md 7, measured on this machine.

Speed belongs here, not in timed tests. Figures that need later parts of the stack are added by the
issues that build those parts.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from fc.types import Reference
from sim.scenarios import Scenario, build_sim

_HOVER = Reference((0.0, 0.0, -10.0))


def _hover_sim() -> Any:
    sc = Scenario("hover", 1.0, lambda _t: _HOVER, {})
    rig = build_sim(sc, "nt_st_smc", "physical")
    rig.sim.plant.set_state(p_ned_m=(0.0, 0.0, -10.0), q_wxyz=(1.0, 0.0, 0.0, 0.0))
    return rig


def inprocess_steps_per_s(steps: int = 20_000) -> float:
    """Control steps per wall second: NT-ST-SMC hovering, 500 Hz control, 2 physics steps each."""
    rig = _hover_sim()
    for _ in range(500):
        rig.step(_HOVER)
    t0 = time.perf_counter()
    for _ in range(steps):
        rig.step(_HOVER)
    return steps / (time.perf_counter() - t0)


def fc_step_us(steps: int = 20_000) -> tuple[float, float]:
    """p50 and p99 of one controller step alone [us], hovering."""
    rig = _hover_sim()
    fc, plant = rig.cascade, rig.sim.plant
    dt = rig.sim.control_dt_s
    samples = np.empty(steps)
    clock = time.perf_counter_ns
    for i in range(steps):
        st = plant.state()
        t0 = clock()
        out = fc.step(st, _HOVER)
        samples[i] = clock() - t0
        plant.step(out.actuators.motors, dt / 2)
        plant.step(out.actuators.motors, dt / 2)
    us = samples / 1000.0
    return float(np.percentile(us, 50)), float(np.percentile(us, 99))


def run_bench(quick: bool = False) -> dict[str, Any]:
    """All figures this build can measure, keys as interfaces.md 7."""
    n = 4_000 if quick else 20_000
    p50, p99 = fc_step_us(n)
    return {
        "inprocess_steps_per_s": inprocess_steps_per_s(n),
        "fc_step_us_p50": p50,
        "fc_step_us_p99": p99,
    }
