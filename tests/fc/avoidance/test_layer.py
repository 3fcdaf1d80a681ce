"""The local planner's layer (fc.avoidance.layer): triggers, sliced work, tracking, memory, bad input."""

import math

from fc.avoidance.apf import ApfPlanner
from fc.avoidance.config import ApfConfig
from fc.avoidance.layer import MEMORY_CELLS, PlanMode, PlannerLayer, VisitMemory
from fc.avoidance.planner import Plan
from fc.contracts.types import Obstacle

WALL = tuple(Obstacle(f"w{k}", (20.0, float(e), float(d)), (0.0, 0.0, 0.0), 2.5)
             for k, (e, d) in enumerate((e, d) for e in range(-18, 19, 4) for d in range(0, -25, -4))
             if (e, d) not in ((-10, -16), (-6, -16)))
P_STUCK = (16.0, 0.0, -10.0)
GOAL = (36.0, 0.0, -10.0)
BOX = ((-20.0, -22.0, -23.0), (50.0, 22.0, 1.0))


def test_a_stuck_field_starts_a_sliced_search_then_tracks_a_plan_through_the_window():
    cfg = ApfConfig()
    layer = PlannerLayer(cfg)
    t, dt = 0.0, 1.0 / cfg.rate_hz
    # GIVEN the vehicle hovering in front of a closed wall: nothing for pln_stuck_s
    while t < cfg.pln_stuck_s - 0.1:
        assert layer.goal(t, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX) is None
        t += dt
    # THEN a search starts, runs a slice per update (never more than the budget), and a plan is tracked
    updates = 0
    while layer.mode is not PlanMode.TRACKING:
        out = layer.goal(t, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX)
        assert out is None or out.planning
        if layer.search is not None:
            assert layer.search.work <= (updates + 1) * cfg.pln_slice and layer.search.expanded <= cfg.pln_nodes
        t += dt
        updates += 1
        assert updates < 1000
    assert layer.searches == 1 and layer.plan is not None and layer.plan.reached
    out = layer.goal(t, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX)
    assert out is not None and out.planning and out.k_p_1_s == cfg.pln_kp_1_s
    assert math.dist(out.p_ned_m, P_STUCK) < 3.0  # the carrot: just ahead on the plan, not the goal
    assert any(p[3] < -13.5 and -12 < p[2] < -4 for p in layer.plan.points)  # up and to the left: the window


def test_open_flight_never_plans():
    planner = ApfPlanner()
    target = Obstacle("t", (40.0, 0.0, -10.0))
    p, v = (0.0, 0.0, -10.0), (0.0, 0.0, 0.0)
    for i in range(600):
        out = planner.update(0.02 * i, p, v, target, (Obstacle("o", (20.0, 8.0, -10.0), radius_m=2.0),))
        v = out.v_cmd_ned_m_s
        p = tuple(a + 0.02 * b for a, b in zip(p, v, strict=True))
        assert not out.escaping
    assert planner.escapes == 0 and planner.layer is not None and planner.layer.searches == 0


def _fly_at(planner, obstacles, target, p, steps):
    """Fly the planner's command (kinematic: v = command) for `steps` updates; the trace of (p, output)."""
    v, out = (3.0, 0.0, 0.0), []
    for i in range(steps):
        o = planner.update(0.02 * i, p, v, target, obstacles, ground_z_ned_m=0.0, box_ned_m=BOX)
        out.append((p, o))
        v = o.v_cmd_ned_m_s
        p = tuple(a + 0.02 * b for a, b in zip(p, v, strict=True))
    return out


