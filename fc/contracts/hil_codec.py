"""Fast MAVLink 2 codec for the four HIL messages of the sim <-> fc link (PX4's simulator API). Pure.

HIL_SENSOR (107), HIL_GPS (113), HIL_STATE_QUATERNION (115) and HIL_ACTUATOR_CONTROLS (93) are packed
and parsed here byte-identically to pymavlink's generated codec (same header, incompat/compat flags 0,
no signing, the MAVLink 2 truncation of trailing zero payload bytes, CRC-16/MCRF4XX with CRC_EXTRA), about
five times faster. Everything else on the same byte stream is framed and handed back raw, for
`pymavlink`'s `MAVLink.parse_buffer` (see `HilStreamParser`).

Wire layouts, CRC_EXTRA values and field orders are copied from pymavlink's generated common dialect
(`MAVLink_hil_*_message.unpacker.format`, `crc_extra`, `fieldnames`); tests/fc/contracts/test_hil_codec.py checks
them against pymavlink. Argument names and order are pymavlink's `hil_*_encode`; decoded fields come in
pymavlink's `fieldnames` order, arrays as tuples. Out-of-range values raise `struct.error` /
`OverflowError` in the `encode_*` functions as pymavlink does (`FastFrame` clamps them instead); `seq` is taken
modulo 256.
"""

from __future__ import annotations

import binascii
import math
import operator
import re
import struct
from collections.abc import Callable, Mapping, Sequence
from types import MappingProxyType
from typing import Final, NamedTuple

from fc.contracts.types import fast_tuple

# --------------------------------------------------------------------------------------------------
# CRC-16/MCRF4XX (the MAVLink "x25" checksum: poly 0x1021 reflected, init 0xFFFF, no final xor)
# --------------------------------------------------------------------------------------------------

_REV8 = bytes(int(f"{k:08b}"[::-1], 2) for k in range(256))  # bit-reversal of one byte


