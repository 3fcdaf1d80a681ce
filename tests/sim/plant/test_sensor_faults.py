"""Injected sensor faults (fc.contracts.faults) in the sensor models: each changes its samples as specified, only
inside its window, and leaves the seeded noise of the rest of the flight as it was. Pure."""

import math

import pytest

from fc.contracts.faults import FaultSpec, parse_fault
from fc.contracts.geometry import EARTH_RADIUS_M, quat_from_euler
from fc.contracts.schema import ConfigError
from sim.plant.sensors import SensorConfig, Sensors, rotate_ned_to_frd

NOISY = SensorConfig(seed=7)
Q = quat_from_euler(0.1, -0.05, 0.7)
W = (0.01, -0.02, 0.03)
F = (0.2, -0.1, -9.7)
P, V = (3.0, -4.0, -10.0), (0.5, 0.2, -0.1)
PERIOD_S = 0.002


def imu_run(faults=(), n=1500, cfg=NOISY):
    """n HIL_SENSOR samples at 500 Hz of sim time, the truth changing slowly so that a held value shows."""
    s = Sensors(cfg, 500.0, faults)
    out = []
    for k in range(n):
        t = k * PERIOD_S
        out.append(s.faulted_imu(t, Q, (W[0] + 0.01 * t, W[1], W[2]), (F[0] + 0.01 * t, F[1], F[2]), 500.0 + t))
    return out


def gps_run(faults=(), n=50, cfg=NOISY):
    s = Sensors(cfg, 500.0, faults)
    return [s.faulted_gps(k * 0.1, (P[0] + 0.1 * k, P[1], P[2]), V) for k in range(n)]


def fault(**kw):
    return FaultSpec(**kw)


def inside(k, f, period=PERIOD_S):
    return f.active(k * period)


def test_without_faults_the_faulted_samples_are_the_plain_ones():
    plain = Sensors(NOISY, 500.0)
    assert not plain.faulted and Sensors(NOISY, 500.0, (fault(type="gps_loss", start_s=1.0, duration_s=1.0),)).faulted
    for k in range(20):
        t = k * PERIOD_S
        w, f = (W[0] + 0.01 * t, W[1], W[2]), (F[0] + 0.01 * t, F[1], F[2])
        assert imu_run(n=k + 1)[k] == plain.imu(Q, w, f, 500.0 + t)
    plain = Sensors(NOISY, 500.0)
    assert gps_run(n=10) == [plain.gps((P[0] + 0.1 * k, P[1], P[2]), V) for k in range(10)]


@pytest.mark.parametrize(("sensor", "fields"), [("gyro", (3, 4, 5)), ("accel", (0, 1, 2)), ("mag", (6, 7, 8)),
                                                ("baro", (9, 11, 12))])
def test_a_nan_sensor_gives_nan_in_its_fields_only_and_only_in_its_window(sensor, fields):
    f = fault(type="nan", start_s=1.0, duration_s=0.5, sensor=sensor)
    base, out = imu_run(), imu_run((f,))
    for k, (a, b) in enumerate(zip(base, out, strict=True)):
        if inside(k, f):
            assert all(math.isnan(b[i]) for i in fields)
            assert all(a[i] == b[i] for i in range(13) if i not in fields)
        else:
            assert a == b  # outside: the seed's samples, bit for bit


@pytest.mark.parametrize(("sensor", "fields"), [("gyro", (3, 4, 5)), ("accel", (0, 1, 2)), ("mag", (6, 7, 8)),
                                                ("baro", (9, 11, 12))])
def test_a_stuck_sensor_repeats_its_last_value_from_before_the_fault(sensor, fields):
    f = fault(type="stuck", start_s=1.0, duration_s=0.5, sensor=sensor)
    base, out = imu_run(), imu_run((f,))
    k0 = round(1.0 / PERIOD_S)
    held = tuple(base[k0 - 1][i] for i in fields)
    for k, (a, b) in enumerate(zip(base, out, strict=True)):
        if inside(k, f):
            assert tuple(b[i] for i in fields) == held
            assert all(a[i] == b[i] for i in range(13) if i not in fields)
        else:
            assert a == b
    assert base[k0 + 100][fields[0]] != held[0]  # the sensor would have moved


def test_a_magnetometer_disturbance_adds_the_field_rotated_to_the_body():
    field = (0.3, -0.1, 0.2)
    f = fault(type="mag_disturbance", start_s=0.5, duration_s=1.0, field_ned_gauss=field)
    base, out = imu_run(), imu_run((f,))
    add = rotate_ned_to_frd(Q, field)
    for k, (a, b) in enumerate(zip(base, out, strict=True)):
        if inside(k, f):
            assert (b[6] - a[6], b[7] - a[7], b[8] - a[8]) == pytest.approx(add, abs=1e-12)
            assert a[:6] == b[:6] and a[9:] == b[9:]
        else:
            assert a == b


