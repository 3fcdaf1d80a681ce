"""World stream codec and WorldBuffer (interfaces.md 5): round trip, every drop class, fuzz, staleness."""

import json
import math
import random
import sys

import pytest

from fc.contracts import world_codec as wc
from fc.contracts.types import Obstacle, WorldSnapshot
from fc.contracts.world_codec import (
    MAX_OBSTACLES,
    MAX_PAYLOAD_BYTES,
    MAX_RADIUS_M,
    RESTART_RUN,
    Drop,
    ObstaclesMsg,
    TargetMsg,
    WorldBuffer,
    decode_obstacles,
    decode_target,
    encode_obstacles,
    encode_target,
)

BIG = 1 << 22  # max_bytes for tests that look past the 64 KiB size check

TARGET = Obstacle("target", (10.5, -3.25, -5.0), (1.0, 0.0, -0.125))
OBSTACLES = (Obstacle("pillar", (20.0, 0.0, -5.0), (0.0, 0.0, 0.0), 1.5),
             Obstacle("drone-2", (-4.125, 7.5, -10.0), (0.5, -0.25, 0.0), 0.75))


def target_doc(**over):
    d = {"seq": 1, "t": 2.5, "id": "target", "p_ned_m": [1.0, 2.0, -3.0], "v_ned_m_s": [0.0, 0.5, 0.0]}
    d.update(over)
    return d


def obstacle_doc(**over):
    d = {"id": "o1", "p_ned_m": [5.0, 5.0, -2.0], "v_ned_m_s": [0.0, 0.0, 0.0], "radius_m": 1.0}
    d.update(over)
    return d


def obstacles_doc(*items, **over):
    d = {"seq": 1, "t": 2.5, "obstacles": list(items) if items else [obstacle_doc()]}
    d.update(over)
    return d


def raw(d):
    return json.dumps(d).encode()


def tmsg(seq, t_s=0.0, p=(0.0, 0.0, 0.0)):
    return TargetMsg(seq, t_s, Obstacle("target", p))


def omsg(seq, t_s=0.0, obstacles=OBSTACLES):
    return ObstaclesMsg(seq, t_s, obstacles)


# ---------------------------------------------------------------------------------------------- keys


def test_keys_follow_interfaces_md():
    assert wc.target_key(1) == "quadsitl/v1/world/target"
    assert wc.obstacles_key(2) == "quadsitl/v2/world/obstacles"
    assert wc.alive_key(12) == "quadsitl/v12/gcs/alive"
    for bad in (0, 256, -1, True, 1.0, "1"):
        with pytest.raises(ValueError):
            wc.target_key(bad)


# ---------------------------------------------------------------------------------------------- round trip


def test_target_round_trip():
    data = encode_target(7, 12.25, TARGET)
    assert json.loads(data) == {"seq": 7, "t": 12.25, "id": "target", "p_ned_m": [10.5, -3.25, -5.0],
                                "v_ned_m_s": [1.0, 0.0, -0.125]}
    assert b" " not in data  # compact
    m = decode_target(data)
    assert m == TargetMsg(7, 12.25, Obstacle("target", TARGET.p_ned_m, TARGET.v_ned_m_s, 0.0))


def test_target_id_on_the_wire_is_always_target():
    m = decode_target(encode_target(1, 0.0, Obstacle("whatever", (1.0, 2.0, 3.0))))
    assert isinstance(m, TargetMsg) and m.target.id == "target"


def test_obstacles_round_trip():
    data = encode_obstacles(3, 1.5, OBSTACLES)
    m = decode_obstacles(data)
    assert m == ObstaclesMsg(3, 1.5, OBSTACLES)
    assert decode_obstacles(encode_obstacles(4, 1.5, ())) == ObstaclesMsg(4, 1.5, ())


def test_encoding_quantises_to_a_tenth_of_a_millimetre_and_a_microsecond():
    o = Obstacle("a", (1.23456789, -2.0000001, 3.0), (0.123449, 0.0, 0.0), 0.99999)
    m = decode_obstacles(encode_obstacles(0, 1.23456789, [o]))
    assert isinstance(m, ObstaclesMsg)
    assert m.t_s == 1.234568
    assert m.obstacles[0].p_ned_m == (1.2346, -2.0, 3.0)
    assert m.obstacles[0].v_ned_m_s == (0.1234, 0.0, 0.0)
    assert m.obstacles[0].radius_m == 1.0


