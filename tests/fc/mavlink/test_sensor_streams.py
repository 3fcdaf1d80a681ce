"""HIGHRES_IMU, SCALED_PRESSURE and ODOMETRY from the sensor sample and the state, at PX4's rates, and the stream
commands for every message the fc builds (SET_MESSAGE_INTERVAL adds the stream, REQUEST_MESSAGE answers it)."""

import math

import pytest
from fake_link import FakeLink

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult
from fc.contracts.types import VehicleState
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.mavlink import builders
from fc.mavlink.server import GcsServer

# HIL_SENSOR's decoded fields: time_usec, acc, gyro, mag, abs_pressure, diff_pressure, pressure_alt, temperature,
# fields_updated (with HIL_SENSOR's bit 31, "reset", which HIGHRES_IMU's uint16 cannot carry), id
SAMPLE = (12_345_678, 0.25, -0.5, -9.75, 0.01, -0.02, 0.03, 0.21, 0.02, 0.42, 1000.5, 0.0, 110.25, 15.004,
          0x1FFF | (1 << 31), 0)
C45 = math.cos(math.pi / 4)
STATE = VehicleState(12.5, (1.5, -2.0, -10.0), (1.0, 0.0, -0.5), (C45, 0.0, 0.0, C45), (0.1, -0.2, 0.3))  # yaw 90


@pytest.fixture
def server():
    s = GcsServer(FlightController(load_config()), [FakeLink(), FakeLink("api", onboard=True)], HomeOrigin(), 1)
    s.sim_link_ok = True
    return s


def _decode(frames):
    m = mav.MAVLink(None, 1, 1)
    return [msg for f in frames for msg in m.parse_buffer(f) or []]


def _count(link, name):
    return sum(m.get_type() == name for m in _decode(link.frames))


def _command(cmd, *params):
    p = list(params) + [0.0] * (7 - len(params))
    return mav.MAVLink_command_long_message(1, 1, cmd, 0, *p)


def _run(server, seconds, t0=100.0, dt=0.002):
    """Send the streams every control period (500 Hz) over `seconds` of the fc's clock from `t0`."""
    server.view.state = STATE
    for k in range(round(seconds / dt)):
        server.send_streams(STATE, t0 + k * dt)


def test_highres_imu_is_the_sensor_sample(server):
    server.view.sensor.fields = SAMPLE
    m = builders.highres_imu(server.view)
    assert m.time_usec == SAMPLE[0]
    assert (m.xacc, m.yacc, m.zacc, m.xgyro, m.ygyro, m.zgyro, m.xmag, m.ymag, m.zmag) == SAMPLE[1:10]
    assert (m.abs_pressure, m.diff_pressure, m.pressure_alt, m.temperature) == SAMPLE[10:14]
    assert m.fields_updated == 0x1FFF and m.id == 0  # every field updated, as HIL_SENSOR said; the reset bit dropped
    (back,) = _decode([m.pack(mav.MAVLink(None, 1, 1))])
    assert back.zacc == pytest.approx(-9.75) and back.fields_updated == 0x1FFF


def test_scaled_pressure_is_the_barometer_in_hpa_and_cdegc(server):
    server.view.sensor.fields = SAMPLE
    m = builders.scaled_pressure(server.view)
    assert (m.time_boot_ms, m.press_abs, m.press_diff, m.temperature) == (12_345, 1000.5, 0.0, 1500)


def test_odometry_is_the_state_in_local_ned_with_body_velocity(server):
    server.view.state = STATE
    m = builders.odometry(server.view)
    assert (m.frame_id, m.child_frame_id) == (mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_BODY_FRD)
    assert m.time_usec == 12_500_000 and (m.x, m.y, m.z) == STATE.p_ned_m and tuple(m.q) == STATE.q_wxyz
    # yaw 90 deg: flying North is flying to the left (-y, FRD); down stays down
    assert (m.vx, m.vy, m.vz) == pytest.approx((0.0, -1.0, -0.5), abs=1e-12)
    assert (m.rollspeed, m.pitchspeed, m.yawspeed) == STATE.w_frd_rad_s
    assert all(math.isnan(c) for c in (*m.pose_covariance, *m.velocity_covariance))  # unknown
    assert (m.estimator_type, m.reset_counter, m.quality) == (mav.MAV_ESTIMATOR_TYPE_NAIVE, 0, 0)
    fast = builders.FAST_STREAMS["ODOMETRY"]
    link = mav.MAVLink(None, 1, 1)
    assert fast.frame(0, 1, 1, *builders.odometry_values(server.view)) == m.pack(link)  # the fast frame, same bytes


