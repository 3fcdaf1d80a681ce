"""MAVLink telemetry log (.tlog) writer: one record per frame, unbuffered, so a killed process leaves a readable log."""

from __future__ import annotations

import struct
import time
from pathlib import Path

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Per record an 8-byte big-endian UNIX time in us, then the raw frame (pymavlink's mavlogfile format)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "ab", buffering=0)

    def write(self, frame: bytes) -> None:
        self._f.write(_STAMP.pack(int(time.time() * 1e6)) + frame)

    def write_many(self, frames: list[bytes]) -> None:
        """Frames sent together: one record each, one timestamp, one unbuffered write."""
        stamp = _STAMP.pack(int(time.time() * 1e6))
        self._f.write(b"".join(stamp + f for f in frames))

    def close(self) -> None:
        self._f.close()
