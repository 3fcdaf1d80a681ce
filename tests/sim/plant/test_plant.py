"""Tests of sim.plant.plant and sim.plant.params: actuator map, flown signs, hover, free fall, ground, profiles."""

from __future__ import annotations

import dataclasses
import math

import pytest

from fc.contracts.geometry import quat_from_euler, rotate
from fc.contracts.schema import ConfigError
from fc.contracts.types import G_M_S2, VehicleModel, VehicleState
from sim.plant.disturbances import Disturbance, DisturbanceConfig, ForceTorqueStep
from sim.plant.dynamics import forward_mixer, rotor_momentum
from sim.plant.params import PROFILES, load_profile, profile_path
from sim.plant.plant import Plant

DT = 1e-3  # physics step [s] (1 kHz)
U_HOVER = 1.0 / math.sqrt(2.0)  # u = O_h / O_max at thrust/weight 2


@pytest.fixture(scope="module")
def paper() -> VehicleModel:
    return load_profile("paper")


def _hovering(model: VehicleModel, **kw) -> Plant:
    return Plant(model, p_ned_m=(0.0, 0.0, -10.0), omega_rad_s=(model.omega_hover_rad_s,) * 4, **kw)


def _fly(plant: Plant, u, seconds: float, dt: float = DT) -> None:
    for _ in range(round(seconds / dt)):
        plant.step(u, dt)


# ---------------------------------------------------------------- profiles
@pytest.mark.parametrize("name", PROFILES)
def test_every_shipped_profile_loads(name):
    # Given a shipped profile name / When loaded / Then it is a VehicleModel with thrust/weight 2 and hover ~ 0.71
    model = load_profile(name)
    assert isinstance(model, VehicleModel)
    assert model.omega_max_rad_s == pytest.approx(math.sqrt(2.0) * model.omega_hover_rad_s)


def test_profiles_carry_the_design_note_parameters():
    # Given the three profiles / When loaded / Then they hold control.md 1.2's numbers
    paper, decimal, os4 = (load_profile(n) for n in ("paper", "paper_decimal", "os4"))
    assert (paper.mass_kg, paper.inertia_kg_m2, paper.arm_m) == (3.23, (0.11, 0.19, 0.013), 0.23)
    assert (paper.c_thrust_n_s2, paper.c_drag_nm_s2, paper.rotor_inertia_kg_m2) == (3.13e-5, 7.5e-7, 6e-5)
    assert (paper.tau_motor_s, paper.thrust_to_weight, paper.radius_m, paper.drag_n_s_m) == (0.03, 2.0, 0.4, 0.3)
    assert decimal == dataclasses.replace(paper, inertia_kg_m2=(0.011, 0.019, 0.013))
    assert os4.mass_kg == 0.65 and os4.inertia_kg_m2 == (7.5e-3, 7.5e-3, 1.3e-2)
    assert os4.drag_n_s_m == pytest.approx(paper.drag_n_s_m * 0.65 / 3.23, rel=0.01)
    assert dataclasses.replace(os4, mass_kg=3.23, inertia_kg_m2=paper.inertia_kg_m2, drag_n_s_m=0.3) == paper


def test_a_profile_loads_from_a_path(tmp_path):
    # Given a copy of a profile at some path / When loaded by path / Then it equals the named profile
    path = tmp_path / "my_vehicle.yaml"
    path.write_text(profile_path("os4").read_text(encoding="utf-8"), encoding="utf-8")
    assert load_profile(str(path)) == load_profile("os4")
    assert load_profile(path) == load_profile("os4")


def test_an_unknown_profile_name_fails_listing_the_available_ones():
    # Given a name that is not shipped / When loaded / Then ConfigError lists the profiles
    with pytest.raises(ConfigError, match="paper, paper_decimal, os4"):
        load_profile("papr")