def test_integers_are_accepted_as_numbers():
    m = decode_target(raw(target_doc(t=3, p_ned_m=[1, 2, 3], v_ned_m_s=[0, 0, 0])))
    assert isinstance(m, TargetMsg)
    assert m.t_s == 3.0 and type(m.t_s) is float
    assert m.target.p_ned_m == (1.0, 2.0, 3.0) and all(type(c) is float for c in m.target.p_ned_m)
    m = decode_obstacles(raw(obstacles_doc(obstacle_doc(radius_m=2))))
    assert isinstance(m, ObstaclesMsg) and m.obstacles[0].radius_m == 2.0


def test_encoders_refuse_non_finite_values_and_oversize_sets():
    with pytest.raises(ValueError):
        encode_target(0, math.nan, TARGET)
    with pytest.raises(ValueError):
        encode_obstacles(0, 0.0, [Obstacle("a", (math.inf, 0.0, 0.0))])
    many = [Obstacle(f"obstacle-{i}", (100.1234, -200.5678, -10.25), (1.5, -2.5, 0.125), 2.5) for i in range(1000)]
    with pytest.raises(ValueError, match="65536"):
        encode_obstacles(0, 0.0, many)
    assert len(encode_obstacles(0, 0.0, many, max_bytes=BIG)) > MAX_PAYLOAD_BYTES


def test_about_600_realistic_obstacles_fit_in_64_kib():
    rng = random.Random(1)
    obs = [Obstacle(f"obs{i}", (rng.uniform(-500, 500), rng.uniform(-500, 500), rng.uniform(-50, 0)),
                    (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-1, 1)), rng.uniform(0.3, 5.0))
           for i in range(600)]
    data = encode_obstacles(2**40, 1e5, obs)
    assert len(data) <= MAX_PAYLOAD_BYTES
    assert isinstance(decode_obstacles(data), ObstaclesMsg)


# ---------------------------------------------------------------------------------------------- drop classes


def test_oversize_is_checked_on_the_length_before_parsing(monkeypatch):
    def no_parse(_s):
        raise AssertionError("parsed an oversize payload")

    monkeypatch.setattr(wc, "strict_loads", no_parse)
    million = b"[" + b"0," * (10**6 - 1) + b"0]"  # a 10^6-element array, 2 MB
    assert decode_obstacles(million) is Drop.OVERSIZE
    assert decode_target(million) is Drop.OVERSIZE
    assert decode_target(b" " * (MAX_PAYLOAD_BYTES + 1)) is Drop.OVERSIZE
    assert decode_target(bytearray(MAX_PAYLOAD_BYTES + 1)) is Drop.OVERSIZE
    assert decode_target(memoryview(b"x" * (MAX_PAYLOAD_BYTES + 1))) is Drop.OVERSIZE


def test_exactly_64_kib_is_not_oversize():
    data = raw(target_doc())
    padded = data + b" " * (MAX_PAYLOAD_BYTES - len(data))
    assert len(padded) == MAX_PAYLOAD_BYTES
    assert isinstance(decode_target(padded), TargetMsg)
    assert decode_target(padded + b" ") is Drop.OVERSIZE


def test_deep_nesting_is_oversize_or_not_json_never_recursion():
    deep = b"[" * 100_000 + b"]" * 100_000  # 100k levels: 200 kB, caught by the size check
    assert decode_target(deep) is Drop.OVERSIZE
    assert decode_target(deep, max_bytes=BIG) is Drop.NOT_JSON  # RecursionError while parsing
    inside = b'{"seq":' + b"[" * 30_000 + b"]" * 30_000 + b"}"  # within 64 KiB, inside a real object
    assert len(inside) <= MAX_PAYLOAD_BYTES
    assert decode_target(inside) is Drop.NOT_JSON
    assert decode_obstacles(b'{"obstacles":' + b'{"a":' * 10_000 + b"1" + b"}" * 10_001) is Drop.NOT_JSON


@pytest.mark.skipif(not hasattr(sys, "get_int_max_str_digits"), reason="int digit limit is Python >= 3.11")
def test_a_5000_digit_integer_is_not_json():
    assert decode_target(raw(target_doc())[:-1] + b',"x":' + b"9" * 5000 + b"}") is Drop.NOT_JSON
    assert decode_target(b'{"seq":1' + b"0" * 5000 + b"}") is Drop.NOT_JSON


def test_a_4000_digit_integer_is_out_of_range():
    assert decode_target(raw(target_doc(seq=10**4000))) is Drop.WRONG_TYPE
    assert decode_target(raw(target_doc(p_ned_m=[10**4000, 0, 0]))) is Drop.WRONG_TYPE