def mcrf4xx_hqx(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/MCRF4XX of `data` continuing from `crc`, via the C `binascii.crc_hqx`.

    crc_hqx is the non-reflected CCITT CRC (poly 0x1021); MCRF4XX is the same polynomial with reflected
    input and output, so it equals crc_hqx over the bit-reversed bytes, with the register bit-reversed
    going in and coming out. Checked against pymavlink's x25crc on random input in the tests.
    """
    r = _REV8
    c = binascii.crc_hqx(data.translate(r), (r[crc & 0xFF] << 8) | r[crc >> 8])
    return (r[c & 0xFF] << 8) | r[c >> 8]


_mcrf4xx: Callable[[bytes, int], int]
try:  # recent pymavlink depends on fastcrc (Rust, its own x25 backend): ~3x faster than crc_hqx
    import fastcrc.crc16

    _mcrf4xx = fastcrc.crc16.mcrf4xx
except ImportError:  # pragma: no cover - depends on the environment
    _mcrf4xx = mcrf4xx_hqx

CRC_BACKEND = "fastcrc" if _mcrf4xx is not mcrf4xx_hqx else "binascii.crc_hqx"


def mcrf4xx(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/MCRF4XX of `data` continuing from `crc` (the backend the codec uses)."""
    return _mcrf4xx(data, crc)


# --------------------------------------------------------------------------------------------------
# Message layouts (MAVLink wire order: fields sorted by type size, extensions appended as declared)
# --------------------------------------------------------------------------------------------------

MSG_ID_HIL_ACTUATOR_CONTROLS: Final = 93
MSG_ID_HIL_SENSOR: Final = 107
MSG_ID_HIL_GPS: Final = 113
MSG_ID_HIL_STATE_QUATERNION: Final = 115
HIL_MSG_IDS = frozenset(
    (MSG_ID_HIL_ACTUATOR_CONTROLS, MSG_ID_HIL_SENSOR, MSG_ID_HIL_GPS, MSG_ID_HIL_STATE_QUATERNION)
)

CRC_EXTRA: Mapping[int, int] = MappingProxyType({
    MSG_ID_HIL_ACTUATOR_CONTROLS: 47,
    MSG_ID_HIL_SENSOR: 108,
    MSG_ID_HIL_GPS: 124,
    MSG_ID_HIL_STATE_QUATERNION: 4,
})

# Payload formats, exactly pymavlink's `unpacker.format`.
PAYLOAD_FORMAT: Mapping[int, str] = MappingProxyType({
    MSG_ID_HIL_ACTUATOR_CONTROLS: "<QQ16fB",  # time_usec, flags, controls[16], mode
    MSG_ID_HIL_SENSOR: "<QfffffffffffffIB",  # fieldnames order; `id` is an extension
    MSG_ID_HIL_GPS: "<QiiiHHHhhhHBBBH",  # time_usec..cog, fix_type, satellites_visible | id, yaw ext.
    MSG_ID_HIL_STATE_QUATERNION: "<Q4ffffiiihhhHHhhh",
})

FIELDNAMES: Mapping[int, tuple[str, ...]] = MappingProxyType({
    MSG_ID_HIL_ACTUATOR_CONTROLS: ("time_usec", "controls", "mode", "flags"),
    MSG_ID_HIL_SENSOR: (
        "time_usec", "xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro", "xmag", "ymag", "zmag",
        "abs_pressure", "diff_pressure", "pressure_alt", "temperature", "fields_updated", "id",
    ),
    MSG_ID_HIL_GPS: (
        "time_usec", "fix_type", "lat", "lon", "alt", "eph", "epv", "vel", "vn", "ve", "vd", "cog",
        "satellites_visible", "id", "yaw",
    ),
    MSG_ID_HIL_STATE_QUATERNION: (
        "time_usec", "attitude_quaternion", "rollspeed", "pitchspeed", "yawspeed", "lat", "lon", "alt",
        "vx", "vy", "vz", "ind_airspeed", "true_airspeed", "xacc", "yacc", "zacc",
    ),
})  # fmt: skip

_PAYLOAD = {k: struct.Struct(f) for k, f in PAYLOAD_FORMAT.items()}
PAYLOAD_LEN: Mapping[int, int] = MappingProxyType({k: s.size for k, s in _PAYLOAD.items()})  # untruncated

# Header after the 0xFD start byte (len, incompat, compat, seq, sysid, compid, msgid low 16, msgid high 8)
# fused with the payload: one pack per frame.
_HDR = "<BBBBBBHB"
_BODY_ACT = struct.Struct(_HDR + PAYLOAD_FORMAT[MSG_ID_HIL_ACTUATOR_CONTROLS][1:])
_BODY_SENSOR = struct.Struct(_HDR + PAYLOAD_FORMAT[MSG_ID_HIL_SENSOR][1:])
_BODY_GPS = struct.Struct(_HDR + PAYLOAD_FORMAT[MSG_ID_HIL_GPS][1:])
_BODY_STATE = struct.Struct(_HDR + PAYLOAD_FORMAT[MSG_ID_HIL_STATE_QUATERNION][1:])
_LEN_BYTE = tuple(bytes((k,)) for k in range(256))
_EXTRA_ACT = bytes((CRC_EXTRA[MSG_ID_HIL_ACTUATOR_CONTROLS],))
_EXTRA_SENSOR = bytes((CRC_EXTRA[MSG_ID_HIL_SENSOR],))
_EXTRA_GPS = bytes((CRC_EXTRA[MSG_ID_HIL_GPS],))
_EXTRA_STATE = bytes((CRC_EXTRA[MSG_ID_HIL_STATE_QUATERNION],))
_BODY_HEARTBEAT = struct.Struct(_HDR + "IBBBBB")  # custom_mode, type, autopilot, base_mode, system_status, version
_EXTRA_HEARTBEAT = bytes((50,))  # HEARTBEAT's CRC_EXTRA
_CRC = struct.Struct("<H")
_STX = b"\xfd"
_STX_V1 = b"\xfe"
HEADER_LEN = 10  # MAVLink 2 header incl. the start byte
SIGNATURE_LEN = 13
MAX_FRAME_LEN = HEADER_LEN + 255 + 2 + SIGNATURE_LEN  # 280: the parser never buffers more than this


# --------------------------------------------------------------------------------------------------
# Encoders
# --------------------------------------------------------------------------------------------------


def _frame(body: bytes, extra: bytes) -> bytes:
    """Start byte + header/payload + CRC; MAVLink 2 drops trailing zero payload bytes (keeping one)."""
    if body[-1] == 0:
        s = body.rstrip(b"\x00")
        n = len(s) - 9
        body = _LEN_BYTE[n] + s[1:] if n > 0 else _LEN_BYTE[1] + body[1:10]
    return _STX + body + _CRC.pack(_mcrf4xx(body + extra, 0xFFFF))


# --------------------------------------------------------------------------------------------------
# Wire ranges: what each payload slot can carry, from pymavlink's field types
# --------------------------------------------------------------------------------------------------

FLOAT32_MAX: Final[float] = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]  # the largest finite float32
_INT_TYPE = re.compile(r"(u?)int(8|16|32|64)_t")
OPAQUE: Final = (0, -1)  # a char array (one bytes value on the wire): passed through as it is

