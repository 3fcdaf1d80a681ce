"""The mission commands PX4 answers (MAVProxy's `wp set`, DO_LAND_START) and GET_HOME_POSITION, over loopback UDP
with the controller and plant in process: each command's ACK and its effect, and the refusals."""

import math

import pytest
from bench import ORIGIN, Bench, fc_dialect

from fc.contracts.geometry import ned_to_geodetic
from fc.contracts.mav import mav
from fc.contracts.modes import Mode

NAN = math.nan
ARM, TAKEOFF, SET_MODE = mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_DO_SET_MODE
SET_CURRENT, LAND_START = mav.MAV_CMD_DO_SET_MISSION_CURRENT, mav.MAV_CMD_DO_LAND_START
GET_HOME = mav.MAV_CMD_GET_HOME_POSITION
ACCEPTED, DENIED, FAILED = mav.MAV_RESULT_ACCEPTED, mav.MAV_RESULT_DENIED, mav.MAV_RESULT_FAILED
TEMP_REJECTED, UNSUPPORTED = mav.MAV_RESULT_TEMPORARILY_REJECTED, mav.MAV_RESULT_UNSUPPORTED
REL, MISSION_FRAME = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_FRAME_MISSION
WP, LAND = mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_CMD_NAV_LAND
MISSION_MODE = (float(mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), 4.0, 4.0)  # AUTO.MISSION
ALT_M = 4.0  # the items' height above home
# north, east [m] of each waypoint; item 3 is the DO_LAND_START marker, 4 and 5 the landing
POINTS = {0: (4.0, 0.0), 1: (8.0, 0.0), 2: (0.0, 6.0), 4: (0.0, -5.0), 5: (0.0, -5.0)}


def geo(north_m, east_m):
    lat, lon, _ = ned_to_geodetic((north_m, east_m, 0.0), ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m)
    return round(lat * 1e7), round(lon * 1e7)


def mission(marker=True):
    """Three waypoints, [the DO_LAND_START marker,] a waypoint and a landing (field tuples after seq)."""
    items = [(REL, WP, 0.0, 0.0, 0.0, NAN, *geo(*POINTS[i]), ALT_M) for i in (0, 1, 2)]
    if marker:
        items.append((MISSION_FRAME, mav.MAV_CMD_DO_LAND_START, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0))
    items += [(REL, WP, 0.0, 0.0, 0.0, NAN, *geo(*POINTS[4]), ALT_M),
              (REL, LAND, 0.0, 0.0, 0.0, NAN, *geo(*POINTS[5]), 0.0)]
    return items


def fly_until(b, done, steps=20 * 500):
    """Step until `done(reached)`; the MISSION_ITEM_REACHED seqs seen on the way, in order (the GCS reads all the
    while, so it heartbeats)."""
    reached = []
    for _ in range(steps):
        b.pump(1)
        m = b.gcs.recv(0.0)
        while m is not None:
            if m.get_type() == "MISSION_ITEM_REACHED":
                reached.append(m.seq)
            m = b.gcs.recv(0.0)
        if done(reached):
            return reached
    raise AssertionError(f"not done; reached {reached}")


def near(b, seq, tol_m=1.1):
    """The vehicle is within `tol_m` horizontally of item `seq` (NAV_ACC_RAD is 1 m)."""
    p = b.fc.last_state.p_ned_m
    north, east = POINTS[seq]
    return math.hypot(p[0] - north, p[1] - east) <= tol_m


def mission_current(b, seq):
    """The next MISSION_CURRENT reporting `seq` (1 Hz stream)."""
    return b.request(lambda: None, "MISSION_CURRENT", lambda m: m.seq == seq, steps=1200)


@pytest.fixture
def ground():
    b = Bench()
    b.pump(600)  # the land detector confirms the ground
    yield b
    b.close()


@pytest.fixture
def fresh():
    """Just started: on the ground, the land detector not yet sure, so no home."""
    b = Bench()
    yield b
    b.close()


