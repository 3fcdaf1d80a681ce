"""The avoidance field's terms (control.md 4.1-4.3), each written once as a pure function of floats.

The variants in `fields` compose them; both evaluation paths (`fields` scan, `arrays` scan) call them, so
the float operations are the same everywhere. Vectors are passed as separate components (a tuple per call
costs more than the term in CPython); saturation is `saturate_velocity`, shared with the reference generator.
"""

from __future__ import annotations

import math

from fc.contracts.types import Vec3
from fc.control.refgen import saturate_velocity

__all__ = ["EPS_M", "EPS_V2", "FLOOR_GAIN_1_S", "add_with_priority_m_s", "attraction_m_s", "braking_rho_m",
           "closest_approach", "floor_limit_m_s", "full_speed_m_s", "goal_weight", "inside_exit_m_s",
           "khatib_gain_m_s", "latched_tangent", "repulsion_m_s", "saturate_velocity", "unit_e3_cross", "unit_of"]

EPS_M = 1e-9  # lengths below this are "zero" for normalisation [m]
EPS_V2 = 1e-12  # squared relative speeds below this are "no relative motion" [m^2/s^2]
FLOOR_GAIN_1_S = 1.0  # over the floor, a push down is at most this times the height above it [m/s per m]


def unit_e3_cross(ax: float, ay: float) -> Vec3:
    """unit(e3 x a) = unit(-a_y, a_x, 0): to the right of a seen from above; East when a is vertical or zero."""
    h = math.hypot(ax, ay)
    if h > EPS_M:
        return (-ay / h, ax / h, 0.0)
    return (0.0, 1.0, 0.0)


def unit_of(x: float, y: float, z: float, norm: float) -> Vec3 | None:
    """(x, y, z) / norm, or None when the norm is below EPS_M (the caller picks the fallback)."""
    if norm > EPS_M:
        inv = 1.0 / norm
        return (x * inv, y * inv, z * inv)
    return None


def attraction_m_s(k_p_1_s: float, ex_m: float, ey_m: float, ez_m: float, v_target_ned_m_s: Vec3) -> Vec3:
    """Attraction with target velocity matching, v_T + k_p (p_T - p) [m/s], for the offset e = p_T - p [m].

    Without matching pass v_T = ZERO3 (a follower without v_T lags by |v_T| / k_p).
    """
    return (v_target_ned_m_s[0] + k_p_1_s * ex_m, v_target_ned_m_s[1] + k_p_1_s * ey_m,
            v_target_ned_m_s[2] + k_p_1_s * ez_m)


def goal_weight(dist_m: float, rho_0_m: float, inv_rho_0_1_m: float) -> float:
    """w_g = min(|p_T - p| / rho_0, 1), the weight on every repulsion term (goal-nonreachable fix)."""
    return dist_m * inv_rho_0_1_m if dist_m < rho_0_m else 1.0


def braking_rho_m(rho_m: float, wx: float, wy: float, wz: float, nx: float, ny: float, nz: float,
                  inv_2a_s2_m: float) -> float:
    """rho_eff = rho - v_RO^2 / (2 a_max) while approaching (v_RO = -(w . n) > 0, w = v - v_ob), else rho [m]."""
    v_ro = -(wx * nx + wy * ny + wz * nz)
    return rho_m - v_ro * v_ro * inv_2a_s2_m if v_ro > 0.0 else rho_m


def khatib_gain_m_s(rho_m: float, eta_m3_s: float, rho_min_m: float, rho_0_m: float,
                    inv_rho_0_1_m: float) -> float | None:
    """Khatib magnitude eta (1/rho' - 1/rho_0) / rho'^2 [m/s] on rho' = max(rho, rho_min); None if rho' >= rho_0."""
    rp = rho_m if rho_m > rho_min_m else rho_min_m
    if rp < rho_0_m:
        return eta_m3_s * (1.0 / rp - inv_rho_0_1_m) / (rp * rp)
    return None


def closest_approach(dx: float, dy: float, dz: float, wx: float, wy: float, wz: float, dv2: float, rr_m: float,
                     kappa_m_s: float, t_h_s: float) -> tuple[float, float, float, float, float] | None:
    """The predicted virtual obstacle: (rho_p, q, |q|) with q = dp + w t*, or None (no approach within T_h).

    dp = p - c, w = v - v_ob, dv2 = |w|^2, t* = -(dp . w) / |w|^2 in (0, T_h);
    rho_p = |q| - (r + r_uav) + kappa t* [m], the clearance penalised by the time to it.
    """
    if not dv2 > EPS_V2:
        return None
    ts = -(dx * wx + dy * wy + dz * wz) / dv2
    if not 0.0 < ts < t_h_s:
        return None
    qx, qy, qz = dx + wx * ts, dy + wy * ts, dz + wz * ts
    dq = math.sqrt(qx * qx + qy * qy + qz * qz)
    return (dq - rr_m + kappa_m_s * ts, qx, qy, qz, dq)


def latched_tangent(latch: dict[str, Vec3], key: str, nx: float, ny: float, nz: float, ux: float, uy: float,
                    uz: float, un: float, tangent_min: float) -> Vec3:
    """t = unit(u_T - (u_T . n) n), latched per id; the latch (first: unit(e3 x n)) while that is shorter
    than `tangent_min`. `un` = u_T . n."""
    sx, sy, sz = ux - un * nx, uy - un * ny, uz - un * nz
    s = math.sqrt(sx * sx + sy * sy + sz * sz)
    if s >= tangent_min and s > EPS_M:
        inv = 1.0 / s
        t = (sx * inv, sy * inv, sz * inv)
        latch[key] = t
        return t
    t_old = latch.get(key)
    if t_old is None:
        t_old = unit_e3_cross(nx, ny)
        latch[key] = t_old
    return t_old


