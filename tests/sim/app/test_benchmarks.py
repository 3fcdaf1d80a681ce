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


def test_the_estimate_error_benchmark_gives_the_ekfs_error_in_a_hover_and_a_scenario():
    from sim.app.benchmarks.estimate_error import hover_error, scenario_error

    keys = {"pos_rms_m", "pos_max_m", "vel_rms_m_s", "vel_max_m_s", "att_rms_deg", "att_max_deg"}
    for e in (hover_error(hold_s=2.0), scenario_error("S2")):
        assert set(e) == keys
        assert 0.0 < e["pos_rms_m"] <= e["pos_max_m"] < 1.0 and 0.0 < e["vel_rms_m_s"] <= e["vel_max_m_s"] < 0.5
        assert 0.0 < e["att_rms_deg"] <= e["att_max_deg"] < 5.0 and e["att_rms_deg"] < 1.0
