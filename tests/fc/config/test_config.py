"""Strict config loading: every YAML in the repo loads; bad keys and values fail naming the key."""

import math
from pathlib import Path

import pytest

from fc.config.tree import FcConfig, load_config
from fc.contracts.schema import ConfigError, from_dict, load_yaml, read_yaml
from fc.contracts.types import Axis, VehicleModel

ROOT = Path(__file__).resolve().parents[3]


def test_default_config_has_the_paper_gains():
    cfg = load_config()
    assert cfg.controller == "nt_st_smc"
    assert cfg.gains.st_smc.x.k == 22.2 and cfg.gains.st_smc.x.lam == 0.92
    assert cfg.gains.nt_st_smc.z.k == 25.03 and cfg.gains.nt_st_smc.yaw.lam == 3.17
    assert cfg.gains.nt_st_smc.gamma == pytest.approx(4 / 3)


def test_physical_loop_scales_only_the_position_k():
    cfg = load_config(overrides={"controller": "st_smc"})
    assert cfg.axis_gains(Axis.X).k1 == pytest.approx(2.22)
    assert cfg.axis_gains(Axis.ROLL).k1 == pytest.approx(11.5)
    ideal = load_config(overrides={"controller": "st_smc", "inner_loop": "ideal"})
    assert ideal.axis_gains(Axis.X).k1 == pytest.approx(22.2)


def every_repo_yaml():
    return sorted(p for p in ROOT.rglob("*.yaml") if ".venv" not in p.parts and "build" not in p.parts)


@pytest.mark.parametrize("path", every_repo_yaml(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_yaml_in_the_repo_loads(path):
    rel = path.relative_to(ROOT)
    if rel.parts[0] == "fc":
        load_config(path)
    elif rel.parts[0] == "sim" and rel.parts[1] == "profiles":
        load_yaml(VehicleModel, path)
    elif rel.parts[0] == "missions":
        from sim.app.simulate import load_checked

        load_checked(path)
    else:
        assert read_yaml(path) is not None


def write(tmp_path, text):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p


def test_unknown_key_names_the_key_and_file(tmp_path):
    p = write(tmp_path, "gains:\n  st_smc:\n    x: {k: 1.0, lam: 1.0, kk: 2}\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: gains\.st_smc\.x\.kk: unknown key"):
        load_config(p)


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf"])
def test_non_finite_number_fails(tmp_path, value):
    p = write(tmp_path, f"control_rate_hz: {value}\n")
    with pytest.raises(ConfigError, match="control_rate_hz: must be a finite number"):
        load_config(p)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("controller: pid\n", "controller: must be one of st_smc, nt_st_smc"),
        ("gains: {nt_st_smc: {x: {k: -1.0, lam: 1}}}\n", r"gains\.nt_st_smc\.x\.k: must be > 0"),
        ("gains: {nt_st_smc: {gamma: 2.5}}\n", r"gamma: must be <= 2"),
        ("model: {mass_kg: heavy}\n", r"model\.mass_kg: must be a number"),
        ("model: {inertia_kg_m2: [1, 2]}\n", r"model\.inertia_kg_m2: must have 3 elements"),
        ("position: {tilt_max_deg: 95}\n", r"position\.tilt_max_deg: must be <= 80"),
        ("- a list\n", "must be a mapping"),
        ("controller: [\n", "not valid YAML"),
    ],
)
def test_bad_values_fail_with_the_key(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        load_config(write(tmp_path, text))


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.yaml")


def test_missing_required_key_is_named():
    with pytest.raises(ConfigError, match="inertia_kg_m2: missing required key"):
        from_dict(VehicleModel, {"mass_kg": 1.0, "arm_m": 0.2, "c_thrust_n_s2": 1e-5, "c_drag_nm_s2": 1e-7})


def test_bool_is_not_a_number():
    with pytest.raises(ConfigError, match="control_rate_hz: must be a number"):
        load_config(overrides={"control_rate_hz": True})


def test_config_is_frozen():
    cfg = load_config()
    with pytest.raises(AttributeError):
        cfg.controller = "st_smc"  # type: ignore[misc]
    assert isinstance(cfg, FcConfig) and math.isclose(cfg.control_dt_s, 0.002)
