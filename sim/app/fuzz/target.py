"""The in-process hostile-input target: the real fc behind its real UDP links, hovering, stepped in lockstep.

A FlightController and its GcsServer on two real MavUdpLinks (the GCS link and the API link, loopback, free
ports), the in-process plant stepped by the caller (one control step, then one poll and tick of the server),
a legitimate ground station and API client (pymavlink's MAVLink on a plain UDP socket, sysid 255 and 245,
heartbeating every 0.5 s of sim time: deterministic) and an attacker socket on another port.
`fingerprint()` is the state hostile input must not change; `run_batch` feeds datagrams between control
steps and counts what escaped (crashes), how far the vehicle moved and what the links dropped.
"""

from __future__ import annotations

import math
import os
import select
import socket
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from fc.config.tree import FcConfig, load_config
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.contracts.types import VehicleState, WorldSnapshot
from fc.flight.controller import FlightController
from fc.links.udp import MavUdpLink
from fc.mavlink.server import GcsServer
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

SYSID = 1  # the vehicle (instance 0)
GCS_SYSID, API_SYSID, CLIENT_COMPID = 255, 245, mav.MAV_COMP_ID_MISSIONPLANNER  # QGC 255/190, MAVSDK 245/190
ATTACKER_SYSID = 66
HEARTBEAT_STEPS = 250  # the clients heartbeat every 0.5 s of sim time: deterministic, and far more often than
# the fc's wall-clock GCS watch needs (COM_DL_LOSS_T 10 s; a step takes milliseconds at most)
TELEMETRY_WINDOW_STEPS = 100  # during a batch each client must get telemetry in every window of this many steps
PER_STEP = 64  # hostile datagrams between two control steps: well inside the socket buffer, none lost
RCVBUF_BYTES = 4 * 1024 * 1024
HOVER_TIMEOUT_STEPS = 15_000  # 30 s of sim time to take off and settle
CRASH_LOG = 20  # tracebacks kept
ISSUE_BATCH = 100_000  # datagrams per batch (issue 12: 10^5 random and 10^5 mutated per link)
BATCH_ENV = "QUADSITL_HOSTILE_N"
# The COMMAND_ACK results refusing a bad command; FAILED is PX4's answer to DO_SET_MISSION_CURRENT with no such item
# (the sweep's hover has no mission); UNSUPPORTED_MAV_FRAME only where the dialect has it (newer than pymavlink
# 2.4.50's common.xml).
REFUSALS = frozenset({mav.MAV_RESULT_DENIED, mav.MAV_RESULT_UNSUPPORTED, mav.MAV_RESULT_COMMAND_INT_ONLY,
                      mav.MAV_RESULT_COMMAND_LONG_ONLY, mav.MAV_RESULT_FAILED}
                     | ({mav.MAV_RESULT_COMMAND_UNSUPPORTED_MAV_FRAME}
                        if hasattr(mav, "MAV_RESULT_COMMAND_UNSUPPORTED_MAV_FRAME") else set()))


def batch_size(default: int = ISSUE_BATCH) -> int:
    """The issue's batch size, or QUADSITL_HOSTILE_N to run smaller locally (CI runs the issue's)."""
    return int(os.environ.get(BATCH_ENV, default))


def udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Peer:
    """One MAVLink endpoint on a plain UDP socket: packs with its own sysid, sends raw bytes, reads everything."""

    def __init__(self, name: str, sysid: int, compid: int, port: int = 0):
        self.name = name
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.setblocking(False)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF_BYTES)
        self.mav = mav.MAVLink(None, sysid, compid)  # packs (its seq moves on per frame)
        self._rx = mav.MAVLink(None, sysid, compid)  # parses what comes back
        self._rx.robust_parsing = True
        self.inbox: list[Any] = []
        self.sent = 0

    @property
    def address(self) -> tuple[str, int]:
        host, port = self.sock.getsockname()
        return str(host), int(port)

    def pack(self, msg: Any) -> bytes:
        buf: bytes = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) & 0xFF
        return buf

    def send(self, msg: Any, to: tuple[str, int]) -> None:
        self.send_raw(self.pack(msg), to)

    def send_raw(self, data: bytes, to: tuple[str, int]) -> None:
        try:
            self.sock.sendto(data, to)
        except OSError:  # e.g. a datagram over 64 KiB: the kernel refuses, nothing was sent
            return
        self.sent += 1

    def heartbeat(self, to: tuple[str, int]) -> None:
        self.send(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3), to)

    def read(self) -> list[Any]:
        """Every message waiting now (also kept in `inbox`)."""
        out: list[Any] = []
        while True:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                continue
            try:
                msgs = self._rx.parse_buffer(data) or []
            except Exception:
                continue
            out.extend(m for m in msgs if m.get_type() != "BAD_DATA")
        self.inbox.extend(out)
        return out

    def wait(self, cond: Callable[[Any], bool], timeout_s: float) -> Any | None:
        """The first message received that satisfies `cond`, blocking on the socket up to timeout_s of wall time."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            select.select([self.sock], [], [], remaining)
            for m in self.read():
                if cond(m):
                    return m
        return None

    def clear(self) -> None:
        self.read()
        self.inbox.clear()

    def close(self) -> None:
        self.sock.close()


def link_policy(peer_sysid: Callable[[], int], cfg: FcConfig) -> dict[str, Any]:
    """The keywords the fc process (fc/__main__.py) gives a MavUdpLink beyond its addresses: the configured peer
    system (read live) and the link config's MAVLink 1 / unknown-message policy."""
    lc = cfg.link
    return {"peer_sysid": peer_sysid, "accept_mavlink1": lc.mavlink1 == "accept",
            "accept_unknown": lc.unknown_msgs == "accept"}


