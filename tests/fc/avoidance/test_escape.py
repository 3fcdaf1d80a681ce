"""Tests of the local-minimum detectors and the escape (fc/avoidance/escape.py, control.md 4.2)."""

from __future__ import annotations

import pytest

from fc.avoidance.config import ApfConfig
from fc.avoidance.escape import LocalMinimumEscape

GOAL = (30.0, 0.0, -12.0)  # 30 m North of the vehicle at (0, 0, -12)


def _stall(escape: LocalMinimumEscape, t0: float, t1: float, goal=GOAL) -> float | None:
    """Hover at the origin from t0 to t1 (50 Hz); the first time an escape runs, or None."""
    for k in range(round((t1 - t0) / 0.02) + 1):
        t = t0 + 0.02 * k
        if escape.update(t, 0.0, 0.0, -12.0, 0.0, 0.0, 0.0, goal):
            return t
    return None


def test_a_stall_far_from_the_goal_is_detected_after_lm_stall_s() -> None:
    escape = LocalMinimumEscape(ApfConfig(), enabled=True)
    assert _stall(escape, 0.0, 2.5) == pytest.approx(2.0, abs=0.03)
    assert escape.escapes == 1
    assert escape.subgoal == pytest.approx((0.0, 5.0, -12.0))  # 5 m right of the northbound goal line


def test_the_escape_runs_for_escape_s_then_the_detectors_restart() -> None:
    escape = LocalMinimumEscape(ApfConfig(), enabled=True)
    t = _stall(escape, 0.0, 2.5)
    assert t is not None
    assert escape.update(t + 2.9, 0.0, 0.0, -12.0, 0.0, 0.0, 0.0, GOAL)
    assert not escape.update(t + 3.01, 0.0, 0.0, -12.0, 3.0, 0.0, 0.0, GOAL)
    assert escape.subgoal is None and escape.escapes == 1


def test_a_stall_near_the_goal_is_not_a_local_minimum() -> None:
    escape = LocalMinimumEscape(ApfConfig(), enabled=True)
    assert _stall(escape, 0.0, 10.0, goal=(0.5, 0.0, -12.0)) is None  # within lm_dist_m


def test_no_progress_is_detected_only_beyond_rho_0() -> None:
    far = LocalMinimumEscape(ApfConfig(), enabled=True)
    near = LocalMinimumEscape(ApfConfig(), enabled=True)
    hits_far = [far.update(0.02 * k, 0.0, 0.0, -12.0, 0.5, 0.0, 0.0, (0.0, 20.0, -12.0)) for k in range(300)]
    hits_near = [near.update(0.02 * k, 0.0, 0.0, -12.0, 0.5, 0.0, 0.0, (0.0, 3.0, -12.0)) for k in range(500)]
    assert 0.02 * hits_far.index(True) == pytest.approx(5.0, abs=0.03)
    assert not any(hits_near)


def test_a_clock_going_backwards_restarts_the_timers() -> None:
    escape = LocalMinimumEscape(ApfConfig(), enabled=True)
    assert _stall(escape, 0.0, 1.9) is None
    assert _stall(escape, 0.5, 2.4) is None  # restarted at 0.5 s: no detection before 2.5 s
    assert escape.update(2.5, 0.0, 0.0, -12.0, 0.0, 0.0, 0.0, GOAL)


def test_disabled_or_without_a_goal_nothing_is_detected() -> None:
    off = LocalMinimumEscape(ApfConfig(), enabled=False)
    assert _stall(off, 0.0, 10.0) is None and off.escapes == 0
    on = LocalMinimumEscape(ApfConfig(), enabled=True)
    assert not any(on.update(0.02 * k, 0.0, 0.0, -12.0, 0.0, 0.0, 0.0, None) for k in range(500))


def test_reset_forgets_the_count_and_the_escape() -> None:
    escape = LocalMinimumEscape(ApfConfig(), enabled=True)
    _stall(escape, 0.0, 2.5)
    escape.reset()
    assert escape.escapes == 0 and escape.subgoal is None
    assert not escape.update(0.0, 0.0, 0.0, -12.0, 0.0, 0.0, 0.0, GOAL)
