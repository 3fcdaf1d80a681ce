"""`Sidestep`: the velocity-obstacle sidestep and brake applied to the dynamic field's saturated command.

Threats are collected by the field's scan (or from the numpy cull's near rows); `apply` then opens every
predicted miss distance that is too short, limits the approach speeds to what can be stopped in time, and
consumes the threats.
"""

from __future__ import annotations

import math

import numpy as np

from fc.avoidance.config import ApfConfig
from fc.avoidance.terms import EPS_M, EPS_V2, add_with_priority_m_s, unit_e3_cross
from fc.contracts.types import Vec3

# a threat: id, p - c [m], v_ob [m/s], r + r_uav [m]
Threat = tuple[str, float, float, float, float, float, float, float]
_T_MIN_S = 0.1  # the time to a closest approach is taken as at least this [s]


class Sidestep:
    """Velocity-obstacle sidestep and brake (`vo_*` parameters; not in control.md: fc/avoidance/README.md), with its
    latched directions.

    The vehicle is predicted to keep its measured velocity `v` for the response lag tau = vo_lag_s and
    to fly the command `c` afterwards. Per obstacle (dp = p - c_ob, moving at v_ob): the offset after the lag
    is dp' = dp + (v - v_ob) tau and the closest approach from there, with w = c - v_ob, is q = dp' + w t*
    at t* = -(dp'.w)/|w|^2 after the lag. If that approach is closing, comes within vo_t_h_s of now and
    misses by less than R = r + r_uav + vo_margin, the command gets vo_k (R - |q|) / max(t*, t_min) along
    unit(q): the miss is opened to R across the relative path, not along it. (A closest approach already
    inside the lag window counts with t* = t_min.) Head-on (|q| ~ 0): a latched horizontal normal of w.
    The sidesteps add up and keep priority in the speed limits; then the brake caps the approach speed to
    every threat at what the lag and a_max can stop within its clearance.

    Prefilter (`reach_m`, `cull_radius_m`): what the vehicle can close on a point within the horizon is
    |v| min(lag, T_h) for the lag, then at most v_lim = |(v_max, vz_max)| (the saturated command); an
    obstacle adds |v_ob| T_h. The brake acts only below `rho_brake_m`, where v_b(rho) < v_lim.
    """

    __slots__ = ("_after_s", "_cfg", "_far_m", "_ids", "_lag_s", "_miss_m", "_ob_t_s", "_rho_brake_a", "_rows",
                 "horizon_s", "last_threats", "margin_m", "rho_brake_m", "sides", "threats")

    def __init__(self, cfg: ApfConfig) -> None:
        c = self._cfg = cfg
        self.margin_m = c.vo_margin_m
        self.horizon_s = c.vo_t_h_s
        v_lim = math.hypot(c.v_max_m_s, c.vz_max_m_s)
        self._lag_s = lag = min(c.vo_lag_s, c.vo_t_h_s)
        self._far_m = v_lim * (c.vo_t_h_s - lag)  # what the command can close after the lag [m]
        self._ob_t_s = c.vo_t_h_s - lag
        self.rho_brake_m = 0.5 * c.a_max_m_s2 * ((v_lim / c.a_max_m_s2 + c.vo_lag_s) ** 2 - c.vo_lag_s ** 2)
        self._after_s = max(c.vo_t_h_s - c.vo_lag_s, 0.0)
        self._miss_m = c.vo_margin_m + 1e-6  # the row prefilter's miss distance beyond r + r_uav
        self._rho_brake_a = np.array(self.rho_brake_m + 1e-6)
        self.threats: list[Threat] = []
        self.last_threats: list[Threat] = []  # the threats the last `apply` consumed (the local planner reads them)
        self.sides: dict[str, Vec3] = {}  # latched sidestep direction per obstacle id (head-on encounters)
        self._rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._ids: tuple[str, ...] = ()

    def reset(self) -> None:
        """Forget the latched directions."""
        self.sides.clear()

    def discard(self) -> None:
        """Drop the threats collected since the last `apply` (the planner did not apply this update's sidestep)."""
        self.threats.clear()
        self._rows = None

    def reach_m(self, vx: float, vy: float, vz: float) -> float:
        """What the vehicle moving at v [m/s] can close on a static point within the horizon [m]."""
        return math.sqrt(vx * vx + vy * vy + vz * vz) * min(self._cfg.vo_lag_s, self.horizon_s) + self._far_m

    def cull_radius_m(self, speed_bound_m_s: float, v_ob_max_m_s: float) -> float:
        """Clearance beyond which no row can be a threat (numpy cull), for |v| + max |v_ob| <= speed_bound."""
        return max(self.margin_m + self._far_m + speed_bound_m_s * self._lag_s + v_ob_max_m_s * self._ob_t_s,
                   self.rho_brake_m)

    def defer_rows(self, rows: np.ndarray, rho: np.ndarray, line_rho: np.ndarray, ids: tuple[str, ...]) -> None:
        """Keep the numpy cull's near rows (data, r + r_uav, index), their clearance and the clearance of
        their measured relative line over [0, T]: `apply` takes its threats from them."""
        self._rows = (rows, rho, line_rho)
        self._ids = ids

    def _collect_rows(self, cx: float, cy: float, cz: float, px: float, py: float, pz: float, vx: float,
                      vy: float, vz: float) -> None:
        """Append the deferred rows that `apply` may act on (a superset).

        From the measured relative motion dp + w t (w = v - v_ob) only: the sidestep acts on an approach
        inside the lag window closer than R = r + r_uav + vo_margin (on that line), or on one after the lag
        along e + w_c t with w_c = w + g, g = c - v, whose point at t_c <= T_h - lag is |g| t_c from the
        measured line's point at lag + t_c. So the measured line's closest point over [0, max(T_h, lag)] is
        within R + |g| max(T_h - lag, 0) for every obstacle it can act on; the brake adds the clearances
        below `rho_brake_m`.
        """
        assert self._rows is not None
        rows, rho, mq = self._rows
        gx, gy, gz = cx - vx, cy - vy, cz - vz
        threat = mq < np.array(self._miss_m + math.sqrt(gx * gx + gy * gy + gz * gz) * self._after_s)
        threat |= rho < self._rho_brake_a
        sel = threat.nonzero()[0]
        if sel.size:
            ids = self._ids
            r_uav = self._cfg.r_uav_m
            append = self.threats.append
            # the float operations of the float scan on the raw rows
            for ox, oy, oz, ovx, ovy, ovz, r, _, i in rows.take(sel, axis=1).T.tolist():
                append((ids[int(i)], px - ox, py - oy, pz - oz, ovx, ovy, ovz, r + r_uav))

    def apply(self, px: float, py: float, pz: float, vx: float, vy: float, vz: float, cx: float, cy: float,
              cz: float) -> Vec3:
        """The command `c` [m/s] with the sidesteps added and the approach speeds braked, for the vehicle
        at p [m] moving at v [m/s]. Consumes the threats collected since the last call."""
        if self._rows is not None:
            self._collect_rows(cx, cy, cz, px, py, pz, vx, vy, vz)
            self._rows = None
        if self.threats:
            sx, sy, sz = self._sidestep_sum(vx, vy, vz, cx, cy, cz)
            if not (sx == 0.0 and sy == 0.0 and sz == 0.0):
                cx, cy, cz = add_with_priority_m_s(cx, cy, cz, sx, sy, sz, self._cfg.v_max_m_s,
                                                   self._cfg.vz_max_m_s)
            cx, cy, cz = self._brake(cx, cy, cz)
            self.last_threats, self.threats = self.threats, self.last_threats
            self.threats.clear()
        else:
            self.last_threats.clear()
        return cx, cy, cz

    def _sidestep_sum(self, vx: float, vy: float, vz: float, cx: float, cy: float, cz: float) -> Vec3:
        """Sum of the sidestep velocities [m/s] of the collected threats (see the class docstring)."""
        c = self._cfg
        sqrt = math.sqrt
        margin, horizon, k, lag = c.vo_margin_m, c.vo_t_h_s, c.vo_k, c.vo_lag_s
        t_min = _T_MIN_S
        sx = sy = sz = 0.0
        for key, dx, dy, dz, ovx, ovy, ovz, rr in self.threats:
            r_s = rr + margin
            # lag phase: the measured relative velocity
            ux, uy, uz = vx - ovx, vy - ovy, vz - ovz
            u2 = ux * ux + uy * uy + uz * uz
            t1 = -(dx * ux + dy * uy + dz * uz) / u2 if u2 > EPS_V2 else 0.0
            if 0.0 < t1 < lag:
                qx, qy, qz = dx + ux * t1, dy + uy * t1, dz + uz * t1
                q2 = qx * qx + qy * qy + qz * qz
                if q2 < r_s * r_s:
                    # closest approach inside the lag window: as urgent as it gets
                    ex, ey, ez = self._latch_side(key, qx, qy, qz, q2, ux, uy, uz)
                    dv = k * (r_s - sqrt(q2)) / t_min
                    sx, sy, sz = sx + dv * ex, sy + dv * ey, sz + dv * ez
                    continue
            ex, ey, ez = dx + ux * lag, dy + uy * lag, dz + uz * lag
            wx, wy, wz = cx - ovx, cy - ovy, cz - ovz
            w2 = wx * wx + wy * wy + wz * wz
            if not w2 > EPS_V2:
                continue
            b = -(ex * wx + ey * wy + ez * wz)
            if b <= 0.0:
                continue  # not closing after the lag
            t_c = b / w2
            if t_c + lag > horizon:
                continue
            qx, qy, qz = ex + wx * t_c, ey + wy * t_c, ez + wz * t_c
            q2 = qx * qx + qy * qy + qz * qz
            if q2 >= r_s * r_s:
                continue
            side = self._latch_side(key, qx, qy, qz, q2, wx, wy, wz)
            dv = k * (r_s - sqrt(q2)) / (t_c if t_c > t_min else t_min)
            sx, sy, sz = sx + dv * side[0], sy + dv * side[1], sz + dv * side[2]
        return sx, sy, sz

    def _brake(self, cx: float, cy: float, cz: float) -> Vec3:
        """Never fly at a threat faster than the lag and a_max can stop within the clearance (plus what a
        receding obstacle opens by itself). Beyond rho_brake v_b >= v_lim >= |c| >= the approach speed:
        no cut (1 mm spare for rounding)."""
        c = self._cfg
        sqrt = math.sqrt
        lag = c.vo_lag_s
        a_b, rho_brake = c.a_max_m_s2, self.rho_brake_m + 1e-3
        for _, dx, dy, dz, ovx, ovy, ovz, rr in self.threats:
            d2 = dx * dx + dy * dy + dz * dz
            r_b = rr + rho_brake
            if d2 >= r_b * r_b:
                continue
            d = sqrt(d2)
            if not d > EPS_M:
                continue
            nx, ny, nz = dx / d, dy / d, dz / d
            approach = -(cx * nx + cy * ny + cz * nz)
            if approach <= 0.0:
                continue
            rho = d - rr
            v_b = a_b * (sqrt(lag * lag + 2.0 * rho / a_b) - lag) if rho > 0.0 else 0.0
            recede = -(ovx * nx + ovy * ny + ovz * nz)
            if recede > 0.0:
                v_b += recede
            if approach > v_b:
                cut = approach - v_b
                cx, cy, cz = cx + cut * nx, cy + cut * ny, cz + cut * nz
        return cx, cy, cz

    def _latch_side(self, key: str, qx: float, qy: float, qz: float, q2: float, wx: float, wy: float,
                    wz: float) -> Vec3:
        """Latch unit(q) as the sidestep direction of `key`; keep the latch (first: unit(e3 x w)) if q ~ 0."""
        sides = self.sides
        if q2 > 1e-6:
            inv = 1.0 / math.sqrt(q2)
            side = sides[key] = (qx * inv, qy * inv, qz * inv)
            return side
        side = sides.get(key)
        if side is None:
            side = sides[key] = unit_e3_cross(wx, wy)
        return side
