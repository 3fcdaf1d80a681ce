"""One UDP MAVLink 2 endpoint of the fc (a ground-station or API link). I/O shell.

It binds a local port and sends to the peer it last heard from (the configured remote until then), as PX4
does; every frame in and out goes to the .tlog, flushed per record.
"""

from __future__ import annotations

import logging
import socket
from typing import Any

from fc.contracts.mav import mav
from fc.contracts.tlog import TlogWriter

log = logging.getLogger(__name__)

DATAGRAM_BYTES = 1400  # telemetry frames due together share a UDP datagram up to this size (an Ethernet MTU)


class MavUdpLink:
    """One UDP MAVLink 2 endpoint: bind locally, send to the learned peer, parse robustly."""

    def __init__(self, name: str, bind: tuple[str, int], remote: tuple[str, int], sysid: int, compid: int = 1,
                 tlog: TlogWriter | None = None, onboard: bool = False):
        self.name = name
        self.onboard = onboard
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.peer = remote
        self.peer_learned = False
        self.mav = mav.MAVLink(None, sysid, compid)
        self.mav.robust_parsing = True
        self.tlog = tlog
        self.drops: dict[str, int] = {"bad_data": 0, "unknown": 0, "mavlink1": 0}
        self.rx = 0

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> list[Any]:
        """Every message waiting on the socket (bad frames dropped and counted)."""
        out: list[Any] = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return out
            except OSError as exc:  # e.g. ICMP port unreachable surfacing on Linux
                log.debug("%s: recv error %s", self.name, exc)
                return out
            if addr != self.peer:
                self.peer = addr
                self.peer_learned = True
            if self.tlog is not None:
                self.tlog.write(data)
            try:
                msgs = self.mav.parse_buffer(data) or []
            except Exception:
                self.drops["bad_data"] += 1
                continue
            for m in msgs:
                t = m.get_type()
                if t == "BAD_DATA":
                    self.drops["bad_data"] += 1
                elif t.startswith("UNKNOWN"):
                    self.drops["unknown"] += 1
                elif m.get_header().mlen and getattr(m, "_mavlink_version", 2) == 1:
                    self.drops["mavlink1"] += 1
                else:
                    self.rx += 1
                    out.append(m)

    def send(self, msg: Any) -> None:
        self.send_frame(msg.pack(self.mav))

    def send_frame(self, buf: bytes) -> None:
        """Send one frame packed with `self.mav.seq` (and log it); the link's sequence number moves on by one."""
        mav = self.mav
        mav.seq = (mav.seq + 1) & 0xFF  # MAVLink.send would; pack() alone does not
        self._sendto(buf)
        if self.tlog is not None:
            self.tlog.write(buf)

    def send_frames(self, frames: list[bytes]) -> None:
        """Frames already packed (each with its own seq) in as few datagrams as fit DATAGRAM_BYTES, as PX4 fills
        its network buffer; every frame logged."""
        if not frames:
            return
        start, size = 0, 0
        for i, f in enumerate(frames):
            if size + len(f) > DATAGRAM_BYTES and i > start:
                self._sendto(b"".join(frames[start:i]))
                start, size = i, 0
            size += len(f)
        self._sendto(b"".join(frames[start:]))
        if self.tlog is not None:
            self.tlog.write_many(frames)

    def _sendto(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.peer)
        except OSError as exc:
            log.debug("%s: send error %s", self.name, exc)

    def close(self) -> None:
        self.sock.close()
