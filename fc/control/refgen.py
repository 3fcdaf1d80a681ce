"""Reference generator: the APF velocity command -> a smooth (x_d, v_d, a_d) for the SMC laws. Pure.

control.md 4.4: a second-order filter on the commanded velocity, a_d_dot = w_r^2 (v_cmd - v_d) - 2 w_r a_d,
integrated by semi-implicit Euler with |a_d_dot| <= J_MAX_M_S3, |a_d| <= a_max, |v_d| limited (horizontal and
vertical apart) and x_d kept within a leash of the measured position. The jerk limit bounds how fast the
feed-forward turns the thrust vector (J / g rad/s); the paper missions never reach it (peak 17.9 m/s^3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fc.contracts.schema import num
from fc.contracts.types import ZERO3, Vec3, mypyc_attr

J_MAX_M_S3 = 20.0  # |a_d_dot| limit [m/s^3]: a command reversal (v_cmd 3 -> -3 m/s) asks 24 + 4 w_r |a_d|


@mypyc_attr(native_class=False)
@dataclass(frozen=True, slots=True)
class RefGenConfig:
    """Second-order shaping of the APF velocity command into a reference (control.md 4.4)."""

    w_r_rad_s: float = num(2.0, lo=0.0, lo_open=True, hi=100.0, unit="rad/s", doc="natural frequency")
    a_max_m_s2: float = num(4.0, lo=0.0, lo_open=True, hi=50.0, unit="m/s^2", doc="|a_d| limit (norm)")
    v_max_m_s: float = num(3.0, lo=0.0, lo_open=True, hi=50.0, unit="m/s", doc="|v_d| horizontal limit")
    vz_max_m_s: float = num(1.5, lo=0.0, lo_open=True, hi=20.0, unit="m/s", doc="|v_d,z| limit")
    leash_m: float = num(1.0, lo=0.0, lo_open=True, hi=100.0, unit="m", doc="|x_d - p| limit")


def saturate_velocity(vx: float, vy: float, vz: float, v_max: float, vz_max: float) -> Vec3:
    """Horizontal speed limited to v_max (direction kept), vertical clamped to +-vz_max [m/s]."""
    h2 = vx * vx + vy * vy
    if h2 > v_max * v_max:
        s = v_max / math.sqrt(h2)
        vx, vy = vx * s, vy * s
    return vx, vy, (vz_max if vz > vz_max else -vz_max if vz < -vz_max else vz)


class ReferenceGenerator:
    """a_d_dot = w_r^2 (v_cmd - v_d) - 2 w_r a_d, then v_d, x_d by semi-implicit Euler, with limits and leash."""

    __slots__ = ("_a", "_v", "_x", "cfg")

    def __init__(self, cfg: RefGenConfig | None = None) -> None:
        self.cfg = cfg if cfg is not None else RefGenConfig()
        self._x: Vec3 = ZERO3
        self._v: Vec3 = ZERO3
        self._a: Vec3 = ZERO3

    @property
    def x_d(self) -> Vec3:
        return self._x

    @property
    def v_d(self) -> Vec3:
        return self._v

    @property
    def a_d(self) -> Vec3:
        return self._a

    def reset(self, p_ned_m: Vec3, v_ned_m_s: Vec3 = ZERO3) -> None:
        """Start at the given position [m] and velocity [m/s] (limited), zero acceleration."""
        self._x = (float(p_ned_m[0]), float(p_ned_m[1]), float(p_ned_m[2]))
        c = self.cfg
        self._v = saturate_velocity(float(v_ned_m_s[0]), float(v_ned_m_s[1]), float(v_ned_m_s[2]), c.v_max_m_s,
                                    c.vz_max_m_s)
        self._a = ZERO3

    def update(self, v_cmd_ned_m_s: Vec3, p_measured_ned_m: Vec3, dt_s: float,
               a_ff_ned_m_s2: Vec3 = ZERO3) -> tuple[Vec3, Vec3, Vec3]:
        """Advance by `dt_s` [s] towards `v_cmd_ned_m_s` [m/s]; returns (x_d [m], v_d [m/s], a_d [m/s^2]) NED.

        `a_ff_ned_m_s2` [m/s^2]: an acceleration the reference should have (a_d_dot = w_r^2 (v_cmd - v_d) +
        2 w_r (a_ff - a_d)): with v_cmd = v_T and a_ff = a_T the reference follows a moving target without the
        filter's lag (zero: the filter of control.md 4.4 as it was). A non-finite command is taken as zero
        (brake), a non-finite a_ff as zero; a non-finite position skips the leash; dt <= 0 or non-finite leaves
        the state unchanged. (Written flat: it runs every control step.)
        """
        c = self.cfg
        if not (dt_s > 0.0 and dt_s < math.inf):
            return self._x, self._v, self._a
        cx, cy, cz = v_cmd_ned_m_s
        if not (abs(cx) < math.inf and abs(cy) < math.inf and abs(cz) < math.inf):  # False for NaN too
            cx = cy = cz = 0.0
        fx, fy, fz = a_ff_ned_m_s2
        if not (abs(fx) < math.inf and abs(fy) < math.inf and abs(fz) < math.inf):
            fx = fy = fz = 0.0
        w = c.w_r_rad_s
        w2, w2x = w * w, 2.0 * w
        (xx, xy, xz), (vx, vy, vz), (ax, ay, az) = self._x, self._v, self._a
        dax = (w2 * (cx - vx) + w2x * (fx - ax)) * dt_s
        day = (w2 * (cy - vy) + w2x * (fy - ay)) * dt_s
        daz = (w2 * (cz - vz) + w2x * (fz - az)) * dt_s
        jdt = J_MAX_M_S3 * dt_s
        dn2 = dax * dax + day * day + daz * daz
        if dn2 > jdt * jdt:
            s = jdt / math.sqrt(dn2)
            dax, day, daz = dax * s, day * s, daz * s
        ax += dax
        ay += day
        az += daz
        an2 = ax * ax + ay * ay + az * az
        amax = c.a_max_m_s2
        if an2 > amax * amax:
            s = amax / math.sqrt(an2)
            ax, ay, az = ax * s, ay * s, az * s
        vx, vy, vz = saturate_velocity(vx + ax * dt_s, vy + ay * dt_s, vz + az * dt_s, c.v_max_m_s, c.vz_max_m_s)
        xx, xy, xz = xx + vx * dt_s, xy + vy * dt_s, xz + vz * dt_s
        px, py, pz = p_measured_ned_m
        if abs(px) < math.inf and abs(py) < math.inf and abs(pz) < math.inf:
            ex, ey, ez = xx - px, xy - py, xz - pz
            e2 = ex * ex + ey * ey + ez * ez
            leash = c.leash_m
            if e2 > leash * leash:
                s = leash / math.sqrt(e2)
                xx = px + ex * s
                xy = py + ey * s
                xz = pz + ez * s
        self._x, self._v, self._a = (xx, xy, xz), (vx, vy, vz), (ax, ay, az)
        return self._x, self._v, self._a
