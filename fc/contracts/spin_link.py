"""Lockstep socket waits shared by the fc's and the sim's simulator links: busy-poll briefly, then block. I/O shell.

Spinning pays only when the peer answers within microseconds on another core that would otherwise idle;
`SpinPolicy` learns when that is so and turns the spin off otherwise (QUADSITL_SPIN_US=0: always off).
"""

from __future__ import annotations

import os
import select
import socket
import time
from collections.abc import Callable

# lockstep: busy-poll at most this long before blocking [s wall]; QUADSITL_SPIN_US=0 turns it off (sim and fc)
SPIN_MAX_S = float(os.environ.get("QUADSITL_SPIN_US", "200")) * 1e-6
SPIN_BACKOFF_MAX = 4096  # after misses, stop spinning for up to this many waits (doubling per miss)
SPIN_CHECK_EVERY = 500  # waits between looks at how many tasks are runnable
_DONTWAIT = socket.MSG_DONTWAIT
_perf = time.perf_counter
_poll = select.poll
_POLLIN = select.POLLIN | select.POLLERR | select.POLLHUP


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