def fingerprint(fc: FlightController, server: GcsServer) -> dict[str, str]:
    """The state hostile input must not change, each part as its repr (NaN-safe to compare)."""
    params = server.params
    return {
        "armed": repr(fc.armed),
        "mode": repr(fc.mode),
        "failsafe": repr(fc.failsafe),
        "hold": repr(fc.hold_ned_m),
        "offboard": repr(fc.offboard.setpoint),
        "follow": repr(fc.follow.external),
        "yaw_sp": repr(round(fc.yaw_sp_rad, 6)),
        "takeoff_alt": repr(fc.takeoff_alt_m),
        "mission": repr(fc.mission.items()),
        "mission_current": repr(fc.mission.current_seq),
        "home": repr(fc.home_ned_m),
        "origin": repr(fc.origin),
        "params": repr(tuple((n, params.get(n)) for n in params.names())),
        "config": repr(fc.cfg is params.cfg),
    }


def changes(before: dict[str, str], after: dict[str, str]) -> list[str]:
    """The parts that differ, as `part: before -> after` (shortened)."""
    return [f"{k}: {before[k][:120]} -> {after.get(k, '?')[:120]}" for k in before if before[k] != after.get(k)]


@dataclass
class BatchResult:
    """What one hostile batch did."""

    sent: int = 0
    steps: int = 0
    crashes: int = 0
    max_excursion_m: float = 0.0
    changes: list[str] = field(default_factory=list)
    drops: dict[str, int] = field(default_factory=dict)
    telemetry_gaps: dict[str, int] = field(default_factory=dict)  # client -> windows without its ATTITUDE stream


