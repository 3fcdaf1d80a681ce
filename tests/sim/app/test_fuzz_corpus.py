"""The hostile-input corpus (sim/app/fuzz/corpus.py): deterministic per seed, and each generator and mutator
makes what it says."""

import json
import math
import random

import pytest

from fc.config.params import PARAMS
from fc.contracts.mav import mav
from fc.contracts.world_codec import MAX_PAYLOAD_BYTES, Drop, decode_obstacles, decode_target
from fc.mavlink.routing import HANDLED
from sim.app.fuzz import corpus as c

KEY = bytes(range(32))


def frames():
    return c.valid_frames(c.Packer(255, 190))


def bits_differing(a: bytes, b: bytes) -> int:
    return sum(bin(x ^ y).count("1") for x, y in zip(a, b, strict=True))


def decoded(data: bytes, key: bytes | None = None):
    return [m for m in c.parse_frames(data, key) if m.get_type() != "BAD_DATA"]


def test_the_same_seed_gives_the_same_bytes_and_another_seed_others():
    def run(seed):
        rng = random.Random(seed)
        return (list(c.random_datagrams(rng, 50)), list(c.mutated_frames(rng, frames(), 200)),
                list(c.hostile_hil(rng, 30, 10_000)), list(c.hostile_world(rng, 20)))

    assert run(3) == run(3)
    assert run(3) != run(4)


def test_random_datagrams_have_lengths_1_to_300_and_both_magic_starts():
    grams = list(c.random_datagrams(random.Random(1), 3000))
    assert all(1 <= len(g) <= 300 for g in grams)
    assert min(map(len, grams)) < 10 and max(map(len, grams)) > 290
    starts = [g[0] for g in grams]
    assert starts.count(mav.PROTOCOL_MARKER_V2) > 800 and starts.count(mav.PROTOCOL_MARKER_V1) > 800


def test_valid_frames_cover_every_handled_message_and_decode_from_the_configured_source():
    packer = c.Packer(42, 77)
    msgs = [decoded(f) for f in c.valid_frames(packer)]
    assert all(len(m) == 1 for m in msgs)
    assert {m[0].get_type() for m in msgs} == HANDLED
    assert {(m[0].get_srcSystem(), m[0].get_srcComponent()) for m in msgs} == {(42, 77)}
    commands = {m[0].command for m in msgs if m[0].get_type() in ("COMMAND_LONG", "COMMAND_INT")}
    assert commands == set(c.supported_commands())


def test_signed_frames_verify_with_the_key_only():
    frame = c.Packer(255, 190, key=KEY).pack(c.valid_messages()[1])
    assert frame[2] & mav.MAVLINK_IFLAG_SIGNED
    [ok] = decoded(frame, KEY)
    assert ok._signed and ok.get_type() == "COMMAND_LONG"
    assert decoded(frame, bytes(32)) == []


@pytest.mark.parametrize("kind, n_bits", [(c.MutatorKind.BIT_FLIP_1, 1), (c.MutatorKind.BIT_FLIP_3, 3)])
def test_bit_flips_flip_exactly_that_many_bits(kind, n_bits):
    rng = random.Random(5)
    for f in frames():
        assert bits_differing(f, c.mutate(rng, f, kind)) == n_bits


def test_random_byte_changes_exactly_one_byte():
    rng = random.Random(6)
    for f in frames():
        out = c.mutate(rng, f, c.MutatorKind.RANDOM_BYTE)
        assert len(out) == len(f) and sum(x != y for x, y in zip(f, out, strict=True)) == 1


def test_truncate_keeps_a_proper_prefix_and_delete_insert_change_the_length():
    rng = random.Random(7)
    for f in frames():
        t = c.mutate(rng, f, c.MutatorKind.TRUNCATE)
        assert 1 <= len(t) < len(f) and f.startswith(t)
        d = c.mutate(rng, f, c.MutatorKind.DELETE)
        assert len(f) - 4 <= len(d) < len(f)
        i = c.mutate(rng, f, c.MutatorKind.INSERT)
        assert len(f) < len(i) <= len(f) + 8


def test_extended_frames_have_a_valid_crc_and_pymavlink_decodes_them_over_long():
    rng = random.Random(8)
    for f in frames():
        out = c.mutate(rng, f, c.MutatorKind.EXTEND_CRC)
        [orig], [ext] = decoded(f), decoded(out)
        size = type(orig).unpacker.size
        assert len(out) - out[1] == len(f) - f[1]  # same framing, longer payload
        assert 1 <= out[1] - size <= c.MAX_EXTEND
        assert ext.get_type() == orig.get_type() and ext.get_crc() == int.from_bytes(out[-2:], "little")
        assert len(ext.get_payload()) > size
        assert str(ext.to_dict()) == str(orig.to_dict())  # the defined fields are intact (NaN included)


