"""Tests of the mission world model (gcs/world_script.py, interfaces.md 6)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fc.contracts.mission_file import Mission, load_mission, parse_mission
from fc.contracts.types import WorldSnapshot
from gcs.world_script import CircleMotion, LinearMotion, WaypointMotion, WorldScript, fold

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


def _mission(target_motion: dict[str, Any] | None = None, items: list[dict[str, Any]] | None = None,
             scale: float = 1.0, boundary: str = "none", frame: str = "ned",
             start: list[float] | None = None) -> Mission:
    data: dict[str, Any] = {
        "name": "t", "frame": frame, "duration_s": 100,
        "vehicle": {"spawn": [-40.0, -40.0, 0.0], "takeoff_alt_m": 10},
        "target": {"start": start or [0.0, 0.0, -10.0], "motion": target_motion or {"type": "static"}},
        "obstacles": {"velocity_scale": scale, "items": items or []},
        "arena": {"min": [-50.0, -50.0, -20.0], "max": [50.0, 50.0, 20.0], "boundary": boundary},
    }
    return parse_mission(data, source="test.yaml")


def _target(ws: WorldScript, t: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    tgt = ws.snapshot(t).target
    assert tgt is not None
    return tgt.p_ned_m, tgt.v_ned_m_s


def test_static_target_and_obstacle() -> None:
    ws = WorldScript(_mission(items=[{"id": "a", "position": [5, 5, -10], "radius": 1, "velocity": [0, 0, 0]},
                                     {"id": "b", "position": [9, 5, -10], "radius": 2,
                                      "motion": {"type": "static"}}]))
    for t in (0.0, 3.3, 99.0):
        snap = ws.snapshot(t)
        assert isinstance(snap, WorldSnapshot) and snap.t_s == t
        assert snap.target is not None and snap.target.id == "target"
        assert snap.target.p_ned_m == (0.0, 0.0, -10.0) and snap.target.v_ned_m_s == (0.0, 0.0, 0.0)
        assert [(o.id, o.p_ned_m, o.v_ned_m_s, o.radius_m) for o in snap.obstacles] == [
            ("a", (5.0, 5.0, -10.0), (0.0, 0.0, 0.0), 1.0), ("b", (9.0, 5.0, -10.0), (0.0, 0.0, 0.0), 2.0)]


def test_linear_with_stop_at() -> None:
    ws = WorldScript(_mission({"type": "linear", "velocity": [0, -0.5, 0], "stop_at": [0, -20, -10]}))
    assert _target(ws, 10.0) == ((0.0, -5.0, -10.0), (0.0, -0.5, 0.0))
    assert _target(ws, 40.0) == ((0.0, -20.0, -10.0), (0.0, 0.0, 0.0))  # reached exactly at 40 s
    assert _target(ws, 70.0) == ((0.0, -20.0, -10.0), (0.0, 0.0, 0.0))


def test_linear_stop_point_off_the_line_stops_at_its_projection() -> None:
    ws = WorldScript(_mission({"type": "linear", "velocity": [1, 0, 0], "stop_at": [10, 3, -10]}))
    assert _target(ws, 50.0)[0] == pytest.approx((10.0, 0.0, -10.0))


def test_linear_without_stop_and_before_time_zero() -> None:
    ws = WorldScript(_mission({"type": "linear", "velocity": [0.1, 0.2, 0]}))
    assert _target(ws, 50.0)[0] == pytest.approx((5.0, 10.0, -10.0))
    assert _target(ws, -3.0) == _target(ws, 0.0)


def test_waypoints_hold_the_last_point() -> None:
    motion = {"type": "waypoints", "speed": 2.0, "points": [[10, 0, -10], [10, 10, -10]]}
    ws = WorldScript(_mission(motion))
    assert _target(ws, 2.5) == (pytest.approx((5.0, 0.0, -10.0)), pytest.approx((2.0, 0.0, 0.0)))
    assert _target(ws, 7.5) == (pytest.approx((10.0, 5.0, -10.0)), pytest.approx((0.0, 2.0, 0.0)))
    assert _target(ws, 10.0)[0] == pytest.approx((10.0, 10.0, -10.0))
    assert _target(ws, 30.0) == ((10.0, 10.0, -10.0), (0.0, 0.0, 0.0))


def test_waypoints_loop_back_to_the_start() -> None:
    motion = {"type": "waypoints", "speed": 1.0, "points": [[10, 0, -10], [10, 10, -10]], "loop": True}
    ws = WorldScript(_mission(motion))
    perimeter = 10.0 + 10.0 + math.hypot(10.0, 10.0)
    p, v = _target(ws, 25.0)  # on the closing leg (10, 10) -> start
    s = (25.0 - 20.0) / math.sqrt(2.0)
    assert p == pytest.approx((10.0 - s, 10.0 - s, -10.0)) and v == pytest.approx((-0.7071068, -0.7071068, 0.0))
    for t in (3.0, 12.0, 26.0):
        assert _target(ws, t + 3 * perimeter)[0] == pytest.approx(_target(ws, t)[0], abs=1e-9)


def test_waypoints_skip_zero_length_legs_and_zero_speed_is_static() -> None:
    m = WaypointMotion((0.0, 0.0, 0.0), ((0.0, 0.0, 0.0), (3.0, 0.0, 0.0)), 1.0, False)
    assert m.length_m == 3.0 and m.state(1.0) == ((1.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    still = WaypointMotion((1.0, 2.0, 3.0), ((3.0, 0.0, 0.0),), 0.0, True)
    assert still.state(5.0) == ((1.0, 2.0, 3.0), (0.0, 0.0, 0.0))


def test_circle_phase_from_start_and_sense_of_rotation() -> None:
    # start East of the centre; positive angular speed about +Down: East -> South (clockwise from above)
    motion = {"type": "circle", "center": [0, 0, -10], "radius": 5, "angular_speed": 0.5}
    ws = WorldScript(_mission(motion, start=[0.0, 5.0, -10.0]))
    assert _target(ws, 0.0) == (pytest.approx((0.0, 5.0, -10.0)), pytest.approx((-2.5, 0.0, 0.0)))
    p, v = _target(ws, math.pi)  # a quarter turn
    assert p == pytest.approx((-5.0, 0.0, -10.0), abs=1e-12) and v == pytest.approx((0.0, -2.5, 0.0), abs=1e-12)
    for t in np.linspace(0.0, 30.0, 31):
        p, v = _target(ws, float(t))
        assert math.hypot(p[0], p[1]) == pytest.approx(5.0) and p[2] == -10.0
        assert math.hypot(v[0], v[1]) == pytest.approx(2.5)


def test_circle_in_enu_keeps_its_sense_in_space() -> None:
    # ENU: start East of the centre, angular speed +0.5 about +Up = counter-clockwise from above: East -> North
    motion = {"type": "circle", "center": [0, 0, 10], "radius": 5, "angular_speed": 0.5}
    ws = WorldScript(_mission(motion, frame="enu", start=[5.0, 0.0, 10.0]))
    p, _v = _target(ws, math.pi)  # a quarter turn later the target is North of the centre
    assert p == pytest.approx((5.0, 0.0, -10.0), abs=1e-12)


def test_circle_start_at_the_centre_starts_north() -> None:
    m = CircleMotion((1.0, 1.0, 0.0), (1.0, 1.0, -3.0), 2.0, 0.1)
    assert m.state(0.0)[0] == pytest.approx((3.0, 1.0, -3.0))


def test_velocity_scale_multiplies_every_obstacle_motion() -> None:
    items = [
        {"id": "v", "position": [0, 0, -10], "radius": 1, "velocity": [1, 2, 0]},
        {"id": "l", "position": [0, 0, -10], "radius": 1, "motion": {"type": "linear", "velocity": [0, 1, 0]}},
        {"id": "w", "position": [0, 0, -10], "radius": 1,
         "motion": {"type": "waypoints", "speed": 1, "points": [[30, 0, -10]]}},
        {"id": "c", "position": [0, 5, -10], "radius": 1,
         "motion": {"type": "circle", "center": [0, 0, -10], "radius": 5, "angular_speed": 0.2}},
    ]
    full = {o.id: o for o in WorldScript(_mission(items=items, scale=1.0)).snapshot(4.0).obstacles}
    tenth = {o.id: o for o in WorldScript(_mission(items=items, scale=0.1)).snapshot(40.0).obstacles}
    for oid in "vlwc":
        assert tenth[oid].p_ned_m == pytest.approx(full[oid].p_ned_m)  # same path, 10x slower
        assert tenth[oid].v_ned_m_s == pytest.approx(tuple(0.1 * x for x in full[oid].v_ned_m_s))
    # the target is not an obstacle: not scaled
    m = _mission({"type": "linear", "velocity": [0.4, 0, 0]}, scale=0.1)
    assert _target(WorldScript(m), 1.0)[1] == (0.4, 0.0, 0.0)


def test_fold_is_a_triangle_wave() -> None:
    assert fold(3.0, 0.0, 10.0) == (3.0, 1.0)
    assert fold(12.0, 0.0, 10.0) == (8.0, -1.0)
    assert fold(-2.0, 0.0, 10.0) == (2.0, -1.0)
    assert fold(23.0, 0.0, 10.0) == (3.0, 1.0)


def test_reflect_flips_the_outward_component_at_the_wall() -> None:
    items = [{"id": "o", "position": [40, 0, -10], "radius": 1, "velocity": [2, 1, 0]}]
    ws = WorldScript(_mission(items=items, boundary="reflect"))
    o = ws.snapshot(4.0).obstacles[0]
    assert o.p_ned_m == pytest.approx((48.0, 4.0, -10.0)) and o.v_ned_m_s == (2.0, 1.0, 0.0)
    o = ws.snapshot(7.0).obstacles[0]  # hit x = 50 at t = 5, now coming back
    assert o.p_ned_m == pytest.approx((46.0, 7.0, -10.0)) and o.v_ned_m_s == (-2.0, 1.0, 0.0)
    # boundary none: straight on
    free = WorldScript(_mission(items=items, boundary="none")).snapshot(7.0).obstacles[0]
    assert free.p_ned_m == pytest.approx((54.0, 7.0, -10.0))


@pytest.mark.parametrize("name", ["paper-m3", "paper-m4"])
def test_reflect_keeps_obstacle_centres_inside_the_arena_for_200_s(name: str) -> None:
    m = load_mission(MISSIONS / f"{name}.yaml")
    assert m.arena is not None
    lo, hi = m.arena.min, m.arena.max
    ws = WorldScript(m)
    dt = 0.05
    prev = ws.snapshot(0.0).obstacles
    flips = 0
    for k in range(1, 4001):
        cur = ws.snapshot(k * dt).obstacles
        for a, b in zip(prev, cur):
            assert all(lo[i] - 1e-9 <= b.p_ned_m[i] <= hi[i] + 1e-9 for i in range(3)), (b, k * dt)
            speed_a, speed_b = (math.dist(a.v_ned_m_s, (0, 0, 0)), math.dist(b.v_ned_m_s, (0, 0, 0)))
            assert speed_b == pytest.approx(speed_a)  # reflection keeps the speed
            flips += sum(1 for i in range(3) if a.v_ned_m_s[i] * b.v_ned_m_s[i] < 0.0)
        prev = cur
    assert flips > 10  # the obstacles do bounce


def test_literal_m3_obstacles_leave_the_arena() -> None:
    m = load_mission(MISSIONS / "paper-m3-literal.yaml")
    assert m.arena is not None
    ws = WorldScript(m)
    assert all(not m.arena.contains(o.p_ned_m) for o in ws.snapshot(20.0).obstacles)


@pytest.mark.parametrize("name", ["paper-m1", "paper-m2", "paper-m3", "paper-m4", "paper-m3-literal"])
def test_snapshots_are_deterministic_and_order_independent(name: str) -> None:
    m = load_mission(MISSIONS / f"{name}.yaml")
    times = np.random.default_rng(7).uniform(-1.0, 200.0, 300).tolist()
    forward = [WorldScript(m).snapshot(t) for t in sorted(times)]
    ws = WorldScript(m)
    shuffled = {t: ws.snapshot(t) for t in times}  # random, non-monotonic order on one instance
    again = WorldScript(load_mission(MISSIONS / f"{name}.yaml"))
    for t, snap in zip(sorted(times), forward):
        assert shuffled[t] == snap == again.snapshot(t)


def test_paper_m2_target_path() -> None:
    ws = WorldScript(load_mission(MISSIONS / "paper-m2.yaml"))
    # ENU (25, 43, 12) -> (5, 43, 12) at 0.5 m/s: NED (43, 25, -12) -> (43, 5, -12), stops at 40 s
    assert _target(ws, 0.0) == ((43.0, 25.0, -12.0), (0.0, -0.5, 0.0))
    assert _target(ws, 30.0)[0] == pytest.approx((43.0, 10.0, -12.0))
    assert _target(ws, 60.0) == ((43.0, 5.0, -12.0), (0.0, 0.0, 0.0))


def test_paper_m3_obstacle_velocities_are_table_6_scaled() -> None:
    ws = WorldScript(load_mission(MISSIONS / "paper-m3.yaml"))
    o1 = ws.snapshot(0.0).obstacles[0]
    # Table 6 O1 ENU (7, 9, 3) x 0.1 -> NED (0.9, 0.7, -0.3); centre ENU (12, 30, 15) -> NED (30, 12, -15)
    assert o1.id == "o1" and o1.p_ned_m == (30.0, 12.0, -15.0) and o1.radius_m == 2.0
    assert o1.v_ned_m_s == pytest.approx((0.9, 0.7, -0.3))


def test_linear_motion_class_directly() -> None:
    m = LinearMotion((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), stop_at=(-5.0, 0.0, 0.0))  # behind: stops at once
    assert m.state(3.0) == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def test_every_motion_type_of_the_mission_file_has_its_row():
    from typing import get_args

    from fc.contracts.mission_file import MotionType
    from gcs.world_script import MOTIONS

    assert set(MOTIONS) == set(get_args(MotionType))
