"""Flight modes (PX4's custom modes), landed states, typed commands and their results. Pure.

The MAVLink codec translates COMMAND_LONG / COMMAND_INT into these commands; `FlightController.command`
decides what they mean in the current state and answers with a `CommandResult` (MAV_RESULT values).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from fc.types import Vec3


class Mode(enum.Enum):
    """PX4 flight modes we fly, valued (main_mode, sub_mode) as in px4_custom_mode.h."""

    POSCTL = (3, 0)
    TAKEOFF = (4, 2)
    HOLD = (4, 3)  # AUTO.LOITER
    MISSION = (4, 4)
    RTL = (4, 5)
    LAND = (4, 6)
    FOLLOW_TARGET = (4, 8)
    OFFBOARD = (6, 0)

    @property
    def custom_mode(self) -> int:
        """PX4 custom_mode: main_mode << 16 | sub_mode << 24."""
        main, sub = self.value
        return (main << 16) | (sub << 24)

    @property
    def px4_name(self) -> str:
        return _PX4_NAMES[self]

    @classmethod
    def from_px4(cls, main: int, sub: int) -> Mode | None:
        """The mode for PX4's (main, sub); POSCTL sub-modes and AUTO with sub 0 map sensibly; None if unknown."""
        if main == 3:
            return cls.POSCTL
        if main == 4 and sub == 0:
            return cls.HOLD
        for m in cls:
            if m.value == (main, sub):
                return m
        return None

    @classmethod
    def from_custom_mode(cls, custom_mode: int) -> Mode | None:
        return cls.from_px4((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)


_PX4_NAMES = {
    Mode.POSCTL: "POSCTL",
    Mode.TAKEOFF: "AUTO.TAKEOFF",
    Mode.HOLD: "AUTO.LOITER",
    Mode.MISSION: "AUTO.MISSION",
    Mode.RTL: "AUTO.RTL",
    Mode.LAND: "AUTO.LAND",
    Mode.FOLLOW_TARGET: "AUTO.FOLLOW_TARGET",
    Mode.OFFBOARD: "OFFBOARD",
}


class LandedState(enum.IntEnum):
    """MAV_LANDED_STATE."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class CommandResult(enum.IntEnum):
    """MAV_RESULT."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5


@dataclass(frozen=True, slots=True)
class Arm:
    """Arm the motors (refused unless on the ground with a fresh state)."""


@dataclass(frozen=True, slots=True)
class Disarm:
    """Disarm; in the air only with `force` (MAVLink magic 21196)."""

    force: bool = False


@dataclass(frozen=True, slots=True)
class Takeoff:
    """Climb to `alt_m` above home (None: the MIS_TAKEOFF_ALT setting), then Hold."""

    alt_m: float | None = None


@dataclass(frozen=True, slots=True)
class Land:
    """Descend at the land speed where we are, detect touchdown, disarm."""


@dataclass(frozen=True, slots=True)
class ReturnToLaunch:
    """Climb to the return altitude, fly home, land."""


@dataclass(frozen=True, slots=True)
class SetMode:
    """Switch flight mode (DO_SET_MODE)."""

    mode: Mode


@dataclass(frozen=True, slots=True)
class Reposition:
    """Fly to a point (DO_REPOSITION) and hold there; NED [m] relative to the local origin."""

    p_ned_m: Vec3
    yaw_rad: float | None = None


Command = Arm | Disarm | Takeoff | Land | ReturnToLaunch | SetMode | Reposition