@pytest.mark.parametrize("payload", [
    b"", b" ", b"{", b"}", b"{'seq': 1}", b"nul", b'{"seq":1,}', b"[1,2", b"\x00", b"\xff\xfe{}",
    b'{"seq": 1} trailing',
    "{\"id\": \"caf\u00e9\"}".encode("latin-1"),  # invalid UTF-8
    b"\xef\xbb\xbf" + raw(target_doc()),  # UTF-8 BOM
    raw(target_doc()).decode().encode("utf-16"),  # valid JSON, not UTF-8
    b'{"seq":1,"seq":2,"t":0,"id":"target","p_ned_m":[0,0,0],"v_ned_m_s":[0,0,0]}',  # duplicate key
], ids=repr)
def test_not_json(payload):
    assert decode_target(payload) is Drop.NOT_JSON
    assert decode_obstacles(payload) is Drop.NOT_JSON


def test_duplicate_keys_inside_an_obstacle_are_not_json():
    item = b'{"id":"a","id":"b","p_ned_m":[0,0,0],"v_ned_m_s":[0,0,0],"radius_m":1}'
    assert decode_obstacles(b'{"seq":1,"t":0,"obstacles":[' + item + b"]}") is Drop.NOT_JSON


TARGET_TEMPLATES = ['{"seq":1,"t":X,"id":"target","p_ned_m":[0,0,0],"v_ned_m_s":[0,0,0]}',
                    '{"seq":1,"t":0,"id":"target","p_ned_m":[1,X,0],"v_ned_m_s":[0,0,0]}',
                    '{"seq":1,"t":0,"id":"target","p_ned_m":[0,0,0],"v_ned_m_s":[0,0,X]}']
OBSTACLE_TEMPLATES = ['{"seq":1,"t":0,"obstacles":[{"id":"a","p_ned_m":[X,0,0],"v_ned_m_s":[0,0,0],"radius_m":1}]}',
                      '{"seq":1,"t":0,"obstacles":[{"id":"a","p_ned_m":[0,0,0],"v_ned_m_s":[0,X,0],"radius_m":1}]}',
                      '{"seq":1,"t":0,"obstacles":[{"id":"a","p_ned_m":[0,0,0],"v_ned_m_s":[0,0,0],"radius_m":X}]}',
                      '{"seq":1,"t":X,"obstacles":[]}']


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e400", "-1e400", "1E999", "-2e308"])
def test_non_finite_numbers(literal):
    for template in TARGET_TEMPLATES:
        assert isinstance(decode_target(template.replace("X", "1").encode()), TargetMsg)
        assert decode_target(template.replace("X", literal).encode()) is Drop.NON_FINITE
    for template in OBSTACLE_TEMPLATES:
        assert isinstance(decode_obstacles(template.replace("X", "1").encode()), ObstaclesMsg)
        assert decode_obstacles(template.replace("X", literal).encode()) is Drop.NON_FINITE


def test_non_finite_literals_are_rejected_even_where_unused():
    assert decode_target(raw(target_doc())[:-1] + b',"junk":NaN}') is Drop.NON_FINITE


TARGET_WRONG = [
    {"seq": -1}, {"seq": 1.0}, {"seq": True}, {"seq": "1"}, {"seq": None}, {"seq": 2**63},
    {"t": True}, {"t": "0"}, {"t": None}, {"t": [0.0]}, {"t": 2e9},
    {"id": "Target"}, {"id": ""}, {"id": 1}, {"id": None},
    {"p_ned_m": [1.0, 2.0]}, {"p_ned_m": [1.0, 2.0, 3.0, 4.0]}, {"p_ned_m": []}, {"p_ned_m": [True, 0.0, 0.0]},
    {"p_ned_m": [0.0, False, 0.0]}, {"p_ned_m": ["1", 0.0, 0.0]}, {"p_ned_m": [None, 0.0, 0.0]},
    {"p_ned_m": {"x": 1}}, {"p_ned_m": "1,2,3"}, {"p_ned_m": 1.0}, {"p_ned_m": [[1.0], 0.0, 0.0]},
    {"p_ned_m": [1e7, 0.0, 0.0]}, {"v_ned_m_s": [0.0, 0.0, -1e4]}, {"v_ned_m_s": [0.0, 0.0]},
    {"extra": 1}, {"radius_m": 0.0},
]


@pytest.mark.parametrize("over", TARGET_WRONG, ids=repr)
def test_target_wrong_type(over):
    assert decode_target(raw(target_doc(**over))) is Drop.WRONG_TYPE


@pytest.mark.parametrize("key", ["seq", "t", "id", "p_ned_m", "v_ned_m_s"])
def test_target_missing_key(key):
    d = target_doc()
    del d[key]
    assert decode_target(raw(d)) is Drop.WRONG_TYPE


