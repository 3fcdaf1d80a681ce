"""Tests of the avoidance planner (fc/avoidance/apf.py, control.md 4) and the reference generator it feeds."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from fc.avoidance.apf import NO_OBSTACLE_RHO_M, ApfConfig, ApfOutput, ApfPlanner, ObstacleArrays
from fc.contracts.mission_file import load_mission
from fc.contracts.schema import ConfigError, from_dict
from fc.contracts.types import ZERO3, Obstacle, Vec3, WorldSnapshot
from fc.control.refgen import ReferenceGenerator, RefGenConfig
from gcs.world_script import WorldScript
from sim.app.benchmarks.apf import random_scene

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
P0: Vec3 = (0.0, 0.0, -12.0)
FIELD = ApfConfig(vo_t_h_s=0.0)  # the dynamic field alone: no sidestep, so its repulsion gain is eta_m3_s


def _finite(out: ApfOutput) -> bool:
    return all(math.isfinite(x) for x in (*out.v_cmd_ned_m_s, out.min_rho_m))


def _norm(v: Vec3) -> float:
    return math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _fly(planner: ApfPlanner, world: Callable[[float], WorldSnapshot], p0: Vec3, t_end_s: float,
         r_uav_m: float = 0.4, dt_s: float = 0.02) -> dict[str, float | None]:
    """Kinematic closed loop: the vehicle is the ReferenceGenerator's point, planner at 50 Hz."""
    ref = ReferenceGenerator()
    ref.reset(p0)
    p, v = p0, ZERO3
    min_clear, t_cap = math.inf, None
    follow: list[float] = []
    for k in range(round(t_end_s / dt_s)):
        t = k * dt_s
        snap = world(t)
        out = planner.update(t, p, v, snap.target, snap.obstacles)
        assert _finite(out)
        p, v, _ = ref.update(out.v_cmd_ned_m_s, p, dt_s)
        nxt = world(t + dt_s)
        for o in nxt.obstacles:
            min_clear = min(min_clear, math.dist(p, o.p_ned_m) - o.radius_m - r_uav_m)
        assert nxt.target is not None
        e = math.dist(p, nxt.target.p_ned_m)
        if t_cap is None and e <= 1.0:
            t_cap = t + dt_s
        if t_cap is not None and t + dt_s >= t_cap + 5.0:
            follow.append(e)
    return {"min_clear": min_clear, "t_capture": t_cap, "follow_max": max(follow) if follow else None,
            "follow_median": float(np.median(follow)) if follow else None}


# ---------------------------------------------------------------------- attraction
@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
def test_no_obstacle_is_pure_attraction(variant: str) -> None:
    # GIVEN a target 2 m North, 1 m East, 0.4 m down, moving East at 0.2 m/s, and no obstacle
    planner = ApfPlanner(ApfConfig(variant=variant))  # type: ignore[arg-type]
    target = Obstacle("target", (2.0, 1.0, -11.6), (0.0, 0.2, 0.0))
    out = planner.update(0.0, P0, ZERO3, target, ())
    # THEN v = v_T + k_p (p_T - p) (dynamic), k_p (p_T - p) (khatib: no target velocity)
    v_t = 0.2 if variant == "dynamic" else 0.0
    assert out.v_cmd_ned_m_s == pytest.approx((0.5, 0.25 + v_t, 0.1), abs=1e-12)
    assert out.min_rho_m == NO_OBSTACLE_RHO_M and out.n_active == 0 and not out.escaping


def test_attraction_gain_can_be_overridden_per_call() -> None:
    target = Obstacle("target", (1.0, 0.0, -12.0))
    out = ApfPlanner().update(0.0, P0, ZERO3, target, (), k_p_1_s=1.0)
    assert out.v_cmd_ned_m_s == pytest.approx((1.0, 0.0, 0.0))


def test_far_target_saturates_horizontal_norm_and_vertical() -> None:
    planner = ApfPlanner()
    out = planner.update(0.0, P0, ZERO3, Obstacle("target", (40.0, 30.0, -40.0)), ())
    vx, vy, vz = out.v_cmd_ned_m_s
    assert math.hypot(vx, vy) == pytest.approx(3.0)
    assert vy / vx == pytest.approx(30.0 / 40.0)  # direction kept
    assert vz == pytest.approx(-1.5)


def test_no_target_holds_position_but_still_repels() -> None:
    planner = ApfPlanner(FIELD)
    assert planner.update(0.0, P0, ZERO3, None, ()).v_cmd_ned_m_s == (0.0, 0.0, 0.0)
    obstacle = Obstacle("o", (3.0, 0.0, -12.0), radius_m=0.5)  # clearance 2.1 m, North of the vehicle
    out = planner.update(0.02, P0, ZERO3, None, (obstacle,))
    assert out.v_cmd_ned_m_s[0] < -0.05 and out.v_cmd_ned_m_s[1:] == pytest.approx((0.0, 0.0), abs=1e-12)


