"""The onboard state estimator: an error-state (multiplicative) EKF on HIL_SENSOR and HIL_GPS alone. Pure.

The design of PX4's EKF2, cut to what a quadrotor in SITL needs:

- Nominal state: attitude q (FRD -> NED), velocity NED, position NED about the home origin, gyro bias FRD,
  accelerometer bias FRD. It is integrated at the IMU rate on every HIL_SENSOR (`update_sensor`), with the
  bias-corrected delta angle and delta velocity (cheap: plain floats).
- Output predictor (PX4's, without a delay horizon: SITL's sensors have none): the state the controller reads is
  a second copy of the nominal state, integrated with the same IMU deltas, that tracks the filter's state with
  first-order gains (time constants EKF2_TAU_VEL for velocity, EKF2_TAU_POS for position, OUTPUT_ATT_TAU_S for
  attitude). The motion passes through at the IMU rate; the filter's corrections, steps at the filter rate, reach
  the output smoothed, so the controller does not chase them (sliding-mode control's chattering under measurement
  noise). The taus default to 0 (off: the output is the filter's state); README.md says why. The body rates it reads
  are the bias-corrected gyro through a second-order Butterworth low-pass at IMU_GYRO_CUTOFF (PX4's
  vehicle_angular_velocity; on by default).
- Error state (15): attitude error dtheta (a rotation vector in NED: q_true = exp(dtheta) * q), velocity,
  position, gyro bias, accelerometer bias. Its covariance P is predicted at `filter_rate_hz` (100 Hz, PX4's
  EKF2_PREDICT_US) on the IMU data accumulated over the cycle, with PX4's process noise convention
  (variance (noise * dt)^2 per step), then the measurements are fused as sequential scalar updates:
  barometric height (every cycle), magnetic heading (every cycle, yaw only as PX4's heading fusion: the
  measured heading is the field derotated by the estimated tilt, so a disturbed field can only move the
  heading), GPS horizontal position (lag-compensated to the cycle time) and 3D velocity (at the GPS rate).
- Each measurement is gated by its chi-square test ratio innovation^2 / (gate^2 * S), gate in standard
  deviations (EKF2_*_GATE): above 1 it is rejected and counted per `Sensor`; GPS velocity is rejected as a
  vector and GPS position as a horizontal pair when any component fails (PX4).
- P is kept symmetric and positive: P - K (H P) per update, then symmetrised and its diagonal bounded
  (PX4's forceSymmetry and variance constraints).
- The covariance maths is plain floats, compiled with mypyc (fc.platform.accel), on a flat row-major 15 x 15
  `librt.vecs.vec[float]` (mypyc's unboxed float array: a list would box every float it stores): the
  prediction F P F^T + Q exploits the sparsity of F = I + A (A has 30 entries) as two passes of F's rows
  (F (F P)^T, O(n^2) each), each fusion is a scalar update with a one-entry H (O(n^2)). The same equations as
  the dense matrices (the covariance equal to them to float rounding). `P` gives it as a 15 x 15 numpy array
  (a copy) for inspection.
- Alignment on the ground: `align_s` of still IMU samples give the tilt (mean specific force) and the heading
  (mean magnetic field derotated by the tilt, plus the declination); the first GPS fix gives the horizontal
  position, the barometer the height. The filter then converges `valid_s` with GPS before its state is valid:
  `state()` is None and `status()` has no solution flags until then.

Bad input never raises: a non-finite or out-of-range sample (or a GPS sample off the globe or off the IMU's
clock) is counted and skipped (`bad_samples`), a GPS sample without a 3D fix is ignored; a non-finite filter
state (it cannot happen with bounded input, but never fly on one) restarts the alignment.
"""

from __future__ import annotations

import enum
import logging
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Final

from librt.vecs import vec

from fc.contracts.estimator_status import (
    EKF_FLAG_GPS_GLITCH,
    EKF_FLAGS_HORIZ,
    EKF_FLAGS_VALID,
    EstimatorKind,
    EstimatorStatus,
    Sensor,
    SensorFault,
)
from fc.contracts.geometry import EARTH_RADIUS_M
from fc.contracts.hil_numbers import (
    HIL_SENSOR_UPDATED_PRESSURE_ALT,
    HIL_SENSOR_UPDATED_XMAG,
)
from fc.contracts.types import G_M_S2, Quat, Vec3, VehicleState
from fc.estimation.config import EkfConfig
from fc.estimation.estimator import HomeOrigin

if TYPE_CHECKING:
    import numpy as np

log = logging.getLogger(__name__)

# Final: compiled, mypyc inlines them (a plain module global is a dictionary look-up and a boxed value)
N_STATES: Final = 15
ATT: Final = 0  # first index of each error-state block
VEL: Final = 3
POS: Final = 6
GB: Final = 9
AB: Final = 12
_POS_N: Final = POS
_POS_E: Final = POS + 1
_POS_D: Final = POS + 2

# alignment: the vehicle counts as still while every sample is within these
STILL_GYRO_RAD_S: Final = 0.1
STILL_ACC_ERR_M_S2: Final = 1.0  # | |f| - g |
# initial standard deviations (PX4: EKF2_GBIAS_INIT 0.1 rad/s, EKF2_ABIAS_INIT 0.2 m/s^2, ours 0.1)
INIT_TILT_SD_RAD: Final = 0.002  # beyond the accelerometer bias (the mean of align_s of samples)
INIT_YAW_SD_RAD: Final = 0.05  # beyond the tilt's share
INIT_VEL_SD_M_S: Final = 0.5
INIT_GBIAS_SD_RAD_S: Final = 0.1
INIT_ABIAS_SD_M_S2: Final = 0.1
# bounds on the variances (PX4 constrains them likewise); the floors keep P positive definite
_VAR_MIN: Final[tuple[float, ...]] = (1e-9,) * 3 + (1e-6,) * 3 + (1e-6,) * 3 + (1e-12,) * 3 + (1e-10,) * 3
_VAR_MAX: Final[tuple[float, ...]] = (1.0,) * 3 + (1e6,) * 3 + (1e6,) * 3 + (1e-2,) * 3 + (1.0,) * 3
_NN: Final = N_STATES * N_STATES  # P's entries, row-major: P[i, j] is _P[i * N_STATES + j]
# physical bounds of a sample: beyond them it is bad data, counted and skipped (the accelerometer's allows a
# touchdown's deceleration over a 2 ms sample; the gyro's is the truth estimator's MAX_RATE_RAD_S)
MAX_ACC_M_S2: Final = 2000.0
MAX_RATE_RAD_S: Final = 100.0
MAX_MAG_GAUSS: Final = 10.0
# AMSL, as the truth estimator's ALT_RANGE_M (also bounds the GPS altitude)
BARO_ALT_MIN_M: Final = -1000.0
BARO_ALT_MAX_M: Final = 30000.0
MAX_GPS_AGE_S: Final = 1.0  # a GPS sample more than this from the IMU's time is off the clock
_LAT_E7: Final = 900_000_000
_LON_E7: Final = 1_800_000_000
RESET_VEL_S: Final = 1.0  # GPS velocity rejected this long: the velocity is reset to it (PX4 resets likewise)
RESET_BARO_S: Final = 1.0  # baro height rejected this long: the height is reset to it (GPS height: likewise)
BARO_TOUT_S: Final = 0.5  # no baro height this long (stale, invalid or absent): GPS height is fused instead (PX4)
GPS_HGT_NOISE_GAIN: Final = 1.5  # GPS height noise = this times EKF2_GPS_P_NOISE (PX4's vertical GPS noise)
MAX_DT_S: Final = 0.02  # an IMU interval longer than this (a stall) is integrated as this
# PX4's accelerometer bias observability (EKF2 covariance.cpp): a body axis's bias is learned only while the axis is
# within about 37 deg of the vertical (|R(2, axis)| > 0.8): the horizontal biases of a level vehicle are not learned
ABIAS_OBS_MIN_COS: Final = 0.8
_DEG_E7_TO_RAD: Final = math.pi / 180.0 * 1e-7
# PX4's stale-data test (src/lib/sensor/DataValidator, ERROR_FLAG_STALE_DATA): more than VALUE_EQUAL_COUNT_DEFAULT
# equal values in a row, counted over the sensor's axes, and the sensor is stale
STALE_VALUE_COUNT: Final = 100
# the output predictor's attitude tracking time constant (PX4 has no parameter for it; its gain works out at tens of
# ms): the heading and tilt corrections are small, and a longer one only adds error (S1: 1.03 deg RMS at 0.025 s,
# 1.12 at 0.25 s) without lowering the control's total variation (the same to 2 %)
OUTPUT_ATT_TAU_S: Final = 0.05  # > any IMU interval integrated (MAX_DT_S)


