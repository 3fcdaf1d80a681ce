"""The planner in or beside a huge obstacle: a bounded way out, the quickest free one, never through the floor."""

import math

import pytest

from fc.avoidance.apf import FLOOR_ABOVE_GROUND_M, ApfConfig, ApfPlanner, ObstacleArrays
from fc.avoidance.terms import floor_limit_m_s, full_speed_m_s, inside_exit_m_s
from fc.contracts.types import Obstacle

CFG = ApfConfig()
V, VZ = CFG.v_max_m_s, CFG.vz_max_m_s
GROUND_Z = 0.0  # home on the ground at z = 0; the floor is FLOOR_ABOVE_GROUND_M above it
FLOOR_Z = GROUND_Z - FLOOR_ABOVE_GROUND_M


def within_limits(c):
    return all(math.isfinite(x) for x in c) and math.hypot(c[0], c[1]) <= V + 1e-9 and abs(c[2]) <= VZ + 1e-9


def test_full_speed_keeps_the_direction_and_meets_one_limit():
    x, y, z = full_speed_m_s(1000.0, 0.0, 10.0, V, VZ)
    assert (x, y) == pytest.approx((V, 0.0)) and z == pytest.approx(V / 100.0)
    x, y, z = full_speed_m_s(0.0, 1.0, -1.0, V, VZ)
    assert (y, z) == pytest.approx((VZ, -VZ))
    assert full_speed_m_s(0.0, 0.0, 0.0, V, VZ) == (0.0, 0.0, 0.0)


def test_inside_exit_is_radial_when_that_is_free():
    e, depth = inside_exit_m_s(3.0, 4.0, 0.0, 10.0, 0.0, 0.0, -20.0, FLOOR_Z, V, VZ)[:3], 5.0
    assert e == pytest.approx((0.6, 0.8, 0.0))
    assert inside_exit_m_s(3.0, 4.0, 0.0, 10.0, 0.0, 0.0, -20.0, FLOOR_Z, V, VZ)[3] == pytest.approx(depth)


def test_inside_exit_does_not_go_down_through_the_floor():
    # centre 45 m above the vehicle, 5 m up: radially out is down, 5 m, into the ground
    ex, ey, ez, depth = inside_exit_m_s(0.0, 0.0, 45.0, 50.0, 1.0, 0.0, -5.0, FLOOR_Z, V, VZ)
    assert depth == pytest.approx(5.0) and ez == 0.0 and math.hypot(ex, ey) == pytest.approx(1.0)
    # without a floor (landing) radially out is the quickest
    assert inside_exit_m_s(0.0, 0.0, 45.0, 50.0, 1.0, 0.0, -5.0, None, V, VZ)[:3] == pytest.approx((0.0, 0.0, 1.0))
    # and at 60 m up, with the floor, too
    assert inside_exit_m_s(0.0, 0.0, 45.0, 50.0, 1.0, 0.0, -60.0, FLOOR_Z, V, VZ)[:3] == pytest.approx((0, 0, 1))


def test_inside_exit_is_the_quickest_not_the_shortest():
    # centre 1 m above: down is 49 m at 1.5 m/s, sideways 49.99 m at 3 m/s
    ex, ey, ez, _ = inside_exit_m_s(0.0, 0.0, 1.0, 50.0, 1.0, 0.0, -100.0, None, V, VZ)
    assert ez == 0.0 and math.hypot(ex, ey) == pytest.approx(1.0)


def test_inside_exit_goes_up_when_that_is_quicker():
    # near the top of a sphere centred 45 m below: radially out is up anyway; near its bottom, floor below: sideways
    assert inside_exit_m_s(0.0, 0.0, -45.0, 50.0, 0.0, 0.0, -60.0, FLOOR_Z, V, VZ)[:3] == pytest.approx((0, 0, -1))
    e = inside_exit_m_s(2.0, 0.0, 0.0, 50.0, 0.0, 0.0, -10.0, FLOOR_Z, V, VZ)[:3]
    assert e == pytest.approx((1.0, 0.0, 0.0))


def test_outside_is_no_exit():
    assert inside_exit_m_s(10.0, 0.0, 0.0, 5.0, 0.0, 0.0, -10.0, None, V, VZ) == (0.0, 0.0, 0.0, 0.0)
    assert inside_exit_m_s(math.nan, 0.0, 0.0, 5.0, 0.0, 0.0, -10.0, None, V, VZ)[3] == 0.0


