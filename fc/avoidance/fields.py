"""The two field variants as compositions of `terms`: `KhatibField` and `DynamicField`.

Each variant owns its per-obstacle `contribution` (the one definition both evaluation paths call), its
float scan over `Obstacle` sequences, and its part of the numpy cull (`cull_radius_m`, `select`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from fc.avoidance.config import ApfConfig
from fc.avoidance.terms import (
    attraction_m_s,
    braking_rho_m,
    closest_approach,
    goal_weight,
    khatib_gain_m_s,
    repulsion_m_s,
    unit_e3_cross,
    unit_of,
)
from fc.contracts.types import ZERO3, Obstacle, Vec3

if TYPE_CHECKING:
    from fc.avoidance.sidestep import Sidestep

# float scan result: repulsion sum (unweighted) [m/s], smallest clearance [m], obstacles within rho_0
ScanResult = tuple[float, float, float, float, int]
_TINY = 1e-300  # added to divisors that may be 0 when their numerator is then 0 too

vecdot = np.vecdot if hasattr(np, "vecdot") else (lambda a, b, axis=-1: (a * b).sum(axis=axis))


class KhatibField:
    """Plain Khatib (control.md 4.1): attraction k_p (p_T - p); per obstacle m(rho) n; no goal weight."""

    __slots__ = ("_reach_a", "cfg", "eta_m3_s", "inv_rho_0_1_m", "reach_m")

    def __init__(self, cfg: ApfConfig, eta_m3_s: float) -> None:
        self.cfg = cfg
        self.eta_m3_s = eta_m3_s
        self.inv_rho_0_1_m = 1.0 / cfg.rho_0_m
        # an obstacle whose clearance is above this cannot contribute (the margin absorbs rounding between paths)
        self.reach_m = cfg.rho_0_m + 1e-6
        self._reach_a = np.array(self.reach_m)

    def reset(self) -> None:
        """Nothing latched."""

    def goal_terms(self, k_p_1_s: float, ex: float, ey: float, ez: float, dist_m: float,
                   v_target_ned_m_s: Vec3) -> tuple[float, float, float, float]:
        """Attraction k_p e [m/s] for e = p_T - p (the target's velocity is not matched), repulsion weight 1."""
        ax, ay, az = attraction_m_s(k_p_1_s, ex, ey, ez, ZERO3)
        return ax, ay, az, 1.0

    def contribution(self, oid: str, dx: float, dy: float, dz: float, d: float, rho: float, rr: float,
                     wx: float, wy: float, wz: float, dv2: float, ux: float, uy: float, uz: float) -> Vec3:
        """m(rho) n of one obstacle [m/s] (dp = p - c, d = |dp|, rho = d - rr; w, dv2 unused)."""
        c = self.cfg
        nx, ny, nz = unit_of(dx, dy, dz, d) or unit_e3_cross(ux, uy)
        m = khatib_gain_m_s(rho, self.eta_m3_s, c.rho_min_m, c.rho_0_m, self.inv_rho_0_1_m)
        if m is None:
            return (0.0, 0.0, 0.0)
        return repulsion_m_s(m, nx, ny, nz, ux, uy, uz, c.k_t, None, oid, c.tangent_min)

    def scan(self, obstacles: Sequence[Obstacle], px: float, py: float, pz: float, vx: float, vy: float, vz: float,
             ux: float, uy: float, uz: float, sidestep: Sidestep | None) -> ScanResult:
        """Sum the contributions of the obstacles within reach; clearance statistics over all."""
        r_uav, rho_0, reach = self.cfg.r_uav_m, self.cfg.rho_0_m, self.reach_m
        sqrt = math.sqrt
        contrib = self.contribution
        fx = fy = fz = 0.0
        min_rho = math.inf
        n_active = 0
        for o in obstacles:
            cx, cy, cz = o.p_ned_m
            dx, dy, dz = px - cx, py - cy, pz - cz
            d = sqrt(dx * dx + dy * dy + dz * dz)
            rr = o.radius_m + r_uav
            rho = d - rr
            if rho < min_rho:
                min_rho = rho
            if rho < rho_0:
                n_active += 1
            if not rho < reach:
                continue
            gx, gy, gz = contrib(o.id, dx, dy, dz, d, rho, rr, 0.0, 0.0, 0.0, 0.0, ux, uy, uz)
            fx += gx
            fy += gy
            fz += gz
        return fx, fy, fz, min_rho, n_active

    def cull_radius_m(self, speed_bound_m_s: float) -> float:
        """Clearance beyond which no row can contribute (numpy cull)."""
        return self.reach_m

    def select(self, rho: np.ndarray, dpw: np.ndarray, gram: np.ndarray,
               rr: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Indices of the near rows that may contribute (a superset); no predicted term, so no line clearance."""
        return (rho < self._reach_a).nonzero()[0], None


class DynamicField:
    """The dynamic field (control.md 4.2-4.3): v_T + k_p e, and per obstacle the Khatib push on the
    braking-distance clearance plus a predicted closest-approach virtual obstacle, each with the tangential
    term (tangent latched per id), all weighted by w_g."""

    __slots__ = ("_inv_2a_a", "_kappa_a", "_neg_t_clip_a", "_neg_t_h_a", "_params", "_reach_a", "_tiny_a", "_zero_a",
                 "cfg", "eta_m3_s", "inv_2a_s2_m", "inv_rho_0_1_m", "reach_m", "tangents", "tangents_pred")

    def __init__(self, cfg: ApfConfig, eta_m3_s: float) -> None:
        c = self.cfg = cfg
        self.eta_m3_s = eta_m3_s
        self.inv_rho_0_1_m = 1.0 / c.rho_0_m
        self.inv_2a_s2_m = 0.5 / c.a_max_m_s2
        # an obstacle whose clearance, less what relative motion can remove within T_h or a braking
        # distance, is above this cannot contribute (the margin absorbs rounding between paths)
        self.reach_m = c.rho_0_m + 1e-6
        # the terms' parameters, in `contribution`'s order (one attribute load per call)
        self._params = (eta_m3_s, c.rho_min_m, c.rho_0_m, self.inv_rho_0_1_m, self.inv_2a_s2_m, c.k_t, c.tangent_min,
                        c.kappa_m_s, c.t_h_s)
        self.tangents: dict[str, Vec3] = {}  # latched tangent per obstacle id (real obstacles)
        self.tangents_pred: dict[str, Vec3] = {}  # ... and per predicted virtual obstacle
        # the numpy cull's constants as 0-d arrays (a Python float operand costs a conversion per operation)
        self._zero_a, self._tiny_a, self._reach_a = np.array(0.0), np.array(_TINY), np.array(self.reach_m)
        self._inv_2a_a, self._kappa_a = np.array(self.inv_2a_s2_m), np.array(c.kappa_m_s)
        self._neg_t_h_a = np.array(-c.t_h_s - 1e-9)
        # the line clearance is also the sidestep's prefilter: over [0, T], T >= the sidestep's horizon and lag
        self._neg_t_clip_a = np.array(-max(c.t_h_s, c.vo_t_h_s, c.vo_lag_s) - 1e-9)

    def reset(self) -> None:
        """Forget the latched tangents."""
        self.tangents.clear()
        self.tangents_pred.clear()

    def goal_terms(self, k_p_1_s: float, ex: float, ey: float, ez: float, dist_m: float,
                   v_target_ned_m_s: Vec3) -> tuple[float, float, float, float]:
        """Attraction matching the target's velocity, v_T + k_p e [m/s] for e = p_T - p, and w_g."""
        ax, ay, az = attraction_m_s(k_p_1_s, ex, ey, ez, v_target_ned_m_s)
        return ax, ay, az, goal_weight(dist_m, self.cfg.rho_0_m, self.inv_rho_0_1_m)

    def contribution(self, oid: str, dx: float, dy: float, dz: float, d: float, rho: float, rr: float,
                     wx: float, wy: float, wz: float, dv2: float, ux: float, uy: float, uz: float) -> Vec3:
        """Unweighted repulsion of one obstacle, real and predicted: sum of m_i (n_i + k_t max(0, -u.n_i) t_i).

        (dx, dy, dz) = p - c, d = its norm, rr = r + r_uav, rho = d - rr, w = v - v_ob, dv2 = |w|^2.
        """
        eta, rho_min, rho_0, inv_rho0, inv_2a, k_t, t_min, kappa, t_h = self._params
        # at the centre: push sideways of the goal line (East without a goal)
        n = unit_of(dx, dy, dz, d) or unit_e3_cross(ux, uy)
        nx, ny, nz = n
        fx = fy = fz = 0.0
        m = khatib_gain_m_s(braking_rho_m(rho, wx, wy, wz, nx, ny, nz, inv_2a), eta, rho_min, rho_0, inv_rho0)
        if m is not None:
            fx, fy, fz = repulsion_m_s(m, nx, ny, nz, ux, uy, uz, k_t, self.tangents, oid, t_min)
        pred = closest_approach(dx, dy, dz, wx, wy, wz, dv2, rr, kappa, t_h)
        if pred is not None:
            rho_p, qx, qy, qz, dq = pred
            m = khatib_gain_m_s(rho_p, eta, rho_min, rho_0, inv_rho0)
            if m is not None:
                mx, my, mz = unit_of(qx, qy, qz, dq) or n
                gx, gy, gz = repulsion_m_s(m, mx, my, mz, ux, uy, uz, k_t, self.tangents_pred, oid, t_min)
                fx, fy, fz = fx + gx, fy + gy, fz + gz
        return (fx, fy, fz)

    def scan(self, obstacles: Sequence[Obstacle], px: float, py: float, pz: float, vx: float, vy: float, vz: float,
             ux: float, uy: float, uz: float, sidestep: Sidestep | None) -> ScanResult:
        """Sum the contributions of the obstacles that can act; clearance statistics over all; the
        sidestep's threats collected on the way (its prefilter, `Sidestep.reach_m`)."""
        c = self.cfg
        rho_0, r_uav, t_h, inv_2a, reach = c.rho_0_m, c.r_uav_m, c.t_h_s, self.inv_2a_s2_m, self.reach_m
        sqrt = math.sqrt
        contrib = self.contribution
        threats = None
        vo_margin = vo_t = vo_reach = rho_brake = 0.0
        if sidestep is not None:
            threats = sidestep.threats
            vo_margin, vo_t, rho_brake = sidestep.margin_m, sidestep.horizon_s, sidestep.rho_brake_m
            vo_reach = sidestep.reach_m(vx, vy, vz)
        fx = fy = fz = 0.0
        min_rho = math.inf
        n_active = 0
        for o in obstacles:
            cx, cy, cz = o.p_ned_m
            dx, dy, dz = px - cx, py - cy, pz - cz
            d = sqrt(dx * dx + dy * dy + dz * dz)
            rr = o.radius_m + r_uav
            rho = d - rr
            if rho < min_rho:
                min_rho = rho
            if rho < rho_0:
                n_active += 1
            ovx, ovy, ovz = o.v_ned_m_s
            if threats is not None:
                sv = ovx * ovx + ovy * ovy + ovz * ovz
                if sv < math.inf:
                    if rho - vo_margin < sqrt(sv) * vo_t + vo_reach or rho < rho_brake:
                        threats.append((o.id, dx, dy, dz, ovx, ovy, ovz, rr))
                elif rho - vo_margin < vo_reach or rho < rho_brake:  # bad velocity: taken as static
                    threats.append((o.id, dx, dy, dz, 0.0, 0.0, 0.0, rr))
            wx, wy, wz = vx - ovx, vy - ovy, vz - ovz
            if not rho < reach:
                # beyond rho_0 only approaching obstacles, (p - c).(v - v_ob) < 0, can act (braking
                # distance, prediction); bound what they can take off the clearance within T_h
                if dx * wx + dy * wy + dz * wz >= 0.0:
                    continue
                dv2 = wx * wx + wy * wy + wz * wz
                if not dv2 < math.inf:  # non-finite obstacle velocity: take the obstacle as static
                    wx, wy, wz = vx, vy, vz
                    dv2 = vx * vx + vy * vy + vz * vz
                dvn = sqrt(dv2)
                b = dvn * inv_2a
                if not rho - dvn * (t_h if t_h > b else b) < reach:
                    continue
            else:
                dv2 = wx * wx + wy * wy + wz * wz
                if not dv2 < math.inf:
                    wx, wy, wz = vx, vy, vz
                    dv2 = vx * vx + vy * vy + vz * vz
            gx, gy, gz = contrib(o.id, dx, dy, dz, d, rho, rr, wx, wy, wz, dv2, ux, uy, uz)
            fx += gx
            fy += gy
            fz += gz
        return fx, fy, fz, min_rho, n_active

    def cull_radius_m(self, speed_bound_m_s: float) -> float:
        """Clearance beyond which no row can contribute, for relative speeds up to `speed_bound_m_s` (numpy cull)."""
        s_max = speed_bound_m_s
        return self.reach_m + s_max * max(s_max * self.inv_2a_s2_m, self.cfg.t_h_s)

    def select(self, rho: np.ndarray, dpw: np.ndarray, gram: np.ndarray,
               rr: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Indices of the near rows whose real or predicted term may act (a superset, decided by
        `contribution`), and each row's clearance of its measured relative line over [0, T].

        `dpw` = (p - c, v - v_ob) per row, `gram` their dot products, `rr` = r + r_uav.
        """
        w = dpw[1]  # v - v_ob
        dot = gram[0, 1]  # (p - c).(v - v_ob)
        dv2 = gram[1, 1]
        # real term: rho_eff = rho - v_ro^2 / (2 a) >= rho - |dv|^2 / (2 a)
        act = rho - dv2 * self._inv_2a_a < self._reach_a
        # predicted term: t* = -dot / dv2 in (0, T_h), |dp + dv t*| - rr + kappa t* < rho_0. With t the
        # closest time clipped to [0, T] (T >= T_h), |dp + dv t| <= that distance whenever t* is in
        # range, so |dp + dv t| - rr + kappa t < reach is a superset (decided by the scalar code)
        # (t* <= 0 needs no test of its own: then t = 0 and the test is rho < reach, as the real term's)
        x = dot / (dv2 + self._tiny_a)  # -t*
        tn = np.minimum(x, self._zero_a)
        np.maximum(tn, self._neg_t_clip_a, out=tn)  # -t
        qv = w * tn
        np.subtract(dpw[0], qv, out=qv)  # dp + dv t
        mq = vecdot(qv, qv, axis=0)
        np.sqrt(mq, out=mq)
        mq -= rr  # clearance of the measured line's closest point over [0, T]
        act |= (x > self._neg_t_h_a) & (mq - self._kappa_a * tn < self._reach_a)
        return act.nonzero()[0], mq


Field = KhatibField | DynamicField
