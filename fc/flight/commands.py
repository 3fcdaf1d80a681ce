"""The typed commands the flight logic takes (from MAVLink or the in-process procedure). Pure.

The MAVLink codec translates COMMAND_LONG / COMMAND_INT into these commands; `FlightController.command`
decides what they mean in the current state and answers with a `CommandResult` (MAV_RESULT values).
"""

from __future__ import annotations

from dataclasses import dataclass

from fc.contracts.modes import Mode
from fc.contracts.types import Vec3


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


@dataclass(frozen=True, slots=True)
class SetMissionCurrent:
    """Make mission item `seq` the current one (DO_SET_MISSION_CURRENT); None keeps it. In Mission mode the
    vehicle flies to it next."""

    seq: int | None


@dataclass(frozen=True, slots=True)
class LandStart:
    """Fly the mission's landing: from its DO_LAND_START marker item on, in Mission mode (DO_LAND_START)."""


Command = Arm | Disarm | Takeoff | Land | ReturnToLaunch | SetMode | Reposition | SetMissionCurrent | LandStart
