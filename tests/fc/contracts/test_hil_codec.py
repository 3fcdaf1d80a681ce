"""fc.contracts.hil_codec against pymavlink: byte-identical frames both ways, stream framing, resync, fuzzing."""

from __future__ import annotations

import os
import random
import struct
from collections.abc import Callable, Iterator
from typing import Any

os.environ["MAVLINK20"] = "1"

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from fc.contracts import hil_codec as hc

CLASSES: dict[int, type] = {
    hc.MSG_ID_HIL_SENSOR: mavlink2.MAVLink_hil_sensor_message,
    hc.MSG_ID_HIL_GPS: mavlink2.MAVLink_hil_gps_message,
    hc.MSG_ID_HIL_STATE_QUATERNION: mavlink2.MAVLink_hil_state_quaternion_message,
    hc.MSG_ID_HIL_ACTUATOR_CONTROLS: mavlink2.MAVLink_hil_actuator_controls_message,
}
ENCODERS: dict[int, Callable[..., bytes]] = {
    hc.MSG_ID_HIL_SENSOR: hc.encode_hil_sensor,
    hc.MSG_ID_HIL_GPS: hc.encode_hil_gps,
    hc.MSG_ID_HIL_STATE_QUATERNION: hc.encode_hil_state_quaternion,
    hc.MSG_ID_HIL_ACTUATOR_CONTROLS: hc.encode_hil_actuator_controls,
}
MSG_IDS = sorted(CLASSES)
ALL_CRC_EXTRAS = {k: v.crc_extra for k, v in mavlink2.mavlink_map.items()}

INT_RANGES = {
    "uint8_t": (0, 0xFF),
    "uint16_t": (0, 0xFFFF),
    "uint32_t": (0, 0xFFFF_FFFF),
    "uint64_t": (0, 0xFFFF_FFFF_FFFF_FFFF),
    "int16_t": (-0x8000, 0x7FFF),
    "int32_t": (-0x8000_0000, 0x7FFF_FFFF),
}
SPECIAL_FLOATS = (0.0, -0.0, 1.0, -1.0, 1e-45, -1e-45, 1.2e-38, 3.4e38, -3.4e38, 1e-30, 1e30,
                  float("inf"), float("-inf"), float("nan"), 0.1, -9.80665)  # fmt: skip


def f32(x: float) -> float:
    """x rounded to float32, as it travels."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def same_float(a: float, b: float) -> bool:
    """Bit-exact equality (tells -0.0 from 0.0, NaN equals the same NaN)."""
    return struct.pack("<d", a) == struct.pack("<d", b)


def random_float(rng: random.Random) -> float:
    r = rng.random()
    if r < 0.25:
        return rng.choice(SPECIAL_FLOATS)
    if r < 0.5:  # any float32 bit pattern: subnormals, NaN payloads, huge and tiny
        return struct.unpack("<f", rng.randbytes(4))[0]
    if r < 0.75:  # a double that float32 must round
        return rng.uniform(-1e4, 1e4)
    return rng.gauss(0.0, 1.0) * 10.0 ** rng.randint(-30, 30)


def random_scalar(rng: random.Random, ftype: str) -> float | int:
    if ftype == "float":
        return random_float(rng)
    lo, hi = INT_RANGES[ftype]
    r = rng.random()
    if r < 0.2:
        return rng.choice((lo, hi, 0, 1))
    if r < 0.4:
        return rng.randint(0, min(hi, 300))
    return rng.randint(lo, hi)


def array_length(cls: type, name: str) -> int:
    """0 for a scalar field (pymavlink's array_lengths are in wire order, fieldtypes in fieldnames order)."""
    return dict(zip(cls.ordered_fieldnames, cls.array_lengths))[name]


def random_fields(rng: random.Random, msgid: int) -> dict[str, Any]:
    """Random values for every field, name -> value; often with a zeroed tail of the wire order."""
    cls = CLASSES[msgid]
    vals: dict[str, Any] = {}
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes):
        alen = array_length(cls, name)
        if alen:
            vals[name] = [random_scalar(rng, ftype) for _ in range(alen)]
        else:
            vals[name] = random_scalar(rng, ftype)
    if rng.random() < 0.4:  # exercise MAVLink 2 truncation: zero the last k fields on the wire
        wire = cls.ordered_fieldnames
        for name in wire[len(wire) - rng.randint(1, len(wire)) :]:
            v = vals[name]
            vals[name] = [0.0 if isinstance(x, float) else 0 for x in v] if isinstance(v, list) else 0 * v
    if rng.random() < 0.1:  # some arrays with a zero tail inside (actuator controls beyond 4 motors)
        for name, v in vals.items():
            if isinstance(v, list):
                k = rng.randint(0, len(v))
                vals[name] = v[:k] + [0.0] * (len(v) - k)
    return vals


