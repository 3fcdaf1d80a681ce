"""`quadsitl up`: children start, a ground station sees the fc, SIGTERM stops all, a dead child stops the rest."""

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sim.app.harness import Gcs

ROOT = Path(__file__).resolve().parents[3]
INSTANCE = 7  # ports 4567, 18577 -> 14550, 14587 -> 14547


def children_of(pid):
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


def wait_gone(pids, timeout_s=15.0):
    """True when every process has exited (pidfd becomes readable on exit), within the timeout."""
    deadline = time.monotonic() + timeout_s
    for pid in pids:
        try:
            fd = os.pidfd_open(pid)
        except ProcessLookupError:
            continue
        try:
            ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                return False
        finally:
            os.close(fd)
    return True


@pytest.fixture
def up(tmp_path):
    gcs = Gcs(14550)
    proc = subprocess.Popen([sys.executable, "-m", "sim.app.cli", "up", "-i", str(INSTANCE)], stderr=subprocess.PIPE,
                            cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})  # runs/ goes to tmp
    try:
        hb = gcs.wait("HEARTBEAT", lambda m: m.get_srcSystem() == INSTANCE + 1, 30.0)
        assert hb.autopilot == 12
        kids = children_of(proc.pid)
        assert len(kids) == 2
        yield proc, kids
    finally:
        gcs.close()
        if proc.poll() is None:
            proc.kill()
        proc.wait()


def test_sigterm_stops_every_child_and_exits_zero(up):
    proc, kids = up
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=20) == 0
    assert wait_gone(kids)
    err = proc.stderr.read().decode()
    assert "14550" in err and f"{14540 + INSTANCE}" in err  # it said where to connect


def test_a_dead_child_is_reported_and_the_rest_stopped(up):
    proc, kids = up
    names = {}
    for k in kids:
        with open(f"/proc/{k}/cmdline") as f:
            names[k] = f.read().split("\0")[2]
    sim_pid = next(k for k, n in names.items() if n == "sim")
    os.kill(sim_pid, signal.SIGKILL)
    assert proc.wait(timeout=20) == 1
    assert wait_gone(kids)
    assert "sim killed by signal SIGKILL" in proc.stderr.read().decode()


def test_a_killed_launcher_leaves_no_orphans(up):
    proc, kids = up
    proc.kill()
    proc.wait()
    assert wait_gone(kids)
