"""Tests of sim.plant.dynamics: mixer geometry, equations of motion, RK4, quaternion and Euler conventions."""

from __future__ import annotations

import dataclasses
import math
import random

import pytest

from fc.contracts.geometry import euler_from_quat, euler_rates, quat_from_euler, rot_matrix, rotate, wrap_pi
from fc.contracts.types import G_M_S2, ZERO3, VehicleModel
from sim.plant.dynamics import body_coefficients, derivative, forward_mixer, rk4_step, rotor_momentum
from sim.plant.params import load_profile

# rotor positions FRD and spins s_i along +z_FRD (control.md 1.3)
SPINS = (-1.0, 1.0, -1.0, 1.0)


@pytest.fixture(scope="module")
def paper() -> VehicleModel:
    return load_profile("paper")


def _positions(model: VehicleModel) -> tuple[tuple[float, float, float], ...]:
    arm = model.arm_m
    return ((arm, 0.0, 0.0), (0.0, arm, 0.0), (-arm, 0.0, 0.0), (0.0, -arm, 0.0))


def _cross(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(q: tuple[float, ...]) -> tuple[float, float, float, float]:
    n = math.sqrt(sum(c * c for c in q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def _random_state(rng: random.Random) -> tuple[float, ...]:
    q = _unit(tuple(rng.uniform(-1.0, 1.0) for _ in range(4)))
    return (
        *(rng.uniform(-5.0, 5.0) for _ in range(3)),
        *(rng.uniform(-3.0, 3.0) for _ in range(3)),
        *q,
        *(rng.uniform(-4.0, 4.0) for _ in range(3)),
    )


def _reference_rk4(x, dt, wrench, h, model, *extra):
    """Textbook RK4 of `derivative`, then the quaternion renormalised: the spec rk4_step must match."""

    def add(a, d, s):
        return tuple(ai + s * di for ai, di in zip(a, d))

    k1 = derivative(x, wrench, h, model, *extra)
    k2 = derivative(add(x, k1, 0.5 * dt), wrench, h, model, *extra)
    k3 = derivative(add(x, k2, 0.5 * dt), wrench, h, model, *extra)
    k4 = derivative(add(x, k3, dt), wrench, h, model, *extra)
    y = tuple(xi + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4))
    return (*y[:6], *_unit(y[6:10]), *y[10:]), k4


def _rz_ry_rx(phi: float, theta: float, psi: float) -> list[list[float]]:
    def mul(a, b):
        return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    rx = [[1, 0, 0], [0, cf, -sf], [0, sf, cf]]
    ry = [[ct, 0, st], [0, 1, 0], [-st, 0, ct]]
    rz = [[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]]
    return mul(rz, mul(ry, rx))


# ---------------------------------------------------------------- T2: forward mixer == geometry
def test_forward_mixer_equals_sum_of_rotor_forces_moments_and_drag_reactions(paper):
    # Given random rotor speeds
    rng = random.Random(2)
    for _ in range(100):
        speeds = tuple(rng.uniform(0.0, paper.omega_max_rad_s) for _ in range(4))
        # When the wrench is built from the geometry: f_i = -c_T O_i^2 z_B at r_i, reaction -s_i c_d O_i^2 z_B
        force_z = 0.0
        moment = [0.0, 0.0, 0.0]
        for r_i, s_i, o in zip(_positions(paper), SPINS, speeds):
            f_i = (0.0, 0.0, -paper.c_thrust_n_s2 * o * o)
            force_z += f_i[2]
            m_i = _cross(r_i, f_i)
            for j in range(3):
                moment[j] += m_i[j]
            moment[2] += -s_i * paper.c_drag_nm_s2 * o * o
        u = forward_mixer(*speeds, paper)
        # Then the mixer rows equal (-F_z, M_x, M_y, M_z)
        assert u == pytest.approx((-force_z, *moment), rel=1e-12, abs=1e-12)


def test_inverse_mixer_formulas_of_the_design_note_invert_the_forward_mixer(paper):
    # Given random speeds and their wrench
    rng = random.Random(3)
    ct, cd, arm = paper.c_thrust_n_s2, paper.c_drag_nm_s2, paper.arm_m
    for _ in range(50):
        speeds = tuple(rng.uniform(100.0, 700.0) for _ in range(4))
        u1, u2, u3, u4 = forward_mixer(*speeds, paper)
        # When control.md 1.3's inverse mixer is applied
        sq = (
            u1 / (4 * ct) + u3 / (2 * arm * ct) + u4 / (4 * cd),
            u1 / (4 * ct) - u2 / (2 * arm * ct) - u4 / (4 * cd),
            u1 / (4 * ct) - u3 / (2 * arm * ct) + u4 / (4 * cd),
            u1 / (4 * ct) + u2 / (2 * arm * ct) - u4 / (4 * cd),
        )
        # Then it returns the squared speeds
        assert sq == pytest.approx(tuple(o * o for o in speeds), rel=1e-9)


def test_control_authority_at_hover_matches_the_design_note(paper):
    # Given hover thrust kept and one rotor pair fully differential (O^2 from 0 to 2 O_h^2 = O_max^2)
    oh, om = paper.omega_hover_rad_s, paper.omega_max_rad_s
    # When mixed / Then roll and pitch authority is 3.644 N m, yaw 0.759 N m (control.md 1.4)
    assert oh == pytest.approx(503.08, abs=0.01)
    assert om == pytest.approx(711.5, abs=0.05)
    u1, u2, _, _ = forward_mixer(oh, 0.0, oh, om, paper)
    assert u1 == pytest.approx(paper.mass_kg * G_M_S2)
    assert u2 == pytest.approx(3.644, abs=1e-3)
    assert u2 / paper.inertia_kg_m2[0] == pytest.approx(33.1, abs=0.1)
    _, _, _, u4 = forward_mixer(om, 0.0, om, 0.0, paper)
    assert u4 == pytest.approx(0.759, abs=1e-3)


# ---------------------------------------------------------------- T3, T4, T6: torque signs
def test_faster_left_rotor_rolls_right_wing_down_and_faster_right_rotor_rolls_left(paper):
    # Given hover speeds
    oh = paper.omega_hover_rad_s
    # When rotor 4 (left) / rotor 2 (right) speeds up / Then tau_x > 0 / < 0, no pitch or thrust asymmetry
    _, u2, u3, _ = forward_mixer(oh, oh, oh, oh + 10.0, paper)
    assert u2 > 0.0 and u3 == 0.0
    _, u2, _, _ = forward_mixer(oh, oh + 10.0, oh, oh, paper)
    assert u2 < 0.0


def test_faster_front_rotor_pitches_nose_up(paper):
    # Given hover speeds / When rotor 1 (front) speeds up / Then tau_y > 0, rear gives tau_y < 0
    oh = paper.omega_hover_rad_s
    _, u2, u3, _ = forward_mixer(oh + 10.0, oh, oh, oh, paper)
    assert u3 > 0.0 and u2 == 0.0
    assert forward_mixer(oh, oh, oh + 10.0, oh, paper)[2] < 0.0


def test_faster_counter_clockwise_pair_yaws_nose_east_at_equal_thrust(paper):
    # Given hover; When rotors 1+3 (ccw from above) speed up and 2+4 slow down at equal total thrust
    oh2 = paper.omega_hover_rad_s**2
    fast, slow = math.sqrt(oh2 + 5000.0), math.sqrt(oh2 - 5000.0)
    u1, u2, u3, u4 = forward_mixer(fast, slow, fast, slow, paper)
    # Then tau_z > 0 (nose North -> East) with thrust unchanged and no roll/pitch torque
    assert u4 > 0.0
    assert u1 == pytest.approx(paper.mass_kg * G_M_S2, rel=1e-12)
    assert u2 == pytest.approx(0.0, abs=1e-12) and u3 == pytest.approx(0.0, abs=1e-12)
    # and a single clockwise rotor (4) speeding up gives tau_z < 0
    oh = paper.omega_hover_rad_s
    assert forward_mixer(oh, oh, oh, oh + 10.0, paper)[3] < 0.0


def test_rotor_momentum_is_along_plus_z_for_the_clockwise_pair(paper):
    # Given speeds (500, 700, 500, 700): the clockwise rotors 2 and 4 are faster
    # When / Then h = J_tp (-O1 + O2 - O3 + O4) = +0.024 N m s
    assert rotor_momentum(500.0, 700.0, 500.0, 700.0, paper) == pytest.approx(0.024, rel=1e-12)


# ---------------------------------------------------------------- equations of motion
def test_derivative_matches_the_component_form_of_the_design_note(paper):
    # Given random attitudes, rates, rotor momentum and wrench
    rng = random.Random(4)
    m = paper.mass_kg
    ixx, iyy, izz = paper.inertia_kg_m2
    for _ in range(50):
        phi, theta, psi = rng.uniform(-1.5, 1.5), rng.uniform(-1.4, 1.4), rng.uniform(-3.1, 3.1)
        p, q, r = (rng.uniform(-3.0, 3.0) for _ in range(3))
        wrench = (rng.uniform(0.0, 60.0), rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.7, 0.7))
        h = rng.uniform(-0.05, 0.05)
        x = (0.0, 0.0, -5.0, 0.0, 0.0, 0.0, *quat_from_euler(phi, theta, psi), p, q, r)
        # When the derivative is evaluated
        d = derivative(x, wrench, h, paper)
        # Then it equals control.md 1.1's component form
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        u1, u2, u3, u4 = wrench
        assert d[3] == pytest.approx(-(u1 / m) * (cf * st * cp + sf * sp), abs=1e-12)
        assert d[4] == pytest.approx(-(u1 / m) * (cf * st * sp - sf * cp), abs=1e-12)
        assert d[5] == pytest.approx(G_M_S2 - (u1 / m) * cf * ct, abs=1e-12)
        assert d[10] * ixx == pytest.approx((iyy - izz) * q * r - h * q + u2, abs=1e-12)
        assert d[11] * iyy == pytest.approx((izz - ixx) * p * r + h * p + u3, abs=1e-12)
        assert d[12] * izz == pytest.approx((ixx - iyy) * p * q + u4, abs=1e-12)


def test_disturbance_force_torque_and_wind_enter_the_derivative_as_specified(paper):
    # Given a vehicle moving through wind with an external force and torque
    x = (0.0, 0.0, -5.0, 1.0, -2.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    force, torque, wind = (0.3, -0.6, 0.9), (0.01, -0.02, 0.03), (4.0, 1.0, -1.0)
    # When the derivative is evaluated with them
    d = derivative(x, (0.0, 0.0, 0.0, 0.0), 0.0, paper, force, torque, wind)
    # Then (rotors off) v_dot = g e3 + f/m - (K_d/m)(v - v_wind) and w_dot = tau/I
    m, kd = paper.mass_kg, paper.drag_n_s_m
    for i in range(3):
        expect = (0.0, 0.0, G_M_S2)[i] + force[i] / m - kd / m * (x[3 + i] - wind[i])
        assert d[3 + i] == pytest.approx(expect, abs=1e-14)
        assert d[10 + i] == pytest.approx(torque[i] / paper.inertia_kg_m2[i], abs=1e-14)


def test_ideal_translation_override_replaces_rotor_thrust_and_keeps_rotation(paper):
    # Given a tilted spinning vehicle with rotor thrust, and a commanded specific thrust vector T
    x = (0.0, 0.0, -5.0, 1.0, 0.0, 0.0, *quat_from_euler(0.3, -0.2, 0.5), 0.4, -0.3, 0.2)
    wrench = (40.0, 0.2, -0.1, 0.05)
    thrust = (1.0, -2.0, 9.0)
    force, wind = (0.3, 0.0, 0.0), (2.0, 0.0, 0.0)
    # When the derivative uses the override
    d = derivative(x, wrench, 0.01, paper, force, ZERO3, wind, thrust)
    free = derivative(x, wrench, 0.01, paper, force, ZERO3, wind)
    # Then v_dot = g e3 - T + f/m - (K_d/m)(v - v_wind), rotation as without the override
    m, kd = paper.mass_kg, paper.drag_n_s_m
    expect = [(0.0, 0.0, G_M_S2)[i] - thrust[i] + force[i] / m - kd / m * (x[3 + i] - wind[i]) for i in range(3)]
    assert d[3:6] == pytest.approx(expect, abs=1e-14)
    assert d[6:] == free[6:]


def test_rk4_step_equals_textbook_rk4_of_the_derivative(paper):
    # Given random states, wrenches and disturbances
    rng = random.Random(5)
    k = body_coefficients(paper)
    for _ in range(100):
        x = _random_state(rng)
        wrench = (rng.uniform(0, 60), rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-0.7, 0.7))
        h = rng.uniform(-0.05, 0.05)
        extra = (
            tuple(rng.uniform(-2, 2) for _ in range(3)),
            tuple(rng.uniform(-0.1, 0.1) for _ in range(3)),
            tuple(rng.uniform(-5, 5) for _ in range(3)),
        )
        override = tuple(rng.uniform(-3, 12) for _ in range(3)) if rng.random() < 0.3 else None
        dt = rng.choice((1e-3, 2e-3, 5e-4))
        # When one step is taken by the fast inlined integrator and by the reference
        y, accel = rk4_step(x, wrench, h, k, dt, *extra, override)
        y_ref, k4 = _reference_rk4(x, dt, wrench, h, paper, *extra, override)
        # Then both agree to rounding, and the returned acceleration is RK4's last stage derivative
        assert y == pytest.approx(y_ref, rel=1e-12, abs=1e-12)
        assert accel == pytest.approx(k4[3:6], rel=1e-12, abs=1e-12)
    # and without disturbances (the ZERO3 fast path)
    x = _random_state(rng)
    y, _ = rk4_step(x, (30.0, 0.1, 0.2, 0.01), 0.01, k, 1e-3)
    assert y == pytest.approx(_reference_rk4(x, 1e-3, (30.0, 0.1, 0.2, 0.01), 0.01, paper)[0], rel=1e-12, abs=1e-12)


def test_rk4_step_is_fourth_order(paper):
    # Given a tumbling vehicle with thrust and drag
    k = body_coefficients(paper)
    x0 = (0.0, 0.0, -5.0, 1.0, 0.5, -0.5, *quat_from_euler(0.2, -0.3, 0.4), 2.0, -1.5, 1.0)
    wrench = (35.0, 0.3, -0.2, 0.05)

    def run(dt: float, n: int):
        x = x0
        for _ in range(n):
            x, _ = rk4_step(x, wrench, 0.02, k, dt)
        return x

    # When integrated over 0.2 s with dt and dt/2, against dt/8
    fine = run(0.2 / 64, 64)
    e1 = max(abs(a - b) for a, b in zip(run(0.2 / 8, 8), fine))
    e2 = max(abs(a - b) for a, b in zip(run(0.2 / 16, 16), fine))
    # Then halving dt shrinks the error about 16 times
    assert 10.0 < e1 / e2 < 20.0


# ---------------------------------------------------------------- T9: quaternion conventions
def test_rotation_of_euler_quaternion_is_rz_ry_rx_and_euler_round_trips():
    # Given 200 random ZYX Euler triples away from gimbal lock
    rng = random.Random(9)
    for _ in range(200):
        eta = (rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi))
        # When converted to a quaternion
        q = quat_from_euler(*eta)
        # Then R(q) = Rz(psi) Ry(theta) Rx(phi) and the Euler angles come back
        r_q = rot_matrix(q)
        r_e = _rz_ry_rx(*eta)
        for i in range(3):
            assert r_q[i] == pytest.approx(r_e[i], abs=1e-12)
        back = euler_from_quat(q)
        assert [wrap_pi(a - b) for a, b in zip(back, eta)] == pytest.approx([0.0, 0.0, 0.0], abs=1e-9)


