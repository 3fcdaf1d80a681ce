"""State estimation seam: the truth estimator fed by HIL_STATE_QUATERNION. Pure.

PX4's simulator API carries ground truth in HIL_STATE_QUATERNION; `TruthEstimator` turns it into our
VehicleState (NED around the home origin, quaternion FRD->NED, body rates FRD). A sensor-based estimator
(HIL_SENSOR + HIL_GPS) can replace it behind the same `Estimator` protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from fc.geometry import geodetic_to_ned
from fc.schema import num
from fc.types import VehicleState


@dataclass(frozen=True, slots=True)
class HomeOrigin:
    """The local NED origin (PX4 SITL's default: Zurich)."""

    lat_deg: float = num(47.397742, lo=-90.0, hi=90.0, unit="deg")
    lon_deg: float = num(8.545594, lo=-180.0, hi=180.0, unit="deg")
    alt_m: float = num(488.0, lo=-500.0, hi=9000.0, unit="m", doc="AMSL")


class Estimator(Protocol):
    """What the loop needs from an estimator."""

    def state(self) -> VehicleState | None: ...


class TruthEstimator:
    """The simulator's truth as the FC's state (named so: it is not an estimate)."""

    __slots__ = ("_home", "_state", "rejected")

    def __init__(self, home: HomeOrigin):
        self._home = home
        self._state: VehicleState | None = None
        self.rejected = 0

    def state(self) -> VehicleState | None:
        return self._state

    def update_hil_state(self, time_usec: int, q: tuple[float, float, float, float], rates: tuple[float, float, float],
                         lat_e7: int, lon_e7: int, alt_mm: int, v_cm_s: tuple[int, int, int]) -> bool:
        """Take one HIL_STATE_QUATERNION; a non-finite or non-unit quaternion is rejected (counted)."""
        n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
        if not (abs(n2 - 1.0) < 1e-3 and all(math.isfinite(r) for r in rates)):
            self.rejected += 1
            return False
        h = self._home
        p = geodetic_to_ned(lat_e7 * 1e-7, lon_e7 * 1e-7, alt_mm * 1e-3, h.lat_deg, h.lon_deg, h.alt_m)
        k = 1.0 / math.sqrt(n2)
        self._state = VehicleState(
            time_usec * 1e-6,
            p,
            (v_cm_s[0] * 0.01, v_cm_s[1] * 0.01, v_cm_s[2] * 0.01),
            (q[0] * k, q[1] * k, q[2] * k, q[3] * k),
            (float(rates[0]), float(rates[1]), float(rates[2])),
        )
        return True