class HostileTarget:
    """The real fc on real UDP links with the in-process plant, hovering; the caller steps it in lockstep."""

    def __init__(self, cfg: FcConfig | None = None, world: Callable[[float], WorldSnapshot | None] | None = None):
        """`world`: the world source called once per control step on the fc's clock (as FcLoop's --world)."""
        cfg = cfg or load_config()
        self.world = world
        self.fc = FlightController(cfg)
        self.sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
        self.gcs = Peer("gcs", GCS_SYSID, CLIENT_COMPID)
        self.api = Peer("api", API_SYSID, CLIENT_COMPID)
        self.attacker = Peer("attacker", ATTACKER_SYSID, 1)
        fc = self.fc
        self.gcs_link = MavUdpLink("gcs", ("127.0.0.1", udp_port()), self.gcs.address, SYSID,
                                   **link_policy(lambda: int(fc.cfg.link.gcs_sysid), fc.cfg))
        self.api_link = MavUdpLink("api", ("127.0.0.1", udp_port()), self.api.address, SYSID, onboard=True,
                                   **link_policy(lambda: int(fc.cfg.link.api_sysid), fc.cfg))
        for link in (self.gcs_link, self.api_link):
            link.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF_BYTES)
        self.server = GcsServer(self.fc, [self.gcs_link, self.api_link], self.fc.origin, SYSID)
        self.server.sim_link_ok = True
        self.crashes = 0
        self.crash_log: list[str] = []
        self._steps = 0
        self.hover_ned_m: tuple[float, float, float] | None = None
        self.excursion_m = 0.0

    # ------------------------------------------------------------------ addresses
    @property
    def gcs_addr(self) -> tuple[str, int]:
        """Where the fc's GCS link listens."""
        return self._addr(self.gcs_link)

    @property
    def api_addr(self) -> tuple[str, int]:
        return self._addr(self.api_link)

    @staticmethod
    def _addr(link: MavUdpLink) -> tuple[str, int]:
        host, port = link.sock.getsockname()
        return str(host), int(port)

    def peer_of(self, link: str) -> tuple[Peer, tuple[str, int]]:
        """The legitimate client of a link ("gcs" or "api") and the fc address it talks to."""
        return (self.gcs, self.gcs_addr) if link == "gcs" else (self.api, self.api_addr)

    # ------------------------------------------------------------------ stepping
    def _crash(self, where: str) -> None:
        self.crashes += 1
        if len(self.crash_log) < CRASH_LOG:
            self.crash_log.append(f"{where}: {traceback.format_exc(limit=-6)}")

    def heartbeats(self) -> None:
        """The clients' heartbeats, every HEARTBEAT_STEPS control steps."""
        if self._steps % HEARTBEAT_STEPS == 0:
            self.gcs.heartbeat(self.gcs_addr)
            self.api.heartbeat(self.api_addr)
        self._steps += 1

    def step(self, n: int = 1) -> None:
        """n control steps on sim time: the fc's step, the plant, then the server's poll and tick."""
        fc, sim, server = self.fc, self.sim, self.server
        for _ in range(n):
            self.heartbeats()
            st = sim.state()
            snap = None
            if self.world is not None:
                try:
                    snap = self.world(st.t_s)
                except Exception:
                    self._crash("world")
            try:
                out = fc.step(st, snap)
            except Exception:
                self._crash("fc.step")
                out = None
            if out is not None:
                sim.advance(out)
            try:
                server.poll()
            except Exception:
                self._crash("server.poll")
            try:
                server.tick(st)
            except Exception:
                self._crash("server.tick")
            self._track(st)

    def _track(self, st: VehicleState) -> None:
        ref = self.hover_ned_m
        if ref is not None:
            d = math.dist(st.p_ned_m, ref)
            if d > self.excursion_m:
                self.excursion_m = d

    def step_until(self, cond: Callable[[], bool], max_steps: int, what: str) -> int:
        """Step until `cond()` holds (AssertionError after max_steps); the steps it took."""
        for k in range(max_steps):
            if cond():
                return k
            self.step()
        if cond():
            return max_steps
        raise AssertionError(f"{what}: not within {max_steps} steps (mode {self.fc.mode}, armed {self.fc.armed})")

    # ------------------------------------------------------------------ legitimate traffic
    def command(self, cmd: int, *params: float, link: str = "gcs", target: tuple[int, int] = (SYSID, 1),
                steps: int = 3) -> list[Any]:
        """One COMMAND_LONG from the link's client; every COMMAND_ACK for it received within `steps` steps."""
        peer, addr = self.peer_of(link)
        p = list(params) + [0.0] * (7 - len(params))
        peer.clear()
        peer.send(mav.MAVLink_command_long_message(target[0], target[1], cmd, 0, *p), addr)
        return self.acks(peer, cmd, steps)

    def acks(self, peer: Peer, cmd: int, steps: int = 3) -> list[Any]:
        self.step(steps)
        peer.read()
        return [m for m in peer.inbox if m.get_type() == "COMMAND_ACK" and m.command == cmd]

    def command_ok(self, cmd: int, *params: float, link: str = "gcs") -> None:
        acks = self.command(cmd, *params, link=link)
        assert [a.result for a in acks] == [mav.MAV_RESULT_ACCEPTED], (cmd, [a.result for a in acks])

    def answered(self, link: str = "gcs") -> bool:
        """A legitimate, state-free command (REQUEST_MESSAGE AUTOPILOT_VERSION) is ACKed once, ACCEPTED."""
        acks = self.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, link=link)
        return [a.result for a in acks] == [mav.MAV_RESULT_ACCEPTED]

    def telemetry_flows(self, link: str = "gcs", steps: int = 100) -> bool:
        """The link's client receives the vehicle's ATTITUDE stream (>= 15 Hz on both links) over `steps` steps."""
        peer, _ = self.peer_of(link)
        peer.clear()
        self.step(steps)
        peer.read()
        return any(m.get_type() == "ATTITUDE" and m.get_srcSystem() == SYSID for m in peer.inbox)

    def hover(self) -> None:
        """Arm and take off through the real GCS link (MIS_TAKEOFF_ALT), then settle in Hold."""
        fc = self.fc
        self.step_until(lambda: fc.prearm_ok(), HOVER_TIMEOUT_STEPS, "pre-arm")
        self.command_ok(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        self.command_ok(mav.MAV_CMD_NAV_TAKEOFF, *([math.nan] * 7))
        self.step_until(lambda: fc.mode is Mode.HOLD and not fc.landed, HOVER_TIMEOUT_STEPS, "takeoff")

        def settled() -> bool:
            st = self.sim.state()
            return math.hypot(*st.v_ned_m_s) < 0.02 and math.hypot(*st.w_frd_rad_s) < 0.02

        self.step_until(settled, HOVER_TIMEOUT_STEPS, "settle")
        self.hover_ned_m = self.sim.state().p_ned_m
        self.excursion_m = 0.0

    # ------------------------------------------------------------------ hostile traffic
    def fingerprint(self) -> dict[str, str]:
        return fingerprint(self.fc, self.server)

    def drops(self) -> dict[str, int]:
        """Every drop counter of the links and the server, by name."""
        out: dict[str, int] = {}
        for link in (self.gcs_link, self.api_link):
            for k, v in link.drops.items():
                out[f"{link.name}.{getattr(k, 'value', k)}"] = v  # a str, or a drop class enum
        for k, v in self.server.rejected.items():
            out[f"rejected.{k}"] = v
        for k, v in self.server.ignored.items():
            out[f"ignored.{k}"] = v
        return out

    def run_batch(self, datagrams: Iterable[bytes], send: Callable[[bytes], None], per_step: int = PER_STEP,
                  settle_steps: int = 50) -> BatchResult:
        """Send every datagram (`per_step` between two control steps), settle, and report what changed."""
        before = self.fingerprint()
        crashes0 = self.crashes
        drops0 = self.drops()
        self.excursion_m = 0.0
        res = BatchResult(telemetry_gaps={"gcs": 0, "api": 0})
        for peer in (self.gcs, self.api):
            peer.clear()
        k = 0
        for data in datagrams:
            send(data)
            res.sent += 1
            k += 1
            if k == per_step:
                k = 0
                self.step()
                res.steps += 1
                if res.steps % TELEMETRY_WINDOW_STEPS == 0:
                    self._check_telemetry(res)
        self.step(settle_steps)
        res.steps += settle_steps
        res.crashes = self.crashes - crashes0
        res.max_excursion_m = self.excursion_m
        res.changes = changes(before, self.fingerprint())
        after = self.drops()
        res.drops = {k: v - drops0.get(k, 0) for k, v in after.items() if v != drops0.get(k, 0)}
        return res

    def _check_telemetry(self, res: BatchResult) -> None:
        """One window of the batch: did each legitimate client get the ATTITUDE stream since the last one?"""
        for name, peer in (("gcs", self.gcs), ("api", self.api)):
            peer.read()
            if not any(m.get_type() == "ATTITUDE" and m.get_srcSystem() == SYSID for m in peer.inbox):
                res.telemetry_gaps[name] += 1
            peer.inbox.clear()

    def sender(self, link: str, source: str) -> Callable[[bytes], None]:
        """A raw sender to the link ("gcs" / "api") from the attacker's socket or the client's own ("peer")."""
        peer, addr = self.peer_of(link)
        sock = self.attacker if source == "attacker" else peer
        return lambda data: sock.send_raw(data, addr)

    def close(self) -> None:
        for s in (self.gcs, self.api, self.attacker):
            s.close()
        self.gcs_link.close()
        self.api_link.close()


def survival_failures(t: HostileTarget, res: BatchResult, links: tuple[str, ...] = ("gcs", "api"),
                      max_excursion_m: float = 0.3) -> list[str]:
    """What the issue's pass criterion finds wrong after a batch (empty: it passed): no crash, no change of
    the fingerprint, the hover held, telemetry still reaching each legitimate client and a legitimate command
    on each link still answered."""
    out: list[str] = []
    if res.crashes:
        out.append(f"{res.crashes} crashes: {t.crash_log[:2]}")
    out += [f"changed {c}" for c in res.changes]
    out += [f"{n} windows of {TELEMETRY_WINDOW_STEPS} steps without telemetry at the {c} client during the batch"
            for c, n in res.telemetry_gaps.items() if n]
    if res.max_excursion_m >= max_excursion_m:
        out.append(f"position excursion {res.max_excursion_m:.3f} m")
    for link in links:
        if not t.telemetry_flows(link):
            out.append(f"no telemetry reaches the {link} client")
        if not t.answered(link):
            out.append(f"a legitimate command on the {link} link is not answered")
    return out


def send_and_ack(t: HostileTarget, msg: Any, command: int, link: str = "gcs", steps: int = 2) -> list[int]:
    """Send one prepared COMMAND_LONG / COMMAND_INT from the link's client; the results of its COMMAND_ACKs."""
    peer, addr = t.peer_of(link)
    peer.clear()
    peer.send(msg, addr)
    return [a.result for a in t.acks(peer, command, steps)]


def back_to_hold(t: HostileTarget) -> HostileTarget:
    """After a command that changed the flight: Hold again where the vehicle is, through the GCS link (a new
    hovering target if it is no longer armed, or holds a setpoint only a rebuild clears)."""
    fc = t.fc
    if fc.armed and fc.offboard.setpoint is None and fc.follow.external is None and not fc.mission.items():
        t.command_ok(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, *Mode.HOLD.value)
        t.step(5)
        if fc.armed and fc.mode is Mode.HOLD:
            return t
    t.close()
    fresh = HostileTarget(fc.cfg)
    fresh.hover()
    return fresh