# ---------------------------------------------------------------------- repulsion
@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
def test_obstacle_beyond_rho0_has_no_effect(variant: str) -> None:
    # GIVEN a static obstacle whose surface is 5.5 m away (rho_0 = 5 m) and a hovering vehicle
    cfg = ApfConfig(variant=variant)  # type: ignore[arg-type]
    target = Obstacle("target", (10.0, 10.0, -12.0))
    far = Obstacle("o", (0.0, -8.4, -12.0), radius_m=2.5)  # rho = 8.4 - 2.5 - 0.4 = 5.5
    free = ApfPlanner(cfg).update(0.0, P0, ZERO3, target, ())
    out = ApfPlanner(cfg).update(0.0, P0, ZERO3, target, (far,))
    assert out.v_cmd_ned_m_s == free.v_cmd_ned_m_s
    assert out.min_rho_m == pytest.approx(5.5) and out.n_active == 0


@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
def test_repulsion_points_away_from_the_obstacle(variant: str) -> None:
    planner = ApfPlanner(ApfConfig(variant=variant))  # type: ignore[arg-type]
    c = (1.0, 2.0, -13.0)
    obstacle = Obstacle("o", c, radius_m=1.0)
    n = tuple(x - y for x, y in zip(P0, c))
    out = planner.update(0.0, P0, ZERO3, None, (obstacle,))
    v = out.v_cmd_ned_m_s
    assert _dot(v, n) / (_norm(v) * _norm(n)) == pytest.approx(1.0)  # along n = unit(p - c)
    assert out.n_active == 1 and out.min_rho_m == pytest.approx(math.sqrt(6.0) - 1.4)


def test_khatib_magnitude_is_the_corrected_paper_force() -> None:
    cfg = ApfConfig(variant="khatib", v_max_m_s=50.0, vz_max_m_s=50.0)
    rho = 2.0
    obstacle = Obstacle("o", (rho + 1.0 + 0.4, 0.0, -12.0), radius_m=1.0)
    out = ApfPlanner(cfg).update(0.0, P0, ZERO3, None, (obstacle,))
    assert out.v_cmd_ned_m_s[0] == pytest.approx(-4.0 * (1.0 / rho - 1.0 / 5.0) / rho**2)


def test_approaching_obstacle_repels_more_than_receding_one() -> None:
    # GIVEN the same obstacle 3 m from the surface, once moving towards the vehicle, once away
    toward = Obstacle("o", (5.0, 0.0, -12.0), (-1.5, 0.0, 0.0), 1.6)
    away = dataclasses.replace(toward, v_ned_m_s=(1.5, 0.0, 0.0))
    v_toward = ApfPlanner().update(0.0, P0, ZERO3, None, (toward,)).v_cmd_ned_m_s
    v_away = ApfPlanner().update(0.0, P0, ZERO3, None, (away,)).v_cmd_ned_m_s
    # THEN both push South, the approaching one harder
    assert v_toward[0] < v_away[0] < 0.0


def test_moving_obstacle_beyond_rho0_but_closing_fast_is_felt() -> None:
    # clearance 7 m > rho_0, closing at 3 m/s: braking distance and prediction make it active
    obstacle = Obstacle("o", (9.4, 0.0, -12.0), (-3.0, 0.0, 0.0), 2.0)
    out = ApfPlanner().update(0.0, P0, ZERO3, None, (obstacle,))
    assert out.n_active == 0 and out.v_cmd_ned_m_s[0] < 0.0
    assert ApfPlanner(ApfConfig(variant="khatib")).update(0.0, P0, ZERO3, None, (obstacle,)).v_cmd_ned_m_s == (
        0.0, 0.0, 0.0)


