"""The local planner's grid search (fc.avoidance.planner): the ways out of traps, waiting, the budget."""

import math

import pytest

from fc.avoidance.planner import RASTER_WORK, GridSearch, Movers, Plan, PlannerLimits, Scene, SearchStatus, Sphere

R_UAV = 0.4
BOX = ((-40.0, -40.0, -30.0), (60.0, 40.0, -2.5))  # NED; the floor at D -2.5 m


def wall(n, es, ds, r=2.5, skip=()):
    return tuple(Sphere(n, e, d, r + R_UAV) for e in es for d in ds if (e, d) not in skip)


COLS = [-18 + 4 * k for k in range(10)]


def run(scene, lim=None, per_step=50):
    search = GridSearch(scene, lim or PlannerLimits())
    steps = 0
    while search.step(per_step) is SearchStatus.SEARCHING:
        steps += 1
        assert steps < 10_000
    return search


def clearance(plan_pts, statics, movers=None):
    """Smallest clearance beyond r + r_uav along the plan, sampled every 0.05 s."""
    best = math.inf
    t_end = plan_pts[-1][0]
    n = int(t_end / 0.05) + 1
    plan = Plan(tuple(plan_pts), True)
    for k in range(n + 1):
        t = min(k * 0.05, t_end)
        (x, y, z), _ = plan.at(t)
        for s in statics:
            best = min(best, math.dist((x, y, z), (s.x, s.y, s.z)) - s.r)
        if movers is not None:
            best = min(best, movers.clearance_m(x, y, z, t))
    return best


def test_finds_the_window_off_to_one_side_and_above():
    # GIVEN a closed wall at N 20 whose only window is 8 m left and 6 m above the straight line
    statics = wall(20, COLS, [0 - 4 * k for k in range(7)], skip=((-10, -16), (-6, -16)))
    scene = Scene((16.0, 0.0, -10.0), (36.0, 0.0, -10.0), (0, 0, 0), statics, Movers(0.2, ((),), ()), *BOX)
    # WHEN planning from in front of the wall
    s = run(scene, PlannerLimits(nodes=6000))
    # THEN the plan reaches the goal through the window, with the margin
    assert s.status is SearchStatus.FOUND and s.plan.reached
    crossing = [p for p in s.plan.points if 19.0 <= p[1] <= 21.0]
    assert crossing and all(-11.5 <= p[2] <= -4.5 and -18 <= p[3] <= -14 for p in crossing)
    assert clearance(s.plan.points, statics) >= 0.5 - 0.45  # nodes and midpoints at the margin, a 1 m lattice
    assert s.expanded <= 6000


def test_goes_down_under_a_wide_wall():
    # GIVEN a wall two rows deep spanning the fence, its lowest surface at D -5.5 m, the floor at D -2.5 m
    rows = [-8 - 4 * k for k in range(5)]
    statics = wall(20, COLS, rows) + wall(24, COLS, rows)
    scene = Scene((16.0, 0.0, -10.0), (36.0, 0.0, -10.0), (0, 0, 0), statics, Movers(0.2, ((),), ()), *BOX)
    s = run(scene)
    # THEN the plan passes under it, above the floor
    assert s.status is SearchStatus.FOUND
    under = [p for p in s.plan.points if 19.5 <= p[1] <= 24.5]
    assert under and all(p[3] >= -5.5 for p in under)
    assert all(p[3] <= -2.5 for p in s.plan.points)
    assert clearance(s.plan.points, statics) >= 0.05


def test_gets_out_of_a_deep_u_with_the_target_behind_its_bottom():
    statics = []
    for d in (-7, -10, -13):
        for n in [14 + 2.4 * k for k in range(6)]:
            statics += [Sphere(n, -6, d, 1.9), Sphere(n, 6, d, 1.9)]
        statics += [Sphere(26, -6 + 2.4 * k, d, 1.9) for k in range(1, 5)]
    scene = Scene((23.0, 0.0, -10.0), (32.0, 0.0, -10.0), (0, 0, 0), tuple(statics), Movers(0.2, ((),), ()), *BOX)
    s = run(scene)
    assert s.status is SearchStatus.FOUND
    assert math.dist(s.plan.points[-1][1:], (32, 0, -10)) <= 1.0
    assert clearance(s.plan.points, statics) >= 0.05


def test_waits_outside_a_tube_for_a_head_on_mover():
    # GIVEN a tube along N (rings of r 2.5 m spheres 3.8 m off the axis E 2, D -10, every 2 m from N 20 to 30), the
    # only way through a wall, and a sphere of r 1.3 m coming down it head-on at 1 m/s, filling it
    statics = list(wall(20, COLS, [2 - 4 * k for k in range(7)], skip=((2, -10),)))
    for n in range(20, 31, 2):
        statics += [Sphere(n, 2 + de, -10 + dd, 2.9) for de in (-3.8, 0, 3.8) for dd in (-3.8, 0, 3.8) if de or dd]
    mover = Movers.constant_velocity([((30.0, 2.0, -10.0), (-1.0, 0.0, 0.0), 1.7)], 20.0, 0.2)
    scene = Scene((13.0, 2.0, -10.0), (34.0, 2.0, -10.0), (0, 0, 0), tuple(statics), mover, *BOX)
    s = run(scene, PlannerLimits(horizon_s=20.0, nodes=20000, radius_m=25.0, weight=8.0), per_step=500)
    assert s.status is SearchStatus.FOUND
    # THEN it goes through the tube only after the mover has left it (N < 18.3 at t > 11.7 s), keeping the margin
    t_through = min(p[0] for p in s.plan.points if p[1] >= 30.0)
    assert t_through > 11.7
    assert clearance(s.plan.points, (), mover) >= 0.5 - 0.45
    assert clearance(s.plan.points, statics) >= 0.05


