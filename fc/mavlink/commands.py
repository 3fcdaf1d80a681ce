"""COMMAND_LONG / COMMAND_INT -> typed Command, with the validation PX4 applies. Pure.

Works on plain numbers (command id, seven params, frame), so it is tested without pymavlink. A command
we understand but whose values are wrong yields DENIED; one we do not fly yields UNSUPPORTED; the link
answers either with one COMMAND_ACK and nothing changes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from fc.contracts.modes import CommandResult, Mode
from fc.contracts.types import Vec3
from fc.flight.commands import Arm, Command, Disarm, Land, Reposition, ReturnToLaunch, SetMode, Takeoff

# MAV_CMD ids (common.xml)
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
DO_SET_MODE = 176
DO_REPOSITION = 192
COMPONENT_ARM_DISARM = 400
SET_MESSAGE_INTERVAL = 511
REQUEST_MESSAGE = 512
REQUEST_AUTOPILOT_CAPABILITIES = 520
FORCE_DISARM_MAGIC = 21196.0

# MAV_FRAME
FRAME_GLOBAL = 0
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1

# (lat_deg, lon_deg, alt_amsl_m) -> NED [m] relative to the local origin; and the home altitude AMSL
GeoToNed = Callable[[float, float, float], Vec3]


def _finite(x: float) -> bool:
    return math.isfinite(x)


def translate(command: int, params: Sequence[float], *, is_int: bool = False, frame: int = FRAME_GLOBAL,
              x: int = 0, y: int = 0, geo_to_ned: GeoToNed | None = None,
              home_alt_amsl_m: float | None = None) -> Command | CommandResult:
    """The Command for a COMMAND_LONG (params 1-7) or COMMAND_INT (params 1-4, x, y, z = params[6]).

    Returns a CommandResult instead when the command is refused before it reaches the controller.
    """
    p = list(params) + [math.nan] * (7 - len(params))
    if command == COMPONENT_ARM_DISARM:
        if p[0] == 1.0:
            return Arm()
        if p[0] == 0.0:
            return Disarm(force=p[1] == FORCE_DISARM_MAGIC)
        return CommandResult.DENIED
    if command == NAV_TAKEOFF:
        alt = p[6]
        if math.isnan(alt):
            return Takeoff(None)  # PX4: MIS_TAKEOFF_ALT
        if not _finite(alt):
            return CommandResult.DENIED
        if is_int and frame in (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT):
            return Takeoff(alt)
        if home_alt_amsl_m is None:
            return CommandResult.TEMPORARILY_REJECTED
        return Takeoff(alt - home_alt_amsl_m)  # PX4 reads param 7 as AMSL
    if command == NAV_LAND:
        return Land()
    if command == NAV_RETURN_TO_LAUNCH:
        return ReturnToLaunch()
    if command == DO_SET_MODE:
        base, main, sub = p[0], p[1], p[2]
        if not (_finite(base) and _finite(main)):
            return CommandResult.DENIED
        if not int(base) & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return CommandResult.UNSUPPORTED
        sub_i = int(sub) if _finite(sub) else 0
        mode = Mode.from_px4(int(main), sub_i)
        if mode is None or main != int(main):
            return CommandResult.UNSUPPORTED
        return SetMode(mode)
    if command == DO_REPOSITION:
        return _reposition(p, is_int, frame, x, y, geo_to_ned, home_alt_amsl_m)
    return CommandResult.UNSUPPORTED


def _reposition(p: list[float], is_int: bool, frame: int, x: int, y: int, geo_to_ned: GeoToNed | None,
                home_alt_amsl_m: float | None) -> Command | CommandResult:
    """DO_REPOSITION: only as COMMAND_INT in a global frame (PX4; MAVSDK sends it so)."""
    if not is_int:
        return CommandResult.UNSUPPORTED
    if frame not in (FRAME_GLOBAL, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT):
        return CommandResult.UNSUPPORTED
    if geo_to_ned is None or home_alt_amsl_m is None:
        return CommandResult.TEMPORARILY_REJECTED
    z = p[6]
    yaw = p[3]
    if not _finite(z) or not (-90e7 <= x <= 90e7) or not (-180e7 <= y <= 180e7) or (x == 0 and y == 0):
        return CommandResult.DENIED
    if not math.isnan(yaw) and not _finite(yaw):
        return CommandResult.DENIED
    alt = z + home_alt_amsl_m if frame in (FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT) else z
    ned = geo_to_ned(x * 1e-7, y * 1e-7, alt)
    return Reposition(ned, None if math.isnan(yaw) else yaw)
