"""Rotation helpers in our one convention (NED world, FRD body, ZYX Euler, q_wxyz FRD->NED). Pure.

Plain floats, no numpy: these run several times per control step. Shared by fc, sim and gcs.
"""

from __future__ import annotations

import math

from fc.contracts.types import Quat, Vec3

PI = math.pi
TWO_PI = 2.0 * math.pi


def wrap_pi(a: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    a = math.fmod(a + PI, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - PI


def sig(x: float, a: float) -> float:
    """|x|^a sign(x): the signed power, defined for negative x (never x**a of a negative float)."""
    if x > 0.0:
        return math.pow(x, a)
    if x < 0.0:
        return -math.pow(-x, a)
    return 0.0


def quat_from_euler(phi: float, theta: float, psi: float) -> Quat:
    """q_wxyz of R = Rz(psi) Ry(theta) Rx(phi)."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def euler_from_quat(q: Quat) -> Vec3:
    """(phi, theta, psi) [rad] of q_wxyz; theta clamped to [-pi/2, pi/2]."""
    w, x, y, z = q
    phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    st = 2.0 * (w * y - z * x)
    theta = math.asin(1.0 if st > 1.0 else -1.0 if st < -1.0 else st)
    psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return (phi, theta, psi)


def rot_matrix(q: Quat) -> tuple[Vec3, Vec3, Vec3]:
    """Rows of R(q): v_ned = R v_frd."""
    w, x, y, z = q
    return (
        (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
        (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
        (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)),
    )


def rotate(q: Quat, v: Vec3) -> Vec3:
    """R(q) v: FRD components to NED."""
    r0, r1, r2 = rot_matrix(q)
    return (
        r0[0] * v[0] + r0[1] * v[1] + r0[2] * v[2],
        r1[0] * v[0] + r1[1] * v[1] + r1[2] * v[2],
        r2[0] * v[0] + r2[1] * v[1] + r2[2] * v[2],
    )


def rotate_inv(q: Quat, v: Vec3) -> Vec3:
    """R(q)^T v: NED components to FRD."""
    r0, r1, r2 = rot_matrix(q)
    return (
        r0[0] * v[0] + r1[0] * v[1] + r2[0] * v[2],
        r0[1] * v[0] + r1[1] * v[1] + r2[1] * v[2],
        r0[2] * v[0] + r1[2] * v[1] + r2[2] * v[2],
    )


def euler_rates(phi: float, theta: float, w_frd: Vec3) -> Vec3:
    """eta_dot = W(eta) omega (ZYX); theta guarded to |theta| < 85 deg."""
    lim = 1.4835298641951802  # 85 deg
    theta = lim if theta > lim else -lim if theta < -lim else theta
    p, q, r = w_frd
    sp, cp = math.sin(phi), math.cos(phi)
    ct = math.cos(theta)
    tt = math.tan(theta)
    return (p + (sp * q + cp * r) * tt, cp * q - sp * r, (sp * q + cp * r) / ct)


# Local tangent plane around a home origin (flat earth; PX4's SITL flies within a few km of home).
EARTH_RADIUS_M = 6_378_137.0


def ned_to_geodetic(p_ned_m: Vec3, lat0_deg: float, lon0_deg: float, alt0_m: float) -> tuple[float, float, float]:
    """(lat [deg], lon [deg], alt AMSL [m]) of a NED offset from the origin."""
    lat0 = math.radians(lat0_deg)
    lat = lat0_deg + math.degrees(p_ned_m[0] / EARTH_RADIUS_M)
    lon = lon0_deg + math.degrees(p_ned_m[1] / (EARTH_RADIUS_M * math.cos(lat0)))
    return lat, lon, alt0_m - p_ned_m[2]


def geodetic_to_ned(lat_deg: float, lon_deg: float, alt_m: float, lat0_deg: float, lon0_deg: float,
                    alt0_m: float) -> Vec3:
    """Inverse of `ned_to_geodetic`."""
    lat0 = math.radians(lat0_deg)
    n = math.radians(lat_deg - lat0_deg) * EARTH_RADIUS_M
    e = math.radians(lon_deg - lon0_deg) * EARTH_RADIUS_M * math.cos(lat0)
    return (n, e, alt0_m - alt_m)
