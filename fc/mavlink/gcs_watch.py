"""The ground-station link watch: a GCS HEARTBEAT keeps the link alive; silence tells the controller. Pure.

It runs on the wall clock (even in lockstep), with the controller's failsafe.gcs_loss_s; the watch starts
with the first GCS heartbeat (no ground station seen: never lost).
"""

from __future__ import annotations

from typing import Any

from fc.contracts.mav import mav
from fc.flight.controller import FlightController
from fc.mavlink.routing import Handler, Reply
from fc.mavlink.telemetry import LinkState


class GcsWatch:
    """Heartbeats of ground stations other than us, and the loss / regain of that link."""

    def __init__(self, fc: FlightController, sysid: int):
        self.fc = fc
        self.sysid = sysid
        self.heartbeat_wall_s: float | None = None
        self.lost = False

    def handlers(self) -> dict[str, Handler]:
        return {"HEARTBEAT": self.on_heartbeat}

    def on_heartbeat(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if msg.type == mav.MAV_TYPE_GCS and msg.get_srcSystem() != self.sysid:
            self.heartbeat_wall_s = now_wall_s
            if self.lost:
                self.lost = False
                self.fc.gcs_link_regained()
        return []

    def check(self, now_wall_s: float) -> None:
        last = self.heartbeat_wall_s
        if last is not None and not self.lost and now_wall_s - last > self.fc.cfg.failsafe.gcs_loss_s:
            self.lost = True
            self.fc.gcs_link_lost()