def test_yaw_90_deg_points_body_x_east_and_roll_30_deg_puts_right_wing_down():
    # Given yaw 90 deg / When converted / Then q = (0.7071, 0, 0, 0.7071) and body x maps to East
    q = quat_from_euler(0.0, 0.0, math.pi / 2)
    assert q == pytest.approx((math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)), abs=1e-12)
    assert rotate(q, (1.0, 0.0, 0.0)) == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)
    # Given roll 30 deg / Then q = (cos 15, sin 15, 0, 0) and the right wing (body +y) has a +Down component
    q = quat_from_euler(math.radians(30.0), 0.0, 0.0)
    assert q == pytest.approx((math.cos(math.radians(15)), math.sin(math.radians(15)), 0.0, 0.0), abs=1e-12)
    right_wing = rotate(q, (0.0, 1.0, 0.0))
    assert right_wing[2] == pytest.approx(0.5, abs=1e-12)
    # and positive pitch lifts the nose (body x gets a -Down component)
    assert rotate(quat_from_euler(0.0, 0.2, 0.0), (1.0, 0.0, 0.0))[2] < 0.0


# ---------------------------------------------------------------- T10: Euler rates
def test_euler_angle_rates_of_the_integrated_quaternion_equal_w_eta_times_omega(paper):
    # Given a vehicle tumbling under torque from a generic attitude
    k = body_coefficients(paper)
    dt = 1e-4
    x = (0.0, 0.0, -5.0, 0.0, 0.0, 0.0, *quat_from_euler(0.4, -0.3, 2.9), 0.8, -0.6, 1.1)
    wrench = (30.0, 0.2, -0.3, 0.05)
    traj = [x]
    for _ in range(400):
        x, _ = rk4_step(x, wrench, 0.01, k, dt)
        traj.append(x)
    # When the Euler angles are differentiated numerically (central differences)
    for i in range(1, len(traj) - 1, 37):
        e_prev, e_mid, e_next = (euler_from_quat(traj[j][6:10]) for j in (i - 1, i, i + 1))
        fd = [wrap_pi(a - b) / (2 * dt) for a, b in zip(e_next, e_prev)]
        # Then they equal W(eta) omega
        assert fd == pytest.approx(euler_rates(e_mid[0], e_mid[1], traj[i][10:13]), abs=1e-6)