def test_a_wall_across_the_goal_line_starts_a_search_holding_before_the_field_reaches_it():
    planner = ApfPlanner()
    target = Obstacle("t", GOAL)
    # GIVEN the vehicle flying at 3 m/s at a closed wall (its spheres overlapping, surface at N 17.1 m with r_uav)
    trace = _fly_at(planner, WALL, target, (2.0, 0.0, -10.0), 300)
    first = next(k for k, (_, o) in enumerate(trace) if o.escaping)
    p0, _ = trace[first]
    layer = planner.layer
    assert layer is not None and layer.searches >= 1
    # THEN the search starts (blocked, holding) while the wall is still more than the stopping reach away ...
    assert 20.0 - 2.9 - p0[0] > 4.0
    assert trace[first][1].v_cmd_ned_m_s[0] < 3.0
    # ... and the field never comes closer to the wall than the planner's margin
    assert min(o.min_rho_m for _, o in trace) > ApfConfig().pln_margin_m


def test_spheres_the_vehicle_can_fly_between_are_the_fields_not_a_wall():
    planner = ApfPlanner()
    target = Obstacle("t", GOAL)
    # GIVEN two lone spheres astride the goal line, 10 m apart (as the paper's), and one on it
    obs = (Obstacle("a", (20.0, -5.0, -10.0), radius_m=2.0), Obstacle("b", (20.0, 5.0, -10.0), radius_m=2.0),
           Obstacle("c", (12.0, 0.3, -10.0), radius_m=2.0))
    trace = _fly_at(planner, obs, target, (0.0, 0.0, -10.0), 300)
    # THEN the field flies alone (no search)
    assert not any(o.escaping for _, o in trace) and planner.layer is not None and planner.layer.searches == 0


def test_no_goal_and_time_going_backwards_drop_the_plan():
    layer = PlannerLayer(ApfConfig())
    for k in range(200):
        layer.goal(0.02 * k, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX)
    assert layer.mode is not PlanMode.FIELD
    assert layer.goal(4.1, P_STUCK, None, (0, 0, 0), WALL, -2.0, BOX) is None and layer.mode is PlanMode.FIELD
    for k in range(200):
        layer.goal(0.02 * k, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX)
    layer.goal(1.0, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX)  # back in time: forget it all
    assert layer.mode is PlanMode.FIELD and layer.search is None and layer.plan is None


def test_bad_obstacles_do_not_crash_a_search():
    bad = (*WALL, Obstacle("nan", (math.nan, 0.0, -10.0), (0.0, 0.0, 0.0), 1.0),
           Obstacle("inf-v", (18.0, 3.0, -10.0), (math.inf, 0.0, 0.0), 1.0))
    layer = PlannerLayer(ApfConfig())
    for k in range(400):
        out = layer.goal(0.02 * k, P_STUCK, GOAL, (0, 0, 0), bad, -2.0, None)
        assert out is None or all(math.isfinite(c) for c in (*out.p_ned_m, *out.v_ned_m_s))
    assert layer.searches >= 1


def test_memory_is_bounded_and_costs_well_visited_places_most():
    mem = VisitMemory(0.5)
    for k in range(MEMORY_CELLS + 100):
        mem.visit((2.0 * k, 0.0, 0.0), 0.02)
    assert len(mem._cells) == MEMORY_CELLS
    for _ in range(400):
        mem.visit((-50.0, 0.0, 0.0), 0.02)
    assert mem.cost(-50.0, 0.0, 0.0) == 0.5 and 0.0 < mem.cost(2.0 * MEMORY_CELLS, 0.0, 0.0) < 0.01
    assert mem.cost(1000.0, 1000.0, 0.0) == 0.0


def test_planner_off_is_the_field_alone():
    assert ApfPlanner(ApfConfig(pln_nodes=0)).layer is None
    assert PlannerLayer(ApfConfig(pln_nodes=0)).goal(0.0, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX) is None