# One payload slot: (lo, hi) of an integer type (OPAQUE for a char array), or None for a float / double slot.
WireSlot = tuple[int, int] | None


def type_range(ftype: str) -> WireSlot:
    """The (lo, hi) of a MAVLink integer type name ('int32_t', 'uint16_t', ...); None for float and double."""
    m = _INT_TYPE.fullmatch(ftype)
    if m is not None:
        bits = int(m.group(2))
        return (0, (1 << bits) - 1) if m.group(1) else (-(1 << (bits - 1)), (1 << (bits - 1)) - 1)
    if ftype == "char":
        return (-128, 127)
    return None


def wire_slots(cls: type) -> tuple[WireSlot, ...]:
    """Each payload slot of a pymavlink message class in wire order (arrays flattened, a char array one slot),
    read from the class's `fieldnames` and `fieldtypes` (fieldnames order), `ordered_fieldnames` and
    `array_lengths` (wire order): (lo, hi) for an integer, None for a float."""
    names: list[str] = cls.fieldnames  # type: ignore[attr-defined]
    types: list[str] = cls.fieldtypes  # type: ignore[attr-defined]  # fieldnames order
    ordered: list[str] = cls.ordered_fieldnames  # type: ignore[attr-defined]  # wire order
    lengths: list[int] = cls.array_lengths  # type: ignore[attr-defined]  # wire order
    type_of = dict(zip(names, types, strict=True))
    out: list[WireSlot] = []
    for name, k in zip(ordered, lengths, strict=True):
        ftype = type_of[name]
        if ftype == "char" and k:
            out.append(OPAQUE)
        else:
            out.extend([type_range(ftype)] * max(k, 1))
    return tuple(out)


def clamp_value(x: object, slot: WireSlot, is_float32: bool) -> object:
    """One payload value made packable, never raising: an integer slot takes the nearest integer in range (NaN: 0,
    +-Inf: the range's end, a bool or non-number: 0); a float32 slot keeps NaN and +-Inf and clamps a finite value
    to +-FLOAT32_MAX (a double slot takes any float). Values already fine come back as they are."""
    if slot is None:
        f = float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else math.nan
        if is_float32 and math.isfinite(f) and abs(f) > FLOAT32_MAX:
            return math.copysign(FLOAT32_MAX, f)
        return x if type(x) is float else f
    lo, hi = slot
    if lo > hi:  # OPAQUE
        return x
    if type(x) is not int:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            return 0
        if math.isnan(x):
            return 0
        if not math.isfinite(x):
            return hi if x > 0 else lo
        x = round(x)
    return lo if x < lo else hi if x > hi else x


