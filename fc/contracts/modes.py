"""PX4's flight modes (custom_mode), MAV_LANDED_STATE and MAV_RESULT: the mode and result words on the wire. Pure."""

from __future__ import annotations

import enum

from fc.contracts.mav import mav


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
        if main == cls.POSCTL.value[0]:  # PX4_CUSTOM_MAIN_MODE_POSCTL, any sub-mode
            return cls.POSCTL
        if main == cls.HOLD.value[0] and sub == 0:  # PX4_CUSTOM_MAIN_MODE_AUTO without a sub-mode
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

    UNDEFINED = mav.MAV_LANDED_STATE_UNDEFINED
    ON_GROUND = mav.MAV_LANDED_STATE_ON_GROUND
    IN_AIR = mav.MAV_LANDED_STATE_IN_AIR
    TAKEOFF = mav.MAV_LANDED_STATE_TAKEOFF
    LANDING = mav.MAV_LANDED_STATE_LANDING


class CommandResult(enum.IntEnum):
    """MAV_RESULT."""

    ACCEPTED = mav.MAV_RESULT_ACCEPTED
    TEMPORARILY_REJECTED = mav.MAV_RESULT_TEMPORARILY_REJECTED
    DENIED = mav.MAV_RESULT_DENIED
    UNSUPPORTED = mav.MAV_RESULT_UNSUPPORTED
    FAILED = mav.MAV_RESULT_FAILED
    IN_PROGRESS = mav.MAV_RESULT_IN_PROGRESS
