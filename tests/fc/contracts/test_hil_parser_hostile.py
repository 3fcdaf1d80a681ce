"""HilStreamParser and TruthEstimator on 10^5 seeded hostile frames: CRC-valid random payloads of every length,
integer and float extremes, mutations. Nothing raises, every byte and frame is accounted for, absurd states are
rejected with a reason and never become the state."""

import math
import random
import struct

from fc.contracts import hil_codec as hc
from fc.estimation.estimator import HomeOrigin, Reject, TruthEstimator

N_FRAMES = 100_000
HIL_IDS = sorted(hc.HIL_MSG_IDS)
INT_EXTREMES = {"B": (0, 255), "H": (0, 65535), "h": (-32768, 32767), "I": (0, 2**32 - 1),
                "i": (-(2**31), 2**31 - 1), "Q": (0, 2**64 - 1)}
FLOAT_EXTREMES = (math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e-45, 0.0, -0.0, 1.0)


def crc_frame(msgid: int, payload: bytes, seq: int) -> bytes:
    """A MAVLink 2 frame with a valid CRC around any payload (as a hostile but well-framed sender would send)."""
    head = bytes((len(payload), 0, 0, seq & 0xFF, 1, 1)) + bytes((msgid & 0xFF, (msgid >> 8) & 0xFF, msgid >> 16))
    body = head + payload
    return b"\xfd" + body + struct.pack("<H", hc.mcrf4xx(body + bytes((hc.CRC_EXTRA[msgid],))))


def extreme_payload(rng: random.Random, msgid: int) -> bytes:
    """A full-length payload whose every field is an extreme or a random value of its wire type."""
    fmt = hc.PAYLOAD_FORMAT[msgid]
    vals = []
    for count, code in _codes(fmt):
        for _ in range(count):
            if code == "f":
                vals.append(rng.choice(FLOAT_EXTREMES) if rng.random() < 0.5 else rng.uniform(-1e6, 1e6))
            else:
                lo, hi = INT_EXTREMES[code]
                vals.append(rng.choice((lo, hi)) if rng.random() < 0.5 else rng.randint(lo, hi))
    return struct.pack(fmt, *vals)


def _codes(fmt: str) -> list[tuple[int, str]]:
    out, num = [], ""
    for ch in fmt[1:]:
        if ch.isdigit():
            num += ch
        else:
            out.append((int(num or 1), ch))
            num = ""
    return out


def hostile_stream(rng: random.Random) -> bytes:
    """N_FRAMES hostile frames, back to back."""
    out = bytearray()
    for k in range(N_FRAMES):
        msgid = rng.choice(HIL_IDS)
        kind = rng.random()
        if kind < 0.4:  # every field extreme, full length
            payload = extreme_payload(rng, msgid)
        elif kind < 0.7:  # random bytes of any length up to the full one (MAVLink 2 zero-pads the rest)
            payload = rng.randbytes(rng.randint(0, hc.PAYLOAD_LEN[msgid]))
        else:  # random bytes longer than the message: dropped as bad_length
            payload = rng.randbytes(rng.randint(hc.PAYLOAD_LEN[msgid] + 1, 255))
        frame = bytearray(crc_frame(msgid, payload, k))
        if rng.random() < 0.1:  # and some mutated after the CRC
            for _ in range(rng.randint(1, 3)):
                frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
        out += frame
    return bytes(out)


def test_hostile_frames_never_raise_and_are_all_accounted_for() -> None:
    rng = random.Random(12)
    data = hostile_stream(rng)
    parser = hc.HilStreamParser()
    est = TruthEstimator(HomeOrigin())
    got = []
    i = 0
    while i < len(data):
        n = rng.randint(1, 8192)
        got.extend(parser.feed(data[i : i + n]))
        i += n
    # every byte is in exactly one of: a returned frame, the garbage count, the buffer
    assert sum(len(g.raw) for g in got) + parser.drops["garbage_bytes"] + parser.buffered == len(data)
    assert parser.drops["bad_length"] > 10_000 and parser.drops["bad_crc"] > 1000
    taken = 0
    states = [g for g in got if g.msgid == hc.MSG_ID_HIL_STATE_QUATERNION and g.fields is not None]
    assert len(states) > 10_000
    for g in states:
        before = est.state()
        if est.update_hil_fields(g.fields):
            taken += 1
            st = est.state()
            assert all(math.isfinite(x) for x in (st.t_s, *st.p_ned_m, *st.v_ned_m_s, *st.q_wxyz, *st.w_frd_rad_s))
            assert abs(math.sqrt(sum(c * c for c in st.q_wxyz)) - 1.0) < 1e-9
        else:
            assert est.state() is before  # the last good state kept
    assert taken + est.rejected_total == len(states)
    assert est.rejected[Reject.NON_FINITE] > 0 and est.rejected[Reject.NON_UNIT_QUATERNION] > 0
    # and a clean stream after all that parses fully
    clean = [hc.encode_hil_sensor(k, 1, 1, k, *([0.5] * 13), 0x1FFF, 0) for k in range(1, 11)]
    assert [g.raw for g in parser.feed(b"".join(clean))][-10:] == clean
