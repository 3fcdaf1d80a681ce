"""The compiled cores (fc.platform.accel): compiled where a C compiler is, bit-identical to their Python source."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fc.platform import accel

ROOT = Path(__file__).resolve().parents[3]
PURE = accel.pure_requested()

# A scenario with a disturbance under both controllers, and a paper mission through modes, APF and world:
# every compiled module runs. Prints one digest of everything flown.
FLIGHTS = """
import hashlib, json
import numpy as np
from fc.platform import accel
from fc.contracts.mission_file import load_mission
from sim.app.simulate import simulate
from sim.app.scenarios import run, scenario
h = hashlib.sha256()
for controller in ("st_smc", "nt_st_smc"):
    tr = run(scenario("S3"), controller)
    for a in (tr.p, tr.eta, tr.s, tr.u):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
rows = []
res = simulate(load_mission("missions/paper-m4.yaml"), record=rows)
res.pop("wall_time_s")
h.update(json.dumps(res, sort_keys=True, default=str).encode())
h.update(json.dumps([r["p"] for r in rows]).encode())
print(json.dumps({"compiled": all(accel.compiled().values()), "digest": h.hexdigest()}))
"""


def fly(pure: bool) -> dict:
    env = {k: v for k, v in os.environ.items() if k != accel.PURE_ENV}
    if pure:
        env[accel.PURE_ENV] = "1"
    out = subprocess.run([sys.executable, "-c", FLIGHTS], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_cores_run_compiled_where_a_c_compiler_is():
    if PURE:
        pytest.skip(f"{accel.PURE_ENV}=1: the cores run as Python on purpose")
    if shutil.which(os.environ.get("CC", "cc")) is None:
        pytest.skip("no C compiler: pip install leaves the cores pure Python")
    status = accel.compiled()
    assert all(status.values()), f"not compiled: {[m for m, c in status.items() if not c]} (pip install -e . again)"
    assert accel.stale_sources() == []


def test_compiled_and_pure_python_fly_the_same_bits():
    compiled, pure = fly(pure=False), fly(pure=True)
    assert pure["compiled"] is False
    if not compiled["compiled"]:
        pytest.skip("the cores are not compiled here: nothing to compare")
    assert compiled["digest"] == pure["digest"]


def _project_copy(tmp_path: Path) -> Path:
    """The project's packages copied to tmp_path (to edit them there, the real files left alone)."""
    for pkg in accel.PROJECT_PACKAGES:
        shutil.copytree(ROOT / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.json"))
    return tmp_path


def _built(root: Path) -> Path:
    """A manifest of `root` as a build writes it (setup.py)."""
    path = root / "manifest.json"
    path.write_text(json.dumps(accel.manifest(root)))
    return path


def _edit(path: Path) -> None:
    path.write_text(path.read_text() + "\n# edited\n")


@pytest.mark.parametrize("edited", ["fc/control/smc.py", "fc/contracts/types.py", "fc/flight/mission.py"])
def test_an_edited_hot_path_source_makes_the_cores_stale(tmp_path, edited):
    """A compiled source, or one of the modules they import (directly or not), changed since the build."""
    root = _project_copy(tmp_path)
    built = _built(root)
    assert accel.stale_sources(root, built) == []
    _edit(root / edited)
    assert accel.stale_sources(root, built) == [edited]


@pytest.mark.parametrize("edited", ["fc/mavlink/server.py", "fc/mavlink/commands.py", "fc/config/params.py",
                                    "fc/__main__.py", "gcs/__init__.py", "sim/app/bench.py"])
def test_an_edit_outside_the_hot_path_leaves_the_cores_compiled(tmp_path, edited):
    """The ground-station server, the param service, gcs, the command lines: not what the cores were built from."""
    root = _project_copy(tmp_path)
    built = _built(root)
    _edit(root / edited)
    assert accel.stale_sources(root, built) == []


def test_a_missing_manifest_or_a_new_compiled_module_makes_the_cores_stale(tmp_path, monkeypatch):
    root = _project_copy(tmp_path)
    assert accel.stale_sources(root, root / "none.json")
    built = _built(root)
    monkeypatch.setattr(accel, "COMPILED_MODULES", (*accel.COMPILED_MODULES, "fc.avoidance.apf"))
    assert accel.stale_sources(root, built) == ["fc/platform/accel.py (COMPILED_MODULES)"]


def test_stale_cores_run_as_python_with_one_warning_naming_the_file(monkeypatch, caplog):
    monkeypatch.delenv(accel.PURE_ENV, raising=False)
    monkeypatch.setattr(sys, "meta_path", [f for f in sys.meta_path if not isinstance(f, accel._SourceFinder)])
    monkeypatch.setattr(accel, "extension_files", lambda root=None: [Path("fc/compiled__mypyc.so")])
    monkeypatch.setattr(accel, "stale_sources", lambda: ["fc/control/smc.py"])
    with caplog.at_level("WARNING", logger=accel.__name__):
        accel.install_switch()
    assert [r.getMessage() for r in caplog.records if "fc/control/smc.py" in r.getMessage()]
    assert len(caplog.records) == 1
    finder = sys.meta_path[0]
    assert isinstance(finder, accel._SourceFinder)
    spec = finder.find_spec("fc.control.smc", None)
    assert spec is not None and spec.origin == str(ROOT / "fc" / "control" / "smc.py")
    assert finder.find_spec("fc.mavlink.server", None) is None


def _project_imports(module: str) -> set[str]:
    import ast

    src = accel._source(module)
    assert src is not None, module
    out = set()
    for node in ast.walk(ast.parse(src.read_text())):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
            [node.module] if isinstance(node, ast.ImportFrom) and node.module else [])
        out |= {n for n in names if n.split(".")[0] in ("fc", "sim", "gcs")}
    return out


