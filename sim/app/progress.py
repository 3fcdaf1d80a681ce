"""The progress display of campaigns and reports: a tqdm bar on a terminal, a periodic log line otherwise. I/O shell.

Both go to stderr, so `--json` keeps stdout to its one JSON object. A flight record (sim.app.campaign.fly) also
updates the live success rate and the worst clearance so far.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from typing import IO, Any

LOG_EVERY_S = 10.0  # the plain line's period when stderr is not a terminal


class Progress:
    """Counts finished units (flights, report runs) against a total."""

    def __init__(self, total: int, what: str, logger: logging.Logger, *, initial: int = 0, enabled: bool = True,
                 stream: IO[str] | None = None, every_s: float = LOG_EVERY_S) -> None:
        """`every_s`: the plain line's period (0: a line per unit), when the stream is not a terminal."""
        self.total, self.what, self._log, self.every_s = total, what, logger, every_s
        self.done = self.ok = self.flown = 0
        self.initial = initial
        self.worst: float | None = None
        stream = stream or sys.stderr
        self._bar: Any = None
        if enabled and stream.isatty():
            from tqdm import tqdm  # here: the plain line needs nothing

            self._bar = tqdm(total=total, initial=initial, desc=what, unit="", file=stream, dynamic_ncols=True,
                             smoothing=0.1)
        self._plain = enabled and self._bar is None
        self._t0 = self._last = time.monotonic()

    def update(self, rec: dict[str, Any] | None = None) -> None:
        """One more unit done; a flight record also updates the success rate and the worst clearance."""
        self.done += 1
        if rec is not None and rec.get("kind") == "flight":
            self.flown += 1
            self.ok += bool(rec.get("success"))
            c = rec.get("min_clearance_m")
            if isinstance(c, float) and math.isfinite(c) and (self.worst is None or c < self.worst):
                self.worst = c
        if self._bar is not None:
            if self.flown:
                self._bar.set_postfix_str(self.stats(), refresh=False)
            self._bar.update(1)
        elif self._plain and (time.monotonic() - self._last >= self.every_s or self.done + self.initial == self.total):
            self._last = time.monotonic()
            self._log.info("%s", self.line())

    def stats(self) -> str:
        worst = "-" if self.worst is None else f"{self.worst:.2f} m"
        return f"success {100 * self.ok / self.flown:.1f} %, worst clearance {worst}" if self.flown else ""

    def line(self) -> str:
        """The plain progress line: count, rate, ETA, and the flight stats."""
        dt = max(time.monotonic() - self._t0, 1e-9)
        rate = self.done / dt
        left = self.total - self.initial - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "-"
        stats = self.stats()
        return (f"{self.what}: {self.done + self.initial}/{self.total}, {rate:.2f}/s, ETA {eta}"
                + (f", {stats}" if stats else ""))

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