class FastFrame:
    """Byte-identical MAVLink 2 packing (unsigned) of one pymavlink message class from its payload values.

    `cls` is a generated pymavlink message class (e.g. `MAVLink_attitude_message`); `frame(seq, sysid,
    compid, *values)` takes the payload in wire order (`cls.ordered_fieldnames`, arrays flattened), as
    `cls.unpacker.pack` does, and returns what `cls(...).pack(mav)` would with mav.seq = seq, about five
    times faster: no message object, one pack for header and payload. A payload that does not pack (a value
    beyond its wire type) is packed clamped (`clamp`) instead of raising; values that pack cost nothing more.
    """

    __slots__ = ("_body", "_extra", "_f32", "_hi", "_len", "_lo", "_slots", "clamped", "msgid")

    def __init__(self, cls: type) -> None:
        unpacker: struct.Struct = cls.unpacker  # type: ignore[attr-defined]
        fmt = unpacker.format
        self._body = struct.Struct(_HDR + fmt[1:])
        crc_extra: int = cls.crc_extra  # type: ignore[attr-defined]
        self._extra = bytes((crc_extra,))
        msgid: int = cls.id  # type: ignore[attr-defined]
        self.msgid = msgid
        self._lo = msgid & 0xFFFF
        self._hi = msgid >> 16
        self._len = unpacker.size
        self._slots = wire_slots(cls)
        self._f32 = _float32_slots(fmt)
        self.clamped = 0  # payloads that had to be clamped to pack

    def frame(self, seq: int, sysid: int, compid: int, *values: object) -> bytes:
        try:
            body = self._body.pack(self._len, 0, 0, seq & 0xFF, sysid, compid, self._lo, self._hi, *values)
        except (struct.error, OverflowError, TypeError, ValueError):
            body = self._body.pack(self._len, 0, 0, seq & 0xFF, sysid, compid, self._lo, self._hi,
                                   *self.clamp(values))
        return _frame(body, self._extra)

    def clamp(self, values: Sequence[object]) -> tuple[object, ...]:
        """The payload made packable slot by slot (`clamp_value`); counted in `clamped`. Wrong length: ValueError."""
        slots = self._slots
        if len(values) != len(slots):
            raise ValueError(f"msgid {self.msgid}: {len(values)} payload values for {len(slots)} slots")
        self.clamped += 1
        f32 = self._f32
        return tuple(clamp_value(x, slots[k], f32[k]) for k, x in enumerate(values))

    def checked(self, values: Sequence[object]) -> tuple[object, ...]:
        """`values` as they are if they pack, else clamped: for building a pymavlink message that must pack."""
        try:
            self._body.pack(self._len, 0, 0, 0, 0, 0, self._lo, self._hi, *values)
        except (struct.error, OverflowError, TypeError, ValueError):
            return self.clamp(values)
        return tuple(values)


def _float32_slots(fmt: str) -> tuple[bool, ...]:
    """Per payload slot of a struct format (MAVLink's: '<' then counts and codes), whether it is a float32."""
    out: list[bool] = []
    pairs: list[tuple[str, str]] = re.findall(r"(\d*)([a-zA-Z?])", fmt)
    for count, code in pairs:
        out.extend([code == "f"] * (int(count) if count and code != "s" else 1))
    return tuple(out)


def encode_hil_sensor(
    seq: int, sysid: int, compid: int, time_usec: int,
    xacc: float, yacc: float, zacc: float, xgyro: float, ygyro: float, zgyro: float,
    xmag: float, ymag: float, zmag: float, abs_pressure: float, diff_pressure: float,
    pressure_alt: float, temperature: float, fields_updated: int, id: int = 0,
) -> bytes:  # fmt: skip
    """One HIL_SENSOR (107) MAVLink 2 frame, byte-identical to pymavlink's `pack`."""
    body = _BODY_SENSOR.pack(
        65, 0, 0, seq & 0xFF, sysid, compid, MSG_ID_HIL_SENSOR, 0, time_usec, xacc, yacc, zacc, xgyro, ygyro, zgyro,
        xmag, ymag, zmag, abs_pressure, diff_pressure, pressure_alt, temperature, fields_updated, id,
    )  # fmt: skip
    return _frame(body, _EXTRA_SENSOR)


