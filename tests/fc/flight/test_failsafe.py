"""The failsafe supervisor's table: every reason has transitions, the first that holds wins, the actions per case."""

from typing import get_args

import pytest

from fc.config.tree import FailsafeConfig, GcsLossAction, OffboardLossAction
from fc.flight.failsafe import (
    TRANSITIONS,
    Condition,
    FailsafeAction,
    FailsafeReason,
    Transition,
    conditions,
    decide,
    find_transition,
    requested_action,
)

GCS, OFFBOARD, TARGET = FailsafeReason.GCS_LINK_LOST, FailsafeReason.OFFBOARD_LOST, FailsafeReason.TARGET_LOST


def gcs(requested, in_air=True, home=True, delay=False):
    return decide(GCS, conditions(FailsafeAction(requested), in_air, home, delay))


def test_every_reason_has_transitions_ending_unconditioned():
    assert set(TRANSITIONS) == set(FailsafeReason)
    for reason, rows in TRANSITIONS.items():
        assert rows and rows[-1].when == rows[-1].unless == Condition.NONE, reason


def test_every_configured_action_parses():
    for text in {*get_args(GcsLossAction), *get_args(OffboardLossAction)}:
        assert FailsafeAction(text).value == text


def test_the_first_transition_that_holds_wins(monkeypatch):
    # Given two rows that both hold, the first listed is taken
    rows = (Transition(FailsafeAction.LAND, when=Condition.IN_AIR), Transition(FailsafeAction.RTL))
    monkeypatch.setitem(TRANSITIONS, TARGET, rows)
    assert decide(TARGET, Condition.IN_AIR) is FailsafeAction.LAND
    assert decide(TARGET, Condition.NONE) is FailsafeAction.RTL
    # a row's `unless` blocks it
    monkeypatch.setitem(TRANSITIONS, TARGET, (Transition(FailsafeAction.LAND, unless=Condition.HOME_KNOWN),
                                              Transition(FailsafeAction.HOLD)))
    assert find_transition(TARGET, Condition.HOME_KNOWN).action is FailsafeAction.HOLD


def test_gcs_loss_holds_first_in_the_air():
    for requested in ("hold", "land", "rtl"):
        assert gcs(requested) is FailsafeAction.HOLD


def test_gcs_loss_does_nothing_when_off_or_on_the_ground():
    assert gcs("off") is FailsafeAction.NONE
    assert gcs("rtl", in_air=False) is FailsafeAction.NONE


def test_gcs_loss_after_the_delay_takes_the_requested_action():
    assert gcs("rtl", delay=True) is FailsafeAction.RTL
    assert gcs("rtl", home=False, delay=True) is FailsafeAction.LAND  # RTL without a home lands
    assert gcs("land", delay=True) is FailsafeAction.LAND
    assert gcs("hold", delay=True) is FailsafeAction.NONE  # holding already
    assert gcs("off", delay=True) is FailsafeAction.HOLD  # turned off during the loss: stay in Hold


@pytest.mark.parametrize("requested, home, action", [("hold", True, "hold"), ("land", True, "land"),
                                                     ("rtl", True, "rtl"), ("rtl", False, "land")])
def test_offboard_loss_takes_the_requested_action_at_once(requested, home, action):
    now = conditions(FailsafeAction(requested), True, home, False)
    assert decide(OFFBOARD, now) is FailsafeAction(action)


def test_target_loss_holds():
    assert decide(TARGET, conditions(FailsafeAction.RTL, True, True, True)) is FailsafeAction.HOLD


def test_requested_actions_come_from_the_config():
    cfg = FailsafeConfig(offboard_loss_action="rtl", gcs_loss_action="land")
    assert requested_action(GCS, cfg) is FailsafeAction.LAND
    assert requested_action(OFFBOARD, cfg) is FailsafeAction.RTL
    assert requested_action(TARGET, cfg) is FailsafeAction.HOLD


def test_reasons_compare_equal_to_their_text():
    assert GCS == "GCS link lost" and OFFBOARD == "Offboard setpoints lost"
