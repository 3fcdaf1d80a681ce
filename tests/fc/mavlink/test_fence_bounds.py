"""Targets over MAVLink against the geofence and the physical limits (loopback UDP, the controller and plant in
process): refused with the right answer, counted, and nothing changes."""

import math

import pytest
from bench import ORIGIN, Bench

from fc.contracts.geometry import ned_to_geodetic
from fc.contracts.mav import mav
from fc.contracts.modes import Mode

NAN = math.nan
ARM, TAKEOFF, REPOSITION = mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_DO_REPOSITION
DENIED, ACCEPTED = mav.MAV_RESULT_DENIED, mav.MAV_RESULT_ACCEPTED
FENCE = {"max_hor_dist_m": 20.0, "max_ver_dist_m": 10.0}
POS_ONLY = 0b0000_1101_1111_1000  # x, y, z used; velocity, acceleration, yaw rate ignored (yaw used)



@pytest.fixture(scope="module")
def hovering():
    b = Bench({"fence": FENCE})
    b.pump(600)  # the land detector confirms the ground
    assert b.command(ARM, 1).result == ACCEPTED
    assert b.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN).result == ACCEPTED  # MIS_TAKEOFF_ALT 2.5 m
    b.pump(15 * 500)
    assert b.fc.mode is Mode.HOLD and b.fc.home_ned_m is not None
    yield b
    b.close()


def geo(p_ned_m):
    lat, lon, alt = ned_to_geodetic(p_ned_m, ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m)
    return round(lat * 1e7), round(lon * 1e7), alt


@pytest.mark.parametrize("z", [1e38, -1e38, 1e7, 10.5])
def test_reposition_beyond_the_limits_or_the_fence_is_denied_and_changes_nothing(hovering, z):
    b = hovering
    x, y, _ = geo((5.0, 5.0, 0.0))
    before = b.snapshot()
    ack = b.command_int(REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, x, y, z)  # z: height above home
    assert ack.result == DENIED and b.snapshot() == before


def test_reposition_outside_the_fence_horizontally_is_denied_and_inside_is_accepted(hovering):
    b = hovering
    before = b.snapshot()
    x, y, _ = geo((25.0, 0.0, 0.0))
    assert b.command_int(REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, x, y, 5.0).result == DENIED
    assert b.snapshot() == before
    x, y, _ = geo((3.0, 0.0, 0.0))
    assert b.command_int(REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, x, y, 5.0).result == ACCEPTED
    assert b.fc.hold_ned_m == pytest.approx((3.0, 0.0, b.fc.home_ned_m[2] - 5.0), abs=0.02)  # degE7 rounding


def test_a_takeoff_above_gf_max_ver_dist_is_denied():
    b = Bench({"fence": FENCE})
    b.pump(600)  # the land detector confirms the ground
    try:
        before = b.snapshot()
        above = ORIGIN.alt_m - b.fc.home_ned_m[2] + 12.0  # AMSL, 12 m over home: the fence is 10 m
        assert b.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, above).result == DENIED
        assert b.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 1e38).result == DENIED
        assert b.snapshot() == before
        assert b.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, above - 4.0).result == ACCEPTED
        assert b.fc.takeoff_alt_m == pytest.approx(8.0, abs=1e-3)
    finally:
        b.close()


REL = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
WP = mav.MAV_CMD_NAV_WAYPOINT


@pytest.mark.parametrize(("z", "where", "result"), [
    (1e38, (5.0, 0.0), mav.MAV_MISSION_INVALID_PARAM7),
    (-1e38, (5.0, 0.0), mav.MAV_MISSION_INVALID_PARAM7),
    (12.0, (5.0, 0.0), mav.MAV_MISSION_INVALID_PARAM7),  # above GF_MAX_VER_DIST
    (5.0, (30.0, 0.0), mav.MAV_MISSION_INVALID_PARAM5_X),  # beyond GF_MAX_HOR_DIST
])
def test_a_mission_item_beyond_the_limits_or_the_fence_is_refused_and_the_mission_kept(hovering, z, where, result):
    b = hovering
    x, y, _ = geo((*where, 0.0))
    ok = (REL, WP, 0.0, 0.0, 0.0, NAN, *geo((2.0, 0.0, 0.0))[:2], 4.0)
    assert b.upload([ok]) == mav.MAV_MISSION_ACCEPTED
    version = b.fc.mission.version
    assert b.upload([ok, (REL, WP, 0.0, 0.0, 0.0, NAN, x, y, z)]) == result
    assert b.fc.mission.version == version and b.fc.mission.count() == 1


def setpoint(b, p_ned_m):
    b.gcs.mav.set_position_target_local_ned_send(0, 1, 1, mav.MAV_FRAME_LOCAL_NED, POS_ONLY, *p_ned_m,
                                                 0, 0, 0, 0, 0, 0, 0.0, 0.0)
    b.pump(5)


def test_an_offboard_setpoint_outside_the_fence_is_refused_and_counted(hovering):
    b = hovering
    home = b.fc.home_ned_m
    before = b.snapshot()
    for p in ((25.0, 0.0, home[2] - 5.0), (0.0, 0.0, home[2] - 11.0), (0.0, 0.0, -1e38)):
        setpoint(b, p)
    assert b.snapshot() == before
    rejected = {k: n for k, n in b.server.rejected.items() if k.startswith("setpoint")}
    assert rejected == {"setpoint: beyond GF_MAX_HOR_DIST": 1, "setpoint: above GF_MAX_VER_DIST": 1,
                        "setpoint: position out of range": 1}
    setpoint(b, (4.0, 0.0, home[2] - 5.0))
    assert b.fc.offboard.setpoint.p_ned_m == (4.0, 0.0, home[2] - 5.0)


def follow_target(b, lat, lon, alt, vel=(0.0, 0.0, 0.0), caps=2):
    b.gcs.mav.follow_target_send(0, caps, lat, lon, alt, list(vel), [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], 0)
    b.pump(5)


def test_follow_target_with_an_absurd_altitude_or_velocity_is_refused_and_counted(hovering):
    b = hovering
    lat, lon, alt = geo((5.0, 0.0, -3.0))
    before = b.snapshot()
    follow_target(b, lat, lon, 1e38)
    follow_target(b, lat, lon, -1e38)
    follow_target(b, lat, lon, alt, vel=(1e38, 0.0, 0.0))
    follow_target(b, lat, lon, alt, vel=(0.0, 0.0, -1e38))
    far_lat, far_lon, _ = geo((200_000.0, 0.0, 0.0))
    follow_target(b, far_lat, far_lon, alt)
    assert b.snapshot() == before
    rejected = {k: n for k, n in b.server.rejected.items() if k.startswith("FOLLOW_TARGET")}
    assert rejected == {"FOLLOW_TARGET: altitude out of range": 2, "FOLLOW_TARGET: velocity out of range": 2,
                        "FOLLOW_TARGET: beyond the physical limits": 1}
    follow_target(b, lat, lon, alt, vel=(1e38, 0.0, 0.0), caps=0)  # the velocity is not used: taken, at rest
    assert b.fc.follow.external is not None and b.fc.follow.external.v_ned_m_s == (0.0, 0.0, 0.0)