@pytest.mark.parametrize(
    ("line", "key"),
    [
        ("masss_kg: 3.0", "masss_kg"),
        ("mass_kg: .inf", "mass_kg"),
        ("inertia_kg_m2: [0.1, .nan, 0.1]", "inertia_kg_m2[1]"),
        ("arm_m: -0.2", "arm_m"),
    ],
)
def test_a_bad_profile_fails_naming_the_key(tmp_path, line, key):
    # Given the paper profile with one bad line (unknown key, non-finite or out-of-range number)
    text = profile_path("paper").read_text(encoding="utf-8")
    name = line.split(":")[0]
    kept = [ln for ln in text.splitlines() if not ln.startswith(name + ":")]
    path = tmp_path / "bad.yaml"
    path.write_text("\n".join([*kept, line]) + "\n", encoding="utf-8")
    # When loaded / Then ConfigError names the file and the key
    with pytest.raises(ConfigError) as err:
        load_profile(str(path))
    assert key in str(err.value) and "bad.yaml" in str(err.value)


# ---------------------------------------------------------------- T7: actuator map, motor lag
def test_command_sets_rotor_speed_target_u_times_omega_max(paper):
    # Given a plant with stopped rotors
    plant = Plant(paper, ground=False, p_ned_m=(0.0, 0.0, -100.0))
    # When commanded u for many motor time constants
    _fly(plant, (0.25, 0.5, U_HOVER, 1.0), 1.0)
    # Then O_i -> u_i O_max, and the hover command 1/sqrt(2) gives the hover speed 503.08 rad/s
    om = paper.omega_max_rad_s
    assert plant.rotor_speeds_rad_s == pytest.approx((0.25 * om, 0.5 * om, U_HOVER * om, om), rel=1e-9)
    assert plant.rotor_speeds_rad_s[2] == pytest.approx(503.08, abs=0.01)
    assert U_HOVER == pytest.approx(0.7071, abs=1e-4)


def test_motor_lag_is_the_exact_zero_order_hold_of_a_first_order_lag(paper):
    # Given stopped rotors and a full command
    plant = Plant(paper, ground=False, p_ned_m=(0.0, 0.0, -100.0))
    om, tau = paper.omega_max_rad_s, paper.tau_motor_s
    # When one step and then one time constant in mixed step sizes have passed
    plant.step((1.0,) * 4, DT)
    assert plant.rotor_speeds_rad_s[0] == pytest.approx(om * (1.0 - math.exp(-DT / tau)), rel=1e-12)
    _fly(plant, (1.0,) * 4, 0.009, dt=DT)
    _fly(plant, (1.0,) * 4, 0.02, dt=2 * DT)
    # Then the speed is the continuous response O_max (1 - e^-1) whatever the step size
    assert plant.rotor_speeds_rad_s[0] == pytest.approx(om * (1.0 - math.exp(-1.0)), rel=1e-9)


def test_commands_are_clipped_to_unit_range_and_nan_means_off(paper):
    # Given spinning rotors
    plant = _hovering(paper, ground=False)
    # When commanded out of range and NaN for a long time
    _fly(plant, (1.7, -0.3, float("nan"), U_HOVER), 1.0)
    # Then speeds sit at O_max, 0, 0 and hover
    om = paper.omega_max_rad_s
    assert plant.rotor_speeds_rad_s == pytest.approx((om, 0.0, 0.0, U_HOVER * om), abs=1e-6)
    assert all(math.isfinite(v) for v in plant.raw_state)


def test_wrench_is_the_forward_mixer_of_the_rotor_speeds(paper):
    # Given a plant after an asymmetric command / When read / Then wrench == forward_mixer(speeds)
    plant = _hovering(paper)
    _fly(plant, (0.72, 0.70, 0.69, 0.71), 0.05)
    assert plant.wrench == pytest.approx(forward_mixer(*plant.rotor_speeds_rad_s, paper), rel=1e-12)