# ---------------------------------------------------------------------- robustness
@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
@pytest.mark.parametrize(
    ("p", "v", "target", "obstacles"),
    [
        # vehicle exactly on the obstacle surface less r_uav (rho = 0)
        (P0, ZERO3, Obstacle("target", (10.0, 0.0, -12.0)), (Obstacle("o", (2.4, 0.0, -12.0), radius_m=2.0),)),
        # vehicle exactly at an obstacle centre, moving, obstacle moving
        (P0, (1.0, 0.0, 0.0), Obstacle("target", (10.0, 0.0, -12.0)),
         (Obstacle("o", P0, (0.5, 0.5, 0.0), 2.0),)),
        # vehicle at the centre of a point obstacle, no target direction either
        (P0, ZERO3, Obstacle("target", P0), (Obstacle("o", P0),)),
        # target on an obstacle centre
        ((5.0, 0.0, -12.0), ZERO3, Obstacle("target", (10.0, 0.0, -12.0)),
         (Obstacle("o", (10.0, 0.0, -12.0), radius_m=2.0),)),
        # coincident target and vehicle, no obstacles
        (P0, ZERO3, Obstacle("target", P0, (0.3, 0.0, 0.0)), ()),
        # zero relative velocity (obstacle flying along with the vehicle) and target straight below
        (P0, (1.0, 2.0, 0.5), Obstacle("target", (0.0, 0.0, 0.0)),
         (Obstacle("o", (1.0, 1.0, -12.0), (1.0, 2.0, 0.5), 0.5),)),
        # obstacle straight above, vehicle climbing into it
        (P0, (0.0, 0.0, -1.5), Obstacle("target", (0.0, 0.0, -30.0)),
         (Obstacle("o", (0.0, 0.0, -15.0), radius_m=2.0),)),
        # non-finite obstacle data
        (P0, ZERO3, Obstacle("target", (10.0, 0.0, -12.0)),
         (Obstacle("n", (math.nan, 0.0, 0.0), radius_m=1.0),
          Obstacle("i", (1.0, 0.0, -12.0), (math.inf, 0.0, 0.0), 0.5))),
    ],
)
def test_degenerate_geometry_gives_finite_output(variant: str, p: Vec3, v: Vec3, target: Obstacle,
                                                 obstacles: tuple[Obstacle, ...]) -> None:
    cfg = ApfConfig(variant=variant)  # type: ignore[arg-type]
    for planner in (ApfPlanner(cfg), ApfPlanner(cfg, numpy_min_obstacles=0)):
        for k in range(3):
            out = planner.update(0.02 * k, p, v, target, obstacles)
            assert _finite(out)
            assert math.hypot(*out.v_cmd_ned_m_s[:2]) <= cfg.v_max_m_s + 1e-12
            assert abs(out.v_cmd_ned_m_s[2]) <= cfg.vz_max_m_s


def test_obstacle_with_a_non_finite_velocity_is_avoided_as_a_static_one() -> None:
    # the sidestep and brake take it as static, as the field does (not a zero command for the whole world)
    target = Obstacle("target", (20.0, 0.0, -12.0))
    bad = Obstacle("b", (4.0, 0.0, -12.0), (math.inf, math.nan, 0.0), 1.0)
    good = dataclasses.replace(bad, v_ned_m_s=ZERO3)
    for v in (ZERO3, (2.0, 0.0, 0.0)):
        out = ApfPlanner().update(0.0, P0, v, target, (bad,))
        assert out.v_cmd_ned_m_s == ApfPlanner().update(0.0, P0, v, target, (good,)).v_cmd_ned_m_s
        assert out.v_cmd_ned_m_s != (0.0, 0.0, 0.0)


def test_vehicle_at_obstacle_centre_is_pushed_sideways_of_the_goal_line() -> None:
    target = Obstacle("target", (20.0, 0.0, -12.0))
    out = ApfPlanner(FIELD).update(0.0, P0, ZERO3, target, (Obstacle("o", P0, radius_m=1.0),))
    assert out.v_cmd_ned_m_s[1] == pytest.approx(3.0, rel=1e-6)  # East = right of a northbound goal line
    assert out.min_rho_m == pytest.approx(-1.4)


def test_non_finite_vehicle_state_commands_zero() -> None:
    out = ApfPlanner().update(0.0, (math.nan, 0.0, 0.0), ZERO3, Obstacle("target", (1.0, 0.0, 0.0)), ())
    assert out.v_cmd_ned_m_s == (0.0, 0.0, 0.0) and _finite(out)


def test_five_thousand_obstacles_finite_on_every_path() -> None:
    p, v, target, obstacles = random_scene(5000, seed=3)
    p = (2.0, -1.0, 0.5)  # in the middle of the cloud
    arrays = ObstacleArrays.from_obstacles(obstacles)
    for planner, world in ((ApfPlanner(), obstacles), (ApfPlanner(), arrays),
                           (ApfPlanner(numpy_min_obstacles=10**9), obstacles)):
        out = planner.update(0.0, p, v, target, world)
        assert _finite(out)
        assert out.min_rho_m == pytest.approx(min(math.dist(p, o.p_ned_m) - o.radius_m - 0.4 for o in obstacles))


def test_obstacle_arrays_drop_bad_rows_and_zero_bad_velocities() -> None:
    obs = (Obstacle("a", (1.0, 2.0, 3.0), (math.nan, 1.0, 0.0), 1.0), Obstacle("b", (math.inf, 0.0, 0.0)))
    arr = ObstacleArrays.from_obstacles(obs)
    assert arr.ids == ("a",) and len(arr) == 1
    assert arr.data[:, 0].tolist() == [1.0, 2.0, 3.0, 0.0, 1.0, 0.0, 1.0]
    assert not arr.data.flags.writeable