@pytest.mark.parametrize("top", [b"[]", b"1", b'"target"', b"null", b"true", b"[{}]"])
def test_top_level_must_be_an_object(top):
    assert decode_target(top) is Drop.WRONG_TYPE
    assert decode_obstacles(top) is Drop.WRONG_TYPE


@pytest.mark.parametrize("payload", [None, "{}", 123, ["{}"], object()], ids=["None", "str", "int", "list", "object"])
def test_non_bytes_are_a_drop_not_an_exception(payload):
    assert decode_target(payload) is Drop.WRONG_TYPE
    assert decode_obstacles(payload) is Drop.WRONG_TYPE


OBSTACLE_WRONG = [
    {"radius_m": True}, {"radius_m": "1"}, {"radius_m": None}, {"radius_m": 1e7},
    {"radius_m": [1.0]}, {"id": ""}, {"id": 7}, {"id": None}, {"id": "x" * 65}, {"id": "tab\there"},
    {"id": "nl\n"}, {"p_ned_m": [0.0, 0.0]}, {"p_ned_m": [True, 0.0, 0.0]}, {"v_ned_m_s": [0.0, 0.0, 0.0, 0.0]},
    {"v_ned_m_s": [0.0, 0.0, "0"]}, {"extra": 1}, {"seq": 1},
]


@pytest.mark.parametrize("over", OBSTACLE_WRONG, ids=repr)
def test_obstacle_wrong_type(over):
    assert decode_obstacles(raw(obstacles_doc(obstacle_doc(**over)))) is Drop.WRONG_TYPE


@pytest.mark.parametrize("r", [-0.1, -1, 50.0001, 51, 1e4, 2e4, 999_999])
def test_obstacle_radius_out_of_range_is_its_own_class(r):
    assert decode_obstacles(raw(obstacles_doc(obstacle_doc(radius_m=r)))) is Drop.RADIUS


@pytest.mark.parametrize("r", [0, 0.0, 2.0, 49.999, 50, MAX_RADIUS_M])
def test_obstacle_radius_up_to_the_maximum_is_taken(r):
    m = decode_obstacles(raw(obstacles_doc(obstacle_doc(radius_m=r))))
    assert isinstance(m, ObstaclesMsg) and m.obstacles[0].radius_m == r


def test_obstacle_id_limits():
    assert isinstance(decode_obstacles(raw(obstacles_doc(obstacle_doc(id="x" * 64)))), ObstaclesMsg)
    assert isinstance(decode_obstacles(raw(obstacles_doc(obstacle_doc(id="b\u00e4r \u2708")))), ObstaclesMsg)
    assert isinstance(decode_obstacles(raw(obstacles_doc(obstacle_doc(radius_m=0.0)))), ObstaclesMsg)


@pytest.mark.parametrize("key", ["id", "p_ned_m", "v_ned_m_s", "radius_m"])
def test_obstacle_missing_key(key):
    o = obstacle_doc()
    del o[key]
    assert decode_obstacles(raw(obstacles_doc(o))) is Drop.WRONG_TYPE


@pytest.mark.parametrize("doc", [
    {"seq": 1, "t": 0.0},
    {"seq": 1, "obstacles": []},
    {"t": 0.0, "obstacles": []},
    {"seq": 1, "t": 0.0, "obstacles": [], "extra": None},
    {"seq": 1, "t": 0.0, "obstacles": {}},
    {"seq": 1, "t": 0.0, "obstacles": None},
    {"seq": 1, "t": 0.0, "obstacles": [1]},
    {"seq": 1, "t": 0.0, "obstacles": [[]]},
    {"seq": 1, "t": 0.0, "obstacles": [obstacle_doc(), obstacle_doc()]},  # duplicate ids
    {"seq": 1, "t": 0.0, "obstacles": [obstacle_doc(), obstacle_doc(id="o2"), obstacle_doc(radius_m="1")]},
    target_doc(),
], ids=repr)
def test_obstacles_message_wrong_type(doc):
    assert decode_obstacles(raw(doc)) is Drop.WRONG_TYPE


def test_too_many_obstacles():
    items = [{"id": f"{i}", "p_ned_m": [0, 0, 0], "v_ned_m_s": [0, 0, 0], "radius_m": 0}
             for i in range(MAX_OBSTACLES + 1)]
    payload = json.dumps({"seq": 1, "t": 0, "obstacles": items}, separators=(",", ":")).encode()
    assert len(payload) <= MAX_PAYLOAD_BYTES  # within the size limit: the count is what is refused
    assert decode_obstacles(payload) is Drop.TOO_MANY_OBSTACLES
    ok = json.dumps({"seq": 1, "t": 0, "obstacles": items[:MAX_OBSTACLES]}, separators=(",", ":")).encode()
    assert isinstance(decode_obstacles(ok), ObstaclesMsg)


