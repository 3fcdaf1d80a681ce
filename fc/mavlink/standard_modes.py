"""The MAVLink standard-modes protocol as PX4 answers it: AVAILABLE_MODES on request, CURRENT_MODE. Pure.

Modes and their standard numbers come from fc.contracts.modes.MODE_TABLE, numbered 1..N in its order (PX4's
nav_state order). PX4 (mavlink/streams/AVAILABLE_MODES.hpp): REQUEST_MESSAGE(AVAILABLE_MODES) param2 = 0 sends every
mode, 1..N that one, anything else is DENIED; a standard mode has no mode_name. Our set of modes never changes, so
AVAILABLE_MODES_MONITOR (sent by PX4 only after a change) is never sent.
"""

from __future__ import annotations

import math
from typing import Any

from fc.contracts.mav import mav
from fc.contracts.modes import MODE_TABLE, Mode
from fc.flight.controller import FlightController

MODES: tuple[Mode, ...] = tuple(MODE_TABLE)  # mode_index 1..N
ALL_MODES_INDEX = 0


def available_mode(mode: Mode) -> Any:
    """AVAILABLE_MODES for one of our modes (index from MODES)."""
    info = mode.info
    props = mav.MAV_MODE_PROPERTY_ADVANCED if info.advanced else 0
    name = info.ui_name.encode() if info.standard_mode == mav.MAV_STANDARD_MODE_NON_STANDARD else b""
    return mav.MAVLink_available_modes_message(len(MODES), MODES.index(mode) + 1, info.standard_mode, mode.custom_mode,
                                               props, name)


def available_modes(index: float) -> list[Any] | None:
    """The answer to REQUEST_MESSAGE(AVAILABLE_MODES, param2 = `index`): 0 (or NaN, a parameter not given) every
    mode, 1..N one; None for any other index (DENIED, nothing sent). A fraction rounds, as PX4's roundf."""
    if math.isnan(index):
        index = ALL_MODES_INDEX
    if not math.isfinite(index):
        return None
    i = round(index)
    if i == ALL_MODES_INDEX:
        return [available_mode(m) for m in MODES]
    if 1 <= i <= len(MODES):
        return [available_mode(MODES[i - 1])]
    return None


def intended_custom_mode(fc: FlightController) -> int:
    """CURRENT_MODE.intended_custom_mode: the mode flown, unless a failsafe chose it (then 0, unknown: we do not
    keep the mode the pilot had asked for)."""
    return fc.mode.custom_mode if fc.failsafe is None else 0


def current_mode(fc: FlightController) -> Any:
    """CURRENT_MODE as PX4's stream: standard mode, custom_mode, intended custom_mode."""
    return mav.MAVLink_current_mode_message(fc.mode.info.standard_mode, fc.mode.custom_mode,
                                            intended_custom_mode(fc))


class ModeWatch:
    """Tells when the mode or its intention changed since the last look (CURRENT_MODE then goes out at once)."""

    def __init__(self) -> None:
        self._mode: Mode | None = None
        self._clear = True  # no failsafe

    def changed(self, fc: FlightController) -> bool:
        """Every control step: two identity tests when nothing changed (no allocation)."""
        mode, clear = fc.mode, fc.failsafe is None
        if mode is self._mode and clear is self._clear:
            return False
        first = self._mode is None
        self._mode, self._clear = mode, clear
        return not first
