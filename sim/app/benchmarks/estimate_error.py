"""How far the onboard EKF is from the truth in the flights of issue 14's figures: `estimate_error` of
`quadsitl bench`. In process, seeded (sensor seed 0), NT-ST-SMC unless told.

Per flight the result JSON's `estimate_error` object (fc.contracts.estimate_error: position, velocity and
attitude RMS and maxima): `hover` (armed, up to 10 m, then HOLD_S of Hold), the comparison scenarios S2 and S3
(`quadsitl compare --scenario S --estimator ekf`, started in the air), and the four paper missions
(`quadsitl simulate missions/paper-mK.yaml --estimator ekf`). Run alone: `python -m sim.app.benchmarks.estimate_error`.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path

from fc.config.tree import load_config
from fc.contracts.estimate_error import EstimateError
from fc.contracts.modes import Mode
from fc.contracts.types import VehicleState
from fc.flight.commands import Arm, Takeoff
from sim.app.simulate import OnboardEstimate
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import SensorConfig, Sensors

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
PAPER_MISSIONS = ("paper-m1", "paper-m2", "paper-m3", "paper-m4")
SCENARIOS = ("S2", "S3")
HOVER_ALT_M = 10.0
HOLD_S = 30.0
CONTROLLER = "nt_st_smc"

Step = Callable[[], tuple[VehicleState, VehicleState | None]]


def hovering_on_ekf(controller: str = CONTROLLER, seed: int = 0) -> Step:
    """A FlightController on the EKF, aligned on the ground, armed, climbed to HOVER_ALT_M and holding; returns
    one control step (sensors made, filter fed, controller stepped on the estimate), giving (truth, estimate)."""
    from fc.flight.controller import FlightController

    cfg = load_config(overrides={"controller": controller, "estimator": "ekf"})
    fc = FlightController(cfg)
    sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz,
                       sensors=Sensors(SensorConfig(seed=seed), cfg.control_rate_hz))
    onboard = OnboardEstimate(fc, sim)
    rate = round(cfg.control_rate_hz)

    def one() -> tuple[VehicleState, VehicleState | None]:
        truth = sim.state()
        st = onboard.state(truth)
        out = onboard.step(st, None)
        if out is not None:
            sim.advance(out)
        return truth, st

    for _ in range(10 * rate):  # align, converge, the land detector confirms the ground
        one()
        if fc.prearm_ok():
            break
    if fc.command(Arm()) or fc.command(Takeoff(HOVER_ALT_M)):
        raise RuntimeError("bench: arm or takeoff refused on the EKF")
    for _ in range(60 * rate):
        one()
        if fc.mode is Mode.HOLD:
            break
    for _ in range(5 * rate):  # settled in the hold
        one()
    return one


def hover_error(hold_s: float = HOLD_S, controller: str = CONTROLLER) -> dict[str, float]:
    one = hovering_on_ekf(controller)
    err = EstimateError()
    for _ in range(round(hold_s * load_config().control_rate_hz)):
        truth, st = one()
        if st is not None:
            err.add(truth.p_ned_m, truth.v_ned_m_s, truth.q_wxyz, st.p_ned_m, st.v_ned_m_s, st.q_wxyz)
    return err.result()


def scenario_error(name: str, controller: str = CONTROLLER) -> dict[str, float]:
    from sim.app.scenarios import Rig, run, scenario

    rigs: list[Rig] = []
    run(scenario(name), controller, estimator="ekf", rig_out=rigs)
    return rigs[0].error.result()


def mission_error(stem: str, controller: str = CONTROLLER) -> dict[str, float]:
    from sim.app.simulate import load_checked, simulate

    res = simulate(load_checked(str(MISSIONS / f"{stem}.yaml")), controller=controller, estimator="ekf")
    return dict(res["estimate_error"])


def estimate_errors(quick: bool = False, controller: str = CONTROLLER) -> dict[str, dict[str, float]]:
    """`estimate_error` of bench: per flight (hover, S2, S3, paper-m1..m4; quick: hover, S3, paper-m4)."""
    out = {"hover": hover_error(10.0 if quick else HOLD_S, controller)}
    for name in ("S3",) if quick else SCENARIOS:
        out[name] = scenario_error(name, controller)
    for stem in ("paper-m4",) if quick else PAPER_MISSIONS:
        out[stem] = mission_error(stem, controller)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="hover, S3 and paper-m4 only")
    p.add_argument("--controller", choices=("st_smc", "nt_st_smc"), default=CONTROLLER)
    args = p.parse_args(argv)
    print(json.dumps(estimate_errors(args.quick, args.controller), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
