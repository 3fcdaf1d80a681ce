"""SITL harness: sim and fc as real processes on loopback, and a pymavlink ground station. I/O shell.

Used by the tests and by `quadsitl bench`.

Ports are taken free from the kernel for every stack, so tests can run side by side. Waiting is always
on a socket read with a wall-clock bound, never a sleep.
"""

from __future__ import annotations

import contextlib
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

os.environ["MAVLINK20"] = "1"
from fc.contracts.mav import mav
from gcs.links.mav_link import MavClient

ROOT = Path(__file__).resolve().parents[2]


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Ports:
    sim: int = field(default_factory=free_port)
    gcs_bind: int = field(default_factory=lambda: free_port(socket.SOCK_DGRAM))
    gcs_remote: int = field(default_factory=lambda: free_port(socket.SOCK_DGRAM))
    api_bind: int = field(default_factory=lambda: free_port(socket.SOCK_DGRAM))
    api_remote: int = field(default_factory=lambda: free_port(socket.SOCK_DGRAM))


class Stack:
    """`python -m sim` and `python -m fc` wired to each other on fresh ports."""

    def __init__(self, tmp: Path, *, sim_args: tuple[str, ...] = (), fc_args: tuple[str, ...] = (),
                 lockstep: bool = True, speed: float = 1.0, signing_key: Path | None = None, noise: bool = False,
                 max_speed: float | None = None):
        """`signing_key`: the fc's --signing-key file (its GCS link is then signed-only); `noise`: the sim's sensor
        noise on (its default seed; off by default: ideal sensors); `max_speed`: lockstep's limit (times wall
        clock; None: none)."""
        self.tmp = tmp
        self.signing_key = signing_key
        self.ports = Ports()
        self.lockstep = lockstep
        self.speed = speed
        self.max_speed = max_speed
        self.sim_args = sim_args
        self.fc_args = fc_args
        self.noise = noise
        self.sim: subprocess.Popen[bytes] | None = None
        self.fc: subprocess.Popen[bytes] | None = None
        self.fc_starts = 0

    def _spawn(self, argv: list[str], log: Path) -> subprocess.Popen[bytes]:
        f = open(log, "ab")
        return subprocess.Popen(argv, cwd=self.tmp, stdout=f, stderr=subprocess.STDOUT, env={**os.environ,
                                "PYTHONPATH": str(ROOT)})

    def start_sim(self) -> None:
        limit = ["--speed", str(self.max_speed)] if self.max_speed is not None else []
        clock = ["--lockstep", *limit] if self.lockstep else ["--speed", str(self.speed)]
        quiet = [] if self.noise else ["--no-noise"]
        self.sim = self._spawn([sys.executable, "-m", "sim", "--port", str(self.ports.sim), *quiet, *clock,
                                *self.sim_args], self.tmp / "sim.log")

    def start_fc(self) -> None:
        p = self.ports
        self.fc_starts += 1
        clock = ["--lockstep"] if self.lockstep else ["--realtime"]
        self.fc = self._spawn([sys.executable, "-m", "fc", "--sim", f"127.0.0.1:{p.sim}",
                               "--gcs-bind", str(p.gcs_bind), "--gcs-remote", f"127.0.0.1:{p.gcs_remote}",
                               "--api-bind", str(p.api_bind), "--api-remote", f"127.0.0.1:{p.api_remote}",
                               "--tlog", str(self.tmp / f"fc{self.fc_starts}.tlog"), *clock,
                               *(["--signing-key", str(self.signing_key)] if self.signing_key else []),
                               *self.fc_args],
                              self.tmp / f"fc{self.fc_starts}.log")

    def kill(self, which: str, sig: int = signal.SIGKILL) -> None:
        proc = getattr(self, which)
        if proc is not None and proc.poll() is None:
            proc.send_signal(sig)
            proc.wait(timeout=10)

    def stop(self) -> None:
        for name in ("fc", "sim"):
            proc = getattr(self, name)
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text(errors='replace')[-3000:]}" for p in self.tmp.glob("*.log"))


class LineReader:
    """A child's text stream (stderr) pumped line by line by a daemon thread; waits are bounded by wall time."""

    def __init__(self, stream: Any) -> None:
        self.seen: list[str] = []
        self._q: queue.Queue[str | None] = queue.Queue()

        def pump() -> None:
            for line in stream:
                self._q.put(line)
            self._q.put(None)

        threading.Thread(target=pump, daemon=True).start()

    def wait_line(self, needle: str, timeout_s: float) -> str:
        """The next line containing `needle`; AssertionError (with the last lines) on timeout or end of stream."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            try:
                line = self._q.get(timeout=remaining)
            except queue.Empty:
                break
            if line is None:
                raise AssertionError(f"the stream ended before {needle!r}; got:\n{self.tail()}")
            self.seen.append(line)
            if needle in line:
                return line
        raise AssertionError(f"no {needle!r} within {timeout_s:g} s; got:\n{self.tail()}")

    def rest(self, timeout_s: float) -> list[str]:
        """Every further line until the stream ends."""
        out = []
        while (line := self._q.get(timeout=timeout_s)) is not None:
            out.append(line)
        self.seen.extend(out)
        return out

    def tail(self, n: int = 40) -> str:
        return "".join(self.seen[-n:])


class Gcs(MavClient):
    """A pymavlink ground station listening where the fc sends (udpin), as QGroundControl does; sees every system.

    Like QGroundControl it sends its GCS HEARTBEAT at 1 Hz of wall time while it reads (the vehicle's GCS-loss
    failsafe watches it from arming); `heartbeats = False` silences it, the way ArduPilot's autotest tests
    the failsafe.
    """

    def __init__(self, port: int, sysid: int = 255, signing_key: bytes | None = None):
        super().__init__(f"udpin:127.0.0.1:{port}", sysid=sysid, target_system=None, signing_key=signing_key)
        self.heartbeats = True
        self._heartbeat_due = 0.0

    def recv(self, timeout_s: float = 1.0) -> Any | None:
        now = time.monotonic()
        if self.heartbeats and now >= self._heartbeat_due:
            self._heartbeat_due = now + 1.0
            self.send_heartbeat()
        return super().recv(timeout_s)


@contextlib.contextmanager
def running_stack(tmp: Path, **kw: Any) -> Iterator[tuple[Stack, Gcs]]:
    """A started stack and a ground station on its GCS link (signing with the key of `signing_key=FILE`, a key
    file that must exist)."""
    stack = Stack(tmp, **kw)
    key = None
    if stack.signing_key is not None:
        from fc.contracts.signing import decode_key_file

        key = decode_key_file(stack.signing_key.read_bytes())[0]
    gcs = Gcs(stack.ports.gcs_remote, signing_key=key)
    try:
        stack.start_sim()
        stack.start_fc()
        gcs.wait("HEARTBEAT", lambda m: m.get_srcComponent() == mav.MAV_COMP_ID_AUTOPILOT1, 20.0)
        yield stack, gcs
    except BaseException:
        sys.stderr.write(stack.logs() + "\n")
        raise
    finally:
        gcs.close()
        stack.stop()