def test_a_gps_loss_sends_no_sample_in_its_window_and_the_noise_goes_on_as_without_it():
    f = fault(type="gps_loss", start_s=1.0, duration_s=2.0)
    base, out = gps_run(), gps_run((f,))
    for k, (a, b) in enumerate(zip(base, out, strict=True)):
        assert (b is None) if f.active(k * 0.1) else (a == b)
    assert sum(b is None for b in out) == 20


def test_a_gps_glitch_jumps_the_reported_position_by_its_offset():
    f = fault(type="gps_glitch", start_s=1.0, duration_s=1.0, offset_ned_m=(20.0, -5.0, 2.0))
    cfg = SensorConfig(enabled=False)
    base, out = gps_run(cfg=cfg), gps_run((f,), cfg=cfg)
    lat0 = math.radians(cfg.home_lat_deg)
    for k, (a, b) in enumerate(zip(base, out, strict=True)):
        if f.active(k * 0.1):
            dn = (b.lat_degE7 - a.lat_degE7) * 1e-7 * math.pi / 180.0 * EARTH_RADIUS_M
            de = (b.lon_degE7 - a.lon_degE7) * 1e-7 * math.pi / 180.0 * EARTH_RADIUS_M * math.cos(lat0)
            assert (dn, de, (a.alt_mm - b.alt_mm) * 1e-3) == pytest.approx((20.0, -5.0, 2.0), abs=0.02)
            assert (a.vn_cm_s, a.ve_cm_s, a.vd_cm_s) == (b.vn_cm_s, b.ve_cm_s, b.vd_cm_s)
        else:
            assert a == b


def test_a_stuck_gps_repeats_its_last_sample():
    f = fault(type="stuck", start_s=1.0, duration_s=1.0, sensor="gps")
    base, out = gps_run(), gps_run((f,))
    for k, (a, b) in enumerate(zip(base, out, strict=True)):
        assert b == (base[9] if f.active(k * 0.1) else a)


def test_faults_are_deterministic():
    faults = (fault(type="stuck", start_s=0.2, duration_s=0.3, sensor="gyro"),
              fault(type="mag_disturbance", start_s=0.1, duration_s=2.0, field_ned_gauss=(0.1, 0.0, 0.0)))
    assert imu_run(faults, n=400) == imu_run(faults, n=400)


# ---------------------------------------------------------------------- the grammar (--fault and faults:)
def test_a_fault_option_is_one_mission_entry_as_a_yaml_flow_mapping():
    assert parse_fault("{type: gps_glitch, start_s: 20, duration_s: 10, offset_ned_m: [20, 0, 0]}") == FaultSpec(
        "gps_glitch", 20.0, 10.0, offset_ned_m=(20.0, 0.0, 0.0))


@pytest.mark.parametrize(("text", "message"), [
    ("gps_loss", "--fault: must be a mapping"),
    ("{type: [", "--fault: not valid YAML"),
    ("{type: gps_loss, start_s: 1}", "--fault: duration_s: missing required key"),
    ("{type: gps_loss, start_s: 1, duration_s: 0}", "--fault: duration_s: must be > 0.0, got 0.0"),
    ("{type: gps_loss, start_s: -1, duration_s: 1}", "--fault: start_s: must be >= 0.0, got -1.0"),
    ("{type: gps_loss, start_s: .nan, duration_s: 1}", "--fault: start_s: must be a finite number"),
    ("{type: jam, start_s: 1, duration_s: 1}", "--fault: type: must be one of gps_loss, gps_glitch"),
    ("{type: stuck, start_s: 1, duration_s: 1}", "--fault: sensor: missing required key for type stuck"),
    ("{type: stuck, start_s: 1, duration_s: 1, sensor: lidar}", "--fault: sensor: must be one of gyro"),
    ("{type: nan, start_s: 1, duration_s: 1, sensor: gps}", "--fault: sensor: HIL_GPS carries integers"),
    ("{type: gps_loss, start_s: 1, duration_s: 1, sensor: gps}", "--fault: sensor: not a key of type gps_loss"),
    ("{type: gps_glitch, start_s: 1, duration_s: 1, offset_ned_m: [1, 2]}", "offset_ned_m: must have 3 elements"),
    ("{type: gps_glitch, start_s: 1, duration_s: 1, offset_ned_m: [1.0e+9, 0, 0]}", "must be finite and within +-1e6"),
    ("{type: gps_loss, start_s: 1, duration_s: 1, when: now}", "--fault: when: unknown key"),
])
def test_a_bad_fault_is_refused_naming_the_key(text, message):
    with pytest.raises(ConfigError) as err:
        parse_fault(text)
    assert message in str(err.value) and "\n" not in str(err.value)
