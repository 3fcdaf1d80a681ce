"""On the ground (a takeoff not yet detected) the cascade tilts at most GROUND_TILT_MAX_DEG and winds up nothing.

Seed 226 of the tilt property: Offboard flew the vehicle into the ground, then a climb began while still landed.
The ground held the vehicle level against a 32-deg tilt command, the integral terms wound up to their clamps,
and at liftoff it flipped (120 deg). The ground limit acts only where it is reached: a small command is
flown bit for bit as in the air.
"""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.geometry import quat_from_euler
from fc.contracts.types import Reference, VehicleState
from fc.control.cascade import Cascade
from fc.control.position import GROUND_TILT_MAX_DEG

LEVEL = quat_from_euler(0.0, 0.0, 0.0)


def on_ground(t_s: float) -> VehicleState:
    """Resting level at the origin (the ground holds it so, whatever the rotors do)."""
    return VehicleState(t_s, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), LEVEL, (0.0, 0.0, 0.0))


def tilt_cmd_deg(c: Cascade, ref: Reference, ground: bool) -> float:
    out = c.step(on_ground(0.0), ref, True, ground)
    phi_d, theta_d, _ = out.status.eta_cmd_rad
    return math.degrees(math.acos(math.cos(phi_d) * math.cos(theta_d)))


def integrals(c: Cascade) -> list[float]:
    p, a = c.pos, c.att
    return [p.x.w, p.y.w, a.roll.w, a.pitch.w]


# a reference far to the North-East, rising and moving fast: what a climb from the ground meets in a hostile flight
PULL = Reference((1.0, 1.0, -1.0), (3.0, 3.0, -1.5), (4.0, 4.0, 0.0), 0.0)


@pytest.mark.parametrize("controller", ("st_smc", "nt_st_smc"))
def test_on_the_ground_the_tilt_command_is_limited_and_no_integral_grows(controller):
    cfg = load_config(overrides={"controller": controller})
    air, ground = Cascade(cfg), Cascade(cfg)
    for _ in range(1500):  # 3 s held level on the ground
        t_air = tilt_cmd_deg(air, PULL, False)
        t_ground = tilt_cmd_deg(ground, PULL, True)
        assert t_ground <= GROUND_TILT_MAX_DEG + 1e-9
    assert t_air > 30.0  # unlimited, the pull asks the full tilt limit
    if controller == "nt_st_smc":  # (this pull saturates st_smc's mixer at every step: that limit holds it already)
        assert max(abs(w) for w in integrals(air)) > 1.0  # ... and the laws wind up against the ground
    assert max(abs(w) for w in integrals(ground)) < 0.01  # (the first step, before the limit is met, integrates)
    if controller == "nt_st_smc":
        assert ground.pos.z.w < -0.1  # Down still integrates (upward): it is what lifts the vehicle off


@pytest.mark.parametrize("controller", ("st_smc", "nt_st_smc"))
def test_below_the_ground_limit_the_flag_changes_nothing(controller):
    cfg = load_config(overrides={"controller": controller})
    a, b = Cascade(cfg), Cascade(cfg)
    ref = Reference((0.05, -0.03, -0.5), (0.1, 0.0, -0.5), (0.1, -0.1, 0.0), 0.1)
    for i in range(500):
        st = on_ground(i * cfg.control_dt_s)
        oa, ob = a.step(st, ref, True, False), b.step(st, ref, True, True)
        assert oa == ob