def test_missions_stay_within_the_bounds():
    from pathlib import Path

    from fc.contracts.mission_file import load_mission
    for path in sorted(Path(__file__).parents[3].joinpath("missions").glob("*.yaml")):
        m = load_mission(path)
        assert len(m.obstacles.items) <= MAX_OBSTACLES, path
        assert all(0.0 <= o.radius <= MAX_RADIUS_M for o in m.obstacles.items), path



def test_an_obstacles_payload_is_not_a_target_and_vice_versa():
    assert decode_target(encode_obstacles(1, 0.0, OBSTACLES)) is Drop.WRONG_TYPE
    assert decode_obstacles(encode_target(1, 0.0, TARGET)) is Drop.WRONG_TYPE


# ---------------------------------------------------------------------------------------------- WorldBuffer


def test_buffer_starts_empty_with_every_counter_at_zero():
    b = WorldBuffer()
    assert b.snapshot(0.0) is None
    assert b.drops == {d.value: 0 for d in Drop}
    assert set(b.counters()) >= {d.value for d in Drop}
    assert all(v == 0 for v in b.counters().values())
    with pytest.raises(ValueError):
        WorldBuffer(0.0)
    with pytest.raises(ValueError):
        WorldBuffer(math.nan)


def test_buffer_snapshot_combines_target_and_obstacles():
    b = WorldBuffer()
    assert b.offer_target(tmsg(0, 5.0, (1.0, 2.0, 3.0)), now_s=100.0) is None
    assert b.snapshot(100.0) == WorldSnapshot(5.0, Obstacle("target", (1.0, 2.0, 3.0)), ())
    assert b.offer_obstacles(omsg(0, 5.02), now_s=100.01) is None
    snap = b.snapshot(100.02)
    assert snap == WorldSnapshot(5.02, Obstacle("target", (1.0, 2.0, 3.0)), OBSTACLES)
    assert b.counters()["target_accepted"] == 1 and b.counters()["obstacles_accepted"] == 1


def test_non_increasing_seq_is_dropped_per_stream():
    b = WorldBuffer()
    assert b.offer_target(tmsg(5), 0.0) is None
    assert b.offer_target(tmsg(5), 0.0) is Drop.NON_INCREASING_SEQ
    assert b.offer_target(tmsg(4), 0.0) is Drop.NON_INCREASING_SEQ
    assert b.offer_obstacles(omsg(0), 0.0) is None  # the obstacle stream has its own seq
    assert b.offer_target(tmsg(9), 0.0) is None
    assert b.drops["non_increasing_seq"] == 2
    assert b.counters()["seq_gaps"] == 3  # 6, 7, 8 never arrived


def test_reset_sequence_accepts_a_restarted_publisher_and_keeps_the_world():
    b = WorldBuffer()
    b.offer_target(tmsg(1000, 60.0, (1.0, 1.0, 1.0)), 10.0)
    b.offer_obstacles(omsg(1000, 60.0), 10.0)
    assert b.offer_target(tmsg(0, 0.0), 10.1) is Drop.NON_INCREASING_SEQ
    b.reset_sequence()
    assert b.snapshot(10.1).target.p_ned_m == (1.0, 1.0, 1.0)  # kept until stale
    assert b.offer_target(tmsg(0, 0.0, (2.0, 2.0, 2.0)), 10.2) is None  # seq and t start again
    assert b.offer_obstacles(omsg(0, 0.0, ()), 10.2) is None
    assert b.snapshot(10.2) == WorldSnapshot(0.0, Obstacle("target", (2.0, 2.0, 2.0)), ())


def test_mission_clock_going_backwards_is_stale():
    b = WorldBuffer()
    assert b.offer_target(tmsg(1, 10.0), 0.0) is None
    assert b.offer_target(tmsg(2, 10.0), 0.0) is None  # equal t is fine
    assert b.offer_target(tmsg(3, 9.99), 0.0) is Drop.STALE
    assert b.offer_obstacles(omsg(1, 10.0), 0.0) is None
    assert b.offer_obstacles(omsg(2, 5.0), 0.0) is Drop.STALE
    assert b.drops["stale"] == 2
    assert b.offer_target(tmsg(4, 10.5), 0.0) is None  # the stream continues


def test_publisher_clock_is_never_compared_with_the_fc_clock():
    b = WorldBuffer()
    assert b.offer_target(tmsg(1, t_s=-5.0), now_s=1e6) is None  # any offset between the clocks
    assert b.snapshot(1e6).target is not None
    assert b.offer_obstacles(omsg(1, t_s=1e8), now_s=0.0) is None
    assert b.snapshot(0.5).obstacles == OBSTACLES


