"""COMMAND_LONG / COMMAND_INT translation: the typed command, or the result refusing it."""

import math

import pytest

from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult, Mode
from fc.flight.commands import Arm, Disarm, Land, Reposition, ReturnToLaunch, SetMode, Takeoff
from fc.mavlink.commands import FORCE_DISARM_MAGIC, RULES, check_slots, translate

NAN = math.nan
HOME_ALT_M = 488.0


def geo(lat, lon, alt):
    return (lat, lon, alt)  # identity: the test reads what translate asked for


def test_every_rule_is_a_dialect_command():
    cmds = {v for k, v in vars(mav).items() if k.startswith("MAV_CMD_") and isinstance(v, int)}
    assert set(RULES) <= cmds


@pytest.mark.parametrize("params, expected", [
    ((1.0,), Arm()),
    ((0.0,), Disarm(force=False)),
    ((0.0, FORCE_DISARM_MAGIC), Disarm(force=True)),
    ((2.0,), CommandResult.DENIED),
    ((NAN,), CommandResult.DENIED),
])
def test_arm_disarm(params, expected):
    assert translate(mav.MAV_CMD_COMPONENT_ARM_DISARM, params) == expected


def test_takeoff_altitude_is_amsl_in_command_long_and_relative_in_a_relative_command_int():
    t = mav.MAV_CMD_NAV_TAKEOFF
    assert translate(t, (NAN,) * 7) == Takeoff(None)
    assert translate(t, (0, 0, 0, 0, 0, 0, HOME_ALT_M + 10.0), home_alt_amsl_m=HOME_ALT_M) == Takeoff(10.0)
    assert translate(t, (0, 0, 0, 0, 0, 0, 10.0)) is CommandResult.TEMPORARILY_REJECTED  # no home yet
    assert translate(t, (0, 0, 0, 0, NAN, NAN, 7.0), is_int=True,
                     frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) == Takeoff(7.0)
    assert translate(t, (0, 0, 0, 0, 0, 0, math.inf), home_alt_amsl_m=HOME_ALT_M) is CommandResult.DENIED


def test_land_and_return():
    assert translate(mav.MAV_CMD_NAV_LAND, ()) == Land()
    assert translate(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, ()) == ReturnToLaunch()


def test_set_mode_needs_the_custom_mode_flag_and_a_known_px4_mode():
    c = mav.MAV_CMD_DO_SET_MODE
    custom = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert translate(c, (custom, 4, 3)) == SetMode(Mode.from_px4(4, 3))
    assert translate(c, (0, 4, 3)) is CommandResult.UNSUPPORTED
    assert translate(c, (custom, 99, 0)) is CommandResult.UNSUPPORTED
    assert translate(c, (custom, 4.5, 3)) is CommandResult.UNSUPPORTED
    assert translate(c, (NAN, 4, 3)) is CommandResult.DENIED


def test_reposition_only_as_command_int_in_a_global_frame():
    c = mav.MAV_CMD_DO_REPOSITION
    where = {"geo_to_ned": geo, "home_alt_amsl_m": HOME_ALT_M}
    ok = translate(c, (0, 0, 0, NAN, NAN, NAN, 5.0), is_int=True, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                   x=473_977_420, y=85_455_940, **where)
    assert ok == Reposition((47.397742, 8.545594, HOME_ALT_M + 5.0), None)
    assert translate(c, (0, 0, 0, NAN, NAN, NAN, 5.0), **where) is CommandResult.UNSUPPORTED
    assert translate(c, (0, 0, 0, NAN, NAN, NAN, 5.0), is_int=True, frame=mav.MAV_FRAME_LOCAL_NED,
                     x=1, y=1, **where) is CommandResult.UNSUPPORTED
    assert translate(c, (0, 0, 0, NAN, NAN, NAN, 5.0), is_int=True, frame=mav.MAV_FRAME_GLOBAL_INT,
                     x=1, y=1) is CommandResult.TEMPORARILY_REJECTED
    assert translate(c, (0, 0, 0, NAN, NAN, NAN, NAN), is_int=True, frame=mav.MAV_FRAME_GLOBAL_INT,
                     x=1, y=1, **where) is CommandResult.DENIED
    assert translate(c, (0, 0, 0, NAN, NAN, NAN, 5.0), is_int=True, frame=mav.MAV_FRAME_GLOBAL_INT,
                     x=int(91e7), y=1, **where) is CommandResult.DENIED


def test_commands_we_do_not_fly_are_unsupported():
    assert translate(mav.MAV_CMD_DO_CHANGE_SPEED, (1.0, 5.0)) is CommandResult.UNSUPPORTED


def test_check_slots_takes_what_ground_stations_send():
    nan = math.nan
    # QGC's takeoff (param 1 = -1, yaw and position NaN, AMSL altitude), MAVProxy's `takeoff 5` (zeros)
    assert check_slots(mav.MAV_CMD_NAV_TAKEOFF, (-1, 0, 0, nan, nan, nan, 500.0)) is None
    assert check_slots(mav.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 5.0)) is None
    # arm, PX4's forced disarm and MAVProxy's `arm force` (ArduPilot's 2989: not forced here)
    for p2 in (0.0, 21196.0, 2989.0):
        assert check_slots(mav.MAV_CMD_COMPONENT_ARM_DISARM, (1, p2, 0, 0, 0, 0, 0)) is None
    # MAVSDK's goto_location: DO_REPOSITION as COMMAND_INT in GLOBAL_INT, speed -1, change-mode flag, yaw in deg
    assert check_slots(mav.MAV_CMD_DO_REPOSITION, (-1, 1, 0, 90.0, nan, nan, 510.0), True,
                       mav.MAV_FRAME_GLOBAL_INT, 473977420, 85455940) is None
    # a COMMAND_INT without a position, in the frame ground stations use
    assert check_slots(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, (0,) * 7, True, mav.MAV_FRAME_GLOBAL) is None


def test_check_slots_refuses_values_in_unused_slots_and_wrong_frames():
    inf = math.inf
    assert check_slots(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, (0, 0, 0, 0, 1e7, 0, 0)) is CommandResult.DENIED
    assert check_slots(mav.MAV_CMD_NAV_LAND, (0, 0, 0, inf, 0, 0, 0)) is CommandResult.DENIED
    assert check_slots(mav.MAV_CMD_DO_SET_MODE, (1, 4, inf, 0, 0, 0, 0)) is CommandResult.DENIED
    assert check_slots(mav.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0), True,
                       mav.MAV_FRAME_BODY_FRD) is CommandResult.UNSUPPORTED
    assert check_slots(mav.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0), True,
                       mav.MAV_FRAME_GLOBAL, 5, 0) is CommandResult.DENIED  # x, y unused: 0
    assert check_slots(31000, (0,) * 7) is CommandResult.UNSUPPORTED