# ---------------------------------------------------------------- hover
def test_hover_speeds_hold_position_exactly_for_ten_seconds(paper):
    # Given four equal hover speeds 503.08 rad/s at (0, 0, -10)
    plant = _hovering(paper)
    assert plant.rotor_speeds_rad_s[0] == pytest.approx(503.08, abs=0.005)
    # When commanded u = 0.7071 for 10 s
    _fly(plant, (U_HOVER,) * 4, 10.0)
    # Then position, attitude and rates do not move and the accelerometer reads (0, 0, -g)
    s = plant.state()
    assert s.p_ned_m == pytest.approx((0.0, 0.0, -10.0), abs=1e-9)
    assert s.v_ned_m_s == pytest.approx((0.0, 0.0, 0.0), abs=1e-10)
    assert s.q_wxyz == (1.0, 0.0, 0.0, 0.0) and s.w_frd_rad_s == (0.0, 0.0, 0.0)
    assert plant.wrench[0] == pytest.approx(paper.mass_kg * G_M_S2, rel=1e-12)
    assert plant.specific_force_frd() == pytest.approx((0.0, 0.0, -G_M_S2), abs=1e-9)
    assert not s.landed and plant.t_s == pytest.approx(10.0)


# ---------------------------------------------------------------- T3, T4, T6 flown
def test_faster_left_rotor_rolls_right_wing_down_then_drifts_east(paper):
    # Given hover / When rotor 4 (left) is commanded faster for 0.3 s
    plant = _hovering(paper)
    _fly(plant, (U_HOVER, U_HOVER, U_HOVER, U_HOVER + 0.02), 0.3)
    # Then tau_x > 0, phi > 0 and v_E > 0 (pitch only from the gyroscopic and yaw cross-coupling)
    phi, theta, _ = plant.euler()
    assert plant.wrench[1] > 0.0
    assert phi > 0.01 and abs(theta) < 0.1 * phi
    assert plant.state().v_ned_m_s[1] > 0.0


def test_faster_right_rotor_rolls_left(paper):
    # Given hover / When rotor 2 (right) is faster for 0.3 s / Then phi < 0 and v_E < 0
    plant = _hovering(paper)
    _fly(plant, (U_HOVER, U_HOVER + 0.02, U_HOVER, U_HOVER), 0.3)
    assert plant.wrench[1] < 0.0 and plant.euler()[0] < -0.01 and plant.state().v_ned_m_s[1] < 0.0


def test_faster_front_rotor_pitches_nose_up_then_drifts_south(paper):
    # Given hover / When rotor 1 (front) is commanded faster for 0.3 s
    plant = _hovering(paper)
    _fly(plant, (U_HOVER + 0.02, U_HOVER, U_HOVER, U_HOVER), 0.3)
    # Then tau_y > 0, theta > 0 and v_N < 0 (roll only from the gyroscopic and yaw cross-coupling)
    phi, theta, _ = plant.euler()
    assert plant.wrench[2] > 0.0
    assert theta > 0.01 and abs(phi) < 0.1 * theta
    assert plant.state().v_ned_m_s[0] < 0.0


def test_faster_counter_clockwise_pair_turns_the_nose_east(paper):
    # Given hover / When rotors 1+3 speed up and 2+4 slow down (equal total thrust) for 0.3 s
    plant = _hovering(paper)
    u_fast = math.sqrt(U_HOVER**2 + 0.01)
    u_slow = math.sqrt(U_HOVER**2 - 0.01)
    _fly(plant, (u_fast, u_slow, u_fast, u_slow), 0.3)
    # Then tau_z > 0 and psi grows (nose North -> East), no roll or pitch
    phi, theta, psi = plant.euler()
    assert plant.wrench[3] > 0.0
    assert psi > 0.01
    assert abs(phi) < 1e-9 and abs(theta) < 1e-9


def test_single_clockwise_rotor_speed_up_yaws_nose_west(paper):
    # Given hover / When only rotor 4 (clockwise) speeds up / Then tau_z < 0 and psi decreases
    plant = _hovering(paper)
    _fly(plant, (U_HOVER, U_HOVER, U_HOVER, U_HOVER + 0.02), 0.3)
    assert plant.wrench[3] < 0.0 and plant.euler()[2] < 0.0


