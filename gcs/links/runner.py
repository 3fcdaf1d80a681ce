"""The gcs mission runner: flies one mission through a MAVLink fc (gcs.procedure) while streaming its world. I/O shell.

The mission clock is the fc's clock (telemetry `time_boot_ms`, sim time in SITL) minus the fc time at the
start; the world goes out every 20 ms of it. The sequence, clock and judging rules are in gcs/README.md.
"""

from __future__ import annotations

import enum
import json
import logging
import math
import signal
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fc.contracts.estimate_error import EstimateError
from fc.contracts.mav import mav
from fc.contracts.mission_file import Mission
from fc.contracts.modes import CommandResult, LandedState, Mode
from fc.contracts.names import ESTIMATOR_PARAM, ESTIMATORS
from fc.contracts.param_wire import TAKEOFF_TOL, ParamError, decode_value, f32
from fc.contracts.referee_codec import decode_report, referee_key
from fc.contracts.types import Quat, Vec3
from fc.contracts.world_codec import undeclare_all
from gcs.judge import Judge, tilt_deg
from gcs.links.mav_link import MavClient
from gcs.links.world_publisher import WorldPublisher
from gcs.params import MissionParamError, mission_params
from gcs.procedure import Action, FlightProcedure, Observation, Phase, Plan
from gcs.track import Track
from gcs.world_script import WorldScript

log = logging.getLogger("gcs")

PUBLISH_PERIOD_S = 0.02  # world stream: 50 Hz of the mission clock
HEARTBEAT_WALL_S = 1.0
FC_SILENCE_WALL_S = 5.0  # no message from the fc for this long (wall): the link is lost
LAND_TIMEOUT_WALL_S = 120.0
PREARM_TIMEOUT_WALL_S = 30.0
TAKEOFF_TIMEOUT_WALL_S = 120.0
_MODE_NAMES = {m.custom_mode: m.name for m in Mode}
_LANDED = (LandedState.UNDEFINED, LandedState.ON_GROUND)  # landed, or the fc does not say
_WAITING_FOR = {Phase.GROUND: "the fc's pre-arm checks (health)", Phase.CLIMB: "the takeoff height",
                Phase.MISSION: "the end of the mission", Phase.LANDING: "the landing and disarm"}


class RefereeUse(enum.Enum):
    """Whether the mission is judged from the sim referee's truth."""

    REQUIRED = "required"  # no report within referee_timeout_s: the mission is not flown
    AUTO = "auto"  # fall back to the fc's telemetry, with a warning
    OFF = "off"  # judge from the fc's telemetry


class GcsError(Exception):
    """A one-line reason the mission could not be flown (unreachable fc, refused command, ...)."""


@dataclass
class Options:
    """How the runner talks to the stack."""

    vehicle: int = 1  # MAVLink system id = Zenoh vehicle number
    connect_timeout_s: float = 30.0  # wall time for the first heartbeat
    referee: RefereeUse = RefereeUse.AUTO
    referee_timeout_s: float = 10.0
    subscriber_timeout_s: float = 15.0
    progress_wall_s: float = 2.0
    controller: str | None = None  # overrides the mission's


def _result_name(result: int) -> str:
    """MAV_RESULT's name without its prefix (DENIED, ...), or the number if the dialect does not know it."""
    entry = mav.enums["MAV_RESULT"].get(result)
    return str(result) if entry is None else entry.name.removeprefix("MAV_RESULT_")


def default_run_dir(mission_name: str, instance: int) -> Path:
    """runs/<mission>-<UTC time>-i<N>: one folder per flight."""
    return Path("runs") / f"{mission_name}-{time.strftime('%Y%m%d-%H%M%S', time.gmtime())}-i{instance}"


