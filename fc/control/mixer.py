"""Inverse mixer for the '+' quadrotor: (U1, U2, U3, U4) -> rotor speeds with saturation priority. Pure.

control.md 1.3. Rotors 1 front, 2 right, 3 rear, 4 left (FRD); U2..U4 are torques about x, y, z FRD.

    O1^2 = U1/(4c_T) + U3/(2 l c_T) + U4/(4c_d)    O2^2 = U1/(4c_T) - U2/(2 l c_T) - U4/(4c_d)
    O3^2 = U1/(4c_T) - U3/(2 l c_T) + U4/(4c_d)    O4^2 = U1/(4c_T) + U2/(2 l c_T) - U4/(4c_d)

Saturation priority: clip U1 to what four rotors can give; keep U1..U3 and shrink U4 by the largest
alpha in [0, 1] that fits; if even U4 = 0 does not fit, drop U4 and scale (U2, U3) by the largest beta;
then clip. The result reports the wrench actually commanded and a `saturated` flag.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from fc.contracts.types import VehicleModel, fast_tuple


class MixerOutput(NamedTuple):
    """Rotor speeds [rad/s], normalised commands u = O/O_max, the wrench kept, and whether it was reshaped."""

    omega_rad_s: tuple[float, float, float, float]
    u: tuple[float, float, float, float]
    wrench: tuple[float, float, float, float]
    saturated: bool


def _largest_scale(base: tuple[float, ...], d: tuple[float, ...], lo: float, hi: float) -> float:
    """Largest a in [0, 1] with lo <= base_i + a d_i <= hi for every i (base assumed inside)."""
    a = 1.0
    for b, di in zip(base, d):
        if di > 0.0 and b + di > hi:
            a = min(a, (hi - b) / di)
        elif di < 0.0 and b + di < lo:
            a = min(a, (lo - b) / di)
    return max(0.0, a)


class Mixer:
    """Inverse mixer with the saturation priority of control.md 1.3."""

    __slots__ = ("_a", "_b", "_c", "_hi", "_lo", "_omax", "_u1_hi", "_u1_lo", "c_d", "c_t", "l")

    def __init__(self, model: VehicleModel):
        self.c_t = model.c_thrust_n_s2
        self.c_d = model.c_drag_nm_s2
        self.l = model.arm_m
        self._omax = model.omega_max_rad_s
        self._lo = model.omega_min_rad_s**2
        self._hi = self._omax**2
        self._u1_lo = 4.0 * self.c_t * self._lo
        self._u1_hi = 4.0 * self.c_t * self._hi
        self._a = 1.0 / (4.0 * self.c_t)
        self._b = 1.0 / (2.0 * self.l * self.c_t)
        self._c = 1.0 / (4.0 * self.c_d)

    def mix(self, u1: float, u2: float, u3: float, u4: float) -> MixerOutput:
        """Rotor speeds for the wrench (U1 [N], U2..U4 [N m]); never NaN for finite input."""
        lo, hi = self._lo, self._hi
        sat = False
        if u1 < self._u1_lo:
            u1, sat = self._u1_lo, True
        elif u1 > self._u1_hi:
            u1, sat = self._u1_hi, True
        t = u1 * self._a
        r = u2 * self._b
        p = u3 * self._b
        y = u4 * self._c
        o1 = t + p + y
        o2 = t - r - y
        o3 = t - p + y
        o4 = t + r - y
        if not (lo <= o1 <= hi and lo <= o2 <= hi and lo <= o3 <= hi and lo <= o4 <= hi):
            sat = True
            base = (t + p, t - r, t - p, t + r)
            if all(lo <= b <= hi for b in base):
                alpha = _largest_scale(base, (y, -y, y, -y), lo, hi)
                u4 *= alpha
                y *= alpha
                o1, o2, o3, o4 = base[0] + y, base[1] - y, base[2] + y, base[3] - y
            else:
                u4 = 0.0
                beta = _largest_scale((t, t, t, t), (p, -r, -p, r), lo, hi)
                u2 *= beta
                u3 *= beta
                o1, o2, o3, o4 = t + beta * p, t - beta * r, t - beta * p, t + beta * r
            o1 = min(hi, max(lo, o1))
            o2 = min(hi, max(lo, o2))
            o3 = min(hi, max(lo, o3))
            o4 = min(hi, max(lo, o4))
        w = (math.sqrt(o1), math.sqrt(o2), math.sqrt(o3), math.sqrt(o4))
        k = 1.0 / self._omax
        return fast_tuple(MixerOutput, (w, (w[0] * k, w[1] * k, w[2] * k, w[3] * k), (u1, u2, u3, u4), sat))
