"""State estimation seam: the truth estimator fed by HIL_STATE_QUATERNION. Pure.

PX4's simulator API carries ground truth in HIL_STATE_QUATERNION; `TruthEstimator` turns it into our
VehicleState (NED around the home origin, quaternion FRD->NED, body rates FRD). A sensor-based estimator
(HIL_SENSOR + HIL_GPS) can replace it behind the same `Estimator` protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from fc.contracts.geometry import EARTH_RADIUS_M
from fc.contracts.schema import num
from fc.contracts.types import VehicleState, fast_tuple, mypyc_attr

_DEG_TO_RAD = math.pi / 180.0  # x * _DEG_TO_RAD is math.radians(x), bit for bit (CPython's own formula)

# HIL_STATE_QUATERNION fields used, in fieldnames order (fc.contracts.hil_codec): time_usec, attitude_quaternion,
# rollspeed, pitchspeed, yawspeed, lat, lon, alt, vx, vy, vz
_StateFields = tuple[int, tuple[float, float, float, float], float, float, float, int, int, int, int, int, int]


@mypyc_attr(native_class=False)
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

    __slots__ = ("_alt0", "_cos_lat0", "_home", "_lat0", "_lon0", "_state", "rejected")

    def __init__(self, home: HomeOrigin):
        self._home = home
        # geodetic_to_ned around home, hoisted (the same operations in the same order: bit-identical)
        self._lat0 = home.lat_deg
        self._lon0 = home.lon_deg
        self._alt0 = home.alt_m
        self._cos_lat0 = math.cos(math.radians(home.lat_deg))
        self._state: VehicleState | None = None
        self.rejected = 0

    def state(self) -> VehicleState | None:
        return self._state

    def update_hil_state(self, time_usec: int, q: tuple[float, float, float, float], rates: tuple[float, float, float],
                         lat_e7: int, lon_e7: int, alt_mm: int, v_cm_s: tuple[int, int, int]) -> bool:
        """Take one HIL_STATE_QUATERNION; a non-finite or non-unit quaternion is rejected (counted)."""
        return self.update_hil_fields((time_usec, q, rates[0], rates[1], rates[2], lat_e7, lon_e7, alt_mm,
                                       v_cm_s[0], v_cm_s[1], v_cm_s[2]))

    def update_hil_fields(self, f: tuple) -> bool:
        """`update_hil_state` from the decoded HIL_STATE_QUATERNION fields (fc.contracts.hil_codec, fieldnames order).

        `f` is the parser's tuple (always 16 well-typed items); compiled, anything else raises TypeError.
        """
        fields: _StateFields = f[:11]  # typed: compiled (fc.platform.accel), the arithmetic below is native
        time_usec, q, r0, r1, r2, lat_e7, lon_e7, alt_mm, vx, vy, vz = fields
        q0, q1, q2, q3 = q
        n2 = q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3
        if not (abs(n2 - 1.0) < 1e-3 and math.isfinite(r0) and math.isfinite(r1) and math.isfinite(r2)):
            self.rejected += 1
            return False
        k = 1.0 / math.sqrt(n2)
        self._state = fast_tuple(VehicleState, (
            time_usec * 1e-6,
            ((lat_e7 * 1e-7 - self._lat0) * _DEG_TO_RAD * EARTH_RADIUS_M,
             (lon_e7 * 1e-7 - self._lon0) * _DEG_TO_RAD * EARTH_RADIUS_M * self._cos_lat0,
             self._alt0 - alt_mm * 1e-3),
            (vx * 0.01, vy * 0.01, vz * 0.01),
            (q0 * k, q1 * k, q2 * k, q3 * k),
            (float(r0), float(r1), float(r2)),
            False,
        ))
        return True
