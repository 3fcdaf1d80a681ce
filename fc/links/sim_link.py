"""The fc's end of PX4's simulator API: a TCP client to the sim on 4560+i. I/O shell.

PX4's `simulator_mavlink` connects out to the simulator and retries until it is up; so does this. The
fast HIL codec frames the stream; HIL_STATE_QUATERNION, HIL_SENSOR and HIL_GPS come back decoded, the
rest raw. One HIL_ACTUATOR_CONTROLS answers each HIL_SENSOR (id 0), echoing its time_usec.

The socket stays in blocking mode: a wait is one recv() bounded by SO_RCVTIMEO (no poll() before it, as a
Python socket timeout would do), a poll is recv(MSG_DONTWAIT). In lockstep a `SpinPolicy` may busy-poll
(on poll(0): `spin_recv`) briefly before blocking, which saves the sleep/wake-up when the peer answers
within microseconds on another core, and turns itself off while spinning does not pay (no idle core, or the
peer shares ours).
"""

from __future__ import annotations

import errno
import logging
import os
import select
import socket
import struct
import time
from collections.abc import Callable

from fc.contracts.hil_codec import Frame, HilStreamParser, encode_heartbeat, encode_hil_actuator_controls

log = logging.getLogger(__name__)

MODE_CUSTOM = 1
MODE_ARMED = 128
FLAG_LOCKSTEP = 1
_PAD12 = (0.0,) * 12
RECV_BYTES = 65536
SEND_TIMEOUT_S = 1.0  # a send blocked this long (the sim stopped reading) drops the link
# lockstep: busy-poll at most this long before blocking [s wall]; QUADSITL_SPIN_US=0 turns it off (sim and fc)
SPIN_MAX_S = float(os.environ.get("QUADSITL_SPIN_US", "200")) * 1e-6
SPIN_BACKOFF_MAX = 4096  # after misses, stop spinning for up to this many waits (doubling per miss)
SPIN_CHECK_EVERY = 500  # waits between looks at how many tasks are runnable
_DONTWAIT = socket.MSG_DONTWAIT
_perf = time.perf_counter
_poll = select.poll
_POLLIN = select.POLLIN | select.POLLERR | select.POLLHUP


def _timeval(seconds: float) -> bytes:
    """struct timeval of a timeout > 0 (at least 1 us: an all-zero timeval means no timeout at all)."""
    sec = int(seconds)
    return struct.pack("@ll", sec, max(int((seconds - sec) * 1e6), 0 if sec else 1))


def _runnable_tasks() -> int | None:
    """Tasks runnable on the machine right now (Linux /proc/loadavg, ourselves included); None if unknown."""
    try:
        with open("/proc/loadavg", "rb") as f:
            return int(f.read().split()[3].split(b"/")[0])
    except (OSError, ValueError, IndexError):
        return None


class SpinPolicy:
    """When to busy-poll a lockstep socket before blocking, and for how long: learned from the outcomes.

    Spinning pays only when the peer runs on another core that would otherwise idle: then the answer
    comes without a sleep and a wake-up. So there is no spin while the machine is crowded (more tasks
    runnable than cores, sampled from /proc/loadavg every SPIN_CHECK_EVERY waits: the spin would take a
    core from someone), and after a miss (the spin ran out; e.g. the peer shares our core) none for 1, 2,
    4, ... SPIN_BACKOFF_MAX waits; a hit resets the back-off. A third process (the gcs) keeps its share.
    """

    __slots__ = ("_backoff", "_check_in", "_cores", "_crowded", "_runnable", "_skip", "hits", "max_s", "misses")

    def __init__(self, max_s: float = SPIN_MAX_S, runnable: Callable[[], int | None] = _runnable_tasks) -> None:
        """`runnable`: how many tasks are runnable now (None: unknown), sampled every SPIN_CHECK_EVERY waits."""
        self.max_s = max_s
        self._runnable = runnable
        self._backoff = 0
        self._skip = 0
        self._check_in = 0
        self._cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        self._crowded = True
        self.hits = 0
        self.misses = 0

    def budget_s(self) -> float:
        """How long to spin on this wait (0: block at once)."""
        if self.max_s <= 0.0:
            return 0.0
        self._check_in -= 1
        if self._check_in <= 0:
            self._check_in = SPIN_CHECK_EVERY
            running = self._runnable()
            self._crowded = self._cores < 2 or running is None or running > self._cores
        if self._crowded:
            return 0.0
        if self._skip > 0:
            self._skip -= 1
            return 0.0
        return self.max_s

    def hit(self) -> None:
        self.hits += 1
        self._backoff = 0

    def miss(self) -> None:
        self.misses += 1
        self._backoff = min(2 * self._backoff or 1, SPIN_BACKOFF_MAX)
        self._skip = self._backoff


