"""Tests of the strict mission loader (fc/contracts/mission_file.py, interfaces.md 6, control.md 5 and T13)."""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from fc.avoidance.config import ApfConfig
from fc.config.tree import load_config
from fc.contracts.mission_file import Mission, config_overrides, enu_to_ned, load_mission
from fc.contracts.schema import ConfigError

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
PAPER = ["paper-m1", "paper-m2", "paper-m3", "paper-m4", "paper-m3-literal"]

BASE: dict[str, Any] = {
    "name": "unit",
    "description": "a test mission",
    "frame": "enu",
    "duration_s": 60,
    "controller": "nt_st_smc",
    "vehicle": {"spawn": [-10, -20, 0], "takeoff_alt_m": 12, "radius_m": 0.4},
    "target": {"start": [40, 43, 12], "motion": {"type": "linear", "velocity": [-0.3, 0, 0], "stop_at": [25, 43, 12]}},
    "obstacles": {
        "velocity_scale": 0.1,
        "items": [
            {"id": "o1", "position": [12, 30, 15], "radius": 2.0, "velocity": [7, 9, 3]},
            {"id": "o2", "position": [0, 10, 12], "radius": 1.5,
             "motion": {"type": "circle", "center": [0, 10, 12], "radius": 4, "angular_speed": 0.2}},
        ],
    },
    "arena": {"min": [-25, -25, 8], "max": [45, 50, 18], "boundary": "reflect"},
    "success": {"capture_radius_m": 1.0, "capture_within_s": 60, "follow_radius_m": 2.0, "min_clearance_m": 0.0},
    "apf": {},
    "disturbance": {},
}


