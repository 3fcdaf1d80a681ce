"""MAVLink telemetry log (.tlog) writer: one record per frame, unbuffered, so a killed process leaves a readable log.

A record's time is the UNIX time by default; the fc's logs run on the sim clock instead (`SimClock`).
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable
from pathlib import Path

_STAMP = struct.Struct(">Q")


class SimClock:
    """UNIX seconds that advance with the simulator's time: the wall time when the first sim time was seen plus the
    sim time since (so pymavlink's log tools show sim time, also in lockstep); the wall clock before any sim time.
    `sim_time_s()` gives the latest sim time, or None. A sim clock that goes back (a new sim) continues from the last
    stamp, so the log stays in order."""

    def __init__(self, sim_time_s: Callable[[], float | None]):
        self.sim_time_s = sim_time_s
        self._offset_s: float | None = None
        self._last_s = 0.0

    def __call__(self) -> float:
        t = self.sim_time_s()
        if t is None:
            return time.time() if self._offset_s is None else self._last_s
        if self._offset_s is None:
            self._offset_s = time.time() - t
        now = self._offset_s + t
        if now < self._last_s:
            self._offset_s += self._last_s - now
            now = self._last_s
        self._last_s = now
        return now


class TlogWriter:
    """Per record an 8-byte big-endian UNIX time in us (from `clock`), then the raw frame (pymavlink's mavlogfile)."""

    def __init__(self, path: str | Path, clock: Callable[[], float] = time.time):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.clock = clock
        self._f = open(self.path, "ab", buffering=0)

    def write(self, frame: bytes) -> None:
        self._f.write(_STAMP.pack(int(self.clock() * 1e6)) + frame)

    def write_many(self, frames: list[bytes]) -> None:
        """Frames sent together: one record each, one timestamp, one unbuffered write."""
        stamp = _STAMP.pack(int(self.clock() * 1e6))
        self._f.write(b"".join(stamp + f for f in frames))

    def close(self) -> None:
        self._f.close()