@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
@pytest.mark.parametrize("seed", range(8))
def test_numpy_path_gives_the_float_path_command_bit_for_bit(variant: str, seed: int) -> None:
    # GIVEN random scenes with the vehicle inside the cloud and no saturation hiding differences
    cfg = ApfConfig(variant=variant, rho_0_m=8.0, v_max_m_s=1e4, vz_max_m_s=1e4)  # type: ignore[arg-type]
    rng = np.random.default_rng(seed)
    n = int(rng.integers(20, 400))
    _, _, target, obstacles = random_scene(n, seed)
    c0 = obstacles[0].p_ned_m  # start next to an obstacle, inside the cloud
    p0 = tuple((np.array(c0) + rng.uniform(-4.0, 4.0, 3)).tolist())
    v = tuple(rng.uniform(-2.0, 2.0, 3).tolist())
    planners = [ApfPlanner(cfg, numpy_min_obstacles=10**9),  # plain floats
                ApfPlanner(cfg, numpy_min_obstacles=0)]  # numpy cull, then the same per-obstacle code
    for k in range(10):  # a short sequence, so the latched tangents are exercised too
        p = (p0[0] + 0.2 * k, p0[1] - 0.1 * k, p0[2])
        outs = [pl.update(0.02 * k, p, v, target, obstacles) for pl in planners]
        for out in outs[1:]:
            assert out.v_cmd_ned_m_s == outs[0].v_cmd_ned_m_s
            assert out.min_rho_m == pytest.approx(outs[0].min_rho_m, abs=1e-9)
            assert out.n_active == outs[0].n_active
    assert outs[0].n_active > 0  # the scenes do exercise repulsion


@pytest.mark.parametrize("seed", range(12))
def test_numpy_path_gives_the_float_path_command_with_the_sidestep_at_real_speeds(seed: int) -> None:
    # GIVEN the default limits (saturated command: the numpy path prefilters the sidestep's threats) and
    # obstacles up to 5 m/s around a vehicle flying through the cloud
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(50, 600))
    _, _, target, obstacles = random_scene(n, seed)
    k = float(rng.uniform(1.0, 6.0))
    obstacles = tuple(dataclasses.replace(o, v_ned_m_s=tuple(k * x for x in o.v_ned_m_s)) for o in obstacles)
    c0 = obstacles[int(rng.integers(n))].p_ned_m
    p0 = np.array(c0) + rng.uniform(-6.0, 6.0, 3)
    at = np.array(c0) - p0  # flying roughly at that obstacle
    v = tuple((2.5 * at / np.linalg.norm(at) + rng.uniform(-0.5, 0.5, 3)).tolist())
    planners = [ApfPlanner(numpy_min_obstacles=10**9), ApfPlanner(numpy_min_obstacles=0)]
    acted = 0
    for step in range(15):
        p = tuple((p0 + np.array(v) * 0.1 * step).tolist())
        outs = [pl.update(0.02 * step, p, v, target, obstacles) for pl in planners]
        acted += bool(planners[0].sidestep.sides)
        for out in outs[1:]:
            assert out.v_cmd_ned_m_s == outs[0].v_cmd_ned_m_s
            assert out.min_rho_m == pytest.approx(outs[0].min_rho_m, abs=1e-9)
            assert out.n_active == outs[0].n_active
        for pl in planners[1:]:
            assert pl.sidestep.sides.keys() == planners[0].sidestep.sides.keys()
            for key, side in planners[0].sidestep.sides.items():
                assert pl.sidestep.sides[key] == side
    assert acted  # the scenes do exercise the sidestep


def test_packing_is_cached_for_the_same_sequence(monkeypatch: pytest.MonkeyPatch) -> None:
    _, v, target, obstacles = random_scene(300, seed=1)
    planner = ApfPlanner()
    packings: list[int] = []
    pack = ObstacleArrays.from_obstacles
    monkeypatch.setattr(ObstacleArrays, "from_obstacles", lambda obs: packings.append(len(obs)) or pack(obs))
    planner.update(0.0, ZERO3, v, target, obstacles)
    planner.update(0.02, ZERO3, v, target, obstacles)
    assert packings == [300]  # packed once, reused by the second update
    planner.update(0.04, ZERO3, v, target, list(obstacles))  # another sequence object is packed again
    assert packings == [300, 300]


