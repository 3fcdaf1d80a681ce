"""The sim referee meter (sim.referee) and its report codec: clearance, extrapolation, staleness, contact, wire."""

from __future__ import annotations

import json
import math

import pytest

from fc.contracts.referee_codec import Report, decode_report, encode_report, referee_key
from fc.contracts.types import Obstacle
from fc.contracts.world_codec import Drop
from sim.referee import REPORT_EVERY_PERIODS, Crash, Expiry, RefereeMeter, is_saturated

LEVEL = (1.0, 0.0, 0.0, 0.0)
DT = 0.001  # physics step [s]


def state(p: tuple[float, float, float], q: tuple[float, float, float, float] = LEVEL) -> tuple[float, ...]:
    """A plant raw state: p NED, v NED, q_wxyz, w FRD."""
    return (*p, 0.0, 0.0, 0.0, *q, 0.0, 0.0, 0.0)


def period(m: RefereeMeter, k: int, p: tuple[float, float, float], *, saturated: bool = False,
           q: tuple[float, float, float, float] = LEVEL, n_sub: int = 2) -> None:
    """Control period k (2 ms): n_sub observed plant steps at p, then end_period."""
    t0 = k * 0.002
    for j in range(1, n_sub + 1):
        m.observe(t0 + j * 0.002 / n_sub, state(p, q))
    m.end_period((k + 1) * 0.002, saturated)


def test_referee_key_and_bad_vehicles():
    assert referee_key(1) == "quadsitl/v1/sim/referee"
    assert referee_key(255) == "quadsitl/v255/sim/referee"
    for bad in (0, 256, True, 1.0):
        with pytest.raises(ValueError):
            referee_key(bad)


def test_clearance_is_centre_distance_minus_both_radii_and_names_the_nearest():
    m = RefereeMeter(0.5)
    m.set_obstacles([Obstacle("far", (10.0, 0.0, 0.0), radius_m=1.0),
                     Obstacle("o2", (3.0, 4.0, 0.0), radius_m=1.0)], 0.0)
    period(m, 0, (0.0, 0.0, 0.0))
    r = m.report()
    assert r.min_clearance_m == pytest.approx(5.0 - 1.0 - 0.5, abs=1e-12)
    assert r.nearest_id == "o2" and not r.contact and not r.collided


def test_negative_clearance_is_contact_and_collided_stays():
    m = RefereeMeter(0.4)
    m.set_obstacles([Obstacle("o1", (0.3, 0.0, -10.0), radius_m=0.2)], 0.0)
    period(m, 0, (0.0, 0.0, -10.0))
    r = m.report()
    assert r.min_clearance_m == pytest.approx(0.3 - 0.2 - 0.4)
    assert r.contact and r.collided
    m.set_obstacles([Obstacle("o1", (5.0, 0.0, -10.0), radius_m=0.2)], 0.004)
    period(m, 1, (0.0, 0.0, -10.0))
    r = m.report()
    assert r.min_clearance_m == pytest.approx(5.0 - 0.6) and not r.contact and r.collided


def test_obstacles_are_extrapolated_with_their_velocity_from_the_receive_time():
    m = RefereeMeter(0.0)
    m.set_obstacles([Obstacle("mover", (10.0, 0.0, 0.0), (-2.0, 0.0, 0.0), 1.0)], 0.5)  # at t = 0.5 s
    for k in range(250, 500):  # t = 0.5 .. 1.0 s
        period(m, k, (0.0, 0.0, 0.0))
    r = m.report()
    # at t = 1.0 s (the last step) the centre is at 10 - 2 * 0.5 = 9 m
    assert r.min_clearance_m == pytest.approx(9.0 - 1.0, abs=1e-9)