# ---------------------------------------------------------------- T11: gyroscopic sign (dynamics level)
def test_rotor_momentum_sign_conserves_total_angular_momentum_and_the_flipped_sign_does_not(paper):
    # Given c_d = 0 and speeds (500, 700, 500, 700): torque-free, h = +0.024 N m s
    model = dataclasses.replace(paper, c_drag_nm_s2=0.0)
    speeds = (500.0, 700.0, 500.0, 700.0)
    wrench = forward_mixer(*speeds, model)
    assert wrench[1:] == (0.0, 0.0, 0.0)
    h = rotor_momentum(*speeds, model)
    k = body_coefficients(model)
    inertia = model.inertia_kg_m2

    def world_momentum(x, h_conserved):
        body = (inertia[0] * x[10], inertia[1] * x[11], inertia[2] * x[12] + h_conserved)
        return rotate(x[6:10], body)

    x0 = (0.0, 0.0, -50.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.3, -0.2, 0.5)
    for h_dyn, conserved in ((h, True), (-h, False)):
        # When integrated 1 s at 1 kHz with the dynamics' gyro term using h_dyn
        x = x0
        l0 = world_momentum(x, h)
        for _ in range(1000):
            x, _ = rk4_step(x, wrench, h_dyn, k, 1e-3)
        drift = max(abs(a - b) for a, b in zip(world_momentum(x, h), l0))
        # Then R (I w + h e3) is constant only with the sign the rotor spins give
        if conserved:
            assert drift < 1e-12
        else:
            assert drift > 1e-3
