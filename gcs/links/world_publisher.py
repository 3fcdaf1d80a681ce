"""Zenoh world stream of the gcs (interfaces.md 5): liveliness token plus target and obstacle publishers. I/O shell.

The session is the caller's (this module does not import zenoh); the stamping rules are in gcs/README.md.
"""

from __future__ import annotations

import logging
from typing import Any

from fc.contracts.types import WorldSnapshot
from fc.contracts.world_codec import (
    alive_key,
    encode_obstacles,
    encode_target,
    obstacles_key,
    target_key,
    undeclare_all,
)

log = logging.getLogger(__name__)


class WorldPublisher:
    """Streams one vehicle's world (target and obstacles) and holds the gcs liveliness token."""

    def __init__(self, session: Any, vehicle: int = 1, congestion_control: Any = None) -> None:
        """`congestion_control`: the publishers' (a zenoh.CongestionControl; None: Zenoh's default, DROP)."""
        self.vehicle = vehicle
        opts = {} if congestion_control is None else {"congestion_control": congestion_control}
        self.seq = 0  # seq of the next publish
        self._token: Any = None
        self._target_pub: Any = None
        self._obstacles_pub: Any = None
        try:
            self._target_pub = session.declare_publisher(target_key(vehicle), express=True, **opts)
            self._obstacles_pub = session.declare_publisher(obstacles_key(vehicle), express=True, **opts)
            self._token = session.liveliness().declare_token(alive_key(vehicle))
        except BaseException:
            self.close()
            raise
        log.info("world publisher: vehicle %d, token %s", vehicle, alive_key(vehicle))

    def publish(self, snapshot: WorldSnapshot) -> int:
        """Send the snapshot's target (if any) and obstacles; returns the seq used."""
        if self._obstacles_pub is None:
            raise RuntimeError("world publisher is closed")
        seq = self.seq
        obstacles = encode_obstacles(seq, snapshot.t_s, snapshot.obstacles)
        target = encode_target(seq, snapshot.t_s, snapshot.target) if snapshot.target is not None else None
        self.seq = seq + 1
        if target is not None:
            self._target_pub.put(target)
        self._obstacles_pub.put(obstacles)
        return seq

    def matched(self) -> bool:
        """Whether some subscriber (the fc) listens to both the target and the obstacles keys right now."""
        pubs = (self._target_pub, self._obstacles_pub)
        return all(p is not None and bool(p.matching_status.matching) for p in pubs)

    def close(self) -> None:
        """Undeclare the token (subscribers see DELETE) and the publishers; idempotent."""
        undeclare_all(self, ("_token", "_target_pub", "_obstacles_pub"), "world publisher")

    def __enter__(self) -> WorldPublisher:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
