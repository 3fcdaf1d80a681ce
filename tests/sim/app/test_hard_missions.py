"""The hard scenes (missions/hard-*.yaml): each flies in process and succeeds (capture, no contact, clearance above
the mission's bound, the follow band), and each scene of the avoidance suite (hard-trap-*, hard-movers-*) is proved
feasible offline (sim/app/feasibility.py: a time-expanded 3-D A* over the true obstacle motion with a 0.5 m margin
inside the fence and above the floor).

Both controllers fly every scene, on the onboard EKF (the default estimator: what `quadsitl simulate` flies), the
realistic case the avoidance is judged on: all 30 flights pass (fc/avoidance/README.md has the results on both
estimators)."""

import functools
from pathlib import Path

import pytest

from sim.app.feasibility import prove
from sim.app.simulate import load_checked, simulate

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
HARD = sorted(MISSIONS.glob("hard-*.yaml"))
SUITE = [p for p in HARD if p.stem.startswith(("hard-trap-", "hard-movers-"))]
CONTROLLERS = ("st_smc", "nt_st_smc")
# Measured failures of the current avoidance on the EKF (the flights below), expected to fail until fixed: not strict,
# so a fix shows as XPASS (then remove the entry; fc/avoidance/README.md has the table, truth and EKF). None now.
KNOWN_FAILING: dict[tuple[str, str], str] = {}


@functools.cache
def flown(path, controller):
    return simulate(load_checked(path), controller=controller)  # the default estimator: the onboard EKF


def test_the_suite_covers_every_failure_class():
    stems = {p.stem for p in SUITE}
    for cls in ("trap-window", "trap-under", "trap-deep-u", "movers-overtake-pair", "movers-tube-headon",
                "movers-stop-in-gap"):
        assert sum(f"hard-{cls}" in s for s in stems) >= 2, cls
    assert sum("wind" in s for s in stems) >= 5
    assert len(HARD) >= 12


def _flights():
    return [pytest.param(path, c, id=f"{path.stem}-{c}") for path in HARD for c in CONTROLLERS]


@pytest.mark.parametrize(("path", "controller"), _flights())
def test_hard_mission_succeeds(path, controller, request):
    known = KNOWN_FAILING.get((path.stem, controller))
    if known is not None:
        request.applymarker(pytest.mark.xfail(reason=known, strict=False))
    mission = load_checked(path)
    r = flown(path, controller)
    assert not r["collided"]
    assert r["min_clearance_m"] is None or r["min_clearance_m"] >= mission.success.min_clearance_m
    assert r["capture_time_s"] is not None and r["capture_time_s"] <= mission.success.capture_within_s
    assert r["follow_max_m"] is not None and r["follow_max_m"] <= mission.success.follow_radius_m
    assert r["success"]


@pytest.mark.parametrize("path", SUITE, ids=lambda p: p.stem)
def test_hard_scene_is_feasible_by_construction(path):
    proof = prove(load_checked(path))
    assert proof.feasible, proof
    assert proof.min_clearance_m is not None and proof.min_clearance_m >= 0.3  # 0.5 m at nodes and midpoints