def test_extend_drops_the_signature_and_stays_crc_valid():
    f = c.Packer(255, 190, key=KEY).pack(c.valid_messages()[1])
    out = c.mutate(random.Random(1), f, c.MutatorKind.EXTEND_CRC)
    assert not out[2] & mav.MAVLINK_IFLAG_SIGNED
    assert [m.get_type() for m in decoded(out)] == ["COMMAND_LONG"]


def test_length_and_msgid_corruption_touch_only_their_header_bytes():
    rng = random.Random(9)
    for f in frames():
        ln = c.mutate(rng, f, c.MutatorKind.CORRUPT_LENGTH)
        assert ln[1] != f[1] and ln[:1] + ln[2:] == f[:1] + f[2:]
        mi = c.mutate(rng, f, c.MutatorKind.CORRUPT_MSGID)
        changed = [i for i, (x, y) in enumerate(zip(f, mi, strict=True)) if x != y]
        assert len(changed) == 1 and changed[0] in (7, 8, 9)
        assert c.msgid_of(mi) != c.msgid_of(f)


def test_mavlink1_reencoding_is_the_same_message_as_mavlink_1():
    rng = random.Random(10)
    for f in frames():
        [orig] = decoded(f)
        out = c.mutate(rng, f, c.MutatorKind.MAVLINK1)
        if orig.get_msgId() > 255:
            assert out == f
            continue
        [v1] = decoded(out)
        assert out[0] == mav.PROTOCOL_MARKER_V1 and v1.get_type() == orig.get_type()
        assert v1.get_srcSystem() == 255 and v1.get_seq() == orig.get_seq()


def test_the_255_header_fragment_claims_255_bytes_and_carries_at_most_20():
    rng = random.Random(11)
    for f in frames():
        out = c.mutate(rng, f, c.MutatorKind.HEADER_255)
        assert out[1] == 255 and out[0] == f[0] and len(out) <= c.header_len(f) + 20
        assert decoded(out) == []


def test_mutated_frames_use_every_kind_and_only_the_kinds_asked_for():
    got = {k for k, _ in c.mutated_frames(random.Random(2), frames(), 500)}
    assert got == set(c.MutatorKind)
    only = {k for k, _ in c.mutated_frames(random.Random(2), frames(), 50, kinds=[c.MutatorKind.TRUNCATE])}
    assert only == {c.MutatorKind.TRUNCATE}


def test_the_command_sweep_covers_every_command_slot_value_and_encoding():
    cases = list(c.command_sweep())
    values = [x for x in cases if x.fault is c.SweepFault.VALUE]
    for cmd in c.supported_commands():
        for slot in range(1, 8):
            longs = {x.value for x in values if (x.command, x.slot, x.encoding) == (cmd, slot, c.Encoding.LONG)}
            ints = {x.value for x in values if (x.command, x.slot, x.encoding) == (cmd, slot, c.Encoding.INT)}
            assert longs == set(c.BadValue)
            assert ints == (set(c.BAD_INTS) if slot in (5, 6) else set(c.BadValue))
    nan = next(x for x in values if x.value is c.BadValue.NAN and x.slot == 1 and x.encoding is c.Encoding.LONG)
    assert math.isnan(nan.msg.param1) and nan.msg.get_type() == "COMMAND_LONG"
    big_x = next(x for x in values if x.slot == 5 and x.encoding is c.Encoding.INT and x.value is c.BadValue.POS_HUGE)
    assert big_x.msg.x == c.INT32_MAX
    frames_ = [x for x in cases if x.fault is c.SweepFault.WRONG_FRAME]
    assert len(frames_) == len(c.supported_commands()) and all(x.msg.frame == c.WRONG_FRAME for x in frames_)
    wrong = [x for x in cases if x.fault is c.SweepFault.WRONG_TARGET]
    assert wrong and all((x.msg.target_system, x.msg.target_component) != tuple(c.FC) for x in wrong)
    packer = c.Packer()
    assert all(decoded(packer.pack(x.msg)) for x in cases[:50])


def test_the_parameter_sweep_hits_every_parameter_with_each_bad_value():
    cases = list(c.param_sweep())
    for spec in PARAMS:
        bads = {x.bad for x in cases if x.name == spec.name}
        assert {c.BadParam.NAN, c.BadParam.POS_INF, c.BadParam.NEG_INF, c.BadParam.POS_HUGE, c.BadParam.NEG_HUGE,
                c.BadParam.WRONG_TYPE} <= bads
        assert (c.BadParam.BELOW_MIN in bads) == (spec.lo is not None)
        assert (c.BadParam.ABOVE_MAX in bads) == (spec.hi is not None)
    wrong_type = [x for x in cases if x.bad is c.BadParam.WRONG_TYPE]
    spec_of = {s.name: s for s in PARAMS}
    assert all(x.msg.param_type != spec_of[x.name].mav_type for x in wrong_type)
    above = next(x for x in cases if x.bad is c.BadParam.ABOVE_MAX and spec_of[x.name].kind == "float")
    assert above.msg.param_value > spec_of[above.name].hi
    assert {x.name for x in cases if x.bad is c.BadParam.UNKNOWN_NAME} == set(c.UNKNOWN_PARAM_NAMES)


