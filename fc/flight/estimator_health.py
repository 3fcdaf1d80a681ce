"""EstimatorHealth: the estimator's status as the commander, failsafes and MAVLink read it, PX4's checks on it. Pure.

PX4's commander (HealthAndArmingChecks/checks/estimatorCheck.cpp) judges the estimate, not the estimator: the
local position is valid once the estimator's flags say so and its horizontal accuracy is below COM_POS_FS_EPH for
a probation of 1 s, and stays valid until the flags drop or the accuracy passes 2.5 times the threshold. The same
here, plus the pre-arm verdict (the first failing check, in PX4's words) and the sensor faults told once each.
`status is None` means no estimator has reported: the caller feeds states alone (the unit tests' FlightController),
which are taken as the truth's (every check passes), as before the estimator seam existed.
"""

from __future__ import annotations

import enum
import math
from typing import Final

from fc.contracts.estimator_status import SENSOR_BITS, EstimatorStatus, Sensor, SensorFault
from fc.flight.events import SEV_CRITICAL, SEV_INFO, SEV_WARNING

STATUS_RATE_HZ: Final = 100.0  # callers report the status at PX4's EKF2 filter rate (not every control step)
PROBATION_S: Final = 1.0  # good data for this long before an invalid position is valid again [s]
LOST_GAIN: Final = 2.5  # a valid position is lost only beyond this times COM_POS_FS_EPH
WARN_FRACTION: Final = 0.9  # dead reckoning: warn at this fraction of the loss level (or 10 m below it)
WARN_MARGIN_M: Final = 10.0
CRITICAL_SENSORS: Final = (Sensor.GYRO, Sensor.ACCEL)  # no attitude without them: a failsafe in the air
# an unhealthy one refuses arming (a disturbed compass only warns, as PX4's COM_ARM_MAG_STR default; the GPS
# counts through the position check); a stuck sensor of any kind refuses it too (PX4's stale data: sensor failure)
PREARM_SENSORS: Final = (Sensor.GYRO, Sensor.ACCEL, Sensor.BARO)

SENSOR_WORDS: Final = {Sensor.GYRO: "Gyro", Sensor.ACCEL: "Accel", Sensor.MAG: "Compass", Sensor.BARO: "Baro",
                       Sensor.GPS: "GPS"}
FAULT_WORDS: Final = {SensorFault.NON_FINITE: "invalid (NaN) data", SensorFault.STUCK: "stuck",
                      SensorFault.TIMEOUT: "timeout", SensorFault.REJECTED: "rejected by the estimator"}


class Prearm(enum.Enum):
    """Why the estimate refuses arming (the first that applies, in this order); the value is PX4's STATUSTEXT."""

    NO_ESTIMATE = "Preflight Fail: ekf2 missing data"  # no status yet, or no flags at all
    ATTITUDE = "Preflight Fail: attitude estimate invalid"
    SENSOR = "Preflight Fail: sensor failure"  # an unhealthy sensor (the text names it: `prearm_text`)
    LOCAL_POSITION = "Preflight Fail: local position estimate invalid"


class PositionCheck:
    """PX4's checkPosVelValidity on one estimate: a level test on (flags, accuracy) with hysteresis in level
    (LOST_GAIN) and in time (PROBATION_S after the last failure; never failed: valid at the first pass)."""

    __slots__ = ("last_fail_s", "valid")

    def __init__(self) -> None:
        self.valid = False
        self.last_fail_s = -math.inf

    def update(self, t_s: float, ok: bool, accuracy_m: float, threshold_m: float) -> bool:
        """The validity after a status at `t_s`: `ok` the estimator's own flags, `accuracy_m` its 1-sigma horizontal
        accuracy, `threshold_m` COM_POS_FS_EPH (inf: no accuracy test)."""
        if t_s < self.last_fail_s:  # the estimator's clock restarted (a new simulator): the probation counts from now
            self.last_fail_s = t_s
        required = threshold_m * LOST_GAIN if self.valid else threshold_m
        if ok and accuracy_m < required:  # NaN accuracy fails
            if not self.valid and t_s - self.last_fail_s > PROBATION_S:
                self.valid = True
        else:
            self.valid = False
            self.last_fail_s = t_s
        return self.valid


