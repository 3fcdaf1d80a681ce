"""One super-twisting sliding-mode axis law (ST and NT surfaces), written once for all six channels. Pure.

control.md 2.1. A channel x_ddot = f + b u + d with reference (x_d, x_d_dot, x_d_ddot) and errors
e = x - x_d, e_dot = x_dot - x_d_dot. `SmcAxis.update` returns the commanded channel acceleration a_cmd;
the caller inverts its own model, u = b^-1 (a_cmd - f).

    ST:  s = e_dot + lam e                    a_cmd = x_d_ddot - lam e_dot + v
    NT:  s = e + (1/lam) sig(e_dot)^gamma     a_cmd = x_d_ddot - (lam/gamma) sig(e_dot)^(2-gamma) + v
    STA: v = -k1 sig(s)^rho + w,   w_dot = -k2 s/(|s| + delta),   |w| <= w_max

with the discrete-time rules D1-D6 of control.md 2.1 (signed powers only, no |e_dot|^(gamma-1) in a
denominator, forward-Euler integral with clamp, linear patch of sig(s)^rho below s_lin, linear NT damping
below eps, one-step cap of the reaching term).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

from fc.contracts.schema import ConfigError, num
from fc.contracts.types import AxisStatus, mypyc_attr


class Surface(enum.Enum):
    """Which sliding surface an axis uses."""

    ST = "st_smc"
    NT = "nt_st_smc"


@mypyc_attr(native_class=False)
@dataclass(frozen=True, slots=True)
class SmcGains:
    """Gains and discrete-time rules of one axis (units: channel units, e.g. m or rad)."""

    surface: Surface
    lam: float = num(lo=0.0, lo_open=True, hi=100.0, doc="surface slope lambda [1/s]")
    k1: float = num(lo=0.0, hi=1000.0, doc="reaching gain on sig(s)^rho")
    k2: float = num(lo=0.0, hi=1000.0, doc="integral (super-twisting) gain")
    rho: float = num(0.5, lo=0.0, lo_open=True, hi=1.0, doc="reaching exponent (1/2: standard STA)")
    delta: float = num(0.1, lo=0.0, lo_open=True, hi=10.0, doc="smoothing width of the integral term's sign")
    gamma: float = num(4.0 / 3.0, lo=1.0, lo_open=True, hi=2.0, doc="NT exponent p/q, 1 < gamma < 2")
    w_max: float = num(1.0, lo=0.0, hi=100.0, doc="integral clamp |w| <= w_max [channel units/s^2]")
    s_lin: float = num(0.0, lo=0.0, hi=10.0, doc="D4: linear sig(s)^rho below |s| < s_lin (0 = off)")
    eps: float = num(0.0, lo=0.0, hi=10.0, doc="D5: linear NT damping below |e_dot| < eps (0 = off)")

    def validate(self) -> None:
        if self.gamma >= 2.0:
            raise ConfigError("gamma: must be < 2")


class SmcAxis:
    """One channel's super-twisting law with its integral state.

    `error_map` maps the raw error before use (`wrap_pi` for yaw), as simple-pid does.
    """

    __slots__ = (
        "_dt", "_dn", "_eps", "_gamma", "_gm1", "_inv_lam", "_k1", "_k2", "_lam", "_lam_g", "_lin_damp",
        "_lin_gain", "_nt", "_rho", "_s_lin", "_two_m_gamma", "_wmax", "a_cmd", "e", "e_dot", "error_map",
        "gains", "s", "w",
    )

    def __init__(self, gains: SmcGains, dt_s: float, error_map: Callable[[float], float] | None = None):
        if not dt_s > 0.0:
            raise ValueError("dt_s must be > 0")
        self.gains = gains
        self.error_map = error_map
        self._dt = dt_s
        self._nt = gains.surface is Surface.NT
        self._lam = gains.lam
        self._inv_lam = 1.0 / gains.lam
        self._gamma = gains.gamma
        self._gm1 = gains.gamma - 1.0
        self._two_m_gamma = 2.0 - gains.gamma
        self._lam_g = gains.lam / gains.gamma
        self._k1 = gains.k1
        self._k2 = gains.k2
        self._rho = gains.rho
        self._dn = gains.delta
        self._wmax = gains.w_max
        self._s_lin = gains.s_lin
        self._lin_gain = math.pow(gains.s_lin, gains.rho - 1.0) if gains.s_lin > 0.0 else 0.0
        self._eps = gains.eps
        self._lin_damp = self._lam_g * math.pow(gains.eps, 1.0 - gains.gamma) if gains.eps > 0.0 else 0.0
        self.w = 0.0
        self.e = self.e_dot = self.s = self.a_cmd = 0.0

    def status(self) -> AxisStatus:
        """The last step's error, error rate, surface, integral term and command."""
        return AxisStatus(self.e, self.e_dot, self.s, self.w, self.a_cmd)

    def reset(self, w: float = 0.0) -> None:
        """Clear the integral state (bumpless start from `w`)."""
        self.w = max(-self._wmax, min(self._wmax, w))

    def surface(self, e: float, e_dot: float) -> float:
        """The sliding variable s for these errors (no state change)."""
        if self._nt:
            if e_dot > 0.0:
                return e + self._inv_lam * math.pow(e_dot, self._gamma)
            if e_dot < 0.0:
                return e - self._inv_lam * math.pow(-e_dot, self._gamma)
            return e
        return e_dot + self._lam * e

    def update(self, e: float, e_dot: float, xd_ddot: float = 0.0, limit: bool = False) -> float:
        """One control period: returns a_cmd; `limit` (actuators saturated) lets |w| only shrink."""
        if self.error_map is not None:
            e = self.error_map(e)
        if self._nt:
            ae = -e_dot if e_dot < 0.0 else e_dot
            if ae > 0.0:
                pg = math.pow(ae, self._gamma)
                sg = pg if e_dot > 0.0 else -pg
                b_s = self._gamma * self._inv_lam * pg / ae  # (gamma/lam)|e_dot|^(gamma-1), no division by 0
            else:
                sg = 0.0
                b_s = 0.0
            s = e + self._inv_lam * sg
            if ae < self._eps:
                damp = self._lin_damp * e_dot
            elif ae > 0.0:
                d = self._lam_g * math.pow(ae, self._two_m_gamma)
                damp = d if e_dot > 0.0 else -d
            else:
                damp = 0.0
        else:
            s = e_dot + self._lam * e
            damp = self._lam * e_dot
            b_s = 1.0
        a_s = -s if s < 0.0 else s
        # Reaching term k1 sig(s)^rho, linear below s_lin (D4).
        if a_s < self._s_lin:
            r = self._k1 * self._lin_gain * s
        elif a_s > 0.0:
            r = self._k1 * math.pow(a_s, self._rho)
            if s < 0.0:
                r = -r
        else:
            r = 0.0
        # One-step cap (D6): never step past s = 0 within one period.
        if b_s > 0.0:
            step = b_s * self._dt
            if (-r if r < 0.0 else r) * step > a_s:
                r = s / step
        w = self.w
        v = w - r
        a_cmd = xd_ddot - damp + v
        # Integral term after use (D3), clamped (anti-windup); while saturated it may only shrink.
        w_new = w - self._k2 * self._dt * s / (a_s + self._dn)
        wm = self._wmax
        w_new = wm if w_new > wm else -wm if w_new < -wm else w_new
        if limit and abs(w_new) > abs(w):
            w_new = w
        self.w = w_new
        self.e = e
        self.e_dot = e_dot
        self.s = s
        self.a_cmd = a_cmd
        return a_cmd
