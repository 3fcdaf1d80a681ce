"""TruthEstimator: HIL_STATE_QUATERNION -> VehicleState, as geometry converts it, and bad states rejected."""

from __future__ import annotations

import math
import random

import pytest

from fc.contracts.geometry import geodetic_to_ned
from fc.contracts.hil_codec import HilStreamParser, encode_hil_state_quaternion
from fc.estimation.estimator import (
    MAX_TIME_STEP_S,
    TIME_RESTART_RUN,
    HomeOrigin,
    Reject,
    TruthEstimator,
    reject_reason,
)

HOME = HomeOrigin(47.397742, 8.545594, 488.0)


def test_state_is_the_geodetic_conversion_bit_for_bit() -> None:
    rng = random.Random(3)
    for _ in range(200):
        est = TruthEstimator(HOME)  # each at its own random time (a fresh clock)
        lat_e7 = round(HOME.lat_deg * 1e7) + rng.randrange(-50_000, 50_000)
        lon_e7 = round(HOME.lon_deg * 1e7) + rng.randrange(-50_000, 50_000)
        alt_mm = rng.randrange(400_000, 600_000)
        v = (rng.randrange(-3000, 3000), rng.randrange(-3000, 3000), rng.randrange(-3000, 3000))
        q = tuple(rng.uniform(-1.0, 1.0) for _ in range(4))
        n = math.sqrt(sum(c * c for c in q))
        q = tuple(c / n for c in q)
        rates = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5))
        t_us = rng.randrange(10**9)
        assert est.update_hil_state(t_us, q, rates, lat_e7, lon_e7, alt_mm, v)
        st = est.state()
        assert st is not None
        assert st.t_s == t_us * 1e-6
        assert st.p_ned_m == geodetic_to_ned(lat_e7 * 1e-7, lon_e7 * 1e-7, alt_mm * 1e-3, HOME.lat_deg,
                                             HOME.lon_deg, HOME.alt_m)
        assert st.v_ned_m_s == (v[0] * 0.01, v[1] * 0.01, v[2] * 0.01)
        assert st.w_frd_rad_s == rates
        assert math.sqrt(sum(c * c for c in st.q_wxyz)) == pytest.approx(1.0, abs=1e-15)


