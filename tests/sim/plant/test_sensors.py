"""Sensor models: ideal values from the plant truth, ISA barometer, GPS geodesy, seeded noise statistics."""

import itertools
import math

import pytest

from fc.contracts.geometry import geodetic_to_ned, quat_from_euler, rotate_inv
from fc.contracts.schema import ConfigError, from_dict
from fc.contracts.types import G_M_S2
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import (
    HIL_SENSOR_FIELDS_UPDATED,
    SensorConfig,
    Sensors,
    isa_altitude_m,
    isa_pressure_hpa,
    isa_temperature_degc,
)

IDEAL = SensorConfig(enabled=False)
HOME_ALT_M = 488.0


def imu_of(plant: Plant, sensors: Sensors):
    x = plant.raw_state
    return sensors.imu(x[6:10], x[10:13], plant.specific_force_frd(), HOME_ALT_M - x[2])


@pytest.fixture(scope="module")
def model():
    return load_profile("paper")


def test_fields_updated_are_px4s_accel_gyro_mag_baro_without_diff_pressure():
    # PX4 SimulatorMavlink.hpp SensorSource: ACCEL 0b111, GYRO 0b111000, MAG 0b111000000, BARO 0b1101000000000
    assert HIL_SENSOR_FIELDS_UPDATED == 0x1FFF & ~(1 << 10) == 0x1BFF


def test_accelerometer_reads_minus_g_at_rest_and_in_hover_and_zero_in_free_fall(model):
    # Given a vehicle resting on the ground, one hovering and one falling with the rotors stopped
    sensors = Sensors(IDEAL, 500.0)
    rest = Plant(model)
    hover = Plant(model, p_ned_m=(0.0, 0.0, -10.0), omega_rad_s=(model.omega_hover_rad_s,) * 4)
    fall = Plant(model, p_ned_m=(0.0, 0.0, -100.0), ground=False)
    u_hover = (1.0 / math.sqrt(2.0),) * 4
    for _ in range(10):
        rest.step((0.0,) * 4, 0.001)
        hover.step(u_hover, 0.001)
        fall.step((0.0,) * 4, 0.001)
    # Then the accelerometer is the specific force: (0, 0, -g) at rest and in hover, 0 in free fall
    for plant in (rest, hover):
        a = imu_of(plant, sensors)
        assert a.xacc_m_s2 == pytest.approx(0.0, abs=1e-9)
        assert a.yacc_m_s2 == pytest.approx(0.0, abs=1e-9)
        assert a.zacc_m_s2 == pytest.approx(-G_M_S2, abs=1e-6)
    # (after 10 ms of fall the linear drag K_d v / m already reads ~0.009 m/s^2 upwards: that is physics)
    a = imu_of(fall, sensors)
    assert (a.xacc_m_s2, a.yacc_m_s2, a.zacc_m_s2) == pytest.approx((0.0, 0.0, 0.0), abs=0.02)
    still = Plant(model, p_ned_m=(0.0, 0.0, -100.0), ground=False)  # released at rest: exactly 0
    a = imu_of(still, sensors)
    assert (a.xacc_m_s2, a.yacc_m_s2, a.zacc_m_s2) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_accelerometer_of_a_tilted_vehicle_at_rest_sees_gravity_in_body_axes():
    # Given a nose-up attitude (theta = 30 deg) and the rest specific force -g e3 in NED
    q = quat_from_euler(0.0, math.radians(30.0), 0.0)
    f = rotate_inv(q, (0.0, 0.0, -G_M_S2))
    s = Sensors(IDEAL, 500.0).imu(q, (0.0, 0.0, 0.0), f, HOME_ALT_M)
    # Then x points forward-up: a nose-up vehicle feels gravity pull back along -x, i.e. reads +g sin(theta)
    assert s.xacc_m_s2 == pytest.approx(G_M_S2 * math.sin(math.radians(30.0)))
    assert s.zacc_m_s2 == pytest.approx(-G_M_S2 * math.cos(math.radians(30.0)))


def test_gyro_matches_body_rates_and_mag_is_the_earth_field_in_frd():
    q = quat_from_euler(0.1, -0.2, 1.3)
    w = (0.3, -0.4, 0.5)
    s = Sensors(IDEAL, 500.0).imu(q, w, (0.0, 0.0, -G_M_S2), HOME_ALT_M)
    assert (s.xgyro_rad_s, s.ygyro_rad_s, s.zgyro_rad_s) == w
    mag = rotate_inv(q, IDEAL.mag_earth_ned_gauss)
    assert (s.xmag_gauss, s.ymag_gauss, s.zmag_gauss) == pytest.approx(mag, abs=1e-12)
    # level, nose North: the field as configured; nose East (yaw 90 deg): North component on body -y
    s0 = Sensors(IDEAL, 500.0).imu((1.0, 0.0, 0.0, 0.0), w, (0.0, 0.0, -G_M_S2), HOME_ALT_M)
    assert (s0.xmag_gauss, s0.ymag_gauss, s0.zmag_gauss) == pytest.approx((0.21, 0.015, 0.43))
    s90 = Sensors(IDEAL, 500.0).imu(quat_from_euler(0.0, 0.0, math.pi / 2), w, (0.0, 0.0, -G_M_S2), HOME_ALT_M)
    assert (s90.xmag_gauss, s90.ymag_gauss, s90.zmag_gauss) == pytest.approx((0.015, -0.21, 0.43))


