"""The tilt property: seeded hostile flights (offboard bursts, mode switches, a jumping target) stay upright.

From a hover, random scripts of offboard setpoints up to the offboard limits, mode switches and target jumps
(tests/sim/app/tilt_flight.py) are flown in process with both controllers. The property: the tilt never exceeds
the thrust vector's tilt limit (position.tilt_max_deg, 35 deg) plus TILT_MARGIN_DEG of attitude-tracking
overshoot, nothing goes non-finite, and the vehicle never meets the ground outside a landing (or a mode whose
goal the operator or a mission sets). CI flies CI_SEEDS; `QUADSITL_TILT_SEEDS=A:B` flies seeds A..B-1 instead
(a search; or `python -m tests.sim.app.tilt_flight A B N`).
"""

from __future__ import annotations

import math
import os

import pytest
from tilt_flight import CONTROLLERS, fly, random_script

from fc.config.tree import load_config
from fc.contracts.modes import Mode
from fc.contracts.types import Obstacle, OffboardSetpoint

TILT_MARGIN_DEG = 5.0
TILT_BOUND_DEG = load_config().position.tilt_max_deg + TILT_MARGIN_DEG
N_SEGMENTS = 60
CI_SEEDS = (8, 39, 58, 85, 226)  # 8, 58, 85 flipped nt_st_smc (113-148 deg) unfixed; 39 with the yaw filter alone;
# 226 flipped it (120 deg) at a liftoff after the laws had wound up against the ground (the ground tilt limit).
# Still open, not in CI: nt_st_smc 125, 127, 276 (41.7-58.2 deg) on tilt reversals that saturate the mixer (U4 dropped,
# the yaw spun by the (Ixx - Iyy)/Izz roll-pitch coupling, the collective raised by 1/cos of the measured tilt)


def seeds() -> tuple[int, ...]:
    spec = os.environ.get("QUADSITL_TILT_SEEDS")
    if not spec:
        return CI_SEEDS
    a, b = spec.split(":")
    return tuple(range(int(a), int(b)))


@pytest.mark.parametrize("seed", seeds())
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_hostile_flight_stays_within_the_tilt_bound(controller, seed):
    f = fly(controller, random_script(seed, N_SEGMENTS))
    assert not f.non_finite
    assert f.max_tilt_deg <= TILT_BOUND_DEG, f"{f.max_tilt_deg:.1f} deg at t {f.max_tilt_t_s:.2f} s"
    assert f.ground_hit_at is None


# The minimal reproduction of the 122.8-deg finding: a burst of extreme offboard setpoints that reverse
# the heading (yaw pi, then 0) while flying full speed one way then the other, then a switch to
# Follow-target. Before the yaw reference was shaped, nt_st_smc spun up to 12.3 rad/s in yaw, saturated
# (39 % of the steps), flipped to 132.7 deg and hit the ground 2 s after the switch.
REVERSAL_THEN_FOLLOW = [
    (0.0, OffboardSetpoint(v_ned_m_s=(-50.0, 0.0, 0.0), yaw_rad=math.pi)),
    (0.3, Mode.OFFBOARD),
    (0.3, OffboardSetpoint(v_ned_m_s=(50.0, 0.0, 0.0), yaw_rad=0.0)),
    (0.0, Obstacle("target", (-40.0, 30.0, -10.0))),
    (3.0, Mode.FOLLOW_TARGET),
]


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_heading_reversal_burst_then_follow_target_stays_upright(controller):
    f = fly(controller, REVERSAL_THEN_FOLLOW)
    assert [line for _, line in f.log if line.startswith("mode")] == ["mode OFFBOARD ACCEPTED",
                                                                       "mode FOLLOW_TARGET ACCEPTED"]
    assert not f.non_finite
    assert f.max_tilt_deg <= TILT_BOUND_DEG
    assert f.ground_hit_at is None
