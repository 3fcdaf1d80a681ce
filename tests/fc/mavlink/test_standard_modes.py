"""The standard-modes protocol as PX4 answers it (AVAILABLE_MODES, CURRENT_MODE, DO_SET_STANDARD_MODE), over real UDP
sockets with the controller in process."""

import math

import pytest
from bench import Bench

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.modes import MODE_TABLE, Mode
from fc.flight.controller import FlightController
from fc.flight.failsafe import FailsafeReason
from fc.mavlink.standard_modes import ModeWatch, current_mode

NAN = math.nan
REQUEST_MESSAGE, SET_STANDARD_MODE = mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_DO_SET_STANDARD_MODE
AVAILABLE_MODES, CURRENT_MODE = mav.MAVLINK_MSG_ID_AVAILABLE_MODES, mav.MAVLINK_MSG_ID_CURRENT_MODE
N_MODES = len(MODE_TABLE)


@pytest.fixture
def bench():
    b = Bench()
    yield b
    b.close()


def request_modes(bench, index, steps=20):
    """REQUEST_MESSAGE(AVAILABLE_MODES, index): the ACK and every AVAILABLE_MODES that follows within `steps`."""
    bench.gcs.drain()
    bench.gcs.mav.command_long_send(1, 1, REQUEST_MESSAGE, 0, AVAILABLE_MODES, index, 0, 0, 0, 0, 0)
    ack, modes = None, []
    for _ in range(steps):
        bench.pump(1)
        while (m := bench.gcs.recv(0.01)) is not None:
            if m.get_type() == "COMMAND_ACK" and m.command == REQUEST_MESSAGE:
                ack = m
            elif m.get_type() == "AVAILABLE_MODES":
                modes.append(m)
    assert ack is not None, "no COMMAND_ACK"
    return ack, modes


def test_all_modes_come_in_one_request_numbered_1_to_n_in_pxs_order(bench):
    # GIVEN the vehicle  WHEN a ground station asks for every mode (param2 = 0)
    ack, modes = request_modes(bench, 0)
    # THEN ACCEPTED and one AVAILABLE_MODES per mode, 1..N, each PX4's custom_mode and standard mode
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert [m.mode_index for m in modes] == list(range(1, N_MODES + 1))
    assert {m.number_modes for m in modes} == {N_MODES}
    by_mode = {Mode.from_custom_mode(m.custom_mode): m for m in modes}
    assert set(by_mode) == set(Mode)
    assert by_mode[Mode.POSCTL].standard_mode == mav.MAV_STANDARD_MODE_POSITION_HOLD
    assert by_mode[Mode.MISSION].standard_mode == mav.MAV_STANDARD_MODE_MISSION
    assert by_mode[Mode.RTL].standard_mode == mav.MAV_STANDARD_MODE_SAFE_RECOVERY
    assert by_mode[Mode.TAKEOFF].standard_mode == mav.MAV_STANDARD_MODE_TAKEOFF
    assert by_mode[Mode.LAND].standard_mode == mav.MAV_STANDARD_MODE_LAND
    for mode in (Mode.HOLD, Mode.OFFBOARD, Mode.FOLLOW_TARGET):  # non-standard: named as PX4's ui.hpp names them
        assert by_mode[mode].standard_mode == mav.MAV_STANDARD_MODE_NON_STANDARD
    assert by_mode[Mode.HOLD].mode_name == "Hold" and by_mode[Mode.FOLLOW_TARGET].mode_name == "Follow Target"
    assert by_mode[Mode.MISSION].mode_name == ""  # a standard mode has no name
    # PX4's isAdvanced: all but Position; every mode can be selected
    assert by_mode[Mode.POSCTL].properties == 0
    assert all(m.properties == mav.MAV_MODE_PROPERTY_ADVANCED for k, m in by_mode.items() if k is not Mode.POSCTL)


