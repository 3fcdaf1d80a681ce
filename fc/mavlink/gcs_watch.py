"""The ground-station link watch: the configured ground station's HEARTBEAT keeps the link alive. Pure.

It runs on the wall clock (even in lockstep, as PX4 does), with the controller's failsafe.gcs_loss_s
(COM_DL_LOSS_T). Only a heartbeat of type MAV_TYPE_GCS counts, and only from the configured ground
station: system `link.gcs_sysid` (MAV_GCS_SYSID) on any link, or `link.api_sysid` on the API (onboard)
link; on a signed-only link only a signed one. Anything else (a spoofed or foreign heartbeat) is counted
in `untrusted` and changes nothing. The watch runs while the vehicle is armed (PX4's datalink check):
from arming, no trusted heartbeat for COM_DL_LOSS_T means the link is lost, whether or not one ever came.
"""

from __future__ import annotations

from typing import Any

from fc.contracts.mav import mav
from fc.flight.controller import FlightController
from fc.mavlink.routing import Handler, Reply
from fc.mavlink.telemetry import Link, LinkState


def trusted_gcs(link: Link, msg: Any, gcs_sysid: int, api_sysid: int) -> bool:
    """Whether `msg` (a HEARTBEAT) is the configured ground station's on `link`."""
    if msg.type != mav.MAV_TYPE_GCS:
        return False
    src = msg.get_srcSystem()
    if src != gcs_sysid and not (link.onboard and src == api_sysid):
        return False
    # getattr: a link built before signing existed has no flag (not signed-only)
    return not getattr(link, "signed_only", False) or bool(getattr(msg, "_signed", False))


class GcsWatch:
    """Heartbeats of the configured ground station, and the loss / regain of that link while armed."""

    def __init__(self, fc: FlightController, sysid: int):
        self.fc = fc
        self.sysid = sysid  # ours
        self.heartbeat_wall_s: float | None = None  # the last trusted heartbeat [s wall]
        self.armed_wall_s: float | None = None  # when the watch saw the vehicle armed [s wall] (None: disarmed)
        self.lost = False
        self.untrusted = 0  # heartbeats that did not count (foreign sysid, a vehicle, unsigned on a signed link)

    def handlers(self) -> dict[str, Handler]:
        return {"HEARTBEAT": self.on_heartbeat}

    def on_heartbeat(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        link_cfg = self.fc.cfg.link
        if not trusted_gcs(ls.link, msg, int(link_cfg.gcs_sysid), int(link_cfg.api_sysid)):
            self.untrusted += 1
            return []
        self.heartbeat_wall_s = now_wall_s
        if self.lost:
            self.lost = False
            self.fc.gcs_link_regained()
        return []

    def check(self, now_wall_s: float) -> None:
        """Armed, and no trusted heartbeat for COM_DL_LOSS_T since arming or the last one: lost (told once
        the controller acts on it)."""
        if not self.fc.armed:
            self.armed_wall_s = None
            self.lost = False  # the controller clears its failsafes on disarm; a new arming starts afresh
            return
        armed = self.armed_wall_s
        if armed is None:
            armed = self.armed_wall_s = now_wall_s
        if self.lost:
            return
        last = self.heartbeat_wall_s
        since = armed if last is None or last < armed else last
        if now_wall_s - since > self.fc.cfg.failsafe.gcs_loss_s:
            # lost once the controller takes it (on the ground it does not: asked again, e.g. after takeoff)
            self.lost = self.fc.gcs_link_lost()
