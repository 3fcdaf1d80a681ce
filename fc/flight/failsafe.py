"""The failsafe supervisor as data: why (FailsafeReason), what to do (FailsafeAction), and the table between. Pure.

`decide(reason, conditions)` walks the reason's transitions and the first whose conditions hold wins
(crazyflie's supervisor). The config names the requested action as a string; `FailsafeAction(text)` parses it.
"""

from __future__ import annotations

import enum
from typing import NamedTuple

from fc.config.tree import FailsafeConfig, FenceConfig


class FailsafeReason(enum.StrEnum):
    """Why a failsafe acted; the value is the text of its STATUSTEXT (and compares equal to it)."""

    GCS_LINK_LOST = "GCS link lost"
    OFFBOARD_LOST = "Offboard setpoints lost"
    TARGET_LOST = "Target lost"  # Follow-target's fallback: Hold and watch (not flagged in the heartbeat)
    STATE_LOST = "State lost"  # no good vehicle state in the air (stale or rejected): descend blind on the IMU
    GEOFENCE_BREACH = "Geofence breached"  # GF_ACTION, once per breach (inside again re-arms it)
    POSITION_LOST = "Position estimate lost"  # the estimate fails COM_POS_FS_EPH in the air: PX4's Descend, blind
    IMU_FAILURE = "IMU failure"  # the estimator judges the gyro or accelerometer unhealthy in the air: Land


class FailsafeAction(enum.Enum):
    """What a failsafe does; valued as the config spells it (NAV_DLL_ACT, COM_OBL_RC_ACT)."""

    NONE = "off"
    HOLD = "hold"
    LAND = "land"
    RTL = "rtl"
    DESCEND = "descend"  # PX4's Descend, flown blind (fc.flight.blind_descent); no config asks for it


class Condition(enum.IntFlag):
    """What holds when a failsafe is decided (a set of bits, as crazyflie's supervisor triggers)."""

    NONE = 0
    IN_AIR = enum.auto()  # armed and not landed
    HOME_KNOWN = enum.auto()
    DELAY_ELAPSED = enum.auto()  # held for the action delay (COM_FAIL_ACT_T) since the loss
    WANTS_OFF = enum.auto()  # the requested (configured) action ...
    WANTS_HOLD = enum.auto()
    WANTS_LAND = enum.auto()
    WANTS_RTL = enum.auto()


class Transition(NamedTuple):
    """Take `action` when every condition of `when` holds and none of `unless`."""

    action: FailsafeAction
    when: Condition = Condition.NONE
    unless: Condition = Condition.NONE


_REQUESTED = (  # the requested action; RTL without a home lands
    Transition(FailsafeAction.RTL, when=Condition.WANTS_RTL | Condition.HOME_KNOWN),
    Transition(FailsafeAction.LAND, when=Condition.WANTS_RTL),
    Transition(FailsafeAction.LAND, when=Condition.WANTS_LAND),
    Transition(FailsafeAction.HOLD),
)

TRANSITIONS: dict[FailsafeReason, tuple[Transition, ...]] = {
    FailsafeReason.GCS_LINK_LOST: (  # decided at the loss, then again once the delay has elapsed
        Transition(FailsafeAction.NONE, when=Condition.WANTS_OFF, unless=Condition.DELAY_ELAPSED),
        Transition(FailsafeAction.NONE, unless=Condition.IN_AIR | Condition.DELAY_ELAPSED),
        Transition(FailsafeAction.HOLD, unless=Condition.DELAY_ELAPSED),  # hold first
        Transition(FailsafeAction.NONE, when=Condition.WANTS_HOLD),  # holding already
        *_REQUESTED,
    ),
    FailsafeReason.OFFBOARD_LOST: _REQUESTED,
    FailsafeReason.TARGET_LOST: (Transition(FailsafeAction.HOLD),),
    # A lost state: in the air descend (never a motor cut), on the ground nothing (the rotors stay off)
    FailsafeReason.STATE_LOST: (
        Transition(FailsafeAction.DESCEND, when=Condition.IN_AIR),
        Transition(FailsafeAction.NONE),
    ),
    # The estimator's verdicts (fc.flight.estimator_health): in the air act, on the ground the pre-arm check refuses
    FailsafeReason.POSITION_LOST: (
        Transition(FailsafeAction.DESCEND, when=Condition.IN_AIR),
        Transition(FailsafeAction.NONE),
    ),
    FailsafeReason.IMU_FAILURE: (
        Transition(FailsafeAction.LAND, when=Condition.IN_AIR),
        Transition(FailsafeAction.NONE),
    ),
    FailsafeReason.GEOFENCE_BREACH: (  # GF_ACTION none / warn: no mode change; nor on the ground
        Transition(FailsafeAction.NONE, when=Condition.WANTS_OFF),
        Transition(FailsafeAction.NONE, unless=Condition.IN_AIR),
        *_REQUESTED,
    ),
}

# GF_ACTION (FenceConfig.action) -> the action asked for; Warning is no action (the link tells the breach)
_FENCE_ACTIONS = {"none": FailsafeAction.NONE, "warn": FailsafeAction.NONE, "hold": FailsafeAction.HOLD,
                  "rtl": FailsafeAction.RTL, "land": FailsafeAction.LAND}


def fence_action(cfg: FenceConfig) -> FailsafeAction:
    """The action GF_ACTION asks for on a geofence breach."""
    return _FENCE_ACTIONS[cfg.action]


_WANTS = {FailsafeAction.NONE: Condition.WANTS_OFF, FailsafeAction.HOLD: Condition.WANTS_HOLD,
          FailsafeAction.LAND: Condition.WANTS_LAND, FailsafeAction.RTL: Condition.WANTS_RTL,
          FailsafeAction.DESCEND: Condition.NONE}


def requested_action(reason: FailsafeReason, cfg: FailsafeConfig) -> FailsafeAction:
    """The action the config asks for on `reason` (Follow-target's target loss always holds)."""
    if reason is FailsafeReason.GCS_LINK_LOST:
        return FailsafeAction(cfg.gcs_loss_action)
    if reason is FailsafeReason.OFFBOARD_LOST:
        return FailsafeAction(cfg.offboard_loss_action)
    if reason is FailsafeReason.STATE_LOST or reason is FailsafeReason.POSITION_LOST:
        return FailsafeAction.DESCEND
    if reason is FailsafeReason.IMU_FAILURE:
        return FailsafeAction.LAND
    return FailsafeAction.HOLD


def conditions(requested: FailsafeAction, in_air: bool, home_known: bool, delay_elapsed: bool) -> Condition:
    """The condition bits of a decision."""
    c = _WANTS[requested]
    if in_air:
        c |= Condition.IN_AIR
    if home_known:
        c |= Condition.HOME_KNOWN
    if delay_elapsed:
        c |= Condition.DELAY_ELAPSED
    return c


def find_transition(reason: FailsafeReason, now: Condition) -> Transition:
    """The first of the reason's transitions whose conditions hold (every reason's list ends unconditioned)."""
    for t in TRANSITIONS[reason]:
        if now & t.when == t.when and not now & t.unless:
            return t
    raise LookupError(f"no failsafe transition for {reason.name} under {now!r}")


def decide(reason: FailsafeReason, now: Condition) -> FailsafeAction:
    return find_transition(reason, now).action
