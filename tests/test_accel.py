"""The compiled cores (fc.accel): compiled where a C compiler is, bit-identical to their Python source."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fc import accel

ROOT = Path(__file__).resolve().parent.parent
PURE = os.environ.get(accel.PURE_ENV, "") not in ("", "0")

# A scenario with a disturbance under both controllers, and a paper mission through modes, APF and world:
# every compiled module runs. Prints one digest of everything flown.
FLIGHTS = """
import hashlib, json
import numpy as np
from fc import accel
from gcs.mission_file import load_mission
from sim.mission_run import simulate
from sim.scenarios import run, scenario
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
    import json

    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_cores_run_compiled_where_a_c_compiler_is():
    if PURE:
        pytest.skip(f"{accel.PURE_ENV}=1: the cores run as Python on purpose")
    if shutil.which(os.environ.get("CC", "cc")) is None:
        pytest.skip("no C compiler: pip install leaves the cores pure Python")
    status = accel.compiled()
    assert all(status.values()), f"not compiled: {[m for m, c in status.items() if not c]} (pip install -e . again)"
    assert accel.stale_modules() == []


def test_compiled_and_pure_python_fly_the_same_bits():
    compiled, pure = fly(pure=False), fly(pure=True)
    assert pure["compiled"] is False
    if not compiled["compiled"]:
        pytest.skip("the cores are not compiled here: nothing to compare")
    assert compiled["digest"] == pure["digest"]


def test_an_edited_source_runs_as_python(tmp_path, monkeypatch):
    """A source newer than its extension (an edit since the install) is stale; the switch then loads sources."""
    src, exts = accel._paths("fc.smc")
    if not exts:
        pytest.skip("the cores are not compiled here")
    newer = exts[0].stat().st_mtime + 2 * accel.STALE_SLACK_S
    monkeypatch.setattr(accel, "_paths", lambda m: (src, exts) if m != "fc.smc" else (_Touched(src, newer), exts))
    assert accel.stale_modules() == ["fc.smc"]


class _Touched:
    """A path whose mtime is given (the real file is left alone)."""

    def __init__(self, path: Path, mtime: float):
        self._path = path
        self._mtime = mtime

    def exists(self) -> bool:
        return True

    def stat(self):
        return os.stat_result((0, 0, 0, 0, 0, 0, 0, 0, self._mtime, 0))