def test_decoded_frames_and_int_values_are_taken() -> None:
    est = TruthEstimator(HOME)
    frame = encode_hil_state_quaternion(0, 1, 51, 2_000_000, (1.0, 0.0, 0.0, 0.0), 0.1, 0.2, 0.3,
                                        473977420, 85455940, 498000, 100, -200, 50, 0, 0, 0, 0, -9810)
    (f,) = HilStreamParser().feed(frame)
    assert f.fields is not None and est.update_hil_fields(f.fields)
    st = est.state()
    assert st is not None and st.t_s == 2.0 and st.v_ned_m_s == (1.0, -2.0, 0.5)
    assert st.p_ned_m[2] == pytest.approx(-10.0)
    # plain ints where floats go (a script's quaternion (1, 0, 0, 0)) are fine too
    assert est.update_hil_state(3_000_000, (1, 0, 0, 0), (0, 0, 0), 473977420, 85455940, 498000, (0, 0, 0))
    st = est.state()
    assert st is not None and st.q_wxyz == (1.0, 0.0, 0.0, 0.0) and st.w_frd_rad_s == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("q, rates", [
    ((0.9, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),  # not a unit quaternion
    ((math.nan, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ((1.0, 0.0, 0.0, 0.0), (math.inf, 0.0, 0.0)),
    ((1.0, 0.0, 0.0, 0.0), (0.0, math.nan, 0.0)),
])
def test_a_bad_state_is_rejected_counted_and_the_last_good_one_kept(q, rates) -> None:
    est = TruthEstimator(HOME)
    assert est.update_hil_state(1000, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 473977420, 85455940, 488000, (0, 0, 0))
    good = est.state()
    assert not est.update_hil_state(2000, q, rates, 473977420, 85455940, 488000, (0, 0, 0))
    assert est.rejected_total == 1 and est.state() is good


LAT, LON, ALT = 473977420, 85455940, 488000
GOOD = (1000, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), LAT, LON, ALT, (0, 0, 0))


def _with(**kw):
    t, q, rates, lat, lon, alt, v = GOOD
    return (kw.get("t", t), kw.get("q", q), kw.get("rates", rates), kw.get("lat", lat), kw.get("lon", lon),
            kw.get("alt", alt), kw.get("v", v))


@pytest.mark.parametrize("bad, reason", [
    (_with(q=(math.nan, 0.0, 0.0, 0.0)), Reject.NON_FINITE),
    (_with(q=(math.inf, 0.0, 0.0, 0.0)), Reject.NON_FINITE),
    (_with(rates=(0.0, 0.0, -math.inf)), Reject.NON_FINITE),
    (_with(q=(0.5, 0.5, 0.5, 0.4)), Reject.NON_UNIT_QUATERNION),
    (_with(q=(0.0, 0.0, 0.0, 0.0)), Reject.NON_UNIT_QUATERNION),
    (_with(rates=(150.0, 0.0, 0.0)), Reject.RATE),
    (_with(rates=(0.0, -3.4e38, 0.0)), Reject.RATE),
    (_with(lat=900_000_001), Reject.LAT_LON),
    (_with(lat=-(2**31)), Reject.LAT_LON),
    (_with(lon=1_800_000_001), Reject.LAT_LON),
    (_with(lon=2**31 - 1), Reject.LAT_LON),
    (_with(alt=-(2**31)), Reject.ALTITUDE),
    (_with(alt=2**31 - 1), Reject.ALTITUDE),
    (_with(alt=-1_000_001), Reject.ALTITUDE),
    (_with(v=(10001, 0, 0)), Reject.SPEED),
    (_with(v=(0, 0, -32768)), Reject.SPEED),
    (_with(t=2**64 - 1), Reject.TIME_JUMP),
    (_with(t=1000 + round(MAX_TIME_STEP_S * 1e6) + 1), Reject.TIME_JUMP),
    (_with(t=999), Reject.TIME_BACKWARDS),
    (_with(t=0), Reject.TIME_BACKWARDS),
])
def test_an_absurd_state_is_rejected_with_its_reason_and_the_last_good_one_kept(bad, reason) -> None:
    est = TruthEstimator(HOME)
    assert est.update_hil_state(*GOOD)
    good = est.state()
    assert not est.update_hil_state(*bad)
    assert est.state() is good and est.last_reject is reason
    assert est.rejected[reason] == 1 and est.rejected_total == 1
    assert est.update_hil_state(*_with(t=3000))  # the next good one is taken
    assert est.last_reject is None and est.state() is not good


def test_the_first_state_may_not_be_at_the_end_of_time() -> None:
    est = TruthEstimator(HOME)
    assert not est.update_hil_state(*_with(t=2**64 - 1))
    assert est.state() is None and est.rejected[Reject.TIME_JUMP] == 1


def test_edges_of_the_bounds_are_taken() -> None:
    est = TruthEstimator(HOME)
    assert est.update_hil_state(*_with(t=0, lat=900_000_000, lon=-1_800_000_000, alt=-1_000_000,
                                       v=(10000, -10000, 0), rates=(99.9, -99.9, 0.0)))
    assert est.update_hil_state(*_with(t=round(MAX_TIME_STEP_S * 1e6)))  # exactly one max step later
    assert est.update_hil_state(*_with(t=round(MAX_TIME_STEP_S * 1e6)))  # the same time again
    assert est.rejected_total == 0


def test_a_restarted_sim_clock_is_taken_after_a_run_in_order() -> None:
    est = TruthEstimator(HOME)
    assert est.update_hil_state(*_with(t=500_000_000))
    for k in range(TIME_RESTART_RUN - 1):  # the sim restarted at 0, 2 ms steps
        assert not est.update_hil_state(*_with(t=2000 * k))
    assert est.rejected[Reject.TIME_BACKWARDS] == TIME_RESTART_RUN - 1
    assert est.update_hil_state(*_with(t=2000 * (TIME_RESTART_RUN - 1)))
    assert est.time_restarts == 1 and est.state().t_s == 2000 * (TIME_RESTART_RUN - 1) * 1e-6
    assert est.update_hil_state(*_with(t=2000 * TIME_RESTART_RUN))


def test_times_out_of_order_among_themselves_are_never_taken() -> None:
    est = TruthEstimator(HOME)
    assert est.update_hil_state(*_with(t=500_000_000))
    rng = random.Random(5)
    for _ in range(10 * TIME_RESTART_RUN):
        assert not est.update_hil_state(*_with(t=rng.randrange(0, 400_000_000)))
    assert est.time_restarts == 0 and est.state().t_s == 500.0


def test_reset_forgets_the_state_and_its_clock() -> None:
    est = TruthEstimator(HOME)
    assert est.update_hil_state(*_with(t=500_000_000))
    est.reset()
    assert est.state() is None
    assert est.update_hil_state(*_with(t=0))


def test_reject_reason_agrees_with_the_fast_check_on_random_fields() -> None:
    rng = random.Random(11)
    est = TruthEstimator(HOME)
    extremes = [0, 1, -1, 2**31 - 1, -(2**31), 2**63, 10**6]
    floats = [0.0, 1.0, -1.0, 0.5, math.nan, math.inf, -math.inf, 1e38, 99.0, 101.0, 0.9995]
    for _ in range(5000):
        q = tuple(rng.choice(floats) if rng.random() < 0.3 else c for c in (1.0, 0.0, 0.0, 0.0))
        rates = tuple(rng.choice(floats) if rng.random() < 0.3 else 0.0 for _ in range(3))
        ints = [rng.choice(extremes) + rng.choice((LAT, 0)) if rng.random() < 0.2 else x for x in (LAT, LON, ALT)]
        v = tuple(rng.choice(extremes) if rng.random() < 0.2 else 0 for _ in range(3))
        t = rng.choice([0, 2**64 - 1, rng.randrange(0, 2 * 10**6)])
        lo, hi = est._t_lo_us, est._t_hi_us
        fields = (t, q, *rates, *ints, *v)
        want = reject_reason(fields, lo, hi)
        took = est.update_hil_fields(fields)
        assert took == (want is None) or est.time_restarts > 0