class StaleCheck:
    """PX4's DataValidator stale-data test on one sensor: a sample whose every value equals the last sample's
    (bit for bit) extends the run, any other resets it; stale while the run exceeds STALE_VALUE_COUNT values over
    the sensor's `n_values` axes (PX4 counts the axes together: 34 samples of a 3-axis sensor, 101 of the baro).

    PX4 assumes a real sensor's noise: an ideal, noise-free sensor repeats itself bit for bit while the vehicle is
    still or moves without turning, and PX4 would call it stale. So the test holds only for a sensor seen noisy:
    one that changed in most of its samples while the vehicle was still (the alignment, `learn`); an ideal sensor
    (the sim's --no-noise) is never judged stuck, since nothing in its data tells it from a stuck one.
    """

    def __init__(self, n_values: int) -> None:
        self.limit = STALE_VALUE_COUNT // n_values + 1  # equal samples in a row: stale (n_values * limit > 100)
        self.v0 = math.nan
        self.v1 = math.nan
        self.v2 = math.nan
        self.run = 0  # samples in a row equal to the one before
        self.noisy = False  # seen noisy while still: the test holds
        self.stale = False
        self.still_changed = 0  # samples while still (this alignment) that changed, and that did not
        self.still_same = 0

    def put(self, a: float, b: float, c: float) -> bool:
        """One sample's values (a 1- or 2-value sensor pads with zeros); whether the sensor is stale now."""
        if a == self.v0 and b == self.v1 and c == self.v2:
            run = self.run + 1
            self.run = run
            if run >= self.limit and self.noisy:
                if not self.stale:
                    log.warning("ekf: a sensor repeated its value %d times: stale", run)
                self.stale = True
        else:  # one assignment each (compiled, a tuple assignment would box the floats)
            self.v0 = a
            self.v1 = b
            self.v2 = c
            self.run = 0
            self.stale = False
        return self.stale

    def learn(self) -> None:
        """The last sample came while the vehicle was still (aligning): count whether it changed."""
        if self.run == 0:
            self.still_changed += 1
        else:
            self.still_same += 1

    def end_learning(self) -> None:
        """The alignment is done: noisy if the sensor changed in most of its still samples (once noisy, it stays)."""
        if self.still_changed > self.still_same:
            self.noisy = True
        self.still_changed = self.still_same = 0

    def forget(self) -> None:
        """A new sensor (a new sim connection): learn again."""
        self.noisy = self.stale = False
        self.run = self.still_changed = self.still_same = 0
        self.v0 = self.v1 = self.v2 = math.nan


class Phase(enum.Enum):
    """Where the filter is in its life."""

    ALIGNING = "aligning"  # collecting still samples (and waiting for a GPS fix)
    CONVERGING = "converging"  # running, not yet valid
    RUNNING = "running"  # valid: the state is flown on


def _quat_mul(a: Quat, b: Quat) -> Quat:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def _quat_exp(rx: float, ry: float, rz: float) -> Quat:
    """The unit quaternion of the rotation vector (rx, ry, rz) [rad]."""
    a2 = rx * rx + ry * ry + rz * rz
    if a2 < 1e-12:
        return (1.0 - a2 / 8.0, 0.5 * rx, 0.5 * ry, 0.5 * rz)
    a = math.sqrt(a2)
    s = math.sin(0.5 * a) / a
    return (math.cos(0.5 * a), s * rx, s * ry, s * rz)


def _normalised(q: Quat) -> Quat:
    w, x, y, z = q
    k = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    return (w * k, x * k, y * k, z * k)


def _rot(q: Quat) -> tuple[float, float, float, float, float, float, float, float, float]:
    """R(q) (FRD -> NED) row by row."""
    w, x, y, z = q
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _f_rows_transposed(P: vec[float], out: vec[float], mr: list[float], dvn: float, dve: float, dvd: float,
                       dt: float) -> None:
    """(F P)^T for F = I + A of the cycle (mr = -R dt row-major, dv_ned the cycle's delta velocity): each row
    of F P is P's row plus A's few entries times P's rows (A: 3 per attitude row, 5 per velocity row, 1 per
    position row). Row-major, into `out` (every entry written; not P)."""
    n = N_STATES
    for j in range(n):  # column j of F P, written as row j of the result
        p_att0, p_att1, p_att2 = P[ATT * n + j], P[(ATT + 1) * n + j], P[(ATT + 2) * n + j]
        p_gb0, p_gb1, p_gb2 = P[GB * n + j], P[(GB + 1) * n + j], P[(GB + 2) * n + j]
        p_ab0, p_ab1, p_ab2 = P[AB * n + j], P[(AB + 1) * n + j], P[(AB + 2) * n + j]
        p_v0, p_v1, p_v2 = P[VEL * n + j], P[(VEL + 1) * n + j], P[(VEL + 2) * n + j]
        row = j * n
        out[row + ATT] = p_att0 + (mr[0] * p_gb0 + mr[1] * p_gb1 + mr[2] * p_gb2)
        out[row + ATT + 1] = p_att1 + (mr[3] * p_gb0 + mr[4] * p_gb1 + mr[5] * p_gb2)
        out[row + ATT + 2] = p_att2 + (mr[6] * p_gb0 + mr[7] * p_gb1 + mr[8] * p_gb2)
        out[row + VEL] = p_v0 + (dvd * p_att1 - dve * p_att2) + (mr[0] * p_ab0 + mr[1] * p_ab1 + mr[2] * p_ab2)
        out[row + VEL + 1] = p_v1 + (dvn * p_att2 - dvd * p_att0) + (mr[3] * p_ab0 + mr[4] * p_ab1 + mr[5] * p_ab2)
        out[row + VEL + 2] = p_v2 + (dve * p_att0 - dvn * p_att1) + (mr[6] * p_ab0 + mr[7] * p_ab1 + mr[8] * p_ab2)
        out[row + POS] = P[POS * n + j] + dt * p_v0
        out[row + POS + 1] = P[(POS + 1) * n + j] + dt * p_v1
        out[row + POS + 2] = P[(POS + 2) * n + j] + dt * p_v2
        for i in range(GB, n):
            out[row + i] = P[i * n + j]


def _update(P: vec[float], pht: vec[float], dx: vec[float], i: int, s: float, y: float) -> None:
    """The scalar update of a direct measurement of state i (H = e_i), innovation y, variance s:
    K = P[:, i] / s, dx += K y, P -= K (H P) (in place; pht: room for P's column i). P - K (H P) is symmetric:
    its upper triangle is computed and mirrored (half the work; P leaves symmetric)."""
    n = N_STATES
    for a in range(n):
        pht[a] = P[a * n + i]
    for a in range(n):
        k = pht[a] / s
        dx[a] = dx[a] + k * y
        row = a * n
        for b in range(a, n):
            v = P[row + b] - k * pht[b]
            P[row + b] = v
            P[b * n + a] = v


def _symmetrise_and_bound(P: vec[float]) -> float:
    """P <- (P + P^T) / 2 with its diagonal bounded to [_VAR_MIN, _VAR_MAX] (in place); the sum of P's entries
    (non-finite if any entry is)."""
    n = N_STATES
    total = 0.0
    for i in range(n):
        d = P[i * n + i]
        if d < _VAR_MIN[i]:
            d = _VAR_MIN[i]
        elif d > _VAR_MAX[i]:
            d = _VAR_MAX[i]
        P[i * n + i] = d
        total += d
        for j in range(i + 1, n):
            v = (P[i * n + j] + P[j * n + i]) * 0.5
            P[i * n + j] = v
            P[j * n + i] = v
            total += v + v
    return total