def _write(tmp_path: Path, data: Any, name: str = "mission.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _edit(fn: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    fn(data)
    return data


# ---------------------------------------------------------------------- the repo's missions
@pytest.mark.parametrize("name", PAPER)
def test_every_paper_mission_loads(name: str) -> None:
    m = load_mission(MISSIONS / f"{name}.yaml")
    assert isinstance(m, Mission) and m.name == name and m.frame == "enu"
    assert m.controller == "nt_st_smc"
    assert m.vehicle.spawn == (-20.0, -10.0, 0.0) and m.vehicle.takeoff_alt_m == 12.0
    assert m.target.start[2] == -12.0
    assert [o.radius for o in m.obstacles.items] == [2.0] * 6
    assert m.arena is not None and m.arena.min == (-25.0, -25.0, -18.0) and m.arena.max == (50.0, 45.0, -8.0)
    assert m.success.capture_radius_m == 1.0 and m.success.follow_median_m == 0.5
    assert dict(m.apf) == {} and dict(m.disturbance) == {}


def test_all_mission_files_load_and_have_unique_names() -> None:
    files = sorted(MISSIONS.glob("*.yaml"))
    assert {f.stem for f in files} >= set(PAPER)
    names = [load_mission(f).name for f in files]
    assert len(names) == len(set(names))


def test_paper_mission_numbers() -> None:
    m1, m2, m3, m4, lit = (load_mission(MISSIONS / f"{n}.yaml") for n in PAPER)
    # Table 5 centres (ENU) -> NED
    assert [o.position for o in m1.obstacles.items] == [
        (30.0, 12.0, -15.0), (35.0, 35.0, -12.0), (27.0, 1.0, -12.0), (10.0, 0.0, -12.0), (0.0, 0.0, -12.0),
        (-8.0, -20.0, -12.0)]
    assert m1.target.start == (43.0, 20.0, -12.0) and m1.target.motion.type == "static" and m1.duration_s == 60
    assert m2.target.start == (43.0, 25.0, -12.0) and m2.target.motion.stop_at == (43.0, 5.0, -12.0)
    assert m2.target.motion.velocity == (0.0, -0.5, 0.0)
    assert m3.target.start == (43.0, 45.0, -12.0) and m3.target.motion.stop_at == (43.0, 27.0, -12.0)
    assert m3.target.motion.velocity == (0.0, -0.3, 0.0) and m3.duration_s == 70
    assert m4.target.start == (43.0, 40.0, -12.0) and m4.target.motion.stop_at == (43.0, 25.0, -12.0)
    # Table 6 (M3) and Table 7 (M4) velocities, verbatim ENU -> NED, scaled 0.1 with reflect
    table6 = [(7, 9, 3), (0, -25, 2), (10, -20, 5), (8, -5, 4), (5, -10, 2), (4, 10, 3)]
    assert [o.velocity for o in m3.obstacles.items] == [enu_to_ned(tuple(map(float, v))) for v in table6]
    assert [o.velocity for o in m4.obstacles.items] == [(0.0, 0.0, 0.0)] * 3 + [
        enu_to_ned(tuple(map(float, v))) for v in table6[3:]]
    assert m3.obstacles.velocity_scale == m4.obstacles.velocity_scale == 0.1
    assert m3.arena is not None and m3.arena.boundary == "reflect"
    assert lit.obstacles.velocity_scale == 1.0 and lit.arena is not None and lit.arena.boundary == "none"
    assert m3.obstacles.velocity_table is not None and "7 t(i)" in m3.obstacles.velocity_table


# ---------------------------------------------------------------------- conversion (T13)
def test_t13_enu_to_ned_positions_and_velocities(tmp_path: Path) -> None:
    data = _edit(lambda d: d["target"].update(start=[-10, -20, 12], motion={"type": "static"}))
    data["vehicle"]["spawn"] = [30, 30, 0]
    m = load_mission(_write(tmp_path, data))
    assert m.target.start == (-20.0, -10.0, -12.0)
    assert m.obstacles.items[0].velocity == (9.0, 7.0, -3.0)
    assert m.vehicle.spawn == (30.0, 30.0, 0.0)
    assert enu_to_ned((-10.0, -20.0, 12.0)) == (-20.0, -10.0, -12.0)
    assert enu_to_ned((7.0, 9.0, 3.0)) == (9.0, 7.0, -3.0)


def test_enu_conversion_of_motions_and_arena(tmp_path: Path) -> None:
    m = load_mission(_write(tmp_path, BASE))
    assert m.frame == "enu"
    assert m.target.motion.velocity == (0.0, -0.3, 0.0) and m.target.motion.stop_at == (43.0, 25.0, -12.0)
    circle = m.obstacles.items[1].motion
    assert circle is not None and circle.center == (10.0, 0.0, -12.0)
    assert circle.angular_speed == -0.2  # about +Up in the file = about +Down with the other sign
    assert circle.radius == 4.0
    assert m.arena is not None and m.arena.min == (-25.0, -25.0, -18.0) and m.arena.max == (50.0, 45.0, -8.0)
    wp = _edit(lambda d: d["target"].update(motion={"type": "waypoints", "speed": 1, "points": [[1, 2, 10]]}))
    assert load_mission(_write(tmp_path, wp)).target.motion.points == ((2.0, 1.0, -10.0),)


def test_ned_file_is_kept_as_written(tmp_path: Path) -> None:
    data = {"name": "n", "frame": "ned", "duration_s": 10, "vehicle": {"spawn": [0, 0, 0], "takeoff_alt_m": 5},
            "target": {"start": [10, 5, -5]},
            "arena": {"min": [-20, -20, -20], "max": [20, 20, 0]}}
    m = load_mission(_write(tmp_path, data))
    assert m.frame == "ned" and m.target.start == (10.0, 5.0, -5.0) and m.target.motion.type == "static"
    assert m.arena is not None and m.arena.boundary == "none"
    assert m.obstacles.items == () and m.controller == "nt_st_smc" and m.vehicle.radius_m == 0.4


# ---------------------------------------------------------------------- apf and disturbance sections
def test_apf_overrides_are_validated_and_applied(tmp_path: Path) -> None:
    data = _edit(lambda d: d.update(apf={"eta_m3_s": 8, "variant": "khatib"}))
    m = load_mission(_write(tmp_path, data), apf_schema=ApfConfig)
    assert dict(m.apf) == {"eta_m3_s": 8.0, "variant": "khatib"}
    cfg = _applied(m).apf
    assert isinstance(cfg, ApfConfig) and cfg.eta_m3_s == 8.0 and cfg.variant == "khatib" and cfg.k_p_1_s == 0.25
    with pytest.raises(TypeError):
        m.apf["eta_m3_s"] = 1.0  # type: ignore[index]


def _applied(m: Mission) -> Any:
    """The fc config with the mission's config_overrides merged in (what sim.app.simulate.build_flight does)."""
    overrides: dict[str, Any] = {}
    for path, value in config_overrides(m):
        *parents, leaf = path.split(".")
        node = overrides
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = value
    return load_config(overrides=overrides)


def test_apf_overrides_without_a_schema_are_checked_for_shape_and_validated_when_applied(tmp_path: Path) -> None:
    path = _write(tmp_path, _edit(lambda d: d.update(apf={"k_p": 1.0})))
    m = load_mission(path)  # the key is unknown to ApfConfig, but no schema was given
    assert ("apf.k_p", 1.0) in config_overrides(m)
    with pytest.raises(ConfigError, match=r"apf\.k_p: unknown key"):  # the fc's config rejects it when applied
        _applied(m)
    bad = _write(tmp_path, _edit(lambda d: d.update(apf={"eta_m3_s": math.inf})), "inf.yaml")
    with pytest.raises(ConfigError, match=rf"{bad}: apf\.eta_m3_s: must be a finite number"):
        load_mission(bad)
    lst = _write(tmp_path, _edit(lambda d: d.update(apf={"eta_m3_s": [1, 2]})), "list.yaml")
    with pytest.raises(ConfigError, match=rf"{lst}: apf\.eta_m3_s: must be a number"):
        load_mission(lst)


def test_disturbance_is_kept_as_a_read_only_mapping(tmp_path: Path) -> None:
    dist = {"wind": {"mean_ned_m_s": [1.0, 0.0, 0.0]}, "steps": [{"t_on_s": 10}]}
    m = load_mission(_write(tmp_path, _edit(lambda d: d.update(disturbance=dist))))
    assert m.disturbance["wind"]["mean_ned_m_s"] == (1.0, 0.0, 0.0)
    assert m.disturbance["steps"][0]["t_on_s"] == 10
    with pytest.raises(TypeError):
        m.disturbance["wind"]["x"] = 1  # type: ignore[index]


# ---------------------------------------------------------------------- rejected input
def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """An edit setting a dotted path (list indices as numbers); value DELETE removes the key."""

    def fn(d: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = d
        for p in parents:
            node = node[int(p)] if p.isdigit() else node[p]
        key: Any = int(last) if last.isdigit() else last
        if value is DELETE:
            del node[key]
        else:
            node[key] = value

    return fn


DELETE = object()

BAD: list[tuple[str, Callable[[dict[str, Any]], None], str]] = [
    # unknown keys
    ("unknown top-level key", _set("colour", "red"), r"colour: unknown key"),
    ("unknown nested key", _set("vehicle.mass_kg", 1.5), r"vehicle\.mass_kg: unknown key"),
    ("unknown item key", _set("obstacles.items.0.mass", 1), r"obstacles\.items\[0\]\.mass: unknown key"),
    ("unknown success key", _set("success.capture_m", 1), r"success\.capture_m: unknown key"),
    ("key of another motion type", _set("target.motion.speed", 1.0), r"target\.motion: speed: not a key of type"),
    ("unknown apf key", _set("apf", {"k_p": 1.0}), r"apf\.k_p: unknown key"),
    # missing required keys
    ("missing name", _set("name", DELETE), r"name: missing required key"),
    ("missing frame", _set("frame", DELETE), r"frame: missing required key"),
    ("missing spawn", _set("vehicle.spawn", DELETE), r"vehicle\.spawn: missing required key"),
    ("missing target", _set("target", DELETE), r"target: missing required key"),
    ("missing item radius", _set("obstacles.items.0.radius", DELETE), r"obstacles\.items\[0\]\.radius: missing"),
    ("missing item id", _set("obstacles.items.0.id", DELETE), r"obstacles\.items\[0\]\.id: missing"),
    ("linear without velocity", _set("target.motion.velocity", DELETE), r"target\.motion: velocity: missing"),
    ("circle without radius", _set("obstacles.items.1.motion.radius", DELETE),
     r"obstacles\.items\[1\]\.motion: radius: missing"),
    # wrong types
    ("duration as text", _set("duration_s", "long"), r"duration_s: must be a number"),
    ("spawn of two numbers", _set("vehicle.spawn", [1, 2]), r"vehicle\.spawn: must have 3 elements"),
    ("position as text", _set("obstacles.items.0.position", "here"),
     r"obstacles\.items\[0\]\.position: must be a list"),
    ("bad frame", _set("frame", "nwu"), r"frame: must be one of enu, ned"),
    ("bad boundary", _set("arena.boundary", "bounce"), r"arena\.boundary: must be one of reflect, none"),
    ("bad controller", _set("controller", "pid"), r"controller: must be one of"),
    ("bad motion type", _set("target.motion.type", "spiral"), r"target\.motion\.type: must be one of"),
    ("bool as number", _set("vehicle.takeoff_alt_m", True), r"vehicle\.takeoff_alt_m: must be a number"),
    ("items not a list", _set("obstacles.items", {"id": "x"}), r"obstacles\.items: must be a list"),
    ("apf not a mapping", _set("apf", [1, 2]), r"apf: must be a mapping"),
    ("disturbance not a mapping", _set("disturbance", "windy"), r"disturbance: must be a mapping"),
    ("apf value wrong type", _set("apf", {"eta_m3_s": "big"}), r"apf\.eta_m3_s: must be a number"),
    ("apf value out of range", _set("apf", {"rho_0_m": -1}), r"apf\.rho_0_m: must be > 0"),
    # non-finite numbers
    ("nan position", _set("obstacles.items.0.position", [math.nan, 0, 12]),
     r"obstacles\.items\[0\]\.position\[0\]: must be a finite number"),
    ("inf duration", _set("duration_s", math.inf), r"duration_s: must be a finite number"),
    ("nan velocity", _set("obstacles.items.0.velocity", [0, -math.inf, 0]),
     r"obstacles\.items\[0\]\.velocity\[1\]: must be a finite number"),
    # velocity xor motion
    ("both velocity and motion", _set("obstacles.items.1.velocity", [0, 0, 0]),
     r"obstacles\.items\[1\]: velocity: give exactly one of velocity or motion \(got both\)"),
    ("neither velocity nor motion", _set("obstacles.items.0.velocity", DELETE),
     r"obstacles\.items\[0\]: velocity: give exactly one of velocity or motion \(got neither\)"),
    # duplicate ids
    ("duplicate ids", _set("obstacles.items.1.id", "o1"), r"obstacles: items\[1\]\.id: duplicate obstacle id 'o1'"),
    # overlap with the spawn point (radius 2 + vehicle 0.4 > 2.3)
    ("obstacle on the spawn", _set("obstacles.items.0.position", [-10, -20, 2.3]),
     r"obstacles\.items\[0\]\.position: obstacle 'o1' overlaps the spawn point"),
    # target outside the arena
    ("target start outside", _set("target.start", [50, 43, 12]), r"target\.start: target point .* outside the arena"),
    ("target stop outside", _set("target.motion", {"type": "linear", "velocity": [-2, 0, 0], "stop_at": [-30, 43, 12]}),
     r"target\.motion\.stop_at: target point .* outside the arena"),
    ("target waypoint outside", _set("target.motion", {"type": "waypoints", "speed": 1, "points": [[0, 0, 30]]}),
     r"target\.motion\.points\[0\]: target point .* outside the arena"),
    ("target drifts out", _set("target.motion", {"type": "linear", "velocity": [0, 1, 0]}),
     r"target\.motion\.velocity: target point .* outside the arena"),
    # non-positive radii
    ("zero obstacle radius", _set("obstacles.items.0.radius", 0), r"obstacles\.items\[0\]\.radius: must be > 0"),
    ("negative obstacle radius", _set("obstacles.items.0.radius", -1.0), r"obstacles\.items\[0\]\.radius: must be > 0"),
    ("zero circle radius", _set("obstacles.items.1.motion.radius", 0),
     r"obstacles\.items\[1\]\.motion\.radius: must be > 0"),
    ("zero vehicle radius", _set("vehicle.radius_m", 0), r"vehicle\.radius_m: must be > 0"),
    # other geometry
    ("empty arena", _set("arena.max", [45, 50, 8]), r"arena: max\[2\]: must be > min\[2\]"),
    ("stop point behind", _set("target.motion.stop_at", [45, 43, 12]), r"target\.motion\.stop_at: lies behind"),
    ("reflecting obstacle outside", _set("obstacles.items.0.position", [12, 30, 25]),
     r"obstacles\.items\[0\]\.position: obstacle 'o1' starts outside the arena"),
    ("negative velocity scale", _set("obstacles.velocity_scale", -0.1), r"obstacles\.velocity_scale: must be >= 0"),
    ("reserved key", _set("source", "x"), r"source: unknown key"),
]


@pytest.mark.parametrize(("case", "edit", "message"), BAD, ids=[b[0] for b in BAD])
def test_bad_mission_is_rejected_naming_file_and_key(tmp_path: Path, case: str,
                                                     edit: Callable[[dict[str, Any]], None], message: str) -> None:
    path = _write(tmp_path, _edit(edit), name=f"bad-{case.replace(' ', '-')}.yaml")
    with pytest.raises(ConfigError) as err:
        load_mission(path, apf_schema=ApfConfig)
    text = str(err.value)
    assert text.startswith(f"{path}: "), text
    assert re.search(message, text), text


def test_base_mission_itself_is_valid(tmp_path: Path) -> None:
    load_mission(_write(tmp_path, BASE))


def test_yaml_syntax_error_and_non_mapping_root(tmp_path: Path) -> None:
    bad = _write(tmp_path, "name: [unclosed\n", "syntax.yaml")
    with pytest.raises(ConfigError, match=rf"{bad}: not valid YAML"):
        load_mission(bad)
    lst = _write(tmp_path, "- 1\n- 2\n", "list.yaml")
    with pytest.raises(ConfigError, match=rf"{lst}: <root>: must be a mapping"):
        load_mission(lst)
    with pytest.raises(ConfigError, match="cannot read"):
        load_mission(tmp_path / "missing.yaml")


def test_yaml_nan_literal_is_rejected(tmp_path: Path) -> None:
    text = yaml.safe_dump(BASE, sort_keys=False).replace("duration_s: 60", "duration_s: .nan")
    path = _write(tmp_path, text, "nan.yaml")
    with pytest.raises(ConfigError, match=rf"{path}: duration_s: must be a finite number"):
        load_mission(path)


def test_spawn_outside_the_arena_is_allowed(tmp_path: Path) -> None:
    # the paper spawn is on the ground (ENU z = 0), below the arena's z range [8, 18]: only targets are checked
    m = load_mission(_write(tmp_path, BASE))
    assert m.arena is not None and not m.arena.contains(m.vehicle.spawn)


def test_config_overrides_are_controller_radius_takeoff_height_then_the_apf_overrides(tmp_path: Path) -> None:
    path = _write(tmp_path, _edit(lambda d: d.update(apf={"eta_m3_s": 8, "r_uav_m": 9.0})))
    m = load_mission(path, apf_schema=ApfConfig)
    pairs = config_overrides(m)
    assert pairs[:4] == (("controller", m.controller), ("apf.r_uav_m", m.vehicle.radius_m),
                         ("nav.takeoff_alt_m", m.vehicle.takeoff_alt_m), ("apf.eta_m3_s", 8.0))  # the radius wins
    assert all(path.startswith("fence.box_") for path, _ in pairs[4:])
    assert config_overrides(m, "st_smc")[0] == ("controller", "st_smc")


def test_the_arena_and_the_spawn_column_plus_a_margin_set_the_fence_box_about_the_spawn(tmp_path: Path) -> None:
    from fc.config.tree import load_config
    from fc.contracts.mission_file import ARENA_FENCE_MARGIN_M
    from fc.flight.geofence import FenceVerdict, Geofence

    m = load_mission(_write(tmp_path, BASE))
    box = dict(config_overrides(m)[-6:])
    fence = {k.split(".")[1]: v for k, v in box.items()}
    geofence = Geofence(load_config(overrides={"fence": fence}).fence)
    home, margin = m.vehicle.spawn, ARENA_FENCE_MARGIN_M
    lo, hi = m.arena.min, m.arena.max
    assert geofence.check(home, home) is FenceVerdict.INSIDE  # on the ground at the spawn, below the arena
    assert geofence.check(lo, home) is FenceVerdict.INSIDE and geofence.check(hi, home) is FenceVerdict.INSIDE
    assert geofence.check((hi[0] + margin + 0.1, hi[1], hi[2]), home) is FenceVerdict.BOX_NORTH
    assert geofence.check((lo[0], lo[1] - margin - 0.1, lo[2]), home) is FenceVerdict.BOX_EAST
    assert geofence.check((lo[0], lo[1], lo[2] - margin - 0.1), home) is FenceVerdict.BOX_DOWN  # above the top
    no_arena = load_mission(_write(tmp_path, _edit(lambda d: d.pop("arena")), "open.yaml"))
    assert not any(path.startswith("fence.") for path, _ in config_overrides(no_arena))