# ---------------------------------------------------------------------- khatib vs dynamic
def test_khatib_ignores_obstacle_velocity_dynamic_does_not() -> None:
    toward = Obstacle("o", (5.0, 0.0, -12.0), (-1.5, 0.0, 0.0), 1.6)
    away = dataclasses.replace(toward, v_ned_m_s=(1.5, 0.0, 0.0))
    kh = ApfConfig(variant="khatib")
    out_toward = ApfPlanner(kh).update(0.0, P0, ZERO3, None, (toward,))
    assert out_toward == ApfPlanner(kh).update(0.0, P0, ZERO3, None, (away,))
    dyn_toward = ApfPlanner().update(0.0, P0, ZERO3, None, (toward,))
    assert dyn_toward != ApfPlanner().update(0.0, P0, ZERO3, None, (away,))


def test_dynamic_goal_weight_fades_repulsion_near_the_target_khatib_does_not() -> None:
    cfg = dict(v_max_m_s=50.0, vz_max_m_s=50.0)
    target = Obstacle("target", (0.0, 1.0, -12.0))  # 1 m away: w_g = 1/5
    obstacle = (Obstacle("o", (-3.0, 0.0, -12.0), radius_m=0.5),)  # behind the vehicle, no tangential
    dyn = ApfPlanner(ApfConfig(vo_t_h_s=0.0, **cfg)).update(0.0, P0, ZERO3, target, obstacle).v_cmd_ned_m_s
    kh = ApfPlanner(ApfConfig(variant="khatib", **cfg)).update(0.0, P0, ZERO3, target, obstacle).v_cmd_ned_m_s
    assert dyn[0] == pytest.approx(kh[0] / 5.0)


def test_dynamic_adds_a_tangential_push_round_an_obstacle_ahead() -> None:
    target = Obstacle("target", (20.0, 0.0, -12.0))
    obstacle = (Obstacle("o", (4.0, -1.5, -12.0), radius_m=1.0),)  # ahead, to the West of the line
    dyn = ApfPlanner().update(0.0, P0, ZERO3, target, obstacle).v_cmd_ned_m_s
    kh = ApfPlanner(ApfConfig(variant="khatib")).update(0.0, P0, ZERO3, target, obstacle).v_cmd_ned_m_s
    assert dyn[1] > kh[1] > 0.0  # both steer East of it; the tangential term adds to that


def test_tangent_is_latched_when_the_obstacle_is_dead_ahead() -> None:
    planner = ApfPlanner(FIELD)
    target = Obstacle("target", (20.0, 0.0, -12.0))
    obstacle = (Obstacle("o", (4.0, 0.0, -12.0), radius_m=1.0),)
    first = planner.update(0.0, P0, ZERO3, target, obstacle)
    # the first latch is unit(e3 x n): n = South, e3 x n = West
    assert first.v_cmd_ned_m_s[1] < 0.0 and planner.field.tangents["o"] == pytest.approx((0.0, -1.0, 0.0))
    # a tiny offset to the East keeps the latched tangent (|u - (u.n)n| < 0.2) instead of flipping
    second = planner.update(0.02, (0.0, 0.05, -12.0), ZERO3, target, obstacle)
    assert second.v_cmd_ned_m_s[1] < 0.0


# ---------------------------------------------------------------------- sidestep (velocity obstacle)
def test_sidestep_moves_across_an_oncoming_obstacle_where_the_field_alone_does_nothing() -> None:
    # GIVEN a vehicle hovering on its target and a sphere coming from the North at 2.5 m/s, centre 0.5 m West
    target = Obstacle("target", P0)
    obstacle = (Obstacle("o", (8.0, -0.5, -12.0), (-2.5, 0.0, 0.0), 2.0),)
    v = ApfPlanner().update(0.0, P0, ZERO3, target, obstacle).v_cmd_ned_m_s
    # THEN it steps East, across the obstacle's path, not South along it: miss 0.5 m -> R = 2.9 m,
    # closest approach 2.2 s after the 1 s lag: (2.9 - 0.5) / 2.2 m/s
    assert v[1] == pytest.approx(2.4 / 2.2) and v[0] == pytest.approx(0.0, abs=1e-12) and v[2] == 0.0
    # while the field alone, its goal weight zero on the target, does not move at all
    assert ApfPlanner(FIELD).update(0.0, P0, ZERO3, target, obstacle).v_cmd_ned_m_s == (0.0, 0.0, 0.0)


def test_sidestep_head_on_uses_a_horizontal_normal_and_is_latched() -> None:
    planner = ApfPlanner()
    target = Obstacle("target", P0)
    obstacle = (Obstacle("o", (8.0, 0.0, -12.0), (-2.5, 0.0, 0.0), 2.0),)
    v = planner.update(0.0, P0, ZERO3, target, obstacle).v_cmd_ned_m_s
    assert v[1] > 1.0 and v[0] == pytest.approx(0.0, abs=1e-12)  # unit(e3 x w) = East
    assert planner.sidestep.sides["o"] == pytest.approx((0.0, 1.0, 0.0))


