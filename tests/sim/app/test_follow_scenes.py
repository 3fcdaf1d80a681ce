"""The hard follow scenes fly in process with both controllers: the follow goal leads a turning target (issue 15).

missions/hard-follow-*.yaml: a circle at 1.5 m/s, a square loop with sharp corners at 1.45 m/s and a static
target crowded from three sides. Before the leading goal the circle's follow median was 1.36 m and the corners'
1.01 m (the goal trailed the target by the reference generator's lag).
"""

import functools
from pathlib import Path

import pytest

from sim.app.simulate import load_checked, simulate

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
CONTROLLERS = ("st_smc", "nt_st_smc")


@functools.cache
def flown(name, controller):
    return simulate(load_checked(MISSIONS / f"{name}.yaml"), controller=controller)


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("name", ("hard-follow-circle", "hard-follow-corners"))
def test_a_turning_target_is_followed_within_0_3_m_median(name, controller):
    r = flown(name, controller)
    assert r["success"] and r["capture_time_s"] is not None
    assert r["follow_median_m"] < 0.3
    assert r["follow_max_m"] < 2.0


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_a_crowded_static_target_keeps_the_follow_band_without_contact(controller):
    r = flown("hard-follow-crowded", controller)
    assert r["success"] and not r["collided"] and r["min_clearance_m"] > 0.0
    # the bar: the follow band (the judge's follow median 0.5 m and radius 2 m, success above) is kept
    assert r["follow_median_m"] < 0.5 and r["follow_max_m"] < 2.0