def args_of(msgid: int, vals: dict[str, Any]) -> list[Any]:
    return [vals[n] for n in CLASSES[msgid].fieldnames]


def pymav(sysid: int, compid: int, seq: int = 0) -> mavlink2.MAVLink:
    mav = mavlink2.MAVLink(None, sysid, compid)
    mav.seq = seq
    mav.robust_parsing = True
    return mav


def assert_fields_equal(msgid: int, ours: tuple, theirs: list[Any] | tuple) -> None:
    """Field tuples equal, floats bit for bit, arrays elementwise."""
    names = CLASSES[msgid].fieldnames
    assert len(ours) == len(names) == len(theirs)
    for name, a, b in zip(names, ours, theirs):
        if isinstance(b, (list, tuple)):
            assert isinstance(a, tuple), name
            assert len(a) == len(b), name
            for x, y in zip(a, b):
                assert type(x) is type(y) and (same_float(x, y) if isinstance(x, float) else x == y), name
        else:
            assert type(a) is type(b), name
            assert same_float(a, b) if isinstance(a, float) else a == b, name


def rounded(vals: dict[str, Any], msgid: int) -> list[Any]:
    """The values a receiver must see: floats through float32."""
    out: list[Any] = []
    for name, ftype in zip(CLASSES[msgid].fieldnames, CLASSES[msgid].fieldtypes):
        v = vals[name]
        if ftype == "float":
            v = [f32(x) for x in v] if isinstance(v, list) else f32(v)
        out.append(v)
    return out


def pymav_values(msg: Any) -> list[Any]:
    return [getattr(msg, n) for n in msg.fieldnames]


def hil_frames(rng: random.Random, count: int) -> Iterator[tuple[int, dict[str, Any], int, int, int, bytes]]:
    """(msgid, values, seq, sysid, compid, frame bytes from our encoder)."""
    for _ in range(count):
        msgid = rng.choice(MSG_IDS)
        vals = random_fields(rng, msgid)
        seq, sysid, compid = rng.randrange(256), rng.randrange(256), rng.randrange(256)
        yield msgid, vals, seq, sysid, compid, ENCODERS[msgid](seq, sysid, compid, *args_of(msgid, vals))


def other_frame(rng: random.Random) -> bytes:
    """A non-HIL frame packed by pymavlink: HEARTBEAT or COMMAND_LONG."""
    mav = pymav(rng.randrange(256), rng.randrange(256), rng.randrange(256))
    if rng.random() < 0.5:
        msg = mavlink2.MAVLink_heartbeat_message(6, 8, rng.randrange(256), rng.randrange(2**32), 4, 3)
    else:
        msg = mavlink2.MAVLink_command_long_message(
            1, 1, 511, rng.randrange(256), *(rng.uniform(-1e6, 1e6) for _ in range(7))
        )
    return msg.pack(mav)


def chunks(rng: random.Random, data: bytes, max_len: int = 200) -> Iterator[bytes]:
    i = 0
    while i < len(data):
        k = rng.choice((1, 2, 3, rng.randint(1, 12), rng.randint(1, max_len)))
        yield data[i : i + k]
        i += k


def feed_all(parser: hc.HilStreamParser, pieces: Iterator[bytes]) -> list[hc.Frame]:
    """Feed every piece; check the buffer bound and that every byte is accounted for."""
    out: list[hc.Frame] = []
    fed = 0
    garbage0 = parser.drops["garbage_bytes"]
    buffered0 = parser.buffered
    for piece in pieces:
        out.extend(parser.feed(piece))
        fed += len(piece)
        assert parser.buffered < hc.MAX_FRAME_LEN
    delivered = sum(len(f.raw) for f in out)
    assert buffered0 + fed == delivered + parser.drops["garbage_bytes"] - garbage0 + parser.buffered
    return out


# ------------------------------------------------------------------------------------------ layout / CRC


@pytest.mark.parametrize("msgid", MSG_IDS)
def test_layout_matches_pymavlink(msgid: int) -> None:
    cls = CLASSES[msgid]
    assert cls.id == msgid
    assert hc.PAYLOAD_FORMAT[msgid] == cls.unpacker.format
    assert hc.PAYLOAD_LEN[msgid] == cls.unpacker.size
    assert hc.CRC_EXTRA[msgid] == cls.crc_extra
    assert hc.FIELDNAMES[msgid] == tuple(cls.fieldnames)
    assert msgid in hc.HIL_MSG_IDS


def test_crc_implementations_match_pymavlink_x25() -> None:
    rng = random.Random(1)
    for _ in range(3000):
        data = rng.randbytes(rng.randrange(0, 300))
        init = rng.choice((0xFFFF, rng.randrange(0x10000)))
        ref = mavlink2._x25crc_slow()
        ref.crc = init
        ref.accumulate(data)
        assert hc.mcrf4xx_hqx(data, init) == ref.crc
        assert hc.mcrf4xx(data, init) == ref.crc
    assert hc.mcrf4xx(b"123456789") == 0x6F91  # the CRC-16/MCRF4XX check value
    assert hc.CRC_BACKEND in ("fastcrc", "binascii.crc_hqx")


