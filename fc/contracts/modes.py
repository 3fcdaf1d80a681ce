"""PX4's flight modes (custom_mode, the standard-modes table), MAV_LANDED_STATE and MAV_RESULT: the mode and result
words on the wire. Pure."""

from __future__ import annotations

import enum
from dataclasses import dataclass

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
        return MODE_TABLE[self].px4_name

    @property
    def info(self) -> ModeInfo:
        return MODE_TABLE[self]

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

    @classmethod
    def from_standard(cls, standard_mode: int) -> Mode | None:
        """The mode MAV_CMD_DO_SET_STANDARD_MODE selects (PX4's getNavStateFromStandardMode for a multicopter);
        None for NON_STANDARD and the standard modes we do not fly (ALTITUDE_HOLD, ORBIT, CRUISE)."""
        if standard_mode == mav.MAV_STANDARD_MODE_NON_STANDARD:
            return None
        return next((m for m, i in MODE_TABLE.items() if i.standard_mode == standard_mode), None)


@dataclass(frozen=True)
class ModeInfo:
    """What a mode says of itself on the wire: PX4's name (events, HEARTBEAT decoders), its name in PX4's
    lib/modes/ui.hpp (AVAILABLE_MODES.mode_name of a non-standard mode), its MAV_STANDARD_MODE, and whether PX4 marks
    it MAV_MODE_PROPERTY_ADVANCED (ui.hpp isAdvanced: all but Altitude and Position)."""

    px4_name: str
    ui_name: str
    standard_mode: int
    advanced: bool


_NON_STANDARD = mav.MAV_STANDARD_MODE_NON_STANDARD
# The one mode table, in PX4's nav_state order (AVAILABLE_MODES numbers the modes 1..N in this order). Standard modes as
# PX4 (lib/modes/standard_modes.hpp) maps them for a multicopter, in pymavlink's numbering (RTL is SAFE_RECOVERY).
MODE_TABLE: dict[Mode, ModeInfo] = {
    Mode.POSCTL: ModeInfo("POSCTL", "Position", mav.MAV_STANDARD_MODE_POSITION_HOLD, False),
    Mode.MISSION: ModeInfo("AUTO.MISSION", "Mission", mav.MAV_STANDARD_MODE_MISSION, True),
    Mode.HOLD: ModeInfo("AUTO.LOITER", "Hold", _NON_STANDARD, True),
    Mode.RTL: ModeInfo("AUTO.RTL", "Return", mav.MAV_STANDARD_MODE_SAFE_RECOVERY, True),
    Mode.OFFBOARD: ModeInfo("OFFBOARD", "Offboard", _NON_STANDARD, True),
    Mode.TAKEOFF: ModeInfo("AUTO.TAKEOFF", "Takeoff", mav.MAV_STANDARD_MODE_TAKEOFF, True),
    Mode.LAND: ModeInfo("AUTO.LAND", "Land", mav.MAV_STANDARD_MODE_LAND, True),
    Mode.FOLLOW_TARGET: ModeInfo("AUTO.FOLLOW_TARGET", "Follow Target", _NON_STANDARD, True),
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
