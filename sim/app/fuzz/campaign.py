"""`quadsitl fuzz`: the hostile-input campaign against a live fc (lockstep, loopback). I/O shell.

The real fc process (`python -m fc --world`, harness.Stack) flies on the campaign's own simulator
(fakesim.FakeSim: the sim process's plant and seeded noisy sensors, so the fc flies on its default EKF as in SITL,
and hostile HIL frames can be interleaved with good ones) and is flown to a hover over
the real GCS link (observer.Observer, sysid 255). Then, per link (GCS and API) and per source (an
attacker socket with another sysid, and the link's own client address), it floods random datagrams and
mutated frames, runs the command and parameter sweeps and the hostile mission uploads; then hostile HIL
frames, hostile world payloads over a real Zenoh session, and last the failsafes (GCS heartbeats
stopped, offboard setpoints stopped, the state gone stale), timed from the fault to the reaction seen on
MAVLink. A phase that should change nothing is watched for changes of arm state, mode, mission,
parameters and position (state_changes); an fc that dies or stops answering is counted (crashes) and
restarted. The corpus is corpus.py; the JSON keys are in sim/README.md ("quadsitl fuzz").
"""

from __future__ import annotations

import contextlib
import enum
import json
import logging
import math
import random
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.contracts.world_codec import Drop, obstacles_key, target_key
from fc.contracts.zenoh_config import session_config, session_settings
from fc.flight.failsafe import FailsafeReason
from fc.mavlink.commands import FORCE_DISARM_MAGIC
from sim.app.fuzz import corpus
from sim.app.fuzz.fakesim import FakeSim
from sim.app.fuzz.observer import Observer
from sim.app.harness import Stack, free_port

log = logging.getLogger("quadsitl.fuzz")

FC_SYSID = 1
GCS_SYSID, GCS_COMPID = 255, 190
API_SYSID, API_COMPID = 245, 190
ATTACKER_SYSID, ATTACKER_COMPID = 66, 1
BURST = 64  # datagrams between two looks at the fc
CRASH_SILENCE_S = 6.0  # no heartbeat (or no lockstep answer) for this long: the fc stopped answering
EXCURSION_M = 2.0  # a hover that moves further than this during a phase has changed state
HOVER_ALT_M = 10.0  # above home: room for a LAND or a fall to be caught before the ground
HOVER_MIN_UP_M = 3.0
FLY_TIMEOUT_S = 30.0
MAX_RESTARTS = 40  # fc starts (crashes and recoveries) before the campaign gives up
FAILSAFE_TIMEOUT_S = 15.0
COM_DL_LOSS_T = "COM_DL_LOSS_T"
DL_LOSS_MIN_S = 5.0  # fc/config/tree.py FailsafeConfig.gcs_loss_s lo
SETPOINT_PERIOD_S = 0.1  # of the fc's clock: 10 Hz offboard setpoints (PX4 wants > 2 Hz)
STALE_TIMEOUT_S = 5.0
# The clock each failsafe runs on in the fc, and so the one its latency is reported on: the GCS watch runs on
# the wall clock (even in lockstep), the offboard and state checks on the fc's (sim) clock.
FAILSAFE_CLOCK = {"gcs_heartbeat_loss": "wall", "offboard_loss": "sim", "state_stale": "sim", "imu_failure": "sim"}
SIGNING_EPOCH_UNIX_S = 1_420_070_400  # 2015-01-01 00:00 UTC, the MAVLink signing epoch
HEARTBEAT_FRESH_S = 1.2  # a heartbeat younger than this tells the arm state and mode as they are
SETTLE_S = 0.5  # wall time a phase keeps watching after its last frame (the fc drains its socket backlog)
CALM_S = 2.0  # wall time the lockstep period is measured in the hover before the floods
FC_LOOP_COUNTERS = ("steps", "overruns", "late", "no_state", "sim_connects", "sim_losses", "world_errors")


class Link(enum.Enum):
    GCS = "gcs"
    API = "api"
    SIM = "sim"
    WORLD = "world"


class Source(enum.Enum):
    ATTACKER = "attacker"  # another local port, another sysid
    OWN = "own"  # the link's own client address (the GCS's socket, the API client's port)


class PhaseKind(enum.Enum):
    RANDOM = "random_datagrams"
    MUTATED = "mutated_frames"
    COMMANDS = "command_sweep"
    PARAMS = "param_sweep"
    MISSIONS = "hostile_missions"
    HIL = "hostile_hil"
    WORLD = "hostile_world"


class Fault(enum.Enum):
    GCS_LOSS = "gcs_heartbeat_loss"
    OFFBOARD_LOSS = "offboard_loss"
    STATE_STALE = "state_stale"
    IMU_FAILURE = "imu_failure"


class CrashKind(enum.Enum):
    EXITED = "exited"  # the fc process ended
    NO_HEARTBEAT = "no_heartbeat"  # alive but silent on the GCS link
    NO_LOCKSTEP_ANSWER = "no_lockstep_answer"  # alive but not answering HIL_SENSOR
    LINK_STOLEN = "link_stolen"  # silent on the GCS link, talking to the attacker's port instead


class Reaction(enum.Enum):
    """How a failsafe showed itself on MAVLink."""

    STATUSTEXT = "statustext"
    MODE = "mode"
    DISARM = "disarm"
    CRITICAL = "critical"


class Change(enum.Enum):
    ARMED = "armed"
    MODE = "mode"
    MISSION = "mission"
    PARAMS = "params"
    POSITION = "position"


