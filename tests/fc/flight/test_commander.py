"""Commander: an explicit handler for every typed command; unknown ones are UNSUPPORTED; takeovers end failsafes."""

from dataclasses import dataclass
from typing import get_args

from fc.config.tree import load_config
from fc.contracts.modes import CommandResult
from fc.flight.commands import Command, Land, SetMode
from fc.flight.controller import FlightController
from fc.flight.failsafe import FailsafeReason


def test_every_command_has_a_handler():
    fc = FlightController(load_config())
    assert set(fc.commander.handlers) == set(get_args(Command))


def test_a_command_without_a_handler_is_unsupported():
    @dataclass(frozen=True)
    class Unknown:
        pass

    fc = FlightController(load_config())
    assert fc.command(Unknown()) is CommandResult.UNSUPPORTED


def test_an_accepted_mode_command_ends_the_failsafe_and_a_refused_one_does_not():
    from fc.contracts.modes import Mode

    fc = FlightController(load_config())
    fc.failsafe = FailsafeReason.OFFBOARD_LOST
    assert fc.command(SetMode(Mode.RTL)) is CommandResult.DENIED  # no home
    assert fc.failsafe is FailsafeReason.OFFBOARD_LOST
    assert fc.command(Land()) is CommandResult.ACCEPTED
    assert fc.failsafe is None
