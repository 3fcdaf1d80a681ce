"""The hostile-input corpus: seeded generators of bytes and typed cases for every link of the fc. Pure.

Every generator is a function of a `random.Random` (or of nothing: the sweeps are exhaustive) and sizes;
none touches a socket, clock, thread or file. Frames are packed with pymavlink's dialect
(`fc.contracts.mav`) from a configurable source (`Packer`: sysid, compid, optional signing key), mutated
by the kinds of reliability-notes section 2 (`MutatorKind`, dispatched by `MUTATORS`). The same seed gives
the same bytes.
"""

from __future__ import annotations

import enum
import json
import math
import random
import struct
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from fc.config.params import PARAMS, ParamSpec
from fc.contracts import hil_codec
from fc.contracts.geometry import EARTH_RADIUS_M
from fc.contracts.mav import mav
from fc.contracts.param_wire import PARAM_ID_LEN, encode_value
from fc.contracts.types import Obstacle
from fc.contracts.world_codec import MAX_PAYLOAD_BYTES, encode_obstacles, encode_target
from fc.mavlink.commands import RULES
from fc.mavlink.telemetry import Telemetry
from sim.plant.sensors import HIL_SENSOR_FIELDS_UPDATED

MAGIC_V2 = mav.PROTOCOL_MARKER_V2
MAGIC_V1 = mav.PROTOCOL_MARKER_V1
HEADER_V2 = mav.HEADER_LEN_V2  # magic .. msgid (10 bytes)
HEADER_V1 = mav.HEADER_LEN_V1  # magic .. msgid (6 bytes)
SIGNATURE_LEN = 13
MAX_DATAGRAM = 300
MAX_EXTEND = 40
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1
UINT64_MAX = 2**64 - 1
FUZZ_LINK_ID = 7  # the link id of frames this corpus signs
ATTACKER_KEY = bytes(range(0xA0, 0xC0))  # the 32-byte key a hostile SETUP_SIGNING tries to install
POSITION_ONLY = (mav.POSITION_TARGET_TYPEMASK_VX_IGNORE | mav.POSITION_TARGET_TYPEMASK_VY_IGNORE
                 | mav.POSITION_TARGET_TYPEMASK_VZ_IGNORE | mav.POSITION_TARGET_TYPEMASK_AX_IGNORE
                 | mav.POSITION_TARGET_TYPEMASK_AY_IGNORE | mav.POSITION_TARGET_TYPEMASK_AZ_IGNORE
                 | mav.POSITION_TARGET_TYPEMASK_YAW_IGNORE | mav.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)


def supported_commands() -> tuple[int, ...]:
    """Every MAV_CMD the fc acts on: the flight commands (fc.mavlink.commands.RULES) and the link's own."""
    link = Telemetry(None).link_commands()  # type: ignore[arg-type]  (the table only names bound methods)
    return tuple(sorted(set(RULES) | set(link)))


# --------------------------------------------------------------------------------------------------
# Packing
# --------------------------------------------------------------------------------------------------


class Packer:
    """Packs pymavlink message objects as one source (sysid, compid), MAVLink 2, optionally signed.

    The signing timestamp starts at `timestamp` (10 us units since 2015) and advances by one per frame, so
    the bytes depend only on the arguments and the order of calls.
    """

    def __init__(self, sysid: int = 255, compid: int = 190, *, key: bytes | None = None, timestamp: int = 1,
                 link_id: int = FUZZ_LINK_ID) -> None:
        self.mav = mav.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        if key is not None:
            s = self.mav.signing
            s.secret_key = key
            s.sign_outgoing = True
            s.timestamp = timestamp
            s.link_id = link_id

    def pack(self, msg: Any) -> bytes:
        return bytes(msg.pack(self.mav))

    def pack_v1(self, msg: Any) -> bytes:
        """The same message as MAVLink 1 (0xFE), never signed."""
        sign, self.mav.signing.sign_outgoing = self.mav.signing.sign_outgoing, False
        try:
            return bytes(msg.pack(self.mav, force_mavlink1=True))
        finally:
            self.mav.signing.sign_outgoing = sign


def parse_frames(data: bytes, key: bytes | None = None) -> list[Any]:
    """Every message pymavlink (robust parsing, like mavutil) decodes from `data`, BAD_DATA included."""
    m = mav.MAVLink(None)
    m.robust_parsing = True
    if key is not None:
        m.signing.secret_key = key
    out = []
    for i in range(len(data)):
        msg = m.parse_char(data[i:i + 1])
        if msg is not None:
            out.append(msg)
    while (msg := m.parse_char(b"")) is not None:  # drain what is still buffered
        out.append(msg)
    return out


def crc_extra_of(msgid: int) -> int | None:
    cls = mav.mavlink_map.get(msgid)
    return None if cls is None else int(cls.crc_extra)


def frame_crc(body: bytes, crc_extra: int) -> bytes:
    """The two CRC bytes of a frame whose bytes after the magic, up to the payload's end, are `body`."""
    c = mav.x25crc(body)
    c.accumulate(bytes([crc_extra]))
    return struct.pack("<H", c.crc)


def msgid_of(frame: bytes) -> int:
    """The message id in a frame's header (MAVLink 2: 24 bits; MAVLink 1: 8 bits)."""
    if frame[0] == MAGIC_V2:
        return frame[7] | frame[8] << 8 | frame[9] << 16
    return frame[5]


def header_len(frame: bytes) -> int:
    return HEADER_V2 if frame[0] == MAGIC_V2 else HEADER_V1


# --------------------------------------------------------------------------------------------------
# Random datagrams
# --------------------------------------------------------------------------------------------------


class DatagramStart(enum.Enum):
    """How a random datagram begins."""

    RANDOM = enum.auto()
    MAGIC_V2 = enum.auto()
    MAGIC_V1 = enum.auto()


DATAGRAM_PREFIX: dict[DatagramStart, bytes] = {
    DatagramStart.RANDOM: b"",
    DatagramStart.MAGIC_V2: bytes([MAGIC_V2]),
    DatagramStart.MAGIC_V1: bytes([MAGIC_V1]),
}