def test_stamped_obstacles_are_extrapolated_from_the_instant_they_describe_not_their_arrival():
    m = RefereeMeter(0.0)
    mover = [Obstacle("mover", (10.0, 0.0, 0.0), (-2.0, 0.0, 0.0), 1.0)]
    m.set_obstacles(mover, 0.5, 0.0)  # the frozen clock of the takeoff (stamp 0): no offset, from arrival
    # mission clock = sim time - 0.4; samples arrive 30 ms late, one of them only 10 ms: offset 0.4 + 0.01
    for t_msg, latency in ((0.1, 0.03), (0.12, 0.01), (0.14, 0.03)):
        m.set_obstacles([Obstacle("mover", (10.0 - 2.0 * t_msg, 0.0, 0.0), (-2.0, 0.0, 0.0), 1.0)],
                        0.4 + t_msg + latency, t_msg)
    for k in range(290, 300):  # t = 0.58 .. 0.6 s
        period(m, k, (0.0, 0.0, 0.0))
    r = m.report()
    # at t = 0.6 s the mission clock is 0.2 s: the centre is at 10 - 2 * 0.2 = 9.6 m (within the 10 ms latency
    # the offset kept); from the arrival time it would have been 10 - 2 * (0.14 + 0.6 - 0.57) = 9.66 m
    assert r.min_clearance_m == pytest.approx(9.6 - 1.0 + 2.0 * 0.01, abs=1e-9)
    m.set_obstacles(mover, 0.7, 0.0)  # the publisher's clock restarted: the offset is forgotten
    for k in range(350, 360):  # t = 0.7 .. 0.72 s
        period(m, k, (0.0, 0.0, 0.0))
    assert m.report().min_clearance_m == pytest.approx(10.0 - 2.0 * 0.02 - 1.0, abs=1e-9)


def test_a_set_not_refreshed_for_one_second_is_dropped_once():
    m = RefereeMeter(0.0, stale_after_s=1.0)
    m.set_obstacles([Obstacle("o1", (2.0, 0.0, 0.0), radius_m=0.5)], 0.0)
    period(m, 499, (0.0, 0.0, 0.0))  # steps at 0.999, 1.000 s: age <= 1 s, still held
    r = m.report()
    assert r.min_clearance_m == pytest.approx(1.5) and m.expired == 0 and m.known
    period(m, 500, (0.0, 0.0, 0.0))  # 1.001 s: stale
    period(m, 501, (0.0, 0.0, 0.0))
    r = m.report()
    assert r.min_clearance_m is None and r.nearest_id is None and not r.contact
    assert m.expired == 1 and not m.known
    assert [type(e) for e in m.pending] == [Expiry] and m.pending[0].age_s == pytest.approx(1.001)
    m.set_obstacles([Obstacle("o1", (3.0, 0.0, 0.0), radius_m=0.5)], 1.004)  # a fresh set is taken again
    period(m, 502, (0.0, 0.0, 0.0))
    assert m.report().min_clearance_m == pytest.approx(2.5)


def test_contact_onset_is_counted_once_per_onset():
    m = RefereeMeter(0.5)
    m.set_obstacles([Obstacle("o3", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.5)], 0.0)  # passes through at 1 m/s
    for k in range(1000):  # 2 s: in contact while |t| < 1 s
        period(m, k, (0.0, 0.0, 0.0))
    assert m.contacts == 1
    crashes = [e for e in m.pending if isinstance(e, Crash)]
    assert len(crashes) == 1 and crashes[0].obstacle_id == "o3"
    assert crashes[0].t_s == pytest.approx(0.001) and crashes[0].clearance_m == pytest.approx(-0.999)
    m.pending.clear()
    m.set_obstacles([Obstacle("o3", (0.2, 0.0, 0.0), radius_m=0.5)], 2.0)  # a second onset
    period(m, 1000, (0.0, 0.0, 0.0))
    period(m, 1001, (0.0, 0.0, 0.0))
    assert m.contacts == 2 and len(m.pending) == 1


def test_interval_min_max_tilt_saturation_and_position():
    m = RefereeMeter(0.0)
    m.set_obstacles([Obstacle("o1", (0.0, 0.0, -20.0), radius_m=1.0)], 0.0)
    tilt = math.radians(30.0)
    q30 = (math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0)  # 30 deg roll
    for k in range(REPORT_EVERY_PERIODS):
        z = -10.0 - k  # closest at k = 9: 1 m from the centre
        period(m, k, (0.0, 0.0, z), saturated=k in (2, 5), q=q30 if k == 4 else LEVEL)
    r = m.report()
    assert (r.seq, r.t0_s, r.t1_s, r.periods, r.saturated_periods) == (0, 0.0, pytest.approx(0.02), 10, 2)
    assert r.min_clearance_m == pytest.approx(20.0 - 19.0 - 1.0) and r.nearest_id == "o1"
    assert r.max_tilt_deg == pytest.approx(30.0)
    assert r.p_ned_m == (0.0, 0.0, -19.0)
    period(m, 10, (1.0, 2.0, -5.0))
    r2 = m.report()
    assert (r2.seq, r2.t0_s, r2.periods, r2.saturated_periods) == (1, r.t1_s, 1, 0)
    assert r2.max_tilt_deg == 0.0 and r2.p_ned_m == (1.0, 2.0, -5.0)
    r3 = m.report()  # nothing since: an empty interval at the same instant
    assert (r3.seq, r3.t0_s, r3.t1_s, r3.periods, r3.min_clearance_m) == (2, r2.t1_s, r2.t1_s, 0, None)