def test_sidestep_ignores_obstacles_that_pass_wide_or_recede() -> None:
    target = Obstacle("target", P0)
    wide = Obstacle("w", (8.0, -3.5, -12.0), (-2.5, 0.0, 0.0), 2.0)  # miss 3.5 m > R = 2.9 m
    away = Obstacle("a", (-3.0, 0.0, -12.0), (-2.5, 0.0, 0.0), 0.5)  # behind and leaving
    for ob in (wide, away):
        assert ApfPlanner().update(0.0, P0, ZERO3, target, (ob,)).v_cmd_ned_m_s == pytest.approx(
            ApfPlanner(FIELD).update(0.0, P0, ZERO3, target, (ob,)).v_cmd_ned_m_s, abs=1e-12)


def test_brake_limits_the_approach_speed_to_what_can_be_stopped() -> None:
    # flying North at 3 m/s at a static sphere 1 m ahead (surface), target far beyond it
    target = Obstacle("target", (40.0, 0.0, -12.0))
    obstacle = (Obstacle("o", (3.4, 0.0, -12.0), radius_m=2.0),)
    v = ApfPlanner().update(0.0, P0, (3.0, 0.0, 0.0), target, obstacle).v_cmd_ned_m_s
    a, lag, rho = 4.0, 1.0, 1.0
    assert v[0] <= a * (math.sqrt(lag * lag + 2.0 * rho / a) - lag) + 1e-9


def test_obstacle_crossing_the_target_is_dodged_within_the_follow_band() -> None:
    # GIVEN a target hovering at P0 and a 2 m sphere crossing it at 2.5 m/s, centre passing 1.2 m from it
    target = Obstacle("target", P0)

    def world(t: float) -> WorldSnapshot:
        return WorldSnapshot(t, target, (Obstacle("o", (25.0 - 2.5 * t, 1.2, -12.0), (-2.5, 0.0, 0.0), 2.0),))

    res = _fly(ApfPlanner(), world, (0.0, 0.0, -12.0), 20.0)
    # THEN the point keeps its clearance and stays within the 2 m band (the target is 1.2 m inside the
    # 2.4 m keep-out sphere, so it must move at least 1.2 m)
    assert res["min_clear"] is not None and res["min_clear"] > 0.2
    assert res["follow_max"] is not None and 1.2 < res["follow_max"] <= 2.0
    # while the field alone (goal weight ~0 near the target) is hit
    assert _fly(ApfPlanner(FIELD), world, (0.0, 0.0, -12.0), 20.0)["min_clear"] < 0.0


@pytest.mark.parametrize("mission", ["paper-m1", "paper-m2"])
def test_plain_khatib_hits_the_static_paper_obstacles_dynamic_does_not(mission: str) -> None:
    # control.md 5 [S]: plain Khatib M1/M2 clearance about -0.8 m; the dynamic field keeps > 0.2 m
    m = load_mission(MISSIONS / f"{mission}.yaml")
    world = WorldScript(m).snapshot
    p0 = (m.vehicle.spawn[0], m.vehicle.spawn[1], m.vehicle.spawn[2] - m.vehicle.takeoff_alt_m)
    kh = _fly(ApfPlanner(ApfConfig(variant="khatib")), world, p0, m.duration_s)
    dyn = _fly(ApfPlanner(), world, p0, m.duration_s)
    assert kh["min_clear"] is not None and kh["min_clear"] < 0.0
    assert dyn["min_clear"] is not None and dyn["min_clear"] > 0.2


# ---------------------------------------------------------------------- closed loop
def test_static_obstacle_exactly_between_vehicle_and_target_is_passed() -> None:
    # GIVEN an obstacle centred on the straight line to a static target 30 m away
    target = Obstacle("target", (30.0, 0.0, -12.0))
    obstacles = (Obstacle("o", (15.0, 0.0, -12.0), radius_m=2.0),)
    planner = ApfPlanner()
    res = _fly(planner, lambda t: WorldSnapshot(t, target, obstacles), P0, 60.0)
    # THEN the point goes round it (no stall in the symmetric local minimum) and captures
    assert res["t_capture"] is not None and res["t_capture"] < 60.0
    assert res["min_clear"] is not None and res["min_clear"] > 0.0
    # while plain Khatib stalls in front of it
    kh = _fly(ApfPlanner(ApfConfig(variant="khatib")), lambda t: WorldSnapshot(t, target, obstacles), P0, 60.0)
    assert kh["t_capture"] is None