def test_barometer_is_the_isa_at_488_m():
    s = Sensors(IDEAL, 500.0).imu((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -G_M_S2), 488.0)
    # ISA troposphere: p = 1013.25 (1 - 0.0065 h / 288.15)^5.25588 hPa, T = 15 - 0.0065 h degC
    assert s.abs_pressure_hpa == pytest.approx(955.98, abs=0.02)
    assert s.pressure_alt_m == pytest.approx(488.0)
    assert s.temperature_degc == pytest.approx(11.828, abs=1e-3)
    assert s.diff_pressure_hpa == 0.0
    assert isa_pressure_hpa(0.0) == pytest.approx(1013.25)
    assert isa_temperature_degc(0.0) == pytest.approx(15.0)
    assert isa_altitude_m(isa_pressure_hpa(488.0)) == pytest.approx(488.0, abs=1e-6)
    # hydrostatic: dp/dh = -p g / (R_air T) = -0.1146 hPa/m at 488 m
    assert isa_pressure_hpa(498.0) - isa_pressure_hpa(488.0) == pytest.approx(-1.146, abs=0.005)


def test_gps_round_trips_through_fc_geometry_and_reports_a_3d_fix():
    cfg = IDEAL
    sensors = Sensors(cfg, 500.0)
    p = (123.4, -56.7, -20.0)
    v = (3.0, 4.0, -1.0)
    g = sensors.gps(p, v)
    back = geodetic_to_ned(g.lat_degE7 * 1e-7, g.lon_degE7 * 1e-7, g.alt_mm * 1e-3,
                           cfg.home_lat_deg, cfg.home_lon_deg, cfg.home_alt_m)
    assert back == pytest.approx(p, abs=0.02)  # degE7 is ~1.1 cm
    assert g.alt_mm == 508000
    assert (g.vn_cm_s, g.ve_cm_s, g.vd_cm_s, g.vel_cm_s) == (300, 400, -100, 500)
    assert g.cog_cdeg == round(math.degrees(math.atan2(4.0, 3.0)) * 100)
    assert (g.fix_type, g.satellites_visible) == (3, 10)
    assert (g.eph_cm, g.epv_cm) == (100, 150)
    # heading West: course 270 deg, always in [0, 36000)
    assert sensors.gps(p, (0.0, -1.0, 0.0)).cog_cdeg == 27000


def test_truth_carries_the_state_in_hil_state_quaternion_units():
    sensors = Sensors(IDEAL, 500.0)
    q = quat_from_euler(0.1, 0.2, 0.3)
    t = sensors.truth((0.0, 0.0, -10.0), (1.0, -2.0, 0.5), q, (0.01, 0.02, 0.03), (0.0, 0.0, -G_M_S2))
    assert t.q_wxyz == q
    assert (t.rollspeed_rad_s, t.pitchspeed_rad_s, t.yawspeed_rad_s) == (0.01, 0.02, 0.03)
    assert (t.lat_degE7, t.lon_degE7, t.alt_mm) == (473977420, 85455940, 498000)
    assert (t.vx_cm_s, t.vy_cm_s, t.vz_cm_s) == (100, -200, 50)
    assert t.zacc_mg == -1000
    # absurd speeds saturate instead of overflowing the int16 fields
    t = sensors.truth((0.0, 0.0, 0.0), (500.0, 0.0, 0.0), q, (0.0, 0.0, 0.0), (0.0, 0.0, -1e4))
    assert (t.vx_cm_s, t.zacc_mg) == (32767, -32768)


def _noise_samples(seed: int, n: int) -> list:
    sensors = Sensors(SensorConfig(seed=seed), 500.0)
    f = (0.0, 0.0, -G_M_S2)
    return [sensors.imu((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), f, HOME_ALT_M) for _ in range(n)]


def _mean_std(xs: list[float]) -> tuple[float, float]:
    m = sum(xs) / len(xs)
    return m, math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))


