"""The benchmark scripts (sim/app/benchmarks) still run: the two quick ones, with tiny counts."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize(("name", "args", "expect"), [
    ("hil_codec", ["--number", "50"], "HIL_ACTUATOR_CONTROLS"),
    ("periods", ["--periods", "50", "--runs", "1"], "us CPU per period"),
])
def test_a_benchmark_runs_as_a_module_and_prints_its_figures(tmp_path, name, args, expect):
    proc = subprocess.run([sys.executable, "-m", f"sim.app.benchmarks.{name}", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert expect in proc.stdout


def test_the_estimator_benchmark_times_the_filter_per_imu_sample():
    from sim.app.benchmarks.estimator import estimator_us

    p50, p99 = estimator_us(cycles=60)
    assert 0.0 < p50 <= p99 < 1e5