# ---------------------------------------------------------------- T5: attitude -> acceleration
@pytest.mark.parametrize(
    ("eta_deg", "axis", "expect"),
    [((0.0, 10.0, 0.0), 0, -1.70), ((10.0, 0.0, 0.0), 1, 1.70), ((0.0, -10.0, 90.0), 1, 1.70)],
)
def test_tilt_at_hover_thrust_accelerates_the_way_the_thrust_leans(paper, eta_deg, axis, expect):
    # Given hover thrust at a fixed tilt (theta +10 deg; phi +10 deg; psi 90 deg with theta -10 deg)
    q = quat_from_euler(*(math.radians(a) for a in eta_deg))
    plant = _hovering(paper, q_wxyz=q)
    # When flown one step
    plant.step((U_HOVER,) * 4, DT)
    # Then the horizontal acceleration is g sin(10 deg) = 1.70 m/s^2 towards where the thrust leans
    assert plant.accel_ned_m_s2[axis] == pytest.approx(expect, abs=0.01)
    assert plant.accel_ned_m_s2[axis] == pytest.approx(math.copysign(G_M_S2 * math.sin(math.radians(10)), expect),
                                                       abs=1e-3)


# ---------------------------------------------------------------- T8: free fall, ground, accelerometer
def test_free_fall_from_ten_metres_hits_the_ground_at_1_428_s_and_rests(paper):
    # Given no drag, motors off, at rest at D = -10
    model = dataclasses.replace(paper, drag_n_s_m=0.0)
    plant = Plant(model, p_ned_m=(0.0, 0.0, -10.0))
    # When falling for 1 s / Then D = -5.095, v_D = +9.81 and the accelerometer reads 0
    _fly(plant, (0.0,) * 4, 1.0)
    s = plant.state()
    assert s.p_ned_m[2] == pytest.approx(-5.095, abs=1e-9)
    assert s.v_ned_m_s[2] == pytest.approx(9.81, abs=1e-9)
    assert plant.specific_force_frd() == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert not s.landed
    # When falling on / Then the ground is reached at t = sqrt(20/g) = 1.428 s
    while not plant.on_ground:
        plant.step((0.0,) * 4, DT)
    assert plant.t_s == pytest.approx(math.sqrt(20.0 / G_M_S2), abs=DT)
    assert plant.t_s == pytest.approx(1.428, abs=1.5e-3)
    # and afterwards it rests on D = 0, landed, the accelerometer reading (0, 0, -g)
    _fly(plant, (0.0,) * 4, 1.0)
    s = plant.state()
    assert s.p_ned_m[2] == 0.0 and s.v_ned_m_s == (0.0, 0.0, 0.0) and s.landed
    assert plant.specific_force_frd() == pytest.approx((0.0, 0.0, -G_M_S2), abs=1e-12)


def test_a_vehicle_on_the_ground_cannot_sink_and_reads_minus_g(paper):
    # Given the default plant: on the ground at the origin, motors off
    plant = Plant(paper)
    # Then even before stepping it rests, landed, reading (0, 0, -g)
    assert plant.landed and plant.specific_force_frd() == pytest.approx((0.0, 0.0, -G_M_S2))
    # When stepped for 2 s with thrust below weight (and pushed down by a force)
    dist = Disturbance(DisturbanceConfig(steps=(ForceTorqueStep(0.0, None, (0.0, 0.0, 20.0)),)))
    for p in (plant, Plant(paper, dist)):
        _fly(p, (0.6,) * 4, 2.0)
        # Then it stays at D = 0 at rest and landed
        s = p.state()
        assert s.p_ned_m == (0.0, 0.0, 0.0) and s.v_ned_m_s == (0.0, 0.0, 0.0)
        assert s.landed and p.on_ground
        assert p.specific_force_frd() == pytest.approx((0.0, 0.0, -G_M_S2))


def test_thrust_above_weight_lifts_off_by_itself(paper):
    # Given a vehicle resting on the ground with spun-up rotors below hover
    plant = Plant(paper, omega_rad_s=(0.6 * paper.omega_max_rad_s,) * 4)
    _fly(plant, (0.6,) * 4, 0.5)
    assert plant.landed
    # When the command rises above hover for 1 s
    _fly(plant, (0.8,) * 4, 1.0)
    # Then it climbs (D < 0) and is no longer landed
    s = plant.state()
    assert s.p_ned_m[2] < -0.5 and s.v_ned_m_s[2] < 0.0
    assert not s.landed and not plant.on_ground