# ------------------------------------------------------------------------------------------ encoding


@pytest.mark.parametrize("msgid", MSG_IDS)
def test_encode_byte_identical_to_pymavlink(msgid: int) -> None:
    rng = random.Random(100 + msgid)
    truncated = 0
    for _ in range(500):
        vals = random_fields(rng, msgid)
        seq, sysid, compid = rng.randrange(256), rng.randrange(256), rng.randrange(256)
        ref = CLASSES[msgid](*args_of(msgid, vals)).pack(pymav(sysid, compid, seq))
        assert ENCODERS[msgid](seq, sysid, compid, *args_of(msgid, vals)) == ref
        truncated += ref[1] < hc.PAYLOAD_LEN[msgid]
    assert truncated > 150  # the zero-truncation path was well exercised


@pytest.mark.parametrize("msgid", MSG_IDS)
def test_encode_all_zero_payload_keeps_one_byte(msgid: int) -> None:
    cls = CLASSES[msgid]
    vals = {n: ([0.0] * array_length(cls, n) if array_length(cls, n) else 0) for n in cls.fieldnames}
    ours = ENCODERS[msgid](255, 1, 1, *args_of(msgid, vals))
    assert ours == cls(*args_of(msgid, vals)).pack(pymav(1, 1, 255))
    assert ours[1] == 1 and len(ours) == 13