def _propagate(q0: Quat, v: list[float], p: list[float], wx: float, wy: float, wz: float, fx: float, fy: float,
               fz: float, dt: float) -> tuple[Quat, float, float, float]:
    """One IMU interval of the strapdown equations: the attitude after the delta angle (returned), the velocity
    and position `v`, `p` (NED, updated in place) after the specific force rotated with the mid-interval attitude,
    plus gravity; also returns the specific-force delta velocity in NED."""
    q = _normalised(_quat_mul(q0, _quat_exp(wx * dt, wy * dt, wz * dt)))
    w, x, y, z = q0[0] + q[0], q0[1] + q[1], q0[2] + q[2], q0[3] + q[3]
    k = 1.0 / (w * w + x * x + y * y + z * z)
    r00, r01, r02 = 1.0 - 2.0 * k * (y * y + z * z), 2.0 * k * (x * y - w * z), 2.0 * k * (x * z + w * y)
    r10, r11, r12 = 2.0 * k * (x * y + w * z), 1.0 - 2.0 * k * (x * x + z * z), 2.0 * k * (y * z - w * x)
    r20, r21, r22 = 2.0 * k * (x * z - w * y), 2.0 * k * (y * z + w * x), 1.0 - 2.0 * k * (x * x + y * y)
    dvn = (r00 * fx + r01 * fy + r02 * fz) * dt
    dve = (r10 * fx + r11 * fy + r12 * fz) * dt
    dvd = (r20 * fx + r21 * fy + r22 * fz) * dt
    vn, ve, vd = v[0] + dvn, v[1] + dve, v[2] + dvd + G_M_S2 * dt
    p[0] = p[0] + 0.5 * (v[0] + vn) * dt
    p[1] = p[1] + 0.5 * (v[1] + ve) * dt
    p[2] = p[2] + 0.5 * (v[2] + vd) * dt
    v[0], v[1], v[2] = vn, ve, vd
    return q, dvn, dve, dvd


def _track(out: list[float], target: list[float], tau_s: float, dt: float) -> None:
    """One first-order step of the vector `out` towards `target` over dt (gain dt / tau; a tau of at most dt
    copies it)."""
    if tau_s > dt:
        g = dt / tau_s
        out[0] = out[0] + g * (target[0] - out[0])
        out[1] = out[1] + g * (target[1] - out[1])
        out[2] = out[2] + g * (target[2] - out[2])
    else:
        out[0], out[1], out[2] = target[0], target[1], target[2]


