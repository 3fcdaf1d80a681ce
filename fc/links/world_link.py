"""Zenoh world stream of the fc (interfaces.md 5): RingChannel subscribers drained into the WorldBuffer. I/O shell.

No callbacks: Zenoh's threads only fill the rings; the control loop calls `drain(now_s)` (and `pace()` in
lockstep). A stream's newest sample waits for its decode budget (fc.contracts.world_codec.DecodeBudget), so a
flood costs the loop a bounded share, latest sample wins. The liveliness, pacing and topology rules are in
sim/README.md ("The world stream").
"""

from __future__ import annotations

import argparse
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import zenoh

from fc.contracts.types import WorldSnapshot
from fc.contracts.world_codec import (
    MAX_PAYLOAD_BYTES,
    OBSTACLES_BUDGET_BYTES_PER_S,
    TARGET_BUDGET_BYTES_PER_S,
    DecodeBudget,
    Drop,
    WorldBuffer,
    alive_key,
    decode_obstacles,
    decode_target,
    obstacles_key,
    target_key,
    undeclare_all,
)
from fc.contracts.zenoh_config import session_config, session_settings, settings_from_args

log = logging.getLogger(__name__)

PACE_TIMEOUT_WALL_S = 0.5  # lockstep pacing: longest wait for a late world stream [wall s]
PACE_POLL_WALL_S = 0.0002
PACE_INTERVALS = 3.0  # a slow publisher is waited for only when this many of its intervals late
DEFAULT_PACE_LAG_S = 0.06  # lockstep pacing: wait when the target stream is this far behind [fc s]


def zenoh_config(mode: str | None = "peer", connect: Sequence[str] = (), listen: Sequence[str] = (),
                 config_file: str | Path | None = None) -> zenoh.Config:
    """The hardened session config (fc.contracts.zenoh_config.session_settings) as a zenoh.Config."""
    return session_config(zenoh, session_settings(mode, connect, listen, config_file))


def config_from_args(args: argparse.Namespace, default_connect: Sequence[str] = (),
                     default_listen: Sequence[str] = ()) -> zenoh.Config:
    """The session config from add_zenoh_arguments' flags (fc.contracts.zenoh_config.settings_from_args)."""
    return session_config(zenoh, settings_from_args(args, default_connect, default_listen))


class _Inbox:
    """One data stream's subscriber, decoder, buffer entry and decode budget, and its sample waiting for the budget."""

    __slots__ = ("budget", "decoder", "key", "offer", "pending", "pending_rx_s", "sub", "waits")

    def __init__(self, key: str, sub: Any, decoder: Any, offer: Any, budget: DecodeBudget) -> None:
        self.key, self.sub, self.decoder, self.offer, self.budget = key, sub, decoder, offer, budget
        self.pending: Any = None  # the newest sample not yet decoded
        self.pending_rx_s = 0.0  # the fc time it came
        self.waits = 0  # drains that left the pending sample waiting for the budget