def test_last_good_world_is_kept_until_stale_by_receive_time():
    b = WorldBuffer(stale_after_s=1.0)
    b.offer_target(tmsg(1, 3.0, (1.0, 0.0, 0.0)), now_s=50.0)
    b.offer_obstacles(omsg(1, 3.0), now_s=50.5)
    for payload in (b"garbage", raw(target_doc(p_ned_m=[math.nan, 0, 0])), b"{}"):  # bad payloads meanwhile
        m = decode_target(payload)
        assert isinstance(m, Drop)
        b.record_drop(m)
    s = b.snapshot(51.0)  # exactly 1 s old: still fresh
    assert s == WorldSnapshot(3.0, Obstacle("target", (1.0, 0.0, 0.0)), OBSTACLES)
    s = b.snapshot(51.0 + 1e-6)  # target expired, obstacles (received at 50.5) still fresh
    assert s == WorldSnapshot(3.0, None, OBSTACLES)
    assert b.drops["stale"] == 1 and b.counters()["target_expired"] == 1
    assert b.snapshot(51.6) is None
    assert b.snapshot(60.0) is None
    assert b.drops["stale"] == 2  # each expired item counted once, not per snapshot
    assert b.drops["not_json"] == 1 and b.drops["non_finite"] == 1 and b.drops["wrong_type"] == 1
    # an old message cannot resurrect: seq is remembered across expiry
    assert b.offer_target(tmsg(1, 3.0), now_s=60.0) is Drop.NON_INCREASING_SEQ
    assert b.offer_target(tmsg(2, 3.1), now_s=60.0) is None
    assert b.snapshot(60.0).target is not None


def test_snapshot_is_reused_until_something_changes():
    b = WorldBuffer()
    b.offer_target(tmsg(1, 1.0), now_s=0.0)
    s1 = b.snapshot(0.1)
    assert b.snapshot(0.2) is s1
    b.offer_obstacles(omsg(1, 1.0), now_s=0.3)
    s2 = b.snapshot(0.3)
    assert s2 is not s1 and s2.obstacles == OBSTACLES
    assert b.offer_target(tmsg(1, 1.0), now_s=0.4) is Drop.NON_INCREASING_SEQ
    assert b.snapshot(0.4) is s2  # a dropped offer changes nothing
    assert b.snapshot(1.05) == WorldSnapshot(1.0, None, OBSTACLES)  # the target expired


def test_snapshot_before_the_receive_time_is_fresh():
    b = WorldBuffer()
    b.offer_target(tmsg(1), now_s=10.0)
    assert b.snapshot(9.0).target is not None  # fc clock jumped back: not stale


def test_clear_target_drops_the_target_at_once_and_keeps_the_obstacles():
    b = WorldBuffer()
    b.offer_target(tmsg(1, 1.0), now_s=0.0)
    b.offer_obstacles(omsg(1, 1.0), now_s=0.0)
    s1 = b.snapshot(0.1)
    assert s1.target is not None and b.counters()["target_held"] == 1
    assert b.clear_target() is True
    s2 = b.snapshot(0.1)
    assert s2 == WorldSnapshot(1.0, None, OBSTACLES)  # obstacles kept until stale
    c = b.counters()
    assert c["target_held"] == 0 and c["obstacles_held"] == 1 and c["target_cleared"] == 1
    assert c["target_expired"] == 0 and c["stale"] == 0  # not a dropped payload
    assert b.clear_target() is False  # nothing held: nothing counted
    assert b.snapshot(1.2) is None and b.counters()["obstacles_held"] == 0
    assert b.offer_target(tmsg(2, 1.1), now_s=1.3) is None  # the stream may come back
    assert b.snapshot(1.3).target is not None


@pytest.mark.parametrize("t_of", [lambda k: k * 0.002, lambda k: k * 2000 * 1e-6], ids=["s", "us"])
def test_stale_is_older_than_1_s_on_the_control_grid_whatever_the_float_digits(t_of):
    # At 500 Hz a sample received at step k is served through step k + 500 (exactly 1 s old) and gone at
    # k + 501, for every k: the rounding of the clock difference never decides
    for k0 in range(0, 200_000, 997):
        b = WorldBuffer()
        b.offer_target(tmsg(1), now_s=t_of(k0))
        assert b.snapshot(t_of(k0 + 500)) is not None
        assert b.snapshot(t_of(k0 + 501)) is None


