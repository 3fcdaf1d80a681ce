"""The real gcs against a real sim + fc: a killed gcs gives Hold within 1 s of fc time; a collision is a crash.

Lockstep on loopback with fresh ports (sim.app.harness). The gcs is `python -m gcs` on the fc's API link; the
test watches the fc's GCS link like QGroundControl would. Every wait is a read bounded by wall time.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

from sim.app.harness import Gcs, LineReader, Stack, free_port

ROOT = Path(__file__).resolve().parents[2]
M1 = ROOT / "missions" / "paper-m1.yaml"
FOLLOW, HOLD = (4 << 16) | (8 << 24), (4 << 16) | (3 << 24)
WALL_S = 240.0


def start_gcs(mission: Path, stack: Stack, zport: int, run_dir: Path) -> tuple[subprocess.Popen[str], LineReader]:
    proc = subprocess.Popen([sys.executable, "-m", "gcs", str(mission), "--mavlink",
                             f"udpin:127.0.0.1:{stack.ports.api_remote}", "--zenoh-listen",
                             f"tcp/127.0.0.1:{zport}", "--run-dir", str(run_dir), "--referee", "required", "--json"],
                            cwd=stack.tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"})
    return proc, LineReader(proc.stderr)


def stack_for(tmp_path: Path, mission: Path, zport: int) -> Stack:
    z = ("--world", "--zenoh-connect", f"tcp/127.0.0.1:{zport}")
    return Stack(tmp_path, sim_args=("--mission", str(mission), *z), fc_args=z)


def test_killing_the_gcs_gives_hold_within_1_s_of_fc_time(tmp_path):
    zport = free_port()
    stack = stack_for(tmp_path, M1, zport)
    watcher = Gcs(stack.ports.gcs_remote)
    gcs, lines = None, None
    try:
        stack.start_sim()
        stack.start_fc()
        gcs, lines = start_gcs(M1, stack, zport, tmp_path / "run")
        lines.wait_line("mission clock started", WALL_S)
        watcher.wait("HEARTBEAT", lambda m: m.get_srcComponent() == 1 and m.custom_mode == FOLLOW, 60.0)
        watcher.drain()
        t_kill = watcher.wait("LOCAL_POSITION_NED", timeout_s=10.0).time_boot_ms * 1e-3
        gcs.send_signal(signal.SIGKILL)
        gcs.wait(timeout=10)
        watcher.wait("STATUSTEXT", lambda m: "Target lost" in m.text, 30.0)
        t_hold = watcher.wait("LOCAL_POSITION_NED", timeout_s=10.0).time_boot_ms * 1e-3
        assert t_hold - t_kill <= 1.0, (t_kill, t_hold)
        watcher.wait("HEARTBEAT", lambda m: m.get_srcComponent() == 1 and m.custom_mode == HOLD, 30.0)
    except BaseException:
        sys.stderr.write((lines.tail() if lines is not None else "") + stack.logs())
        raise
    finally:
        if gcs is not None and gcs.poll() is None:
            gcs.kill()
            gcs.wait()
        watcher.close()
        stack.stop()


def test_a_collision_is_a_crash_said_by_the_sim_and_collided_in_the_result(tmp_path):
    mission = tmp_path / "m1-khatib.yaml"  # the paper's own field hits an obstacle in M1 (README)
    mission.write_text(M1.read_text().replace("name: paper-m1", "name: m1-khatib")
                       .replace("apf: {}", "apf: {variant: khatib}"))
    zport = free_port()
    stack = stack_for(tmp_path, mission, zport)
    gcs = None
    try:
        stack.start_sim()
        stack.start_fc()
        gcs, _lines = start_gcs(mission, stack, zport, tmp_path / "run")
        gcs.wait(timeout=WALL_S)  # stdout holds one JSON line: the pipe cannot fill
        assert gcs.stdout is not None
        out = gcs.stdout.read()
    except BaseException:
        sys.stderr.write(stack.logs())
        raise
    finally:
        if gcs is not None and gcs.poll() is None:
            gcs.kill()
            gcs.wait()
        stack.stop()
    res = json.loads(out)
    assert gcs.returncode == 1, res
    assert res["collided"] is True and res["success"] is False
    assert res["min_clearance_m"] < 0.0
    assert "CRASH: contact with obstacle" in (tmp_path / "sim.log").read_text()
