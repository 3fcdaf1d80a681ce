"""Position loop in NED: x/y/z SMC laws -> acceleration -> thrust vector -> (phi_d, theta_d, U1). Pure.

control.md 2.4, every control step:
1. a = (a_N, a_E, a_D) from the three channels (position k already scaled by c_pos in the gains);
2. required specific thrust f = g e3 - a, with f_D >= f_down_min g;
3. tilt limit: if hypot(f_N, f_E) > f_D tan(tilt_max), scale the horizontal part (vertical has priority);
   on the ground (`ground`: a takeoff not yet detected) the limit is GROUND_TILT_MAX_DEG, and reaching it sets
   `ground_limited`: the ground holds the vehicle level, so the North and East laws (on the next update) and
   the attitude laws treat it as a saturation (their integral terms may only shrink; Down keeps integrating:
   it lifts the vehicle off);
4. theta_d = atan2(f_N c_psi + f_E s_psi, f_D), phi_d = atan2(f_N s_psi - f_E c_psi, hypot(., f_D));
5. U1 = min(m f_D / max(c_phi c_theta, cos_min), u1_max_frac U1_max) with the measured phi, theta.
It also returns the commanded specific-thrust vector (U1/m) f/|f| that the `ideal` inner loop flies.
"""

from __future__ import annotations

import math

from fc.contracts.types import G_M_S2, Axis, Reference, Vec3
from fc.control.config import ControlConfig
from fc.control.smc import SmcAxis

GROUND_TILT_MAX_DEG = 12.0  # tilt limit of the thrust vector while on the ground (PX4's MPC_TILTMAX_LND)


class PositionController:
    """Three SmcAxis laws for North, East, Down and the thrust-vector inversion."""

    __slots__ = ("_cos_min", "_f_min", "_m", "_tan_ground", "_tan_tilt", "_u1_max", "ground_limited", "x", "y", "z")

    def __init__(self, cfg: ControlConfig):
        dt = cfg.control_dt_s
        self.x = SmcAxis(cfg.axis_gains(Axis.X), dt)
        self.y = SmcAxis(cfg.axis_gains(Axis.Y), dt)
        self.z = SmcAxis(cfg.axis_gains(Axis.Z), dt)
        pc = cfg.position
        self._m = cfg.model.mass_kg
        self._f_min = pc.f_down_min_g * G_M_S2
        self._tan_tilt = math.tan(math.radians(pc.tilt_max_deg))
        self._tan_ground = math.tan(math.radians(min(GROUND_TILT_MAX_DEG, pc.tilt_max_deg)))
        self.ground_limited = False  # the last update met the ground tilt limit
        self._u1_max = pc.u1_max_frac * cfg.model.u1_max_n
        self._cos_min = pc.cos_tilt_min

    def reset(self) -> None:
        self.ground_limited = False
        self.x.reset()
        self.y.reset()
        self.z.reset()

    def update(
        self, p: Vec3, v: Vec3, ref: Reference, psi: float, cos_tilt: float, limit: bool = False,
        ground: bool = False,
    ) -> tuple[float, float, float, Vec3]:
        """(phi_d, theta_d [rad], U1 [N], specific thrust vector NED [m/s^2]) for measured p, v, psi.

        `cos_tilt` = c_phi c_theta measured; `ground`: on the ground (the ground tilt limit). With
        `ref.roll_pitch_rad` set, North and East are off and the given angles are returned (altitude still on
        the z law).
        """
        pd, vd, ad = ref.p_ned_m, ref.v_ned_m_s, ref.a_ned_m_s2
        a_d = self.z.update(p[2] - pd[2], v[2] - vd[2], ad[2], limit)
        f_d = G_M_S2 - a_d
        if f_d < self._f_min:
            f_d = self._f_min
        if ref.roll_pitch_rad is None:
            limit_h = limit or self.ground_limited
            f_n = -self.x.update(p[0] - pd[0], v[0] - vd[0], ad[0], limit_h)
            f_e = -self.y.update(p[1] - pd[1], v[1] - vd[1], ad[1], limit_h)
            hmax = f_d * (self._tan_ground if ground else self._tan_tilt)
            hnorm = math.hypot(f_n, f_e)
            grounded = False
            if hnorm > hmax:
                grounded = ground
                k = hmax / hnorm
                f_n *= k
                f_e *= k
            c, s = math.cos(psi), math.sin(psi)
            xb = f_n * c + f_e * s
            theta_d = math.atan2(xb, f_d)
            phi_d = math.atan2(f_n * s - f_e * c, math.hypot(xb, f_d))
        else:
            f_n = f_e = 0.0
            grounded = False
            phi_d, theta_d = ref.roll_pitch_rad
        self.ground_limited = grounded
        m = self._m
        u1 = m * f_d / (cos_tilt if cos_tilt > self._cos_min else self._cos_min)
        if u1 > self._u1_max:
            u1 = self._u1_max
        fnorm = math.sqrt(f_n * f_n + f_e * f_e + f_d * f_d)
        u1_ideal = min(m * fnorm, self._u1_max)
        k = u1_ideal / (m * fnorm)
        return phi_d, theta_d, u1, (k * f_n, k * f_e, k * f_d)