class GyroLowPass:
    """PX4's LowPassFilter2p on the three body rates: a second-order Butterworth at `cutoff_hz` for samples at
    `rate_hz`, direct form II, started at steady state on its first sample; off (the input passes) for a cutoff
    of 0 or at least half the rate."""

    __slots__ = ("_a1", "_a2", "_b0", "_b1", "_b2", "_d", "on", "_started")

    def __init__(self, rate_hz: float, cutoff_hz: float) -> None:
        self.on = 0.0 < cutoff_hz < 0.5 * rate_hz
        self._b0 = self._b1 = self._b2 = self._a1 = self._a2 = 0.0
        if self.on:
            ohm = math.tan(math.pi * cutoff_hz / rate_hz)
            c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
            self._b0 = ohm * ohm / c
            self._b1 = 2.0 * self._b0
            self._b2 = self._b0
            self._a1 = 2.0 * (ohm * ohm - 1.0) / c
            self._a2 = (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c
        self._d: list[float] = [0.0] * 6  # (delay 1, delay 2) per axis
        self._started = False

    def restart(self) -> None:
        self._started = False

    def apply(self, x: float, y: float, z: float) -> Vec3:
        if not self.on:
            return x, y, z
        d = self._d
        b0, b1, b2, a1, a2 = self._b0, self._b1, self._b2, self._a1, self._a2
        if not self._started:
            self._started = True
            g = 1.0 / (b0 + b1 + b2)
            d[0] = d[1] = x * g
            d[2] = d[3] = y * g
            d[4] = d[5] = z * g
        d0 = x - d[0] * a1 - d[1] * a2
        ox = d0 * b0 + d[0] * b1 + d[1] * b2
        d[1], d[0] = d[0], d0
        d0 = y - d[2] * a1 - d[3] * a2
        oy = d0 * b0 + d[2] * b1 + d[3] * b2
        d[3], d[2] = d[2], d0
        d0 = z - d[4] * a1 - d[5] * a2
        oz = d0 * b0 + d[4] * b1 + d[5] * b2
        d[5], d[4] = d[4], d0
        return ox, oy, oz


class Ekf:
    """The error-state EKF: `update_sensor` per HIL_SENSOR, `update_gps` per HIL_GPS; `state()`, `status()`."""

    def __init__(self, cfg: EkfConfig, home: HomeOrigin, imu_rate_hz: float = 500.0) -> None:
        self.cfg = cfg
        self._home = home
        self._lat0 = math.radians(home.lat_deg)
        self._lon0 = math.radians(home.lon_deg)
        self._cos_lat0 = math.cos(self._lat0)
        self._decl = math.radians(cfg.mag_decl_deg)
        self._cycle_s = 1.0 / cfg.filter_rate_hz
        self._nominal_dt_s = 1.0 / imu_rate_hz
        self._imu_rate_hz = imu_rate_hz
        self._gyro_lpf = GyroLowPass(imu_rate_hz, cfg.gyro_cutoff_hz)
        self.rejected: dict[Sensor, int] = dict.fromkeys(Sensor, 0)  # measurements failing their gate
        self.fused: dict[Sensor, int] = dict.fromkeys(Sensor, 0)  # measurements fused
        self.bad_samples: dict[Sensor, int] = dict.fromkeys(Sensor, 0)  # non-finite samples skipped
        self._last_bad: dict[Sensor, float] = dict.fromkeys(Sensor, -math.inf)  # sim time of the last one
        self.restarts = 0
        self.resets: dict[Sensor, int] = dict.fromkeys(Sensor, 0)  # states reset to a measurement rejected too long
        self.cycles = 0  # filter cycles run (each one a new status; also while the IMU's samples are dropped)
        self._t_us = -1
        # PX4's stale-data test per sensor (StaleCheck); GPS: position and velocity
        self._st_gyro = StaleCheck(3)
        self._st_acc = StaleCheck(3)
        self._st_mag = StaleCheck(3)
        self._st_baro = StaleCheck(1)
        self._st_gps = StaleCheck(6)
        self._gps_vel_last: tuple[int, int, int] = (0, 0, 0)
        self._stale_checks: tuple[tuple[Sensor, StaleCheck], ...] = (
            (Sensor.GYRO, self._st_gyro), (Sensor.ACCEL, self._st_acc), (Sensor.MAG, self._st_mag),
            (Sensor.BARO, self._st_baro), (Sensor.GPS, self._st_gps))
        self.stuck_samples: dict[Sensor, int] = dict.fromkeys(Sensor, 0)  # samples not used: their sensor was stale
        self._reset()

    # ------------------------------------------------------------------ life cycle
    def _reset(self) -> None:
        self.phase = Phase.ALIGNING
        self._align_n = 0
        self._align_t0_s = math.nan
        self._acc_sum = [0.0, 0.0, 0.0]
        self._mag_sum = [0.0, 0.0, 0.0]
        self._baro_sum = 0.0
        self._baro_n = 0
        self._gps: tuple[float, float, float, float, float, float, float] | None = None  # t, pn, pe, pd, vn, ve, vd
        self._gps_new = False
        self._v_at_gps: Vec3 = (0.0, 0.0, 0.0)  # the velocity estimate when the GPS sample came
        self._t_gps_s = -math.inf  # last GPS sample [s sim]
        self._t_gps_fused_s = -math.inf  # last GPS position fused
        self._t_vel_fused_s = -math.inf  # last GPS velocity fused
        self._t_baro_fused_s = -math.inf  # last baro height fused
        self._t_baro_s = -math.inf  # last baro sample taken (none for BARO_TOUT_S: the height is GPS's)
        self._t_hgt_gps_fused_s = -math.inf  # last GPS height fused (while the baro is out)
        self._drop_acc_s = 0.0  # IMU time dropped (non-finite or stale samples) since the last status cycle
        self._t_valid_s = math.inf
        self.q: Quat = (1.0, 0.0, 0.0, 0.0)
        self.v: list[float] = [0.0, 0.0, 0.0]
        self.p: list[float] = [0.0, 0.0, 0.0]
        self.bg: list[float] = [0.0, 0.0, 0.0]
        self.ba: list[float] = [0.0, 0.0, 0.0]
        self.w: Vec3 = (0.0, 0.0, 0.0)
        self._f: Vec3 = (0.0, 0.0, 0.0)  # the bias-corrected specific force of the latest sample [m/s^2]
        # the output predictor's state (what `state()` gives) and the low-passed body rates
        self._oq: Quat = (1.0, 0.0, 0.0, 0.0)
        self._ov: list[float] = [0.0, 0.0, 0.0]
        self._op: list[float] = [0.0, 0.0, 0.0]
        self._ow: Vec3 = (0.0, 0.0, 0.0)
        self._gyro_lpf.restart()
        self._P: vec[float] = vec[float]([0.0] * _NN)  # the covariance, row-major (symmetric after each cycle)
        self._tmp: vec[float] = vec[float]([0.0] * _NN)  # the prediction's intermediate (F P)^T
        self._col: vec[float] = vec[float]([0.0] * N_STATES)  # a fusion's P H^T
        self._q_dt = math.nan  # the cycle time the process noise diagonal was made for
        self._q_diag: list[float] = [0.0] * N_STATES
        self._pending_zero: list[int] = []  # states reset this cycle (their share of dx dropped)
        self._ab_inhibit = [False, False, False]  # accelerometer bias axes not learned (PX4's observability test)
        self._ab_var_kept = [0.0, 0.0, 0.0]  # their variance when inhibited, given back when learned again
        self._dv_ned = [0.0, 0.0, 0.0]  # specific-force delta velocity accumulated over the cycle, NED
        self._cycle_acc_s = 0.0
        self._mag: Vec3 | None = None
        self._baro_d_m = math.nan
        self.vel_ratio = self.pos_horiz_ratio = self.pos_vert_ratio = self.mag_ratio = 0.0
        self._gps_glitch = False
        self._t_s = math.nan
        self._t_seen_s = math.nan  # the latest IMU sample's time, used or dropped (the status's time)

    def configure(self, cfg: EkfConfig) -> None:
        """Adopt new noise and gate settings (a PARAM_SET of an EKF2_* parameter), from the next filter cycle on;
        the filter rate is fixed at construction (EKF2_FILTER_HZ is read-only)."""
        if cfg.gyro_cutoff_hz != self.cfg.gyro_cutoff_hz:
            self._gyro_lpf = GyroLowPass(self._imu_rate_hz, cfg.gyro_cutoff_hz)  # starts on the next sample
        self.cfg = cfg
        self._decl = math.radians(cfg.mag_decl_deg)
        self._q_dt = math.nan  # the process noise diagonal is made again

    @property
    def t_s(self) -> float:
        """Sim time of the latest IMU sample taken [s]."""
        return self._t_s

    @property
    def t_us(self) -> int:
        """Sim time of the latest IMU sample taken [us] (-1: none yet); a dropped sample leaves it."""
        return self._t_us

    @property
    def valid(self) -> bool:
        return self.phase is Phase.RUNNING

    @property
    def P(self) -> np.ndarray:
        """The error-state covariance as a 15 x 15 array (a copy; for inspection and tests)."""
        import numpy as np

        return np.array(list(self._P), dtype=np.float64).reshape(N_STATES, N_STATES)

    def reset(self) -> None:
        """Forget everything but the counters (a new sim connection): align again, and learn the sensors' noise
        again (the new sim's may be ideal)."""
        self._t_us = -1
        for _, chk in self._stale_checks:
            chk.forget()
        self._reset()

    # ------------------------------------------------------------------ inputs
    def update_sensor_fields(self, f: tuple) -> None:
        """One HIL_SENSOR from its decoded fields (fc.contracts.hil_codec, fieldnames order)."""
        time_usec: int = f[0]
        ax: float = f[1]
        ay: float = f[2]
        az: float = f[3]
        gx: float = f[4]
        gy: float = f[5]
        gz: float = f[6]
        flags: int = f[14]
        mag: Vec3 | None = None
        if flags & HIL_SENSOR_UPDATED_XMAG:
            mx: float = f[7]
            my: float = f[8]
            mz: float = f[9]
            mag = (mx, my, mz)
        baro = math.nan
        if flags & HIL_SENSOR_UPDATED_PRESSURE_ALT:
            baro_f: float = f[12]
            baro = baro_f
        self.update_sensor(time_usec, (ax, ay, az), (gx, gy, gz), mag, baro)

    def update_gps_fields(self, f: tuple) -> None:
        """One HIL_GPS from its decoded fields (fc.contracts.hil_codec, fieldnames order)."""
        time_usec: int = f[0]
        fix_type: int = f[1]
        lat_e7: int = f[2]
        lon_e7: int = f[3]
        alt_mm: int = f[4]
        vn: int = f[8]
        ve: int = f[9]
        vd: int = f[10]
        self.update_gps(time_usec, fix_type, lat_e7, lon_e7, alt_mm, (vn, ve, vd))

    def update_gps(self, time_usec: int, fix_type: int, lat_e7: int, lon_e7: int, alt_mm: int,
                   v_cm_s: tuple[int, int, int]) -> None:
        """One GPS sample (HIL_GPS units); fused at the next filter cycle. No 3D fix: ignored."""
        if fix_type < 3:
            return
        t = time_usec * 1e-6
        pn = (lat_e7 * _DEG_E7_TO_RAD - self._lat0) * EARTH_RADIUS_M
        pe = (lon_e7 * _DEG_E7_TO_RAD - self._lon0) * EARTH_RADIUS_M * self._cos_lat0
        pd = self._home.alt_m - alt_mm * 1e-3
        vals = (t, pn, pe, pd, v_cm_s[0] * 0.01, v_cm_s[1] * 0.01, v_cm_s[2] * 0.01)
        last = self._t_seen_s  # the IMU's clock (it runs on while its samples are dropped)
        if not (-_LAT_E7 <= lat_e7 <= _LAT_E7 and -_LON_E7 <= lon_e7 <= _LON_E7
                and BARO_ALT_MIN_M < alt_mm * 1e-3 < BARO_ALT_MAX_M
                and (last != last or abs(t - last) <= MAX_GPS_AGE_S)):
            self._bad(Sensor.GPS, t)  # off the globe, or off the IMU's clock (its lag would be carried over)
            return
        self._t_gps_s = t
        chk = self._st_gps
        vel = (v_cm_s[0], v_cm_s[1], v_cm_s[2])
        if vel != self._gps_vel_last:
            self._gps_vel_last = vel
            chk.v0 = math.nan  # a new velocity: the fix changed
        if chk.put(float(lat_e7), float(lon_e7), float(alt_mm)):
            self.stuck_samples[Sensor.GPS] = self.stuck_samples[Sensor.GPS] + 1
            return  # stale: not fused (a GPS loss to the filter; the samples still come)
        if self.phase is Phase.ALIGNING and self._align_n > 0:
            chk.learn()
        self._gps = vals
        self._gps_new = True
        v = self.v
        self._v_at_gps = (v[0], v[1], v[2])  # the estimate at the sample's time (the IMU's last): its innovation's

    def update_sensor(self, time_usec: int, acc_frd: Vec3, gyro_frd: Vec3, mag_frd: Vec3 | None,
                      baro_alt_m: float) -> None:
        """One IMU sample (specific force [m/s^2], body rates [rad/s], field [Gauss] or None, pressure
        altitude AMSL [m] or NaN): integrate the nominal state; every filter cycle, predict P and fuse."""
        t = time_usec * 1e-6
        # a comparison with NaN is false: non-finite values fail these bounds too
        ma, mw = MAX_ACC_M_S2, MAX_RATE_RAD_S
        if not (-ma < acc_frd[0] < ma and -ma < acc_frd[1] < ma and -ma < acc_frd[2] < ma):
            self._bad(Sensor.ACCEL, t)
            self._drop_imu(t)
            return
        if not (-mw < gyro_frd[0] < mw and -mw < gyro_frd[1] < mw and -mw < gyro_frd[2] < mw):
            self._bad(Sensor.GYRO, t)
            self._drop_imu(t)
            return
        mm = MAX_MAG_GAUSS
        if mag_frd is not None and not (-mm < mag_frd[0] < mm and -mm < mag_frd[1] < mm and -mm < mag_frd[2] < mm):
            self._bad(Sensor.MAG, t)
            mag_frd = None
        if not BARO_ALT_MIN_M < baro_alt_m < BARO_ALT_MAX_M:
            if not math.isnan(baro_alt_m):  # NaN: no baro in this sample (not marked updated)
                self._bad(Sensor.BARO, t)
            baro_alt_m = math.nan
        last = self._t_us
        dt = (time_usec - last) * 1e-6 if last >= 0 else self._nominal_dt_s
        if not dt > 0.0:  # the same or an older time: nothing to integrate
            return
        # PX4's stale-data test, a compare per value: a stale gyro or accelerometer drops the sample (as a NaN one),
        # a stale mag or baro is not fused
        stuck = self._st_gyro.put(gyro_frd[0], gyro_frd[1], gyro_frd[2])
        if self._st_acc.put(acc_frd[0], acc_frd[1], acc_frd[2]):
            stuck = True
        if mag_frd is not None and self._st_mag.put(mag_frd[0], mag_frd[1], mag_frd[2]):
            mag_frd = None
            self.stuck_samples[Sensor.MAG] = self.stuck_samples[Sensor.MAG] + 1
        if baro_alt_m == baro_alt_m and self._st_baro.put(baro_alt_m, 0.0, 0.0):
            baro_alt_m = math.nan
            self.stuck_samples[Sensor.BARO] = self.stuck_samples[Sensor.BARO] + 1
        if stuck:
            sensor = Sensor.GYRO if self._st_gyro.stale else Sensor.ACCEL
            self.stuck_samples[sensor] = self.stuck_samples[sensor] + 1
            self._drop_imu(t)
            return
        dt = min(dt, MAX_DT_S)
        self._t_us = time_usec
        self._t_s = t
        self._t_seen_s = t
        if mag_frd is not None:
            self._mag = mag_frd
        if baro_alt_m == baro_alt_m:
            self._baro_d_m = self._home.alt_m - baro_alt_m
            self._t_baro_s = t
        if self.phase is Phase.ALIGNING:
            self._align(t, acc_frd, gyro_frd, mag_frd, baro_alt_m)
            return
        self._integrate(dt, acc_frd, gyro_frd)
        self._cycle_acc_s += dt
        if self._cycle_acc_s >= self._cycle_s - 0.5 * self._nominal_dt_s:
            self._filter_cycle(t)
            if self.phase is Phase.ALIGNING:  # restarted
                return
        w, f = self.w, self._f
        self._predict_output(dt, w[0], w[1], w[2], f[0], f[1], f[2])

    def _bad(self, sensor: Sensor, t: float) -> None:
        self.bad_samples[sensor] = self.bad_samples[sensor] + 1
        self._last_bad[sensor] = t

    def _drop_imu(self, t: float) -> None:
        """An IMU sample not used (non-finite or stale): the state waits for a good one (it turns stale to the
        loop), and the status goes on at the filter rate, so the fault is told while it lasts."""
        if t > self._t_seen_s or self._t_seen_s != self._t_seen_s:
            self._t_seen_s = t
            self._drop_acc_s += self._nominal_dt_s
            if self._drop_acc_s >= self._cycle_s - 0.5 * self._nominal_dt_s:
                self._drop_acc_s = 0.0
                self.cycles += 1

    # ------------------------------------------------------------------ alignment
    def _align(self, t: float, acc: Vec3, gyro: Vec3, mag: Vec3 | None, baro_alt_m: float) -> None:
        still = (abs(math.sqrt(acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]) - G_M_S2) < STILL_ACC_ERR_M_S2
                 and abs(gyro[0]) < STILL_GYRO_RAD_S and abs(gyro[1]) < STILL_GYRO_RAD_S
                 and abs(gyro[2]) < STILL_GYRO_RAD_S)
        if not still or mag is None:
            self._align_n = 0
            self._acc_sum = [0.0, 0.0, 0.0]
            self._mag_sum = [0.0, 0.0, 0.0]
            self._baro_sum, self._baro_n = 0.0, 0
            for _, chk in self._stale_checks:
                chk.still_changed = chk.still_same = 0
            return
        self._st_gyro.learn()
        self._st_acc.learn()
        self._st_mag.learn()
        if self._align_n == 0:
            self._align_t0_s = t
        self._align_n += 1
        for i in range(3):
            self._acc_sum[i] = self._acc_sum[i] + acc[i]
            self._mag_sum[i] = self._mag_sum[i] + mag[i]
        if baro_alt_m == baro_alt_m:
            self._baro_sum += baro_alt_m
            self._baro_n += 1
            self._st_baro.learn()
        if t - self._align_t0_s >= self.cfg.align_s and self._gps is not None and self._baro_n > 0:
            self._initialise(t)

    def _initialise(self, t: float) -> None:
        n = float(self._align_n)
        acc_sum, mag_sum = self._acc_sum, self._mag_sum
        ax, ay, az = acc_sum[0] / n, acc_sum[1] / n, acc_sum[2] / n
        mx, my, mz = mag_sum[0] / n, mag_sum[1] / n, mag_sum[2] / n
        roll = math.atan2(-ay, -az)
        pitch = math.atan2(ax, math.sqrt(ay * ay + az * az))
        q_tilt = _quat_mul(_quat_exp(0.0, pitch, 0.0), _quat_exp(roll, 0.0, 0.0))  # Ry(pitch) Rx(roll)
        r = _rot(q_tilt)
        m_n = r[0] * mx + r[1] * my + r[2] * mz
        m_e = r[3] * mx + r[4] * my + r[5] * mz
        yaw = _wrap(self._decl - math.atan2(m_e, m_n))
        self.q = _normalised(_quat_mul(_quat_exp(0.0, 0.0, yaw), q_tilt))
        assert self._gps is not None
        _, pn, pe = self._gps[:3]
        self.p = [pn, pe, self._home.alt_m - self._baro_sum / self._baro_n]
        self.v = [0.0, 0.0, 0.0]
        self.bg = [0.0, 0.0, 0.0]
        self.ba = [0.0, 0.0, 0.0]
        c = self.cfg
        self._P = self._initial_covariance(m_n, m_e, r[6] * mx + r[7] * my + r[8] * mz)
        self._gps_new = False
        self._t_gps_fused_s = self._t_vel_fused_s = self._t_baro_fused_s = t
        self._dv_ned = [0.0, 0.0, 0.0]
        self._cycle_acc_s = 0.0
        self._snap_output()
        self.phase = Phase.CONVERGING
        self._t_valid_s = t + c.valid_s
        for _, chk in self._stale_checks:
            chk.end_learning()
        log.info("ekf: aligned at %.2f s (roll %.1f, pitch %.1f, yaw %.1f deg)", t, math.degrees(roll),
                 math.degrees(pitch), math.degrees(yaw))

    def _initial_covariance(self, m_n: float, m_e: float, m_d: float) -> vec[float]:
        """P after alignment. The tilt came from the mean specific force, so its error is the accelerometer
        bias seen as gravity (dtheta_n = (R ba)_e / g, dtheta_e = -(R ba)_n / g), and the heading came from the
        field derotated by that tilt, so its error follows (-g . dtheta_ne, g the heading's tilt sensitivity):
        P = J S J^T over the independent sources (bias, residual tilt and heading noise, velocity, position,
        gyro bias). Without these correlations the filter would move tilt and bias apart on noise alone."""
        c = self.cfg
        R = _rot(self.q)
        h2 = m_n * m_n + m_e * m_e
        g0, g1 = (-m_n * m_d / h2, -m_e * m_d / h2) if h2 > 1e-6 else (0.0, 0.0)
        n_src = N_STATES + 2  # the 15 states' own sources, plus a residual tilt noise
        J = [[0.0] * n_src for _ in range(N_STATES)]
        sd = [0.0] * n_src
        for j in range(3):
            J[AB + j][AB + j] = 1.0
            # a bias the filter does not learn (PX4's observability test: the horizontal ones of a level vehicle)
            # is taken as calibrated away: no share of the tilt's uncertainty
            sd[AB + j] = INIT_ABIAS_SD_M_S2 if abs(R[6 + j]) > ABIAS_OBS_MIN_COS else 0.0
            J[ATT][AB + j] = R[3 + j] / G_M_S2  # dtheta_ne per ba (FRD): ((0, 1, 0), (-1, 0, 0)) R / g
            J[ATT + 1][AB + j] = -R[j] / G_M_S2
        J[ATT][N_STATES] = J[ATT + 1][N_STATES + 1] = 1.0
        sd[N_STATES] = sd[N_STATES + 1] = INIT_TILT_SD_RAD
        for k in range(n_src):
            J[ATT + 2][k] = -g0 * J[ATT][k] + -g1 * J[ATT + 1][k]
        J[ATT + 2][ATT + 2] = 1.0
        sd[ATT + 2] = INIT_YAW_SD_RAD
        for i in range(3):
            J[VEL + i][VEL + i] = J[POS + i][POS + i] = J[GB + i][GB + i] = 1.0
            sd[VEL + i] = INIT_VEL_SD_M_S
            sd[GB + i] = INIT_GBIAS_SD_RAD_S
        sd[POS], sd[POS + 1], sd[POS + 2] = c.gps_p_noise, c.gps_p_noise, c.baro_noise
        Js = [[row[k] * sd[k] for k in range(n_src)] for row in J]
        P = [0.0] * _NN
        for i in range(N_STATES):  # (Js Js^T)[i, j], the upper triangle mirrored
            a = Js[i]
            for j in range(i, N_STATES):
                b = Js[j]
                acc = 0.0
                for k in range(n_src):
                    acc += a[k] * b[k]
                P[i * N_STATES + j] = P[j * N_STATES + i] = acc
        for i in range(N_STATES):  # the variance floors (an unlearned bias has no source of its own)
            if P[i * (N_STATES + 1)] < _VAR_MIN[i]:
                P[i * (N_STATES + 1)] = _VAR_MIN[i]
        return vec[float](P)

    def start_at(self, time_usec: int, p_ned_m: Vec3, v_ned_m_s: Vec3, q_wxyz: Quat) -> None:
        """Start valid at a known state (a harness's in-flight start, e.g. the comparison scenarios that begin
        in the air, where there is no still ground to align on). The covariance is the alignment's, diagonal;
        the biases start at zero. Never called by the fc itself."""
        self._reset()
        self._t_us = time_usec
        self._t_s = self._t_seen_s = t = time_usec * 1e-6
        self.q = _normalised(q_wxyz)
        self.p = [p_ned_m[0], p_ned_m[1], p_ned_m[2]]
        self.v = [v_ned_m_s[0], v_ned_m_s[1], v_ned_m_s[2]]
        c = self.cfg
        sd = ([INIT_TILT_SD_RAD] * 2 + [INIT_YAW_SD_RAD] + [INIT_VEL_SD_M_S] * 3
              + [c.gps_p_noise] * 2 + [c.baro_noise] + [INIT_GBIAS_SD_RAD_S] * 3 + [INIT_ABIAS_SD_M_S2] * 3)
        P = [0.0] * _NN
        for i in range(N_STATES):
            P[i * N_STATES + i] = sd[i] * sd[i]
        self._P = vec[float](P)
        self._t_gps_s = self._t_gps_fused_s = self._t_vel_fused_s = self._t_baro_fused_s = self._t_baro_s = t
        self._snap_output()
        self.phase = Phase.RUNNING
        self._t_valid_s = t

    # ------------------------------------------------------------------ IMU rate: the nominal state
    def _integrate(self, dt: float, acc: Vec3, gyro: Vec3) -> None:
        bg, ba = self.bg, self.ba
        wx, wy, wz = gyro[0] - bg[0], gyro[1] - bg[1], gyro[2] - bg[2]
        self.w = (wx, wy, wz)
        self._ow = self._gyro_lpf.apply(wx, wy, wz)
        fx, fy, fz = acc[0] - ba[0], acc[1] - ba[1], acc[2] - ba[2]
        self._f = (fx, fy, fz)
        q, dvn, dve, dvd = _propagate(self.q, self.v, self.p, wx, wy, wz, fx, fy, fz, dt)
        self.q = q
        acc_dv = self._dv_ned
        acc_dv[0] = acc_dv[0] + dvn
        acc_dv[1] = acc_dv[1] + dve
        acc_dv[2] = acc_dv[2] + dvd

    def _predict_output(self, dt: float, wx: float, wy: float, wz: float, fx: float, fy: float, fz: float) -> None:
        """The output predictor's IMU step, after the filter's (and its cycle's corrections): the same deltas, then
        a first-order step towards the filter's state (gain dt / tau; a tau of 0 copies the filter's)."""
        c = self.cfg
        tau_v, tau_p = c.tau_vel_s, c.tau_pos_s
        v, p, ov, op = self.v, self.p, self._ov, self._op
        if tau_v <= 0.0 and tau_p <= 0.0:
            self._oq = self.q
            _track(ov, v, 0.0, dt)
            _track(op, p, 0.0, dt)
            return
        oq, _, _, _ = _propagate(self._oq, ov, op, wx, wy, wz, fx, fy, fz, dt)
        # the attitude error as a rotation vector in NED (q = exp(e) oq), the short way round
        e = _quat_mul(self.q, (oq[0], -oq[1], -oq[2], -oq[3]))
        k = 2.0 * dt / OUTPUT_ATT_TAU_S if e[0] >= 0.0 else -2.0 * dt / OUTPUT_ATT_TAU_S
        self._oq = _normalised(_quat_mul(_quat_exp(k * e[1], k * e[2], k * e[3]), oq))
        _track(ov, v, tau_v, dt)
        _track(op, p, tau_p, dt)

    def _snap_output(self) -> None:
        """The output predictor on the filter's state (a start or a restart: nothing to smooth)."""
        self._oq = self.q
        self._ov = [self.v[0], self.v[1], self.v[2]]
        self._op = [self.p[0], self.p[1], self.p[2]]

    # ------------------------------------------------------------------ filter rate: covariance and fusion
    def _filter_cycle(self, t: float) -> None:
        self.cycles += 1
        self._predict_covariance(self._cycle_acc_s)
        self._cycle_acc_s = 0.0
        self._inhibit_accel_bias()
        dx = vec[float]([0.0] * N_STATES)
        self._pending_zero = []
        c = self.cfg
        if self._baro_d_m == self._baro_d_m:
            y = self._baro_d_m - self.p[2]
            ok, self.pos_vert_ratio = self._fuse_scalar(dx, _POS_D, y, c.baro_noise ** 2, c.baro_gate)
            self._count(Sensor.BARO, ok)
            if ok:
                self._t_baro_fused_s = t
            elif t - self._t_baro_fused_s > RESET_BARO_S:
                self._reset_states(Sensor.BARO, (_POS_D,), (self._baro_d_m,), c.baro_noise)
                self._t_baro_fused_s = t
            self._baro_d_m = math.nan
        if self._mag is not None:
            self._fuse_heading(dx, self._mag)
            self._mag = None
        if self._gps_new:
            self._gps_new = False
            self._fuse_gps(dx, t)
        for i in self._pending_zero:
            dx[i] = 0.0  # those states were reset to a measurement: nothing more to add
        self._inject(dx)
        total = _symmetrise_and_bound(self._P)
        if not (math.isfinite(self.q[0]) and math.isfinite(self.p[0]) and math.isfinite(self.p[2])
                and math.isfinite(self.v[0]) and math.isfinite(total)):
            log.error("ekf: non-finite state: aligning again")
            self.restarts += 1
            self._reset()
            return
        if self.phase is Phase.CONVERGING and t >= self._t_valid_s and self._horizontal_ok(t):
            self.phase = Phase.RUNNING
            log.info("ekf: valid at %.2f s", t)

    def _predict_covariance(self, dt: float) -> None:
        """P <- F P F^T + Q over one cycle of dt [s], the attitude error in NED (q_true = exp(dtheta) q).

        F - I: d(dtheta)/d(bg) = -R dt; d(dv)/d(dtheta) = -[dv_ned]x, d(dv)/d(ba) = -R dt; d(dp)/d(dv) = dt I.
        F P F^T = F (F P)^T with P symmetric: the same sparse row pass twice."""
        r = _rot(self.q)
        mr = [-x * dt for x in r]
        dv = self._dv_ned
        self._dv_ned = [0.0, 0.0, 0.0]
        P, fp = self._P, self._tmp
        _f_rows_transposed(P, fp, mr, dv[0], dv[1], dv[2], dt)  # (F P)^T
        _f_rows_transposed(fp, P, mr, dv[0], dv[1], dv[2], dt)  # (F (F P)^T)^T = F P F^T
        if dt != self._q_dt:
            c = self.cfg
            q_att = (c.gyr_noise * dt) ** 2
            q_vel = (c.acc_noise * dt) ** 2
            q_gb = (c.gyr_b_noise * dt) ** 2
            q_ab = (c.acc_b_noise * dt) ** 2
            self._q_diag = [q_att] * 3 + [q_vel] * 3 + [0.0] * 3 + [q_gb] * 3 + [q_ab] * 3
            self._q_dt = dt
        qd = self._q_diag
        for i in range(N_STATES):
            P[i * (N_STATES + 1)] = P[i * (N_STATES + 1)] + qd[i]

    def _inhibit_accel_bias(self) -> None:
        """PX4's accelerometer bias observability test (EKF2 covariance.cpp): a body axis far from the vertical does
        not learn its bias. In level flight a horizontal bias cannot be told from a tilt, and learning both lets
        the GPS position noise walk the tilt and the bias together (0.44 deg of tilt and, through the field's 64 deg
        inclination in the heading fusion, 0.92 deg of heading on paper-m2). As PX4: the inhibited state's
        covariance row and column are zeroed each cycle (it stays at its estimate, uncorrelated), its variance kept
        and given back when the axis nears the vertical again. The price, PX4's too: an uncalibrated horizontal
        bias b is a tilt error of about b / g (0.6 deg per 0.1 m/s^2), not learned away."""
        w, x, y, z = self.q
        down = (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))  # R's last row
        P = self._P
        n = N_STATES
        inhibited = self._ab_inhibit
        for a in range(3):
            k = AB + a
            if abs(down[a]) <= ABIAS_OBS_MIN_COS:
                if not inhibited[a]:
                    inhibited[a] = True
                    self._ab_var_kept[a] = P[k * n + k]
                var = 0.0
            elif inhibited[a]:
                inhibited[a] = False
                var = self._ab_var_kept[a]
            else:
                continue
            for j in range(n):
                P[k * n + j] = 0.0
                P[j * n + k] = 0.0
            P[k * n + k] = var

    def _fuse_scalar(self, dx: vec[float], i: int, y: float, r_var: float, gate: float) -> tuple[bool, float]:
        """Fuse a direct measurement of error state i with innovation y (before this cycle's dx) and noise
        variance r_var; the test ratio y^2 / (gate^2 S); rejected (nothing changes) above 1."""
        P = self._P
        y = y - dx[i]
        s = P[i * (N_STATES + 1)] + r_var
        ratio = y * y / (gate * gate * s)
        if ratio > 1.0:
            return False, ratio
        _update(P, self._col, dx, i, s, y)
        return True, ratio

    def _test_ratio(self, i: int, y: float, r_var: float, gate: float) -> float:
        return y * y / (gate * gate * (self._P[i * (N_STATES + 1)] + r_var))

    def _count(self, sensor: Sensor, ok: bool) -> None:
        if ok:
            self.fused[sensor] = self.fused[sensor] + 1
        else:
            self.rejected[sensor] = self.rejected[sensor] + 1

    def _fuse_heading(self, dx: vec[float], mag: Vec3) -> None:
        """Yaw from the field derotated by the estimated attitude (PX4's heading fusion), yaw only.

        The measurement is modelled as the yaw error alone (H = [0, 0, 1] on the NED attitude error), so a
        disturbed field moves the heading and not the tilt. Its innovation also holds the tilt error, seen
        through the field's inclination (64 deg at Zurich: a tilt error shows about twice over in the
        heading); that part's variance (g P_tilt g^T) is added to the innovation variance.
        """
        r = _rot(self.q)
        mx, my, mz = mag
        m_n = r[0] * mx + r[1] * my + r[2] * mz
        m_e = r[3] * mx + r[4] * my + r[5] * mz
        m_d = r[6] * mx + r[7] * my + r[8] * mz
        h2 = m_n * m_n + m_e * m_e
        if h2 < 1e-6:  # no horizontal field to steer by
            return
        # innovation = decl - atan2(m_e, m_n) of the field exp(-dtheta) m_ned = dtheta_d + g . dtheta_ne
        g0, g1 = -m_n * m_d / h2, -m_e * m_d / h2
        i = ATT + 2
        y = _wrap(self._decl - math.atan2(m_e, m_n)) - dx[i]
        P = self._P
        n = N_STATES
        tilt_var = (g0 * g0 * P[ATT * n + ATT] + 2.0 * g0 * g1 * P[ATT * n + ATT + 1]
                    + g1 * g1 * P[(ATT + 1) * n + ATT + 1])
        c = self.cfg
        s = (P[i * n + i] + tilt_var) + c.head_noise ** 2
        self.mag_ratio = ratio = y * y / (c.hdg_gate * c.hdg_gate * s)
        if ratio > 1.0:
            self._count(Sensor.MAG, False)
            return
        _update(P, self._col, dx, i, s, y)
        self._count(Sensor.MAG, True)

    def _fuse_gps(self, dx: vec[float], t: float) -> None:
        gps = self._gps
        assert gps is not None
        tg, pn, pe, _pd, vn, ve, vd = gps
        lag = t - tg  # the sample is older than the cycle by this: carry it forward on its own velocity
        fresh = self._st_gps.run == 0  # a fix repeated bit for bit (stuck, not yet stale) never resets a state
        c = self.cfg
        v_var = c.gps_v_noise ** 2
        va = self._v_at_gps  # against the velocity of the sample's time, not the cycle's (a lag times the acceleration)
        ys = (vn - va[0], ve - va[1], vd - va[2])
        ratios = [self._test_ratio(VEL + i, ys[i] - dx[VEL + i], v_var, c.gps_v_gate) for i in range(3)]
        self.vel_ratio = max(ratios)
        if self.vel_ratio <= 1.0:
            for i in range(3):
                self._fuse_scalar(dx, VEL + i, ys[i], v_var, c.gps_v_gate)
            self._t_vel_fused_s = t
        elif t - self._t_vel_fused_s > RESET_VEL_S and fresh:
            self._reset_states(Sensor.GPS, (VEL, VEL + 1, VEL + 2), (vn, ve, vd), c.gps_v_noise)
            self._t_vel_fused_s = t
        self._count(Sensor.GPS, self.vel_ratio <= 1.0)
        p_var = c.gps_p_noise ** 2
        yp = (pn + vn * lag - self.p[0], pe + ve * lag - self.p[1])
        pr = [self._test_ratio(POS + i, yp[i] - dx[POS + i], p_var, c.gps_p_gate) for i in range(2)]
        self.pos_horiz_ratio = max(pr)
        self._gps_glitch = self.pos_horiz_ratio > 1.0
        if not self._gps_glitch:
            for i in range(2):
                self._fuse_scalar(dx, POS + i, yp[i], p_var, c.gps_p_gate)
            self._t_gps_fused_s = t
        elif t - self._t_gps_fused_s > c.noaid_tout_s and fresh:  # rejected longer than EKF2_NOAID_TOUT: believe it
            self._reset_states(Sensor.GPS, (POS, POS + 1), (pn + vn * lag, pe + ve * lag), c.gps_p_noise)
            self._t_gps_fused_s = t
        self._count(Sensor.GPS, not self._gps_glitch)
        if t - self._t_baro_s > BARO_TOUT_S:  # no baro: PX4's height reference falls back to GPS
            h_sd = GPS_HGT_NOISE_GAIN * c.gps_p_noise
            y = gps[3] + vd * lag - self.p[2]
            ok, self.pos_vert_ratio = self._fuse_scalar(dx, _POS_D, y, h_sd * h_sd, c.gps_p_gate)
            self._count(Sensor.GPS, ok)
            if ok:
                self._t_hgt_gps_fused_s = t
            elif t - self._t_hgt_gps_fused_s > RESET_BARO_S:  # the switch, or rejected too long: take it
                self._reset_states(Sensor.GPS, (_POS_D,), (gps[3] + vd * lag,), h_sd)
                self._t_hgt_gps_fused_s = t

    def _reset_states(self, sensor: Sensor, idx: tuple[int, ...], values: tuple[float, ...], sd: float) -> None:
        """PX4's reset to a measurement rejected for too long: the states take it (the error state's dx for them
        is dropped), their covariance rows and columns are cleared and their variances set to its noise."""
        P = self._P
        n = N_STATES
        for i, val in zip(idx, values, strict=True):  # the output moves by the same step (PX4's reset deltas)
            if i >= POS:
                self._op[i - POS] = self._op[i - POS] + val - self.p[i - POS]
                self.p[i - POS] = val
            else:
                self._ov[i - VEL] = self._ov[i - VEL] + val - self.v[i - VEL]
                self.v[i - VEL] = val
            for j in range(n):
                P[i * n + j] = 0.0
                P[j * n + i] = 0.0
            P[i * n + i] = sd * sd
        self._pending_zero.extend(idx)
        self.resets[sensor] = self.resets[sensor] + 1
        log.warning("ekf: %s rejected too long: state reset to it (%d resets)", sensor.value, self.resets[sensor])

    def _inject(self, dx: vec[float]) -> None:
        """Move the nominal state by the fused error state (the error state is then zero again)."""
        for x in dx:
            if x != 0.0:  # NaN too
                break
        else:
            return
        d = dx
        self.q = _normalised(_quat_mul(_quat_exp(d[0], d[1], d[2]), self.q))
        for i in range(3):
            self.v[i] = self.v[i] + d[VEL + i]
            self.p[i] = self.p[i] + d[POS + i]
            self.bg[i] = self.bg[i] + d[GB + i]
            self.ba[i] = self.ba[i] + d[AB + i]

    # ------------------------------------------------------------------ outputs
    def usable_imu(self, acc_frd: Vec3, gyro_frd: Vec3) -> tuple[Vec3, Vec3]:
        """The IMU sample as a caller without the filter may fly on it (the blind descent): a stale gyro or
        accelerometer's values as NaN, as a NaN sensor's (the blind descent then holds its last command)."""
        if self._st_gyro.stale:
            gyro_frd = (math.nan, math.nan, math.nan)
        if self._st_acc.stale:
            acc_frd = (math.nan, math.nan, math.nan)
        return acc_frd, gyro_frd

    def _horizontal_ok(self, t: float) -> bool:
        P = self._P
        acc = math.sqrt(P[_POS_N * (N_STATES + 1)] + P[_POS_E * (N_STATES + 1)])
        return t - self._t_gps_fused_s <= self.cfg.noaid_tout_s and acc <= self.cfg.hpos_acc_max_m

    def filter_state(self) -> VehicleState | None:
        """The filter's own nominal state, the one its covariance describes (consistency tests, inspection); the
        body rates unfiltered. None until the filter is valid."""
        if self.phase is not Phase.RUNNING:
            return None
        v, p = self.v, self.p
        return VehicleState(self._t_s, (p[0], p[1], p[2]), (v[0], v[1], v[2]), self.q, self.w, False)

    def state(self) -> VehicleState | None:
        """The estimate the controller flies on, the output predictor's; None until the filter is valid (aligned
        and converged)."""
        if self.phase is not Phase.RUNNING:
            return None
        v, p = self._ov, self._op
        return VehicleState(self._t_s, (p[0], p[1], p[2]), (v[0], v[1], v[2]), self._oq, self._ow, False)

    def status(self) -> EstimatorStatus:
        """The filter's health (fc.contracts.estimator_status): no solution flag before it is valid."""
        t = self._t_seen_s
        P = self._P
        flags = 0
        unhealthy: list[tuple[Sensor, SensorFault]] = []
        for sensor, chk in self._stale_checks:
            if chk.stale:
                unhealthy.append((sensor, SensorFault.STUCK))
        if self.phase is not Phase.ALIGNING:
            if t - self._t_gps_s > self.cfg.gps_tout_s:
                unhealthy.append((Sensor.GPS, SensorFault.TIMEOUT))
        for sensor, t_bad in self._last_bad.items():
            if t - t_bad < 1.0:
                unhealthy.append((sensor, SensorFault.NON_FINITE))
        if self.phase is Phase.RUNNING:
            flags = EKF_FLAGS_VALID
            if self._horizontal_ok(t):
                flags |= EKF_FLAGS_HORIZ
            if self._gps_glitch:
                flags |= EKF_FLAG_GPS_GLITCH
        return EstimatorStatus(
            t_s=t, kind=EstimatorKind.EKF, flags=flags, vel_ratio=self.vel_ratio,
            pos_horiz_ratio=self.pos_horiz_ratio, pos_vert_ratio=self.pos_vert_ratio, mag_ratio=self.mag_ratio,
            pos_horiz_accuracy_m=math.sqrt(P[_POS_N * (N_STATES + 1)] + P[_POS_E * (N_STATES + 1)]),
            pos_vert_accuracy_m=math.sqrt(P[_POS_D * (N_STATES + 1)]),
            unhealthy=tuple(unhealthy), rejected=tuple((s, n) for s, n in self.rejected.items() if n),
        )