def test_no_obstacles_known_or_an_empty_set_give_no_clearance():
    m = RefereeMeter(0.4, (1.0, 2.0, 3.0))
    r = m.report()
    assert r.min_clearance_m is None and r.p_ned_m == (1.0, 2.0, 3.0) and r.periods == 0
    m.set_obstacles([], 0.0)
    period(m, 0, (0.0, 0.0, 0.0))
    r = m.report()
    assert m.known and r.min_clearance_m is None and r.nearest_id is None and not r.contact


def test_a_period_cut_short_is_not_counted():
    m = RefereeMeter(0.0)
    m.set_obstacles([Obstacle("o1", (1.0, 0.0, 0.0), radius_m=0.5)], 0.0)
    period(m, 0, (0.0, 0.0, 0.0))
    m.observe(0.003, state((0.9, 0.0, 0.0)))  # a signal stops the sim here
    r = m.report()
    assert r.periods == 1 and r.min_clearance_m == pytest.approx(0.5) and r.p_ned_m == (0.0, 0.0, 0.0)


def test_numpy_path_matches_the_plain_one():
    obstacles = [Obstacle(f"o{i}", (math.cos(i) * 20.0, math.sin(i) * 20.0, -0.1 * i), (0.1 * i, -0.2, 0.05),
                          0.1 + 0.01 * i) for i in range(120)]
    plain, vec = RefereeMeter(0.4, numpy_above=1000), RefereeMeter(0.4, numpy_above=50)
    for m in (plain, vec):
        m.set_obstacles(obstacles, 0.01)
        for k in range(5, 60):
            period(m, k, (0.01 * k, -0.02 * k, -3.0))
    a, b = plain.report(), vec.report()
    assert a.nearest_id == b.nearest_id
    assert a.min_clearance_m == pytest.approx(b.min_clearance_m, abs=1e-12)


def test_drops_are_counted_per_class_and_in_total():
    m = RefereeMeter(0.4)
    m.record_drop(Drop.NOT_JSON)
    m.record_drop(Drop.NOT_JSON)
    m.record_drop(Drop.OVERSIZE)
    assert m.drops == 3 and m.drops_by_class["not_json"] == 2 and m.report().drops == 3


def test_saturation_needs_armed_and_a_command_at_a_limit():
    assert is_saturated((0.5, 0.5, 1.0, 0.5), True)
    assert is_saturated((0.0, 0.5, 0.5, 0.5), True)
    assert not is_saturated((0.5, 0.5, 0.99, 0.01), True)
    assert not is_saturated((0.0, 0.0, 0.0, 0.0), False)


# -------------------------------------------------------------------------------------------------- wire


def sample_report(**kw: object) -> Report:
    base = Report(7, 0.14, 0.16, -0.031, "o3", True, True, 12.5, 10, 3, (1.0, -2.0, -10.5), 2)
    return base._replace(**kw)


def test_encode_decode_round_trip_and_the_exact_payload():
    for r in (sample_report(), sample_report(min_clearance_m=None, nearest_id=None, contact=False, collided=False),
              sample_report(min_clearance_m=0.25, contact=False), sample_report(periods=0, saturated_periods=0)):
        data = encode_report(r)
        assert decode_report(data) == r
        assert b" " not in data
    obj = json.loads(encode_report(sample_report()))
    assert obj == {"seq": 7, "t0_s": 0.14, "t1_s": 0.16, "min_clearance_m": -0.031, "nearest_id": "o3",
                   "contact": True, "collided": True, "max_tilt_deg": 12.5, "periods": 10, "saturated_periods": 3,
                   "p_ned_m": [1.0, -2.0, -10.5], "drops": 2, "q_wxyz": [1.0, 0.0, 0.0, 0.0]}


def test_a_meter_report_round_trips_bit_exactly():
    m = RefereeMeter(0.4)
    m.set_obstacles([Obstacle("o1", (0.1234567891, 0.0, 0.0), radius_m=0.1)], 0.0)
    period(m, 0, (0.0, 0.0, 0.0))
    r = m.report()
    d = decode_report(encode_report(r))
    assert d is not None and d.min_clearance_m == r.min_clearance_m and d.contact


