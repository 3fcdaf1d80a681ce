"""The fc's MAVLink signing key: its file (mode 0600, PX4's 32 B key + 8 B timestamp) and the links it signs. I/O shell.

The key is loaded at start with its timestamp past anything sent before the restart (fc.contracts.signing
`restart_timestamp`), installed on every link, and the latest timestamp is written back every `SAVE_PERIOD_S`, at
once when it ran ahead of the wall clock, and at close, so a restart never reuses a timestamp.
Which links are signed-only follows each link's policy (`link.gcs_signing` / `link.api_signing`).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from fc.contracts.signing import (
    TICKS_PER_S,
    decode_key_file,
    encode_key_file,
    install,
    restart_timestamp,
    timestamp_ticks,
    uninstall,
)
from fc.links.udp import MavUdpLink

log = logging.getLogger(__name__)

SAVE_PERIOD_S = 30.0  # ArduPilot saves the signing timestamp every 30 s
KEY_FILE_MODE = 0o600


class KeyFileError(Exception):
    """The key file cannot be read, or is not a key file (one line for the command line)."""


def read_key_file(path: Path) -> tuple[bytes, int] | None:
    """(key, stored timestamp) from `path`, None if there is no file; KeyFileError if it is not a key file."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise KeyFileError(f"{path}: {exc.strerror}") from None
    try:
        return decode_key_file(data)
    except ValueError as exc:
        raise KeyFileError(f"{path}: {exc}") from None


def write_key_file(path: Path, key: bytes, timestamp: int) -> None:
    """Write the key file atomically, readable by its owner only (mode 0600 from its creation)."""
    tmp = path.with_name(path.name + ".tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, KEY_FILE_MODE)
    try:
        os.fchmod(fd, KEY_FILE_MODE)
        os.write(fd, encode_key_file(key, timestamp))
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)


class KeyStore:
    """The signing key of one fc, its file and the links it is installed on."""

    def __init__(self, path: Path | None, links: Sequence[tuple[MavUdpLink, str]],
                 clock: Callable[[], float] = time.time):
        """`links`: each link with its signing policy (auto | required | off)."""
        self.path = path
        self.links = list(links)
        self.clock = clock
        self.key: bytes | None = None
        self._saved_ts = 0
        self._save_due = 0.0

    def load(self) -> None:
        """Install the key of the file, if there is one (KeyFileError if the file is not a key file)."""
        if self.path is not None:
            got = read_key_file(self.path)
            if got is not None:
                key, stored = got
                self._install(key, restart_timestamp(stored, self.now_ticks()))
                self.save()
                log.info("signing key loaded from %s", self.path)
        self._apply_policy()

    @property
    def can_store(self) -> bool:
        """Whether a key set over MAVLink can be kept (a key file was named)."""
        return self.path is not None

    def now_ticks(self) -> int:
        return timestamp_ticks(self.clock())

    def timestamp(self) -> int:
        """Our signing clock: the latest timestamp any link sent or accepted."""
        return max((lk.mav.signing.timestamp for lk, _ in self.links), default=0)

    def set_key(self, key: bytes, timestamp: int) -> None:
        """A new key (SETUP_SIGNING): installed on every link and written to the file."""
        self._install(key, max(int(timestamp), self.now_ticks(), self.timestamp()))
        self._apply_policy()
        self.save()
        log.warning("signing key set (file %s)", self.path)

    def disable(self) -> None:
        """No key any more: links stop signing and checking; the file is removed."""
        self.key = None
        for lk, _ in self.links:
            uninstall(lk.mav)
        self._apply_policy()
        if self.path is not None:
            self.path.unlink(missing_ok=True)
        log.warning("signing disabled (file %s removed)", self.path)

    def tick(self) -> None:
        """Keep the links' signing clock at least at the wall clock; save the timestamp every SAVE_PERIOD_S, or at
        once when it ran more than a second ahead of the wall clock (a signed sender ahead of us pulls it)."""
        if self.key is None:
            return
        now = self.clock()
        ticks = timestamp_ticks(now)
        for lk, _ in self.links:
            s = lk.mav.signing
            if s.timestamp < ticks:
                s.timestamp = ticks
        ts = self.timestamp()
        if now >= self._save_due or (ts > ticks + TICKS_PER_S and ts != self._saved_ts):
            self.save()

    def save(self) -> None:
        """Write the key and the latest timestamp (if it moved)."""
        self._save_due = self.clock() + SAVE_PERIOD_S
        if self.key is None or self.path is None:
            return
        ts = self.timestamp()
        if ts == self._saved_ts and self.path.exists():
            return
        try:
            write_key_file(self.path, self.key, ts)
            self._saved_ts = ts
        except OSError as exc:
            log.error("cannot write the signing key file %s: %s", self.path, exc.strerror)

    def _install(self, key: bytes, timestamp: int) -> None:
        self.key = key
        for i, (lk, policy) in enumerate(self.links):  # an unsigned ("off") link checks signed frames, sends unsigned
            install(lk.mav, key, timestamp, link_id=i, sign_outgoing=policy != "off")

    def _apply_policy(self) -> None:
        for lk, policy in self.links:
            lk.signed_only = policy == "required" or (policy == "auto" and self.key is not None)
