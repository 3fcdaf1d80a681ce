"""The geofence check: inside or why not, the nearest point inside, the ceiling; all about home."""

import math

import pytest

from fc.config.tree import FenceConfig
from fc.flight.geofence import PHYSICAL_HOR_DIST_M, PHYSICAL_VER_DIST_M, FenceVerdict, Geofence

HOME = (10.0, -5.0, -2.0)


def fence(**kw):
    return Geofence(FenceConfig(**kw))


def at(dn, de, dd, home=HOME):
    return (home[0] + dn, home[1] + de, home[2] + dd)


def test_the_default_fence_is_off_and_only_the_physical_limits_apply():
    f = Geofence(FenceConfig())
    assert not f.enabled and f.action == "hold"
    assert f.check(at(5000.0, 5000.0, -900.0), HOME) is FenceVerdict.INSIDE
    assert f.check(at(PHYSICAL_HOR_DIST_M + 1.0, 0.0, 0.0), HOME) is FenceVerdict.PHYSICAL
    assert f.check(at(0.0, 0.0, -PHYSICAL_VER_DIST_M - 1.0), HOME) is FenceVerdict.PHYSICAL
    assert f.check((0.0, 0.0, -1e38), HOME) is FenceVerdict.PHYSICAL
    assert f.ceiling_d_m(HOME) is None


@pytest.mark.parametrize("p", [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)])
def test_a_non_finite_point_is_never_inside(p):
    assert fence().check(p, HOME) is FenceVerdict.NOT_FINITE
    assert fence(max_hor_dist_m=50.0).clamp(p, HOME) == HOME


def test_max_vertical_distance_is_height_above_home():
    f = fence(max_ver_dist_m=20.0)
    assert f.enabled
    assert f.check(at(0.0, 0.0, -19.9), HOME) is FenceVerdict.INSIDE
    assert f.check(at(0.0, 0.0, -20.1), HOME) is FenceVerdict.MAX_VER_DIST
    assert f.check(at(0.0, 0.0, 50.0), HOME) is FenceVerdict.INSIDE  # below home: not this limit
    assert FenceVerdict.MAX_VER_DIST.vertical and not FenceVerdict.MAX_HOR_DIST.vertical


def test_max_horizontal_distance_is_a_cylinder_about_home():
    f = fence(max_hor_dist_m=30.0)
    assert f.check(at(21.0, 21.0, -5.0), HOME) is FenceVerdict.INSIDE  # 29.7 m
    assert f.check(at(22.0, 22.0, -5.0), HOME) is FenceVerdict.MAX_HOR_DIST  # 31.1 m
    assert f.check((-20.0, 0.0, -5.0), HOME) is FenceVerdict.MAX_HOR_DIST  # 30.4 m from home
    assert f.check((-20.0, 0.0, -5.0), None) is FenceVerdict.INSIDE  # no home: about the local origin


def test_the_box_bounds_only_its_axes_of_nonzero_size():
    f = fence(box_n_min_m=-10.0, box_n_max_m=20.0, box_d_min_m=-15.0)
    assert f.check(at(-10.0, 500.0, -15.0), HOME) is FenceVerdict.INSIDE  # East is off
    assert f.check(at(20.5, 0.0, -1.0), HOME) is FenceVerdict.BOX_NORTH
    assert f.check(at(0.0, 0.0, -15.5), HOME) is FenceVerdict.BOX_DOWN
    assert f.check(at(0.0, 0.0, 3.0), HOME) is FenceVerdict.BOX_DOWN  # below home: D max is 0
    e = fence(box_e_min_m=-1.0, box_e_max_m=1.0)
    assert e.check(at(0.0, -1.5, 0.0), HOME) is FenceVerdict.BOX_EAST
    assert FenceVerdict.BOX_DOWN.vertical


def test_clamp_is_the_nearest_point_inside_by_the_margin_and_leaves_inside_points():
    f = fence(max_hor_dist_m=30.0, max_ver_dist_m=20.0, margin_m=2.0)
    inside = (10.1, -4.7, -5.3)  # (p - home) + home would round
    assert f.clamp(inside, HOME) is inside
    c = f.clamp(at(60.0, 80.0, -40.0), HOME)  # 100 m out at 40 m
    assert c == pytest.approx(at(16.8, 22.4, -18.0))
    assert f.check(c, HOME) is FenceVerdict.INSIDE


def test_clamp_in_a_box_keeps_within_every_bounded_axis():
    f = fence(box_n_min_m=-10.0, box_n_max_m=10.0, box_e_min_m=-5.0, box_e_max_m=5.0, box_d_min_m=-8.0,
              box_d_max_m=1.0, margin_m=1.0)
    assert f.clamp(at(50.0, -50.0, -50.0), HOME) == pytest.approx(at(9.0, -4.0, -7.0))
    tight = fence(box_n_min_m=-0.5, box_n_max_m=0.5, margin_m=1.0)  # margin larger than the box: home
    assert tight.clamp(at(3.0, 0.0, 0.0), HOME) == pytest.approx(HOME)


def test_the_ceiling_is_the_lower_of_the_height_limit_and_the_box_top_less_the_margin():
    assert fence(max_ver_dist_m=20.0, margin_m=1.0).ceiling_d_m(HOME) == HOME[2] - 19.0
    assert fence(max_ver_dist_m=20.0, box_d_min_m=-12.0, margin_m=1.0).ceiling_d_m(HOME) == HOME[2] - 11.0
    assert fence(max_hor_dist_m=20.0).ceiling_d_m(HOME) is None


def test_gf_action_maps_to_the_supervisor_and_a_breach_on_the_ground_does_nothing():
    from typing import get_args

    from fc.config.tree import FenceAction
    from fc.flight.failsafe import FailsafeAction, FailsafeReason, conditions, decide, fence_action

    expected = {"none": FailsafeAction.NONE, "warn": FailsafeAction.NONE, "hold": FailsafeAction.HOLD,
                "rtl": FailsafeAction.RTL, "land": FailsafeAction.LAND}
    assert set(get_args(FenceAction)) == set(expected)
    breach = FailsafeReason.GEOFENCE_BREACH
    for text, action in expected.items():
        requested = fence_action(FenceConfig(action=text))
        assert decide(breach, conditions(requested, True, True, False)) is action, text
        assert decide(breach, conditions(requested, False, True, False)) is FailsafeAction.NONE, text
    assert decide(breach, conditions(FailsafeAction.RTL, True, False, False)) is FailsafeAction.LAND  # no home
