"""SITL harness: sim and fc as real processes on loopback, and a pymavlink ground station. I/O shell.

Used by the tests and by `quadsitl bench`.

Ports are taken free from the kernel for every stack, so tests can run side by side. Waiting is always
on a socket read with a wall-clock bound, never a sleep.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

ROOT = Path(__file__).resolve().parents[1]
PREARM_CHECK = 0x10000000  # MAV_SYS_STATUS_PREARM_CHECK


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
                 lockstep: bool = True, speed: float = 1.0):
        self.tmp = tmp
        self.ports = Ports()
        self.lockstep = lockstep
        self.speed = speed
        self.sim_args = sim_args
        self.fc_args = fc_args
        self.sim: subprocess.Popen[bytes] | None = None
        self.fc: subprocess.Popen[bytes] | None = None
        self.fc_starts = 0

    def _spawn(self, argv: list[str], log: Path) -> subprocess.Popen[bytes]:
        f = open(log, "ab")
        return subprocess.Popen(argv, cwd=self.tmp, stdout=f, stderr=subprocess.STDOUT, env={**os.environ,
                                "PYTHONPATH": str(ROOT)})

    def start_sim(self) -> None:
        clock = ["--lockstep"] if self.lockstep else ["--speed", str(self.speed)]
        self.sim = self._spawn([sys.executable, "-m", "sim", "--port", str(self.ports.sim), "--no-noise", *clock,
                                *self.sim_args], self.tmp / "sim.log")

    def start_fc(self) -> None:
        p = self.ports
        self.fc_starts += 1
        clock = ["--lockstep"] if self.lockstep else ["--realtime"]
        self.fc = self._spawn([sys.executable, "-m", "fc", "--sim", f"127.0.0.1:{p.sim}",
                               "--gcs-bind", str(p.gcs_bind), "--gcs-remote", f"127.0.0.1:{p.gcs_remote}",
                               "--api-bind", str(p.api_bind), "--api-remote", f"127.0.0.1:{p.api_remote}",
                               "--tlog", str(self.tmp / f"fc{self.fc_starts}.tlog"), *clock, *self.fc_args],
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


class Gcs:
    """A pymavlink ground station listening where the fc sends (udpin), as QGroundControl does."""

    def __init__(self, port: int, sysid: int = 255):
        self.m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=sysid, source_component=190)
        self.mav = self.m.mav
        self.seen: list[Any] = []

    def recv(self, timeout_s: float = 1.0) -> Any | None:
        """The next message, waiting up to `timeout_s` (0: only what is already there)."""
        if timeout_s <= 0.0:
            msg = self.m.recv_match(blocking=False)
        else:
            msg = self.m.recv_match(blocking=True, timeout=timeout_s)
        if msg is not None and msg.get_type() != "BAD_DATA":
            self.seen.append(msg)
        return msg

    def wait(self, mtype: str | tuple[str, ...], cond: Callable[[Any], bool] = lambda _m: True,
             timeout_s: float = 30.0) -> Any:
        """The first message of that type satisfying `cond` within `timeout_s` of wall time."""
        types = (mtype,) if isinstance(mtype, str) else mtype
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(min(1.0, max(0.01, deadline - time.monotonic())))
            if msg is not None and msg.get_type() in types and cond(msg):
                return msg
        raise TimeoutError(f"no {mtype} within {timeout_s} s")

    def command(self, cmd: int, *params: float, timeout_s: float = 5.0, target: tuple[int, int] = (1, 1)) -> Any:
        """COMMAND_LONG and its COMMAND_ACK."""
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(target[0], target[1], cmd, 0, *p)
        return self.wait("COMMAND_ACK", lambda m: m.command == cmd, timeout_s)

    def drain(self) -> int:
        """Discard every datagram already waiting (the telemetry backlog); returns how many."""
        sock = self.m.port
        sock.setblocking(False)
        n = 0
        while True:
            try:
                sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return n
            n += 1

    def wait_armable(self, timeout_s: float = 30.0) -> Any:
        """SYS_STATUS with the pre-arm check healthy (MAVSDK's `health.is_armable`)."""
        return self.wait("SYS_STATUS", lambda m: bool(m.onboard_control_sensors_health & PREARM_CHECK), timeout_s)

    def close(self) -> None:
        self.m.close()


@contextlib.contextmanager
def running_stack(tmp: Path, **kw: Any) -> Iterator[tuple[Stack, Gcs]]:
    stack = Stack(tmp, **kw)
    gcs = Gcs(stack.ports.gcs_remote)
    try:
        stack.start_sim()
        stack.start_fc()
        gcs.wait("HEARTBEAT", lambda m: m.get_srcComponent() == 1, 20.0)
        yield stack, gcs
    except BaseException:
        sys.stderr.write(stack.logs() + "\n")
        raise
    finally:
        gcs.close()
        stack.stop()