def test_the_build_watches_every_project_module_a_core_imports():
    """An edit to what a compiled module imports must make it stale (compiled code reads NamedTuples by index)."""
    watched = accel.closure()
    for m in accel.COMPILED_MODULES:
        assert _project_imports(m) <= set(watched), m
    for m in list(watched):
        assert _project_imports(m) <= set(watched), m


def test_the_ground_station_server_is_no_import_of_the_compiled_cores():
    """fc.links.loop talks to it through a Protocol: editing telemetry must not run the hot path as Python."""
    watched = accel.closure()
    assert "fc.mavlink.server" not in watched and "fc.config.params" not in watched
    assert not [m for m in watched if m.startswith("gcs")]


def test_a_module_added_to_compiled_modules_brings_its_imports_along():
    assert {"fc.flight.controller", "fc.flight.commands", "fc.avoidance.apf", "fc.config.tree"} <= set(
        accel.closure(["fc.links.loop"]))


HINTS = """
import dataclasses, json, typing
from fc.platform import accel
out = {}
for m in accel.COMPILED_MODULES:
    mod = __import__(m, fromlist=["_"])
    for name, obj in vars(mod).items():
        if dataclasses.is_dataclass(obj) and obj.__module__ == m:
            out[f"{m}.{name}"] = {k: repr(v) for k, v in typing.get_type_hints(obj).items()}
print(json.dumps({"compiled": all(accel.compiled().values()), "hints": out}))
"""


def _config_hints(pure: bool) -> dict:
    env = {k: v for k, v in os.environ.items() if k != accel.PURE_ENV}
    if pure:
        env[accel.PURE_ENV] = "1"
    out = subprocess.run([sys.executable, "-c", HINTS], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_config_dataclasses_of_compiled_modules_read_the_same_type_hints_compiled_and_pure():
    """fc.contracts.schema reads the hints: a compiled dataclass once read Vec3 as `type` (accel's docstring)."""
    compiled, pure = _config_hints(pure=False), _config_hints(pure=True)
    assert pure["compiled"] is False
    assert {"fc.control.smc.SmcGains", "fc.control.refgen.RefGenConfig", "fc.estimation.estimator.HomeOrigin",
            "sim.plant.sensors.SensorConfig"} <= set(pure["hints"])
    if not compiled["compiled"]:
        pytest.skip("the cores are not compiled here: nothing to compare")
    assert compiled["hints"] == pure["hints"]
    assert not [(c, f) for c, hints in compiled["hints"].items() for f, h in hints.items() if h == repr(type)]


def test_every_dataclass_of_a_compiled_module_stays_a_python_class():
    """Marked native_class=False: a native (compiled) frozen dataclass fails copy.copy and dataclasses.replace."""
    import ast

    for m in accel.COMPILED_MODULES:
        src = accel._source(m)
        assert src is not None
        for node in ast.walk(ast.parse(src.read_text())):
            if isinstance(node, ast.ClassDef) and any("dataclass" in ast.unparse(d) for d in node.decorator_list):
                assert "mypyc_attr(native_class=False)" in [ast.unparse(d) for d in node.decorator_list], \
                    f"{m}.{node.name}"


def test_config_types_copy_replace_and_pickle_compiled_or_not():
    import copy
    import dataclasses
    import pickle

    from fc.control.refgen import RefGenConfig
    from fc.control.smc import SmcGains, Surface
    from fc.estimation.estimator import HomeOrigin
    from sim.plant.sensors import SensorConfig

    for cfg in (SmcGains(Surface.NT, lam=2.0, k1=1.0, k2=0.5), RefGenConfig(), HomeOrigin(), SensorConfig(seed=3)):
        assert copy.copy(cfg) == cfg and copy.deepcopy(cfg) == cfg and pickle.loads(pickle.dumps(cfg)) == cfg
        field = dataclasses.fields(cfg)[1].name
        changed = dataclasses.replace(cfg, **{field: 1})
        assert getattr(changed, field) == 1 and changed != cfg
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(cfg, field, 1)


def test_config_types_load_vectors_compiled_or_not():
    """SensorConfig's Vec3 fields through fc.contracts.schema (a compiled dataclass read them as `type`)."""
    from fc.contracts.schema import from_dict
    from sim.plant.sensors import SensorConfig

    cfg = from_dict(SensorConfig, {"accel_bias_frd_m_s2": [0.1, 0, 0]})
    assert cfg.accel_bias_frd_m_s2 == (0.1, 0.0, 0.0)


def test_compiled_cores_have_no_expression_of_type_any(tmp_path):
    """mypyc runs an expression typed Any on boxed Python objects with generic operations: `float ** float`
    is Any to mypy (a negative base gives a complex), and the SMC law ran twice as slow for it. Every
    expression of the compiled cores is typed (mypy's --disallow-any-expr: annotated assignments and
    casts may take an Any)."""
    pytest.importorskip("mypy")  # the test extra pins the build's mypy
    sources = [str(accel._source(m)) for m in accel.COMPILED_MODULES]
    # in a subprocess: mypy raises the interpreter's recursion limit for good (json's depth checks need it)
    run = subprocess.run([sys.executable, "-m", "mypy", "--disallow-any-expr", "--follow-imports=silent",
                          "--no-error-summary", "--cache-dir", str(tmp_path), *sources],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    untyped = [line for line in run.stdout.splitlines() if 'Expression has type "Any"' in line]
    assert not untyped and "error" not in run.stderr.lower(), "\n".join(untyped) or run.stderr
