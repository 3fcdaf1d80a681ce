"""What a state estimator says about itself beside its state: the health that the commander, the failsafes and
MAVLink (ESTIMATOR_STATUS, SYS_STATUS, the MAVSDK health flags) read. Pure data."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from fc.contracts.mav import mav


class EstimatorKind(enum.Enum):
    """Which state the fc flies on (`--estimator`, the result JSON's `estimator`)."""

    EKF = "ekf"  # the onboard estimator on HIL_SENSOR + HIL_GPS
    TRUTH = "truth"  # the simulator's HIL_STATE_QUATERNION


class Sensor(enum.Enum):
    """A sensor the estimator reads; each maps to its SYS_STATUS bit (SENSOR_BITS)."""

    GYRO = "gyro"
    ACCEL = "accel"
    MAG = "mag"
    BARO = "baro"
    GPS = "gps"


SENSOR_BITS: dict[Sensor, int] = {
    Sensor.GYRO: mav.MAV_SYS_STATUS_SENSOR_3D_GYRO,
    Sensor.ACCEL: mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
    Sensor.MAG: mav.MAV_SYS_STATUS_SENSOR_3D_MAG,
    Sensor.BARO: mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
    Sensor.GPS: mav.MAV_SYS_STATUS_SENSOR_GPS,
}


class SensorFault(enum.Enum):
    """Why a sensor is judged unhealthy (counted, told once as a STATUSTEXT)."""

    NON_FINITE = "non_finite"  # a NaN or Inf sample
    STUCK = "stuck"  # PX4's stale data: the same values bit for bit for over 100 values in a row (a sensor seen noisy)
    TIMEOUT = "timeout"  # no sample for longer than its timeout (GPS loss)
    REJECTED = "rejected"  # its innovations fail the gate for longer than the reset time (a glitch, a disturbed mag)


@dataclass(frozen=True, slots=True)
class EstimatorStatus:
    """One estimator's health at `t_s` (its latest update).

    `flags` holds ESTIMATOR_STATUS_FLAGS bits (mav.ESTIMATOR_ATTITUDE, ...); the ratios are the innovation test
    ratios of ESTIMATOR_STATUS (innovation^2 / (gate^2 * innovation variance): above 1 the measurement is rejected);
    the accuracies are 1-sigma [m]. `unhealthy` maps each unhealthy sensor to why.
    """

    t_s: float
    kind: EstimatorKind
    flags: int
    vel_ratio: float = 0.0
    pos_horiz_ratio: float = 0.0
    pos_vert_ratio: float = 0.0
    mag_ratio: float = 0.0
    pos_horiz_accuracy_m: float = 0.0
    pos_vert_accuracy_m: float = 0.0
    unhealthy: tuple[tuple[Sensor, SensorFault], ...] = ()
    rejected: tuple[tuple[Sensor, int], ...] = ()  # measurements rejected by the gate so far, per sensor

    @property
    def attitude_ok(self) -> bool:
        return bool(self.flags & mav.ESTIMATOR_ATTITUDE)

    @property
    def local_position_ok(self) -> bool:
        """Horizontal and vertical position and velocity good enough to fly on (PX4's local position valid)."""
        need = mav.ESTIMATOR_POS_HORIZ_REL | mav.ESTIMATOR_VELOCITY_HORIZ | mav.ESTIMATOR_POS_VERT_ABS
        return self.flags & need == need and not self.flags & mav.ESTIMATOR_ACCEL_ERROR

    @property
    def global_position_ok(self) -> bool:
        return self.local_position_ok and bool(self.flags & mav.ESTIMATOR_POS_HORIZ_ABS)


TRUTH_FLAGS = (mav.ESTIMATOR_ATTITUDE | mav.ESTIMATOR_VELOCITY_HORIZ | mav.ESTIMATOR_VELOCITY_VERT
               | mav.ESTIMATOR_POS_HORIZ_REL | mav.ESTIMATOR_POS_HORIZ_ABS | mav.ESTIMATOR_POS_VERT_ABS
               | mav.ESTIMATOR_PRED_POS_HORIZ_REL | mav.ESTIMATOR_PRED_POS_HORIZ_ABS)
# the EKF's flags (fc.estimation.ekf; typed here, the dialect is untyped): valid, with the horizontal solution, glitch
EKF_FLAGS_VALID: int = mav.ESTIMATOR_ATTITUDE | mav.ESTIMATOR_VELOCITY_VERT | mav.ESTIMATOR_POS_VERT_ABS
EKF_FLAGS_HORIZ: int = (mav.ESTIMATOR_VELOCITY_HORIZ | mav.ESTIMATOR_POS_HORIZ_REL | mav.ESTIMATOR_POS_HORIZ_ABS
                        | mav.ESTIMATOR_PRED_POS_HORIZ_REL | mav.ESTIMATOR_PRED_POS_HORIZ_ABS)
EKF_FLAG_GPS_GLITCH: int = mav.ESTIMATOR_GPS_GLITCH


def truth_status(t_s: float) -> EstimatorStatus:
    """The truth estimator's status with a state: every solution good, exact."""
    return EstimatorStatus(t_s, EstimatorKind.TRUTH, TRUTH_FLAGS)


NO_STATUS = EstimatorStatus(-math.inf, EstimatorKind.TRUTH, 0)  # before any state
