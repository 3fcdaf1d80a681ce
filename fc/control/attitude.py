"""Attitude loop: the attitude-reference command filter and the roll/pitch/yaw SMC laws -> U2..U4. Pure.

control.md 2.2-2.3 and 2.5. Euler rates stand in for (p, q, r) as in the paper; the equivalent term
cancels the rigid-body and rotor-gyro coupling:

    U2 = Ixx (phi_d_ddot - lam e_phi_dot + v_phi) - (Iyy - Izz) theta_dot psi_dot + h theta_dot
    U3 = Iyy (theta_d_ddot - ...) - (Izz - Ixx) phi_dot psi_dot - h phi_dot
    U4 = Izz (psi_d_ddot - ...) - (Ixx - Iyy) phi_dot theta_dot

The yaw reference is shaped too (YawFilter): on this airframe (Iyy > Ixx + Izz) a fast yaw couples into roll
and pitch faster than the rotors can hold them, so the yaw law never sees a step or a spin.
"""

from __future__ import annotations

import math

from fc.contracts.geometry import wrap_pi
from fc.contracts.types import Axis
from fc.control.config import ControlConfig
from fc.control.smc import SmcAxis


class CommandFilter:
    """x_f_ddot = clip(wn^2 (u - x_f) - 2 zeta wn x_f_dot, +-a_max), semi-implicit Euler.

    Gives a smooth (angle, rate, acceleration) reference from a raw angle command; raw references or
    numeric differentiation must not feed the SMC (control.md 2.5).
    """

    __slots__ = ("_a_max", "_c1", "_c2", "_dt", "x", "x_ddot", "x_dot")

    def __init__(self, wn_rad_s: float, zeta: float, a_max: float, dt_s: float):
        self._c1 = wn_rad_s * wn_rad_s
        self._c2 = 2.0 * zeta * wn_rad_s
        self._a_max = a_max
        self._dt = dt_s
        self.x = self.x_dot = self.x_ddot = 0.0

    def reset(self, x: float, x_dot: float = 0.0) -> None:
        """Start at the measured angle (so nothing jumps)."""
        self.x, self.x_dot, self.x_ddot = x, x_dot, 0.0

    def update(self, u: float) -> float:
        """Advance one period toward `u`; returns the filtered angle (rate, accel in attributes)."""
        a = self._c1 * (u - self.x) - self._c2 * self.x_dot
        am = self._a_max
        a = am if a > am else -am if a < -am else a
        self.x_ddot = a
        self.x_dot += a * self._dt
        self.x += self.x_dot * self._dt
        return self.x


YAW_RATE_MAX_RAD_S = 1.0  # |psi_d_dot| limit of the yaw reference (PX4's MPC_YAWRAUTO_MAX is 0.79)
YAW_ACCEL_MAX_RAD_S2 = 4.0  # |psi_d_ddot| limit
YAW_WN_RAD_S = 4.0  # natural frequency of the yaw reference (critically damped)
YAW_LEASH_RAD = 1.0  # |wrap(psi_d - psi)| limit: the yaw law never sees a larger error (S2, S3 reach 0.54)


class YawFilter:
    """The yaw reference: x_f_ddot = clip(wn^2 wrap(u - x_f) - 2 wn x_f_dot, +-a_max), |x_f_dot| <= r_max.

    Semi-implicit Euler as CommandFilter, turning the short way; x_f then kept within `leash` of the
    measured yaw (as the reference generator's leash). At rest on the command it returns the command's
    own bits, so a constant yaw setpoint flies exactly as an unshaped one.
    """

    __slots__ = ("_a_max", "_c1", "_c2", "_dt", "_leash", "_r_max", "x", "x_ddot", "x_dot")

    def __init__(self, wn_rad_s: float, a_max: float, r_max: float, leash_rad: float, dt_s: float):
        self._c1 = wn_rad_s * wn_rad_s
        self._c2 = 2.0 * wn_rad_s
        self._a_max = a_max
        self._r_max = r_max
        self._leash = leash_rad
        self._dt = dt_s
        self.x = self.x_dot = self.x_ddot = 0.0

    def reset(self, x: float) -> None:
        """Start at rest on `x` (the yaw command: a constant command is then passed through unchanged)."""
        self.x, self.x_dot, self.x_ddot = x, 0.0, 0.0

    def update(self, u: float, psi: float) -> float:
        """Advance one period toward the yaw command `u` with the vehicle at yaw `psi` [rad]; returns x_f."""
        x, r = self.x, self.x_dot
        e = u - x
        if e != 0.0 or r != 0.0:  # (at rest on the command nothing moves: skip the arithmetic)
            if not -math.inf < e < math.inf:  # a non-finite command (or state): hold
                e = 0.0
            elif e > math.pi or e <= -math.pi:
                e = wrap_pi(e)
            a = self._c1 * e - self._c2 * r
            am = self._a_max
            a = am if a > am else -am if a < -am else a
            r += a * self._dt
            rm = self._r_max
            r = rm if r > rm else -rm if r < -rm else r
            x += r * self._dt
            self.x_ddot = a
            self.x_dot = r
        else:
            self.x_ddot = 0.0
        lim = self._leash
        d = x - psi
        if (d > lim or d < -lim) and -math.inf < d < math.inf:
            d = wrap_pi(d)
            if d > lim or d < -lim:
                x = psi + math.copysign(lim, d)
        self.x = x
        return x


class AttitudeController:
    """Three SmcAxis laws (roll, pitch, yaw with wrapped error) plus the model's equivalent term."""

    __slots__ = ("_ixx", "_iyy", "_izz", "pitch", "roll", "yaw")

    def __init__(self, cfg: ControlConfig):
        dt = cfg.control_dt_s
        self.roll = SmcAxis(cfg.axis_gains(Axis.ROLL), dt)
        self.pitch = SmcAxis(cfg.axis_gains(Axis.PITCH), dt)
        self.yaw = SmcAxis(cfg.axis_gains(Axis.YAW), dt, error_map=wrap_pi)
        self._ixx, self._iyy, self._izz = cfg.model.inertia_kg_m2

    def reset(self) -> None:
        self.roll.reset()
        self.pitch.reset()
        self.yaw.reset()

    def update(
        self,
        eta: tuple[float, float, float],
        eta_dot: tuple[float, float, float],
        roll_ref: CommandFilter,
        pitch_ref: CommandFilter,
        yaw_ref: YawFilter,
        h_nms: float,
        limit: bool = False,
    ) -> tuple[float, float, float]:
        """(U2, U3, U4) [N m] from measured Euler angles and rates, the filtered references and h."""
        phi, theta, psi = eta
        phd, thd, psd = eta_dot
        a_phi = self.roll.update(phi - roll_ref.x, phd - roll_ref.x_dot, roll_ref.x_ddot, limit)
        a_th = self.pitch.update(theta - pitch_ref.x, thd - pitch_ref.x_dot, pitch_ref.x_ddot, limit)
        a_psi = self.yaw.update(psi - yaw_ref.x, psd - yaw_ref.x_dot, yaw_ref.x_ddot, limit)
        ixx, iyy, izz = self._ixx, self._iyy, self._izz
        u2 = ixx * a_phi - (iyy - izz) * thd * psd + h_nms * thd
        u3 = iyy * a_th - (izz - ixx) * phd * psd - h_nms * phd
        u4 = izz * a_psi - (ixx - iyy) * phd * thd
        return u2, u3, u4
