"""The world-stream counters for the ground stations: NAMED_VALUE_INT, and a STATUSTEXT on drops. Pure.

Each value goes out when it changes, and all of them every second of the fc's clock (so a late ground
station sees them); `World: N dropped (class n, ...)` when the drop total changes, at most once per second
of wall time (a change inside that second is told when it ends). Names in fc.contracts.world_codec.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from fc.contracts.mav import mav
from fc.contracts.world_codec import TOTAL_NAME, drop_summary, named_values

WORLD_VALUES_PERIOD_S = 1.0  # every world NAMED_VALUE_INT again, on the fc's clock
WORLD_TEXT_PERIOD_S = 1.0  # at most one world STATUSTEXT per this much wall time
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


class WorldReport:
    """Turns the world link's counters into NAMED_VALUE_INT messages and a drop summary text."""

    def __init__(self, counters: Callable[[], Mapping[str, int]]):
        self.counters = counters
        self._sent: dict[str, int] = {}
        self._due_s = 0.0
        self._text_total = 0
        self._text_due_wall_s = 0.0

    def tick(self, t: float, now_wall_s: float, boot_ms: int) -> tuple[list[Any], str | None]:
        """The NAMED_VALUE_INTs due at fc time `t` [s] (for every link), and the drop text due (or None)."""
        counters = self.counters()
        values = named_values(counters)
        if t >= self._due_s or t < self._due_s - 2 * WORLD_VALUES_PERIOD_S:  # due, or the clock changed
            self._due_s = t + WORLD_VALUES_PERIOD_S
            changed = values
        else:
            sent = self._sent
            changed = {k: v for k, v in values.items() if sent.get(k) != v}
        msgs = [mav.MAVLink_named_value_int_message(boot_ms, name.encode(), max(INT32_MIN, min(INT32_MAX, v)))
                for name, v in changed.items()]
        if changed:
            self._sent = values
        text = None
        total = values[TOTAL_NAME]
        if total != self._text_total and now_wall_s >= self._text_due_wall_s:
            self._text_total = total
            self._text_due_wall_s = now_wall_s + WORLD_TEXT_PERIOD_S
            text = drop_summary(counters)
        return msgs, text