def repulsion_m_s(m_m_s: float, nx: float, ny: float, nz: float, ux: float, uy: float, uz: float, k_t: float,
                  latch: dict[str, Vec3] | None, key: str, tangent_min: float) -> Vec3:
    """m (n + k_t max(0, -u_T . n) t) [m/s]: the push along n plus the tangential term round an obstacle ahead.

    `latch` None: no tangential term (plain Khatib, m n).
    """
    gx, gy, gz = nx, ny, nz
    if latch is not None:
        un = ux * nx + uy * ny + uz * nz
        if un < 0.0:
            tx, ty, tz = latched_tangent(latch, key, nx, ny, nz, ux, uy, uz, un, tangent_min)
            wt = -un * k_t
            gx, gy, gz = gx + wt * tx, gy + wt * ty, gz + wt * tz
    return (m_m_s * gx, m_m_s * gy, m_m_s * gz)


def add_with_priority_m_s(bx: float, by: float, bz: float, sx: float, sy: float, sz: float, v_max_m_s: float,
                          vz_max_m_s: float) -> Vec3:
    """b + s within the limits, s first [m/s]: the horizontal part of b is shrunk (never s) to keep
    |v_h| <= v_max; if s alone exceeds the limits it is saturated itself. Vertical: clamped to +-vz_max."""
    v_max = v_max_m_s
    s2 = sx * sx + sy * sy
    if s2 >= v_max * v_max:
        return saturate_velocity(sx, sy, sz + bz, v_max, vz_max_m_s)
    hx, hy = bx + sx, by + sy
    if hx * hx + hy * hy > v_max * v_max:
        # largest k in [0, 1] with |k b_h + s_h| = v_max
        bb = bx * bx + by * by
        bs = bx * sx + by * sy
        k = (-bs + math.sqrt(max(bs * bs - bb * (s2 - v_max * v_max), 0.0))) / bb
        hx, hy = k * bx + sx, k * by + sy
    vz = bz + sz
    return hx, hy, (vz_max_m_s if vz > vz_max_m_s else -vz_max_m_s if vz < -vz_max_m_s else vz)


def floor_limit_m_s(vz_m_s: float, pz_m: float, floor_z_m: float, vz_attraction_m_s: float) -> float:
    """The vertical command [m/s] (NED, + down) over a floor at z `floor_z_m`: down no faster than
    FLOOR_GAIN_1_S times the height above the floor (at or below it: not down), unless the attraction alone
    asks for more; never changed upwards. Without repulsion or sidestep it changes nothing."""
    lim = (floor_z_m - pz_m) * FLOOR_GAIN_1_S
    if vz_attraction_m_s > lim:
        lim = vz_attraction_m_s
    if lim < 0.0:
        lim = 0.0
    return vz_m_s if vz_m_s <= lim else lim


def full_speed_m_s(x: float, y: float, z: float, v_max_m_s: float, vz_max_m_s: float) -> Vec3:
    """(x, y, z) scaled (direction kept) to the largest speed within |v_h| <= v_max and |v_z| <= vz_max [m/s]."""
    h = math.hypot(x, y)
    k = math.inf
    if h > EPS_M:
        k = v_max_m_s / h
    if abs(z) > EPS_M:
        kz = vz_max_m_s / abs(z)
        if kz < k:
            k = kz
    if k == math.inf:
        return (0.0, 0.0, 0.0)
    return (x * k, y * k, z * k)


def inside_exit_m_s(dx: float, dy: float, dz: float, rr_m: float, ux: float, uy: float, pz_m: float,
                    floor_z_m: float | None, v_max_m_s: float, vz_max_m_s: float) -> tuple[float, float, float, float]:
    """The shortest free way out of a sphere of radius rr = r + r_uav the vehicle is in: (unit direction, depth).

    dp = p - c; depth = rr - |dp| (<= 0: not inside, zeros). Of radially out (unit(dp); at the centre sideways of
    the goal line u), horizontally out and straight up, the one that reaches the surface first at full speed
    (`full_speed_m_s`), radially only if it does not end below the floor `floor_z_m` (None: no floor).
    """
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    depth = rr_m - d
    if not depth > 0.0:
        return (0.0, 0.0, 0.0, 0.0)
    dh = math.hypot(dx, dy)
    hx, hy, _ = (dx / dh, dy / dh, 0.0) if dh > EPS_M else unit_e3_cross(ux, uy)
    options: list[tuple[Vec3, float]] = [((hx, hy, 0.0), math.sqrt(max(rr_m * rr_m - dz * dz, 0.0)) - dh),
                                         ((0.0, 0.0, -1.0), dz + math.sqrt(max(rr_m * rr_m - dh * dh, 0.0)))]
    n = unit_of(dx, dy, dz, d) or (hx, hy, 0.0)
    if floor_z_m is None or n[2] <= 0.0 or pz_m + n[2] * depth <= floor_z_m:
        options.append((n, depth))
    best, best_t = options[0][0], math.inf
    for e, dist in options:
        vx, vy, vz = full_speed_m_s(e[0], e[1], e[2], v_max_m_s, vz_max_m_s)
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        t = max(dist, 0.0) / speed if speed > 0.0 else math.inf
        if t < best_t:
            best, best_t = e, t
    return (best[0], best[1], best[2], depth)