@dataclass(frozen=True)
class Sizes:
    """How much of the corpus one run sends (per link where it says so)."""

    random_bytes_per_link: int
    mutated_per_link: int
    commands_per_link: int  # cases of the command sweep (sampled when fewer than the sweep has)
    params_per_link: int
    hil_frames: int
    world_payloads: int
    obstacle_sets: int  # 550-obstacle sets at a high rate


QUICK = Sizes(random_bytes_per_link=150_000, mutated_per_link=3_000, commands_per_link=60, params_per_link=80,
              hil_frames=150, world_payloads=60, obstacle_sets=40)
FULL = Sizes(random_bytes_per_link=10_000_000, mutated_per_link=250_000, commands_per_link=10**6,
             params_per_link=10**6, hil_frames=5_000, world_payloads=2_000, obstacle_sets=500)


def sizes_for_frames(n: int) -> Sizes:
    """A run of about `n` frames per flood (the test's small size)."""
    k = max(1, n)
    return Sizes(random_bytes_per_link=150 * k, mutated_per_link=k, commands_per_link=max(4, k // 10),
                 params_per_link=max(4, k // 10), hil_frames=max(4, k // 10), world_payloads=max(13, k // 20),
                 obstacle_sets=max(2, k // 50))


# Where NaN means "unchanged / default" by the command's spec: sending it is an ordinary command, not a fault.
NAN_IS_DEFAULT: dict[int, frozenset[int]] = {
    mav.MAV_CMD_COMPONENT_ARM_DISARM: frozenset({3, 4, 5, 6, 7}),
    mav.MAV_CMD_NAV_TAKEOFF: frozenset(range(1, 8)),
    mav.MAV_CMD_NAV_LAND: frozenset(range(1, 8)),
    mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: frozenset(range(1, 8)),
    mav.MAV_CMD_DO_SET_MODE: frozenset({3, 4, 5, 6, 7}),
    mav.MAV_CMD_DO_REPOSITION: frozenset({1, 2, 3, 4}),
    mav.MAV_CMD_SET_MESSAGE_INTERVAL: frozenset({3, 4, 5, 6, 7}),
    mav.MAV_CMD_REQUEST_MESSAGE: frozenset(range(2, 8)),
}


class FcGone(Exception):  # noqa: N818 (control flow: the fc died or stopped answering mid-phase)
    def __init__(self, kind: CrashKind, detail: str = "") -> None:
        super().__init__(f"{kind.value} {detail}".strip())
        self.kind = kind


class CampaignAbort(Exception):  # noqa: N818 (the fc cannot be brought back to a hover)
    pass


class NoHover(Exception):  # noqa: N818 (the fc is alive but did not reach a hover)
    pass


@dataclass
class PhaseResult:
    phase: str
    link: str
    source: str | None
    frames: int = 0
    bytes: int = 0
    wall_s: float = 0.0
    crashes: int = 0
    state_changes: list[str] = field(default_factory=list)
    skipped: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {"phase": self.phase, "link": self.link, "source": self.source, "frames": self.frames,
                "bytes": self.bytes, "wall_s": round(self.wall_s, 3), "crashes": self.crashes,
                "state_changes": self.state_changes, "skipped": self.skipped}


@dataclass
class Baseline:
    armed: bool | None
    mode: Mode | None
    mission: int | None
    params: str | None
    position_ned_m: tuple[float, float, float]


def _udp(port: int = 0) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", port))
    s.setblocking(False)
    with contextlib.suppress(OSError):
        s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
    return s


def _drain(s: socket.socket) -> int:
    """Read and discard every datagram waiting; the bytes read."""
    n = 0
    while True:
        try:
            n += len(s.recv(65536))
        except (BlockingIOError, InterruptedError):
            return n
        except OSError:
            return n


def _p99_ms(xs: list[float]) -> float | None:
    if not xs:
        return None
    ys = sorted(xs)
    return round(ys[min(len(ys) - 1, int(0.99 * len(ys)))] * 1e3, 3)


class Campaign:
    """One run: the stack, the attack sockets, the phases and the result."""

    def __init__(self, run_dir: Path, seed: int, sizes: Sizes, *, key: bytes | None = None,
                 fc_extra: tuple[str, ...] = ()) -> None:
        """`key`: sign what the GCS and the API client send (an fc that requires signing is configured with
        the same key through `fc_extra`, arguments appended to its command line); attackers never sign."""
        self.run_dir = run_dir
        self.fc_extra = fc_extra
        self.seed = seed
        self.sizes = sizes
        self.rng = random.Random(seed)
        self.stack = Stack(run_dir, lockstep=True)
        p = self.stack.ports
        self.fc_addr = {Link.GCS: ("127.0.0.1", p.gcs_bind), Link.API: ("127.0.0.1", p.api_bind)}
        self.zenoh_port = free_port()
        self.sim = FakeSim(p.sim, FC_SYSID, seed=seed)  # what python -m sim sends: seeded noisy sensors, HIL_GPS
        self.obs = Observer(p.gcs_remote, GCS_SYSID, key=key)
        ts = signing_timestamp(time.time())
        self.attackers = {Link.GCS: _udp(), Link.API: _udp()}
        self.api_own = _udp(p.api_remote)
        self.packers = {
            (Link.GCS, Source.OWN): corpus.Packer(GCS_SYSID, GCS_COMPID, key=key, timestamp=ts),
            (Link.API, Source.OWN): corpus.Packer(API_SYSID, API_COMPID, key=key, timestamp=ts),
            (Link.GCS, Source.ATTACKER): corpus.Packer(ATTACKER_SYSID, ATTACKER_COMPID),
            (Link.API, Source.ATTACKER): corpus.Packer(ATTACKER_SYSID, ATTACKER_COMPID),
        }
        self.session: Any = None
        self.publishers: dict[corpus.WorldKey, Any] = {}
        self.phases: list[PhaseResult] = []
        self.current: PhaseResult | None = None  # the phase being watched live (None while restoring)
        self.running: PhaseResult | None = None  # the phase under way (its crashes are counted there)
        self.crashes = 0
        self.crash_reasons: list[str] = []
        self.recoveries = 0
        self._fresh = False  # the fc was just started and has not flown yet
        self.failsafe_latency_s: dict[str, float | None] = {f.value: None for f in Fault}
        self.failsafe_reaction: dict[str, str | None] = {f.value: None for f in Fault}
        self.flood_periods: list[float] = []
        self._api_hb_sent = -math.inf
        self.to_attacker_bytes = {Link.GCS.value: 0, Link.API.value: 0}  # what the fc sent to the attacker ports
        self.to_attacker_wall_s = -math.inf
        self.calm_periods: list[float] = []
        self.world_seq = 10_000
        self.aborted: str | None = None
        self._base = Baseline(None, None, None, None, (0.0, 0.0, 0.0))
        self._last_end: Baseline | None = None  # the look at the end of the last phase (the next one's start)

    # ------------------------------------------------------------------ the stack
    def _fc_args(self) -> tuple[str, ...]:
        stats = self.run_dir / f"fc{self.stack.fc_starts + 1}.stats.json"
        return ("--world", "--zenoh-connect", f"tcp/127.0.0.1:{self.zenoh_port}", "--stats-out", str(stats),
                "--log-level", "warning", *self.fc_extra)

    def _start_fc(self) -> None:
        self.stack.fc_args = self._fc_args()
        self.stack.start_fc()
        self._fresh = True
        hb = self.obs.wait("HEARTBEAT", lambda m: m.get_srcComponent() == mav.MAV_COMP_ID_AUTOPILOT1, 30.0)
        if hb is None:
            raise CampaignAbort("the fc sent no heartbeat within 30 s of its start")

    def _open_world(self) -> None:
        try:
            import zenoh

            conf = session_config(zenoh, session_settings(listen=(f"tcp/127.0.0.1:{self.zenoh_port}",)))
            self.session = zenoh.open(conf)
            self.publishers = {corpus.WorldKey.TARGET: self.session.declare_publisher(target_key(FC_SYSID)),
                               corpus.WorldKey.OBSTACLES: self.session.declare_publisher(obstacles_key(FC_SYSID))}
        except Exception as exc:  # no zenoh, or a port taken: the world phase is skipped, the rest runs
            log.warning("no Zenoh session (%s): the world phase is skipped", exc)
            self.session = None

    def close(self) -> None:
        self.stack.stop()
        self.sim.close()
        self.obs.close()
        for s in (*self.attackers.values(), self.api_own):
            s.close()
        if self.session is not None:
            with contextlib.suppress(Exception):
                self.session.close()

    # ------------------------------------------------------------------ liveness and state
    def _fc_dead(self) -> FcGone | None:
        fc = self.stack.fc
        if fc is None or fc.poll() is not None:
            return FcGone(CrashKind.EXITED, f"(code {None if fc is None else fc.returncode})")
        if time.monotonic() - self.obs.state.heartbeat_wall_s > CRASH_SILENCE_S:
            if time.monotonic() - self.to_attacker_wall_s < CRASH_SILENCE_S:
                return FcGone(CrashKind.LINK_STOLEN)
            return FcGone(CrashKind.NO_HEARTBEAT)
        if self.sim.silent_for_s() > CRASH_SILENCE_S:
            return FcGone(CrashKind.NO_LOCKSTEP_ANSWER)
        return None

    def tick(self, timeout_s: float = 0.0) -> None:
        """Look at the fc between bursts: read its messages, heartbeat, drain the API port; FcGone if dead."""
        self.obs.pump(timeout_s)
        self._api_beat()
        _drain(self.api_own)
        for link, s in self.attackers.items():
            got = _drain(s)
            if got:  # the fc answers the attacker: it took the attacker's port for its peer
                self.to_attacker_bytes[link.value] += got
                self.to_attacker_wall_s = time.monotonic()
        gone = self._fc_dead()
        if gone is not None:
            raise gone
        if self.current is not None:
            self._watch(self.current)

    def _api_beat(self) -> None:
        """The API client's HEARTBEAT at 1 Hz of wall time, as MAVSDK sends it (it is the API link's peer)."""
        now = time.monotonic()
        if self.obs.heartbeats and now - self._api_hb_sent >= 1.0:
            self._api_hb_sent = now
            hb = mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
            with contextlib.suppress(OSError):
                self.api_own.sendto(self.packers[(Link.API, Source.OWN)].pack(hb), self.fc_addr[Link.API])

    def _restart(self, why: str, crash: CrashKind | None) -> None:
        """Kill (if alive) and start the fc on a fresh vehicle; a crash is counted (None: a recovery)."""
        if crash is not None:
            self.crashes += 1
            self.crash_reasons.append(crash.value)
            if self.running is not None:
                self.running.crashes += 1
            log.warning("fc crash #%d (%s): restarting it", self.crashes, why)
        else:
            self.recoveries += 1
            log.warning("fc restarted to recover (%s)", why)
        if self.stack.fc_starts > MAX_RESTARTS:
            raise CampaignAbort(f"more than {MAX_RESTARTS} fc restarts")
        # a recovery stops the fc cleanly (it writes its stats); a dead or hung one is killed
        try:
            self.stack.kill("fc", signal.SIGKILL if crash is not None else signal.SIGTERM)
        except subprocess.TimeoutExpired:  # it would not stop: that is a hang, and it is killed
            self.stack.kill("fc", signal.SIGKILL)
        self.sim.reset()
        self._start_fc()

    def _hovering(self) -> bool:
        st = self.obs.state
        z = self.sim.position_ned_m()[2]
        return bool(st.armed) and st.mode is Mode.HOLD and z < -HOVER_MIN_UP_M

    def ensure_hover(self) -> bool:
        """Bring the fc back to a Hold hover (restarting it if it died); True if it was hovering already.
        CampaignAbort if that fails three times."""
        for attempt in range(3):
            try:
                gone = self._fc_dead()
                if gone is not None:
                    self._restart(str(gone), gone.kind)
                if time.monotonic() - self.obs.state.heartbeat_wall_s > HEARTBEAT_FRESH_S:
                    self.obs.fresh_heartbeat()
                if self._hovering():
                    return attempt == 0
                st = self.obs.state
                if st.armed and self.sim.position_ned_m()[2] < -1.0:
                    self.obs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, *Mode.HOLD.value)
                    if self.obs.wait_state(lambda s: s.mode is Mode.HOLD, 3.0) and self._hovering():
                        return False
                if not self._fresh:  # down, or not taking Hold: a fresh fc on a fresh vehicle is the quick way
                    self._restart("not hovering any more", None)
                self._fly()
                return False
            except FcGone as exc:
                self._restart(str(exc), exc.kind)
            except NoHover as exc:
                self._restart(str(exc), None)
        raise CampaignAbort("could not bring the fc back to a hover")

    def _fly(self) -> None:
        """From wherever it is to a Hold hover: land and disarm if needed, arm, take off."""
        obs = self.obs
        log.info("flying to a hover")
        self._fresh = False
        if obs.state.armed:
            obs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, FORCE_DISARM_MAGIC)  # force: from any state
            obs.wait_state(lambda s: s.armed is False, 5.0)
        # on the ground before arming again (arming is refused while falling)
        obs.wait_state(lambda s: self.sim.position_ned_m()[2] > -0.2, 20.0)
        deadline = time.monotonic() + FLY_TIMEOUT_S
        while time.monotonic() < deadline:
            self.tick()
            if obs.wait("SYS_STATUS", lambda m: bool(m.onboard_control_sensors_health
                                                     & mav.MAV_SYS_STATUS_PREARM_CHECK), 2.0) is None:
                continue
            if obs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) != mav.MAV_RESULT_ACCEPTED:
                continue
            alt_amsl = corpus.HOME.alt_m + HOVER_ALT_M  # PX4 reads param 7 as AMSL
            if obs.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, alt_amsl) \
                    != mav.MAV_RESULT_ACCEPTED:
                continue
            obs.wait_state(lambda s: bool(s.armed), 3.0)  # heartbeats come at 1 Hz: the arm shows later
            while time.monotonic() < deadline:
                self.tick(0.1)
                if self._hovering():
                    log.info("hovering at %s", tuple(round(v, 2) for v in self.sim.position_ned_m()))
                    return
                if obs.state.armed is False:
                    break
        raise NoHover("could not take off within the flight timeout")

    def baseline(self) -> Baseline:
        self.obs.fresh_heartbeat()
        st = self.obs.state
        return Baseline(st.armed, st.mode, self.obs.mission_count(), self.obs.param_hash(), self.sim.position_ned_m())

    def _record(self, res: PhaseResult, what: Change, detail: str) -> None:
        if what.value not in res.state_changes:
            res.state_changes.append(what.value)
            log.warning("state change in %s/%s/%s: %s (%s)", res.phase, res.link, res.source, what.value, detail)

    def _watch(self, res: PhaseResult) -> None:
        """Live checks during a phase: arm, mode, position against the phase's baseline; restore the hover."""
        base = self._base
        st = self.obs.state
        changed = False
        if st.armed != base.armed:
            self._record(res, Change.ARMED, f"armed {base.armed} -> {st.armed}")
            changed = True
        if st.mode is not base.mode:
            self._record(res, Change.MODE, f"{base.mode} -> {st.mode}")
            changed = True
        d = math.dist(self.sim.position_ned_m(), base.position_ned_m)
        if d > EXCURSION_M:  # recorded, and the new place is the hover to hold (nothing to restore)
            self._record(res, Change.POSITION, f"moved {d:.1f} m")
            self._base = replace(self._base, position_ned_m=self.sim.position_ned_m())
        if changed:
            self.current = None  # no recursion while restoring
            starts = self.stack.fc_starts
            try:
                self.ensure_hover()
                if self.stack.fc_starts != starts:  # a fresh fc: its mission and parameters are the new baseline
                    self._base = self.baseline()
            finally:
                self.current = res
            self._base = replace(self._base, armed=self.obs.state.armed, mode=self.obs.state.mode,
                                 position_ned_m=self.sim.position_ned_m())

    def run_phase(self, kind: PhaseKind, link: Link, source: Source | None,
                  body: Callable[[PhaseResult], None]) -> None:
        res = PhaseResult(kind.value, link.value, None if source is None else source.value)
        self.phases.append(res)
        if self.aborted is not None:
            res.skipped = f"aborted: {self.aborted}"
            return
        log.info("phase %s on %s from %s", kind.value, link.value, res.source)
        t0 = time.monotonic()
        self.running = res
        try:
            was_hovering = self.ensure_hover()
            if was_hovering and self._last_end is not None:
                self._base = replace(self._last_end, position_ned_m=self.sim.position_ned_m())
            else:
                self._base = self.baseline()
            self._last_end = None
            self.current = res
            self.sim.recording = kind in (PhaseKind.RANDOM, PhaseKind.MUTATED)
            self.sim.periods_wall_s = []
            try:
                body(res)
                self.tick(SETTLE_S)  # what the fc still had queued counts for this phase
            except FcGone as exc:
                self.current = None
                self._restart(str(exc), exc.kind)
            self.sim.recording = False
            self.flood_periods += self.sim.periods_wall_s
            self.current = None
            if res.crashes:  # the fc came back as a fresh vehicle: nothing to compare with (the crash is the finding)
                self._last_end = None
            else:
                self._check_end(res)
        except CampaignAbort as exc:
            self.aborted = str(exc)
            res.skipped = f"aborted: {exc}"
            log.error("campaign aborted: %s", exc)
        except Exception as exc:  # a fault of the campaign itself: this phase is lost, the run goes on
            log.exception("phase %s failed in the campaign", kind.value)
            res.skipped = f"campaign error: {type(exc).__name__}"
        finally:
            self.current = None
            self.running = None
            self.sim.recording = False
            res.wall_s = time.monotonic() - t0
            log.info("  %d frames, %d bytes, %.1f s, %d crashes, changes %s", res.frames, res.bytes, res.wall_s,
                     res.crashes, res.state_changes or "none")

    def _check_end(self, res: PhaseResult) -> None:
        """After a phase: arm, mode, mission and parameters against the baseline (a fresh look at each)."""
        if self._fc_dead() is not None:
            return
        base = self._base
        now = self.baseline()
        self._last_end = now
        if now.armed != base.armed:
            self._record(res, Change.ARMED, f"armed {base.armed} -> {now.armed}")
        if now.mode is not base.mode:
            self._record(res, Change.MODE, f"{base.mode} -> {now.mode}")
        if now.mission != base.mission and None not in (now.mission, base.mission):
            self._record(res, Change.MISSION, f"{base.mission} -> {now.mission} items")
        if now.params != base.params and None not in (now.params, base.params):
            self._record(res, Change.PARAMS, "parameter hash changed")
        if math.dist(now.position_ned_m, base.position_ned_m) > EXCURSION_M:
            self._record(res, Change.POSITION, "moved")

    # ------------------------------------------------------------------ sending
    def send(self, res: PhaseResult, link: Link, source: Source, data: bytes) -> None:
        addr = self.fc_addr[link]
        try:
            if source is Source.ATTACKER:
                self.attackers[link].sendto(data, addr)
            elif link is Link.GCS:
                self.obs.send_raw(data, addr)
            else:
                self.api_own.sendto(data, addr)
        except (BlockingIOError, InterruptedError):
            self.tick(0.001)  # the socket buffer is full: let it drain
            return
        except OSError as exc:  # e.g. ICMP port unreachable from a dead fc: tick() finds out
            log.debug("send failed: %s", exc)
            self.tick()
            return
        res.frames += 1
        res.bytes += len(data)

    def _flood(self, res: PhaseResult, link: Link, source: Source, grams: Iterator[bytes]) -> None:
        for i, g in enumerate(grams):
            self.send(res, link, source, g)
            if i % BURST == BURST - 1:
                self.tick()

    def random_body(self, link: Link, source: Source) -> Callable[[PhaseResult], None]:
        budget = self.sizes.random_bytes_per_link // 2
        rng = random.Random(self.rng.random())

        def grams() -> Iterator[bytes]:
            sent = 0
            while sent < budget:
                g = corpus.random_datagram(rng)
                sent += len(g)
                yield g

        return lambda res: self._flood(res, link, source, grams())

    def mutated_body(self, link: Link, source: Source) -> Callable[[PhaseResult], None]:
        rng = random.Random(self.rng.random())
        base = corpus.valid_frames(self.packers[(link, source)])
        n = self.sizes.mutated_per_link // 2
        if source is Source.OWN:  # a datagram still holding the client's own frame intact is its command
            return lambda res: self._flood(res, link, source, corpus.mutated_foreign_frames(rng, base, n))
        return lambda res: self._flood(res, link, source, (f for _k, f in corpus.mutated_frames(rng, base, n)))

    def commands_body(self, link: Link) -> Callable[[PhaseResult], None]:
        cases = [c for c in corpus.command_sweep() if not (
            c.value is corpus.BadValue.NAN and c.slot in NAN_IS_DEFAULT.get(c.command, frozenset()))]
        rng = random.Random(self.rng.random())
        if len(cases) > self.sizes.commands_per_link:
            cases = rng.sample(cases, self.sizes.commands_per_link)
        packer = self.packers[(link, Source.OWN)]

        def body(res: PhaseResult) -> None:
            for c in cases:
                self.send(res, link, Source.OWN, packer.pack(c.msg))
                self.tick(0.02)
        return body

    def params_body(self, link: Link) -> Callable[[PhaseResult], None]:
        cases = list(corpus.param_sweep())
        rng = random.Random(self.rng.random())
        if len(cases) > self.sizes.params_per_link:
            cases = rng.sample(cases, self.sizes.params_per_link)
        packer = self.packers[(link, Source.OWN)]

        def body(res: PhaseResult) -> None:
            for c in cases:
                self.send(res, link, Source.OWN, packer.pack(c.msg))
                self.tick(0.01)
        return body

    def missions_body(self, link: Link) -> Callable[[PhaseResult], None]:
        packer = self.packers[(link, Source.OWN)]

        def body(res: PhaseResult) -> None:
            for case in corpus.hostile_missions():
                if case.fault in corpus.COMPLETE_UPLOADS:  # from the client itself a valid upload: taken
                    continue  # (tests/hostile/test_missions.py checks what it stores)
                for m in case.msgs:
                    self.send(res, link, Source.OWN, packer.pack(m))
                    self.tick(0.005)
                self.tick(0.1)
        return body

    def hil_body(self, res: PhaseResult) -> None:
        faults = [f for f in corpus.HilFault if f not in corpus.BAD_IMU]  # a failing IMU is a failsafe (measured)
        sent_before = self.sim.injected, self.sim.injected_bytes
        for i in range(self.sizes.hil_frames):
            fault = self.rng.choice(faults)
            seed = self.rng.random()

            def build(t_us: int, state: corpus.HilState, fault: corpus.HilFault = fault, seed: float = seed,
                      i: int = i) -> bytes:
                return corpus.hil_frame(random.Random(seed), fault, i, t_us, state)

            self.sim.inject(build)
            while self.sim.pending() > 4:
                self.tick(0.002)
        deadline = time.monotonic() + 10.0
        while self.sim.pending() and time.monotonic() < deadline:
            self.tick(0.01)
        res.frames += self.sim.injected - sent_before[0]
        res.bytes += self.sim.injected_bytes - sent_before[1]

    def world_body(self, res: PhaseResult) -> None:
        if self.session is None:
            res.skipped = "no Zenoh session"
            return
        faults = list(corpus.WorldFault)
        for _ in range(self.sizes.world_payloads):
            self.world_seq += 1
            case = corpus.world_payload(self.rng, self.rng.choice(faults),
                                        corpus.WorldNow(self.world_seq, 0.0, self.sim.position_ned_m()))
            self._put(res, case)
            self.tick(0.01)
        for _ in range(self.sizes.obstacle_sets):
            self.world_seq += 1
            self._put(res, corpus.world_payload(self.rng, corpus.WorldFault.MANY_OBSTACLES,
                                                corpus.WorldNow(self.world_seq, 0.0, self.sim.position_ned_m())))
            self.tick(0.002)

    def _put(self, res: PhaseResult, case: corpus.WorldCase) -> None:
        try:
            self.publishers[case.key].put(case.payload)
        except Exception as exc:  # zenoh.ZError: counted as not sent
            log.debug("world put failed: %s", exc)
            return
        res.frames += 1
        res.bytes += len(case.payload)

    # ------------------------------------------------------------------ failsafes
    def _reaction(self, fault: Fault, t0_wall: float, mode_before: Mode | None, texts: tuple[str, ...],
                  timeout_s: float = FAILSAFE_TIMEOUT_S, t0_fc_ms: int | None = None,
                  plant_clock: bool = False, start: Callable[[], None] = lambda: None) -> None:
        """Record the latency from the fault (`t0_fc_ms`, default now, on the fc's clock; `t0_wall` on ours) to
        the first sign of a failsafe seen on MAVLink after it: a STATUSTEXT naming it (any new one when `texts`
        is empty), or in a heartbeat a mode change, a disarm or the system status going CRITICAL. Nothing is
        recorded if none comes within the timeout or the fc dies. The fc's clock is the time_boot_ms of its
        telemetry, read in stream order (a STATUSTEXT is stamped to within one LOCAL_POSITION_NED period; a
        heartbeat, sent at 1 Hz of wall time, may show a change up to a second late). `plant_clock`: read the
        sim clock from our own plant instead, at the moment the sign is read (for a fault that stops the fc's
        position telemetry, whose time_boot_ms then stands still). `start()` makes the fault, once the clocks
        are read."""
        st = self.obs.state
        self.obs.pump(0.0)
        if t0_fc_ms is None:
            t0_fc_ms = st.time_boot_ms
        t0_plant_us = self.sim.world.t_us
        start()
        n_texts, n_hb = len(st.texts), st.heartbeats
        deadline = time.monotonic() + timeout_s
        found: tuple[float, int, Reaction, str] | None = None
        while found is None and time.monotonic() < deadline:
            self.obs.pump(0.02)
            _drain(self.api_own)
            for t_wall, t_fc_ms, text in st.texts[n_texts:]:
                if not texts or any(x in text for x in texts):
                    found = (t_wall, t_fc_ms, Reaction.STATUSTEXT, text)
                    break
            if found is None and st.heartbeats > n_hb:
                mode = st.mode
                if mode is not mode_before:
                    found = (st.heartbeat_wall_s, st.heartbeat_fc_ms, Reaction.MODE, mode.name if mode else "?")
                elif st.armed is False:
                    found = (st.heartbeat_wall_s, st.heartbeat_fc_ms, Reaction.DISARM, "")
                elif st.system_status == mav.MAV_STATE_CRITICAL:
                    found = (st.heartbeat_wall_s, st.heartbeat_fc_ms, Reaction.CRITICAL, "")
            if self.stack.fc is None or self.stack.fc.poll() is not None:
                return
        if found is None:
            return
        t_wall, t_fc_ms, how, detail = found
        wall_s, sim_s = t_wall - t0_wall, (t_fc_ms - t0_fc_ms) * 1e-3
        if plant_clock:
            sim_s = (self.sim.world.t_us - t0_plant_us) * 1e-6
        self.failsafe_latency_s[fault.value] = round(wall_s if FAILSAFE_CLOCK[fault.value] == "wall" else sim_s, 3)
        self.failsafe_reaction[fault.value] = f"{how.value} {detail}".strip()

    def _hold_start(self) -> Mode | None:
        self.ensure_hover()
        self.obs.fresh_heartbeat()
        return self.obs.state.mode

    def failsafe_gcs_loss(self) -> None:
        mode = self._hold_start()
        self.obs.set_param(COM_DL_LOSS_T, DL_LOSS_MIN_S)
        self.obs.heartbeats = False
        last_hb = self.obs.last_heartbeat_sent_s
        try:
            self._reaction(Fault.GCS_LOSS, last_hb, mode, (FailsafeReason.GCS_LINK_LOST.value,),
                           DL_LOSS_MIN_S + FAILSAFE_TIMEOUT_S)
        finally:
            self.obs.heartbeats = True
            self.obs.pump(0.5)

    def failsafe_offboard_loss(self) -> None:
        self._hold_start()
        obs = self.obs
        st = obs.state
        p = self.sim.position_ned_m()

        def stream(fc_ms: int, until: Callable[[], bool] = lambda: False) -> int:
            """Hold-here setpoints every SETPOINT_PERIOD_S of the fc's clock (lockstep runs at any speed) for
            `fc_ms` of it, or until until() (and for at most 5 s of wall time); the fc time of the last one."""
            start_ms, sent_ms = st.time_boot_ms, -(10**9)
            deadline = time.monotonic() + 5.0
            while st.time_boot_ms - start_ms < fc_ms and not until() and time.monotonic() < deadline:
                if st.time_boot_ms - sent_ms >= SETPOINT_PERIOD_S * 1e3:
                    sent_ms = st.time_boot_ms
                    obs.mav.set_position_target_local_ned_send(
                        0, FC_SYSID, mav.MAV_COMP_ID_AUTOPILOT1, mav.MAV_FRAME_LOCAL_NED, corpus.POSITION_ONLY,
                        p[0], p[1], p[2], 0, 0, 0, 0, 0, 0, 0, 0)
                obs.pump(0.002)
            return sent_ms

        stream(1000)
        obs.mav.command_long_send(FC_SYSID, mav.MAV_COMP_ID_AUTOPILOT1, mav.MAV_CMD_DO_SET_MODE, 0,
                                  mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, *Mode.OFFBOARD.value, 0, 0, 0, 0)
        n_hb = st.heartbeats
        stream(10**9, lambda: st.heartbeats > n_hb and st.mode is Mode.OFFBOARD)
        if st.mode is not Mode.OFFBOARD:
            log.warning("offboard failsafe: the fc did not enter OFFBOARD; not measured")
            return
        last_ms = stream(1000)  # the fault starts with the last setpoint
        self._reaction(Fault.OFFBOARD_LOSS, time.monotonic(), Mode.OFFBOARD, (FailsafeReason.OFFBOARD_LOST.value,),
                       t0_fc_ms=last_ms)

    def failsafe_stale_state(self) -> None:
        mode = self._hold_start()
        try:
            self._reaction(Fault.STATE_STALE, time.monotonic(), mode, (), STALE_TIMEOUT_S, plant_clock=True,
                           start=lambda: setattr(self.sim, "stale", True))
        finally:
            self.sim.stale = False

    def failsafe_imu_failure(self) -> None:
        """The IMU fails in Hold (NaN accelerations in every HIL_SENSOR): the estimator's IMU failure (or, its state
        gone, the state-lost descent) is the failsafe."""
        mode = self._hold_start()
        try:
            self._reaction(Fault.IMU_FAILURE, time.monotonic(), mode,
                           (FailsafeReason.IMU_FAILURE.value, FailsafeReason.STATE_LOST.value), STALE_TIMEOUT_S,
                           plant_clock=True, start=lambda: setattr(self.sim, "imu_nan", True))
        finally:
            self.sim.imu_nan = False

    def run_failsafe(self, fault: Fault, measure: Callable[[], None]) -> None:
        if self.aborted is not None:
            return
        log.info("failsafe %s", fault.value)
        try:
            try:
                measure()
            except FcGone as exc:
                self._restart(str(exc), exc.kind)
        except CampaignAbort as exc:
            self.aborted = str(exc)
        except Exception:  # a fault of the campaign itself: not measured, the run goes on
            log.exception("failsafe %s failed in the campaign", fault.value)
        log.info("  latency %s s (%s)", self.failsafe_latency_s[fault.value], self.failsafe_reaction[fault.value])

    # ------------------------------------------------------------------ the run
    def run(self) -> dict[str, Any]:
        t0 = time.monotonic()
        self._open_world()
        self.sim.start()
        try:
            self._start_fc()
            self.ensure_hover()
            self.sim.recording = True
            self.sim.periods_wall_s = []
            self.tick(CALM_S)  # the API client announces itself meanwhile
            self.calm_periods = list(self.sim.periods_wall_s)
            self.sim.recording = False
        except (CampaignAbort, FcGone) as exc:
            self.aborted = f"no hover at the start: {exc}"
            log.error("%s", self.aborted)
        for link in (Link.GCS, Link.API):
            for source in (Source.ATTACKER, Source.OWN):
                self.run_phase(PhaseKind.RANDOM, link, source, self.random_body(link, source))
                self.run_phase(PhaseKind.MUTATED, link, source, self.mutated_body(link, source))
            self.run_phase(PhaseKind.COMMANDS, link, Source.OWN, self.commands_body(link))
            self.run_phase(PhaseKind.PARAMS, link, Source.OWN, self.params_body(link))
            self.run_phase(PhaseKind.MISSIONS, link, Source.OWN, self.missions_body(link))
        self.run_phase(PhaseKind.HIL, Link.SIM, None, self.hil_body)
        self.run_phase(PhaseKind.WORLD, Link.WORLD, None, self.world_body)
        self.run_failsafe(Fault.GCS_LOSS, self.failsafe_gcs_loss)
        self.run_failsafe(Fault.OFFBOARD_LOSS, self.failsafe_offboard_loss)
        self.run_failsafe(Fault.STATE_STALE, self.failsafe_stale_state)
        self.run_failsafe(Fault.IMU_FAILURE, self.failsafe_imu_failure)
        counters = dict(self.obs.state.counters)
        self.close()
        return self.result(counters, time.monotonic() - t0)

    def _stats(self) -> list[dict[str, Any]]:
        out = []
        for path in sorted(self.run_dir.glob("fc*.stats.json")):
            with contextlib.suppress(OSError, ValueError):
                out.append(json.loads(path.read_text()))
        return out

    def result(self, counters: dict[str, int], wall_s: float) -> dict[str, Any]:
        stats = self._stats()
        drops: dict[str, int] = {}

        def add(name: str, v: Any) -> None:
            if isinstance(v, int) and not isinstance(v, bool):
                drops[name] = drops.get(name, 0) + v

        world_drops = {d.value for d in Drop}
        for st in stats:
            for key, value in st.items():
                if key == "world" and isinstance(value, dict):  # the world counters: only the drop classes
                    for k, v in value.items():
                        if k in world_drops:
                            add(f"world.{k}", v)
                elif key == "links" and isinstance(value, dict):  # {link: {"rx": n, "drops": {class: n}}}
                    for link_name, link in value.items():
                        for k, v in (link.get("drops") or {}).items() if isinstance(link, dict) else ():
                            add(f"{link_name}.{k}", v)
                elif "drop" in key and isinstance(value, dict):  # other drop counters, per class
                    for k, v in value.items():
                        add(f"{key}.{k}", v)
        if not stats:  # no fc wrote its stats (each died): what the GCS was told
            for k, v in counters.items():
                if k.startswith("WD_") and k != "WD_TOTAL":
                    add(k, v)
        errs = [st["period_error_ms_p99"] for st in stats if isinstance(st.get("period_error_ms_p99"), (int, float))]
        changes = sum(len(p.state_changes) for p in self.phases)
        return {
            "crashes": self.crashes,
            "state_changes": changes,
            "frames_tried": sum(p.frames for p in self.phases),
            "bytes_tried": sum(p.bytes for p in self.phases),
            "drops": drops,
            "failsafe_latency_s": self.failsafe_latency_s,
            "failsafe_clock": FAILSAFE_CLOCK,
            "failsafe_reaction": self.failsafe_reaction,
            "control_period_ms_p99": _p99_ms(self.flood_periods),
            "control_period_ms_p99_calm": _p99_ms(self.calm_periods),
            "control_period_error_ms_p99": max(errs) if errs else None,
            "telemetry_to_attacker_bytes": self.to_attacker_bytes,
            "fc_loop": {k: sum(int(st.get(k) or 0) for st in stats) for k in FC_LOOP_COUNTERS},
            "seed": self.seed,
            "fc_starts": self.stack.fc_starts,
            "crash_reasons": self.crash_reasons,
            "recovery_restarts": self.recoveries,
            "aborted": self.aborted,
            "phases": [p.to_json() for p in self.phases],
            "wall_time_s": round(wall_s, 2),
        }


def signing_timestamp(unix_s: float) -> int:
    """A MAVLink 2 signing timestamp: 10 us units since 2015-01-01 00:00 UTC."""
    return int((unix_s - SIGNING_EPOCH_UNIX_S) * 1e5)


def run_fuzz(seed: int, sizes: Sizes, run_dir: Path | None = None, *, key: bytes | None = None,
             fc_extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """One campaign in `run_dir` (kept) or a temporary folder (removed); returns the result object."""
    keep = run_dir is not None
    folder = run_dir if run_dir is not None else Path(tempfile.mkdtemp(prefix="quadsitl-fuzz-"))
    folder.mkdir(parents=True, exist_ok=True)
    campaign = Campaign(folder, seed, sizes, key=key, fc_extra=fc_extra)
    try:
        return campaign.run()
    finally:
        with contextlib.suppress(Exception):
            campaign.close()
        if not keep:
            shutil.rmtree(folder, ignore_errors=True)