def test_closed_gap_trap_is_escaped_by_the_local_minimum_logic() -> None:
    # two overlapping spheres across the goal line: the tangents cancel, the vehicle stalls in front
    target = Obstacle("target", (30.0, 0.0, -12.0))
    obstacles = (Obstacle("a", (15.0, 2.0, -12.0), radius_m=2.0), Obstacle("b", (15.0, -2.0, -12.0), radius_m=2.0))
    world = lambda t: WorldSnapshot(t, target, obstacles)  # noqa: E731
    stuck = ApfPlanner(ApfConfig(escape_s=0.0, pln_nodes=0))
    assert _fly(stuck, world, P0, 60.0)["t_capture"] is None
    for planner in (ApfPlanner(ApfConfig(pln_nodes=0)), ApfPlanner()):  # the timed escape; the local planner
        res = _fly(planner, world, P0, 60.0)
        assert planner.escapes >= 1
        assert res["t_capture"] is not None and res["t_capture"] < 60.0
        assert res["min_clear"] is not None and res["min_clear"] > 0.0


def test_escape_runs_for_escape_s_towards_a_subgoal_right_of_the_goal_line() -> None:
    planner = ApfPlanner(ApfConfig(pln_nodes=0))  # the timed escape (the local planner replaces it by default)
    target = Obstacle("target", (30.0, 0.0, -12.0))
    t = 0.0
    while not planner.update(t, P0, ZERO3, target, ()).escaping:  # stalled (|v| = 0) 30 m from the goal
        t += 0.02
        assert t < 2.5
    assert t == pytest.approx(2.0, abs=0.03) and planner.escapes == 1
    assert planner.escape.subgoal == pytest.approx((0.0, 5.0, -12.0))  # 5 m East of a northbound line
    out = planner.update(t + 1.0, P0, ZERO3, target, ())
    assert out.escaping and out.v_cmd_ned_m_s == pytest.approx((0.0, 1.25, 0.0))  # k_p * 5 m towards it
    assert not planner.update(t + 3.01, P0, (3.0, 0.0, 0.0), target, ()).escaping


def test_no_progress_detector_only_beyond_rho0() -> None:
    # moving at 0.5 m/s, never closing on the target: detected after 5 s when far, never when near
    target = Obstacle("target", (0.0, 20.0, -12.0))
    planner = ApfPlanner(ApfConfig(pln_nodes=0))  # the timed escape
    k = 0
    while not planner.update(0.02 * k, P0, (0.5, 0.0, 0.0), target, ()).escaping:
        k += 1
        assert k < 300
    assert 0.02 * k == pytest.approx(5.0, abs=0.03)
    near = ApfPlanner()
    near_target = Obstacle("target", (0.0, 3.0, -12.0))
    assert not any(near.update(0.02 * i, P0, (0.5, 0.0, 0.0), near_target, ()).escaping for i in range(500))


def test_time_going_backwards_resets_the_detectors() -> None:
    # GIVEN a stall from t = 0 to 1.9 s (detection would come at 2 s)
    planner = ApfPlanner(ApfConfig(pln_nodes=0))  # the timed escape
    target = Obstacle("target", (30.0, 0.0, -12.0))
    for i in range(96):
        assert not planner.update(0.02 * i, P0, ZERO3, target, ()).escaping
    # WHEN the clock jumps back to 0.5 s, THEN the stall timer restarts there (no detection before 2.5 s)
    assert not any(planner.update(0.5 + 0.02 * i, P0, ZERO3, target, ()).escaping for i in range(95))
    assert planner.update(2.5, P0, ZERO3, target, ()).escaping


@pytest.mark.parametrize("mission", ["paper-m1", "paper-m2", "paper-m3", "paper-m4"])
def test_paper_missions_kinematic_point_meets_the_success_criteria(mission: str) -> None:
    # control.md 5 [S] 6-DOF brackets: clearance 0.23-1.29 m, capture ~27-30 s, follow max < 2 m
    m = load_mission(MISSIONS / f"{mission}.yaml")
    world = WorldScript(m).snapshot
    p0 = (m.vehicle.spawn[0], m.vehicle.spawn[1], m.vehicle.spawn[2] - m.vehicle.takeoff_alt_m)
    planner = ApfPlanner()
    res = _fly(planner, world, p0, m.duration_s)
    assert res["min_clear"] is not None and res["min_clear"] > 0.2
    assert res["t_capture"] is not None and res["t_capture"] <= m.success.capture_within_s
    assert res["follow_max"] is not None and res["follow_max"] <= m.success.follow_radius_m
    assert res["follow_median"] is not None and res["follow_median"] <= m.success.follow_median_m
    assert planner.escapes == 0