def test_the_onboard_link_streams_them_at_px4s_rates_and_the_normal_link_only_the_pressure(server):
    server.view.sensor.fields = SAMPLE
    _run(server, 2.0)
    gcs, api = (ls.link for ls in server.links)
    assert (_count(api, "HIGHRES_IMU"), _count(api, "ODOMETRY"), _count(api, "SCALED_PRESSURE")) == (100, 60, 2)
    assert (_count(gcs, "HIGHRES_IMU"), _count(gcs, "ODOMETRY"), _count(gcs, "SCALED_PRESSURE")) == (0, 0, 2)


def test_without_a_sensor_sample_the_sensor_streams_send_nothing(server):
    assert server.view.sensor.fields is None
    _run(server, 1.0)
    api = server.links[1].link
    assert _count(api, "HIGHRES_IMU") == _count(api, "SCALED_PRESSURE") == 0 and _count(api, "ODOMETRY") == 30
    assert server.telemetry.request_message(server.links[1], _command(mav.MAV_CMD_REQUEST_MESSAGE, 105)) == (
        CommandResult.TEMPORARILY_REJECTED, None)


def test_set_rate_of_highres_imu_on_the_normal_link_is_honoured_on_the_sim_clock(server):
    server.view.sensor.fields = SAMPLE
    gcs = server.links[0]
    asked = _command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_HIGHRES_IMU, 20_000)  # 50 Hz
    assert server.telemetry.set_message_interval(gcs, asked) == (CommandResult.ACCEPTED, None)
    _run(server, 1.0)
    assert _count(gcs.link, "HIGHRES_IMU") == 50
    gcs.link.frames.clear()
    off = _command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_HIGHRES_IMU, -1)
    assert server.telemetry.set_message_interval(gcs, off)[0] is CommandResult.ACCEPTED
    _run(server, 1.0, t0=200.0)
    assert _count(gcs.link, "HIGHRES_IMU") == 0


def test_set_message_interval_adds_any_message_we_build_as_a_stream(server):
    gcs = server.links[0]
    tel = server.telemetry
    assert "AUTOPILOT_VERSION" not in gcs.streams
    ask = _command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 500_000)
    assert tel.set_message_interval(gcs, ask) == (CommandResult.ACCEPTED, None)
    assert gcs.streams["AUTOPILOT_VERSION"].interval_s == pytest.approx(0.5)
    _run(server, 1.0)
    assert _count(gcs.link, "AUTOPILOT_VERSION") == 2
    default = _command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0)
    assert tel.set_message_interval(gcs, default)[0] is CommandResult.ACCEPTED
    assert gcs.streams["AUTOPILOT_VERSION"].interval_s == 0.0  # no default rate: off
    # what we cannot build, HEARTBEAT (1 Hz of wall time) and a negative interval other than -1
    for msgid, interval, want in ((mav.MAVLINK_MSG_ID_SCALED_IMU, 1e5, CommandResult.UNSUPPORTED),
                                  (mav.MAVLINK_MSG_ID_HEARTBEAT, 1e5, CommandResult.DENIED),
                                  (mav.MAVLINK_MSG_ID_ODOMETRY, -5.0, CommandResult.DENIED)):
        assert tel.set_message_interval(gcs, _command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, interval))[0] is want
    assert "SCALED_IMU" not in gcs.streams and "HEARTBEAT" not in gcs.streams
    assert gcs.streams["ODOMETRY"].interval_s == 0.0  # the refused request changed nothing


def test_request_message_answers_every_message_we_build(server):
    server.view.state = STATE
    server.view.sensor.fields = SAMPLE
    tel = server.telemetry
    gcs = server.links[0]
    for name in builders.BUILDERS:
        if name == "HOME_POSITION":  # no home yet: TEMPORARILY_REJECTED (test_server)
            continue
        msgid = getattr(mav, f"MAVLINK_MSG_ID_{name}")
        result, msg = tel.request_message(gcs, _command(mav.MAV_CMD_REQUEST_MESSAGE, msgid))
        assert result is CommandResult.ACCEPTED and msg.get_type() == name, name
    assert tel.request_message(gcs, _command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_SCALED_IMU))[0] is (
        CommandResult.UNSUPPORTED)
