"""BlindDescent: a slow, level descent flown on the IMU alone while the vehicle's state is lost in the air. Pure.

PX4's Descend without a state: the gyro propagates the last good attitude, held level at the last yaw; the
accelerometer, pulled toward the baro, gives the vertical speed; touchdown is the ground holding the vehicle
up (specific force near g while the thrust kept is well below hover, at rest). fc/flight/README.md has more.
"""

from __future__ import annotations

import math
from typing import Final, NamedTuple

from fc.contracts.types import G_M_S2, Quat, Vec3, VehicleModel, VehicleState
from fc.control.mixer import Mixer

DESCENT_THRUST_MIN: Final = 0.7  # the thrust is kept within these fractions of hover thrust
DESCENT_THRUST_MAX: Final = 1.05
K_V_1_S: Final = 3.0  # vertical speed loop gain [1/s]
W_ATT_RAD_S: Final = 12.0  # roll / pitch attitude bandwidth [rad/s]
W_YAW_RAD_S: Final = 3.0  # yaw attitude bandwidth [rad/s]
ZETA: Final = 0.8
W_BARO_RAD_S: Final = 1.0  # complementary filter crossover (barometer vs accelerometer) [rad/s]
SUPPORT_M_S2: Final = 0.1 * G_M_S2  # the specific force exceeds the thrust kept by this much: the ground holds it
CALM_SPEED_M_S: Final = 0.25  # vertical speed below this counts as at rest [m/s]
CALM_RATE_RAD_S: Final = 0.2  # body rates below this count as at rest [rad/s]
_ZERO4: Final = (0.0, 0.0, 0.0, 0.0)


class ImuSample(NamedTuple):
    """One HIL_SENSOR's inertial part: specific force and body rates FRD, and the pressure altitude."""

    t_s: float  # sim time [s]
    acc_frd_m_s2: Vec3  # specific force, (0, 0, -g) at rest [m/s^2]
    w_frd_rad_s: Vec3  # body rates [rad/s]
    baro_alt_m: float  # pressure altitude AMSL [m] (NaN: none)


def _finite3(v: Vec3) -> bool:
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])


