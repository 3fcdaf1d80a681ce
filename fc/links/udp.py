"""One UDP MAVLink 2 endpoint of the fc (a ground-station or API link). I/O shell.

It binds a local port and sends to the remote it is given until a valid frame arrives; then the peer is pinned
to that frame's address and moves only on a valid (and on a signed-only link, signed) frame from the
configured system id, as PX4 learns its partner. Each datagram is parsed on its own; every frame in and out
goes to the .tlog, flushed per record. What is refused is counted per `Drop` class.
"""

from __future__ import annotations

import logging
import socket
from collections.abc import Callable
from typing import Any

from fc.contracts.link_drops import Drop
from fc.contracts.mav import mav
from fc.contracts.signing import UNSIGNED_ALLOWED, SigReject
from fc.contracts.tlog import TlogWriter

log = logging.getLogger(__name__)

DATAGRAM_BYTES = 1400  # telemetry frames due together share a UDP datagram up to this size (an Ethernet MTU)
_V1_MARKER = mav.PROTOCOL_MARKER_V1  # 0xFE
_BAD_DATA = mav.MAVLINK_MSG_ID_BAD_DATA
_UNKNOWN = mav.MAVLINK_MSG_ID_UNKNOWN
_FIRST_EXPECTED = mav.HEADER_LEN_V1 + 2  # a fresh pymavlink parser's expected_length
_INVALID_SIGNATURE = "Invalid signature"  # pymavlink's BAD_DATA reason after a refused signature
_SIG_DROP = {r: Drop(r.value) for r in SigReject}  # a refused signature's reason -> its drop class


class MavUdpLink:
    """One UDP MAVLink 2 endpoint: bind locally, send to the pinned peer, parse each datagram robustly."""

    def __init__(self, name: str, bind: tuple[str, int], remote: tuple[str, int], sysid: int, compid: int = 1,
                 tlog: TlogWriter | None = None, onboard: bool = False, peer_sysid: Callable[[], int] | None = None,
                 accept_mavlink1: bool = False, accept_unknown: bool = False, signed_only: bool = False):
        self.name = name
        self.onboard = onboard
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.peer = remote
        self.peer_learned = False
        self.peer_sysid = peer_sysid  # the configured system (read live): only it may move a pinned peer (None: any)
        self.accept_mavlink1 = accept_mavlink1
        self.accept_unknown = accept_unknown
        self.signed_only = signed_only  # refuse unsigned frames but HEARTBEAT / RADIO_STATUS (discovery only)
        self.mav = mav.MAVLink(None, sysid, compid)
        self.mav.robust_parsing = True
        self.mav.signing.rejects = {}
        self.mav.signing.refused = False
        self.tlog = tlog
        self.drops: dict[Drop, int] = dict.fromkeys(Drop, 0)
        self.rx = 0

    def fileno(self) -> int:
        return self.sock.fileno()

    @property
    def peer_is_loopback(self) -> bool:
        """Whether the peer frames come from is on this machine (127.0.0.0/8)."""
        return self.peer_learned and self.peer[0].startswith("127.")

    def recv(self) -> list[Any]:
        """Every message waiting on the socket that passes the link's checks (the rest dropped and counted)."""
        out: list[Any] = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return out
            except OSError as exc:  # e.g. ICMP port unreachable surfacing on Linux
                log.debug("%s: recv error %s", self.name, exc)
                return out
            if self.tlog is not None:
                self.tlog.write(data)
            self._datagram(data, addr, out)

    def _datagram(self, data: bytes, addr: tuple[str, int], out: list[Any]) -> None:
        """The frames of one datagram: parsed alone (nothing carried over to the next one), checked, appended.

        The parser starts each datagram empty: whatever it holds at the end (a partial frame) is dropped."""
        p = self.mav
        drops = self.drops
        try:
            msgs = p.parse_buffer(data) or ()
        except Exception:  # robust parsing raises nothing we know of; never let a datagram stop the loop
            drops[Drop.BAD_DATA] += 1
            msgs = ()
            self._reset_parser()
        if len(p.buf) > p.buf_index:
            drops[Drop.TRUNCATED] += 1
            self._reset_parser()
        rejects = p.signing.rejects
        if rejects:
            for why, n in rejects.items():
                drops[_SIG_DROP[why]] += n
            rejects.clear()
        signed_only = self.signed_only
        v1_ok = self.accept_mavlink1 and not signed_only
        from_peer = self.peer_learned and addr == self.peer
        n_before = len(out)
        for m in msgs:  # private pymavlink fields: this is the per-datagram path (get_header() etc. cost a call)
            h = m._header
            msgid = h.msgId
            if msgid == _BAD_DATA:
                if m.reason != _INVALID_SIGNATURE:  # a refused signature is counted by its reason above
                    drops[Drop.BAD_DATA] += 1
                continue
            if msgid == _UNKNOWN:
                if not self.accept_unknown:
                    drops[Drop.UNKNOWN] += 1
                    continue
            elif h.mlen > m.unpacker.size:
                drops[Drop.OVERLONG] += 1
                continue
            if m._msgbuf[0] == _V1_MARKER and not v1_ok:
                drops[Drop.MAVLINK1] += 1
                continue
            trusted = m._signed or not signed_only  # may pin or move the peer
            if not trusted and m._type not in UNSIGNED_ALLOWED:
                drops[Drop.UNSIGNED] += 1
                continue
            if not from_peer:
                if not self._repin(addr, m, trusted):
                    drops[Drop.FOREIGN] += 1
                    continue
                from_peer = self.peer_learned and addr == self.peer
            out.append(m)
        self.rx += len(out) - n_before

    def _reset_parser(self) -> None:
        p = self.mav
        p.buf = bytearray()
        p.buf_index = 0
        p.expected_length = _FIRST_EXPECTED
        p.have_prefix_error = False

    def _repin(self, addr: tuple[str, int], m: Any, trusted: bool) -> bool:
        """A valid frame from a new address: pin the peer to it (the first trusted frame, or a trusted one from the
        configured system); whether the frame is accepted."""
        if not self.peer_learned:
            if trusted:
                self.peer = addr
                self.peer_learned = True
                log.info("%s: peer %s:%d (system %d)", self.name, *addr, m.get_srcSystem())
            return True  # before a peer is known, untrusted discovery frames pass but do not pin
        if trusted and (self.peer_sysid is None or m.get_srcSystem() == self.peer_sysid()):
            log.info("%s: peer moved %s:%d -> %s:%d (system %d)", self.name, *self.peer, *addr, m.get_srcSystem())
            self.peer = addr
            return True
        return False

    def send(self, msg: Any) -> None:
        self.send_frame(msg.pack(self.mav))

    def send_frame(self, buf: bytes) -> None:
        """Send one frame packed with `self.mav.seq` (and log it); the link's sequence number moves on by one."""
        mav_ = self.mav
        mav_.seq = (mav_.seq + 1) & 0xFF  # MAVLink.send would; pack() alone does not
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

    def drop_counts(self) -> dict[str, int]:
        """The non-zero drop counters by class name."""
        return {d.value: n for d, n in self.drops.items() if n}

    def close(self) -> None:
        self.sock.close()