def test_named_values_and_the_drop_summary():
    c = {d.value: 0 for d in Drop}
    assert wc.named_values(c) == {"WD_OVRSIZE": 0, "WD_NOTJSON": 0, "WD_NONFIN": 0, "WD_TYPE": 0, "WD_STALE": 0,
                                  "WD_SEQ": 0, "WD_MANY": 0, "WD_RADIUS": 0, "WD_SUPERS": 0, "WD_TOTAL": 0,
                                  "WORLD_OK": 0}
    assert tuple(wc.named_values(c)) == wc.NAMED_VALUE_NAMES
    assert all(len(n) <= 10 for n in wc.NAMED_VALUE_NAMES)  # NAMED_VALUE_INT.name is char[10]
    assert wc.drop_summary(c) == "World: 0 dropped"
    c.update(not_json=2, stale=1, gcs_alive=1, target_held=1, obstacles_held=0)
    v = wc.named_values(c)
    assert v["WD_NOTJSON"] == 2 and v["WD_STALE"] == 1 and v["WD_TOTAL"] == 3
    assert v["WORLD_OK"] == wc.OK_GCS_ALIVE | wc.OK_TARGET == 3
    assert wc.drop_summary(c) == "World: 3 dropped (not_json 2, stale 1)"
    b = WorldBuffer()  # a buffer's own counters work too (no gcs_alive key)
    b.record_drop(Drop.OVERSIZE)
    assert wc.named_values(b.counters())["WD_OVRSIZE"] == 1 and wc.named_values(b.counters())["WORLD_OK"] == 0
    assert wc.drop_summary(b.counters()) == "World: 1 dropped (oversize 1)"


# ---------------------------------------------------------------------------------------------- fuzz

TOKENS = [b"NaN", b"Infinity", b"-Infinity", b"1e400", b"-0", b"true", b"null", b'"', b"[", b"]", b"{", b"}",
          b",", b":", b"\\u0000", b"\xff", b"\x00", b"9" * 40, b'"seq"', b'"t"', b"[0,0,0]", b"-1", b"1.5e-300"]
JSON_VALUES = [None, True, False, 0, -1, 1.5, -0.0, 2**64, 1e308, "", "x", "target", [], {}, [0.0, 0.0],
               [0.0, 0.0, 0.0], [True, 0, 0], {"a": 1}, [[[]]], "\u2708", "\x00"]


def mutate_bytes(rng, data):
    b = bytearray(data)
    for _ in range(rng.randint(1, 6)):
        op = rng.randrange(6)
        i = rng.randrange(len(b) + 1)
        if op == 0 and b:
            b[min(i, len(b) - 1)] ^= 1 << rng.randrange(8)
        elif op == 1:
            b[i:i] = rng.choice(TOKENS)
        elif op == 2 and b:
            del b[i:i + rng.randint(1, 8)]
        elif op == 3:
            b = b[:i]
        elif op == 4:
            b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 4)))
        else:
            j = rng.randrange(len(b) + 1)
            b[i:i] = b[j:j + rng.randint(1, 16)]
    return bytes(b)


def mutate_doc(rng, doc):
    """Replace, delete or add one value somewhere in the parsed document."""
    doc = json.loads(json.dumps(doc))
    node = doc
    while True:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            break
        k = rng.choice(keys)
        if isinstance(node[k], (dict, list)) and rng.random() < 0.6:
            node = node[k]
            continue
        op = rng.randrange(3)
        if op == 0:
            node[k] = rng.choice(JSON_VALUES)
        elif op == 1:
            del node[k]
        elif isinstance(node, dict):
            node["k" + str(rng.randrange(3))] = rng.choice(JSON_VALUES)
        else:
            node.append(rng.choice(JSON_VALUES))
        break
    return json.dumps(doc).encode()


def check_accepted(m):
    vals = [m.t_s]
    obs = [m.target] if isinstance(m, TargetMsg) else list(m.obstacles)
    assert type(m.seq) is int and m.seq >= 0
    for o in obs:
        assert type(o.id) is str and 0 < len(o.id) <= 64
        assert len(o.p_ned_m) == 3 and len(o.v_ned_m_s) == 3
        vals += [*o.p_ned_m, *o.v_ned_m_s, o.radius_m]
        assert o.radius_m >= 0.0
    assert all(type(v) is float and math.isfinite(v) for v in vals)


