"""The fc's ground-station server: PX4-like MAVLink services on one or more links (fc.links.udp).

No sockets; it reads the wall clock only for the 1 Hz HEARTBEAT and the GCS-loss watch (PX4 keeps both on wall
time, also in lockstep). `GcsServer` wires the services together: `poll()` routes every message waiting on the
links to its handler and sends the replies; `tick(state)` sends the HEARTBEAT at 1 Hz of wall time (even in lockstep),
the mission and event messages, CURRENT_MODE on a mode change, and the telemetry streams on the fc's clock.
fc/mavlink/README.md has the behaviour of each service.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

from fc.config.params import ParamStore
from fc.contracts.mav import mav
from fc.contracts.types import VehicleState
from fc.estimation.estimator import HomeOrigin
from fc.flight.battery import Battery
from fc.flight.controller import FlightController
from fc.mavlink import builders
from fc.mavlink.command_service import CommandService
from fc.mavlink.ftp import FtpNak
from fc.mavlink.gcs_watch import GcsWatch
from fc.mavlink.link_report import LinkReport
from fc.mavlink.mission_protocol import MissionProtocol
from fc.mavlink.mission_service import MissionService
from fc.mavlink.offboard import OffboardService
from fc.mavlink.param_service import ParamService
from fc.mavlink.routing import Address, Rejections, Reply, Router
from fc.mavlink.signing_service import SigningKeys, SigningService
from fc.mavlink.standard_modes import ModeWatch, current_mode
from fc.mavlink.telemetry import Link, LinkState, Telemetry
from fc.mavlink.world_report import WorldReport

HEARTBEAT_PERIOD_S = 1.0  # wall clock


class GcsServer:
    """PX4-compatible ground-station surface over one or more MAVLink links."""

    def __init__(self, fc: FlightController, links: list[Link], home: HomeOrigin, sysid: int,
                 compid: int = 1, hil: bool = True, world_counters: Callable[[], Mapping[str, int]] | None = None,
                 signing: SigningKeys | None = None):
        if home != fc.origin:
            raise ValueError("the link and the controller must share one home origin")
        self.fc = fc
        self.home = home
        self.sysid = sysid
        self.compid = compid
        self.hil = hil
        self.battery = Battery()
        self.missions = MissionProtocol(fc.mission)
        self.params = ParamStore(fc.cfg)
        self.view = builders.VehicleView(fc, home, sysid, hil, self.battery, self.missions)
        self.telemetry = Telemetry(self.view)
        self.links = [LinkState(link, self.telemetry.streams(link.onboard)) for link in links]
        address = Address(sysid, compid)
        self._reject = Rejections(fc)
        self.rejected = self._reject.counts
        self.gcs_watch = GcsWatch(fc, sysid)
        self.mission_service = MissionService(self.missions, fc, address)
        self.param_service = ParamService(self.params, fc, address, self._reject)
        self.command_service = CommandService(fc, address, self.telemetry.link_commands())
        self.offboard = OffboardService(fc, address, self.view, self._reject)
        self.signing = SigningService(fc, address, signing, self._reject)
        self.link_report = LinkReport()
        self.router = Router({
            **self.gcs_watch.handlers(),
            **self.command_service.handlers(),
            **self.offboard.handlers(),
            **FtpNak(address).handlers(),
            **self.param_service.handlers(),
            **self.mission_service.handlers(),
            **self.signing.handlers(),
        })
        self.ignored = self.router.ignored
        self.world = WorldReport(world_counters) if world_counters is not None else None
        self._hb_due = 0.0
        self._text_id = 0
        self.mode_watch = ModeWatch()

    @property
    def sim_link_ok(self) -> bool:
        """Whether the sim link is up (set by the loop; HEARTBEAT and SYS_STATUS tell it)."""
        return self.view.sim_link_ok

    @sim_link_ok.setter
    def sim_link_ok(self, up: bool) -> None:
        self.view.sim_link_ok = up

    # ------------------------------------------------------------------ input
    def fds(self) -> list[int]:
        return [ls.link.fileno() for ls in self.links]

    def poll(self) -> None:
        """Read and answer everything waiting on every link."""
        for ls in self.links:
            for msg in ls.link.recv():
                self.handle(ls, msg)

    def handle(self, ls: LinkState, msg: Any) -> None:
        self._send(ls, self.router.route(ls, msg, time.monotonic()))

    def _send(self, ls: LinkState, replies: list[Reply]) -> None:
        for r in replies:
            if r.to_all:
                self.broadcast(r.msg)
            else:
                ls.link.send(r.msg)

    def broadcast(self, msg: Any) -> None:
        """One message on every link."""
        for ls in self.links:
            ls.link.send(msg)

    # ------------------------------------------------------------------ output
    def tick(self, state: VehicleState | None) -> None:
        """Heartbeat on the wall clock; streams on the fc's clock; events as STATUSTEXT."""
        now = time.monotonic()
        if now >= self._hb_due:
            self._hb_due = now + HEARTBEAT_PERIOD_S
            self.broadcast(builders.heartbeat(self.view))
            for severity, text in self.link_report.check(self.links):  # at most 1 Hz: off the per-step path
                self.statustext(severity, text)
            self.signing.tick()
        self.gcs_watch.check(now)
        ms = self.mission_service
        self._send(ms.upload_link or self.links[0], ms.tick(now))  # re-requests on the link that asked
        events = self.fc.events
        while events:
            self.statustext(*events.popleft())
        if self.mode_watch.changed(self.fc):  # CURRENT_MODE at once on a change, besides its 0.5 Hz stream
            self.broadcast(current_mode(self.fc))
        # Streams run on the fc's (sim) clock; with the sim gone the state-free ones go on by the wall clock.
        if state is not None:
            self.view.state = state
            t = state.t_s
            st = self.fc.cascade.last_status
            self.battery.update(t, self.fc.armed, st.u[0] if st is not None else 0.0, self.fc.hover_thrust_n)
        else:
            t = now
        if self.world is not None:
            self.report_world(t, now)
        self.send_streams(state, t)

    def send_streams(self, state: VehicleState | None, t: float) -> None:
        """Every stream due at `t` [s] on every link (with no state only the state-free ones)."""
        self.telemetry.send_streams(self.links, state, t)

    def report_world(self, t: float, now_wall_s: float) -> None:
        """The world counters due at fc time `t` as NAMED_VALUE_INT on every link; a STATUSTEXT on drops."""
        assert self.world is not None
        msgs, text = self.world.tick(t, now_wall_s, builders.boot_ms(self.view))
        for m in msgs:
            self.broadcast(m)
        if text is not None:
            self.statustext(mav.MAV_SEVERITY_NOTICE, text)

    def statustext(self, severity: int, text: str) -> None:
        """One STATUSTEXT on every link; over 50 characters as MAVLink 2 chunks (id > 0, chunk_seq 0, 1, ...)."""
        msgs, self._text_id = builders.statustext(severity, text, self._text_id)
        for m in msgs:
            self.broadcast(m)