def test_work_spread_over_the_control_periods_reaches_the_same_nodes_by_the_same_update():
    cfg = ApfConfig()
    whole, spread, short = PlannerLayer(cfg), PlannerLayer(cfg), PlannerLayer(cfg)
    t, dt = 0.0, 1.0 / cfg.rate_hz
    slices: list[int] = []
    for _ in range(400):
        # GIVEN the same updates, one layer doing the whole slice in them, one getting 10 work calls (500 Hz over
        # 50 Hz) before each update, one only 7 of them and more than 10 once (the update does the rest)
        if spread.search is not None:
            before = spread.search.work
            for _ in range(10):
                w0 = spread.search.work
                spread.work(10)
                slices.append(spread.search.work - w0)
            assert spread.search.work - before <= cfg.pln_slice
        for _ in range(7 if short.searches % 2 else 12):
            short.work(10)
        outs = [layer.goal(t, P_STUCK, GOAL, (0, 0, 0), WALL, -2.0, BOX) for layer in (whole, spread, short)]
        # THEN every update sees the same goal, the same search state and the same plan
        assert outs[0] == outs[1] == outs[2]
        progress = [(s.work, s.expanded) if s is not None else None for s in (whole.search, spread.search,
                                                                               short.search)]
        assert progress[0] == progress[1] == progress[2]
        assert whole.plan == spread.plan == short.plan
        t += dt
    assert whole.searches >= 2  # the first search and replans ran through the comparison
    assert max(slices) <= -(-cfg.pln_slice // 10) and sum(slices) > 0  # a tenth of the slice per control period


def test_work_without_a_search_or_without_periods_does_nothing():
    layer = PlannerLayer(ApfConfig())
    layer.work(10)
    layer.work(0)
    assert layer.search is None and layer.searches == 0


def test_a_gap_closing_far_from_the_goal_is_waited_for_while_the_search_runs():
    cfg = ApfConfig(pln_slice=2)
    layer = PlannerLayer(cfg)
    p, goal = (0.0, 0.0, -10.0), (30.0, 0.0, -10.0)
    mover = Obstacle("m", (6.0, 0.0, -10.0), (-1.6, 0.0, 0.0), 1.35)
    # GIVEN the command predicted to run head-on into a mover 6 m ahead (the sidestep's threat list)
    layer.note_command((2.0, 0.0, 0.0), (2.0, 0.0, 0.0), [("m", -6.0, 0.0, 0.0, -1.6, 0.0, 0.0, 1.75)])
    out = layer.goal(0.0, p, goal, (0.0, 0.0, 0.0), [mover], -2.0, BOX)
    # THEN a search starts and the field holds where it started (not on towards the goal) until it ends
    assert layer.mode is PlanMode.SEARCHING and layer.search is not None
    assert out is not None and out.planning and out.p_ned_m == p and out.v_ned_m_s == (0.0, 0.0, 0.0)
    out = layer.goal(0.02, (0.1, 0.0, -10.0), goal, (0.0, 0.0, 0.0), [mover], -2.0, BOX)
    assert layer.mode is PlanMode.SEARCHING and out is not None and out.p_ned_m == p


def test_a_follow_dodge_is_tracked_as_an_offset_from_the_goal_now():
    layer = PlannerLayer(ApfConfig())
    # GIVEN a follow plan 1.5 m above a goal moving North at 1 m/s, planned from (0, 0, -10)
    pts = tuple((0.2 * k, 0.2 * k, 0.0, -10.0 - min(0.3 * k, 1.5)) for k in range(41))
    plan = Plan(pts, True)
    layer._planned_goal, layer._planned_goal_v = (0.0, 0.0, -10.0), (1.0, 0.0, 0.0)
    # WHEN the target has stopped at N 3 m (the goal now), 4 s into the plan
    p, v = layer._follow_carrot(plan, 4.5, (3.0, 0.0, -10.0), (0.0, 0.0, 0.0))
    # THEN the carrot is 1.5 m above where the goal is now (not 1.5 m ahead where it was predicted), at its speed
    assert math.dist(p, (3.0, 0.0, -11.5)) < 1e-9
    assert math.dist(v, (0.0, 0.0, 0.0)) < 1e-9
    # AND while the plan climbs, the velocity is the goal's plus the offset's climb (a secant, not a lattice move)
    p, v = layer._follow_carrot(plan, 0.5, (1.0, 0.0, -10.0), (1.0, 0.0, 0.0))
    assert math.dist(v, (1.0, 0.0, -1.5)) < 1e-9 and math.dist(p, (1.5, 0.0, -10.75)) < 1e-9