def test_noise_has_the_configured_statistics():
    n = 20000
    cfg = SensorConfig(seed=3)
    samples = _noise_samples(3, n)
    sigma_acc = cfg.accel_noise_density * math.sqrt(500.0)  # density * sqrt(rate), as Gazebo's IMU plugin
    sigma_gyro = cfg.gyro_noise_density * math.sqrt(500.0)
    tol = 4.0 / math.sqrt(n)  # ~4 standard errors of the mean, in units of sigma
    for name, truth, sigma in (("xacc_m_s2", 0.0, sigma_acc), ("zacc_m_s2", -G_M_S2, sigma_acc),
                               ("ygyro_rad_s", 0.0, sigma_gyro), ("zmag_gauss", 0.43, cfg.mag_noise_gauss),
                               ("pressure_alt_m", HOME_ALT_M, cfg.baro_noise_m)):
        m, s = _mean_std([getattr(x, name) for x in samples])
        assert m == pytest.approx(truth, abs=tol * sigma), name
        assert s == pytest.approx(sigma, rel=0.03), name
    # independent channels: x and y accelerometer noise uncorrelated
    xs = [x.xacc_m_s2 for x in samples]
    ys = [x.yacc_m_s2 for x in samples]
    corr = sum(a * b for a, b in zip(xs, ys)) / (n * sigma_acc**2)
    assert abs(corr) < 0.05


def test_gps_position_error_is_gauss_markov_with_the_configured_std():
    cfg = SensorConfig(seed=5, gps_noise_tau_s=0.5)
    sensors = Sensors(cfg, 500.0)
    errs = []
    for _ in range(5000):
        g = sensors.gps((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        errs.append(geodetic_to_ned(g.lat_degE7 * 1e-7, g.lon_degE7 * 1e-7, g.alt_mm * 1e-3,
                                    cfg.home_lat_deg, cfg.home_lon_deg, cfg.home_alt_m))
    north = [e[0] for e in errs]
    m, s = _mean_std(north)
    assert s == pytest.approx(cfg.gps_horizontal_noise_m, rel=0.1)
    _, sd = _mean_std([e[2] for e in errs])
    assert sd == pytest.approx(cfg.gps_vertical_noise_m, rel=0.1)
    # lag-1 autocorrelation exp(-dt/tau) = exp(-0.1/0.5)
    lag1 = sum((a - m) * (b - m) for a, b in itertools.pairwise(north)) / ((len(north) - 1) * s * s)
    assert lag1 == pytest.approx(math.exp(-0.2), abs=0.05)


def test_same_seed_same_output_and_another_seed_differs():
    a, b, c = _noise_samples(11, 300), _noise_samples(11, 300), _noise_samples(12, 300)
    assert a == b
    assert a != c
    ga = [Sensors(SensorConfig(seed=11), 500.0).gps((1.0, 2.0, -3.0), (0.1, 0.2, 0.3)) for _ in range(2)]
    assert ga[0] == ga[1]


def test_noise_off_means_exact_truth_and_no_bias():
    cfg = SensorConfig(enabled=False, accel_bias_frd_m_s2=(0.5, 0.5, 0.5), baro_bias_m=10.0)
    s = Sensors(cfg, 500.0).imu((1.0, 0.0, 0.0, 0.0), (0.1, 0.2, 0.3), (0.0, 0.0, -G_M_S2), HOME_ALT_M)
    assert (s.xacc_m_s2, s.zacc_m_s2, s.xgyro_rad_s, s.pressure_alt_m) == (0.0, -G_M_S2, 0.1, HOME_ALT_M)


def test_biases_shift_the_mean():
    cfg = SensorConfig(seed=1, accel_noise_density=0.0, gyro_noise_density=0.0,
                       accel_bias_frd_m_s2=(0.1, -0.2, 0.3), gyro_bias_frd_rad_s=(0.01, 0.0, -0.01))
    s = Sensors(cfg, 500.0).imu((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -G_M_S2), HOME_ALT_M)
    assert (s.xacc_m_s2, s.yacc_m_s2, s.zacc_m_s2) == pytest.approx((0.1, -0.2, -G_M_S2 + 0.3))
    assert (s.xgyro_rad_s, s.zgyro_rad_s) == pytest.approx((0.01, -0.01))


def test_config_is_strict_with_ranges_and_unknown_keys():
    assert from_dict(SensorConfig, {"seed": 4, "enabled": False}) == SensorConfig(seed=4, enabled=False)
    with pytest.raises(ConfigError, match="gps_rate_hz"):
        from_dict(SensorConfig, {"gps_rate_hz": 0})
    with pytest.raises(ConfigError, match="home_lat_deg"):
        from_dict(SensorConfig, {"home_lat_deg": 95.0})
    with pytest.raises(ConfigError, match="unknown key"):
        from_dict(SensorConfig, {"accel_noise": 1.0})
    with pytest.raises(ValueError):
        Sensors(SensorConfig(), 0.0)
