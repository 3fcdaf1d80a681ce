"""COMMAND_LONG / COMMAND_INT -> typed Command, with the validation PX4 applies. Pure.

Works on plain numbers (command id, seven params, frame), one rule per MAV_CMD in RULES. A command we
understand but whose values are wrong yields DENIED; one we do not fly yields UNSUPPORTED; the link
answers either with one COMMAND_ACK and nothing changes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult, Mode
from fc.flight.commands import (
    Arm,
    Command,
    Disarm,
    Land,
    LandStart,
    Reposition,
    ReturnToLaunch,
    SetMissionCurrent,
    SetMode,
    Takeoff,
)
from fc.flight.mission import ALT_LIMIT_M, GLOBAL_FRAMES, LAT_E7_MAX, LON_E7_MAX, RELATIVE_FRAMES, GeoToNed

FORCE_DISARM_MAGIC = 21196.0  # COMPONENT_ARM_DISARM param2: disarm even in flight


def _finite(x: float) -> bool:
    return math.isfinite(x)


def _altitude(x: float) -> bool:
    """A param 7 altitude [m], AMSL or relative: finite and physical (the geofence is the commander's)."""
    return math.isfinite(x) and -ALT_LIMIT_M <= x <= ALT_LIMIT_M


@dataclass(frozen=True)
class Request:
    """One COMMAND_LONG / COMMAND_INT as plain numbers: params 1-7 (NaN where absent), and for COMMAND_INT the
    frame and x, y [degE7]; with where the vehicle is (None: no home yet)."""

    p: list[float]
    is_int: bool
    frame: int
    x: int
    y: int
    geo_to_ned: GeoToNed | None
    home_alt_amsl_m: float | None


def translate(command: int, params: Sequence[float], *, is_int: bool = False, frame: int = mav.MAV_FRAME_GLOBAL,
              x: int = 0, y: int = 0, geo_to_ned: GeoToNed | None = None,
              home_alt_amsl_m: float | None = None) -> Command | CommandResult:
    """The Command for a COMMAND_LONG (params 1-7) or COMMAND_INT (params 1-4, x, y, z = params[6]).

    Returns a CommandResult instead when the command is refused before it reaches the controller.
    """
    rule = RULES.get(command)
    if rule is None:
        return CommandResult.UNSUPPORTED
    p = list(params) + [math.nan] * (7 - len(params))
    return rule(Request(p, is_int, frame, x, y, geo_to_ned, home_alt_amsl_m))


def _arm_disarm(r: Request) -> Command | CommandResult:
    p = r.p
    if p[0] == 1.0:
        return Arm()
    if p[0] == 0.0:
        return Disarm(force=p[1] == FORCE_DISARM_MAGIC)
    return CommandResult.DENIED


def _takeoff(r: Request) -> Command | CommandResult:
    alt = r.p[6]
    if math.isnan(alt):
        return Takeoff(None)  # PX4: MIS_TAKEOFF_ALT
    if not _altitude(alt):
        return CommandResult.DENIED
    if r.is_int and r.frame in RELATIVE_FRAMES:
        return Takeoff(alt)
    if r.home_alt_amsl_m is None:
        return CommandResult.TEMPORARILY_REJECTED
    return Takeoff(alt - r.home_alt_amsl_m)  # PX4 reads param 7 as AMSL


def _land(r: Request) -> Command | CommandResult:
    return Land()


def _return_to_launch(r: Request) -> Command | CommandResult:
    return ReturnToLaunch()


def _set_mode(r: Request) -> Command | CommandResult:
    base, main, sub = r.p[0], r.p[1], r.p[2]
    if not (_finite(base) and _finite(main)):
        return CommandResult.DENIED
    if not int(base) & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return CommandResult.UNSUPPORTED
    sub_i = int(sub) if _finite(sub) else 0
    mode = Mode.from_px4(int(main), sub_i)
    if mode is None or main != int(main):
        return CommandResult.UNSUPPORTED
    return SetMode(mode)


def _set_standard_mode(r: Request) -> Command | CommandResult:
    """DO_SET_STANDARD_MODE: param1 a MAV_STANDARD_MODE. PX4 (Commander.cpp): one it has no mode for (NON_STANDARD,
    or a standard mode this vehicle does not fly) is FAILED; else the mode is set as DO_SET_MODE sets it."""
    std = r.p[0]
    if not (_finite(std) and std == int(std)):
        return CommandResult.DENIED
    mode = Mode.from_standard(int(std))
    return CommandResult.FAILED if mode is None else SetMode(mode)


def _reposition(r: Request) -> Command | CommandResult:
    """DO_REPOSITION: only as COMMAND_INT in a global frame (PX4; MAVSDK sends it so)."""
    if not r.is_int:
        return CommandResult.UNSUPPORTED
    if r.frame not in GLOBAL_FRAMES:
        return CommandResult.UNSUPPORTED
    if r.geo_to_ned is None or r.home_alt_amsl_m is None:
        return CommandResult.TEMPORARILY_REJECTED
    z = r.p[6]
    yaw = r.p[3]
    x, y = r.x, r.y
    in_range = -LAT_E7_MAX <= x <= LAT_E7_MAX and -LON_E7_MAX <= y <= LON_E7_MAX
    if not _altitude(z) or not in_range or (x == 0 and y == 0):
        return CommandResult.DENIED
    if not math.isnan(yaw) and not _finite(yaw):
        return CommandResult.DENIED
    alt = z + r.home_alt_amsl_m if r.frame in RELATIVE_FRAMES else z
    ned = r.geo_to_ned(x * 1e-7, y * 1e-7, alt)
    return Reposition(ned, None if math.isnan(yaw) else yaw)


def _set_mission_current(r: Request) -> Command | CommandResult:
    """DO_SET_MISSION_CURRENT: param1 an item index, -1 keeps the current one; param2 (reset jump counters, we
    have none) a MAV_BOOL, 0 or 1. PX4 (navigator_main.cpp) denies a non-finite or < -1 index and any other
    param2; an index past the mission is the commander's (FAILED)."""
    seq, reset = r.p[0], r.p[1]
    if not (_finite(seq) and seq >= -1.0 and seq == int(seq)):
        return CommandResult.DENIED
    if not (math.isnan(reset) or reset in (0.0, 1.0)):
        return CommandResult.DENIED
    return SetMissionCurrent(None if seq == -1.0 else int(seq))


def _land_start(r: Request) -> Command | CommandResult:
    """DO_LAND_START: params 5, 6 pick among a fixed wing's landings; a multicopter flies the first."""
    return LandStart()


# The commands we fly, by MAV_CMD; any other one is UNSUPPORTED.
RULES: dict[int, Callable[[Request], Command | CommandResult]] = {
    mav.MAV_CMD_COMPONENT_ARM_DISARM: _arm_disarm,
    mav.MAV_CMD_NAV_TAKEOFF: _takeoff,
    mav.MAV_CMD_NAV_LAND: _land,
    mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: _return_to_launch,
    mav.MAV_CMD_DO_SET_MODE: _set_mode,
    mav.MAV_CMD_DO_SET_STANDARD_MODE: _set_standard_mode,
    mav.MAV_CMD_DO_REPOSITION: _reposition,
    mav.MAV_CMD_DO_SET_MISSION_CURRENT: _set_mission_current,
    mav.MAV_CMD_DO_LAND_START: _land_start,
}


# ------------------------------------------------------------------ the slots every command may use
# PX4 (test_mavlink_param_validation): a param slot the command does not use must hold 0 or NaN, and a used
# one a finite value in its range (NaN: the default, where the spec allows it); otherwise DENIED, before the
# command's rule or the link's handler sees it. A COMMAND_INT names a frame: the positional commands take a
# global one, the others a global one or MAV_FRAME_MISSION (what ground stations send), and x, y = 0.
SlotCheck = Callable[[float], bool]


def _reserved(v: float) -> bool:
    return v == 0.0 or math.isnan(v)


def _within(lo: float, hi: float) -> SlotCheck:
    """A finite value in [lo, hi], or NaN (the command's default)."""
    return lambda v: math.isnan(v) or lo <= v <= hi


_ANGLE_DEG = _within(-360.0, 360.0)
_LAT_DEG = _within(-90.0, 90.0)
_LON_DEG = _within(-180.0, 180.0)
_ALT_M = _within(-ALT_LIMIT_M, ALT_LIMIT_M)
_MSG_ID = _within(0.0, float(2**24 - 1))
_MSG_ARG = _within(-1e6, 1e6)  # REQUEST_MESSAGE params 2-6: message-specific indices
_RESPONSE_TARGET = _within(0.0, 2.0)  # 0 the requester, 1 the GCS, 2 broadcast
R = _reserved


@dataclass(frozen=True)
class CommandSlots:
    """What each of a command's seven params may hold; `positional`: params 5-7 are a global position."""

    slots: tuple[SlotCheck, SlotCheck, SlotCheck, SlotCheck, SlotCheck, SlotCheck, SlotCheck]
    positional: bool = False


SLOTS: dict[int, CommandSlots] = {
    # param 2: 21196 forces, any other value does not (PX4; MAVProxy's "arm force" sends ArduPilot's 2989)
    mav.MAV_CMD_COMPONENT_ARM_DISARM: CommandSlots((_within(0.0, 1.0), _within(0.0, 65535.0), R, R, R, R, R)),
    mav.MAV_CMD_NAV_TAKEOFF: CommandSlots((_within(-90.0, 90.0), R, _within(0.0, 1.0), _ANGLE_DEG, _LAT_DEG,
                                           _LON_DEG, _ALT_M), positional=True),
    mav.MAV_CMD_NAV_LAND: CommandSlots((_within(0.0, ALT_LIMIT_M), _within(0.0, 2.0), R, _ANGLE_DEG, _LAT_DEG,
                                        _LON_DEG, _ALT_M), positional=True),
    mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: CommandSlots((R, R, R, R, R, R, R)),
    mav.MAV_CMD_DO_SET_MODE: CommandSlots((_within(0.0, 255.0), _within(0.0, 255.0), _within(0.0, 255.0),
                                           R, R, R, R)),
    mav.MAV_CMD_DO_SET_STANDARD_MODE: CommandSlots((_within(0.0, 255.0), R, R, R, R, R, R)),
    mav.MAV_CMD_DO_REPOSITION: CommandSlots((_within(-1.0, 100.0), _within(0.0, 3.0), _within(-1e3, 1e3), _ANGLE_DEG,
                                             _LAT_DEG, _LON_DEG, _ALT_M), positional=True),
    mav.MAV_CMD_REQUEST_MESSAGE: CommandSlots((_MSG_ID, _MSG_ARG, _MSG_ARG, _MSG_ARG, _MSG_ARG, _MSG_ARG,
                                               _RESPONSE_TARGET)),
    mav.MAV_CMD_SET_MESSAGE_INTERVAL: CommandSlots((_MSG_ID, _within(-1.0, 1e8), R, R, R, R, _RESPONSE_TARGET)),
    mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: CommandSlots((_within(0.0, 1.0), R, R, R, R, R, R)),
    mav.MAV_CMD_REQUEST_PROTOCOL_VERSION: CommandSlots((_within(0.0, 1.0), R, R, R, R, R, R)),
    # param 1: an item index (-1 keeps it), param 2: reset the jump counters (a MAV_BOOL)
    mav.MAV_CMD_DO_SET_MISSION_CURRENT: CommandSlots((_within(-1.0, 65535.0), _within(0.0, 1.0), R, R, R, R, R)),
    # params 5, 6: the landing's position (a fixed wing's choice among several), not a target
    mav.MAV_CMD_DO_LAND_START: CommandSlots((R, R, R, R, _LAT_DEG, _LON_DEG, R)),
    mav.MAV_CMD_GET_HOME_POSITION: CommandSlots((R, R, R, R, R, R, R)),
}
_NON_POSITIONAL_FRAMES = frozenset({*GLOBAL_FRAMES, mav.MAV_FRAME_MISSION})


def check_slots(command: int, params: Sequence[float], is_int: bool = False, frame: int = mav.MAV_FRAME_GLOBAL,
                x: int = 0, y: int = 0) -> CommandResult | None:
    """None if every param of the command is one it may hold (COMMAND_LONG: params 1-7; COMMAND_INT: params 1-4,
    x, y [degE7] and z = params[6], in `frame`); else the refusal: UNSUPPORTED for a command we do not know or a
    frame it does not take, DENIED for a value."""
    spec = SLOTS.get(command)
    if spec is None:
        return CommandResult.UNSUPPORTED
    checks = spec.slots
    if is_int:
        if frame not in (GLOBAL_FRAMES if spec.positional else _NON_POSITIONAL_FRAMES):
            return CommandResult.UNSUPPORTED
        if spec.positional:
            if not (-LAT_E7_MAX <= x <= LAT_E7_MAX and -LON_E7_MAX <= y <= LON_E7_MAX):
                return CommandResult.DENIED
        elif x != 0 or y != 0:
            return CommandResult.DENIED
        used = (0, 1, 2, 3, 6)
    else:
        used = (0, 1, 2, 3, 4, 5, 6)
    for i in used:
        if not checks[i](float(params[i])):
            return CommandResult.DENIED
    return None