def spin_recv(sock: socket.socket, nbytes: int, budget_s: float) -> bytes | None:
    """Busy-poll until data (returned, b"" at EOF) or budget_s has passed (None).

    The spin is on poll(0), not on recv(MSG_DONTWAIT): a failed recv costs 2.4 us (Python builds an OSError
    with its localized strerror) against 0.6 us, and takes the socket lock the sender's delivery needs.
    """
    end = _perf() + budget_s
    poller = _poll()
    poller.register(sock, _POLLIN)
    poll = poller.poll
    while not poll(0):
        if _perf() >= end:
            return None
    try:
        return sock.recv(nbytes, _DONTWAIT)
    except (BlockingIOError, InterruptedError):
        return None


class SimClient:
    """One TCP connection to the simulator, reconnected on demand."""

    def __init__(self, host: str, port: int, sysid: int, compid: int = 1):
        self.host = host
        self.port = port
        self.sysid = sysid
        self.compid = compid
        self.sock: socket.socket | None = None
        self.parser = HilStreamParser()
        self._seq = 0
        self._rcvtimeo = -1.0  # the SO_RCVTIMEO set on the socket [s] (-1: none yet)
        self.connects = 0

    @property
    def connected(self) -> bool:
        return self.sock is not None

    def fileno(self) -> int:
        return self.sock.fileno() if self.sock is not None else -1

    def try_connect(self, timeout_s: float = 0.5) -> bool:
        """One connection attempt; False (quietly) if the sim is not up yet."""
        if self.sock is not None:
            return True
        try:
            s = socket.create_connection((self.host, self.port), timeout=timeout_s)
        except OSError:
            return False
        try:
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            # PX4 sends one HEARTBEAT at start: some plants (Gazebo, jMAVSim) wait for it before streaming
            s.sendall(self._heartbeat())
            s.settimeout(None)  # blocking; the kernel timeouts bound every wait
            s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDTIMEO, _timeval(SEND_TIMEOUT_S))
        except OSError:
            s.close()
            return False
        self._rcvtimeo = -1.0
        self.sock = s
        self.parser.reset()
        self.connects += 1
        log.info("connected to the sim at %s:%d", self.host, self.port)
        return True

    def _heartbeat(self) -> bytes:
        """One MAVLink 2 HEARTBEAT as PX4's simulator_mavlink sends it (quadrotor, PX4 autopilot)."""
        return encode_heartbeat(0, self.sysid, self.compid, 2, 12, 0, 0, 0, 3)

    def close(self) -> None:
        if self.sock is not None:
            try:
                self.sock.close()
            finally:
                self.sock = None

    def recv(self, timeout_s: float = 0.0, spin: SpinPolicy | None = None) -> list[Frame] | None:
        """Frames of one read within `timeout_s` (0: those available now; [] if none came); None when the
        sim closed the link. `spin` (lockstep): busy-poll up to its budget before blocking."""
        s = self.sock
        if s is None:
            return None
        try:
            data = self._read(s, timeout_s, spin)
        except OSError as exc:
            if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                return []
            log.warning("sim link error: %s", exc)
            self.close()
            return None
        if data is None:
            return []
        if not data:
            self.close()
            return None
        return self.parser.feed(data)

    def _read(self, s: socket.socket, timeout_s: float, spin: SpinPolicy | None) -> bytes | None:
        """One recv: a poll (timeout_s <= 0), else a spin (from `spin`'s budget, starting with a poll) and
        then a blocking wait bounded by SO_RCVTIMEO; None if nothing came."""
        if timeout_s <= 0.0:
            try:
                return s.recv(RECV_BYTES, _DONTWAIT)
            except (BlockingIOError, InterruptedError):
                return None
        if spin is not None:
            budget = spin.budget_s()
            if budget > 0.0:
                data = spin_recv(s, RECV_BYTES, budget if budget < timeout_s else timeout_s)
                if data is not None:
                    spin.hit()
                    return data
                spin.miss()
        if timeout_s != self._rcvtimeo:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, _timeval(timeout_s))
            self._rcvtimeo = timeout_s
        try:
            return s.recv(RECV_BYTES)
        except (BlockingIOError, InterruptedError, TimeoutError):
            return None

    def send_actuators(self, time_usec: int, motors: tuple[float, float, float, float], armed: bool,
                       lockstep: bool) -> bool:
        """One HIL_ACTUATOR_CONTROLS; False if the link dropped (also when the sim stopped reading)."""
        s = self.sock
        if s is None:
            return False
        frame = encode_hil_actuator_controls(
            self._seq, self.sysid, self.compid, time_usec, motors + _PAD12,
            MODE_CUSTOM | (MODE_ARMED if armed else 0), FLAG_LOCKSTEP if lockstep else 0,
        )
        self._seq = (self._seq + 1) & 0xFF
        try:
            s.sendall(frame)
        except OSError as exc:  # BlockingIOError: SEND_TIMEOUT_S passed with the sim not reading
            log.warning("sim link error: %s", exc)
            self.close()
            return False
        return True