def test_encode_with_crc_hqx_backend(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []

    def crc_hqx(data: bytes, crc: int) -> int:
        calls.append(len(data))
        return hc.mcrf4xx_hqx(data, crc)

    monkeypatch.setattr(hc, "_mcrf4xx", crc_hqx)
    rng = random.Random(7)
    for msgid, vals, seq, sysid, compid, frame in hil_frames(rng, 200):
        assert frame == CLASSES[msgid](*args_of(msgid, vals)).pack(pymav(sysid, compid, seq))
    frames = [f for *_, f in hil_frames(random.Random(8), 50)]
    calls.clear()
    got = hc.HilStreamParser().feed(b"".join(frames))  # the parser checks with the patched CRC too
    assert [g.raw for g in got] == frames and all(g.fields is not None for g in got)
    assert len(calls) == len(frames)


def test_seq_wraps_modulo_256() -> None:
    a = hc.encode_hil_actuator_controls(256 + 7, 1, 1, 5, [0.5] * 16, 129, 1)
    assert a == hc.encode_hil_actuator_controls(7, 1, 1, 5, [0.5] * 16, 129, 1)


def test_encode_out_of_range_raises_like_pymavlink() -> None:
    bad_sensor = [1] + [0.0] * 13 + [-1, 0]  # fields_updated is uint32
    with pytest.raises(struct.error):
        CLASSES[hc.MSG_ID_HIL_SENSOR](*bad_sensor).pack(pymav(1, 1))
    with pytest.raises(struct.error):
        hc.encode_hil_sensor(0, 1, 1, *bad_sensor)
    with pytest.raises(OverflowError):  # a double beyond float32 range
        hc.encode_hil_sensor(0, 1, 1, 1, 1e300, *([0.0] * 12), 0, 0)
    with pytest.raises(struct.error):  # controls must be exactly 16 floats
        hc.encode_hil_actuator_controls(0, 1, 1, 1, [0.0] * 4, 129, 1)
    with pytest.raises(struct.error):
        hc.encode_hil_gps(0, 256, 1, 1, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)  # sysid is uint8


# ------------------------------------------------------------------------------------------ decoding


@pytest.mark.parametrize("msgid", MSG_IDS)
def test_pymavlink_frames_parse_to_same_values(msgid: int) -> None:
    rng = random.Random(200 + msgid)
    parser = hc.HilStreamParser()
    for _ in range(500):
        vals = random_fields(rng, msgid)
        seq, sysid, compid = rng.randrange(256), rng.randrange(256), rng.randrange(256)
        frame = CLASSES[msgid](*args_of(msgid, vals)).pack(pymav(sysid, compid, seq))
        ref = pymav(0, 0).parse_buffer(frame)
        assert ref is not None and len(ref) == 1
        (got,) = parser.feed(frame)
        assert (got.msgid, got.sysid, got.compid, got.seq, got.raw) == (msgid, sysid, compid, seq, frame)
        assert got.fields is not None
        assert_fields_equal(msgid, got.fields, pymav_values(ref[0]))
        assert_fields_equal(msgid, got.fields, rounded(vals, msgid))
    assert parser.buffered == 0
    assert not any(parser.drops.values())


@pytest.mark.parametrize("msgid", MSG_IDS)
def test_our_frames_parse_with_pymavlink_to_same_values(msgid: int) -> None:
    rng = random.Random(300 + msgid)
    mav = pymav(0, 0)
    for _ in range(500):
        vals = random_fields(rng, msgid)
        seq, sysid, compid = rng.randrange(256), rng.randrange(256), rng.randrange(256)
        msgs = mav.parse_buffer(ENCODERS[msgid](seq, sysid, compid, *args_of(msgid, vals)))
        assert msgs is not None and len(msgs) == 1
        m = msgs[0]
        assert m.get_type() == CLASSES[msgid].msgname
        hdr = m.get_header()
        assert (hdr.srcSystem, hdr.srcComponent, hdr.seq, hdr.incompat_flags) == (sysid, compid, seq, 0)
        ours = [tuple(v) if isinstance(v, list) else v for v in rounded(vals, msgid)]
        assert_fields_equal(msgid, tuple(ours), pymav_values(m))
    assert mav.total_receive_errors == 0


def test_truncated_and_empty_payloads_are_zero_padded() -> None:
    body = bytes((0, 0, 0, 5, 1, 1, 107, 0, 0))  # HIL_SENSOR with payload length 0
    frame = b"\xfd" + body + struct.pack("<H", hc.mcrf4xx(body + b"\x6c"))
    (got,) = hc.HilStreamParser().feed(frame)
    assert got.fields == (0,) * 16
    (ref,) = pymav(0, 0).parse_buffer(frame)
    assert_fields_equal(hc.MSG_ID_HIL_SENSOR, got.fields, pymav_values(ref))
    q = hc.decode_payload(hc.MSG_ID_HIL_STATE_QUATERNION, struct.pack("<Qf", 9, 1.0))
    assert q == (9, (1.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)


def test_decode_payload_matches_parser_and_rejects_bad_input() -> None:
    rng = random.Random(11)
    for msgid, _vals, _seq, _s, _c, frame in hil_frames(rng, 200):
        (got,) = hc.HilStreamParser().feed(frame)
        assert_fields_equal(msgid, hc.decode_payload(msgid, frame[10:-2]), got.fields)
    with pytest.raises(ValueError):
        hc.decode_payload(hc.MSG_ID_HIL_GPS, bytes(40))
    with pytest.raises(KeyError):
        hc.decode_payload(0, b"")


def test_field_order_is_pymavlink_fieldnames() -> None:
    gps = hc.encode_hil_gps(0, 1, 1, 7, 3, 473977420, 85455940, 488000, 30, 40, 120, 100, -50, 5, 9000, 12, 2, 4500)
    (got,) = hc.HilStreamParser().feed(gps)
    assert dict(zip(hc.FIELDNAMES[hc.MSG_ID_HIL_GPS], got.fields)) == {
        "time_usec": 7, "fix_type": 3, "lat": 473977420, "lon": 85455940, "alt": 488000, "eph": 30,
        "epv": 40, "vel": 120, "vn": 100, "ve": -50, "vd": 5, "cog": 9000, "satellites_visible": 12,
        "id": 2, "yaw": 4500,
    }  # fmt: skip
    act = hc.encode_hil_actuator_controls(0, 1, 1, 99, [0.25, 0.5, 0.75, 1.0] + [0.0] * 12, 129, 1)
    (got,) = hc.HilStreamParser().feed(act)
    assert got.fields == (99, (0.25, 0.5, 0.75, 1.0) + (0.0,) * 12, 129, 1)


# ------------------------------------------------------------------------------------------ stream


def mixed_stream(rng: random.Random, count: int) -> list[tuple[bytes, tuple[int, dict[str, Any]] | None]]:
    """Frames in order: ours (with msgid, values) and pymavlink's non-HIL ones (None)."""
    items: list[tuple[bytes, tuple[int, dict[str, Any]] | None]] = []
    for msgid, vals, *_, frame in hil_frames(rng, count):
        items.append((frame, (msgid, vals)))
        if rng.random() < 0.3:
            items.append((other_frame(rng), None))
    return items


def check_recovered(got: list[hc.Frame], items: list[tuple[bytes, tuple[int, dict[str, Any]] | None]]) -> None:
    assert [g.raw for g in got] == [f for f, _ in items]
    mav = pymav(0, 0)
    for g, (_frame, meta) in zip(got, items):
        if meta is None:
            assert g.fields is None
            msgs = mav.parse_buffer(g.raw)
            assert msgs is not None and len(msgs) == 1
            assert msgs[0].get_msgId() == g.msgid and msgs[0].get_type() in ("HEARTBEAT", "COMMAND_LONG")
        else:
            msgid, vals = meta
            assert g.msgid == msgid and g.fields is not None
            assert_fields_equal(msgid, g.fields, rounded(vals, msgid))
    assert mav.total_receive_errors == 0


@pytest.mark.parametrize("extras", [None, ALL_CRC_EXTRAS], ids=["no-map", "crc-map"])
def test_stream_random_splits_with_interleaved_frames(extras: dict[int, int] | None) -> None:
    rng = random.Random(400)
    items = mixed_stream(rng, 600)
    parser = hc.HilStreamParser(extras)
    got = feed_all(parser, chunks(rng, b"".join(f for f, _ in items)))
    check_recovered(got, items)
    assert parser.buffered == 0 and not any(parser.drops.values())


def test_stream_byte_by_byte_and_whole() -> None:
    rng = random.Random(401)
    items = mixed_stream(rng, 100)
    data = b"".join(f for f, _ in items)
    check_recovered(feed_all(hc.HilStreamParser(), (data[k : k + 1] for k in range(len(data)))), items)
    check_recovered(hc.HilStreamParser().feed(data), items)


def test_feed_accepts_bytearray_and_memoryview() -> None:
    rng = random.Random(402)
    items = mixed_stream(rng, 50)
    data = b"".join(f for f, _ in items)
    parser = hc.HilStreamParser()
    got = parser.feed(bytearray(data[:777])) + parser.feed(memoryview(data)[777:])
    check_recovered(got, items)
    assert all(type(g.raw) is bytes for g in got)


def garbage(rng: random.Random, n: int, with_stx: bool) -> bytes:
    g = bytearray(rng.randbytes(n))
    for k, b in enumerate(g):
        if b in (0xFD, 0xFE) and not with_stx:
            g[k] = 0x55
    if with_stx:
        for _ in range(max(1, n // 16)):
            g[rng.randrange(n)] = rng.choice((0xFD, 0xFE))
    return bytes(g)


def test_garbage_between_frames_resyncs() -> None:
    rng = random.Random(500)
    items = mixed_stream(rng, 300)
    pieces: list[bytes] = []
    junk = 0
    for frame, _ in items:
        if rng.random() < 0.3:
            g = garbage(rng, rng.randint(1, 64), with_stx=False)
            junk += len(g)
            pieces.append(g)
        pieces.append(frame)
    parser = hc.HilStreamParser()
    check_recovered(feed_all(parser, chunks(rng, b"".join(pieces))), items)
    assert parser.drops["garbage_bytes"] == junk


def test_garbage_with_false_start_bytes_resyncs_with_crc_map() -> None:
    """With every frame CRC-checked, garbage full of 0xFD/0xFE never hides a valid frame."""
    rng = random.Random(501)
    items = mixed_stream(rng, 300)
    pieces: list[bytes] = []
    for frame, _ in items:
        if rng.random() < 0.5:
            pieces.append(garbage(rng, rng.randint(1, 300), with_stx=True))
        pieces.append(frame)
    parser = hc.HilStreamParser(ALL_CRC_EXTRAS)
    check_recovered(feed_all(parser, chunks(rng, b"".join(pieces))), items)
    assert parser.drops["garbage_bytes"] > 0 and parser.drops["mavlink1"] > 0


def test_false_start_on_hil_id_does_not_hide_next_frame() -> None:
    """A 0xFD + plausible HIL header that fails the CRC only costs one byte of resync."""
    good = hc.encode_hil_sensor(1, 1, 1, 5, *([0.5] * 13), 0x1FFF, 0)
    fake = bytes((0xFD, 30, 0, 0, 0, 1, 1, 107, 0, 0)) + b"\x11" * 4  # wants 42 bytes; good starts inside
    parser = hc.HilStreamParser()
    got = parser.feed(fake + good) + parser.feed(good)
    assert [g.raw for g in got] == [good, good]
    assert parser.drops["bad_crc"] == 1 and parser.drops["garbage_bytes"] == len(fake)


def test_bad_crc_dropped_counted_and_next_frame_recovered() -> None:
    rng = random.Random(600)
    items = mixed_stream(rng, 200)
    parser = hc.HilStreamParser()
    kept: list[tuple[bytes, tuple[int, dict[str, Any]] | None]] = []
    pieces: list[bytes] = []
    corrupted = 0
    for frame, meta in items:
        if meta is not None and rng.random() < 0.3:
            # flip a bit anywhere but the framing bytes (length, incompat flags, msgid): seq, ids,
            # compat flags, payload or CRC, so that the CRC is what catches it
            k = rng.choice([3, 4, 5, 6, *range(10, len(frame))])
            bad = bytearray(frame)
            bad[k] ^= 1 << rng.randrange(8)
            if 0xFD in bad[1:]:  # a new false start inside: covered by the garbage tests
                continue
            pieces.append(bytes(bad))
            corrupted += 1
        else:
            pieces.append(frame)
            kept.append((frame, meta))
    check_recovered(feed_all(parser, chunks(rng, b"".join(pieces))), kept)
    assert corrupted > 20
    assert parser.drops["bad_crc"] == corrupted


def test_single_bad_crc_exact_count() -> None:
    good = hc.encode_hil_actuator_controls(3, 1, 1, 77, [0.5] * 16, 129, 1)
    bad = good[:-1] + bytes((good[-1] ^ 0x01,))
    parser = hc.HilStreamParser()
    got = parser.feed(bad + good)
    assert [g.raw for g in got] == [good]
    assert parser.drops["bad_crc"] == 1
    assert parser.drops["garbage_bytes"] == len(bad)  # its start byte rejected, its body skipped


def test_overlong_hil_payload_rejected() -> None:
    body = bytes((70, 0, 0, 0, 1, 1, 107, 0, 0)) + bytes(range(70))  # HIL_SENSOR is 65 bytes at most
    frame = b"\xfd" + body + struct.pack("<H", hc.mcrf4xx(body + b"\x6c"))  # valid CRC, still refused
    good = hc.encode_hil_sensor(1, 1, 1, 5, *([0.5] * 13), 0x1FFF, 0)
    parser = hc.HilStreamParser()
    assert [g.raw for g in parser.feed(frame + good)] == [good]
    assert parser.drops["bad_length"] == 1


def test_mavlink1_frames_dropped_and_counted() -> None:
    mav = pymav(1, 1)
    v1 = mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(mav, force_mavlink1=True)
    v1_hil = CLASSES[hc.MSG_ID_HIL_SENSOR](*([1] + [0.5] * 13 + [7, 0])).pack(mav, force_mavlink1=True)
    assert v1[0] == v1_hil[0] == 0xFE
    good = hc.encode_hil_sensor(1, 1, 1, 5, *([0.5] * 13), 0x1FFF, 0)
    parser = hc.HilStreamParser()
    assert [g.raw for g in parser.feed(v1 + good + v1_hil + good)] == [good, good]
    assert parser.drops["mavlink1"] == 2


def test_bad_incompat_flags_rejected() -> None:
    good = hc.encode_hil_sensor(1, 1, 1, 5, *([0.5] * 13), 0x1FFF, 0)
    weird = good[:2] + b"\x02" + good[3:]
    parser = hc.HilStreamParser()
    assert [g.raw for g in parser.feed(weird + good)] == [good]
    assert parser.drops["bad_incompat"] == 1


def test_signed_frames_go_to_pymavlink() -> None:
    mav = pymav(1, 1)
    mav.signing.secret_key = bytes(range(32))
    mav.signing.sign_outgoing = True
    mav.signing.link_id = 1
    mav.signing.timestamp = 1000
    signed_hil = CLASSES[hc.MSG_ID_HIL_SENSOR](*([1] + [0.5] * 13 + [7, 0])).pack(mav)
    signed_hb = mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(mav)
    assert signed_hil[2] == signed_hb[2] == 1
    good = hc.encode_hil_sensor(1, 1, 1, 5, *([0.5] * 13), 0x1FFF, 0)
    for extras in (None, ALL_CRC_EXTRAS):
        parser = hc.HilStreamParser(extras)
        got = feed_all(parser, chunks(random.Random(3), signed_hil + good + signed_hb + good, 20))
        assert [g.raw for g in got] == [signed_hil, good, signed_hb, good]
        assert [g.fields is None for g in got] == [True, False, True, False]
        rx = pymav(0, 0)
        rx.signing.secret_key = bytes(range(32))
        for g in (got[0], got[2]):
            (m,) = rx.parse_buffer(g.raw)
            assert m.get_msgId() == g.msgid and m._signed


def test_crc_map_checks_and_drops_other_ids() -> None:
    hb = other_frame(random.Random(5))
    bad_hb = hb[:-1] + bytes((hb[-1] ^ 0x80,))
    unknown = bytes((0xFD, 1, 0, 0, 0, 1, 1, 0x34, 0x12, 0x00, 0, 0, 0))  # msgid 0x1234: not in the dialect
    good = hc.encode_hil_sensor(1, 1, 1, 5, *([0.5] * 13), 0x1FFF, 0)
    strict = hc.HilStreamParser(ALL_CRC_EXTRAS)
    assert [g.raw for g in strict.feed(bad_hb + unknown + hb + good)] == [hb, good]
    assert strict.drops["bad_crc"] == 1 and strict.drops["unknown_msgid"] == 1
    lenient = hc.HilStreamParser()  # without the map pymavlink judges the other ids
    assert [g.raw for g in lenient.feed(bad_hb + unknown + hb + good)] == [bad_hb, unknown, hb, good]


def test_buffer_bounded_partial_frames_and_reset() -> None:
    q = [1.0, 0.0, 0.0, 0.0]
    good = hc.encode_hil_state_quaternion(1, 1, 1, 5, q, 0.1, 0.2, 0.3, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11)
    parser = hc.HilStreamParser()
    assert parser.feed(good[:-1]) == [] and parser.buffered == len(good) - 1
    parser.reset()
    assert parser.buffered == 0
    assert parser.feed(good[-1:]) == [] and parser.drops["garbage_bytes"] == 1
    assert [g.raw for g in parser.feed(good)] == [good]
    # a header announcing a long signed frame waits for at most MAX_FRAME_LEN bytes
    long_hdr = bytes((0xFD, 255, 1, 0, 0, 1, 1, 0, 0, 0))
    assert parser.feed(long_hdr + bytes(200)) == [] and parser.buffered == 210
    assert len(parser.feed(bytes(hc.MAX_FRAME_LEN - 210))) == 1  # handed to pymavlink as it stands
    assert parser.buffered == 0


def test_drop_counters_start_at_zero() -> None:
    parser = hc.HilStreamParser()
    assert parser.drops == dict.fromkeys(hc.DROP_REASONS, 0)


# ------------------------------------------------------------------------------------------ fuzzing


@pytest.mark.parametrize("extras", [None, ALL_CRC_EXTRAS], ids=["no-map", "crc-map"])
def test_fuzz_one_megabyte_of_random_bytes(extras: dict[int, int] | None) -> None:
    rng = random.Random(700)
    data = rng.randbytes(1 << 20)
    parser = hc.HilStreamParser(extras)
    got = feed_all(parser, chunks(rng, data, 4096))
    mav = pymav(0, 0)
    for g in got:  # anything decoded from noise must be a frame pymavlink agrees with
        if g.fields is not None:
            (m,) = mav.parse_buffer(g.raw)
            assert_fields_equal(g.msgid, g.fields, pymav_values(m))
    assert parser.drops["garbage_bytes"] > 0
    # clean frames (no 0xFD inside) right after the noise are all recovered, with or without the map
    clean = [hc.encode_hil_sensor(k, 1, 1, k, *([0.5] * 13), 0x1FFF, 0) for k in range(1, 11)]
    assert all(f.count(0xFD) == 1 for f in clean)
    tail = feed_all(parser, chunks(rng, b"".join(clean) * 3))
    assert [g.raw for g in tail][-10:] == clean


@pytest.mark.parametrize("extras", [None, ALL_CRC_EXTRAS], ids=["no-map", "crc-map"])
def test_fuzz_header_shaped_noise(extras: dict[int, int] | None) -> None:
    """Noise made of plausible headers (HIL ids, lengths around the limits) reaches the deep paths."""
    rng = random.Random(750)
    ids = [*MSG_IDS, 0, 76, 0x123456, rng.randrange(1 << 24)]
    noise = bytearray()
    while len(noise) < 1 << 20:
        msgid = rng.choice(ids)
        plen = rng.choice((rng.randrange(256), rng.randrange(90), 0, 1, 81, 82))
        noise += bytes((0xFD, plen, rng.choice((0, 0, 0, 1, 2)), 0, 0, 1, 1))
        noise += (msgid & 0xFFFF).to_bytes(2, "little") + bytes((msgid >> 16,))
        noise += rng.randbytes(rng.choice((plen + 2, rng.randrange(300))))
    parser = hc.HilStreamParser(extras)
    got = feed_all(parser, chunks(rng, bytes(noise), 4096))
    mav = pymav(0, 0)
    for g in got:
        if g.fields is not None:
            (m,) = mav.parse_buffer(g.raw)
            assert_fields_equal(g.msgid, g.fields, pymav_values(m))
    for reason in ("bad_crc", "bad_length", "bad_incompat"):
        assert parser.drops[reason] > 100, reason
    clean = [hc.encode_hil_sensor(k, 1, 1, k, *([0.5] * 13), 0x1FFF, 0) for k in range(1, 11)]
    tail = feed_all(parser, chunks(rng, b"".join(clean) * 3))
    assert [g.raw for g in tail][-10:] == clean


def test_fuzz_mutated_streams() -> None:
    rng = random.Random(800)
    mav = pymav(0, 0)
    for round_ in range(150):
        items = mixed_stream(rng, 40)
        data = bytearray(b"".join(f for f, _ in items))
        for _ in range(rng.randint(1, 30)):
            op = rng.random()
            k = rng.randrange(len(data))
            if op < 0.4:
                data[k] ^= 1 << rng.randrange(8)
            elif op < 0.6:
                data[k : k] = rng.randbytes(rng.randint(1, 20))
            elif op < 0.8:
                del data[k : k + rng.randint(1, 20)]
            else:
                data[k] = rng.choice((0xFD, 0xFE, 0x00, 0xFF))
        parser = hc.HilStreamParser(ALL_CRC_EXTRAS if round_ % 2 else None)
        good = {f for f, _ in items}
        for g in feed_all(parser, chunks(rng, bytes(data))):
            if g.fields is not None and g.raw not in good:  # a corrupted frame that still passes the CRC
                (m,) = mav.parse_buffer(g.raw)
                assert_fields_equal(g.msgid, g.fields, pymav_values(m))
        assert all(isinstance(v, int) and v >= 0 for v in parser.drops.values())
    # and the parser keeps working: a clean stream after the last mutated one parses fully
    items = mixed_stream(rng, 50)
    parser = hc.HilStreamParser()
    check_recovered(feed_all(parser, chunks(rng, b"".join(f for f, _ in items))), items)


# ------------------------------------------------------------------------------------------ FastFrame (telemetry)

FAST_CLASSES = (
    mavlink2.MAVLink_attitude_message, mavlink2.MAVLink_attitude_quaternion_message,
    mavlink2.MAVLink_local_position_ned_message, mavlink2.MAVLink_global_position_int_message,
    mavlink2.MAVLink_altitude_message, mavlink2.MAVLink_hil_sensor_message,
    mavlink2.MAVLink_setup_signing_message,  # msgid 256 (> 255), a uint8 array
)  # fmt: skip


def wire_values(cls: type, rng: random.Random) -> tuple[dict[str, Any], list[Any]]:
    """Random constructor arguments (name -> value) and the same payload flattened in wire order."""
    types = dict(zip(cls.fieldnames, cls.fieldtypes))
    vals: dict[str, Any] = {}
    for name in cls.fieldnames:
        alen = array_length(cls, name)
        ftype = types[name].split("[")[0]
        zero = rng.random() < 0.3  # zero tails: MAVLink 2 truncation
        draw = [(0.0 if ftype == "float" else 0) if zero else random_scalar(rng, ftype) for _ in range(alen or 1)]
        vals[name] = draw if alen else draw[0]
    wire: list[Any] = []
    for name in cls.ordered_fieldnames:
        v = vals[name]
        wire.extend(v if isinstance(v, list) else [v])
    return vals, wire


@pytest.mark.parametrize("cls", FAST_CLASSES, ids=lambda c: c.msgname)
def test_fast_frame_byte_identical_to_pymavlink(cls: type) -> None:
    rng = random.Random(cls.id)
    fast = hc.FastFrame(cls)
    for _ in range(300):
        vals, wire = wire_values(cls, rng)
        seq, sysid, compid = rng.randrange(256), rng.randrange(256), rng.randrange(256)
        ref = cls(*(vals[n] for n in cls.fieldnames)).pack(pymav(sysid, compid, seq))
        assert fast.frame(seq, sysid, compid, *wire) == ref


def test_fast_telemetry_streams_equal_the_pymavlink_messages() -> None:
    # The gcs link's fast streams send exactly what packing its built message would
    from fc.config.tree import load_config
    from fc.contracts.types import VehicleState
    from fc.estimation.estimator import HomeOrigin
    from fc.flight.controller import FlightController
    from fc.links.udp import MavUdpLink
    from fc.mavlink.builders import FAST_STREAMS
    from fc.mavlink.server import GcsServer

    cfg = load_config()
    link = MavUdpLink("api", ("127.0.0.1", 0), ("127.0.0.1", 9), 3, onboard=True)
    try:
        gcs = GcsServer(FlightController(cfg, HomeOrigin()), [link], HomeOrigin(), 3)
        rng = random.Random(7)
        for _ in range(50):
            gcs.view.state = VehicleState(rng.uniform(0.0, 5e3), tuple(rng.uniform(-1e3, 1e3) for _ in range(3)),
                                          tuple(rng.uniform(-50.0, 50.0) for _ in range(3)), (0.6, 0.0, 0.8, 0.0),
                                          tuple(rng.uniform(-3.0, 3.0) for _ in range(3)))
            gcs.view.sensor.fields = (rng.randrange(2**63), *(rng.uniform(-2e3, 2e3) for _ in range(13)),
                                      rng.randrange(2**13), 0)
            link.mav.seq = rng.randrange(256)
            for name, fast in FAST_STREAMS.items():
                s = gcs.links[0].streams[name]
                assert s.values is not None and s.fast is fast
                ours = fast.frame(link.mav.seq, link.mav.srcSystem, link.mav.srcComponent, *s.values())
                assert ours == s.build().pack(link.mav), name
    finally:
        link.close()


def test_heartbeat_equals_pymavlink() -> None:
    rng = random.Random(11)
    for _ in range(200):
        seq, sysid, compid = rng.randrange(256), rng.randrange(1, 256), rng.randrange(256)
        vals = (rng.randrange(256), rng.randrange(256), rng.randrange(256), rng.randrange(2**32), rng.randrange(256),
                rng.randrange(256))
        ref = mavlink2.MAVLink_heartbeat_message(*vals).pack(pymav(sysid, compid, seq))
        assert hc.encode_heartbeat(seq, sysid, compid, *vals) == ref
    assert hc.encode_heartbeat(0, 1, 1, 0, 0, 0, 0, 0, 0)[1] == 1  # all-zero payload: one byte kept