def encode_hil_gps(
    seq: int, sysid: int, compid: int, time_usec: int, fix_type: int, lat: int, lon: int, alt: int,
    eph: int, epv: int, vel: int, vn: int, ve: int, vd: int, cog: int, satellites_visible: int,
    id: int = 0, yaw: int = 0,
) -> bytes:  # fmt: skip
    """One HIL_GPS (113) MAVLink 2 frame, byte-identical to pymavlink's `pack`."""
    body = _BODY_GPS.pack(
        39, 0, 0, seq & 0xFF, sysid, compid, MSG_ID_HIL_GPS, 0, time_usec, lat, lon, alt, eph, epv, vel, vn, ve, vd,
        cog, fix_type, satellites_visible, id, yaw,
    )  # fmt: skip
    return _frame(body, _EXTRA_GPS)


def encode_hil_state_quaternion(
    seq: int, sysid: int, compid: int, time_usec: int, attitude_quaternion: Sequence[float],
    rollspeed: float, pitchspeed: float, yawspeed: float, lat: int, lon: int, alt: int,
    vx: int, vy: int, vz: int, ind_airspeed: int, true_airspeed: int, xacc: int, yacc: int, zacc: int,
) -> bytes:  # fmt: skip
    """One HIL_STATE_QUATERNION (115) MAVLink 2 frame, byte-identical to pymavlink's `pack`.

    `attitude_quaternion` is [w, x, y, z] (exactly 4 values, else `struct.error`).
    """
    body = _BODY_STATE.pack(
        64, 0, 0, seq & 0xFF, sysid, compid, MSG_ID_HIL_STATE_QUATERNION, 0, time_usec, *attitude_quaternion, rollspeed,
        pitchspeed, yawspeed, lat, lon, alt, vx, vy, vz, ind_airspeed, true_airspeed, xacc, yacc, zacc,
    )  # fmt: skip
    return _frame(body, _EXTRA_STATE)


def encode_heartbeat(
    seq: int, sysid: int, compid: int, type: int, autopilot: int, base_mode: int, custom_mode: int,
    system_status: int, mavlink_version: int = 3,
) -> bytes:  # fmt: skip
    """One HEARTBEAT (0) MAVLink 2 frame, byte-identical to pymavlink's `pack` (the fc greets the sim with one)."""
    body = _BODY_HEARTBEAT.pack(9, 0, 0, seq & 0xFF, sysid, compid, 0, 0, custom_mode, type, autopilot, base_mode,
                                system_status, mavlink_version)
    return _frame(body, _EXTRA_HEARTBEAT)


def encode_hil_actuator_controls(
    seq: int, sysid: int, compid: int, time_usec: int, controls: Sequence[float], mode: int, flags: int
) -> bytes:
    """One HIL_ACTUATOR_CONTROLS (93) MAVLink 2 frame, byte-identical to pymavlink's `pack`.

    `controls` holds exactly 16 values (else `struct.error`).
    """
    body = _BODY_ACT.pack(81, 0, 0, seq & 0xFF, sysid, compid, MSG_ID_HIL_ACTUATOR_CONTROLS, 0, time_usec, flags,
                          *controls, mode)
    return _frame(body, _EXTRA_ACT)


# --------------------------------------------------------------------------------------------------
# Payload decoding
# --------------------------------------------------------------------------------------------------


# Wire order (ordered_fieldnames, arrays flattened) -> fieldnames order, arrays as tuples; in C.
# HIL_ACTUATOR_CONTROLS wire: time_usec, flags, controls[16], mode
_reorder_act = operator.itemgetter(0, slice(2, 18), 18, 1)
# HIL_STATE_QUATERNION wire: time_usec, attitude_quaternion[4], rollspeed, ... (same order otherwise)
_reorder_state = operator.itemgetter(0, slice(1, 5), *range(5, 19))
# HIL_GPS: fix_type is 12th on the wire, 2nd in fieldnames
_reorder_gps = operator.itemgetter(0, 11, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 13, 14)

_Reorder = Callable[[tuple], tuple]
_UnpackFrom = Callable[[bytes, int], tuple]
_Spec = tuple[int, bytes, _UnpackFrom, tuple[bytes, ...], "_Reorder | None"]

