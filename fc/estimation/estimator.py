"""State estimation seam: the truth estimator fed by HIL_STATE_QUATERNION. Pure.

PX4's simulator API carries ground truth in HIL_STATE_QUATERNION; `TruthEstimator` turns it into our
VehicleState (NED around the home origin, quaternion FRD->NED, body rates FRD), and keeps the last good state
when a message is absurd (counted by `Reject` reason). A sensor-based estimator (HIL_SENSOR + HIL_GPS) can
replace it behind the same `Estimator` protocol.
"""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import dataclass
from typing import Protocol

from fc.contracts.geometry import EARTH_RADIUS_M
from fc.contracts.schema import num
from fc.contracts.types import VehicleState, fast_tuple, mypyc_attr

log = logging.getLogger(__name__)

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


class Reject(enum.Enum):
    """Why a HIL_STATE_QUATERNION was not taken (the first that applies, in this order)."""

    NON_FINITE = "non_finite"  # a NaN or Inf quaternion component or body rate
    NON_UNIT_QUATERNION = "non_unit_quaternion"  # | |q|^2 - 1 | >= Q_NORM2_TOL
    RATE = "rate"  # a body rate beyond MAX_RATE_RAD_S
    LAT_LON = "lat_lon"  # latitude beyond +-90 deg or longitude beyond +-180 deg
    ALTITUDE = "altitude"  # AMSL altitude outside ALT_RANGE_M
    SPEED = "speed"  # a velocity component beyond MAX_SPEED_M_S
    TIME_BACKWARDS = "time_backwards"  # older than the last good state
    TIME_JUMP = "time_jump"  # more than MAX_TIME_STEP_S after the last good state (or, first, beyond MAX_FIRST_T_S)


# Physical bounds of a quadrotor's true state; beyond them the message is bad data.
Q_NORM2_TOL = 1e-3  # | |q|^2 - 1 | below this: a unit quaternion (renormalised)
MAX_RATE_RAD_S = 100.0  # about three times a 2000 deg/s gyro's range
MAX_SPEED_M_S = 100.0  # per NED component
ALT_RANGE_M = (-1000.0, 30000.0)  # AMSL
MAX_TIME_STEP_S = 1.0  # forward step from the last good state
MAX_FIRST_T_S = 1e9  # the first state's time (about 32 years of sim time)
TIME_RESTART_RUN = 25  # this many time-rejected states in order among themselves: the sim restarted; taken

_MAX_RATE = MAX_RATE_RAD_S
_MAX_V_CM_S = round(MAX_SPEED_M_S * 100)
_ALT_LO_MM, _ALT_HI_MM = round(ALT_RANGE_M[0] * 1000), round(ALT_RANGE_M[1] * 1000)
_LAT_E7, _LON_E7 = 900_000_000, 1_800_000_000
_STEP_US = round(MAX_TIME_STEP_S * 1e6)
_FIRST_US = round(MAX_FIRST_T_S * 1e6)


def reject_reason(f: tuple, t_lo_us: int, t_hi_us: int) -> Reject | None:
    """The first `Reject` reason of decoded HIL_STATE_QUATERNION fields, with the accepted time window
    [t_lo_us, t_hi_us]; None when they are good. The slow path (the fast one tests the same bounds at once)."""
    fields: _StateFields = f[:11]
    time_usec, q, r0, r1, r2, lat_e7, lon_e7, alt_mm, vx, vy, vz = fields
    if not all(math.isfinite(x) for x in (*q, r0, r1, r2)):
        return Reject.NON_FINITE
    if not abs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) < Q_NORM2_TOL:
        return Reject.NON_UNIT_QUATERNION
    if not all(-_MAX_RATE < r < _MAX_RATE for r in (r0, r1, r2)):
        return Reject.RATE
    if not (-_LAT_E7 <= lat_e7 <= _LAT_E7 and -_LON_E7 <= lon_e7 <= _LON_E7):
        return Reject.LAT_LON
    if not _ALT_LO_MM <= alt_mm <= _ALT_HI_MM:
        return Reject.ALTITUDE
    if not all(-_MAX_V_CM_S <= v <= _MAX_V_CM_S for v in (vx, vy, vz)):
        return Reject.SPEED
    if time_usec < t_lo_us:
        return Reject.TIME_BACKWARDS
    if time_usec > t_hi_us:
        return Reject.TIME_JUMP
    return None