def test_qgcs_walk_one_mode_at_a_time_ends_at_number_modes(bench):
    # QGC's StandardModes::requestMode: index 1, then mode_index + 1 until mode_index >= number_modes
    index, seen = 1, []
    while True:
        ack, modes = request_modes(bench, index)
        assert ack.result == mav.MAV_RESULT_ACCEPTED and len(modes) == 1 and modes[0].mode_index == index
        seen.append(modes[0].custom_mode)
        if modes[0].mode_index >= modes[0].number_modes:
            break
        index += 1
    assert index == N_MODES and len(set(seen)) == N_MODES


@pytest.mark.parametrize("index", [N_MODES + 1, -1, 255, math.inf])
def test_a_mode_index_out_of_range_is_denied_and_sends_nothing(bench, index):
    ack, modes = request_modes(bench, index)
    assert ack.result == mav.MAV_RESULT_DENIED and modes == []


def test_current_mode_on_request_and_at_once_on_a_change(bench):
    # GIVEN Hold on the ground: CURRENT_MODE on request says so
    assert bench.command(REQUEST_MESSAGE, CURRENT_MODE).result == mav.MAV_RESULT_ACCEPTED
    cm = bench.request(lambda: None, "CURRENT_MODE", drain=False)
    assert (cm.custom_mode, cm.intended_custom_mode) == (bench.fc.mode.custom_mode,) * 2
    # WHEN the standard mode POSITION_HOLD is set
    ack = bench.command(SET_STANDARD_MODE, mav.MAV_STANDARD_MODE_POSITION_HOLD)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and bench.fc.mode is Mode.POSCTL
    # THEN CURRENT_MODE comes at once (its 0.5 Hz stream is not due for seconds of sim time)
    t0 = bench.sim.state().t_s
    cm = bench.request(lambda: None, "CURRENT_MODE", steps=10, drain=False)
    assert bench.sim.state().t_s - t0 < 0.1
    assert cm.standard_mode == mav.MAV_STANDARD_MODE_POSITION_HOLD
    assert cm.custom_mode == cm.intended_custom_mode == Mode.POSCTL.custom_mode


@pytest.mark.parametrize(("param1", "result"), [
    (mav.MAV_STANDARD_MODE_NON_STANDARD, mav.MAV_RESULT_FAILED),  # PX4: no nav state for it
    (mav.MAV_STANDARD_MODE_ORBIT, mav.MAV_RESULT_FAILED),  # a standard mode we do not fly
    (mav.MAV_STANDARD_MODE_ALTITUDE_HOLD, mav.MAV_RESULT_FAILED),
    (200, mav.MAV_RESULT_FAILED),  # no such standard mode
    (NAN, mav.MAV_RESULT_DENIED),
    (1.5, mav.MAV_RESULT_DENIED),
    (-1, mav.MAV_RESULT_DENIED),
    (mav.MAV_STANDARD_MODE_SAFE_RECOVERY, mav.MAV_RESULT_DENIED),  # Return needs a home: not armed yet
    (mav.MAV_STANDARD_MODE_MISSION, mav.MAV_RESULT_DENIED),  # no mission
])
def test_a_standard_mode_that_cannot_be_set_is_refused_and_changes_nothing(bench, param1, result):
    before = bench.snapshot()
    assert bench.command(SET_STANDARD_MODE, param1).result == result
    assert bench.snapshot() == before


def test_a_failsafe_makes_the_intended_mode_unknown_and_counts_as_a_change():
    # GIVEN Hold, watched  WHEN a failsafe takes over in the same mode  THEN CURRENT_MODE is due, intention 0
    fc = FlightController(load_config())
    watch = ModeWatch()
    assert not watch.changed(fc)  # the first look is not a change
    fc.failsafe = FailsafeReason.GCS_LINK_LOST
    assert watch.changed(fc) and not watch.changed(fc)
    cm = current_mode(fc)
    assert (cm.custom_mode, cm.intended_custom_mode) == (fc.mode.custom_mode, 0)