@pytest.fixture
def hovering():
    """Hovering at MIS_TAKEOFF_ALT over home with the mission uploaded, in Hold."""
    b = Bench()
    b.pump(600)
    assert b.command(ARM, 1).result == ACCEPTED
    assert b.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN).result == ACCEPTED
    b.pump(10 * 500)
    assert b.fc.mode is Mode.HOLD
    assert b.upload(mission()) == mav.MAV_MISSION_ACCEPTED
    yield b
    b.close()


# ------------------------------------------------------------------ DO_SET_MISSION_CURRENT (MAVProxy's wp set)
def test_wp_set_moves_mission_current_and_mission_mode_flies_to_that_item_first(hovering):
    b = hovering
    assert b.command(SET_CURRENT, 2).result == ACCEPTED
    assert b.fc.mode is Mode.HOLD  # the mode is the pilot's: nothing flies yet
    assert mission_current(b, 2).seq == 2
    assert b.command(SET_MODE, *MISSION_MODE).result == ACCEPTED
    reached = fly_until(b, lambda r: 2 in r)
    assert reached[:1] == [2]  # items 0 and 1 were skipped
    assert near(b, 2)


def test_wp_set_in_mission_mode_turns_the_vehicle_to_that_item(hovering):
    b = hovering
    assert b.command(SET_CURRENT, 2).result == ACCEPTED
    assert b.command(SET_MODE, *MISSION_MODE).result == ACCEPTED
    fly_until(b, lambda _r: b.fc.last_state.p_ned_m[1] > 2.0)  # on the way east to item 2
    assert b.command(SET_CURRENT, 0).result == ACCEPTED
    assert b.fc.mission.current_seq == 0
    reached = fly_until(b, lambda r: 0 in r)
    assert 2 not in reached and reached[0] == 0
    assert near(b, 0)


def test_wp_set_minus_one_keeps_the_current_item(hovering):
    b = hovering
    assert b.command(SET_CURRENT, 1).result == ACCEPTED
    assert b.command(SET_CURRENT, -1, 1).result == ACCEPTED
    assert b.fc.mission.current_seq == 1


@pytest.mark.parametrize(("params", "result"), [
    ((6,), FAILED),  # past the last item (PX4: FAILED)
    ((NAN,), DENIED),
    ((-2,), DENIED),
    ((1.5,), DENIED),
    ((1, 0.5), DENIED),  # param 2 is a MAV_BOOL
    ((1, 2), DENIED),
    ((1, 0, 1), DENIED),  # a reserved slot
    ((1e7,), DENIED),
])
def test_wp_set_with_a_bad_index_or_value_is_refused_and_changes_nothing(hovering, params, result):
    b = hovering
    assert b.command(SET_CURRENT, 1).result == ACCEPTED
    before = b.snapshot()
    assert b.command(SET_CURRENT, *params).result == result
    assert b.fc.mission.current_seq == 1 and b.snapshot() == before


def test_wp_set_without_a_mission_fails(ground):
    assert ground.fc.mission.count() == 0
    assert ground.command(SET_CURRENT, 0).result == FAILED


# ------------------------------------------------------------------ DO_LAND_START
def test_land_start_flies_the_landing_after_the_marker_and_lands(hovering):
    b = hovering
    assert b.command(LAND_START).result == ACCEPTED
    assert b.fc.mode is Mode.MISSION
    reached = fly_until(b, lambda r: 4 in r)
    assert reached[:2] == [3, 4]  # the marker, then the landing's first item; 0-2 skipped
    assert near(b, 4)
    fly_until(b, lambda _r: b.fc.landed, steps=40 * 500)  # NAV_LAND: touchdown
    assert near(b, 5, tol_m=1.0)


def test_land_start_without_a_marker_is_denied_and_changes_nothing(hovering):
    b = hovering
    assert b.upload(mission(marker=False)) == mav.MAV_MISSION_ACCEPTED
    before = b.snapshot()
    assert b.command(LAND_START).result == DENIED  # PX4: CANCELLED, which this dialect lacks
    assert b.snapshot() == before and b.fc.mode is Mode.HOLD


def test_land_start_without_a_mission_or_with_bad_values_is_denied(ground):
    assert ground.command(LAND_START).result == DENIED
    assert ground.command(LAND_START, 1).result == DENIED  # a reserved slot
    assert ground.command(LAND_START, 0, 0, 0, 0, 91.0, 0.0).result == DENIED  # no latitude
    assert ground.fc.mode is not Mode.MISSION


