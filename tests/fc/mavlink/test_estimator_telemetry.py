"""ESTIMATOR_STATUS, the SYS_STATUS sensor health bits and the position streams follow the estimator's status
(what MAVSDK's health flags are derived from: SYS_STATUS bits, LOCAL_POSITION_NED, HOME_POSITION)."""

import pytest
from fake_link import FakeLink

from fc.config.tree import load_config
from fc.contracts.estimator_status import TRUTH_FLAGS, EstimatorKind, EstimatorStatus, Sensor, SensorFault
from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult
from fc.contracts.types import VehicleState
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.mavlink import builders, telemetry
from fc.mavlink.server import GcsServer

STATE = VehicleState(12.5, (1.5, -2.0, -10.0), (1.0, 0.0, -0.5), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
GYRO, ACCEL = mav.MAV_SYS_STATUS_SENSOR_3D_GYRO, mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
MAG, GPS = mav.MAV_SYS_STATUS_SENSOR_3D_MAG, mav.MAV_SYS_STATUS_SENSOR_GPS
BARO, PREARM = mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE, mav.MAV_SYS_STATUS_PREARM_CHECK
SENSORS = GYRO | ACCEL | MAG | GPS | BARO


@pytest.fixture
def server():
    s = GcsServer(FlightController(load_config()), [FakeLink(), FakeLink("api", onboard=True)], HomeOrigin(), 1)
    s.sim_link_ok = True
    s.view.state = STATE
    return s


def tell(server, flags=TRUTH_FLAGS, eph=0.4, unhealthy=(), t=12.5):
    server.view.fc.on_estimator_status(EstimatorStatus(
        t, EstimatorKind.EKF, flags, vel_ratio=0.1, pos_horiz_ratio=0.2, pos_vert_ratio=0.3, mag_ratio=0.4,
        pos_horiz_accuracy_m=eph, pos_vert_accuracy_m=0.6, unhealthy=unhealthy))


def health(server):
    return builders.sys_status(server.view).onboard_control_sensors_health


def test_estimator_status_carries_the_flags_ratios_and_accuracies(server):
    tell(server)
    m = builders.estimator_status(server.view)
    assert m.get_type() == "ESTIMATOR_STATUS" and m.flags == TRUTH_FLAGS and m.time_usec == 12_500_000
    assert (m.vel_ratio, m.pos_horiz_ratio, m.pos_vert_ratio, m.mag_ratio) == pytest.approx((0.1, 0.2, 0.3, 0.4))
    assert (m.pos_horiz_accuracy, m.pos_vert_accuracy) == pytest.approx((0.4, 0.6))
    m.pack(mav.MAVLink(None, 1, 1))


def test_estimator_status_streams_at_px4s_rates():
    assert telemetry.DEFAULT_RATES["ESTIMATOR_STATUS"] == (0.5, 1.0)  # mavlink_main.cpp: normal, onboard


def test_a_healthy_estimate_leaves_every_sensor_healthy(server):
    tell(server)
    assert health(server) & SENSORS == SENSORS


@pytest.mark.parametrize(("sensor", "bit"), [(Sensor.GYRO, GYRO), (Sensor.ACCEL, ACCEL), (Sensor.MAG, MAG),
                                             (Sensor.BARO, BARO), (Sensor.GPS, GPS)])
def test_an_unhealthy_sensor_clears_its_health_bit_only(server, sensor, bit):
    tell(server, unhealthy=((sensor, SensorFault.STUCK),))
    h = health(server)
    assert not h & bit and h & SENSORS == SENSORS & ~bit
    assert builders.sys_status(server.view).onboard_control_sensors_present & bit  # still present


def test_a_position_estimate_beyond_com_pos_fs_eph_clears_the_gps_bit_and_the_position_streams(server):
    tell(server, eph=0.4)
    assert builders.local_position_ned(server.view) is not None
    tell(server, eph=13.0, t=13.0)  # beyond 2.5 x 5 m: lost (the flags still say dead reckoning is fine)
    assert not health(server) & GPS
    assert builders.local_position_ned(server.view) is not None  # the estimator's own flags: still sent
    tell(server, flags=TRUTH_FLAGS & ~(mav.ESTIMATOR_POS_HORIZ_REL | mav.ESTIMATOR_POS_HORIZ_ABS), eph=20.0, t=14.0)
    assert builders.local_position_ned(server.view) is None and builders.global_position_int(server.view) is None
    assert builders.VALUES["LOCAL_POSITION_NED"](server.view) is None  # the stream skips it
    gcs = server.links[0]
    ask = mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                           mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 0, 0, 0, 0, 0, 0)
    assert server.telemetry.request_message(gcs, ask) == (CommandResult.TEMPORARILY_REJECTED, None)


def test_gps_raw_int_is_not_sent_while_the_gps_is_lost(server):
    tell(server)
    assert builders.gps_raw_int(server.view).fix_type == mav.GPS_FIX_TYPE_3D_FIX
    tell(server, unhealthy=((Sensor.GPS, SensorFault.TIMEOUT),))
    assert builders.gps_raw_int(server.view) is None and builders.VALUES["GPS_RAW_INT"](server.view) is None
    tell(server, unhealthy=((Sensor.GPS, SensorFault.REJECTED),))  # a glitch: the receiver still sends
    assert builders.gps_raw_int(server.view) is not None


def test_the_prearm_bit_follows_the_estimators_prearm_check(server):
    fc = server.view.fc
    for k in range(600):  # at rest on the ground: the land detector confirms it
        fc.step(VehicleState(k * 0.002, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    assert fc.landed
    tell(server, flags=mav.ESTIMATOR_ATTITUDE)  # aligning: no position yet
    assert not health(server) & PREARM
    tell(server, t=20.0)
    tell(server, t=21.5)  # a second of good statuses
    assert health(server) & PREARM


def test_without_the_sim_no_sensor_is_healthy(server):
    tell(server)
    server.sim_link_ok = False
    assert health(server) & SENSORS == 0