def test_touchdown_levels_roll_and_pitch_and_keeps_yaw(paper):
    # Given a tilted, yawed vehicle falling from 1 m with rotors off (no torque: its attitude is frozen)
    plant = Plant(paper, p_ned_m=(3.0, 4.0, -1.0), q_wxyz=quat_from_euler(0.2, -0.15, 0.7))
    # When it lands
    _fly(plant, (0.0,) * 4, 1.0)
    # Then it rests level, with its yaw, where it touched down
    s = plant.state()
    assert s.landed and s.p_ned_m == (3.0, 4.0, 0.0) and s.v_ned_m_s == (0.0, 0.0, 0.0)
    assert plant.euler() == pytest.approx((0.0, 0.0, 0.7), abs=1e-12)
    assert s.q_wxyz[1] == 0.0 and s.q_wxyz[2] == 0.0


def test_touchdown_stops_body_rates(paper):
    # Given a tumbling vehicle falling from 1 m / When it lands / Then rates are zero and it is level
    plant = Plant(paper, p_ned_m=(0.0, 0.0, -1.0), q_wxyz=quat_from_euler(0.2, -0.15, 0.7),
                  w_frd_rad_s=(0.4, -0.3, 0.5))
    _fly(plant, (0.0,) * 4, 1.0)
    s = plant.state()
    assert s.w_frd_rad_s == (0.0, 0.0, 0.0)
    assert plant.euler()[:2] == (0.0, 0.0)


def test_ground_can_be_switched_off(paper):
    # Given ground=False / When falling from the origin for 0.5 s / Then it goes below D = 0
    plant = Plant(paper, ground=False)
    _fly(plant, (0.0,) * 4, 0.5)
    assert plant.state().p_ned_m[2] > 1.0 and not plant.on_ground


# ---------------------------------------------------------------- T11: gyroscopic sign (plant level)
def test_total_angular_momentum_is_conserved_with_the_rotor_spins(paper):
    # Given c_d = 0, rotor speeds (500, 700, 500, 700) held (h = +0.024 N m s), a tumbling body, free flight
    model = dataclasses.replace(paper, c_drag_nm_s2=0.0)
    speeds = (500.0, 700.0, 500.0, 700.0)
    plant = Plant(model, p_ned_m=(0.0, 0.0, -100.0), w_frd_rad_s=(0.3, -0.2, 0.5), omega_rad_s=speeds,
                  ground=False)
    u = tuple(o / model.omega_max_rad_s for o in speeds)
    inertia = model.inertia_kg_m2

    def world(sign: float):
        s = plant.state()
        h = rotor_momentum(*plant.rotor_speeds_rad_s, model)
        w = s.w_frd_rad_s
        return rotate(s.q_wxyz, (inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2] + sign * h))

    assert rotor_momentum(*speeds, model) == pytest.approx(0.024, rel=1e-12)
    l0, l0_flipped = world(1.0), world(-1.0)
    # When flown 1 s at 1 kHz
    _fly(plant, u, 1.0)
    # Then R (I w + h e3) is constant to 1e-12 while the opposite-sign quantity drifts
    assert max(abs(a - b) for a, b in zip(world(1.0), l0)) < 1e-12
    assert max(abs(a - b) for a, b in zip(world(-1.0), l0_flipped)) > 1e-3


def test_quaternion_stays_unit_over_a_long_tumbling_run(paper):
    # Given a fast tumble with unequal rotor speeds
    plant = Plant(paper, p_ned_m=(0.0, 0.0, -1e4), w_frd_rad_s=(5.0, -3.0, 8.0), ground=False,
                  omega_rad_s=(600.0, 400.0, 650.0, 500.0))
    u = (0.85, 0.55, 0.9, 0.7)
    # When flown 20 s / Then |q| = 1 to 1e-12 at every step
    worst = 0.0
    for _ in range(20000):
        plant.step(u, DT)
        w, x, y, z = plant.raw_state[6:10]
        worst = max(worst, abs(math.sqrt(w * w + x * x + y * y + z * z) - 1.0))
    assert worst < 1e-12