def test_land_start_without_a_home_is_denied(fresh):
    assert fresh.upload(mission()) == mav.MAV_MISSION_ACCEPTED
    assert fresh.fc.home_ned_m is None
    assert fresh.command(LAND_START).result == DENIED
    assert fresh.fc.mode is not Mode.MISSION


# ------------------------------------------------------------------ GET_HOME_POSITION
def test_get_home_position_sends_home_position_equal_to_home(hovering):
    b = hovering
    b.gcs.drain()
    b.gcs.mav.command_long_send(1, 1, GET_HOME, 0, 0, 0, 0, 0, 0, 0, 0)
    ack = b.request(lambda: None, "COMMAND_ACK", lambda m: m.command == GET_HOME, drain=False)
    assert ack.result == ACCEPTED
    hp = b.request(lambda: None, "HOME_POSITION", drain=False, steps=5)  # right after the ACK, not the 0.5 Hz stream
    home = b.fc.home_ned_m
    lat, lon, alt = ned_to_geodetic(home, ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m)
    assert (hp.latitude, hp.longitude, hp.altitude) == (round(lat * 1e7), round(lon * 1e7), round(alt * 1000))
    assert (hp.x, hp.y, hp.z) == pytest.approx(home, abs=1e-5)


def test_get_home_position_before_a_home_is_temporarily_rejected(fresh):
    assert fresh.fc.home_ned_m is None
    assert fresh.command(GET_HOME).result == TEMP_REJECTED
    assert fresh.command(GET_HOME, 1).result == DENIED  # a reserved slot


# ------------------------------------------------------------------ PROTOCOL_VERSION (QGroundControl 4.x)
PROTOCOL_VERSION = mav.MAVLINK_MSG_ID_PROTOCOL_VERSION


def protocol_version_after(b, cmd, *params):
    """The ACK of `cmd` and the PROTOCOL_VERSION frames that came by the next control steps, decoded as QGC's
    MAVLink library decodes them."""
    ack = b.command(cmd, *params)
    got = []
    for _ in range(5):
        b.pump(1)
        m = b.gcs.recv(0.02)
        while m is not None:
            m = fc_dialect(m)
            if m.get_type() == "PROTOCOL_VERSION":
                got.append(m)
            m = b.gcs.recv(0.0)
    return ack, got


def assert_px4s_protocol_version(got):
    """PX4's Mavlink::send_protocol_version: MAVLink 2 active, 1.0 to 2.0 spoken; no git hash known: zeros."""
    assert len(got) == 1
    pv = got[0]
    assert (pv.version, pv.min_version, pv.max_version) == (200, 100, 200)
    assert pv.spec_version_hash == [0] * 8 and pv.library_version_hash == [0] * 8
    assert pv.get_msgbuf()[0] == 0xFD and (pv.get_srcSystem(), pv.get_srcComponent()) == (1, 1)  # MAVLink 2


def test_request_message_protocol_version_is_accepted_and_answered_as_px4(ground):
    ack, got = protocol_version_after(ground, mav.MAV_CMD_REQUEST_MESSAGE, PROTOCOL_VERSION)
    assert ack.result == ACCEPTED
    assert_px4s_protocol_version(got)


def test_request_protocol_version_with_param1_true_is_accepted_and_answered(ground):
    ack, got = protocol_version_after(ground, mav.MAV_CMD_REQUEST_PROTOCOL_VERSION, mav.MAV_BOOL_TRUE)
    assert ack.result == ACCEPTED
    assert_px4s_protocol_version(got)


@pytest.mark.parametrize("params", [(0.0,), (2.0,), (NAN,), (0.5,), (1.0, 1.0)],
                         ids=["false asks nothing", "not a bool", "NaN", "not an integer", "a reserved slot set"])
def test_request_protocol_version_otherwise_is_denied_with_no_message(ground, params):
    ack, got = protocol_version_after(ground, mav.MAV_CMD_REQUEST_PROTOCOL_VERSION, *params)
    assert ack.result == DENIED and got == []
