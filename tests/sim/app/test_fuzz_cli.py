"""`quadsitl fuzz --json` as a process: one JSON object on stdout with every key of interfaces.md 8, typed.

Only the shape is asserted here: what the campaign finds is the hostile-input suite's to judge.
"""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def number_or_none(x):
    return x is None or (isinstance(x, (int, float)) and not isinstance(x, bool))


def test_fuzz_json_has_every_key_with_its_type(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "sim.app.cli", "fuzz", "--frames", "60", "--seed", "3", "--json",
                           "--run-dir", str(tmp_path / "run")], cwd=ROOT, capture_output=True, text=True,
                          timeout=240, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    [line] = [ln for ln in proc.stdout.splitlines() if ln.strip()]  # exactly one object
    res = json.loads(line)
    for key in ("crashes", "state_changes", "frames_tried", "bytes_tried", "fc_starts"):
        assert isinstance(res[key], int) and not isinstance(res[key], bool) and res[key] >= 0, key
    assert res["frames_tried"] > 0 and res["bytes_tried"] >= res["frames_tried"]
    assert isinstance(res["drops"], dict)
    assert all(isinstance(k, str) and isinstance(v, int) for k, v in res["drops"].items())
    assert set(res["failsafe_latency_s"]) == {"gcs_heartbeat_loss", "offboard_loss", "state_stale", "imu_failure"}
    assert all(number_or_none(v) for v in res["failsafe_latency_s"].values())
    assert set(res["failsafe_clock"]) == set(res["failsafe_reaction"]) == set(res["failsafe_latency_s"])
    for key in ("control_period_ms_p99", "control_period_ms_p99_calm", "control_period_error_ms_p99"):
        assert number_or_none(res[key]), key
    assert set(res["telemetry_to_attacker_bytes"]) == {"gcs", "api"}
    assert all(isinstance(v, int) for v in res["telemetry_to_attacker_bytes"].values())
    assert all(isinstance(r, str) for r in res["crash_reasons"]) and len(res["crash_reasons"]) == res["crashes"]
    assert res["fc_loop"]["steps"] > 0 and all(isinstance(v, int) for v in res["fc_loop"].values())
    assert res["seed"] == 3 and res["aborted"] is None
    phases = res["phases"]
    assert {(p["phase"], p["link"]) for p in phases} >= {("random_datagrams", "gcs"), ("mutated_frames", "api"),
                                                         ("command_sweep", "gcs"), ("hostile_hil", "sim"),
                                                         ("hostile_world", "world")}
    assert sum(p["frames"] for p in phases) == res["frames_tried"]
    assert sum(len(p["state_changes"]) for p in phases) == res["state_changes"]
    assert (tmp_path / "run" / "fc1.log").exists()  # --run-dir keeps the fc's files


def test_fuzz_bad_frames_is_a_one_line_error():
    proc = subprocess.run([sys.executable, "-m", "sim.app.cli", "fuzz", "--frames", "0"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60, env={"PYTHONPATH": str(ROOT)})
    assert proc.returncode == 2
    assert proc.stdout == "" and len(proc.stderr.strip().splitlines()) == 1 and "--frames" in proc.stderr