def test_climbs_over_two_movers_overtaking_side_by_side():
    # GIVEN a goal moving North at 1.2 m/s with the vehicle on it, two spheres overtaking at 2.4 m/s on both sides
    pair = [((-6.0, 1.75, -10.0), (2.4, 0, 0), 1.7), ((-6.0, -1.75, -10.0), (2.4, 0, 0), 1.7)]
    movers = Movers.constant_velocity(pair, 8.0, 0.2)
    scene = Scene((0.0, 0.0, -10.0), (0.0, 0.0, -10.0), (1.2, 0, 0), (), movers, *BOX)
    s = run(scene, PlannerLimits(nodes=8000))
    # THEN the plan dodges vertically (not sideways into either) and keeps the margin
    assert s.status is SearchStatus.FOUND
    assert clearance(s.plan.points, (), movers) >= 0.5 - 0.45
    assert max(abs(p[3] + 10.0) for p in s.plan.points) >= 1.0


@pytest.mark.parametrize("per_step", (1, 7, 50))
def test_work_per_step_and_per_search_is_bounded(per_step):
    # GIVEN 1000 spheres on a lattice that boxes the start in completely (no way out)
    statics = tuple(Sphere(x, y, z, 0.9) for x in range(-5, 5) for y in range(-5, 5) for z in range(-15, -5))
    statics = tuple(s for s in statics if (s.x, s.y, s.z) != (0, 0, -10))
    lim = PlannerLimits(nodes=300)
    search = GridSearch(Scene((0.0, 0.0, -10.0), (30.0, 0.0, -10.0), (0, 0, 0), statics, Movers(0.2, ((),), ()), *BOX),
                        lim)
    calls = 0
    while search.status is SearchStatus.SEARCHING:
        before = search.work
        search.step(per_step)
        assert search.work - before <= max(per_step, RASTER_WORK)  # a sphere's rasterisation is not split
        calls += 1
        assert calls < 5000
    # THEN it ends (boxed in: nothing but the start) within the budget
    assert search.expanded <= lim.nodes
    assert search.status is SearchStatus.FAILED and search.plan is None


def test_partial_plan_when_the_budget_runs_out():
    statics = wall(20, COLS, [0 - 4 * k for k in range(7)], skip=((-10, -16), (-6, -16)))
    scene = Scene((16.0, 0.0, -10.0), (36.0, 0.0, -10.0), (0, 0, 0), statics, Movers(0.2, ((),), ()), *BOX)
    s = run(scene, PlannerLimits(nodes=100))
    assert s.status is SearchStatus.PARTIAL and not s.plan.reached
    assert s.expanded == 100


def test_a_follow_band_keeps_every_node_near_the_moving_goal():
    # GIVEN the overtaking pair with the goal predicted over the whole horizon, the follow search's lattice and a
    # 1.6 m band round the goal
    pair = [((-6.0, 1.75, -10.0), (2.4, 0, 0), 1.7), ((-6.0, -1.75, -10.0), (2.4, 0, 0), 1.7)]
    movers = Movers.constant_velocity(pair, 8.0, 0.2)
    scene = Scene((0.0, 0.0, -10.0), (0.0, 0.0, -10.0), (1.2, 0, 0), (), movers, *BOX, goal_horizon_s=8.0)
    lim = PlannerLimits(grid_m=0.5, wait_s=0.2, radius_m=18.0, nodes=1500, k_dev_1_m=1.0, band_m=1.6)
    s = run(scene, lim)
    # THEN it still dodges the pair (vertically), and no point of the plan leaves the band round the goal
    assert s.status is SearchStatus.FOUND
    assert clearance(s.plan.points, (), movers) >= 0.5 - 0.3
    assert max(math.dist(p[1:], (1.2 * p[0], 0.0, -10.0)) for p in s.plan.points) <= 1.6
    # AND without room in the band (movers sweeping all of it) there is no plan that reaches
    wide = [((-6.0, e, d), (2.4, 0, 0), 1.7) for e in (-3.0, 0.0, 3.0) for d in (-13.0, -10.0, -7.0)]
    scene = Scene((0.0, 0.0, -10.0), (0.0, 0.0, -10.0), (1.2, 0, 0), (), Movers.constant_velocity(wide, 8.0, 0.2),
                  *BOX, goal_horizon_s=8.0)
    assert run(scene, lim).status is not SearchStatus.FOUND
