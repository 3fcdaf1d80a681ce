"""BlindDescent on the plant in process: level from a tilt, a slow descent on noisy, biased sensors, touchdown."""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.geometry import euler_from_quat, quat_from_euler
from fc.contracts.types import VehicleState
from fc.flight.blind_descent import BlindDescent, ImuSample
from fc.flight.failsafe import Condition, FailsafeAction, FailsafeReason, decide
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import SensorConfig, Sensors

HOME_ALT_M = 488.0


def fly(sensor_cfg, q0, w0=(0.0, 0.0, 0.0), seconds=40.0, alt_m=10.0, vd0=0.0):
    """Start blind at `alt_m` with attitude q0 and rates w0; returns (blind, plant, log of (t, z, vd, tilt, yaw, u))."""
    cfg = load_config()
    model = cfg.model
    plant = Plant(load_profile("paper"))
    hover = math.sqrt(1.0 / model.thrust_to_weight)
    plant.set_state(p_ned_m=(0.0, 0.0, -alt_m), v_ned_m_s=(0.0, 0.0, vd0), q_wxyz=q0, w_frd_rad_s=w0,
                    omega_rad_s=(hover * model.omega_max_rad_s,) * 4)
    sensors = Sensors(sensor_cfg, 500.0)
    blind = BlindDescent(model, cfg.control_dt_s, cfg.nav.land_speed_m_s, cfg.nav.land_detect_s)
    yaw0 = euler_from_quat(q0)[2]
    blind.start(VehicleState(0.0, (0.0, 0.0, -alt_m), (0.0, 0.0, vd0), q0, w0), yaw0)
    log = []
    for k in range(round(seconds * 500)):
        x = plant.raw_state
        q, w = (x[6], x[7], x[8], x[9]), (x[10], x[11], x[12])
        s = sensors.imu(q, w, plant.specific_force_frd(), HOME_ALT_M - x[2])
        u = blind.update(ImuSample(k * 0.002, (s[0], s[1], s[2]), (s[3], s[4], s[5]), s[11]))
        phi, theta, psi = euler_from_quat(q)
        log.append((k * 0.002, x[2], x[5], max(abs(phi), abs(theta)), psi, u, plant.on_ground))
        for _ in range(2):
            plant.step(u, 0.001)
        if blind.touched_down:
            break
    return blind, plant, log


def test_it_levels_from_a_tilt_holds_the_yaw_and_descends_at_the_land_speed():
    q0 = quat_from_euler(math.radians(20.0), math.radians(-10.0), 0.7)
    blind, plant, log = fly(SensorConfig(enabled=False), q0, w0=(0.5, -0.3, 0.2))
    after_1s = [r for r in log if r[0] >= 1.0 and not r[6]]
    assert max(r[3] for r in after_1s) < math.radians(1.0)  # level within a second
    assert max(abs(r[4] - 0.7) for r in after_1s if r[0] >= 3.0) < math.radians(3.0)  # back at the last yaw
    assert max(r[2] for r in log) < 0.7 + 0.3  # slow descent
    assert blind.touched_down and plant.on_ground


def test_noisy_biased_sensors_still_give_a_bounded_descent_and_a_touchdown():
    cfg = SensorConfig(seed=3, accel_bias_frd_m_s2=(0.1, -0.1, 0.2), gyro_bias_frd_rad_s=(0.002, -0.002, 0.001))
    blind, _, log = fly(cfg, (1.0, 0.0, 0.0, 0.0))
    air = [r for r in log if not r[6]]
    assert max(r[3] for r in air) < math.radians(5.0)
    assert max(r[2] for r in air) < 0.7 + 0.5
    assert min(r[2] for r in air[500:]) > 0.0  # it never climbs once it has settled
    t_ground = next(r[0] for r in log if r[6])
    assert blind.touched_down and log[-1][0] - t_ground < 8.0
    assert all(max(r[5]) > 0.0 for r in air)  # the motors turn until touchdown


def test_the_motors_stop_only_after_touchdown_and_stay_stopped():
    blind, plant, log = fly(SensorConfig(enabled=False), (1.0, 0.0, 0.0, 0.0), alt_m=2.0)
    assert blind.touched_down and plant.on_ground
    assert all(max(r[5]) > 0.0 for r in log[:-1])
    assert blind.update(ImuSample(99.0, (0.0, 0.0, -9.81), (0.0, 0.0, 0.0), HOME_ALT_M)) == (0.0,) * 4


def test_a_non_finite_imu_sample_is_skipped_and_counted_the_last_command_held():
    cfg = load_config()
    blind = BlindDescent(cfg.model, cfg.control_dt_s, 0.7, 1.0)
    blind.start(VehicleState(0.0, (0.0, 0.0, -5.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), 0.0)
    u = blind.update(ImuSample(0.002, (0.0, 0.0, -9.81), (0.0, 0.0, 0.0), HOME_ALT_M + 5.0))
    q = blind.q
    for bad in ((math.nan, 0.0, -9.81), (0.0, math.inf, -9.81)):
        assert blind.update(ImuSample(0.004, bad, (0.0, 0.0, 0.0), HOME_ALT_M + 5.0)) == u
        assert blind.update(ImuSample(0.004, (0.0, 0.0, -9.81), bad, HOME_ALT_M + 5.0)) == u
    assert blind.bad_samples == 4 and blind.q == q


@pytest.mark.parametrize(("in_air", "action"), [(True, FailsafeAction.DESCEND), (False, FailsafeAction.NONE)])
def test_a_lost_state_descends_in_the_air_and_does_nothing_on_the_ground(in_air, action):
    assert decide(FailsafeReason.STATE_LOST, Condition.IN_AIR if in_air else Condition.NONE) is action
