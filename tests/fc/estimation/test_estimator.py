"""TruthEstimator: HIL_STATE_QUATERNION -> VehicleState, as geometry converts it, and bad states rejected."""

from __future__ import annotations

import math
import random

import pytest

from fc.contracts.geometry import geodetic_to_ned
from fc.contracts.hil_codec import HilStreamParser, encode_hil_state_quaternion
from fc.estimation.estimator import HomeOrigin, TruthEstimator

HOME = HomeOrigin(47.397742, 8.545594, 488.0)


def test_state_is_the_geodetic_conversion_bit_for_bit() -> None:
    rng = random.Random(3)
    est = TruthEstimator(HOME)
    for _ in range(200):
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
    assert est.rejected == 1 and est.state() is good
