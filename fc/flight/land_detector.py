"""LandDetector: touchdown and takeoff of the vehicle from its motion and its thrust. Pure.

Touchdown: calm (speed < 0.2 m/s and thrust < 0.8 hover) for `land_detect_s`; takeoff: the rotors driven and
0.5 m above home. At boot the vehicle is not known to be landed (a restart may find it falling).
"""

from __future__ import annotations

import enum
import math
from typing import Final

from fc.contracts.types import Vec3, VehicleState

CALM_SPEED_M_S: Final = 0.2  # slower than this counts as at rest [m/s]
CALM_THRUST: Final = 0.8  # less thrust than this fraction of hover counts as resting on the ground
LIFTOFF_M: Final = 0.5  # this far above home with the rotors driven is a takeoff [m]


class LandEvent(enum.Enum):
    TOUCHDOWN = "Landing detected"
    TAKEOFF = "Takeoff detected"


class LandDetector:
    """`landed` and since when; `update` once per control period returns what changed (None: nothing)."""

    def __init__(self, hover_thrust_n: float, land_detect_s: float) -> None:
        self.hover_thrust_n = hover_thrust_n
        self.land_detect_s = land_detect_s  # touchdown must persist this long [s]
        self.landed = False
        self.landed_since_s: float | None = None
        self._calm_s = 0.0  # how long it has been calm [s] (kept through a takeoff, as PX4's hysteresis is)

    def update(self, state: VehicleState, u1_n: float, dt_s: float,
               home_ned_m: Vec3 | None = None) -> LandEvent | None:
        """One period: `u1_n` the last thrust [N]; `home_ned_m` given while the rotors are driven (None: idle)."""
        if self.landed:
            if home_ned_m is not None and state.p_ned_m[2] < home_ned_m[2] - LIFTOFF_M:
                self.landed = False
                self.landed_since_s = None
                return LandEvent.TAKEOFF
            return None
        v = state.v_ned_m_s
        speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        calm = speed < CALM_SPEED_M_S and u1_n < CALM_THRUST * self.hover_thrust_n
        if calm:
            self._calm_s += dt_s
            if self._calm_s >= self.land_detect_s:
                self.landed = True
                self.landed_since_s = state.t_s
                return LandEvent.TOUCHDOWN
        else:
            self._calm_s = 0.0
        return None
