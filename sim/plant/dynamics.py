"""Rigid-body quadrotor dynamics in NED/FRD: forward mixer, derivative, fixed-step RK4 (control.md 1). Pure.

The state is a flat tuple of plain floats (no numpy: one RK4 step must cost a few microseconds):

    (p_N, p_E, p_D, v_N, v_E, v_D, q_w, q_x, q_y, q_z, p, q, r)
     position [m] NED, velocity [m/s] NED, attitude q_wxyz FRD->NED, body rates [rad/s] FRD.

`derivative` is the readable statement of the equations of motion; `rk4_step` is the same equations inlined
for speed (tests check one against the other).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from fc.contracts.geometry import rot_matrix
from fc.contracts.types import G_M_S2, ZERO3, Vec3, VehicleModel

State = tuple[float, float, float, float, float, float, float, float, float, float, float, float, float]
Wrench = tuple[float, float, float, float]  # U1 [N] collective thrust along -z_FRD; U2, U3, U4 [N m] about x, y, z FRD

_sqrt = math.sqrt


def forward_mixer(o1: float, o2: float, o3: float, o4: float, model: VehicleModel) -> Wrench:
    """Wrench (U1 [N], U2, U3, U4 [N m] FRD) of rotor speeds o1..o4 [rad/s] (front, right, rear, left).

    U1 = c_T sum O^2, U2 = l c_T (O4^2 - O2^2) (+: right wing down), U3 = l c_T (O1^2 - O3^2) (+: nose up),
    U4 = c_d (O1^2 - O2^2 + O3^2 - O4^2) (+: nose North -> East); rotors 1 and 3 spin counter-clockwise seen
    from above, so their drag reaction yaws the body clockwise (positive about +z down).
    """
    s1, s2, s3, s4 = o1 * o1, o2 * o2, o3 * o3, o4 * o4
    ct = model.c_thrust_n_s2
    lct = model.arm_m * ct
    return (ct * (s1 + s2 + s3 + s4), lct * (s4 - s2), lct * (s1 - s3), model.c_drag_nm_s2 * (s1 - s2 + s3 - s4))


def rotor_momentum(o1: float, o2: float, o3: float, o4: float, model: VehicleModel) -> float:
    """Total rotor angular momentum h [N m s] along +z_FRD: J_tp (-O1 + O2 - O3 + O4) (spins s_i of control.md 1.3)."""
    return model.rotor_inertia_kg_m2 * (-o1 + o2 - o3 + o4)


class BodyCoefficients(NamedTuple):
    """Model constants `rk4_step` needs, hoisted once per vehicle."""

    inv_mass_1_kg: float  # 1/m
    drag_per_mass_1_s: float  # K_d / m
    inv_ixx: float  # 1/Ixx [1/(kg m^2)]
    inv_iyy: float
    inv_izz: float
    k_p: float  # (Iyy - Izz)/Ixx
    k_q: float  # (Izz - Ixx)/Iyy
    k_r: float  # (Ixx - Iyy)/Izz


def body_coefficients(model: VehicleModel) -> BodyCoefficients:
    """The constants of `rk4_step` for `model`."""
    ixx, iyy, izz = model.inertia_kg_m2
    return BodyCoefficients(
        1.0 / model.mass_kg,
        model.drag_n_s_m / model.mass_kg,
        1.0 / ixx,
        1.0 / iyy,
        1.0 / izz,
        (iyy - izz) / ixx,
        (izz - ixx) / iyy,
        (ixx - iyy) / izz,
    )


def derivative(
    x: State,
    wrench: Wrench,
    h_nms: float,
    model: VehicleModel,
    force_ned_n: Vec3 = ZERO3,
    torque_frd_nm: Vec3 = ZERO3,
    wind_ned_m_s: Vec3 = ZERO3,
    thrust_override_ned_m_s2: Vec3 | None = None,
) -> State:
    """Time derivative of the state (control.md 1.1), the reference form of the equations.

    m v_dot = m g e3 - U1 R e3 + f_d - K_d (v - v_wind)      (NED)
    I w_dot = -w x (I w) - w x (0, 0, h) + (U2, U3, U4) + tau_d   (FRD)
    q_dot = 1/2 q (x) (0, w)
    With `thrust_override_ned_m_s2` = T (specific thrust, NED) the rotor thrust is replaced in translation:
    v_dot = g e3 - T + f_d/m - (K_d/m)(v - v_wind) (the `ideal` inner loop, control.md 2.7).
    """
    _, _, _, vn, ve, vd, qw, qx, qy, qz, p, q, r = x
    m = model.mass_kg
    kd = model.drag_n_s_m
    if thrust_override_ned_m_s2 is None:
        rot = rot_matrix((qw, qx, qy, qz))
        thrust = tuple(wrench[0] / m * rot[i][2] for i in range(3))  # (U1/m) R e3
    else:
        thrust = thrust_override_ned_m_s2
    v = (vn, ve, vd)
    g_e3 = (0.0, 0.0, G_M_S2)
    a = tuple(
        g_e3[i] - thrust[i] + force_ned_n[i] / m - kd / m * (v[i] - wind_ned_m_s[i]) for i in range(3)
    )
    ixx, iyy, izz = model.inertia_kg_m2
    iw = (ixx * p, iyy * q, izz * r)
    w_x_iw = (q * iw[2] - r * iw[1], r * iw[0] - p * iw[2], p * iw[1] - q * iw[0])
    w_x_h = (q * h_nms, -p * h_nms, 0.0)
    tau = (wrench[1] + torque_frd_nm[0], wrench[2] + torque_frd_nm[1], wrench[3] + torque_frd_nm[2])
    w_dot = tuple((-w_x_iw[i] - w_x_h[i] + tau[i]) / (ixx, iyy, izz)[i] for i in range(3))
    # 1/2 q (x) (0, w), Hamilton product
    q_dot = (
        0.5 * (-qx * p - qy * q - qz * r),
        0.5 * (qw * p + qy * r - qz * q),
        0.5 * (qw * q - qx * r + qz * p),
        0.5 * (qw * r + qx * q - qy * p),
    )
    return (vn, ve, vd, *a, *q_dot, *w_dot)  # type: ignore[return-value]


def rk4_step(
    x: State,
    wrench: Wrench,
    h_nms: float,
    k: BodyCoefficients,
    dt_s: float,
    force_ned_n: Vec3 = ZERO3,
    torque_frd_nm: Vec3 = ZERO3,
    wind_ned_m_s: Vec3 = ZERO3,
    thrust_override_ned_m_s2: Vec3 | None = None,
) -> tuple[State, Vec3]:
    """One classical RK4 step of `derivative` over dt_s [s], wrench, h and disturbance held constant.

    Returns the new state (quaternion renormalised) and the last derivative RK4 evaluated, the stage-4
    acceleration v_dot [m/s^2] NED at the end-point predictor x + dt k3: it equals v_dot at the new state up
    to O(dt^2) (exactly for constant acceleration), so the accelerometer needs no second evaluation.
    Zero disturbances (ZERO3, the default) skip their arithmetic.
    """
    u1, u2, u3, u4 = wrench
    im, kd, iixx, iiyy, iizz, kp, kq, kr = k
    # translation: v_dot = c - s R e3 - kd v, with R e3 = (2(xz+wy), 2(yz-wx), 1-2(x^2+y^2))
    if force_ned_n == ZERO3 and wind_ned_m_s == ZERO3:  # by value: compiled, tuples are unboxed
        cn = 0.0
        ce = 0.0
        cd = G_M_S2
    else:
        fn, fe, fd = force_ned_n
        wn, we, wd = wind_ned_m_s
        cn = fn * im + kd * wn
        ce = fe * im + kd * we
        cd = G_M_S2 + fd * im + kd * wd
    if thrust_override_ned_m_s2 is None:
        s = u1 * im
    else:
        s = 0.0
        cn -= thrust_override_ned_m_s2[0]
        ce -= thrust_override_ned_m_s2[1]
        cd -= thrust_override_ned_m_s2[2]
    s2 = s + s
    # rotation: w_dot = (q (kp r - hx) + mx, p (kq r + hy) + my, kr p q + mz)
    if torque_frd_nm == ZERO3:
        mx = u2 * iixx
        my = u3 * iiyy
        mz = u4 * iizz
    else:
        tx, ty, tz = torque_frd_nm
        mx = (u2 + tx) * iixx
        my = (u3 + ty) * iiyy
        mz = (u4 + tz) * iizz
    hx = h_nms * iixx
    hy = h_nms * iiyy

    pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wp, wq, wr = x
    dh = 0.5 * dt_s
    dq = 0.5 * dh  # quaternion stage increment: dh * (1/2 q (x) w) = dq * g with g = 2 q_dot
    dq2 = dq + dq
    # v_dot at a stage = base - s R e3(q_stage) - kd (v_stage - v), v_stage - v = dh a_previous (dt for stage 4)
    bn = cn - kd * vn
    be = ce - kd * ve
    bd = cd - s - kd * vd
    kdh = kd * dh
    kdt = kd * dt_s

    # stage 1 (at x)
    an1 = bn - s2 * (qx * qz + qw * qy)
    ae1 = be - s2 * (qy * qz - qw * qx)
    ad1 = bd + s2 * (qx * qx + qy * qy)
    gw1 = -(qx * wp + qy * wq + qz * wr)
    gx1 = qw * wp + qy * wr - qz * wq
    gy1 = qw * wq - qx * wr + qz * wp
    gz1 = qw * wr + qx * wq - qy * wp
    bp1 = wq * (kp * wr - hx) + mx
    bq1 = wp * (kq * wr + hy) + my
    br1 = kr * wp * wq + mz

    # stage 2 (at x + dt/2 k1)
    w2 = qw + dq * gw1
    x2 = qx + dq * gx1
    y2 = qy + dq * gy1
    z2 = qz + dq * gz1
    p2 = wp + dh * bp1
    q2 = wq + dh * bq1
    r2 = wr + dh * br1
    an2 = bn - s2 * (x2 * z2 + w2 * y2) - kdh * an1
    ae2 = be - s2 * (y2 * z2 - w2 * x2) - kdh * ae1
    ad2 = bd + s2 * (x2 * x2 + y2 * y2) - kdh * ad1
    gw2 = -(x2 * p2 + y2 * q2 + z2 * r2)
    gx2 = w2 * p2 + y2 * r2 - z2 * q2
    gy2 = w2 * q2 - x2 * r2 + z2 * p2
    gz2 = w2 * r2 + x2 * q2 - y2 * p2
    bp2 = q2 * (kp * r2 - hx) + mx
    bq2 = p2 * (kq * r2 + hy) + my
    br2 = kr * p2 * q2 + mz

    # stage 3 (at x + dt/2 k2)
    w3 = qw + dq * gw2
    x3 = qx + dq * gx2
    y3 = qy + dq * gy2
    z3 = qz + dq * gz2
    p3 = wp + dh * bp2
    q3 = wq + dh * bq2
    r3 = wr + dh * br2
    an3 = bn - s2 * (x3 * z3 + w3 * y3) - kdh * an2
    ae3 = be - s2 * (y3 * z3 - w3 * x3) - kdh * ae2
    ad3 = bd + s2 * (x3 * x3 + y3 * y3) - kdh * ad2
    gw3 = -(x3 * p3 + y3 * q3 + z3 * r3)
    gx3 = w3 * p3 + y3 * r3 - z3 * q3
    gy3 = w3 * q3 - x3 * r3 + z3 * p3
    gz3 = w3 * r3 + x3 * q3 - y3 * p3
    bp3 = q3 * (kp * r3 - hx) + mx
    bq3 = p3 * (kq * r3 + hy) + my
    br3 = kr * p3 * q3 + mz

    # stage 4 (at x + dt k3)
    w4 = qw + dq2 * gw3
    x4 = qx + dq2 * gx3
    y4 = qy + dq2 * gy3
    z4 = qz + dq2 * gz3
    p4 = wp + dt_s * bp3
    q4 = wq + dt_s * bq3
    r4 = wr + dt_s * br3
    an4 = bn - s2 * (x4 * z4 + w4 * y4) - kdt * an3
    ae4 = be - s2 * (y4 * z4 - w4 * x4) - kdt * ae3
    ad4 = bd + s2 * (x4 * x4 + y4 * y4) - kdt * ad3
    gw4 = -(x4 * p4 + y4 * q4 + z4 * r4)
    gx4 = w4 * p4 + y4 * r4 - z4 * q4
    gy4 = w4 * q4 - x4 * r4 + z4 * p4
    gz4 = w4 * r4 + x4 * q4 - y4 * p4
    bp4 = q4 * (kp * r4 - hx) + mx
    bq4 = p4 * (kq * r4 + hy) + my
    br4 = kr * p4 * q4 + mz

    # combine; p += dt v + dt^2/6 (a1 + a2 + a3) is dt/6 times the sum of the four stage velocities
    d6 = dt_s / 6.0
    dpp = dt_s * d6
    q6 = 0.5 * d6
    pn += dt_s * vn + dpp * (an1 + an2 + an3)
    pe += dt_s * ve + dpp * (ae1 + ae2 + ae3)
    pd += dt_s * vd + dpp * (ad1 + ad2 + ad3)
    vn += d6 * (an1 + an4 + 2.0 * (an2 + an3))
    ve += d6 * (ae1 + ae4 + 2.0 * (ae2 + ae3))
    vd += d6 * (ad1 + ad4 + 2.0 * (ad2 + ad3))
    qw += q6 * (gw1 + gw4 + 2.0 * (gw2 + gw3))
    qx += q6 * (gx1 + gx4 + 2.0 * (gx2 + gx3))
    qy += q6 * (gy1 + gy4 + 2.0 * (gy2 + gy3))
    qz += q6 * (gz1 + gz4 + 2.0 * (gz2 + gz3))
    wp += d6 * (bp1 + bp4 + 2.0 * (bp2 + bp3))
    wq += d6 * (bq1 + bq4 + 2.0 * (bq2 + bq3))
    wr += d6 * (br1 + br4 + 2.0 * (br2 + br3))
    n = 1.0 / _sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw *= n
    qx *= n
    qy *= n
    qz *= n
    return (pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wp, wq, wr), (an4, ae4, ad4)
