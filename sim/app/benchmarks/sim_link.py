"""Lockstep throughput of the simulator process against a minimal fake fc (fast codec): steps per second.

Run as `python -m sim.app.benchmarks.sim_link [--steps N] [--noise]`.
Starts `python -m sim --lockstep --port 0 ...` as a child process, connects a fake fc that answers every
HIL_SENSOR at once with hover commands, and prints the steps/s over the run, the sim's CPU time per
period (getrusage of the child) and the fake fc's. `--inproc` also times the sim's per-period work
without sockets (2 plant steps + sensors + encoding + parsing one answer).
"""

from __future__ import annotations

import argparse
import math
import os
import queue
import resource
import socket
import subprocess
import sys
import threading
import time

from fc.contracts.hil_codec import MSG_ID_HIL_SENSOR, HilStreamParser, encode_hil_actuator_controls
from fc.contracts.mav import mav

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

HOVER = [1.0 / math.sqrt(2.0)] * 4 + [0.0] * 12
ARMED_MODE = mav.MAV_MODE_FLAG_SAFETY_ARMED | mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


def _start_sim(steps: int, noise: bool) -> tuple[subprocess.Popen[str], int, list[str], threading.Thread]:
    period_s = 0.002
    cmd = [sys.executable, "-m", "sim", "--lockstep", "--port", "0", "--spawn", "0", "0", "-10",
           "--duration-s", f"{steps * period_s:.6f}", "--log-level", "info"]
    if not noise:
        cmd.append("--no-noise")
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True)
    lines: queue.Queue[str] = queue.Queue()
    log: list[str] = []

    def pump() -> None:
        assert proc.stderr is not None
        for line in proc.stderr:
            log.append(line)
            lines.put(line)

    pump_thread = threading.Thread(target=pump, daemon=True)
    pump_thread.start()
    deadline = time.monotonic() + 30.0
    while True:
        line = lines.get(timeout=max(0.1, deadline - time.monotonic()))
        if "listening on" in line:
            port = int(line.split("listening on ", 1)[1].split(" ", 1)[0].rsplit(":", 1)[1])
            return proc, port, log, pump_thread


def run_fc(port: int, steps: int) -> tuple[int, float, float]:
    """Answer every HIL_SENSOR; returns (steps answered, wall s, own CPU s) after a 500-step warm-up."""
    s = socket.create_connection(("127.0.0.1", port), timeout=10.0)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    parser = HilStreamParser()
    seq = 0
    n = 0
    warm = 500
    t0 = c0 = 0.0
    recv, send, feed, enc = s.recv, s.sendall, parser.feed, encode_hil_actuator_controls
    while n < steps:
        data = recv(65536)
        if not data:
            break
        for fr in feed(data):
            if fr.msgid == MSG_ID_HIL_SENSOR:
                send(enc(seq, 1, 1, fr.fields[0], HOVER, ARMED_MODE, 1))
                seq = (seq + 1) & 0xFF
                n += 1
                if n == warm:
                    t0, c0 = time.perf_counter(), time.process_time()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    s.close()
    return n - warm, wall, cpu


def inproc(number: int) -> float:
    """Microseconds of sim work per period without sockets."""
    from sim.__main__ import SimSetup, build_parser, build_world
    from sim.links.sim_link import SimServer, motors_from_controls

    setup = SimSetup(build_parser().parse_args(["--spawn", "0", "0", "-10", "--no-noise"]))
    world = build_world(setup)
    link = SimServer("127.0.0.1", 0, 1)
    parser = HilStreamParser()
    answer = encode_hil_actuator_controls(0, 1, 1, 0, HOVER, ARMED_MODE, 1)
    t0 = time.perf_counter()
    for _ in range(number):
        world.frames(link)
        f = parser.feed(answer)[0].fields
        world.advance(motors_from_controls(f[1], f[2]))
    link.close()
    return (time.perf_counter() - t0) / number * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="lockstep periods to run (default 20000)")
    ap.add_argument("--noise", action="store_true", help="sensor noise on (default off)")
    ap.add_argument("--inproc", action="store_true", help="also time the per-period work without sockets")
    args = ap.parse_args()
    if args.inproc:
        print(f"in-process sim work: {inproc(20000):.1f} us per period")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc, port, log, pump_thread = _start_sim(args.steps, args.noise)
    try:
        n, wall, cpu = run_fc(port, args.steps)
        proc.wait(timeout=30)
        pump_thread.join(timeout=10)  # stderr closed: the last lines (the sim's stats) are in
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    sim_cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    print(f"lockstep sim <-> fake fc over TCP loopback: {n / wall:,.0f} steps/s ({n} steps in {wall:.2f} s)")
    stats = [line for line in log if "us CPU per period" in line]
    own = stats[-1].split(" wall (", 1)[1].split("), ", 1)[1].split(" us CPU", 1)[0] if stats else "?"
    print(f"sim CPU: {own} us per period (its own stats, after start-up); whole process incl. start-up "
          f"{sim_cpu / args.steps * 1e6:.1f} us per period; fake fc CPU: {cpu / max(n, 1) * 1e6:.1f} us per period")
    return 0


if __name__ == "__main__":
    sys.exit(main())