# msgid -> (full payload length, CRC_EXTRA byte, payload unpack_from, zero padding by payload length
# (pad[k] = full - k zero bytes), wire order -> fieldnames order or None)
_SPECS: dict[int, _Spec] = {
    k: (_PAYLOAD[k].size, bytes((CRC_EXTRA[k],)), _PAYLOAD[k].unpack_from,
        tuple(bytes(_PAYLOAD[k].size - j) for j in range(_PAYLOAD[k].size + 1)), r)
    for k, r in (
        (MSG_ID_HIL_ACTUATOR_CONTROLS, _reorder_act),
        (MSG_ID_HIL_SENSOR, None),
        (MSG_ID_HIL_GPS, _reorder_gps),
        (MSG_ID_HIL_STATE_QUATERNION, _reorder_state),
    )
}  # fmt: skip


def decode_payload(msgid: int, payload: bytes) -> tuple:
    """Fields (fieldnames order) of one HIL payload, zero-padded if truncated (as MAVLink 2 receivers do).

    KeyError for a non-HIL id, ValueError for a payload longer than the message.
    """
    full, _, unpack_from, pad, reorder = _SPECS[msgid]
    plen = len(payload)
    if plen > full:
        raise ValueError(f"payload of {plen} bytes exceeds {full} for msgid {msgid}")
    t = unpack_from(bytes(payload) + pad[plen], 0)
    return t if reorder is None else reorder(t)


# --------------------------------------------------------------------------------------------------
# Stream parser
# --------------------------------------------------------------------------------------------------


class Frame(NamedTuple):
    """One frame off the stream.

    `fields` is the decoded field tuple (fieldnames order) of an unsigned HIL frame with a good CRC, or
    None for a frame to hand to pymavlink (`MAVLink.parse_buffer(frame.raw)`): any other message id, or a
    signed frame. `raw` is the complete frame as received (start byte to CRC, plus signature if any).
    """

    msgid: int
    sysid: int
    compid: int
    seq: int
    fields: tuple | None
    raw: bytes


DROP_REASONS = (
    "garbage_bytes",  # bytes in no returned frame: skipped, or rejected start bytes (unit: bytes)
    "mavlink1",  # 0xFE (MAVLink 1) start bytes among them: MAVLink 1 is not spoken on this link
    "bad_incompat",  # incompat_flags other than 0 or 1 (signed)
    "bad_length",  # HIL message whose declared payload length exceeds its full length
    "bad_crc",  # CRC mismatch for a message whose CRC_EXTRA is known
    "unknown_msgid",  # only with `crc_extras`: message id neither HIL nor in the map
)


