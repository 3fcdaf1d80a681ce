"""Zenoh world stream of the fc (interfaces.md 5): hardened config, RingChannel subscribers, WorldBuffer. I/O shell.

`zenoh_config()` builds the hardened session config (multicast and gossip scouting off, only the
endpoints given, 128 KiB rx message cap, 2 s lease so a frozen gcs loses its liveliness token within
about 2 s); `add_zenoh_arguments()` / `config_from_args()` are the command-line side of it.
Topologies (measured with eclipse-zenoh 1.10.2 on loopback): peer to peer (one side listens, the other
connects) works; through a router both fc and gcs must be `client`s, because peers behind a router do not
hear each other with gossip off (zenoh's failover brokering needs gossip, and even with gossip on it did
not broker between loopback peers). The rx message cap is not a dependable size guard either (a 140 kB
message over a 128 KiB cap got through in two sends of three); the codec's 64 KiB check is.

`WorldLink` declares, on one session, RingChannel subscribers on `quadsitl/v{v}/world/target` and
`.../world/obstacles` and a liveliness subscriber (history=True) on `quadsitl/v{v}/gcs/alive`. There are
no callbacks: Zenoh's own threads only push samples into the rings, and the control loop calls
`drain(now_s)`, which pulls them with `try_recv()`, decodes them (fc.contracts.world_codec, never raises) and offers
them to the `WorldBuffer`. With the default ring capacity of 1 each key keeps only its newest sample, so one
drain decodes at most one payload per key whatever the publisher does (a 64 KiB payload costs a few ms of
parsing: the bound on the work per tick). A sample that a newer one replaced before the drain is never
seen; the sequence gap is counted.

Lockstep pacing (`pace(now_s, lag_s)`, fc --world-lag-s): the gcs streams on the fc's clock but the
lockstep does not wait for it, so a CPU-starved gcs would let the world go stale in sim time; while the gcs
is alive the fc holds its control step (and so the sim) until the target stream is at most `lag_s` behind,
for at most 0.5 s of wall time per episode.

Liveliness events are handled before data, in order: PUT (token present: at start-up from history, or a
gcs (re)starting) sets `gcs_alive` and calls `buffer.reset_sequence()` so a restarted publisher's seq 0 is
accepted; DELETE (the gcs session closed, died, or lost its lease) clears `gcs_alive`, drops the held
target at once (`buffer.clear_target()`, so Follow-target holds on the next step instead of flying to a
target nobody streams any more) and discards the target sample still waiting in the ring (it predates the
DELETE; if a new gcs came up in the same drain, its first sample may go with it, the next one counts).
The obstacle set is kept until stale (an obstacle does not vanish because its reporter did). Target
samples that arrive without a token are still used (a publisher without one works, staleness guards it).
One publisher per vehicle is assumed: two gcs holding the same token would confuse both the alive flag
and the sequence rule.

`counters()` is what the ground station sees (fc.contracts.world_codec.named_values: WD_* NAMED_VALUE_INTs).
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import zenoh

from fc.contracts.types import WorldSnapshot
from fc.contracts.world_codec import (
    MAX_PAYLOAD_BYTES,
    Drop,
    WorldBuffer,
    alive_key,
    decode_obstacles,
    decode_target,
    obstacles_key,
    target_key,
    undeclare_all,
)

log = logging.getLogger(__name__)

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"  # interfaces.md 2: the world stream's default endpoint (instance 0)
DEFAULT_PORT = 7447
MODES = ("peer", "client", "router")
RX_MAX_MESSAGE_BYTES = 2 * MAX_PAYLOAD_BYTES  # transport cap; the codec's 64 KiB check is the real guard
LEASE_MS = 2000  # liveliness DELETE within one lease of a frozen / partitioned gcs (reliability-notes 4)
KEEP_ALIVE = 4  # keep-alives per lease
PACE_TIMEOUT_WALL_S = 0.5  # lockstep pacing: longest wait for a late world stream [wall s]
PACE_POLL_WALL_S = 0.0002
PACE_INTERVALS = 3.0  # a slow publisher is waited for only when this many of its intervals late
DEFAULT_PACE_LAG_S = 0.06  # lockstep pacing: wait when the target stream is this far behind [fc s]
RETRY_INIT_MS, RETRY_MAX_MS = 100, 1000  # connect retries (zenoh's 1 s .. 4 s would delay a late listener)
CLIENT_CONNECT_TIMEOUT_MS = 30000  # client mode: zenoh.open waits this long for its router, then fails


def default_endpoint(instance: int = 0) -> str:
    """The world stream's loopback endpoint of instance i: tcp/127.0.0.1:7447+i (the gcs listens there)."""
    return f"tcp/127.0.0.1:{DEFAULT_PORT + instance}"


