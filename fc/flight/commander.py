"""Commander: what each typed command means in the current state, by an explicit table keyed by command type. Pure.

Every command is answered at once with a CommandResult; a refused one changes nothing. An accepted mode
command (SetMode, Land, ReturnToLaunch, Reposition, LandStart) is the pilot taking over: it clears the failsafe flag,
except while the estimate cannot be flown on (`fly_blind`), when only Land is accepted.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from fc.contracts.modes import CommandResult, Mode
from fc.contracts.types import Vec3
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
from fc.flight.context import Goal
from fc.flight.events import SEV_CRITICAL, SEV_INFO, SEV_WARNING
from fc.flight.geofence import FenceVerdict
from fc.flight.mission import land_start_seq

if TYPE_CHECKING:
    from fc.flight.controller import FlightController

# accepted, these end a failsafe (the pilot took over)
TAKEOVER = (SetMode, Land, ReturnToLaunch, Reposition, LandStart)
TAKEOFF_ALT_MAX_M = 500.0  # a takeoff above this is refused [m] (below the minimum it is raised to it)
# A takeoff below MIS_TAKEOFF_ALT above home climbs to MIS_TAKEOFF_ALT, with a warning unless it asked for less than
# this much lower (PX4 navigator/takeoff.cpp: max(the request, home + MIS_TAKEOFF_ALT), "don't complain" within 0.1 m)
MIN_TAKEOFF_QUIET_M = 0.1


class Commander:
    """The command handlers of one FlightController."""

    def __init__(self, fc: FlightController) -> None:
        self.fc = fc
        self.handlers: dict[type[Command], Callable[[Any], CommandResult]] = {
            Arm: self._arm,
            Disarm: self._disarm,
            Takeoff: self._takeoff,
            Land: self._land,
            ReturnToLaunch: self._return_to_launch,
            SetMode: self._set_mode,
            Reposition: self._reposition,
            SetMissionCurrent: self._set_mission_current,
            LandStart: self._land_start,
        }

    def command(self, cmd: Command) -> CommandResult:
        """Apply one command now; refused commands change nothing."""
        handler = self.handlers.get(type(cmd))
        if handler is None:
            return CommandResult.UNSUPPORTED
        if self.fc.fly_blind and isinstance(cmd, TAKEOVER) and not isinstance(cmd, Land):
            # PX4 refuses a mode whose requirement (a valid position) fails; Land is the descent already flown
            self.fc.event(SEV_CRITICAL, "Mode change denied: no valid position estimate")
            return CommandResult.TEMPORARILY_REJECTED
        result = handler(cmd)
        if result is CommandResult.ACCEPTED and isinstance(cmd, TAKEOVER) and not self.fc.fly_blind:
            self.fc.failsafe = None  # (no command ends a descent without a valid estimate: only the estimate can)
        return result

    def _arm(self, _cmd: Arm) -> CommandResult:
        fc = self.fc
        if fc.armed:
            return CommandResult.ACCEPTED
        if not fc.landed:
            return CommandResult.DENIED
        why = fc.health.prearm()
        if why is not None:  # PX4: the estimator check fails the arming transition, TEMPORARILY_REJECTED
            fc.event(SEV_CRITICAL, fc.health.prearm_text(why))
            return CommandResult.TEMPORARILY_REJECTED
        if not fc.prearm_ok():
            fc.event(SEV_CRITICAL, "Arming denied: pre-arm checks failed")
            return CommandResult.DENIED
        st = fc.last_state
        assert st is not None
        fc.arm(st)
        if fc.mode is Mode.TAKEOFF:
            fc.takeoff.start(fc.takeoff_alt_m)
        fc.event(SEV_INFO, "Armed")
        return CommandResult.ACCEPTED

    def _disarm(self, cmd: Disarm) -> CommandResult:
        fc = self.fc
        if not fc.armed:
            return CommandResult.ACCEPTED
        if not fc.landed and not cmd.force:
            fc.event(SEV_CRITICAL, "Disarming denied: not landed")
            return CommandResult.DENIED
        fc.disarm("Disarmed" if fc.landed else "Disarmed in the air (forced)")
        return CommandResult.ACCEPTED

    def _takeoff(self, cmd: Takeoff) -> CommandResult:
        fc = self.fc
        asked = fc.takeoff_alt_m if cmd.alt_m is None else cmd.alt_m
        if not (math.isfinite(asked) and asked <= TAKEOFF_ALT_MAX_M):
            return CommandResult.DENIED
        if fc.armed and not fc.landed:
            fc.event(SEV_WARNING, "Takeoff denied: already in air")
            return CommandResult.DENIED
        if fc.armed and not fc.health.local_position_valid:  # armed on the ground, the estimate went bad since
            fc.event(SEV_CRITICAL, "Takeoff denied: local position estimate invalid")
            return CommandResult.DENIED
        lowest = fc.cfg.nav.takeoff_alt_m  # MIS_TAKEOFF_ALT (PX4: below it, e.g. an AMSL altitude below home)
        alt = max(asked, lowest)
        verdict = self._fence(self._takeoff_point(alt))
        if verdict is not FenceVerdict.INSIDE:
            fc.event(SEV_CRITICAL, f"Takeoff denied: {verdict.words}")
            return CommandResult.DENIED
        if asked < lowest - MIN_TAKEOFF_QUIET_M:
            fc.event(SEV_CRITICAL, f"Using minimum takeoff altitude: {lowest:.2f} m")  # PX4's words and severity
        fc.switch_mode(Mode.TAKEOFF)
        if fc.armed:
            fc.takeoff.start(alt)
        else:
            fc.takeoff_alt_m = alt
        return CommandResult.ACCEPTED

    def _land(self, _cmd: Land) -> CommandResult:
        self.fc.switch_mode(Mode.LAND)
        return CommandResult.ACCEPTED

    def _return_to_launch(self, _cmd: ReturnToLaunch) -> CommandResult:
        if self.fc.home_ned_m is None:
            return CommandResult.DENIED
        self.fc.switch_mode(Mode.RTL)
        return CommandResult.ACCEPTED

    def _set_mode(self, cmd: SetMode) -> CommandResult:
        fc = self.fc
        mode = cmd.mode
        if mode is Mode.MISSION and not self._mission_flyable():
            return CommandResult.DENIED
        if mode is Mode.OFFBOARD and not fc.offboard.fresh(fc.last_state):
            fc.event(SEV_WARNING, "Offboard denied: no setpoint stream")
            return CommandResult.DENIED
        if mode is Mode.RTL and fc.home_ned_m is None:
            return CommandResult.DENIED
        if mode is Mode.TAKEOFF:
            return self._takeoff(Takeoff(None))
        fc.switch_mode(mode)
        return CommandResult.ACCEPTED

    def _mission_flyable(self) -> bool:
        """Mission mode may begin: a mission, a home, every item inside the geofence (else an event says why)."""
        fc = self.fc
        if fc.mission.count() == 0 or fc.home_ned_m is None:
            fc.event(SEV_WARNING, "Mission denied: no mission" if fc.home_ned_m else "Mission denied: no home")
            return False
        # uploaded before a home, or the fence changed since (PX4's feasibility check)
        bad = next((it.seq for it in fc.mission.items() if fc.mission.item_check(it) is not None), None)
        if bad is not None:
            fc.event(SEV_CRITICAL, f"Mission denied: item {bad} outside the geofence")
            return False
        return True

    def _set_mission_current(self, cmd: SetMissionCurrent) -> CommandResult:
        """PX4 (navigator_main.cpp): an index outside the mission, or no mission, is FAILED; None keeps it."""
        store = self.fc.mission
        if store.count() == 0:
            return CommandResult.FAILED
        if cmd.seq is None:
            return CommandResult.ACCEPTED
        return CommandResult.ACCEPTED if store.set_current(cmd.seq) else CommandResult.FAILED

    def _land_start(self, _cmd: LandStart) -> CommandResult:
        """Mission mode from the first DO_LAND_START marker. PX4 answers a mission without one CANCELLED, which
        pymavlink's dialect here lacks: DENIED."""
        fc = self.fc
        seq = land_start_seq(fc.mission.items())
        if seq is None:
            fc.event(SEV_WARNING, "Landing denied: the mission has no landing (DO_LAND_START)")
            return CommandResult.DENIED
        if not self._mission_flyable():
            return CommandResult.DENIED
        fc.mission.set_current(seq)
        fc.switch_mode(Mode.MISSION)
        fc.event(SEV_INFO, "Landing: flying the mission's landing")
        return CommandResult.ACCEPTED

    def _reposition(self, cmd: Reposition) -> CommandResult:
        fc = self.fc
        yaw_ok = cmd.yaw_rad is None or math.isfinite(cmd.yaw_rad)
        if not (all(math.isfinite(x) for x in cmd.p_ned_m) and yaw_ok):
            return CommandResult.DENIED
        if not fc.armed or fc.landed:
            return CommandResult.TEMPORARILY_REJECTED
        verdict = self._fence(cmd.p_ned_m)
        if verdict is not FenceVerdict.INSIDE:
            fc.event(SEV_CRITICAL, f"Reposition denied: {verdict.words}")
            return CommandResult.DENIED
        fc.switch_mode(Mode.HOLD, Goal(cmd.p_ned_m))
        if cmd.yaw_rad is not None:
            fc.yaw_sp_rad = cmd.yaw_rad
        return CommandResult.ACCEPTED

    def _takeoff_point(self, alt_m: float) -> Vec3:
        """Where a takeoff to `alt_m` above home ends: over the vehicle (home, the origin before either)."""
        fc = self.fc
        home = fc.home_ned_m
        st = fc.last_state
        here = st.p_ned_m if st is not None else home if home is not None else (0.0, 0.0, 0.0)
        return (here[0], here[1], (home[2] if home is not None else here[2]) - alt_m)

    def _fence(self, p_ned_m: Vec3) -> FenceVerdict:
        """A target against the geofence and the physical limits, about home."""
        return self.fc.geofence.check(p_ned_m, self.fc.home_ned_m)