class Estimator(Protocol):
    """What the loop needs from an estimator."""

    def state(self) -> VehicleState | None: ...


class TruthEstimator:
    """The simulator's truth as the FC's state (named so: it is not an estimate)."""

    __slots__ = ("_alt0", "_cos_lat0", "_home", "_lat0", "_lon0", "_run", "_run_us", "_state", "_t_hi_us", "_t_lo_us",
                 "last_reject", "rejected", "time_restarts")

    def __init__(self, home: HomeOrigin):
        self._home = home
        # geodetic_to_ned around home, hoisted (the same operations in the same order: bit-identical)
        self._lat0 = home.lat_deg
        self._lon0 = home.lon_deg
        self._alt0 = home.alt_m
        self._cos_lat0 = math.cos(math.radians(home.lat_deg))
        self._state: VehicleState | None = None
        self.rejected: dict[Reject, int] = dict.fromkeys(Reject, 0)  # messages not taken, by reason
        self.last_reject: Reject | None = None  # the reason of the last message not taken (None: it was taken)
        self.time_restarts = 0  # TIME_RESTART_RUN runs taken as a restarted sim clock
        self._t_lo_us = 0  # the next state's time must be in [_t_lo_us, _t_hi_us]
        self._t_hi_us = _FIRST_US
        self._run = 0  # consecutive time-rejected states, each in order after the one before
        self._run_us = -1

    def state(self) -> VehicleState | None:
        return self._state

    @property
    def rejected_total(self) -> int:
        """Messages not taken since construction."""
        return sum(self.rejected.values())

    def reset(self) -> None:
        """Forget the last good state and its clock (a new sim connection); the counters are kept."""
        self._state = None
        self._t_lo_us, self._t_hi_us = 0, _FIRST_US
        self._run, self._run_us = 0, -1

    def update_hil_state(self, time_usec: int, q: tuple[float, float, float, float], rates: tuple[float, float, float],
                         lat_e7: int, lon_e7: int, alt_mm: int, v_cm_s: tuple[int, int, int]) -> bool:
        """Take one HIL_STATE_QUATERNION; False (counted by `Reject` reason, the last good state kept) if absurd."""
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
        rm, vm = _MAX_RATE, _MAX_V_CM_S
        # every bound of `reject_reason` at once (a comparison with NaN is false: non-finite values fail too)
        if not (abs(n2 - 1.0) < Q_NORM2_TOL and -rm < r0 < rm and -rm < r1 < rm and -rm < r2 < rm
                and self._t_lo_us <= time_usec <= self._t_hi_us and -_LAT_E7 <= lat_e7 <= _LAT_E7
                and -_LON_E7 <= lon_e7 <= _LON_E7 and _ALT_LO_MM <= alt_mm <= _ALT_HI_MM
                and -vm <= vx <= vm and -vm <= vy <= vm and -vm <= vz <= vm):
            if not self._reject(fields):
                return False
        self.last_reject = None
        self._t_lo_us, self._t_hi_us = time_usec, time_usec + _STEP_US
        self._run = 0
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

    def _reject(self, f: tuple) -> bool:
        """Count why `f` is not taken; True only when it is the TIME_RESTART_RUN-th state in a row rejected for its
        time alone, each in order after the one before (the sim's clock restarted): then it is taken."""
        reason = reject_reason(f, self._t_lo_us, self._t_hi_us)
        if reason is None:  # pragma: no cover - the two checks test the same bounds
            return True
        time_usec: int = f[0]
        if reason is Reject.TIME_BACKWARDS or reason is Reject.TIME_JUMP:
            in_order = self._run_us <= time_usec <= self._run_us + _STEP_US and 0 <= time_usec <= _FIRST_US
            self._run = self._run + 1 if in_order else 1
            self._run_us = time_usec
            if self._run >= TIME_RESTART_RUN:
                self.time_restarts += 1
                log.warning("estimator: %d states in order at a new clock (%.3f s): taken as a restarted sim",
                            self._run, time_usec * 1e-6)
                return True
        else:
            self._run = 0
        self.rejected[reason] += 1
        if reason is not self.last_reject:
            log.warning("estimator: HIL_STATE_QUATERNION rejected (%s); the last good state is kept", reason.value)
        self.last_reject = reason
        return False
