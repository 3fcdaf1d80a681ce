"""MAVLink 2 message signing on pymavlink MAVLink objects: the fixed signature check, the key file codec. Pure.

pymavlink's own `check_signature` records a stream's timestamp before it checks the tag, so one forged frame
with a future timestamp locks the real sender out; `check_signature` here checks the tag first and moves the
stream's timestamp only on success, and counts why frames failed (`signing.rejects`: SigReject -> n).
"""

from __future__ import annotations

import enum
import hashlib
import hmac
import struct
import types
from typing import Any

KEY_BYTES = 32
KEY_FILE_BYTES = KEY_BYTES + 8  # PX4's mavlink-signing-key.bin: 32 B key + 8 B timestamp (little-endian)
EPOCH_2015_UNIX_S = 1420070400  # MAVLink signing timestamps count 10 us units since 2015-01-01 00:00 UTC
TICKS_PER_S = 100_000
NEW_STREAM_MAX_AGE_TICKS = 60 * TICKS_PER_S  # a new stream may start at most one minute behind our clock
RESTART_MARGIN_TICKS = 60 * TICKS_PER_S  # ArduPilot: a stored timestamp is loaded as stored + 60 s
CLOCK_SLACK_TICKS = 2 * TICKS_PER_S  # what our signing clock may have run ahead of the wall clock since the last save
# Unsigned messages a signed-only link still accepts, for discovery only (PX4's allowlist, SITL subset).
UNSIGNED_ALLOWED = frozenset({"HEARTBEAT", "RADIO_STATUS"})
_TS = struct.Struct("<IH")


class SigReject(enum.Enum):
    """Why a signed frame was refused."""

    BAD_SIGNATURE = "bad_signature"  # the tag does not match our key (wrong key, forged, corrupted)
    REPLAY = "replay"  # timestamp not after the last accepted one of its (link id, sysid, compid) stream
    STALE = "stale"  # a new stream more than a minute behind our clock


def timestamp_ticks(unix_s: float) -> int:
    """A MAVLink signing timestamp (10 us units since 2015-01-01) from a Unix time [s]."""
    return max(0, int((unix_s - EPOCH_2015_UNIX_S) * TICKS_PER_S))


def restart_timestamp(stored: int, now: int) -> int:
    """Our signing clock after a restart [ticks], from the stored timestamp and the wall clock: never behind what we
    may have sent before. Ahead of the wall clock, the stored value was not a wall time: stored + 60 s (ArduPilot);
    else the wall clock plus the slack the saver allows (fc.links.signing_keys saves on a jump ahead)."""
    if stored > now + CLOCK_SLACK_TICKS:
        return stored + RESTART_MARGIN_TICKS
    return max(stored, now) + CLOCK_SLACK_TICKS


def is_zero_key(key: bytes) -> bool:
    """A SETUP_SIGNING with an all-zero key disables signing (MAVLink's convention)."""
    return not any(key)


def check_signature(self: Any, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
    """The signature check installed on a MAVLink object: tag first, then the stream timestamp (set only on
    success); a refusal is counted by reason in `self.signing.rejects`."""
    signing = self.signing
    tag = hashlib.sha256(signing.secret_key + msgbuf[:-6]).digest()[:6]
    if not hmac.compare_digest(tag, bytes(msgbuf[-6:])):
        return _refuse(signing, SigReject.BAD_SIGNATURE)
    tlow, thigh = _TS.unpack_from(msgbuf, len(msgbuf) - 12)
    timestamp = tlow | (thigh << 32)
    stream = (msgbuf[-13], src_system, src_component)
    last = signing.stream_timestamps.get(stream)
    if last is not None:
        if timestamp <= last:
            return _refuse(signing, SigReject.REPLAY)
    elif timestamp + NEW_STREAM_MAX_AGE_TICKS < signing.timestamp:
        return _refuse(signing, SigReject.STALE)
    signing.stream_timestamps[stream] = timestamp
    if timestamp > signing.timestamp:
        signing.timestamp = timestamp
    return True


def _refuse(signing: Any, why: SigReject) -> bool:
    signing.rejects[why] = signing.rejects.get(why, 0) + 1
    signing.refused = True
    return False


def _unsigned_ok(mav_: Any, _msg_id: int) -> bool:
    """pymavlink's allow-unsigned callback: let unsigned frames through to the link's policy (which refuses
    them on a signed-only link), never a frame whose signature was just refused."""
    s = mav_.signing
    refused, s.refused = s.refused, False
    return not refused


def install(mav_: Any, key: bytes, timestamp: int, link_id: int = 0, sign_outgoing: bool = True,
            pass_unsigned: bool = True) -> None:
    """Sign (`sign_outgoing`) and check signatures on `mav_` with `key`, our clock at `timestamp` [ticks].

    `pass_unsigned`: unsigned frames are returned (marked `_signed` False) for the caller's policy, as the fc's
    links do; else pymavlink refuses them as BAD_DATA (a client that trusts only signed frames)."""
    if len(key) != KEY_BYTES:
        raise ValueError(f"a signing key has {KEY_BYTES} bytes, got {len(key)}")
    s = mav_.signing
    s.secret_key = bytes(key)
    s.timestamp = max(int(timestamp), s.timestamp)
    s.link_id = link_id & 0xFF
    s.sign_outgoing = sign_outgoing
    s.stream_timestamps = {}
    s.rejects = {}
    s.refused = False
    s.allow_unsigned_callback = _unsigned_ok if pass_unsigned else None
    mav_.check_signature = types.MethodType(check_signature, mav_)


def uninstall(mav_: Any) -> None:
    """Neither sign nor check signatures on `mav_` any more."""
    s = mav_.signing
    s.secret_key = None
    s.sign_outgoing = False
    s.allow_unsigned_callback = None


def encode_key_file(key: bytes, timestamp: int) -> bytes:
    """The key file's bytes: the 32-byte key, then the timestamp [ticks] as 8 bytes little-endian (PX4)."""
    if len(key) != KEY_BYTES:
        raise ValueError(f"a signing key has {KEY_BYTES} bytes, got {len(key)}")
    return bytes(key) + struct.pack("<Q", max(0, int(timestamp)))


def decode_key_file(data: bytes) -> tuple[bytes, int]:
    """(key, timestamp [ticks]) from a key file: 40 bytes (PX4), or a bare 32-byte key (timestamp 0)."""
    if len(data) == KEY_BYTES:
        return bytes(data), 0
    if len(data) != KEY_FILE_BYTES:
        raise ValueError(f"a signing key file has {KEY_BYTES} or {KEY_FILE_BYTES} bytes, got {len(data)}")
    key, ts = bytes(data[:KEY_BYTES]), struct.unpack("<Q", data[KEY_BYTES:])[0]
    if is_zero_key(key):
        raise ValueError("the signing key is all zeros")
    return key, ts