class MissionRunner:
    """One mission flown through `client` (MAVLink) with the world published on `session` (Zenoh)."""

    def __init__(self, mission: Mission, client: MavClient, session: Any, opts: Options) -> None:
        self.mission = mission
        self.client = client
        self.opts = opts
        self.script = WorldScript(mission)
        self.judge = Judge.for_mission(mission)
        self.track = Track()
        self.publisher = WorldPublisher(session, vehicle=opts.vehicle)
        self._referee_sub: Any = None
        if opts.referee is not RefereeUse.OFF:
            import zenoh

            self._referee_sub = session.declare_subscriber(referee_key(opts.vehicle), zenoh.handlers.RingChannel(8192))
        self.referee_seen = False
        self.referee_bad = 0
        self.t_fc_s: float | None = None  # latest fc time from telemetry [s]
        self.t_start_fc_s: float | None = None
        self.t_end_fc_s: float | None = None
        self.streaming = False
        self._next_pub_fc_s = 0.0
        self.p_ned_m: Vec3 | None = None
        self.custom_mode = 0
        self.armed = False
        self.armable = False
        self.landed_state = 0
        self.statustext = ""
        self.world_drops: dict[str, int] = {}
        self._last_fc_wall = time.monotonic()
        self._hb_due = 0.0
        self._progress_due = time.monotonic() + opts.progress_wall_s
        self._last_clearance: tuple[float, str | None] | None = None
        self._result_at_end: dict[str, Any] = {}  # the result at the end of the mission clock (before landing)
        self.wall0 = time.perf_counter()
        self.estimator: str | None = None  # what the fc flies on (its EKF2_EN), read after the mission parameters
        self.v_ned_m_s: Vec3 | None = None
        self._est_track: deque[tuple[float, Vec3, Vec3]] = deque(maxlen=64)  # (fc time, p, v) of LOCAL_POSITION_NED
        self._att_track: deque[tuple[float, Quat]] = deque(maxlen=64)  # (fc time, q) of ATTITUDE_QUATERNION
        self._truth_prev: tuple[float, Vec3] | None = None  # the referee's previous (t1, true p)
        self.pos_error = EstimateError()  # the fc's position / velocity against the referee's truth

    # ------------------------------------------------------------------ telemetry
    @property
    def t_mission_s(self) -> float:
        if self.t_fc_s is None or self.t_start_fc_s is None:
            return 0.0
        return self.t_fc_s - self.t_start_fc_s

    @property
    def mode_name(self) -> str:
        return _MODE_NAMES.get(self.custom_mode, f"custom_mode {self.custom_mode:#x}")

    def on_message(self, msg: Any) -> None:
        """Every message from our fc: the clock, the state we show, the world we publish."""
        self._last_fc_wall = time.monotonic()
        t = msg.get_type()
        if t == "HEARTBEAT":
            if msg.get_srcComponent() == mav.MAV_COMP_ID_AUTOPILOT1:
                self.custom_mode = msg.custom_mode
                self.armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
        elif t == "LOCAL_POSITION_NED":
            self.p_ned_m = (msg.x, msg.y, msg.z)
            self.v_ned_m_s = (msg.vx, msg.vy, msg.vz)
            self._est_track.append((msg.time_boot_ms * 1e-3, self.p_ned_m, self.v_ned_m_s))
            self._clock(msg.time_boot_ms * 1e-3)
            if not self.referee_seen and self.t_start_fc_s is not None and self.t_fc_s is not None:
                self._judge_from_telemetry(self.p_ned_m)
        elif t == "ATTITUDE_QUATERNION":
            self._att_track.append((msg.time_boot_ms * 1e-3, (msg.q1, msg.q2, msg.q3, msg.q4)))
        elif t == "ATTITUDE":
            self._clock(msg.time_boot_ms * 1e-3)
            if not self.referee_seen and self._in_window(self.t_fc_s):
                self.judge.attitude(tilt_deg(msg.roll, msg.pitch), 0, 0)
        elif t == "SYS_STATUS":
            self.armable = bool(msg.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK)
        elif t == "EXTENDED_SYS_STATE":
            self.landed_state = msg.landed_state
        elif t == "STATUSTEXT":
            self.statustext = msg.text
            (log.warning if msg.severity <= 4 else log.info)("fc: %s", msg.text)
        elif t == "NAMED_VALUE_INT" and msg.name.startswith("WD_"):
            if self.world_drops.get(msg.name) != msg.value:
                self.world_drops[msg.name] = msg.value
                if msg.value:
                    log.warning("fc world link: %s = %d", msg.name, msg.value)

    def _in_window(self, t_fc: float | None) -> bool:
        return (t_fc is not None and self.t_start_fc_s is not None and t_fc >= self.t_start_fc_s
                and (self.t_end_fc_s is None or t_fc <= self.t_end_fc_s))

    def _clock(self, t_fc: float) -> None:
        if self.t_fc_s is not None and t_fc <= self.t_fc_s:
            return
        self.t_fc_s = t_fc
        if self.streaming and t_fc >= self._next_pub_fc_s:
            nxt = self._next_pub_fc_s + PUBLISH_PERIOD_S
            self._next_pub_fc_s = nxt if nxt > t_fc else t_fc + PUBLISH_PERIOD_S  # after a gap: 50 Hz from now
            self.publish()

    def publish(self) -> None:
        """The world at the current mission time (frozen at 0 before the mission clock starts)."""
        self.publisher.publish(self.script.snapshot(self.t_mission_s))

    def service(self) -> None:
        """Work that is due whatever arrived: referee reports, our heartbeat, progress, the link watchdog."""
        self.drain_referee()
        now = time.monotonic()
        if now >= self._hb_due:
            self._hb_due = now + HEARTBEAT_WALL_S
            self.client.send_heartbeat()
        if now - self._last_fc_wall > FC_SILENCE_WALL_S:
            raise GcsError(f"lost the fc: no MAVLink message for {FC_SILENCE_WALL_S:g} s")
        if now >= self._progress_due:
            self._progress_due = now + self.opts.progress_wall_s
            self._progress()

    def pump(self, timeout_s: float = 0.5) -> None:
        msg = self.client.recv(timeout_s)
        if msg is not None:
            self.on_message(msg)
        self.service()

    def wait(self, what: str, cond: Callable[[], bool], timeout_s: float) -> None:
        """Pump telemetry until `cond()` or GcsError after `timeout_s` of wall time."""
        deadline = time.monotonic() + timeout_s
        while not cond():
            if time.monotonic() > deadline:
                raise GcsError(f"timed out after {timeout_s:g} s waiting for {what}")
            self.pump(0.2)

    # ------------------------------------------------------------------ referee
    def drain_referee(self) -> None:
        sub = self._referee_sub
        if sub is None:
            return
        while (s := sub.try_recv()) is not None:
            rep = decode_report(s.payload.to_bytes())
            if rep is None:
                self.referee_bad += 1
                continue
            self.referee_seen = True
            if not self._in_window(0.5 * (rep.t0_s + rep.t1_s)):  # the interval counts where its middle falls
                if rep.contact and self.t_start_fc_s is not None:
                    log.warning("referee: contact outside the mission window at t = %.2f s", rep.t1_s)
                continue
            assert self.t_start_fc_s is not None
            if rep.min_clearance_m is not None:  # contact <=> clearance < 0 (decode_report checks it)
                self.judge.clearance(rep.min_clearance_m, rep.nearest_id)
                self._last_clearance = (rep.min_clearance_m, rep.nearest_id)
            self.judge.attitude(rep.max_tilt_deg, rep.saturated_periods, rep.periods)
            t_m = rep.t1_s - self.t_start_fc_s
            self._sample(t_m, rep.p_ned_m)
            self._estimate_error(rep.t0_s, rep.t1_s, rep.p_ned_m, rep.q_wxyz)

    def _estimate_error(self, t0_s: float, t1_s: float, p_true: Vec3, q_true: Quat) -> None:
        """The fc's LOCAL_POSITION_NED and ATTITUDE_QUATERNION at the referee's t1 (each within 10 ms) against the
        true position and attitude, and the mean velocity over the report's interval against the truth's (from
        consecutive true positions)."""
        prev, self._truth_prev = self._truth_prev, (t1_s, p_true)
        est = next((e for e in reversed(self._est_track) if abs(e[0] - t1_s) <= 0.01), None)
        att = next((a for a in reversed(self._att_track) if abs(a[0] - t1_s) <= 0.01), None)
        if est is None or att is None or prev is None or abs(prev[0] - t0_s) > 1e-6 or t1_s <= t0_s:
            return
        k = 1.0 / (t1_s - t0_s)
        v_true = ((p_true[0] - prev[1][0]) * k, (p_true[1] - prev[1][1]) * k, (p_true[2] - prev[1][2]) * k)
        self.pos_error.add(p_true, v_true, q_true, est[1], est[2], att[1])

    def _sample(self, t_m: float, p: Vec3) -> None:
        tgt = self.script.target_at(t_m).p_ned_m
        self.judge.target_distance(t_m, math.dist(p, tgt))
        tr = self.track
        tr.t_s.append(t_m)
        tr.vehicle.append(p)
        tr.target.append(tgt)
        tr.obstacles.append([(o.id, o.p_ned_m, o.radius_m) for o in self.script.obstacles_at(t_m)])

    def _judge_from_telemetry(self, p: Vec3) -> None:
        """No referee: the fc's estimate stands in for the truth (a warning said so)."""
        if not self._in_window(self.t_fc_s):
            return
        t_m = self.t_mission_s
        best = self.judge.obstacles(p, self.script.obstacles_at(t_m), self.mission.vehicle.radius_m)
        if best is not None:
            self._last_clearance = best
        self._sample(t_m, p)

    # ------------------------------------------------------------------ progress and commands
    def _progress(self) -> None:
        parts = [f"{self.mode_name:<13}"]
        if self.t_start_fc_s is not None:
            parts.insert(0, f"t {self.t_mission_s:6.1f}/{self.mission.duration_s:g} s")
            if self.p_ned_m is not None:
                d = math.dist(self.p_ned_m, self.script.target_at(self.t_mission_s).p_ned_m)
                parts.append(f"target {d:5.2f} m")
            if self._last_clearance is not None:
                c, oid = self._last_clearance
                parts.append(f"clearance {c:5.2f} m ({oid})")
        elif self.p_ned_m is not None and self.armed:
            parts.insert(0, f"taking off, height {self.mission.vehicle.spawn[2] - self.p_ned_m[2]:5.1f} m")
        else:
            parts.insert(0, "on the ground, disarmed")
        dropped = sum(v for k, v in self.world_drops.items() if k != "WD_TOTAL")
        if dropped:
            parts.append(f"world drops {dropped}")
        log.info("%s", "  ".join(parts))

    def command(self, what: str, cmd: int, *params: float) -> None:
        try:
            ack = self.client.command(cmd, *params, on_message=self.on_message)
        except TimeoutError as exc:
            raise GcsError(f"{what}: no COMMAND_ACK ({exc})") from None
        if ack.result != CommandResult.ACCEPTED:
            why = f": {self.statustext}" if self.statustext else ""
            raise GcsError(f"{what} refused ({_result_name(ack.result)}){why}")

    def set_params(self) -> None:
        try:
            params = mission_params(self.mission, self.opts.controller)
        except MissionParamError as exc:
            raise GcsError(str(exc)) from None
        for name, wire, ptype in params:
            try:
                pv = self.client.param_set(name, wire, ptype, on_message=self.on_message)
            except TimeoutError as exc:
                raise GcsError(str(exc)) from None
            if f32(pv.param_value) != f32(wire):
                why = f": {self.statustext}" if self.statustext else ""
                raise GcsError(f"the fc refused {name} = {wire!r}{why}")
        log.info("mission parameters set")
        try:  # what the fc flies on, for the result (an fc without the parameter: not said)
            pv = self.client.param_get(ESTIMATOR_PARAM, on_message=self.on_message)
            index = decode_value("int32", pv.param_value, pv.param_type)
            self.estimator = ESTIMATORS[index] if 0 <= index < len(ESTIMATORS) else None
        except (TimeoutError, ParamError):
            log.warning("the fc did not tell its estimator (%s)", ESTIMATOR_PARAM)

    # ------------------------------------------------------------------ the flight
    def connect(self) -> None:
        sysid = self.opts.vehicle
        try:
            self.client.wait("HEARTBEAT", lambda m: m.get_srcComponent() == mav.MAV_COMP_ID_AUTOPILOT1,
                             self.opts.connect_timeout_s,
                             self.on_message)
        except TimeoutError:
            raise GcsError(f"no heartbeat from system {sysid} within {self.opts.connect_timeout_s:g} s "
                           f"(is the fc running, and sending to this port?)") from None
        log.info("fc %d: heartbeat, mode %s", sysid, self.mode_name)
        if self.opts.referee is not RefereeUse.OFF:
            try:
                self.wait("the sim referee", lambda: self.referee_seen, self.opts.referee_timeout_s)
                log.info("sim referee: reporting")
            except GcsError:
                if self.opts.referee is RefereeUse.REQUIRED:
                    raise GcsError(f"no report from the sim referee ({referee_key(sysid)}) within "
                                   f"{self.opts.referee_timeout_s:g} s (is the sim running with --world?)") from None
                log.warning("no sim referee: clearance and follow figures come from the fc's own estimate")
        self.wait("the fc's world subscription (fc --world)", self.publisher.matched, self.opts.subscriber_timeout_s)
        self.streaming = True

    def observation(self) -> Observation:
        """What the telemetry says now, for the flight procedure."""
        v = self.mission.vehicle
        err = None if self.p_ned_m is None else self.p_ned_m[2] - (v.spawn[2] - v.takeoff_alt_m)
        return Observation(self.t_fc_s or 0.0, self.armed, Mode.from_custom_mode(self.custom_mode),
                           self.landed_state in _LANDED, self.armable, err)

    def fly(self) -> dict[str, Any]:
        """Arm, take off, follow for duration_s, land (gcs.procedure); returns the mission result."""
        m = self.mission
        self.set_params()
        try:
            tol = float(self.client.param_get(TAKEOFF_TOL, on_message=self.on_message).param_value)
        except TimeoutError as exc:
            raise GcsError(str(exc)) from None
        self.command("LOCAL_POSITION_NED at 50 Hz", mav.MAV_CMD_SET_MESSAGE_INTERVAL,
                     mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 * PUBLISH_PERIOD_S)
        self.command("ATTITUDE_QUATERNION at 50 Hz", mav.MAV_CMD_SET_MESSAGE_INTERVAL,  # estimate_error's attitude
                     mav.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 1e6 * PUBLISH_PERIOD_S)
        self.drive(FlightProcedure(Plan(m.vehicle.takeoff_alt_m, m.duration_s, takeoff_tol_m=tol)))
        self.drain_referee()
        return self.result() | {"wall_time_s": self._result_at_end["wall_time_s"]}

    def land(self) -> None:
        """Land now and wait for the disarm on the ground (after an error or Ctrl-C)."""
        self._land()
        self.drive(FlightProcedure(Plan(self.mission.vehicle.takeoff_alt_m, self.mission.duration_s),
                                   phase=Phase.LANDING))

    def drive(self, proc: FlightProcedure) -> None:
        """Pump telemetry and carry out the procedure's actions until it is done; GcsError when a phase times out."""
        handlers: dict[Action, Callable[[], None]] = {
            Action.ARM: self._arm,
            # NaN altitude: the fc takes off to MIS_TAKEOFF_ALT, which set_params() sent
            Action.TAKEOFF: lambda: self.command("takeoff", mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, *(math.nan,) * 4),
            Action.START_MISSION: lambda: self._start_mission(proc),
            Action.LAND: self._end_mission,
        }
        timeouts = {Phase.GROUND: PREARM_TIMEOUT_WALL_S, Phase.CLIMB: TAKEOFF_TIMEOUT_WALL_S,
                    Phase.MISSION: self.mission.duration_s * 100 + 60, Phase.LANDING: LAND_TIMEOUT_WALL_S}
        phase: Phase | None = None
        deadline = 0.0
        while proc.phase is not Phase.DONE:
            for action in proc.next(self.observation()):
                handlers[action]()
            if proc.phase is not phase:
                phase = proc.phase
                if phase is Phase.DONE:
                    break
                deadline = time.monotonic() + timeouts[phase]
            elif time.monotonic() > deadline:
                raise GcsError(f"timed out after {timeouts[phase]:g} s waiting for {_WAITING_FOR[phase]}")
            self.pump(0.2)
        log.info("landed and disarmed")

    def _arm(self) -> None:
        self.command("arm", mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        # accepted: armed now, though the next HEARTBEAT (1 Hz of wall time) may come after the whole climb in
        # lockstep; a Ctrl-C before it must still land the vehicle
        self.armed = True

    def _start_mission(self, proc: FlightProcedure) -> None:
        self.t_start_fc_s = proc.t_start_s
        log.info("takeoff height reached at fc time %.2f s: mission clock started", self.t_start_fc_s)
        self.command("Follow-target", mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                     *Mode.FOLLOW_TARGET.value)

    def _end_mission(self) -> None:
        assert self.t_start_fc_s is not None
        self.t_end_fc_s = self.t_start_fc_s + self.mission.duration_s
        self.drain_referee()
        self._result_at_end = self.result()
        self._land()

    def _land(self) -> None:
        log.info("landing")
        self.command("land", mav.MAV_CMD_NAV_LAND)

    def result(self) -> dict[str, Any]:
        started = self.t_start_fc_s is not None
        sim_time = self.t_end_fc_s if self.t_end_fc_s is not None else (self.t_fc_s or 0.0)
        res = self.judge.result(self.mission.name, self.opts.controller or self.mission.controller, started=started,
                                sim_time_s=sim_time, wall_time_s=time.perf_counter() - self.wall0)
        res.update(takeoff_time_s=self.t_start_fc_s, referee=self.referee_seen,
                   world_drops=sum(v for k, v in self.world_drops.items() if k != "WD_TOTAL"))
        if self.estimator is not None:
            err = self.pos_error.result()
            if self.estimator == "truth" or self.pos_error.samples == 0:
                err = EstimateError().result()
            res.update(estimator=self.estimator, estimate_error=err)
        return res

    def close(self) -> None:
        self.publisher.close()
        undeclare_all(self, ("_referee_sub",), "gcs")


def write_run(run_dir: Path, result: dict[str, Any], track: Track, mission: Mission, plot: bool = True) -> list[Path]:
    """result.json, and with matplotlib the top-down and 3-D PNGs; returns the files written."""
    run_dir.mkdir(parents=True, exist_ok=True)
    out = [run_dir / "result.json"]
    out[0].write_text(json.dumps(result, indent=2) + "\n")
    if plot and track.t_s:
        try:
            from gcs.plots import plot_flight
        except ImportError:
            log.info("matplotlib is not installed (pip install quadsitl[plot]): no plots")
        else:
            log.info("result in %s; drawing the plots (a few seconds) ...", out[0])
            try:
                out += plot_flight(run_dir, track, mission)
            except Exception as exc:  # a plot must never cost the run its result
                log.error("plotting failed: %s", exc)
    return out


def install_interrupt() -> dict[int, Any]:
    """SIGTERM behaves as Ctrl-C (KeyboardInterrupt), so `kill` lands the vehicle too."""
    def _raise(_sig: int, _frame: Any) -> None:
        raise KeyboardInterrupt
    return {signal.SIGTERM: signal.signal(signal.SIGTERM, _raise)}