class EkfFeed:
    """The one path from the simulator's frames to the EKF, the same code in the fc's loop (fc.links.loop), in
    the in-process simulator (sim.app.simulate) and in the comparison scenarios (sim.app.scenarios): `gps` per
    HIL_GPS, `sensor` per HIL_SENSOR (id 0), each from its decoded fields (fc.contracts.hil_codec, fieldnames
    order). Before each sensor sample an EKF2_* parameter set since takes effect (`params()` is the flight config's
    EkfConfig: live, as PX4's); after each filter cycle the status goes to `on_status` (the FlightController's
    on_estimator_status)."""

    def __init__(self, ekf: Ekf, params: Callable[[], EkfConfig],
                 on_status: Callable[[EstimatorStatus], None]) -> None:
        self.ekf = ekf
        self.params = params
        self.on_status = on_status
        self._cycles = ekf.cycles  # the filter cycles whose status was told

    def gps(self, f: tuple) -> None:
        """One HIL_GPS's fields: fused at the next filter cycle."""
        self.ekf.update_gps_fields(f)

    def sensor(self, f: tuple) -> bool:
        """One HIL_SENSOR's fields: integrated, filtered at the filter rate, the status told after each cycle;
        whether its IMU sample was taken (False: dropped, as a bad, stale or repeated one)."""
        ekf = self.ekf
        cfg = self.params()
        if ekf.cfg is not cfg:  # an EKF2_* parameter was set
            ekf.configure(cfg)
        ekf.update_sensor_fields(f)
        if ekf.cycles != self._cycles:
            self._cycles = ekf.cycles
            self.on_status(ekf.status())
        time_usec: int = f[0]
        return ekf.t_us == time_usec