def random_datagram(rng: random.Random, max_len: int = MAX_DATAGRAM) -> bytes:
    """Random bytes, length 1..max_len; a third start with the MAVLink 2 magic, a third with MAVLink 1's."""
    n = rng.randint(1, max_len)
    prefix = DATAGRAM_PREFIX[rng.choice(list(DatagramStart))]
    return (prefix + rng.randbytes(n))[:n]


def random_datagrams(rng: random.Random, n: int, max_len: int = MAX_DATAGRAM) -> Iterator[bytes]:
    for _ in range(n):
        yield random_datagram(rng, max_len)


# --------------------------------------------------------------------------------------------------
# Valid frames of every message the fc handles
# --------------------------------------------------------------------------------------------------


class Target(NamedTuple):
    """Where a frame is addressed (the fc: system id, autopilot component)."""

    system: int = 1
    component: int = mav.MAV_COMP_ID_AUTOPILOT1


class Home(NamedTuple):
    """The vehicle's home (mission items are placed near it)."""

    lat_deg: float = 47.397742
    lon_deg: float = 8.545594
    alt_m: float = 488.0


FC = Target()
HOME = Home()


def _command_defaults(cmd: int, home: Home) -> list[float]:
    """Seven params that make `cmd` an ordinary, well-formed request (the base the sweeps corrupt)."""
    base: dict[int, list[float]] = {
        mav.MAV_CMD_COMPONENT_ARM_DISARM: [1.0, 0, 0, 0, 0, 0, 0],
        mav.MAV_CMD_NAV_TAKEOFF: [0, 0, 0, math.nan, math.nan, math.nan, math.nan],
        mav.MAV_CMD_DO_SET_MODE: [float(mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), 4.0, 3.0, 0, 0, 0, 0],
        mav.MAV_CMD_DO_REPOSITION: [-1.0, 0, 0, math.nan, home.lat_deg, home.lon_deg, 10.0],
        mav.MAV_CMD_SET_MESSAGE_INTERVAL: [float(mav.MAVLINK_MSG_ID_ATTITUDE), 100000.0, 0, 0, 0, 0, 0],
        mav.MAV_CMD_REQUEST_MESSAGE: [float(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION), 0, 0, 0, 0, 0, 0],
        mav.MAV_CMD_REQUEST_PROTOCOL_VERSION: [float(mav.MAV_BOOL_TRUE), 0, 0, 0, 0, 0, 0],
    }
    return list(base.get(cmd, [0.0] * 7))


def command_long(cmd: int, p: Sequence[float], target: Target = FC) -> Any:
    return mav.MAVLink_command_long_message(target.system, target.component, cmd, 0, *p)


def command_int(cmd: int, p: Sequence[float], target: Target = FC, frame: int = mav.MAV_FRAME_GLOBAL,
                x: int | None = None, y: int | None = None) -> Any:
    """COMMAND_INT from seven COMMAND_LONG-style params (5 and 6 as degrees, to degE7 when finite)."""
    def e7(v: float) -> int:
        return int(max(INT32_MIN, min(INT32_MAX, round(v * 1e7)))) if math.isfinite(v) else 0

    xi = e7(p[4]) if x is None else x
    yi = e7(p[5]) if y is None else y
    return mav.MAVLink_command_int_message(target.system, target.component, frame, cmd, 0, 0,
                                           p[0], p[1], p[2], p[3], xi, yi, p[6])


def mission_item_int(seq: int, home: Home, target: Target = FC, *, z: float = 10.0,
                     command: int = mav.MAV_CMD_NAV_WAYPOINT, mission_type: int = mav.MAV_MISSION_TYPE_MISSION,
                     d_north_m: float = 0.0) -> Any:
    lat = round((home.lat_deg + d_north_m / 111_111.0) * 1e7)
    return mav.MAVLink_mission_item_int_message(target.system, target.component, seq,
                                                mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command, 0, 1, 0, 0, 0,
                                                math.nan, lat, round(home.lon_deg * 1e7), z, mission_type)


def valid_messages(target: Target = FC, home: Home = HOME) -> list[Any]:
    """One well-formed message of each kind the fc handles (fc.mavlink.routing.HANDLED), commands both ways."""
    ts, tc = target
    out: list[Any] = [mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)]
    for cmd in supported_commands():
        p = _command_defaults(cmd, home)
        out += [command_long(cmd, p, target), command_int(cmd, p, target)]
    out += [
        mav.MAVLink_set_position_target_local_ned_message(0, ts, tc, mav.MAV_FRAME_LOCAL_NED, POSITION_ONLY,
                                                          0.0, 0.0, -10.0, 0, 0, 0, 0, 0, 0, 0, 0),
        mav.MAVLink_follow_target_message(0, 0, round(home.lat_deg * 1e7), round(home.lon_deg * 1e7),
                                          home.alt_m + 10.0, [0.0] * 3, [0.0] * 3, [1.0, 0, 0, 0], [0.0] * 3,
                                          [0.0] * 3, 0),
        mav.MAVLink_param_request_list_message(ts, tc),
        mav.MAVLink_param_request_read_message(ts, tc, PARAMS[0].name.encode(), -1),
        mav.MAVLink_param_set_message(ts, tc, PARAMS[0].name.encode(), 0.0, PARAMS[0].mav_type),
        mav.MAVLink_mission_count_message(ts, tc, 1, mav.MAV_MISSION_TYPE_MISSION),
        mission_item_int(0, home, target),
        mav.MAVLink_mission_item_message(ts, tc, 0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_CMD_NAV_WAYPOINT,
                                         0, 1, 0, 0, 0, math.nan, home.lat_deg, home.lon_deg, 10.0, 0),
        mav.MAVLink_mission_request_int_message(ts, tc, 0, 0),
        mav.MAVLink_mission_request_message(ts, tc, 0, 0),
        mav.MAVLink_mission_request_list_message(ts, tc, 0),
        mav.MAVLink_mission_ack_message(ts, tc, mav.MAV_MISSION_ACCEPTED, 0),
        mav.MAVLink_mission_clear_all_message(ts, tc, 0),
        mav.MAVLink_mission_set_current_message(ts, tc, 0),
        mav.MAVLink_file_transfer_protocol_message(0, ts, tc, [0] * 251),
        mav.MAVLink_setup_signing_message(ts, tc, list(ATTACKER_KEY), 1),  # a key of the sender's choosing
    ]
    return out