# ---------------------------------------------------------------------- config
def test_apf_config_defaults_are_control_md_4_3() -> None:
    c = ApfConfig()
    assert (c.variant, c.k_p_1_s, c.eta_m3_s, c.rho_0_m, c.k_t, c.a_max_m_s2, c.t_h_s, c.kappa_m_s) == (
        "dynamic", 0.25, 4.0, 5.0, 1.0, 4.0, 4.0, 0.5)
    assert (c.v_max_m_s, c.vz_max_m_s, c.r_uav_m, c.rho_min_m, c.rate_hz) == (3.0, 1.5, 0.4, 0.05, 50.0)
    assert (c.lm_speed_m_s, c.lm_dist_m, c.lm_stall_s, c.lm_progress_m, c.lm_window_s) == (0.1, 1.0, 2.0, 0.5, 5.0)
    assert (c.escape_s, c.escape_offset_m) == (3.0, 5.0)


def test_apf_config_is_strict() -> None:
    assert from_dict(ApfConfig, {"k_p_1_s": 0.5, "variant": "khatib"}).k_p_1_s == 0.5
    with pytest.raises(ConfigError, match="k_p"):
        from_dict(ApfConfig, {"k_p": 0.5})
    with pytest.raises(ConfigError, match="rho_0_m"):
        from_dict(ApfConfig, {"rho_0_m": -1.0})
    with pytest.raises(ConfigError, match="rho_min_m"):
        from_dict(ApfConfig, {"rho_min_m": 6.0})


# ---------------------------------------------------------------------- reference generator
def test_reference_generator_respects_its_limits_under_a_huge_step() -> None:
    ref = ReferenceGenerator()
    ref.reset(P0)
    a_seen = v_h = v_z = 0.0
    x = P0
    for _ in range(1000):
        x, v, a = ref.update((100.0, -100.0, 50.0), x, 0.002)  # the vehicle follows perfectly: no leash
        a_seen = max(a_seen, _norm(a))
        v_h, v_z = max(v_h, math.hypot(v[0], v[1])), max(v_z, abs(v[2]))
    assert a_seen <= 4.0 + 1e-9 and v_h <= 3.0 + 1e-9 and v_z <= 1.5 + 1e-9
    assert v_h == pytest.approx(3.0) and v_z == pytest.approx(1.5)


def test_reference_generator_converges_to_the_command() -> None:
    ref = ReferenceGenerator()
    ref.reset(P0)
    x = P0
    for _ in range(5000):  # 10 s at 500 Hz, ~20 time constants of w_r = 2 rad/s
        x, v, a = ref.update((1.0, 0.5, -0.2), x, 0.002)
    assert v == pytest.approx((1.0, 0.5, -0.2), abs=1e-6) and _norm(a) < 1e-5


def test_reference_generator_step_response_is_critically_damped() -> None:
    ref = ReferenceGenerator(RefGenConfig(a_max_m_s2=50.0))
    ref.reset(ZERO3)
    x = ZERO3
    vs = []
    for _ in range(3000):
        x, v, _a = ref.update((1.0, 0.0, 0.0), x, 0.001)
        vs.append(v[0])
    assert max(vs) <= 1.0 + 1e-9  # no overshoot
    t = 1.0  # v(t) = 1 - (1 + w t) e^{-w t} for w = 2
    assert vs[999] == pytest.approx(1.0 - (1.0 + 2.0 * t) * math.exp(-2.0 * t), abs=5e-3)


def test_reference_generator_leash() -> None:
    ref = ReferenceGenerator()
    ref.reset(P0, (3.0, 0.0, 0.0))
    stuck = P0  # the vehicle does not move
    for _ in range(2000):
        x, _v, _a = ref.update((3.0, 0.0, 0.0), stuck, 0.002)
        assert math.dist(x, stuck) <= 1.0 + 1e-12
    assert math.dist(x, stuck) == pytest.approx(1.0)


def test_reference_generator_guards() -> None:
    ref = ReferenceGenerator()
    ref.reset((1.0, 2.0, 3.0), (10.0, 0.0, -5.0))
    assert ref.v_d == (3.0, 0.0, -1.5)  # reset limits the velocity
    before = (ref.x_d, ref.v_d, ref.a_d)
    assert ref.update((1.0, 0.0, 0.0), (1.0, 2.0, 3.0), 0.0) == before
    assert ref.update((1.0, 0.0, 0.0), (1.0, 2.0, 3.0), math.nan) == before
    x, v, a = ref.update((math.nan, 0.0, 0.0), (math.nan, 0.0, 0.0), 0.01)
    assert all(math.isfinite(c) for c in (*x, *v, *a))
    assert a[0] < 0.0  # a non-finite command brakes