class EstimatorHealth:
    """The latest EstimatorStatus and what PX4's checks make of it; `update` returns the STATUSTEXTs to tell."""

    __slots__ = ("_eph_warned", "_gps_fused", "_told", "eph_m", "global_pos", "local_pos", "status")

    def __init__(self, eph_m: float) -> None:
        """eph_m: COM_POS_FS_EPH [m] (< 0: no accuracy test, as PX4)."""
        self.eph_m = eph_m
        self.status: EstimatorStatus | None = None  # None: no estimator reports (states alone, taken as truth)
        self.local_pos = PositionCheck()
        self.global_pos = PositionCheck()
        self._told: frozenset[tuple[Sensor, SensorFault]] = frozenset()  # faults told (until they clear)
        self._gps_fused = True
        self._eph_warned = False

    # ------------------------------------------------------------------ verdicts
    @property
    def attitude_valid(self) -> bool:
        st = self.status
        return st is None or st.attitude_ok

    @property
    def local_position_valid(self) -> bool:
        """PX4's `not local_position_invalid`: the flags, COM_POS_FS_EPH with its hysteresis."""
        return self.status is None or self.local_pos.valid

    @property
    def global_position_valid(self) -> bool:
        return self.status is None or self.global_pos.valid

    @property
    def local_position_flags_ok(self) -> bool:
        """The estimator's own local position flags (PX4 sends LOCAL_POSITION_NED only then)."""
        st = self.status
        return st is None or st.local_position_ok

    @property
    def global_position_flags_ok(self) -> bool:
        st = self.status
        return st is None or st.global_position_ok

    @property
    def gps_timed_out(self) -> bool:
        """The estimator has no GPS data (SensorFault.TIMEOUT: a GPS loss)."""
        st = self.status
        return st is not None and (Sensor.GPS, SensorFault.TIMEOUT) in st.unhealthy

    def unhealthy_bits(self) -> int:
        """SYS_STATUS sensor bits of the sensors the estimator judges unhealthy."""
        st = self.status
        bits = 0
        if st is not None:
            for sensor, _fault in st.unhealthy:
                bits |= SENSOR_BITS[sensor]
        return bits

    def critical_fault(self) -> tuple[Sensor, SensorFault] | None:
        """The first unhealthy sensor without which there is no attitude (gyro, accel), with why."""
        st = self.status
        if st is not None:
            for sensor, fault in st.unhealthy:
                if sensor in CRITICAL_SENSORS:
                    return sensor, fault
        return None

    def prearm(self) -> Prearm | None:
        """The first failing pre-arm check of the estimate (None: ready)."""
        st = self.status
        if st is None:
            return None
        if st.flags == 0:
            return Prearm.NO_ESTIMATE
        if not st.attitude_ok:
            return Prearm.ATTITUDE
        if self._prearm_sensor() is not None:
            return Prearm.SENSOR
        if not self.local_pos.valid:
            return Prearm.LOCAL_POSITION
        return None

    def prearm_text(self, why: Prearm) -> str:
        """The STATUSTEXT of a pre-arm failure (a sensor failure names the sensor and the fault)."""
        bad = self._prearm_sensor() if why is Prearm.SENSOR else None
        if bad is not None:
            return f"Preflight Fail: {SENSOR_WORDS[bad[0]]} {FAULT_WORDS[bad[1]]}"
        return why.value

    def _prearm_sensor(self) -> tuple[Sensor, SensorFault] | None:
        st = self.status
        if st is not None:
            for sensor, fault in st.unhealthy:
                if sensor in PREARM_SENSORS or fault is SensorFault.STUCK:
                    return sensor, fault
        return None

    # ------------------------------------------------------------------ update
    def update(self, status: EstimatorStatus, armed: bool) -> list[tuple[int, str]]:
        """Take the estimator's latest status; returns the (severity, text) events it causes."""
        self.status = status
        t = status.t_s
        eph = self.eph_m if self.eph_m >= 0.0 else math.inf
        acc = status.pos_horiz_accuracy_m
        self.local_pos.update(t, status.local_position_ok, acc, eph)
        self.global_pos.update(t, status.global_position_ok, acc, eph)
        events: list[tuple[int, str]] = []
        if not status.unhealthy and not self._told:  # healthy, as before (the common case: nothing to tell)
            self._gps_fused = True
            self._eph_warned = False
            return events
        unhealthy = frozenset(status.unhealthy)
        if unhealthy != self._told:
            for sensor, fault in sorted(unhealthy - self._told, key=_order):
                severity = SEV_CRITICAL if sensor in CRITICAL_SENSORS else SEV_WARNING
                events.append((severity, f"{SENSOR_WORDS[sensor]}: {FAULT_WORDS[fault]}"))
            for sensor in sorted({s for s, _ in self._told} - {s for s, _ in unhealthy}, key=lambda s: s.value):
                events.append((SEV_INFO, f"{SENSOR_WORDS[sensor]}: healthy again"))
            self._told = unhealthy
        gps_fused = not any(s is Sensor.GPS for s, _ in unhealthy)
        if armed and gps_fused != self._gps_fused:  # PX4's words (estimatorCheck.cpp)
            events.append((SEV_INFO, "GNSS data fusion started") if gps_fused
                          else (SEV_WARNING, "GNSS data fusion stopped"))
        self._gps_fused = gps_fused
        if not gps_fused:  # dead reckoning: warn once before the position is lost
            lost_at = LOST_GAIN * eph
            warn_at = max(WARN_FRACTION * lost_at, max(lost_at - WARN_MARGIN_M, 0.0))
            if armed and not self._eph_warned and self.local_pos.valid and acc > warn_at:
                events.append((SEV_CRITICAL, "Estimated position error is approaching the failsafe threshold"))
                self._eph_warned = True
        else:
            self._eph_warned = False
        return events


def _order(item: tuple[Sensor, SensorFault]) -> str:
    return item[0].value + item[1].value