def test_floor_limit_changes_nothing_without_a_push():
    for pz in (-30.0, -3.0, -2.0, -1.0, 0.0):
        for az in (-1.5, -0.2, 0.0, 0.3):
            assert floor_limit_m_s(az, pz, FLOOR_Z, az) == az


def test_floor_limit_stops_a_push_down_near_the_floor_and_never_limits_up():
    assert floor_limit_m_s(1.5, -2.5, FLOOR_Z, 0.0) == pytest.approx(0.5)  # 0.5 m above the floor: 0.5 m/s down
    assert floor_limit_m_s(1.5, -2.0, FLOOR_Z, 0.0) == 0.0
    assert floor_limit_m_s(1.5, -1.0, FLOOR_Z, 0.0) == 0.0  # below it: no push down at all
    assert floor_limit_m_s(-1.5, -1.0, FLOOR_Z, 0.0) == -1.5
    assert floor_limit_m_s(1.5, -30.0, FLOOR_Z, 0.0) == 1.5  # far above: free


@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
@pytest.mark.parametrize("packed", [False, True])
@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 0.0, -30.0), (3.0, 0.0, -5.0),
                                    (0.0, 0.0, 1.0), (0.0, 0.0, 40.0), (1e-12, 0.0, 0.0)])
def test_an_obstacle_on_the_vehicle_gives_a_bounded_way_out_never_down_near_the_floor(variant, packed, offset):
    planner = ApfPlanner(ApfConfig(variant=variant))
    p = (1.0, 2.0, -5.0)
    centre = tuple(a + b for a, b in zip(p, offset))
    obs = (Obstacle("big", centre, (0.0, 0.0, 0.0), 50.0), Obstacle("far", (100.0, 0.0, -5.0), (0.0, 0.0, 0.0), 1.0))
    world = ObstacleArrays.from_obstacles(obs) if packed else obs
    hold = Obstacle("goal", p, (0.0, 0.0, 0.0), 0.0)
    for k in range(3):
        out = planner.update(0.02 * k, p, (0.0, 0.0, 0.0), hold, world, ground_z_ned_m=GROUND_Z)
        c = out.v_cmd_ned_m_s
        assert within_limits(c) and out.min_rho_m < 0.0
        assert math.hypot(*c) > 1.0  # it does get out
        dp = [a - b for a, b in zip(p, centre)]
        if math.hypot(*dp) > 1e-6:
            assert sum(a * b for a, b in zip(c, dp)) >= 0.0  # never towards the centre
        if offset[2] < 0.0:  # centre above: out is not down (5 m up, floor at 2 m: down would end below it)
            assert c[2] <= 0.0


def test_both_paths_give_the_same_way_out():
    p = (1.0, 2.0, -5.0)
    obs = tuple(Obstacle(f"o{i}", (1.0 + i, 2.0, -5.0 - i), (0.0, 0.0, 0.0), 20.0 + i) for i in range(3))
    a = ApfPlanner().update(0.0, p, (0.0, 0.0, 0.0), None, obs, ground_z_ned_m=GROUND_Z).v_cmd_ned_m_s
    b = ApfPlanner().update(0.0, p, (0.0, 0.0, 0.0), None, ObstacleArrays.from_obstacles(obs),
                            ground_z_ned_m=GROUND_Z).v_cmd_ned_m_s
    assert a == pytest.approx(b, abs=1e-12)


@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
def test_a_huge_obstacle_just_above_never_pushes_the_vehicle_through_the_floor(variant):
    planner = ApfPlanner(ApfConfig(variant=variant))
    for z in (-6.0, -3.0, -2.5, -2.0, -1.5):
        p = (0.0, 0.0, z)
        big = Obstacle("big", (0.0, 0.0, z - 50.4 - 0.01), (0.0, 0.0, 0.0), 50.0)  # 1 cm clearance above
        c = planner.update(0.0, p, (0.0, 0.0, 0.0), Obstacle("goal", p), (big,), ground_z_ned_m=GROUND_Z).v_cmd_ned_m_s
        assert within_limits(c)
        assert c[2] <= max(max(FLOOR_Z, z) - z, 0.0) + 1e-12  # the floor: 2 m up, or the goal's height if lower


def test_landing_is_not_held_up_by_the_floor():
    planner = ApfPlanner()
    p = (0.0, 0.0, -1.5)  # under the floor, the goal on the ground
    c = planner.update(0.0, p, (0.0, 0.0, 0.0), Obstacle("goal", (0.0, 0.0, 0.0)), (), ground_z_ned_m=GROUND_Z)
    assert c.v_cmd_ned_m_s[2] > 0.0  # going down to it