class HilStreamParser:
    """Incremental MAVLink 2 framer/decoder for a TCP byte stream; HIL messages fast, the rest raw.

    `feed(data)` takes bytes as they come off the socket (frames split anywhere, several per read) and
    returns the complete frames found, in stream order. HIL frames (ids 93, 107, 113, 115) are length-
    and CRC-checked and decoded; a bad one is dropped, counted in `drops`, and scanning resumes one byte
    after its start byte, so a valid frame hidden behind a false start is still found. Other frames come
    back with `fields=None` for pymavlink; their CRC is checked here only if `crc_extras` (msgid ->
    CRC_EXTRA, e.g. `{k: v.crc_extra for k, v in mavlink_map.items()}` of a pymavlink dialect) is given,
    and then ids in neither table are dropped at once instead of waiting for their declared length.
    Without it pymavlink does that check. MAVLink 1 frames are skipped as garbage (and counted).

    Never raises on any bytes-like input. Between calls at most one incomplete frame is buffered
    (< MAX_FRAME_LEN bytes). Every byte fed ends up in exactly one of: a returned frame's `raw`,
    `drops["garbage_bytes"]`, or the buffer (`buffered`). Not thread-safe; one parser per connection.
    """

    __slots__ = ("_buf", "_extras", "drops")

    def __init__(self, crc_extras: Mapping[int, int] | None = None) -> None:
        self._buf = b""
        self._extras: dict[int, bytes] | None = (
            None if crc_extras is None else {int(k): bytes((int(v) & 0xFF,)) for k, v in crc_extras.items()}
        )
        self.drops: dict[str, int] = dict.fromkeys(DROP_REASONS, 0)

    @property
    def buffered(self) -> int:
        """Bytes held back waiting for the rest of a frame."""
        return len(self._buf)

    def reset(self) -> None:
        """Forget buffered bytes (e.g. on reconnect); counters are kept."""
        self._buf = b""

    def feed(self, data: bytes | bytearray | memoryview) -> list[Frame]:
        """Append `data` to the stream; return the complete frames now available, in order."""
        # Every name below is typed precisely: compiled (fc.platform.accel), this loop then runs on native ints.
        buf: bytes = self._buf + data  # `b"" + data` is data itself when data is bytes
        n = len(buf)
        out: list[Frame] = []
        specs = _SPECS
        crc = _mcrf4xx
        new = fast_tuple  # a Frame without the namedtuple's Python __new__
        i = 0
        while i < n:
            if buf[i] != 0xFD:
                j = buf.find(_STX, i)
                if j < 0:
                    j = n
                self._drop_garbage(buf, i, j)
                i = j
                continue
            if n - i < 10:  # HEADER_LEN
                break
            plen = buf[i + 1]
            inc = buf[i + 2]
            msgid = buf[i + 7] | (buf[i + 8] << 8) | (buf[i + 9] << 16)
            spec = specs.get(msgid)
            if spec is not None and not inc:  # the fast path: an unsigned HIL frame
                full, extra, unpack_from, pad, reorder = spec
                if plen > full:
                    self._reject("bad_length")
                    i += 1
                    continue
                c = i + 10 + plen
                if c + 2 > n:
                    break
                d = buf[i + 1 : c]  # header after the start byte + payload: what the CRC covers
                if crc(d + extra, 0xFFFF) != buf[c] | (buf[c + 1] << 8):
                    self._reject("bad_crc")
                    i += 1
                    continue
                if plen == full:
                    fields = unpack_from(buf, i + 10)
                else:  # MAVLink 2 truncated the trailing zeros: pad them back
                    fields = unpack_from(d + pad[plen], 9)
                if reorder is not None:
                    fields = reorder(fields)
                out.append(new(Frame, (msgid, buf[i + 5], buf[i + 6], buf[i + 4], fields, buf[i : c + 2])))
                i = c + 2
                continue
            end = self._fallback_end(buf, i, n, plen, inc, msgid, spec)
            if end < 0:  # rejected: resynchronise on the next start byte
                i += 1
                continue
            if end > n:
                break
            out.append(new(Frame, (msgid, buf[i + 5], buf[i + 6], buf[i + 4], None, buf[i:end])))
            i = end
        self._buf = buf[i:] if i < n else b""
        return out

    def _fallback_end(self, buf: bytes, i: int, n: int, plen: int, inc: int, msgid: int, spec: _Spec | None) -> int:
        """End offset of a frame for pymavlink starting at i (> n: wait for more), or -1 if rejected."""
        if inc > 1:
            return self._reject("bad_incompat")
        if spec is not None:  # a signed HIL frame
            if plen > spec[0]:
                return self._reject("bad_length")
            extra: bytes | None = spec[1]
        elif self._extras is not None:
            extra = self._extras.get(msgid)
            if extra is None:
                return self._reject("unknown_msgid")
        else:
            extra = None
        end = i + 12 + plen + (SIGNATURE_LEN if inc else 0)
        if end > n or extra is None:
            return end
        c = i + 10 + plen
        if _mcrf4xx(buf[i + 1 : c] + extra, 0xFFFF) != buf[c] | (buf[c + 1] << 8):
            return self._reject("bad_crc")
        return end

    def _reject(self, reason: str) -> int:
        """Count a false start: its reason, and its start byte as garbage. Returns -1."""
        self.drops[reason] += 1
        self.drops["garbage_bytes"] += 1
        return -1

    def _drop_garbage(self, buf: bytes, i: int, j: int) -> None:
        self.drops["garbage_bytes"] += j - i
        v1 = buf.count(_STX_V1, i, j)
        if v1:
            self.drops["mavlink1"] += v1