def zenoh_config(mode: str | None = "peer", connect: Sequence[str] = (), listen: Sequence[str] = (),
                 config_file: str | Path | None = None) -> zenoh.Config:
    """A Zenoh session config: explicit endpoints only, no scouting.

    Without `config_file`: `mode` (default peer), exactly the `connect` and `listen` endpoints given (an
    empty `listen` means no listener at all, not zenoh's default of every interface), multicast and gossip
    scouting off, `transport/link/rx/max_message_size` 128 KiB, lease 2 s with 4 keep-alives.
    With `config_file` (JSON5, zenoh's format, e.g. for TLS / usrpwd / ACL) the file is the base and is
    taken as is; only `mode` (unless None) and non-empty `connect` / `listen` override it. A warning is
    logged if the file leaves multicast scouting on. Raises ValueError for a bad mode and zenoh.ZError for
    a bad endpoint or file.
    """
    if mode is not None and mode not in MODES:
        raise ValueError(f"zenoh mode must be one of {', '.join(MODES)}, not {mode!r}")
    if config_file is not None:
        conf = zenoh.Config.from_file(str(config_file))
        if json.loads(conf.get_json("scouting/multicast/enabled")) is not False:
            log.warning("zenoh config %s does not turn multicast scouting off (it is on by default)", config_file)
    else:
        conf = zenoh.Config()
        mode = mode or "peer"
        conf.insert_json5("scouting/multicast/enabled", "false")
        conf.insert_json5("scouting/gossip/enabled", "false")
        conf.insert_json5("transport/link/rx/max_message_size", str(RX_MAX_MESSAGE_BYTES))
        conf.insert_json5("transport/link/tx/lease", str(LEASE_MS))
        conf.insert_json5("transport/link/tx/keep_alive", str(KEEP_ALIVE))
        conf.insert_json5("connect/retry", json.dumps({"period_init_ms": RETRY_INIT_MS, "period_max_ms": RETRY_MAX_MS,
                                                       "period_increase_factor": 2}))
        conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
        conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if mode is not None:
        conf.insert_json5("mode", json.dumps(mode))
    if mode == "client" and config_file is None:  # wait for a router that starts after us, within reason
        conf.insert_json5("connect/timeout_ms", str(CLIENT_CONNECT_TIMEOUT_MS))
    if config_file is not None:
        if connect:
            conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
        if listen:
            conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    return conf


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    """Add --zenoh-mode, --zenoh-connect / --zenoh-listen ENDPOINT (repeatable) and --zenoh-config FILE."""
    g = parser.add_argument_group("zenoh world stream")
    g.add_argument("--zenoh-mode", choices=MODES, default=None, help="session mode (default: peer)")
    g.add_argument("--zenoh-connect", metavar="ENDPOINT", action="append", default=None,
                   help="endpoint to connect to (repeatable; the fc's default: tcp/127.0.0.1:7447+i)")
    g.add_argument("--zenoh-listen", metavar="ENDPOINT", action="append", default=None,
                   help=f"endpoint to listen on, e.g. {DEFAULT_ENDPOINT} (repeatable)")
    g.add_argument("--zenoh-config", metavar="FILE", default=None,
                   help="zenoh JSON5 config file taken as the base (TLS, auth, ACL); the flags above override it")


def config_from_args(args: argparse.Namespace, default_connect: Sequence[str] = (),
                     default_listen: Sequence[str] = ()) -> zenoh.Config:
    """The session config from add_zenoh_arguments' flags; the defaults apply when neither endpoint flag is given.

    Which side listens by default is the caller's choice (the gcs of instance i listens on
    default_endpoint(i) and that instance's fc connects to it). With --zenoh-config and no endpoint flags,
    the file's endpoints are kept.
    """
    connect, listen = args.zenoh_connect or [], args.zenoh_listen or []
    if not connect and not listen and args.zenoh_config is None:
        connect, listen = list(default_connect), list(default_listen)
    mode = args.zenoh_mode if args.zenoh_mode is not None or args.zenoh_config is not None else "peer"
    return zenoh_config(mode, connect, listen, args.zenoh_config)


class WorldLink:
    """The fc's subscriptions to one vehicle's world stream; `drain()` each tick, then `snapshot()`."""

    def __init__(self, session: zenoh.Session, vehicle: int = 1, buffer: WorldBuffer | None = None,
                 capacity: int = 1, max_bytes: int = MAX_PAYLOAD_BYTES) -> None:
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
        self._streams = (("target", self._target_sub, decode_target, self.buffer.offer_target),
                         ("obstacles", self._obstacles_sub, decode_obstacles, self.buffer.offer_obstacles))
        log.info("world link: vehicle %d on %s, %s, %s", vehicle, target_key(vehicle), obstacles_key(vehicle),
                 alive_key(vehicle))

    def drain(self, now_s: float) -> None:
        """Empty the rings (at most `capacity` samples per key), decode, offer to the buffer at fc time `now_s`."""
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
                for _ in range(cap):  # sent before the DELETE: not used
                    if self._target_sub.try_recv() is None:
                        break
                    rx["target_discarded"] += 1
        for key, sub, decoder, offer in self._streams:
            for _ in range(cap):
                s = sub.try_recv()
                if s is None:
                    break
                rx[key] += 1
                m = _decode(decoder, s, max_bytes)
                if isinstance(m, Drop):
                    buf.record_drop(m)
                elif offer(m, now_s) is None and key == "target":
                    last = self._last_target_rx_s
                    if last is not None and now_s > last:
                        self._target_interval_s = now_s - last
                    self._last_target_rx_s = now_s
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
                **{f"pace_{k}": v for k, v in self.pacing.items()}, "gcs_alive": int(self.gcs_alive)}

    def close(self) -> None:
        """Undeclare the subscribers (idempotent; the session stays open, it is the caller's)."""
        undeclare_all(self, ("_target_sub", "_obstacles_sub", "_alive_sub"), "world link")

    def __enter__(self) -> WorldLink:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def _decode(decoder: Any, sample: zenoh.Sample, max_bytes: int) -> Any:
    """Decode one data sample; the length is checked before the payload is copied out of Zenoh."""
    payload = sample.payload
    if len(payload) > max_bytes:
        return Drop.OVERSIZE
    return decoder(payload.to_bytes(), max_bytes=max_bytes)
