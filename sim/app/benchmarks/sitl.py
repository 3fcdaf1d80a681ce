"""SITL lockstep throughput and real-time jitter with the CPU time per step of the sim and the fc processes.

Run as `python -m sim.app.benchmarks.sitl [--wall-s S] [--realtime]`.
Flies the stack of `quadsitl bench` (sim + fc as two processes, a pymavlink ground station in this
process), hovering after a takeoff; unlike `quadsitl bench` its ground station reads the telemetry
throughout (its CPU is shown), so steps/s comes out lower. Prints for the window: steps/s (sim time from
LOCAL_POSITION_NED x 500), user+sys CPU [us] per step of the sim and of the fc (from /proc/<pid>/stat),
the load average, and with `--realtime` the fc's control-period error p50/p99 (its --stats-out).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from sim.app.bench import _airborne
from sim.app.harness import running_stack

_TICK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    """utime + stime of a process [s]."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _TICK


def lockstep(wall_s: float) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp, running_stack(Path(tmp)) as (stack, gcs):
        _airborne(gcs)
        assert stack.sim is not None and stack.fc is not None
        m0 = gcs.wait("LOCAL_POSITION_NED")
        w0 = time.monotonic()
        s0, f0, b0 = cpu_s(stack.sim.pid), cpu_s(stack.fc.pid), time.process_time()
        m1 = m0
        while time.monotonic() - w0 < wall_s:
            m1 = gcs.wait("LOCAL_POSITION_NED")
        w1 = time.monotonic()
        s1, f1, b1 = cpu_s(stack.sim.pid), cpu_s(stack.fc.pid), time.process_time()
    steps = (m1.time_boot_ms - m0.time_boot_ms) * 1e-3 * 500.0
    return {"steps_per_s": steps / (w1 - w0), "sim_cpu_us_per_step": (s1 - s0) / steps * 1e6,
            "fc_cpu_us_per_step": (f1 - f0) / steps * 1e6, "gcs_cpu_us_per_step": (b1 - b0) / steps * 1e6,
            "steps": steps, "load1": os.getloadavg()[0]}


def realtime(wall_s: float) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        stats = Path(tmp) / "fc-stats.json"
        with running_stack(Path(tmp), lockstep=False, speed=1.0,
                           fc_args=("--stats-out", str(stats))) as (st, gcs):
            _airborne(gcs)
            assert st.sim is not None and st.fc is not None
            w0 = time.monotonic()
            s0, f0 = cpu_s(st.sim.pid), cpu_s(st.fc.pid)
            while time.monotonic() - w0 < wall_s:
                gcs.wait("HEARTBEAT")
            w1 = time.monotonic()
            s1, f1 = cpu_s(st.sim.pid), cpu_s(st.fc.pid)
            st.stop()
        d = json.loads(stats.read_text())
    steps = (w1 - w0) * 500.0
    return {"period_error_ms_p50": d["period_error_ms_p50"], "period_error_ms_p99": d["period_error_ms_p99"],
            "late": d["late"], "sim_cpu_us_per_step": (s1 - s0) / steps * 1e6,
            "fc_cpu_us_per_step": (f1 - f0) / steps * 1e6, "load1": os.getloadavg()[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wall-s", type=float, default=5.0)
    ap.add_argument("--realtime", action="store_true", help="measure the real-time jitter instead")
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args()
    for _ in range(a.repeat):
        r = realtime(a.wall_s) if a.realtime else lockstep(a.wall_s)
        sys.stdout.write(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in r.items()}) + "\n")


if __name__ == "__main__":
    main()
