"""Zenoh shell of the sim's referee: obstacle subscriber drained in the sim loop, report publisher. I/O shell.

No callbacks (a RingChannel of 1, drained once per control period); reports are published with congestion
control BLOCK. Details in sim/README.md.
"""

from __future__ import annotations

import logging
from typing import Any

import zenoh

from fc.contracts.referee_codec import Report, encode_report, referee_key
from fc.contracts.world_codec import MAX_PAYLOAD_BYTES, Drop, decode_obstacles, obstacles_key, undeclare_all
from sim.referee import Crash, RefereeMeter

log = logging.getLogger(__name__)


class RefereeLink:
    """The referee's subscription to one vehicle's obstacle stream and its report publisher."""

    def __init__(self, session: zenoh.Session, vehicle: int, meter: RefereeMeter, *,
                 max_bytes: int = MAX_PAYLOAD_BYTES) -> None:
        self.vehicle = vehicle
        self.meter = meter
        self.received = 0  # obstacle samples taken from the ring
        self.published = 0
        self._max_bytes = max_bytes
        self._sub: Any = None
        self._pub: Any = None
        try:
            self._sub = session.declare_subscriber(obstacles_key(vehicle), zenoh.handlers.RingChannel(1))
            self._pub = session.declare_publisher(referee_key(vehicle),
                                                  congestion_control=zenoh.CongestionControl.BLOCK, express=True)
        except BaseException:
            self.close()
            raise
        log.info("referee: vehicle %d, obstacles from %s, reports on %s (radius %.3f m)", vehicle,
                 obstacles_key(vehicle), referee_key(vehicle), meter.r_vehicle_m)

    def drain(self, t_s: float) -> None:
        """Take the newest obstacle sample (if any) into the meter, stamped with sim time t_s."""
        sub = self._sub
        if sub is None:
            return
        s = sub.try_recv()
        if s is None:
            return
        self.received += 1
        payload = s.payload
        m = Drop.OVERSIZE if len(payload) > self._max_bytes else decode_obstacles(payload.to_bytes(),
                                                                                  max_bytes=self._max_bytes)
        meter = self.meter
        if isinstance(m, Drop):
            meter.record_drop(m)
            n = meter.drops_by_class[m.value]
            if n == 1:
                log.warning("referee: obstacle payload dropped (%s) at t = %.3f s; further %s drops at debug level",
                            m.value, t_s, m.value)
            else:
                log.debug("referee: obstacle payload dropped (%s), %d so far", m.value, n)
            return
        if not meter.known:
            log.info("referee: obstacle set of %d obstacles at t = %.3f s (seq %d)", len(m.obstacles), t_s, m.seq)
        meter.set_obstacles(m.obstacles, t_s, m.t_s)

    def log_events(self) -> None:
        """Log and clear the meter's pending events (contact onsets, expired obstacle sets)."""
        for ev in self.meter.pending:
            if isinstance(ev, Crash):
                log.warning("CRASH: contact with obstacle %s at t = %.3f s (clearance %.3f m)", ev.obstacle_id,
                            ev.t_s, ev.clearance_m)
            else:
                log.warning("referee: obstacle set not refreshed for %.3f s of sim time: dropped at t = %.3f s",
                            ev.age_s, ev.t_s)
        self.meter.pending.clear()

    def publish(self) -> Report | None:
        """Publish the meter's report of the periods since the previous one; the report (None once closed)."""
        pub = self._pub
        if pub is None:
            return None
        report = self.meter.report()
        pub.put(encode_report(report))
        self.published += 1
        return report

    def close(self) -> None:
        """Undeclare the subscriber and the publisher (idempotent; the session is the caller's)."""
        undeclare_all(self, ("_sub", "_pub"), "referee")

    def summary(self) -> str:
        """One line of counters for the final log."""
        m = self.meter
        drops = {k: v for k, v in m.drops_by_class.items() if v}
        return (f"{self.published} reports, {self.received} obstacle samples, {m.obstacle_sets} sets taken, "
                f"{m.expired} expired, {m.contacts} contact onsets, collided {m.collided}, drops {m.drops} {drops}")

    def __enter__(self) -> RefereeLink:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