def _mutated(**changes: object) -> bytes:
    obj = json.loads(encode_report(sample_report()))
    for k, v in changes.items():
        if v is KeyError:
            del obj[k]
        else:
            obj[k] = v
    return json.dumps(obj).encode()


@pytest.mark.parametrize("payload", [
    b"", b"null", b"[]", b"{}", b"\xff\xfe", b"\xef\xbb\xbf" + encode_report(sample_report()),
    encode_report(sample_report())[:-1], b"{" * 100_000, b" " * 5000,
    encode_report(sample_report())[:-1] + b',"extra":1}',
    encode_report(sample_report())[:-1] + b',"seq":8}',  # duplicate key
    encode_report(sample_report()).replace(b"-0.031", b"NaN"),
    encode_report(sample_report()).replace(b"12.5", b"Infinity"),
    _mutated(seq=-1), _mutated(seq=True), _mutated(seq=1.0), _mutated(seq=2**63),
    _mutated(t0_s="0"), _mutated(t1_s=0.1), _mutated(t0_s=1e400), _mutated(t1_s=None),
    _mutated(min_clearance_m="x"), _mutated(min_clearance_m=None),  # id without a clearance
    _mutated(nearest_id=None), _mutated(nearest_id=""), _mutated(nearest_id="a\nb"), _mutated(nearest_id=3),
    _mutated(nearest_id="x" * 65),
    _mutated(contact=1), _mutated(contact=False),  # negative clearance without contact
    _mutated(collided=False),  # contact without collided
    _mutated(max_tilt_deg=-1.0), _mutated(max_tilt_deg=181.0), _mutated(max_tilt_deg=True),
    _mutated(periods=-1), _mutated(periods=2), _mutated(saturated_periods=11), _mutated(periods=1.5),
    _mutated(p_ned_m=[1.0, 2.0]), _mutated(p_ned_m=[1.0, 2.0, "3"]), _mutated(p_ned_m=[[1.0], 2.0, 3.0]),
    _mutated(p_ned_m={"n": 1}), _mutated(p_ned_m=[1.0, 2.0, 1e10]),
    _mutated(drops=-1), _mutated(drops=None), _mutated(seq=KeyError), _mutated(drops=KeyError),
    _mutated(q_wxyz=KeyError), _mutated(q_wxyz=[1.0, 0.0, 0.0]), _mutated(q_wxyz=[0.5, 0.0, 0.0, 0.0]),
    _mutated(q_wxyz=[2.0, 0.0, 0.0, 0.0]), _mutated(q_wxyz=[1.0, 0.0, 0.0, "0"]), _mutated(q_wxyz=None),
    b'{"seq": 1' + b"0" * 5000 + b"}",
])  # fmt: skip
def test_decode_rejects_malformed_input_without_raising(payload):
    assert decode_report(payload) is None


def test_decode_rejects_non_bytes_and_accepts_integer_numbers():
    assert decode_report("{}") is None  # type: ignore[arg-type]
    assert decode_report(None) is None  # type: ignore[arg-type]
    d = decode_report(_mutated(t0_s=0, t1_s=1, max_tilt_deg=0, p_ned_m=[0, 0, -1]))
    assert d is not None and d.t1_s == 1.0 and type(d.t1_s) is float and d.p_ned_m == (0.0, 0.0, -1.0)


def test_encoding_is_what_json_dumps_gives_and_rejects_non_finite():
    for r in (sample_report(), sample_report(min_clearance_m=None, nearest_id=None, contact=False),
              sample_report(nearest_id='a"b\\c', p_ned_m=(1e-7, -123456.123456789, 0.0), t1_s=1e-5),
              sample_report(max_tilt_deg=0.1 + 0.2)):
        obj = {k: (list(v) if k in ("p_ned_m", "q_wxyz") else v) for k, v in r._asdict().items()}
        obj["max_tilt_deg"] = round(obj["max_tilt_deg"], 6)
        obj["p_ned_m"] = [round(v, 6) for v in obj["p_ned_m"]]
        assert encode_report(r) == json.dumps(obj, separators=(",", ":"), ensure_ascii=False).encode()
    for bad in (sample_report(min_clearance_m=math.nan), sample_report(t1_s=math.inf),
                sample_report(p_ned_m=(0.0, -math.inf, 0.0))):
        with pytest.raises(ValueError):
            encode_report(bad)
