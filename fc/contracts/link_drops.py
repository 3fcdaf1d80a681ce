"""The classes of frames a MAVLink link of the fc refuses (fc.links.udp counts them; the server tells them)."""

from __future__ import annotations

import enum


class Drop(enum.Enum):
    """Why a received frame (or the bytes of a datagram) was refused."""

    BAD_DATA = "bad_data"  # framing or CRC error
    TRUNCATED = "truncated"  # a partial frame left at the end of a datagram
    UNKNOWN = "unknown"  # a message id outside our dialect (its CRC cannot be checked)
    MAVLINK1 = "mavlink1"
    OVERLONG = "overlong"  # payload longer than the message definition (extensions included)
    FOREIGN = "foreign"  # from an address other than the pinned peer, and not the configured system
    UNSIGNED = "unsigned"  # unsigned on a signed-only link (outside the discovery allowlist)
    BAD_SIGNATURE = "bad_signature"  # signed, but not with our key
    REPLAY = "replay"  # signed, timestamp not after the last one of its stream
    STALE = "stale"  # signed, a new stream more than a minute behind our clock
