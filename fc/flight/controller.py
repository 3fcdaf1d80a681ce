"""FlightController: arming, modes, commands, avoidance and the control laws of one vehicle. Pure.

The same object runs in the fc process (one `step` per HIL_SENSOR) and in the in-process simulator.
Each step: land detector -> the mode's goal (a point and a feed-forward velocity) -> the APF planner at
its own rate (attraction to the goal, repulsion from the world's obstacles, in every autonomous mode) ->
the smooth reference generator at the control rate -> the Cascade -> rotor commands. On the ground the
rotors idle until a mode asks to climb. Commands are answered at once with a CommandResult and change
nothing when refused. Events (PX4's STATUSTEXT) queue in `events` for the links to drain.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import Any, NamedTuple

from fc.avoidance.apf import ApfPlanner
from fc.config.tree import FcConfig
from fc.contracts.geometry import euler_from_quat, geodetic_to_ned
from fc.contracts.modes import CommandResult, LandedState, Mode
from fc.contracts.types import (
    G_M_S2,
    ZERO3,
    ActuatorCommand,
    Obstacle,
    OffboardSetpoint,
    Reference,
    StepOutput,
    Vec3,
    VehicleState,
    WorldSnapshot,
    fast_tuple,
)
from fc.control.cascade import Cascade
from fc.control.refgen import ReferenceGenerator
from fc.estimation.estimator import HomeOrigin
from fc.flight.commands import Arm, Command, Disarm, Land, Reposition, ReturnToLaunch, SetMode, Takeoff
from fc.flight.mission import NavAction
from fc.mavlink.mission_protocol import MissionStore

# MAV_SEVERITY values for events.
SEV_CRITICAL, SEV_WARNING, SEV_NOTICE, SEV_INFO = 2, 4, 5, 6


class Goal(NamedTuple):
    """Where the active mode wants to go: a point, its velocity and the attraction gain [1/s]."""

    p_ned_m: Vec3
    v_ned_m_s: Vec3 = ZERO3
    k_p_1_s: float | None = None  # None: the APF's own k_p (follow-target)


class FlightController:
    """One vehicle's flight logic around the Cascade."""

    def __init__(self, cfg: FcConfig, origin: HomeOrigin | None = None):
        self.cfg = cfg
        self.origin = origin or HomeOrigin()
        self.mission = MissionStore()
        self.mission_reached: deque[int] = deque(maxlen=256)
        self.cascade = Cascade(cfg)
        self.apf = ApfPlanner(cfg.apf)
        self.refgen = ReferenceGenerator(cfg.refgen)
        self._dt = cfg.control_dt_s
        self._apf_div = max(1, round(cfg.control_rate_hz / cfg.apf.rate_hz))
        self.hover_thrust_n = cfg.model.mass_kg * G_M_S2
        self.events: deque[tuple[int, str]] = deque(maxlen=64)
        self.armed = False
        self.mode = Mode.HOLD
        self.landed = False  # unknown at boot: the land detector confirms it (a restart may find us falling)
        self.home_ned_m: Vec3 | None = None
        self.takeoff_alt_m = cfg.nav.takeoff_alt_m
        self._state: VehicleState | None = None
        self._tick = 0
        self._v_cmd: Vec3 = ZERO3
        self._flying = False  # the cascade is running (not idling on the ground)
        self._hold: Vec3 | None = None
        self._yaw_sp = 0.0
        self._takeoff_target: Vec3 | None = None
        self._rtl_phase = 0
        self._rtl_alt_d = 0.0
        self._land_timer = 0.0
        self._landed_since: float | None = None
        self._armed_at = 0.0
        self._resume_follow = False
        self._last_u1 = self.hover_thrust_n
        self._offboard: OffboardSetpoint | None = None
        self._offboard_t: float | None = None
        self.failsafe: str | None = None  # the failsafe in effect (heartbeat CRITICAL), None when clear
        self._gcs_lost_at: float | None = None
        self._external_target: Obstacle | None = None
        self._external_target_t: float | None = None
        self.apf_escaping = False
        self.min_clearance_m = math.inf

    # ------------------------------------------------------------------ live parameters
    def reconfigure(self, cfg: FcConfig) -> None:
        """Adopt a new config in flight (a parameter set): rebuild the laws and the planner bumplessly.

        Integral terms and filter states carry over (clipped to the new limits); the control rate and the
        vehicle model are fixed for the process's life (read-only parameters).
        """
        if cfg.control_rate_hz != self.cfg.control_rate_hz or cfg.model != self.cfg.model:
            raise ValueError("control rate and vehicle model cannot change in flight")
        old = self.cascade
        new = Cascade(cfg)
        for a_new, a_old in ((new.pos.x, old.pos.x), (new.pos.y, old.pos.y), (new.pos.z, old.pos.z),
                             (new.att.roll, old.att.roll), (new.att.pitch, old.att.pitch), (new.att.yaw, old.att.yaw)):
            a_new.reset(a_old.w)
        for f_new, f_old in ((new.roll_ref, old.roll_ref), (new.pitch_ref, old.pitch_ref)):
            f_new.x, f_new.x_dot, f_new.x_ddot = f_old.x, f_old.x_dot, f_old.x_ddot
        new.carry_over(old)
        escapes = self.apf.escapes
        self.cascade = new
        if cfg.apf != self.cfg.apf:
            self.apf = ApfPlanner(cfg.apf)
            self.apf.carry_escapes(escapes)
        self.refgen.cfg = cfg.refgen
        if cfg.nav.takeoff_alt_m != self.cfg.nav.takeoff_alt_m:
            self.takeoff_alt_m = cfg.nav.takeoff_alt_m
        self.cfg = cfg
        self._apf_div = max(1, round(cfg.control_rate_hz / cfg.apf.rate_hz))

    # ------------------------------------------------------------------ status
    def landed_state(self) -> LandedState:
        if self.landed:
            return LandedState.ON_GROUND
        if self.mode is Mode.TAKEOFF:
            return LandedState.TAKEOFF
        if self.mode is Mode.LAND or (self.mode is Mode.RTL and self._rtl_phase == 2):
            return LandedState.LANDING
        return LandedState.IN_AIR

    def prearm_ok(self) -> bool:
        """Pre-arm checks: a fresh state, landed (confirmed by the detector) and a level attitude."""
        st = self._state
        if st is None or not (self.landed or self.armed):
            return False
        phi, theta, _ = euler_from_quat(st.q_wxyz)
        lim = math.radians(self.cfg.nav.max_tilt_arm_deg)
        return abs(phi) < lim and abs(theta) < lim

    def _event(self, severity: int, text: str) -> None:
        self.events.append((severity, text))

    # ------------------------------------------------------------------ commands
    def command(self, cmd: Command) -> CommandResult:
        """Apply one command now; refused commands change nothing."""
        handler: Callable[[Any], CommandResult] | None = getattr(self, f"_cmd_{type(cmd).__name__.lower()}", None)
        if handler is None:
            return CommandResult.UNSUPPORTED
        result = handler(cmd)
        if result is CommandResult.ACCEPTED and isinstance(cmd, SetMode | Land | ReturnToLaunch | Reposition):
            self.failsafe = None  # the pilot took over
        return result

    def _cmd_arm(self, _cmd: Arm) -> CommandResult:
        if self.armed:
            return CommandResult.ACCEPTED
        if not self.landed:
            return CommandResult.DENIED
        if not self.prearm_ok():
            self._event(SEV_CRITICAL, "Arming denied: pre-arm checks failed")
            return CommandResult.DENIED
        st = self._state
        assert st is not None
        self.armed = True
        self.home_ned_m = st.p_ned_m
        self._armed_at = st.t_s
        self._landed_since = None
        _, _, self._yaw_sp = euler_from_quat(st.q_wxyz)
        if self.mode is Mode.TAKEOFF:
            self._start_takeoff(self.takeoff_alt_m)
        self._event(SEV_INFO, "Armed")
        return CommandResult.ACCEPTED

    def _cmd_disarm(self, cmd: Disarm) -> CommandResult:
        if not self.armed:
            return CommandResult.ACCEPTED
        if not self.landed and not cmd.force:
            self._event(SEV_CRITICAL, "Disarming denied: not landed")
            return CommandResult.DENIED
        self._disarm("Disarmed" if self.landed else "Disarmed in the air (forced)")
        return CommandResult.ACCEPTED

    def _cmd_takeoff(self, cmd: Takeoff) -> CommandResult:
        alt = self.takeoff_alt_m if cmd.alt_m is None else cmd.alt_m
        if not (math.isfinite(alt) and 0.5 <= alt <= 500.0):
            return CommandResult.DENIED
        if self.armed and not self.landed:
            self._event(SEV_WARNING, "Takeoff denied: already in air")
            return CommandResult.DENIED
        self._set_mode(Mode.TAKEOFF)
        if self.armed:
            self._start_takeoff(alt)
        else:
            self.takeoff_alt_m = alt
        return CommandResult.ACCEPTED

    def _cmd_land(self, _cmd: Land) -> CommandResult:
        self._set_mode(Mode.LAND)
        return CommandResult.ACCEPTED

    def _cmd_returntolaunch(self, _cmd: ReturnToLaunch) -> CommandResult:
        if self.home_ned_m is None:
            return CommandResult.DENIED
        self._set_mode(Mode.RTL)
        return CommandResult.ACCEPTED

    def _cmd_setmode(self, cmd: SetMode) -> CommandResult:
        mode = cmd.mode
        if mode is Mode.MISSION and (self.mission.count() == 0 or self.home_ned_m is None):
            self._event(SEV_WARNING, "Mission denied: no mission" if self.home_ned_m else "Mission denied: no home")
            return CommandResult.DENIED
        if mode is Mode.OFFBOARD and not self._offboard_fresh():
            self._event(SEV_WARNING, "Offboard denied: no setpoint stream")
            return CommandResult.DENIED
        if mode is Mode.RTL and self.home_ned_m is None:
            return CommandResult.DENIED
        if mode is Mode.TAKEOFF:
            return self._cmd_takeoff(Takeoff(None))
        self._set_mode(mode)
        return CommandResult.ACCEPTED

    def _cmd_reposition(self, cmd: Reposition) -> CommandResult:
        yaw_ok = cmd.yaw_rad is None or math.isfinite(cmd.yaw_rad)
        if not (all(math.isfinite(x) for x in cmd.p_ned_m) and yaw_ok):
            return CommandResult.DENIED
        if not self.armed or self.landed:
            return CommandResult.TEMPORARILY_REJECTED
        self._set_mode(Mode.HOLD)
        self._hold = cmd.p_ned_m
        if cmd.yaw_rad is not None:
            self._yaw_sp = cmd.yaw_rad
        return CommandResult.ACCEPTED

    def _set_mode(self, mode: Mode) -> None:
        self._resume_follow = False
        if mode is self.mode and mode is not Mode.HOLD:
            return
        self.mode = mode
        self.mission.mission_mode_active = mode is Mode.MISSION
        st = self._state
        self._hold = st.p_ned_m if st is not None else None
        self._rtl_phase = 0
        self._event(SEV_INFO, f"Mode {mode.px4_name}")

    def _start_takeoff(self, alt_m: float) -> None:
        st = self._state
        assert st is not None and self.home_ned_m is not None
        self.takeoff_alt_m = alt_m
        self._takeoff_target = (st.p_ned_m[0], st.p_ned_m[1], self.home_ned_m[2] - alt_m)
        self._event(SEV_INFO, f"Takeoff to {alt_m:.1f} m")

    def _disarm(self, why: str) -> None:
        self.armed = False
        self._flying = False
        self.cascade.reset()
        self._event(SEV_INFO, why)

    # ------------------------------------------------------------------ goals per mode
    def _goal(self, st: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        """The active mode's goal; may change mode (takeoff done, target lost/back, RTL phases)."""
        nav = self.cfg.nav
        k = nav.k_goto_1_s
        p = st.p_ned_m
        mode = self.mode
        if mode is Mode.OFFBOARD:
            goal = self._offboard_goal(st)
            if goal is not None:
                return goal
            self._failsafe_action(self.cfg.failsafe.offboard_loss_action, "Offboard setpoints lost")
            mode = self.mode
        if mode is Mode.MISSION:
            goal = self._mission_goal(st)
            if goal is not None:
                return goal
        if mode is Mode.TAKEOFF:
            tgt = self._takeoff_target
            if tgt is None:
                if not self.armed:
                    return None
                self._start_takeoff(self.takeoff_alt_m)
                tgt = self._takeoff_target
                assert tgt is not None
            if abs(p[2] - tgt[2]) < nav.takeoff_tol_m and not self.landed:
                self._takeoff_target = None
                self._set_mode(Mode.HOLD)
                self._hold = tgt
                self._event(SEV_INFO, "Takeoff complete")
                return Goal(tgt, ZERO3, k)
            return Goal(tgt, ZERO3, k)
        if mode is Mode.LAND:
            h = self._hold or p
            return self._land_goal((h[0], h[1]), p)
        if mode is Mode.RTL:
            return self._rtl_goal(p)
        if mode is Mode.FOLLOW_TARGET or self._resume_follow:
            target = world.target if world is not None else None
            if target is None and self._external_target is not None:
                t_ext = self._external_target_t
                age = math.inf if t_ext is None else st.t_s - t_ext
                if age <= self.cfg.failsafe.target_loss_s:
                    e = self._external_target
                    v = e.v_ned_m_s
                    target = Obstacle(e.id, (e.p_ned_m[0] + v[0] * age, e.p_ned_m[1] + v[1] * age,
                                          e.p_ned_m[2] + v[2] * age), v, 0.0)
            if target is not None:
                if self._resume_follow:
                    self._set_mode(Mode.FOLLOW_TARGET)
                    self._event(SEV_INFO, "Target back: following")
                return Goal(target.p_ned_m, target.v_ned_m_s, None)
            if mode is Mode.FOLLOW_TARGET:
                self._set_mode(Mode.HOLD)
                self._resume_follow = True
                self._event(SEV_WARNING, "Target lost: holding")
        hold = self._hold or p
        return fast_tuple(Goal, (hold, ZERO3, k))

    # ------------------------------------------------------------------ offboard and external targets
    def set_offboard_setpoint(self, sp: OffboardSetpoint) -> None:
        """Take a validated offboard setpoint (the link checks frame, mask and values)."""
        self._offboard = sp
        self._offboard_t = self._state.t_s if self._state is not None else None

    def set_external_target(self, target: Obstacle | None) -> None:
        """A target from MAVLink FOLLOW_TARGET, used by Follow-target when no world stream gives one."""
        self._external_target = target
        self._external_target_t = self._state.t_s if self._state is not None else None

    # ------------------------------------------------------------------ failsafes
    def _failsafe_action(self, action: str, reason: str) -> None:
        """hold | land | rtl (RTL without home lands); flags the failsafe for the heartbeat."""
        if action == "rtl" and self.home_ned_m is not None:
            self._set_mode(Mode.RTL)
        elif action in ("land", "rtl"):
            self._set_mode(Mode.LAND)
        else:
            self._set_mode(Mode.HOLD)
        self.failsafe = reason
        self._event(SEV_CRITICAL, f"{reason}: {self.mode.px4_name}")

    def gcs_link_lost(self) -> None:
        """The ground station went silent (the link measures it on the wall clock): Hold now, then act."""
        action = self.cfg.failsafe.gcs_loss_action
        if action == "off" or not self.armed or self.landed or self._gcs_lost_at is not None:
            return
        st = self._state
        self._gcs_lost_at = st.t_s if st is not None else 0.0
        self._failsafe_action("hold", "GCS link lost")

    def gcs_link_regained(self) -> None:
        if self._gcs_lost_at is not None:
            self._gcs_lost_at = None
            self._event(SEV_INFO, "GCS link regained")
            if self.failsafe == "GCS link lost":
                self.failsafe = None

    def _check_gcs_failsafe(self, t_s: float) -> None:
        lost = self._gcs_lost_at
        if lost is not None and self.failsafe == "GCS link lost" and self.mode is Mode.HOLD:
            fs = self.cfg.failsafe
            if t_s - lost >= fs.action_delay_s and fs.gcs_loss_action != "hold":
                self._failsafe_action(fs.gcs_loss_action, "GCS link lost")
                self._gcs_lost_at = -float("inf")  # acted: do not act again

    def _offboard_fresh(self) -> bool:
        st, t = self._state, self._offboard_t
        return st is not None and t is not None and st.t_s - t <= self.cfg.failsafe.offboard_loss_s

    def _offboard_goal(self, st: VehicleState) -> Goal | None:
        """Position, velocity and acceleration setpoints and their combinations -> a goal; None when stale."""
        if not self._offboard_fresh():
            return None
        sp = self._offboard
        assert sp is not None
        if sp.yaw_rad is not None:
            self._yaw_sp = sp.yaw_rad
        elif sp.yaw_rate_rad_s is not None:
            self._yaw_sp += sp.yaw_rate_rad_s * self._dt
        k = self.cfg.nav.k_goto_1_s
        if sp.p_ned_m is not None:
            return Goal(sp.p_ned_m, sp.v_ned_m_s or ZERO3, k)
        p = st.p_ned_m
        v = sp.v_ned_m_s
        if v is None and sp.a_ned_m_s2 is not None:  # acceleration only: the velocity it leads to in 0.5 s
            a, vm = sp.a_ned_m_s2, st.v_ned_m_s
            v = (vm[0] + 0.5 * a[0], vm[1] + 0.5 * a[1], vm[2] + 0.5 * a[2])
        if v is None:
            return Goal(p, ZERO3, k)
        # velocity: pure feed-forward toward a point ahead (so the goal weight of the APF stays 1)
        ahead = self.cfg.apf.rho_0_m
        return Goal((p[0] + ahead * v[0], p[1] + ahead * v[1], p[2] + ahead * v[2]), v, 0.0)

    def geo_to_ned(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> Vec3:
        o = self.origin
        return geodetic_to_ned(lat_deg, lon_deg, alt_amsl_m, o.lat_deg, o.lon_deg, o.alt_m)

    def home_alt_amsl_m(self) -> float | None:
        home = self.home_ned_m
        return None if home is None else self.origin.alt_m - home[2]

    def _mission_goal(self, st: VehicleState) -> Goal | None:
        """AUTO.MISSION: the runner's current item as a goal (land and RTL use the modes' own logic)."""
        home_alt = self.home_alt_amsl_m()
        if home_alt is None:
            return None
        runner = self.mission.runner
        if runner is None:
            runner = self.mission.start_runner(home_alt, self.geo_to_ned, self.cfg.nav.acceptance_radius_m,
                                               alt_acceptance_m=self.cfg.nav.takeoff_tol_m * 5)
        step = runner.update(st.t_s, st.p_ned_m, self.landed)
        for seq in step.reached:
            self.mission_reached.append(seq)
            self._event(SEV_INFO, f"Mission item {seq} reached")
        if step.yaw_rad is not None:
            self._yaw_sp = step.yaw_rad
        k = self.cfg.nav.k_goto_1_s
        if step.action is NavAction.LAND and step.p_ned_m is not None:
            p = step.p_ned_m
            return Goal((p[0], p[1], p[2]), (0.0, 0.0, self.cfg.nav.land_speed_m_s), k)
        if step.action is NavAction.RTL:
            return self._rtl_goal(st.p_ned_m)
        if step.p_ned_m is not None and step.action is not NavAction.IDLE:
            return Goal(step.p_ned_m, ZERO3, k)
        return Goal(self._hold or st.p_ned_m, ZERO3, k)

    def _land_goal(self, xy: tuple[float, float], p: Vec3) -> Goal:
        ground = self.home_ned_m[2] if self.home_ned_m is not None else 0.0
        return Goal((xy[0], xy[1], ground), (0.0, 0.0, self.cfg.nav.land_speed_m_s), self.cfg.nav.k_goto_1_s)

    def _rtl_goal(self, p: Vec3) -> Goal:
        home = self.home_ned_m or p
        nav = self.cfg.nav
        alt_d = min(p[2], home[2] - nav.rtl_alt_m) if self._rtl_phase == 0 else None
        if self._rtl_phase == 0:
            assert alt_d is not None
            self._rtl_alt_d = alt_d
            self._rtl_phase = 1
        if self._rtl_phase == 1:
            climb = (p[0], p[1], self._rtl_alt_d) if p[2] > self._rtl_alt_d + nav.takeoff_tol_m * 5 else None
            if climb is not None:
                return Goal(climb, ZERO3, nav.k_goto_1_s)
            if math.hypot(p[0] - home[0], p[1] - home[1]) < nav.acceptance_radius_m:
                self._rtl_phase = 2
                self._event(SEV_INFO, "RTL: landing")
            else:
                return Goal((home[0], home[1], self._rtl_alt_d), ZERO3, nav.k_goto_1_s)
        return self._land_goal((home[0], home[1]), p)

    # ------------------------------------------------------------------ land detector
    def _detect(self, st: VehicleState) -> None:
        nav = self.cfg.nav
        if self.landed:
            if self.armed and self._flying and self.home_ned_m is not None and st.p_ned_m[2] < self.home_ned_m[2] - 0.5:
                self.landed = False
                self._landed_since = None
                self._event(SEV_INFO, "Takeoff detected")
            return
        v = st.v_ned_m_s
        calm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < 0.2 and self._last_u1 < 0.8 * self.hover_thrust_n
        if calm:
            self._land_timer += self._dt
            if self._land_timer >= nav.land_detect_s:
                self.landed = True
                self._landed_since = st.t_s
                self._flying = False
                if self.armed:
                    self._event(SEV_INFO, "Landing detected")
        else:
            self._land_timer = 0.0

    # ------------------------------------------------------------------ step
    def step(self, state: VehicleState, world: WorldSnapshot | None = None) -> StepOutput:
        """One control period on the latest state and world."""
        self._state = state
        self._tick += 1
        if not self.armed:
            self._flying = False
            self._last_u1 = 0.0
            if not self.landed:
                self._detect(state)
            elif self.home_ned_m is None:  # PX4 sets home on the ground once the position is valid
                self.home_ned_m = state.p_ned_m
            return self.cascade.step(state, Reference(state.p_ned_m), armed=False)
        self._detect(state)
        if self._gcs_lost_at is not None:
            self._check_gcs_failsafe(state.t_s)
        nav = self.cfg.nav
        goal = self._goal(state, world)
        climb = goal is not None and goal.p_ned_m[2] < state.p_ned_m[2] - 0.3
        if self.landed and not climb:
            if self._landed_since is not None:
                if state.t_s - self._landed_since >= nav.disarm_land_s:
                    self._disarm("Disarmed after landing")
                    return self.cascade.step(state, Reference(state.p_ned_m), armed=False)
            elif state.t_s - self._armed_at >= nav.disarm_preflight_s:
                self._disarm("Disarmed: no takeoff")
                return self.cascade.step(state, Reference(state.p_ned_m), armed=False)
            return self._idle(state)
        if not self._flying:
            self._flying = True
            self.refgen.reset(state.p_ned_m, ZERO3)
            self.cascade.reset()
            self._tick = 0
        assert goal is not None
        if self._tick % self._apf_div == 0:
            obstacles = world.obstacles if world is not None else ()
            tgt = Obstacle("goal", goal.p_ned_m, goal.v_ned_m_s, 0.0)
            plan = self.apf.update(state.t_s, state.p_ned_m, state.v_ned_m_s, tgt, obstacles, k_p_1_s=goal.k_p_1_s)
            self._v_cmd = plan.v_cmd_ned_m_s
            self.apf_escaping = plan.escaping
            if plan.min_rho_m < self.min_clearance_m:
                self.min_clearance_m = plan.min_rho_m
        x_d, v_d, a_d = self.refgen.update(self._v_cmd, state.p_ned_m, self._dt)
        out = self.cascade.step(state, fast_tuple(Reference, (x_d, v_d, a_d, self._yaw_sp, None)))
        self._last_u1 = out.status.u[0]
        return out

    def _idle(self, state: VehicleState) -> StepOutput:
        self._flying = False
        self.cascade.reset()
        self._last_u1 = 0.0
        u = self.cfg.nav.idle_throttle
        base = self.cascade.step(state, Reference(state.p_ned_m), armed=False)
        return base._replace(actuators=ActuatorCommand(state.t_s, (u, u, u, u), True))