class WorldLink:
    """The fc's subscriptions to one vehicle's world stream; `drain()` each tick, then `snapshot()`."""

    def __init__(self, session: zenoh.Session, vehicle: int = 1, buffer: WorldBuffer | None = None,
                 capacity: int = 1, max_bytes: int = MAX_PAYLOAD_BYTES,
                 obstacles_budget_bytes_per_s: float = OBSTACLES_BUDGET_BYTES_PER_S,
                 target_budget_bytes_per_s: float = TARGET_BUDGET_BYTES_PER_S) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, not {capacity}")
        self.vehicle = vehicle
        self.buffer = buffer if buffer is not None else WorldBuffer()
        self.gcs_alive = False
        self.received = {"target": 0, "obstacles": 0, "alive_put": 0, "alive_delete": 0, "target_discarded": 0}
        self.pacing = {"waits": 0, "wait_us": 0, "gave_up": 0}
        self._last_target_rx_s: float | None = None  # fc time of the last accepted target sample
        self._target_interval_s = 0.0  # fc time between the last two accepted target samples
        self._pace_armed = True
        self._capacity = capacity
        self._max_bytes = max_bytes  # the contract's 64 KiB; raised only by benchmarks
        self._target_sub: Any = None
        self._obstacles_sub: Any = None
        self._alive_sub: Any = None
        try:
            self._alive_sub = session.liveliness().declare_subscriber(
                alive_key(vehicle), zenoh.handlers.RingChannel(16), history=True)
            self._target_sub = session.declare_subscriber(target_key(vehicle), zenoh.handlers.RingChannel(capacity))
            self._obstacles_sub = session.declare_subscriber(
                obstacles_key(vehicle), zenoh.handlers.RingChannel(capacity))
        except BaseException:
            self.close()
            raise
        cap_bytes = max(max_bytes, 1)
        self._target = _Inbox("target", self._target_sub, decode_target, self.buffer.offer_target,
                              DecodeBudget(target_budget_bytes_per_s, cap_bytes))
        self._obstacles = _Inbox("obstacles", self._obstacles_sub, decode_obstacles, self.buffer.offer_obstacles,
                                 DecodeBudget(obstacles_budget_bytes_per_s, cap_bytes))
        self._streams = (self._target, self._obstacles)
        log.info("world link: vehicle %d on %s, %s, %s", vehicle, target_key(vehicle), obstacles_key(vehicle),
                 alive_key(vehicle))

    def drain(self, now_s: float) -> None:
        """Empty the rings (at most `capacity` samples per key) at fc time `now_s`; per key the newest sample is
        decoded and offered to the buffer when its budget allows (else it waits; one it replaces is SUPERSEDED)."""
        if self._alive_sub is None:
            return
        buf, cap, max_bytes, rx = self.buffer, self._capacity, self._max_bytes, self.received
        for _ in range(16):
            s = self._alive_sub.try_recv()
            if s is None:
                break
            if s.kind == zenoh.SampleKind.PUT:
                rx["alive_put"] += 1
                if not self.gcs_alive:
                    log.info("world link: gcs alive (%s)", s.key_expr)
                self.gcs_alive = True
                buf.reset_sequence()
            else:
                rx["alive_delete"] += 1
                if self.gcs_alive:
                    log.warning("world link: gcs gone (%s): target dropped", s.key_expr)
                self.gcs_alive = False
                buf.clear_target()
                if self._target.pending is not None:  # sent before the DELETE: not used
                    self._target.pending = None
                    rx["target_discarded"] += 1
                for _ in range(cap):
                    if self._target_sub.try_recv() is None:
                        break
                    rx["target_discarded"] += 1
        for box in self._streams:
            key = box.key
            sub = box.sub
            for _ in range(cap):
                s = sub.try_recv()
                if s is None:
                    break
                rx[key] += 1
                if len(s.payload) > max_bytes:  # the length is checked before the payload is copied out of Zenoh
                    buf.record_drop(Drop.OVERSIZE)
                    continue
                if box.pending is not None:
                    buf.record_drop(Drop.SUPERSEDED)
                box.pending, box.pending_rx_s = s, now_s
            pending = box.pending
            if pending is None:
                continue
            budget = box.budget
            budget.refill(now_s)
            if not budget.take(len(pending.payload)):
                box.waits += 1
                continue
            box.pending = None
            rx_s = box.pending_rx_s
            m = box.decoder(pending.payload.to_bytes(), max_bytes=max_bytes)
            if isinstance(m, Drop):
                buf.record_drop(m)
            elif box.offer(m, rx_s) is None and box is self._target:
                last = self._last_target_rx_s
                if last is not None and rx_s > last:
                    self._target_interval_s = rx_s - last
                self._last_target_rx_s = rx_s
                self._pace_armed = True

    def pace(self, now_s: float, lag_s: float, timeout_wall_s: float = PACE_TIMEOUT_WALL_S) -> None:
        """Lockstep only: hold fc time `now_s` until the target stream is at most `lag_s` behind, then drain.

        In lockstep the sim runs as fast as the fc answers, and the gcs that streams the world on the fc's
        clock is a third process the lockstep does not wait for: starved of CPU for 0.1 s of wall time it
        falls a whole second of sim time behind and the world goes stale. So while the gcs is alive and its
        last target sample is more than `lag_s` of fc time old (or, for a publisher slower than the gcs's
        50 Hz, more than PACE_INTERVALS of its own sample intervals), this polls the stream (every 0.2 ms of wall
        time, up to `timeout_wall_s`) before the control step, and the sim waits with us. After a timeout it
        stops waiting until the next sample (a gcs that stopped streaming gets the normal stale -> Hold).
        """
        last = self._last_target_rx_s
        if (lag_s <= 0.0 or not self._pace_armed or not self.gcs_alive or last is None
                or now_s - last <= max(lag_s, PACE_INTERVALS * self._target_interval_s)):
            self.drain(now_s)
            return
        t0 = time.monotonic()
        self.pacing["waits"] += 1
        while True:
            self.drain(now_s)
            if self._last_target_rx_s != last or not self.gcs_alive:
                break
            if time.monotonic() - t0 > timeout_wall_s:
                self._pace_armed = False
                self.pacing["gave_up"] += 1
                log.warning("world link: the target stream is %.2f s of fc time behind; not waiting for it "
                            "until it catches up", now_s - last)
                break
            time.sleep(PACE_POLL_WALL_S)
        self.pacing["wait_us"] += int((time.monotonic() - t0) * 1e6)

    def snapshot(self, now_s: float) -> WorldSnapshot | None:
        """The buffer's fresh world at fc time `now_s` (None when nothing is fresh)."""
        return self.buffer.snapshot(now_s)

    def counters(self) -> dict[str, int]:
        """The buffer's counters, the received sample counts, and gcs_alive (0/1)."""
        return {**self.buffer.counters(), **{f"rx_{k}": v for k, v in self.received.items()},
                **{f"pace_{k}": v for k, v in self.pacing.items()}, "gcs_alive": int(self.gcs_alive),
                **{f"budget_waits_{b.key}": b.waits for b in self._streams}}

    def close(self) -> None:
        """Undeclare the subscribers (idempotent; the session stays open, it is the caller's)."""
        undeclare_all(self, ("_target_sub", "_obstacles_sub", "_alive_sub"), "world link")

    def __enter__(self) -> WorldLink:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