# ---------------------------------------------------------------- disturbances and the ideal override through the plant
def test_external_force_and_torque_accelerate_the_hovering_vehicle(paper):
    # Given hover with a constant force (N) and torque (N m) step from t = 0
    force, torque = (1.0, -1.0, -1.5), (0.1, -0.1, -0.02)
    dist = Disturbance(DisturbanceConfig(steps=(ForceTorqueStep(0.0, 15.0, force, torque),)))
    plant = _hovering(paper, disturbance=dist)
    # When flown one step
    plant.step((U_HOVER,) * 4, DT)
    # Then v_dot = f/m (at rest: no drag yet) and the body rates grow as tau/I
    a = plant.accel_ned_m_s2
    assert a == pytest.approx(tuple(f / paper.mass_kg for f in force), rel=1e-3, abs=1e-4)
    w = plant.state().w_frd_rad_s
    assert w == pytest.approx(tuple(t / i * DT for t, i in zip(torque, paper.inertia_kg_m2)), rel=1e-3)


def test_wind_pushes_through_linear_drag(paper):
    # Given hover in a steady 5 m/s North wind
    from sim.plant.disturbances import WindConfig

    dist = Disturbance(DisturbanceConfig(wind=WindConfig(mean_ned_m_s=(5.0, 0.0, 0.0))))
    plant = _hovering(paper, disturbance=dist)
    # When flown one step / Then a_N = K_d v_wind / m
    plant.step((U_HOVER,) * 4, DT)
    assert plant.accel_ned_m_s2[0] == pytest.approx(paper.drag_n_s_m * 5.0 / paper.mass_kg, rel=1e-3)


def test_ideal_thrust_override_drives_translation_and_leaves_rotation_to_the_rotors(paper):
    # Given hover speeds and a commanded specific thrust vector leaning North (g e3 - T = (2, 0, 0))
    plant = _hovering(paper, ground=False)
    thrust = (-2.0, 0.0, G_M_S2)
    # When flown 1 s with the override and a roll torque from the rotors
    for _ in range(1000):
        plant.step((U_HOVER, U_HOVER, U_HOVER, U_HOVER + 0.01), DT, thrust_override_ned_m_s2=thrust)
    # Then translation follows the override (drag included) while the body rolls as usual
    kd = paper.drag_n_s_m / paper.mass_kg
    v_n = 2.0 / kd * (1.0 - math.exp(-kd * 1.0))
    s = plant.state()
    assert s.v_ned_m_s == pytest.approx((v_n, 0.0, 0.0), abs=1e-9)
    assert plant.euler()[0] > 0.05


# ---------------------------------------------------------------- reads and teleport
def test_state_reports_truth_as_a_vehicle_state(paper):
    # Given a plant teleported to a moving, rotated state
    plant = Plant(paper, ground=False)
    q = quat_from_euler(0.1, 0.2, 0.3)
    plant.set_state(p_ned_m=(1.0, 2.0, -3.0), v_ned_m_s=(0.5, -0.5, 0.1), q_wxyz=tuple(2 * c for c in q),
                    w_frd_rad_s=(0.01, 0.02, 0.03), t_s=7.5)
    # When read / Then the VehicleState carries it (q normalised), and Euler angles come back
    s = plant.state()
    assert isinstance(s, VehicleState)
    assert s.t_s == 7.5 and s.p_ned_m == (1.0, 2.0, -3.0) and s.v_ned_m_s == (0.5, -0.5, 0.1)
    assert s.q_wxyz == pytest.approx(q, abs=1e-15) and s.w_frd_rad_s == (0.01, 0.02, 0.03)
    assert plant.euler() == pytest.approx((0.1, 0.2, 0.3), abs=1e-12)
    assert plant.state() is s  # built once per step
    plant.step((0.0,) * 4, DT)
    assert plant.state() is not s and plant.t_s == pytest.approx(7.501)


def test_set_state_rejects_a_zero_quaternion_and_non_finite_values(paper):
    # Given a plant / When teleported to nonsense / Then ValueError
    plant = Plant(paper)
    with pytest.raises(ValueError):
        plant.set_state(q_wxyz=(0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError):
        plant.set_state(p_ned_m=(0.0, float("nan"), -1.0))
    with pytest.raises(ValueError):
        plant.set_state(omega_rad_s=(1.0, 2.0, 3.0))