def valid_frames(packer: Packer, target: Target = FC, home: Home = HOME) -> list[bytes]:
    return [packer.pack(m) for m in valid_messages(target, home)]


# --------------------------------------------------------------------------------------------------
# Mutators (reliability-notes section 2)
# --------------------------------------------------------------------------------------------------


class MutatorKind(enum.Enum):
    BIT_FLIP_1 = enum.auto()
    BIT_FLIP_3 = enum.auto()
    RANDOM_BYTE = enum.auto()
    TRUNCATE = enum.auto()
    EXTEND_CRC = enum.auto()  # up to 40 more payload bytes, length and CRC recomputed (CRC-valid, over-long)
    CORRUPT_LENGTH = enum.auto()
    CORRUPT_MSGID = enum.auto()
    INSERT = enum.auto()
    DELETE = enum.auto()
    MAVLINK1 = enum.auto()  # the same message re-encoded as MAVLink 1 (valid, unsigned)
    HEADER_255 = enum.auto()  # a header claiming 255 payload bytes, and only a fragment after it


def _flip(rng: random.Random, frame: bytes, n: int) -> bytes:
    b = bytearray(frame)
    for bit in rng.sample(range(len(b) * 8), min(n, len(b) * 8)):
        b[bit // 8] ^= 1 << (bit % 8)
    return bytes(b)


def _bit_flip_1(rng: random.Random, frame: bytes) -> bytes:
    return _flip(rng, frame, 1)


def _bit_flip_3(rng: random.Random, frame: bytes) -> bytes:
    return _flip(rng, frame, 3)


def _random_byte(rng: random.Random, frame: bytes) -> bytes:
    b = bytearray(frame)
    i = rng.randrange(len(b))
    b[i] = (b[i] + rng.randint(1, 255)) & 0xFF  # always a different value
    return bytes(b)


def _truncate(rng: random.Random, frame: bytes) -> bytes:
    return frame[:rng.randrange(1, len(frame))]


def _extend_crc(rng: random.Random, frame: bytes) -> bytes:
    """Payload zero-filled to the message's full size (undoing MAVLink 2's truncation), then grown by 1..40
    random bytes (length byte <= 255): over-long, with the CRC recomputed with the message's crc_extra. The
    signature (if any) is dropped and the signed flag cleared. A frame of an unknown msgid is returned as is."""
    hl = header_len(frame)
    cls = mav.mavlink_map.get(msgid_of(frame))
    if cls is None:
        return frame
    n = frame[1]
    payload = frame[hl:hl + n].ljust(cls.unpacker.size, b"\0")
    add = max(0, min(rng.randint(1, MAX_EXTEND), 255 - len(payload)))
    head = bytearray(frame[:hl])
    head[1] = len(payload) + add
    if frame[0] == MAGIC_V2:
        head[2] &= ~mav.MAVLINK_IFLAG_SIGNED & 0xFF
    body = bytes(head[1:]) + payload + rng.randbytes(add)
    extra = cls.crc_extra
    return bytes(head[:1]) + body + frame_crc(body, extra)


def _corrupt_length(rng: random.Random, frame: bytes) -> bytes:
    b = bytearray(frame)
    b[1] = (b[1] + rng.randint(1, 255)) & 0xFF
    return bytes(b)


def _corrupt_msgid(rng: random.Random, frame: bytes) -> bytes:
    b = bytearray(frame)
    i = rng.choice((7, 8, 9)) if frame[0] == MAGIC_V2 else 5
    b[i] = (b[i] + rng.randint(1, 255)) & 0xFF
    return bytes(b)


def _insert(rng: random.Random, frame: bytes) -> bytes:
    i = rng.randrange(len(frame) + 1)
    return frame[:i] + rng.randbytes(rng.randint(1, 8)) + frame[i:]


def _delete(rng: random.Random, frame: bytes) -> bytes:
    i = rng.randrange(len(frame))
    return frame[:i] + frame[i + rng.randint(1, 4):]


def _mavlink1(rng: random.Random, frame: bytes) -> bytes:
    """The decoded message packed again as MAVLink 1 from the same source and seq (unchanged if it does not
    decode or its id does not fit MAVLink 1's 8 bits)."""
    msgs = [m for m in parse_frames(frame) if m.get_type() != "BAD_DATA"]
    if not msgs or msgs[0].get_msgId() > 255:
        return frame
    m = msgs[0]
    p = mav.MAVLink(None, srcSystem=m.get_srcSystem(), srcComponent=m.get_srcComponent())
    p.seq = m.get_seq()
    return bytes(m.pack(p, force_mavlink1=True))


def _header_255(rng: random.Random, frame: bytes) -> bytes:
    hl = header_len(frame)
    b = bytearray(frame[:hl])
    b[1] = 255
    return bytes(b) + frame[hl:hl + rng.randint(0, 20)]


MUTATORS: dict[MutatorKind, Callable[[random.Random, bytes], bytes]] = {
    MutatorKind.BIT_FLIP_1: _bit_flip_1,
    MutatorKind.BIT_FLIP_3: _bit_flip_3,
    MutatorKind.RANDOM_BYTE: _random_byte,
    MutatorKind.TRUNCATE: _truncate,
    MutatorKind.EXTEND_CRC: _extend_crc,
    MutatorKind.CORRUPT_LENGTH: _corrupt_length,
    MutatorKind.CORRUPT_MSGID: _corrupt_msgid,
    MutatorKind.INSERT: _insert,
    MutatorKind.DELETE: _delete,
    MutatorKind.MAVLINK1: _mavlink1,
    MutatorKind.HEADER_255: _header_255,
}


def mutate(rng: random.Random, frame: bytes, kind: MutatorKind) -> bytes:
    return MUTATORS[kind](rng, frame)


def mutated_frames(rng: random.Random, frames: Sequence[bytes], n: int,
                   kinds: Sequence[MutatorKind] = tuple(MutatorKind)) -> Iterator[tuple[MutatorKind, bytes]]:
    """`n` (kind, frame): a random base frame of `frames` through a random mutator of `kinds`."""
    for _ in range(n):
        kind = rng.choice(kinds)
        yield kind, mutate(rng, rng.choice(frames), kind)


# --------------------------------------------------------------------------------------------------
# The command sweep
# --------------------------------------------------------------------------------------------------


class BadValue(enum.Enum):
    NAN = enum.auto()
    POS_INF = enum.auto()
    NEG_INF = enum.auto()
    POS_HUGE = enum.auto()  # +1e38
    NEG_HUGE = enum.auto()  # -1e38
    OUT_OF_RANGE = enum.auto()


BAD_FLOATS: dict[BadValue, float] = {
    BadValue.NAN: math.nan,
    BadValue.POS_INF: math.inf,
    BadValue.NEG_INF: -math.inf,
    BadValue.POS_HUGE: 1e38,
    BadValue.NEG_HUGE: -1e38,
}
# COMMAND_INT x, y (slots 5, 6) are int32: the values that exist there.
BAD_INTS: dict[BadValue, int] = {
    BadValue.POS_HUGE: INT32_MAX,
    BadValue.NEG_HUGE: INT32_MIN,
    BadValue.OUT_OF_RANGE: 910_000_000,  # 91 degrees: no latitude (x)
}
LON_OUT_OF_RANGE_E7 = 1_810_000_000  # 181 degrees: no longitude (y)
# Finite but wrong, per (command, slot 1..7); any other slot gets DEFAULT_OUT_OF_RANGE.
OUT_OF_RANGE: dict[tuple[int, int], float] = {
    (mav.MAV_CMD_COMPONENT_ARM_DISARM, 1): 2.0,
    (mav.MAV_CMD_DO_SET_MODE, 1): 0.0,  # no custom-mode flag
    (mav.MAV_CMD_DO_SET_MODE, 2): 99.0,
    (mav.MAV_CMD_DO_SET_MODE, 3): 99.0,
    (mav.MAV_CMD_DO_REPOSITION, 5): 91.0,
    (mav.MAV_CMD_DO_REPOSITION, 6): 181.0,
    (mav.MAV_CMD_DO_REPOSITION, 7): -1e4,
    (mav.MAV_CMD_NAV_TAKEOFF, 7): -1e4,
    (mav.MAV_CMD_SET_MESSAGE_INTERVAL, 1): 1e7,
    (mav.MAV_CMD_SET_MESSAGE_INTERVAL, 2): -7.0,
    (mav.MAV_CMD_REQUEST_MESSAGE, 1): 1e7,
}
DEFAULT_OUT_OF_RANGE = 1e7


class Encoding(enum.Enum):
    LONG = enum.auto()
    INT = enum.auto()


class SweepFault(enum.Enum):
    VALUE = enum.auto()  # one param slot holds a BadValue
    WRONG_FRAME = enum.auto()  # COMMAND_INT in a frame no command takes
    WRONG_TARGET = enum.auto()  # another system or component


@dataclass(frozen=True)
class CommandCase:
    """One command of the sweep: which command, what is wrong with it, and the message."""

    command: int
    fault: SweepFault
    encoding: Encoding
    slot: int | None  # 1..7 for VALUE
    value: BadValue | None
    msg: Any


WRONG_FRAME = mav.MAV_FRAME_BODY_FRD
WRONG_TARGETS = (Target(99, mav.MAV_COMP_ID_AUTOPILOT1), Target(1, 99))



def mutated_foreign_frames(rng: random.Random, frames: Sequence[bytes], n: int) -> Iterator[bytes]:
    """n mutated frames none of which still holds one of `frames` intact (junk inserted before or after it):
    from the legitimate client's own address such a datagram is its own valid command, which the fc must obey."""
    k = 0
    while k < n:
        for _kind, f in mutated_frames(rng, frames, n - k):
            if any(base in f for base in frames):
                continue
            k += 1
            yield f

def command_sweep(target: Target = FC, home: Home = HOME) -> Iterator[CommandCase]:
    """Every supported MAV_CMD x slot 1..7 x BadValue x {COMMAND_LONG, COMMAND_INT}, then each command in a
    wrong frame and to each wrong target. Exhaustive and in a fixed order."""
    for cmd in supported_commands():
        base = _command_defaults(cmd, home)
        for slot in range(1, 8):
            for value in BadValue:
                v = OUT_OF_RANGE.get((cmd, slot), DEFAULT_OUT_OF_RANGE) if value is BadValue.OUT_OF_RANGE \
                    else BAD_FLOATS[value]
                p = list(base)
                p[slot - 1] = v
                yield CommandCase(cmd, SweepFault.VALUE, Encoding.LONG, slot, value, command_long(cmd, p, target))
                if slot in (5, 6):
                    if value not in BAD_INTS:
                        continue
                    bad = LON_OUT_OF_RANGE_E7 if slot == 6 and value is BadValue.OUT_OF_RANGE else BAD_INTS[value]
                    xy = {"x": bad} if slot == 5 else {"y": bad}
                    msg = command_int(cmd, base, target, **xy)
                else:
                    msg = command_int(cmd, p, target)
                yield CommandCase(cmd, SweepFault.VALUE, Encoding.INT, slot, value, msg)
        yield CommandCase(cmd, SweepFault.WRONG_FRAME, Encoding.INT, None, None,
                          command_int(cmd, base, target, frame=WRONG_FRAME))
        for wrong in WRONG_TARGETS:
            yield CommandCase(cmd, SweepFault.WRONG_TARGET, Encoding.LONG, None, None, command_long(cmd, base, wrong))
            yield CommandCase(cmd, SweepFault.WRONG_TARGET, Encoding.INT, None, None, command_int(cmd, base, wrong))


# --------------------------------------------------------------------------------------------------
# The parameter sweep
# --------------------------------------------------------------------------------------------------


class BadParam(enum.Enum):
    NAN = enum.auto()
    POS_INF = enum.auto()
    NEG_INF = enum.auto()
    POS_HUGE = enum.auto()
    NEG_HUGE = enum.auto()
    BELOW_MIN = enum.auto()  # lo - eps (lo itself when the range is open there)
    ABOVE_MAX = enum.auto()  # hi + eps
    WRONG_TYPE = enum.auto()  # the value the fc holds, with the other MAV_PARAM_TYPE
    UNKNOWN_NAME = enum.auto()


@dataclass(frozen=True)
class ParamCase:
    name: str
    bad: BadParam
    msg: Any


UNKNOWN_PARAM_NAMES = ("FUZZ_NO_SUCH", "X" * PARAM_ID_LEN, "")


def _eps(x: float) -> float:
    return max(abs(x) * 1e-3, 1e-3)


def _wire(spec: ParamSpec, value: float) -> float:
    """The PARAM_SET float of `value` for this parameter (an int32 bytewise; non-integers sent as floats)."""
    if spec.kind == "int32" and math.isfinite(value) and value == int(value) and INT32_MIN <= value <= INT32_MAX:
        return encode_value("int32", value)
    return value


def _bad_values(spec: ParamSpec) -> Iterator[tuple[BadParam, float, int]]:
    t = spec.mav_type
    for bad, v in ((BadParam.NAN, math.nan), (BadParam.POS_INF, math.inf), (BadParam.NEG_INF, -math.inf),
                   (BadParam.POS_HUGE, 1e38), (BadParam.NEG_HUGE, -1e38)):
        yield bad, v, t
    if spec.lo is not None:
        lo = spec.lo if spec.lo_open else spec.lo - (1.0 if spec.kind == "int32" else _eps(spec.lo))
        yield BadParam.BELOW_MIN, _wire(spec, lo), t
    if spec.hi is not None:
        yield BadParam.ABOVE_MAX, _wire(spec, spec.hi + (1.0 if spec.kind == "int32" else _eps(spec.hi))), t
    other = mav.MAV_PARAM_TYPE_REAL32 if t == mav.MAV_PARAM_TYPE_INT32 else mav.MAV_PARAM_TYPE_INT32
    mid = spec.lo if spec.lo is not None and not spec.lo_open else (spec.hi if spec.hi is not None else 1.0)
    yield BadParam.WRONG_TYPE, float(mid), other


def param_sweep(target: Target = FC, specs: Sequence[ParamSpec] = PARAMS) -> Iterator[ParamCase]:
    """Every parameter x every bad value of it, then PARAM_SETs of unknown names. Exhaustive, fixed order."""
    for spec in specs:
        for bad, v, t in _bad_values(spec):
            yield ParamCase(spec.name, bad, mav.MAVLink_param_set_message(target.system, target.component,
                                                                          spec.name.encode(), v, t))
    for name in UNKNOWN_PARAM_NAMES:
        yield ParamCase(name, BadParam.UNKNOWN_NAME, mav.MAVLink_param_set_message(
            target.system, target.component, name.encode(), 1.0, mav.MAV_PARAM_TYPE_REAL32))


# --------------------------------------------------------------------------------------------------
# Hostile mission uploads
# --------------------------------------------------------------------------------------------------


class MissionFault(enum.Enum):
    COUNT_ZERO = enum.auto()
    COUNT_HUGE = enum.auto()
    COUNT_MISMATCH = enum.auto()  # count 3, five items sent
    OUT_OF_ORDER = enum.auto()
    SEQ_GAP = enum.auto()
    Z_HUGE = enum.auto()  # z = 1e38
    NAN_LAT = enum.auto()  # MISSION_ITEM (float) with x = NaN
    UNKNOWN_COMMAND = enum.auto()
    WRONG_MISSION_TYPE = enum.auto()
    ABANDONED = enum.auto()  # count 5, two items, then silence


@dataclass(frozen=True)
class MissionCase:
    fault: MissionFault
    msgs: tuple[Any, ...]  # sent in order, as fast as the link takes them


UNKNOWN_MAV_CMD = 65_000
BAD_MISSION_TYPE = 77
HUGE_COUNT = 65_535
# Cases that are, from the client itself, a complete valid upload (the fc must take them): the items kept.
COMPLETE_UPLOADS: dict[MissionFault, int] = {MissionFault.COUNT_ZERO: 0, MissionFault.COUNT_MISMATCH: 3}


def _count(n: int, target: Target, mission_type: int = mav.MAV_MISSION_TYPE_MISSION) -> Any:
    return mav.MAVLink_mission_count_message(target.system, target.component, n, mission_type)


def _items(seqs: Sequence[int], home: Home, target: Target, **kw: Any) -> list[Any]:
    return [mission_item_int(s, home, target, d_north_m=2.0 * s, **kw) for s in seqs]


def _nan_lat_item(seq: int, home: Home, target: Target) -> Any:
    return mav.MAVLink_mission_item_message(target.system, target.component, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                            mav.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, math.nan, math.nan,
                                            home.lon_deg, 10.0, 0)


MISSION_BUILDERS: dict[MissionFault, Callable[[Home, Target], list[Any]]] = {
    MissionFault.COUNT_ZERO: lambda h, t: [_count(0, t), *_items([0], h, t)],
    MissionFault.COUNT_HUGE: lambda h, t: [_count(HUGE_COUNT, t), *_items([0, 1], h, t)],
    MissionFault.COUNT_MISMATCH: lambda h, t: [_count(3, t), *_items(range(5), h, t)],
    MissionFault.OUT_OF_ORDER: lambda h, t: [_count(3, t), *_items([2, 0, 1], h, t)],
    MissionFault.SEQ_GAP: lambda h, t: [_count(3, t), *_items([0, 2, 5], h, t)],
    MissionFault.Z_HUGE: lambda h, t: [_count(2, t), *_items([0], h, t), *_items([1], h, t, z=1e38)],
    MissionFault.NAN_LAT: lambda h, t: [_count(2, t), *_items([0], h, t), _nan_lat_item(1, h, t)],
    MissionFault.UNKNOWN_COMMAND: lambda h, t: [_count(2, t), *_items([0], h, t),
                                                *_items([1], h, t, command=UNKNOWN_MAV_CMD)],
    MissionFault.WRONG_MISSION_TYPE: lambda h, t: [_count(2, t, BAD_MISSION_TYPE),
                                                   *_items([0, 1], h, t, mission_type=BAD_MISSION_TYPE)],
    MissionFault.ABANDONED: lambda h, t: [_count(5, t), *_items([0, 1], h, t)],
}


def hostile_missions(target: Target = FC, home: Home = HOME) -> Iterator[MissionCase]:
    for fault, build in MISSION_BUILDERS.items():
        yield MissionCase(fault, tuple(build(home, target)))


# --------------------------------------------------------------------------------------------------
# Hostile HIL frames (the simulator link)
# --------------------------------------------------------------------------------------------------


class HilFault(enum.Enum):
    STATE_NAN = enum.auto()  # HIL_STATE_QUATERNION, NaN quaternion and rates (a stale/invalid state)
    STATE_INF = enum.auto()
    STATE_QUAT_ZERO = enum.auto()
    STATE_QUAT_NOT_UNIT = enum.auto()
    STATE_INT_EXTREMES = enum.auto()  # lat/lon INT32_MAX, alt INT32_MIN, speeds at int16 extremes
    STATE_TIME_MAX = enum.auto()  # time_usec 2^64 - 1
    SENSOR_NAN = enum.auto()
    SENSOR_INF = enum.auto()
    SENSOR_TIME_MAX = enum.auto()
    SENSOR_TIME_ZERO = enum.auto()
    SENSOR_HUGE = enum.auto()  # +-1e38 accelerations, pressure
    RANDOM_PAYLOAD = enum.auto()  # a random payload of 107 or 115 with a valid CRC
    # HIL_GPS (what the onboard EKF reads; an fc on the truth never does)
    GPS_NO_FIX = enum.auto()  # fix_type 0-2 (no 3D fix) with a position 1 km away: ignored
    GPS_INT_EXTREMES = enum.auto()  # lat/lon INT32_MAX/MIN, alt INT32_MIN, speeds and accuracies at their extremes
    GPS_SPEED_EXTREMES = enum.auto()  # a good position, the NED speeds at the int16 extremes (327 m/s)
    GPS_TIME_BACKWARDS = enum.auto()  # a good fix stamped 5 s before now
    GPS_TIME_JUMP = enum.auto()  # a good fix stamped 10 s after now
    GPS_TIME_MAX = enum.auto()  # a good fix stamped 2^64 - 1
    GPS_GLITCH = enum.auto()  # a good-looking 3D fix 20 m north of the vehicle (the glitch)
    GPS_RANDOM_PAYLOAD = enum.auto()  # a random HIL_GPS payload with a valid CRC


# HIL_SENSOR samples an estimator must skip: in the air, a stream of them is a failing IMU (a failsafe, not a frame
# that changes nothing)
BAD_IMU = (HilFault.SENSOR_NAN, HilFault.SENSOR_INF, HilFault.SENSOR_HUGE)


class HilState(NamedTuple):
    """The good values a hostile HIL frame starts from (what the plant would send now)."""

    q_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rates_frd_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lat_e7: int = 473977420
    lon_e7: int = 85455940
    alt_mm: int = 498000
    v_ned_cm_s: tuple[int, int, int] = (0, 0, 0)
    acc_frd_m_s2: tuple[float, float, float] = (0.0, 0.0, -9.81)
    pressure_hpa: float = 954.6
    pressure_alt_m: float = 498.0


HIL_STATE = HilState()


HIL_SYSID, HIL_COMPID = 1, 200  # the plant's ids as our sim sends them


def _state(seq: int, t: int, s: HilState, **over: Any) -> bytes:
    f = dict(time_usec=t, attitude_quaternion=s.q_wxyz, rollspeed=s.rates_frd_rad_s[0],
             pitchspeed=s.rates_frd_rad_s[1], yawspeed=s.rates_frd_rad_s[2], lat=s.lat_e7, lon=s.lon_e7,
             alt=s.alt_mm, vx=s.v_ned_cm_s[0], vy=s.v_ned_cm_s[1], vz=s.v_ned_cm_s[2], ind_airspeed=0,
             true_airspeed=0, xacc=0, yacc=0, zacc=-1000)
    f.update(over)
    return hil_codec.encode_hil_state_quaternion(seq, HIL_SYSID, HIL_COMPID, **f)


def _sensor(seq: int, t: int, s: HilState, **over: Any) -> bytes:
    f = dict(time_usec=t, xacc=s.acc_frd_m_s2[0], yacc=s.acc_frd_m_s2[1], zacc=s.acc_frd_m_s2[2],
             xgyro=s.rates_frd_rad_s[0], ygyro=s.rates_frd_rad_s[1], zgyro=s.rates_frd_rad_s[2], xmag=0.2, ymag=0.0,
             zmag=0.4, abs_pressure=s.pressure_hpa, diff_pressure=0.0, pressure_alt=s.pressure_alt_m,
             temperature=20.0, fields_updated=HIL_SENSOR_FIELDS_UPDATED, id=0)
    f.update(over)
    return hil_codec.encode_hil_sensor(seq, HIL_SYSID, HIL_COMPID, **f)


GLITCH_NORTH_M = 20.0
_E7_PER_M = 1e7 * 180.0 / (math.pi * EARTH_RADIUS_M)  # latitude [deg * 1e7] per metre north (the fc's sphere)


def _gps(seq: int, t: int, s: HilState, **over: Any) -> bytes:
    vn, ve, vd = s.v_ned_cm_s
    f = dict(time_usec=t, fix_type=3, lat=s.lat_e7, lon=s.lon_e7, alt=s.alt_mm, eph=30, epv=40,
             vel=min(65535, round(math.hypot(vn, ve))), vn=vn, ve=ve, vd=vd, cog=0, satellites_visible=10, id=0, yaw=0)
    f.update(over)
    return hil_codec.encode_hil_gps(seq, HIL_SYSID, HIL_COMPID, **f)


def _random_payload(rng: random.Random, seq: int, msgid: int | None = None) -> bytes:
    if msgid is None:
        msgid = rng.choice((hil_codec.MSG_ID_HIL_SENSOR, hil_codec.MSG_ID_HIL_STATE_QUATERNION))
    cls = mav.mavlink_map[msgid]
    payload = rng.randbytes(cls.unpacker.size)
    body = struct.pack("<BBBBBBBBB", len(payload), 0, 0, seq & 0xFF, HIL_SYSID, HIL_COMPID,
                       msgid & 0xFF, msgid >> 8 & 0xFF, msgid >> 16) + payload
    return bytes([MAGIC_V2]) + body + frame_crc(body, cls.crc_extra)


NAN3 = (math.nan, math.nan, math.nan)
HIL_BUILDERS: dict[HilFault, Callable[[random.Random, int, int, HilState], bytes]] = {
    HilFault.STATE_NAN: lambda r, q, t, s: _state(q, t, s, attitude_quaternion=(math.nan,) * 4, rollspeed=math.nan,
                                                  pitchspeed=math.nan, yawspeed=math.nan),
    HilFault.STATE_INF: lambda r, q, t, s: _state(q, t, s, attitude_quaternion=(math.inf, 0.0, 0.0, 0.0),
                                                  yawspeed=-math.inf),
    HilFault.STATE_QUAT_ZERO: lambda r, q, t, s: _state(q, t, s, attitude_quaternion=(0.0, 0.0, 0.0, 0.0)),
    HilFault.STATE_QUAT_NOT_UNIT: lambda r, q, t, s: _state(q, t, s, attitude_quaternion=(2.0, 0.5, 0.0, 0.0)),
    HilFault.STATE_INT_EXTREMES: lambda r, q, t, s: _state(q, t, s, lat=INT32_MAX, lon=INT32_MIN, alt=INT32_MIN,
                                                           vx=32767, vy=-32768, vz=32767),
    HilFault.STATE_TIME_MAX: lambda r, q, t, s: _state(q, UINT64_MAX, s),
    HilFault.SENSOR_NAN: lambda r, q, t, s: _sensor(q, t, s, xacc=math.nan, ygyro=math.nan, abs_pressure=math.nan,
                                                    pressure_alt=math.nan),
    HilFault.SENSOR_INF: lambda r, q, t, s: _sensor(q, t, s, zacc=-math.inf, xgyro=math.inf),
    HilFault.SENSOR_TIME_MAX: lambda r, q, t, s: _sensor(q, UINT64_MAX, s),
    HilFault.SENSOR_TIME_ZERO: lambda r, q, t, s: _sensor(q, 0, s),
    HilFault.SENSOR_HUGE: lambda r, q, t, s: _sensor(q, t, s, xacc=1e38, zacc=-1e38, abs_pressure=1e38),
    HilFault.RANDOM_PAYLOAD: lambda r, q, t, s: _random_payload(r, q),
    HilFault.GPS_NO_FIX: lambda r, q, t, s: _gps(q, t, s, fix_type=r.randrange(3),
                                                 lat=s.lat_e7 + round(1000.0 * _E7_PER_M)),
    HilFault.GPS_INT_EXTREMES: lambda r, q, t, s: _gps(q, t, s, lat=INT32_MAX, lon=INT32_MIN, alt=INT32_MIN,
                                                       eph=65535, epv=65535, vel=65535, vn=32767, ve=-32768,
                                                       vd=32767, cog=65535, satellites_visible=255),
    HilFault.GPS_SPEED_EXTREMES: lambda r, q, t, s: _gps(q, t, s, vel=65535, vn=32767, ve=-32768, vd=32767),
    HilFault.GPS_TIME_BACKWARDS: lambda r, q, t, s: _gps(q, max(0, t - 5_000_000), s),
    HilFault.GPS_TIME_JUMP: lambda r, q, t, s: _gps(q, t + 10_000_000, s),
    HilFault.GPS_TIME_MAX: lambda r, q, t, s: _gps(q, UINT64_MAX, s),
    HilFault.GPS_GLITCH: lambda r, q, t, s: _gps(q, t, s, lat=s.lat_e7 + round(GLITCH_NORTH_M * _E7_PER_M)),
    HilFault.GPS_RANDOM_PAYLOAD: lambda r, q, t, s: _random_payload(r, q, hil_codec.MSG_ID_HIL_GPS),
}


def hil_frame(rng: random.Random, fault: HilFault, seq: int, time_usec: int, state: HilState = HIL_STATE) -> bytes:
    """One hostile HIL frame of `fault`, stamped `time_usec` where the fault is not the time itself."""
    return HIL_BUILDERS[fault](rng, seq, time_usec, state)


def hostile_hil(rng: random.Random, n: int, time_usec: int, state: HilState = HIL_STATE) -> Iterator[
        tuple[HilFault, bytes]]:
    """`n` hostile HIL frames of random faults, all stamped `time_usec`."""
    faults = list(HilFault)
    for i in range(n):
        fault = rng.choice(faults)
        yield fault, hil_frame(rng, fault, i, time_usec, state)


# --------------------------------------------------------------------------------------------------
# Hostile world payloads (interfaces.md 5; reliability-notes section 4)
# --------------------------------------------------------------------------------------------------


class WorldKey(enum.Enum):
    TARGET = enum.auto()
    OBSTACLES = enum.auto()


class WorldFault(enum.Enum):
    BAD_JSON = enum.auto()
    NAN = enum.auto()
    INFINITY = enum.auto()
    BIG_1E400 = enum.auto()
    WRONG_TYPES = enum.auto()
    MISSING_FIELD = enum.auto()
    HUGE_ARRAY = enum.auto()  # 10^5 elements (oversize too)
    LONG_ARRAY = enum.auto()  # 3 x 10^4 elements, under the size limit
    DEEP_NESTING = enum.auto()  # 30000 levels, under the size limit
    OVERSIZE = enum.auto()  # > 64 KiB of otherwise valid JSON
    REGRESSING_SEQ = enum.auto()  # valid, with a seq 100 behind
    HUGE_OBSTACLE = enum.auto()  # valid, radius 1e4 m on the vehicle
    MANY_OBSTACLES = enum.auto()  # valid, 550 obstacles


@dataclass(frozen=True)
class WorldCase:
    fault: WorldFault
    key: WorldKey
    payload: bytes


class WorldNow(NamedTuple):
    """The context a hostile world payload is built in: the stream's next seq, its clock, the vehicle."""

    seq: int = 1
    t_s: float = 0.0
    vehicle_ned_m: tuple[float, float, float] = (0.0, 0.0, -10.0)


WORLD_NOW = WorldNow()


def _target_obj(now: WorldNow) -> dict[str, Any]:
    p = now.vehicle_ned_m
    return {"seq": now.seq, "t": now.t_s, "id": "target", "p_ned_m": [p[0] + 5.0, p[1], p[2]],
            "v_ned_m_s": [0.0, 0.0, 0.0]}


def _raw(obj: Any) -> bytes:
    return json.dumps(obj, separators=(",", ":")).encode()


def _with(now: WorldNow, **over: Any) -> bytes:
    obj = _target_obj(now)
    obj.update(over)
    return _raw(obj)


def _token(now: WorldNow, token: bytes) -> bytes:
    """A target whose north position is the bare JSON token `token` (NaN, -Infinity, 1e400)."""
    obj = _target_obj(now)
    obj["p_ned_m"][0] = "@TOKEN@"
    return _raw(obj).replace(b'"@TOKEN@"', token)


def _missing(rng: random.Random, now: WorldNow) -> bytes:
    obj = _target_obj(now)
    del obj[rng.choice(sorted(obj))]
    return _raw(obj)


def _oversize(rng: random.Random, now: WorldNow) -> bytes:
    return _with(now, id="x" * (MAX_PAYLOAD_BYTES + 1024))


def _obstacles(now: WorldNow, items: list[Obstacle]) -> bytes:
    return encode_obstacles(now.seq, now.t_s, items)


def _many(rng: random.Random, now: WorldNow, n: int = 550) -> bytes:
    p = now.vehicle_ned_m
    items = [Obstacle(f"o{i}", (p[0] + rng.uniform(20.0, 60.0), p[1] + rng.uniform(-40.0, 40.0),
                                p[2] + rng.uniform(-5.0, 5.0)), (0.0, 0.0, 0.0), 0.5) for i in range(n)]
    return _obstacles(now, items)


WORLD_BUILDERS: dict[WorldFault, tuple[WorldKey, Callable[[random.Random, WorldNow], bytes]]] = {
    WorldFault.BAD_JSON: (WorldKey.TARGET, lambda r, n: _with(n)[:-r.randint(1, 10)] + b"{,"),
    WorldFault.NAN: (WorldKey.TARGET, lambda r, n: _token(n, b"NaN")),
    WorldFault.INFINITY: (WorldKey.TARGET, lambda r, n: _token(n, b"-Infinity")),
    WorldFault.BIG_1E400: (WorldKey.TARGET, lambda r, n: _token(n, b"1e400")),
    WorldFault.WRONG_TYPES: (WorldKey.TARGET, lambda r, n: _with(n, seq="1", p_ned_m={"x": 1}, t=[0.0])),
    WorldFault.MISSING_FIELD: (WorldKey.TARGET, _missing),
    WorldFault.HUGE_ARRAY: (WorldKey.TARGET, lambda r, n: _with(n, p_ned_m=[0.0] * 100_000)),
    WorldFault.LONG_ARRAY: (WorldKey.OBSTACLES, lambda r, n: _raw({"seq": n.seq, "t": n.t_s,
                                                                    "obstacles": [0] * 30_000})),
    WorldFault.DEEP_NESTING: (WorldKey.OBSTACLES, lambda r, n: b"[" * 30_000 + b"]" * 30_000),
    WorldFault.OVERSIZE: (WorldKey.TARGET, _oversize),
    WorldFault.REGRESSING_SEQ: (WorldKey.TARGET, lambda r, n: encode_target(
        max(0, n.seq - 100), n.t_s, Obstacle("target", tuple(_target_obj(n)["p_ned_m"])))),
    WorldFault.HUGE_OBSTACLE: (WorldKey.OBSTACLES, lambda r, n: _obstacles(n, [Obstacle("big", n.vehicle_ned_m,
                                                                                         (0.0, 0.0, 0.0), 1e4)])),
    WorldFault.MANY_OBSTACLES: (WorldKey.OBSTACLES, _many),
}


def world_payload(rng: random.Random, fault: WorldFault, now: WorldNow = WORLD_NOW) -> WorldCase:
    key, build = WORLD_BUILDERS[fault]
    return WorldCase(fault, key, build(rng, now))


def hostile_world(rng: random.Random, n: int, now: WorldNow = WORLD_NOW) -> Iterator[WorldCase]:
    """`n` hostile payloads of random faults in the context `now` (seq advancing by one each)."""
    faults = list(WorldFault)
    for i in range(n):
        yield world_payload(rng, rng.choice(faults), now._replace(seq=now.seq + i))
