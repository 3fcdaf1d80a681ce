"""The flight procedure of a mission: arm, take off, Follow-target on the mission clock, land. Pure.

One state machine for both ways a mission is flown: `quadsitl simulate` turns its actions into typed
commands to the in-process FlightController, the gcs into MAVLink commands. Feed it an `Observation` each
control step (or telemetry message); it returns the actions due now.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from fc.contracts.modes import Mode


class Phase(enum.Enum):
    GROUND = "waiting on the ground for the pre-arm checks"
    CLIMB = "taking off"
    MISSION = "following the target on the mission clock"
    LANDING = "landing"
    DONE = "landed and disarmed"
    TIMED_OUT = "the takeoff did not complete in time"


class Action(enum.Enum):
    ARM = "arm"
    TAKEOFF = "take off to the takeoff height"
    START_MISSION = "start the mission clock and switch to Follow-target"
    LAND = "land (the mission clock reached the duration)"
    ABORT = "give up: the takeoff did not complete by its deadline"


@dataclass(frozen=True, slots=True)
class Observation:
    """What the flyer knows about the vehicle now."""

    t_s: float  # fc clock [s] (sim time in SITL)
    armed: bool
    mode: Mode | None  # None: not known (yet)
    landed: bool  # on the ground (or not known)
    prearm_ok: bool
    height_error_m: float | None = None  # altitude minus the takeoff height [m] (either sign); None: not observed


@dataclass(frozen=True, slots=True)
class Plan:
    """The mission's numbers for the procedure."""

    takeoff_alt_m: float  # above the spawn point
    duration_s: float  # mission clock at which to land
    takeoff_tol_m: float = 0.0  # |height_error_m| below this: the takeoff is complete (the fc's NAV_MC_ALT_RAD)
    prearm_timeout_s: float | None = None  # fc time after which to arm anyway (the fc refuses if still not ok)
    takeoff_deadline_s: float | None = None  # fc time by which the takeoff must be complete, else ABORT


class FlightProcedure:
    """GROUND -(pre-arm ok)-> CLIMB -(takeoff complete)-> MISSION -(duration)-> LANDING -(disarmed)-> DONE.

    The takeoff is complete when the fc, having been seen in Takeoff, reports Hold in the air (its own
    criterion), or when the observed height is within `takeoff_tol_m` of the takeoff height.
    """

    def __init__(self, plan: Plan, phase: Phase = Phase.GROUND) -> None:
        """`phase`: where to begin (LANDING: only wait for the landing and disarm of a land already sent)."""
        self.plan = plan
        self.phase = phase
        self.t_start_s: float | None = None  # fc time at which the mission clock started
        self._saw_takeoff_mode = False
        self._rules = {Phase.GROUND: self._ground, Phase.CLIMB: self._climb, Phase.MISSION: self._mission,
                       Phase.LANDING: self._landing, Phase.DONE: _nothing, Phase.TIMED_OUT: _nothing}

    @property
    def started(self) -> bool:
        return self.t_start_s is not None

    def mission_time_s(self, t_s: float) -> float:
        """The mission clock at fc time `t_s` (0 before the start)."""
        return 0.0 if self.t_start_s is None else t_s - self.t_start_s

    def next(self, obs: Observation) -> tuple[Action, ...]:
        """The actions due at this observation (the caller carries them out in order)."""
        return self._rules[self.phase](obs)

    def _ground(self, obs: Observation) -> tuple[Action, ...]:
        timeout = self.plan.prearm_timeout_s
        if obs.prearm_ok or (timeout is not None and obs.t_s >= timeout):
            self.phase = Phase.CLIMB
            return (Action.ARM, Action.TAKEOFF)
        return ()

    def _climb(self, obs: Observation) -> tuple[Action, ...]:
        if obs.mode is Mode.TAKEOFF:
            self._saw_takeoff_mode = True
        err = obs.height_error_m
        if ((self._saw_takeoff_mode and obs.mode is Mode.HOLD and not obs.landed)
                or (err is not None and abs(err) < self.plan.takeoff_tol_m)):
            self.phase = Phase.MISSION
            self.t_start_s = obs.t_s
            return (Action.START_MISSION,)
        deadline = self.plan.takeoff_deadline_s
        if deadline is not None and obs.t_s > deadline:
            self.phase = Phase.TIMED_OUT
            return (Action.ABORT,)
        return ()

    def _mission(self, obs: Observation) -> tuple[Action, ...]:
        if self.mission_time_s(obs.t_s) >= self.plan.duration_s:
            self.phase = Phase.LANDING
            return (Action.LAND,)
        return ()

    def _landing(self, obs: Observation) -> tuple[Action, ...]:
        if not obs.armed and obs.landed:
            self.phase = Phase.DONE
        return ()


def _nothing(_obs: Observation) -> tuple[Action, ...]:
    return ()