def test_fuzz_20k_payloads_never_raise():
    rng = random.Random(20240607)
    seeds = [encode_target(5, 1.0, TARGET), encode_obstacles(5, 1.0, OBSTACLES), raw(target_doc()),
             raw(obstacles_doc(obstacle_doc(), obstacle_doc(id="o2")))]
    docs = [target_doc(), obstacles_doc(obstacle_doc(), obstacle_doc(id="o2"))]
    b = WorldBuffer()
    outcomes = {}
    for i in range(20_000):
        kind = i % 4
        if kind == 0:
            payload = bytes(rng.randrange(256) for _ in range(rng.randint(0, 64)))
        elif kind in (1, 2):
            payload = mutate_bytes(rng, rng.choice(seeds))
        else:
            payload = mutate_doc(rng, rng.choice(docs))
        for decode, offer in ((decode_target, b.offer_target), (decode_obstacles, b.offer_obstacles)):
            m = decode(payload)
            if isinstance(m, Drop):
                b.record_drop(m)
                outcomes[m] = outcomes.get(m, 0) + 1
            else:
                check_accepted(m)
                outcomes["ok"] = outcomes.get("ok", 0) + 1
                offer(m, now_s=i * 1e-3)
        b.snapshot(i * 1e-3)
    assert sum(outcomes.values()) == 40_000
    # the fuzzer reaches every decode-time class and some payloads survive mutation
    assert {Drop.NOT_JSON, Drop.NON_FINITE, Drop.WRONG_TYPE} <= set(outcomes) and outcomes.get("ok", 0) > 0
    assert sum(b.drops.values()) >= sum(v for k, v in outcomes.items() if k != "ok")


def test_a_restarted_publisher_whose_token_put_was_missed_is_taken_after_a_steady_run():
    buf = WorldBuffer()
    for k in range(100, 110):
        assert buf.offer_target(tmsg(k, k / 50), 10.0) is None
    # a new publisher from seq 0 and mission time 0, with no liveliness PUT seen: dropped while it could be a
    # replay or noise, taken as a restart after RESTART_RUN samples in order among themselves
    results = [buf.offer_target(tmsg(k, k / 50, (1.0, 0.0, 0.0)), 10.0) for k in range(RESTART_RUN)]
    assert results[:-1] == [Drop.NON_INCREASING_SEQ] * (RESTART_RUN - 1) and results[-1] is None
    assert buf.restarts == 1 and buf.snapshot(10.0).target.p_ned_m == (1.0, 0.0, 0.0)
    assert buf.offer_target(tmsg(RESTART_RUN, 1.0), 10.0) is None  # and on it goes
    # out-of-order garbage behind the stream never builds a run
    for k in range(3 * RESTART_RUN):
        assert buf.offer_target(tmsg(k % 2, 0.0), 10.0) is Drop.NON_INCREASING_SEQ
    assert buf.restarts == 1


# ---------------------------------------------------------------------------------------------- decode budget


def test_decode_budget_starts_full_and_earns_its_rate_on_the_fc_clock():
    b = wc.DecodeBudget(1000.0, capacity_bytes=5000)
    b.refill(10.0)
    assert b.take(5000) and not b.take(1)
    b.refill(10.5)  # 0.5 s: 500 bytes
    assert not b.take(501) and b.take(500)
    b.refill(100.0)  # a long quiet spell saves up the capacity only
    assert b.tokens == 5000.0


def test_decode_budget_earns_nothing_on_a_clock_going_back():
    b = wc.DecodeBudget(1000.0, capacity_bytes=5000)
    b.refill(10.0)
    assert b.take(5000)
    b.refill(5.0)
    assert b.tokens == 0.0
    b.refill(5.25)  # earning restarts from the new clock
    assert b.tokens == 250.0


@pytest.mark.parametrize("rate, cap", [(0.0, 10), (-1.0, 10), (math.nan, 10), (math.inf, 10), (10.0, 0)])
def test_decode_budget_refuses_a_bad_setting(rate, cap):
    with pytest.raises(ValueError):
        wc.DecodeBudget(rate, cap)


def test_the_default_budgets_carry_a_mission_stream_and_a_full_size_set_within_the_staleness():
    six = encode_obstacles(10**6, 1e5, [Obstacle(f"o{i}", (-12.3456, 30.1234, -15.0), (0.1234, -0.2, 0.0), 2.0)
                                        for i in range(6)])
    assert 50 * len(six) < wc.OBSTACLES_BUDGET_BYTES_PER_S / 2  # 50 Hz uses under half of it
    target = encode_target(10**6, 1e5, Obstacle("target", (40.1234, 43.5678, -12.0), (-0.3, 0.0, 0.0)))
    assert 50 * len(target) < wc.TARGET_BUDGET_BYTES_PER_S / 2
    # the largest payload earns its bytes back well inside the 1 s staleness
    assert MAX_PAYLOAD_BYTES / wc.OBSTACLES_BUDGET_BYTES_PER_S <= wc.DEFAULT_STALE_AFTER_S / 2