def test_hostile_missions_one_per_fault_with_the_fault_in_it():
    cases = {x.fault: x.msgs for x in c.hostile_missions()}
    assert set(cases) == set(c.MissionFault)
    assert cases[c.MissionFault.COUNT_HUGE][0].count == c.HUGE_COUNT
    assert cases[c.MissionFault.COUNT_ZERO][0].count == 0
    mismatch = cases[c.MissionFault.COUNT_MISMATCH]
    assert mismatch[0].count != len(mismatch) - 1
    assert [m.seq for m in cases[c.MissionFault.OUT_OF_ORDER][1:]] == [2, 0, 1]
    assert [m.seq for m in cases[c.MissionFault.SEQ_GAP][1:]] == [0, 2, 5]
    assert cases[c.MissionFault.Z_HUGE][-1].z == 1e38
    assert math.isnan(cases[c.MissionFault.NAN_LAT][-1].x)
    assert cases[c.MissionFault.UNKNOWN_COMMAND][-1].command == c.UNKNOWN_MAV_CMD
    assert all(m.mission_type == c.BAD_MISSION_TYPE for m in cases[c.MissionFault.WRONG_MISSION_TYPE])
    abandoned = cases[c.MissionFault.ABANDONED]
    assert abandoned[0].count > len(abandoned) - 1
    packer = c.Packer()
    for msgs in cases.values():
        assert all(decoded(packer.pack(m)) for m in msgs)


def test_hostile_hil_frames_decode_and_carry_their_fault():
    rng = random.Random(12)

    def one(fault):
        [m] = decoded(c.hil_frame(rng, fault, 3, 123_456))
        return m

    assert all(math.isnan(q) for q in one(c.HilFault.STATE_NAN).attitude_quaternion)
    assert one(c.HilFault.STATE_TIME_MAX).time_usec == c.UINT64_MAX
    ext = one(c.HilFault.STATE_INT_EXTREMES)
    assert ext.alt == c.INT32_MIN and ext.lat == c.INT32_MAX
    q = one(c.HilFault.STATE_QUAT_NOT_UNIT).attitude_quaternion
    assert abs(math.hypot(*q) - 1.0) > 0.1
    assert math.isnan(one(c.HilFault.SENSOR_NAN).xacc) and one(c.HilFault.SENSOR_INF).xgyro == math.inf
    assert one(c.HilFault.SENSOR_TIME_ZERO).time_usec == 0
    assert one(c.HilFault.SENSOR_NAN).time_usec == 123_456
    assert one(c.HilFault.RANDOM_PAYLOAD).get_type() in ("HIL_SENSOR", "HIL_STATE_QUATERNION")


DECODERS = {c.WorldKey.TARGET: decode_target, c.WorldKey.OBSTACLES: decode_obstacles}
VALID_WORLD = {c.WorldFault.REGRESSING_SEQ, c.WorldFault.MANY_OBSTACLES}
POLICY_WORLD = {c.WorldFault.HUGE_OBSTACLE}  # well-formed; whether the codec takes it is the fc's policy (its bounds)


@pytest.mark.parametrize("fault", list(c.WorldFault), ids=lambda f: f.name)
def test_hostile_world_payloads_are_dropped_by_the_codec_unless_they_are_valid_traps(fault):
    case = c.world_payload(random.Random(13), fault, c.WorldNow(seq=200, t_s=5.0))
    out = DECODERS[case.key](case.payload)
    if fault in POLICY_WORLD:
        return
    if fault in VALID_WORLD:
        assert not isinstance(out, Drop)
    else:
        assert isinstance(out, Drop)


def test_world_traps_have_their_sizes():
    def payload(fault):
        return c.world_payload(random.Random(1), fault, c.WorldNow(seq=200)).payload

    assert len(payload(c.WorldFault.OVERSIZE)) > MAX_PAYLOAD_BYTES
    assert len(payload(c.WorldFault.DEEP_NESTING)) <= MAX_PAYLOAD_BYTES
    assert len(decode_obstacles(payload(c.WorldFault.MANY_OBSTACLES)).obstacles) == 550
    assert decode_target(payload(c.WorldFault.REGRESSING_SEQ)).seq == 100
    [big] = json.loads(payload(c.WorldFault.HUGE_OBSTACLE))["obstacles"]
    assert big["radius_m"] == 1e4 and big["p_ned_m"] == [0.0, 0.0, -10.0]  # on the vehicle
