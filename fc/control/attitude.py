"""Attitude loop: the attitude-reference command filter and the roll/pitch/yaw SMC laws -> U2..U4. Pure.

control.md 2.2-2.3 and 2.5. Euler rates stand in for (p, q, r) as in the paper; the equivalent term
cancels the rigid-body and rotor-gyro coupling:

    U2 = Ixx (phi_d_ddot - lam e_phi_dot + v_phi) - (Iyy - Izz) theta_dot psi_dot + h theta_dot
    U3 = Iyy (theta_d_ddot - ...) - (Izz - Ixx) phi_dot psi_dot - h phi_dot
    U4 = Izz (psi_d_ddot - ...) - (Ixx - Iyy) phi_dot theta_dot
"""

from __future__ import annotations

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
        yaw_d: float,
        h_nms: float,
        limit: bool = False,
    ) -> tuple[float, float, float]:
        """(U2, U3, U4) [N m] from measured Euler angles and rates, the filtered references and h."""
        phi, theta, psi = eta
        phd, thd, psd = eta_dot
        a_phi = self.roll.update(phi - roll_ref.x, phd - roll_ref.x_dot, roll_ref.x_ddot, limit)
        a_th = self.pitch.update(theta - pitch_ref.x, thd - pitch_ref.x_dot, pitch_ref.x_ddot, limit)
        a_psi = self.yaw.update(psi - yaw_d, psd, 0.0, limit)
        ixx, iyy, izz = self._ixx, self._iyy, self._izz
        u2 = ixx * a_phi - (iyy - izz) * thd * psd + h_nms * thd
        u3 = iyy * a_th - (izz - ixx) * phd * psd - h_nms * phd
        u4 = izz * a_psi - (ixx - iyy) * phd * thd
        return u2, u3, u4