class BlindDescent:
    """`start(state, yaw)` when the state is lost in the air, then `update(imu)` once a period -> motor commands."""

    def __init__(self, model: VehicleModel, dt_s: float, land_speed_m_s: float, land_detect_s: float) -> None:
        self.mixer = Mixer(model)
        self.dt_s = dt_s
        self.mass_kg = model.mass_kg
        self.hover_thrust_n = model.mass_kg * G_M_S2
        ixx, iyy, izz = model.inertia_kg_m2
        self._kp: Vec3 = (ixx * W_ATT_RAD_S * W_ATT_RAD_S, iyy * W_ATT_RAD_S * W_ATT_RAD_S,
                          izz * W_YAW_RAD_S * W_YAW_RAD_S)
        self._kd: Vec3 = (ixx * 2.0 * ZETA * W_ATT_RAD_S, iyy * 2.0 * ZETA * W_ATT_RAD_S,
                          izz * 2.0 * ZETA * W_YAW_RAD_S)
        self.land_speed_m_s = land_speed_m_s
        self.land_detect_s = land_detect_s
        self.active = False
        self.touched_down = False
        self.q: Quat = (1.0, 0.0, 0.0, 0.0)  # propagated attitude FRD -> NED
        self.q_d: Quat = (1.0, 0.0, 0.0, 0.0)  # level at the last yaw
        self.z_m = 0.0  # estimated down position [m]
        self.vd_m_s = 0.0  # estimated down speed [m/s]
        self.acc_bias_m_s2 = 0.0  # estimated bias of the vertical specific force [m/s^2]
        self.u1_n = 0.0  # the collective thrust kept by the mixer [N]
        self.bad_samples = 0  # non-finite IMU samples (skipped; the last command is held)
        self._baro_offset_m = math.nan  # baro altitude + down position at the first baro sample
        self._calm_s = 0.0
        self._u: tuple[float, float, float, float] = _ZERO4

    def start(self, state: VehicleState, yaw_rad: float) -> None:
        """Begin from the last good state, levelling at `yaw_rad`."""
        self.active = True
        self.touched_down = False
        self.q = state.q_wxyz
        half = 0.5 * yaw_rad
        self.q_d = (math.cos(half), 0.0, 0.0, math.sin(half))
        self.z_m = state.p_ned_m[2]
        self.vd_m_s = state.v_ned_m_s[2]
        self.acc_bias_m_s2 = 0.0
        self.u1_n = self.hover_thrust_n
        self._baro_offset_m = math.nan
        self._calm_s = 0.0
        self._u = _ZERO4

    def stop(self) -> None:
        self.active = False

    def update(self, imu: ImuSample) -> tuple[float, float, float, float]:
        """One period on `imu`: the rotor commands (all 0 once touched down)."""
        if self.touched_down:
            return _ZERO4
        acc = imu.acc_frd_m_s2
        w = imu.w_frd_rad_s
        if not (_finite3(acc) and _finite3(w)):
            self.bad_samples += 1
            return self._u
        dt = self.dt_s
        q = self._propagate(self.q, w, dt)
        self.q = q
        self._vertical(q, acc, imu.baro_alt_m, dt)
        tx, ty, tz = self._torque(q, w)
        qx, qy = q[1], q[2]
        tilt_cos = 1.0 - 2.0 * (qx * qx + qy * qy)  # cos(phi) cos(theta): the vertical part of the thrust
        a_down = K_V_1_S * (self.land_speed_m_s - self.vd_m_s)
        u1 = self.mass_kg * (G_M_S2 - a_down) / max(tilt_cos, 0.5)
        lo, hi = DESCENT_THRUST_MIN * self.hover_thrust_n, DESCENT_THRUST_MAX * self.hover_thrust_n
        u1 = lo if u1 < lo else hi if u1 > hi else u1
        mix = self.mixer.mix(u1, tx, ty, tz)
        self.u1_n = mix.wrench[0]
        self._u = mix.u
        self._detect(acc, w, dt)
        return _ZERO4 if self.touched_down else mix.u

    @staticmethod
    def _propagate(q: Quat, w: Vec3, dt: float) -> Quat:
        """q (x) exp(w dt / 2), renormalised."""
        hx, hy, hz = 0.5 * w[0] * dt, 0.5 * w[1] * dt, 0.5 * w[2] * dt
        qw, qx, qy, qz = q
        nw = qw - qx * hx - qy * hy - qz * hz
        nx = qx + qw * hx + qy * hz - qz * hy
        ny = qy + qw * hy + qz * hx - qx * hz
        nz = qz + qw * hz + qx * hy - qy * hx
        k = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        return (nw * k, nx * k, ny * k, nz * k)

    def _vertical(self, q: Quat, acc: Vec3, baro_alt_m: float, dt: float) -> None:
        """The down speed and position: the accelerometer integrated, pulled toward the barometer."""
        qw, qx, qy, qz = q
        f_down = (2.0 * (qx * qz - qw * qy) * acc[0] + 2.0 * (qy * qz + qw * qx) * acc[1]
                  + (1.0 - 2.0 * (qx * qx + qy * qy)) * acc[2])
        self.vd_m_s += (f_down + G_M_S2 - self.acc_bias_m_s2) * dt
        self.z_m += self.vd_m_s * dt
        if math.isfinite(baro_alt_m):
            if math.isnan(self._baro_offset_m):
                self._baro_offset_m = baro_alt_m + self.z_m
            e = (self._baro_offset_m - baro_alt_m) - self.z_m
            w = W_BARO_RAD_S
            self.z_m += 3.0 * w * e * dt  # the three poles at -w
            self.vd_m_s += 3.0 * w * w * e * dt
            self.acc_bias_m_s2 -= w * w * w * e * dt

    def _torque(self, q: Quat, w: Vec3) -> Vec3:
        """PD torque toward q_d: the error is the rotation from q to q_d in body axes [N m]."""
        aw, ax, ay, az = q
        bw, bx, by, bz = self.q_d
        # conj(q) (x) q_d
        ew = aw * bw + ax * bx + ay * by + az * bz
        ex = aw * bx - ax * bw - ay * bz + az * by
        ey = aw * by + ax * bz - ay * bw - az * bx
        ez = aw * bz - ax * by + ay * bx - az * bw
        s = 2.0 if ew >= 0.0 else -2.0
        kp, kd = self._kp, self._kd
        return (kp[0] * s * ex - kd[0] * w[0], kp[1] * s * ey - kd[1] * w[1], kp[2] * s * ez - kd[2] * w[2])

    def _detect(self, acc: Vec3, w: Vec3, dt: float) -> None:
        f = math.sqrt(acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2])
        supported = f - self.u1_n / self.mass_kg > SUPPORT_M_S2
        still = abs(w[0]) < CALM_RATE_RAD_S and abs(w[1]) < CALM_RATE_RAD_S and abs(w[2]) < CALM_RATE_RAD_S
        if supported and still and abs(self.vd_m_s) < CALM_SPEED_M_S:
            self._calm_s += dt
            if self._calm_s >= self.land_detect_s:
                self.touched_down = True
        else:
            self._calm_s = 0.0
