"""FlightController: one vehicle's flight logic around the Cascade, a thin step over named parts. Pure.

The same object runs in the fc process (one `step` per HIL_SENSOR) and in the in-process simulator.
Each step: the land detector -> the failsafe supervisor (GCS loss) -> the mode's flight task gives a goal
(fc.flight.tasks) -> the APF planner at its own rate (attraction to the goal, repulsion from the world's
obstacles) -> the smooth reference generator at the control rate -> the Cascade -> rotor commands. On the
ground the rotors idle until a mode asks to climb. Commands go to the Commander (fc.flight.commander).
Events (PX4's STATUSTEXT) queue in `events` for the links to drain.
"""

from __future__ import annotations

import math
from collections import deque

from fc.avoidance.apf import ApfPlanner
from fc.config.tree import FcConfig
from fc.contracts.estimator_status import EstimatorStatus
from fc.contracts.geometry import euler_from_quat
from fc.contracts.modes import CommandResult, LandedState, Mode
from fc.contracts.types import (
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
from fc.flight.blind_descent import BlindDescent, ImuSample
from fc.flight.commander import Commander
from fc.flight.commands import Command
from fc.flight.context import FlightContext, Goal
from fc.flight.events import SEV_CRITICAL, SEV_INFO, SEV_WARNING
from fc.flight.failsafe import FailsafeAction, FailsafeReason, conditions, decide, fence_action, requested_action
from fc.flight.geofence import FenceVerdict, Geofence
from fc.flight.land_detector import LandEvent
from fc.flight.mission import MissionItem, MissionResult, fence_result, validate_item
from fc.flight.mission_store import MissionStore
from fc.flight.tasks import (
    FlightTask,
    FollowTargetTask,
    HoldTask,
    LandTask,
    MissionTask,
    OffboardTask,
    PositionTask,
    RtlPhase,
    RtlTask,
    TakeoffTask,
)

_ACTION_MODES = {FailsafeAction.HOLD: Mode.HOLD, FailsafeAction.LAND: Mode.LAND, FailsafeAction.RTL: Mode.RTL}
_REGAINED = {FailsafeReason.STATE_LOST: "State regained", FailsafeReason.POSITION_LOST: "Position estimate regained"}
_TOUCHDOWN = {FailsafeReason.STATE_LOST: "Touchdown without a state: disarmed",
              FailsafeReason.POSITION_LOST: "Touchdown without a position: disarmed"}


class FlightController(FlightContext):
    """One vehicle's flight logic: the commander, the mode's task, the failsafes, the planner and the Cascade."""

    def __init__(self, cfg: FcConfig, origin: HomeOrigin | None = None) -> None:
        super().__init__(cfg, origin)
        self.mission = MissionStore()
        self.mission.item_check = self._mission_item_check
        self.mission_reached: deque[int] = deque(maxlen=256)
        self.cascade = Cascade(cfg)
        self.apf = ApfPlanner(cfg.apf)
        self.refgen = ReferenceGenerator(cfg.refgen)
        self._apf_div = max(1, round(cfg.control_rate_hz / cfg.apf.rate_hz))
        self.failsafe: FailsafeReason | None = None  # the failsafe in effect (heartbeat CRITICAL), None when clear
        self._gcs_lost_at: float | None = None  # fc time the GCS link was lost (None: connected)
        self._gcs_acted = False  # the GCS-loss action after the delay was taken
        self._fence_breached = False  # GF_ACTION was taken for this breach (re-armed back inside)
        self.follow = FollowTargetTask(self)
        self.hold = HoldTask(self, self.follow)
        self.takeoff = TakeoffTask(self)
        self.offboard = OffboardTask(self)
        self.rtl = RtlTask(self)
        self._tasks: dict[Mode, FlightTask] = {
            Mode.HOLD: self.hold,
            Mode.POSCTL: PositionTask(self),
            Mode.TAKEOFF: self.takeoff,
            Mode.LAND: LandTask(self),
            Mode.RTL: self.rtl,
            Mode.MISSION: MissionTask(self, self.mission, self.mission_reached),
            Mode.FOLLOW_TARGET: self.follow,
            Mode.OFFBOARD: self.offboard,
        }
        self._task: FlightTask = self.hold
        self.commander = Commander(self)
        self._tick = 0
        self._v_cmd: Vec3 = ZERO3
        self._flying = False  # the cascade is running (not idling on the ground)
        self._armed_at = 0.0
        self._last_u1 = self.hover_thrust_n
        self.apf_escaping = False
        self.min_clearance_m = math.inf
        self.blind = BlindDescent(cfg.model, self.dt_s, cfg.nav.land_speed_m_s, cfg.nav.land_detect_s)
        # The estimate cannot be flown on in the air (no attitude or no valid position): the caller hands
        # `step_blind` the IMU instead of calling `step` (a caller without an IMU flies Land on the state)
        self.fly_blind = False
        self._blind_reason = FailsafeReason.STATE_LOST  # why the blind descent flies
        self._imu_failed = False  # the IMU_FAILURE action was taken for this fault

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
        if cfg.fence != self.cfg.fence:
            self.geofence = Geofence(cfg.fence)
        if cfg.nav.takeoff_alt_m != self.cfg.nav.takeoff_alt_m:
            self.takeoff_alt_m = cfg.nav.takeoff_alt_m
        self.detector.land_detect_s = cfg.nav.land_detect_s
        self.blind.land_speed_m_s = cfg.nav.land_speed_m_s
        self.blind.land_detect_s = cfg.nav.land_detect_s
        self.health.eph_m = cfg.failsafe.pos_fs_eph_m
        self.cfg = cfg
        self._apf_div = max(1, round(cfg.control_rate_hz / cfg.apf.rate_hz))

    # ------------------------------------------------------------------ status
    def landed_state(self) -> LandedState:
        if self.landed:
            return LandedState.ON_GROUND
        if self.mode is Mode.TAKEOFF:
            return LandedState.TAKEOFF
        if self.mode is Mode.LAND or (self.mode is Mode.RTL and self.rtl.phase is RtlPhase.LAND):
            return LandedState.LANDING
        return LandedState.IN_AIR

    def prearm_ok(self) -> bool:
        """Pre-arm checks: a fresh state, landed (confirmed by the detector), the estimate ready
        (fc.flight.estimator_health) and a level attitude."""
        st = self.last_state
        if st is None or not (self.landed or self.armed) or self.health.prearm() is not None:
            return False
        phi, theta, _ = euler_from_quat(st.q_wxyz)
        lim = math.radians(self.cfg.nav.max_tilt_arm_deg)
        return abs(phi) < lim and abs(theta) < lim

    @property
    def hold_ned_m(self) -> Vec3 | None:
        """The point Hold holds (None: where the vehicle is when Hold begins)."""
        return self.hold.p_ned_m

    # ------------------------------------------------------------------ commands and modes
    def command(self, cmd: Command) -> CommandResult:
        """Apply one command now (the Commander's table); refused commands change nothing."""
        return self.commander.command(cmd)

    def switch_mode(self, mode: Mode, last: Goal | None = None) -> None:
        self.hold.watching = False
        if mode is self.mode and mode is not Mode.HOLD:
            return
        self.mode = mode
        self.mission.mission_mode_active = mode is Mode.MISSION
        task = self._tasks[mode]
        task.activate(last, self.last_state)
        self._task = task
        self.event(SEV_INFO, f"Mode {mode.px4_name}")

    def arm(self, st: VehicleState) -> None:
        """Armed on `st`: home here, the yaw setpoint the heading."""
        self.armed = True
        self.home_ned_m = st.p_ned_m
        self._armed_at = st.t_s
        self.detector.landed_since_s = None
        _, _, self.yaw_sp_rad = euler_from_quat(st.q_wxyz)

    def disarm(self, why: str, severity: int = SEV_INFO) -> None:
        """Disarmed: the rotors stop and every failsafe clears (PX4 clears them on disarm)."""
        self.armed = False
        self._flying = False
        self.cascade.reset()
        self._clear_failsafes()
        self.event(severity, why)

    def _clear_failsafes(self) -> None:
        self.failsafe = None
        self._gcs_lost_at = None
        self._gcs_acted = False
        self.blind.stop()
        self.fly_blind = False
        self._imu_failed = False

    def _mission_item_check(self, item: MissionItem) -> MissionResult | None:
        """An uploaded item: valid, and (with a home) inside the geofence and the physical limits."""
        result = validate_item(item)
        home = self.home_ned_m
        if result is not None or home is None:
            return result
        return fence_result(item, self.geofence, home, self.geo_to_ned)

    # ------------------------------------------------------------------ offboard and external targets
    def set_offboard_setpoint(self, sp: OffboardSetpoint) -> None:
        """Take a validated offboard setpoint (the link checks frame, mask and values)."""
        st = self.last_state
        self.offboard.set_setpoint(sp, st.t_s if st is not None else None)

    def set_external_target(self, target: Obstacle | None, v_known: bool = True) -> None:
        """A target from MAVLink FOLLOW_TARGET, used by Follow-target when no world stream gives one.

        `v_known` False (no VEL bit, as MAVSDK sends): its velocity is estimated from its positions."""
        st = self.last_state
        self.follow.set_external(target, st.t_s if st is not None else None, v_known)

    # ------------------------------------------------------------------ failsafes
    def _failsafe(self, reason: FailsafeReason, action: FailsafeAction, last: Goal | None = None) -> None:
        """Take the supervisor's action on `reason`: a failsafe flags the heartbeat, a lost target watches."""
        self.switch_mode(_ACTION_MODES[action], last)
        if reason is FailsafeReason.TARGET_LOST:
            self.hold.watching = True
            self.event(SEV_WARNING, "Target lost: holding")
            return
        self.failsafe = reason
        self.event(SEV_CRITICAL, f"{reason.value}: {self.mode.px4_name}")

    def _decide(self, reason: FailsafeReason, delay_elapsed: bool) -> FailsafeAction:
        now = conditions(requested_action(reason, self.cfg.failsafe), self.armed and not self.landed,
                         self.home_ned_m is not None, delay_elapsed)
        return decide(reason, now)

    def gcs_link_lost(self) -> bool:
        """The ground station went silent (the link measures it on the wall clock): Hold now, then act.

        False: nothing to do now (on the ground, or the action is off): the link asks again while silent."""
        if self._gcs_lost_at is not None:
            return True
        action = self._decide(FailsafeReason.GCS_LINK_LOST, False)
        if action is FailsafeAction.NONE:
            return False
        st = self.last_state
        self._gcs_lost_at = st.t_s if st is not None else 0.0
        self._failsafe(FailsafeReason.GCS_LINK_LOST, action)
        return True

    def gcs_link_regained(self) -> None:
        if self._gcs_lost_at is not None:
            self._gcs_lost_at = None
            self._gcs_acted = False
            self.event(SEV_INFO, "GCS link regained")
            if self.failsafe is FailsafeReason.GCS_LINK_LOST:
                self.failsafe = None

    def _check_gcs_failsafe(self, lost_at_s: float, t_s: float) -> None:
        """Still holding for the GCS loss after the delay (COM_FAIL_ACT_T): take the requested action, once."""
        if self._gcs_acted or self.failsafe is not FailsafeReason.GCS_LINK_LOST or self.mode is not Mode.HOLD:
            return
        if t_s - lost_at_s >= self.cfg.failsafe.action_delay_s:
            action = self._decide(FailsafeReason.GCS_LINK_LOST, True)
            if action is not FailsafeAction.NONE:
                self._failsafe(FailsafeReason.GCS_LINK_LOST, action)
                self._gcs_acted = True

    # ------------------------------------------------------------------ the estimator's status
    def on_estimator_status(self, status: EstimatorStatus) -> None:
        """The estimator's status after its update (the loop and the in-process simulator call it at the filter
        rate, not every step). Its events become STATUSTEXTs; in the air an estimate without attitude or a valid
        position (COM_POS_FS_EPH) is PX4's Descend, flown blind on the IMU (`fly_blind`), and an unhealthy gyro or
        accelerometer lands (IMU_FAILURE, once per fault). The pre-arm check and SYS_STATUS read `health`."""
        health = self.health
        for severity, text in health.update(status, self.armed):
            self.event(severity, text)
        in_air = self.armed and not self.landed
        attitude_ok = health.attitude_valid
        if attitude_ok and health.local_position_valid:
            self.fly_blind = False
        elif in_air and not self.fly_blind:
            reason = FailsafeReason.POSITION_LOST if attitude_ok else FailsafeReason.STATE_LOST
            now = conditions(requested_action(reason, self.cfg.failsafe), True, self.home_ned_m is not None, False)
            if decide(reason, now) is FailsafeAction.DESCEND:
                self.fly_blind = True
                self._blind_reason = reason
                self.switch_mode(Mode.LAND)  # PX4 reports Descend as AUTO.LAND (and a caller without an IMU lands)
                self.failsafe = reason
                self.event(SEV_CRITICAL, f"{reason.value}: descending")
        fault = health.critical_fault()
        if fault is None:
            self._imu_failed = False
        elif in_air and not self._imu_failed and not self.fly_blind:
            self._imu_failed = True
            action = self._decide(FailsafeReason.IMU_FAILURE, False)
            if action is not FailsafeAction.NONE:
                self._failsafe(FailsafeReason.IMU_FAILURE, action)

    # ------------------------------------------------------------------ state lost, simulator replaced
    def step_blind(self, imu: ImuSample) -> ActuatorCommand:
        """A period without a good state (stale or rejected) or with an estimate that cannot be flown on
        (`fly_blind`). In the air: the STATE_LOST (or POSITION_LOST) failsafe, a blind level descent on the IMU
        (fc.flight.blind_descent), the rotors cut (disarmed) only after touchdown. Disarmed or on the ground:
        rotors off, as before any state."""
        t_s = imu.t_s
        blind = self.blind
        if not blind.active:
            st = self.last_state
            in_air = self.armed and not self.landed and st is not None
            now = conditions(FailsafeAction.DESCEND, in_air, self.home_ned_m is not None, False)
            if st is None or decide(FailsafeReason.STATE_LOST, now) is not FailsafeAction.DESCEND:
                return ActuatorCommand(t_s, (0.0, 0.0, 0.0, 0.0), False)
            blind.start(st, self.yaw_sp_rad)
            if not self.fly_blind:  # the state itself is lost (the estimator's verdicts were told already)
                self._blind_reason = FailsafeReason.STATE_LOST
                self.event(SEV_CRITICAL, f"{FailsafeReason.STATE_LOST.value}: descending")
        self.failsafe = self._blind_reason  # a mode command cannot end it: only a good state can
        u = blind.update(imu)
        if blind.touched_down:
            self.disarm(_TOUCHDOWN.get(self._blind_reason, "Touchdown without a state: disarmed"), SEV_CRITICAL)
            return ActuatorCommand(t_s, (0.0, 0.0, 0.0, 0.0), False)
        self._last_u1 = blind.u1_n
        return ActuatorCommand(t_s, u, True)

    def _state_regained(self, state: VehicleState) -> None:
        """A good state after a blind descent: land from where we are (the laws restart on the state)."""
        self.blind.stop()
        reason = self._blind_reason
        if self.failsafe is reason:
            self.failsafe = None
        self.refgen.reset(state.p_ned_m, state.v_ned_m_s)
        self.cascade.reset()
        self.event(SEV_WARNING, _REGAINED.get(reason, "State regained"))
        self.switch_mode(Mode.LAND)

    def simulator_reconnected(self) -> None:
        """The sim link came back (or a new sim connected): whatever vehicle is there now, do not fly it."""
        if self.armed:
            self.disarm("Simulator reconnected: disarmed", SEV_CRITICAL)

    def _check_fence(self, st: VehicleState) -> None:
        """At the APF rate, fence on: a breach takes GF_ACTION once (Hold: at the nearest point inside)."""
        fence, home = self.geofence, self.home_ned_m
        verdict = fence.check(st.p_ned_m, home)
        if verdict is FenceVerdict.INSIDE:
            if self._fence_breached:
                self._fence_breached = False
                if self.failsafe is FailsafeReason.GEOFENCE_BREACH:
                    self.failsafe = None
            return
        if self._fence_breached or self.landed:
            return
        self._fence_breached = True
        action = decide(FailsafeReason.GEOFENCE_BREACH, conditions(
            fence_action(self.cfg.fence), True, home is not None, False))
        mode = self.mode
        returning = mode is Mode.LAND or (mode is Mode.RTL and action is not FailsafeAction.LAND)
        if action is FailsafeAction.NONE or returning:  # RTL and Land bring it home or down: kept (PX4: the worst wins)
            if fence.action != "none":
                self.event(SEV_WARNING, f"Geofence violation: {verdict.words}")
            return
        last = Goal(fence.clamp(st.p_ned_m, home)) if action is FailsafeAction.HOLD else None
        prior = self.failsafe
        self._failsafe(FailsafeReason.GEOFENCE_BREACH, action, last)
        if prior is FailsafeReason.GCS_LINK_LOST:
            self.failsafe = prior  # still in effect: its delayed action comes after the hold

    # ------------------------------------------------------------------ step
    def _goal(self, st: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        """The active task's goal; a task that lost its input hands over to the failsafe supervisor's mode."""
        task = self._task
        goal = task.update(st, world)
        if goal is None:
            reason = task.loss
            if reason is not None:
                self._failsafe(reason, self._decide(reason, False))
                goal = self._task.update(st, world)
        return goal

    def _detect(self, st: VehicleState) -> None:
        det = self.detector
        event = det.update(st, self._last_u1, self.dt_s, self.home_ned_m if self.armed and self._flying else None)
        if event is None:
            return
        if event is LandEvent.TOUCHDOWN:
            self._flying = False
            if not self.armed:
                return
        self.event(SEV_INFO, event.value)

    def step(self, state: VehicleState, world: WorldSnapshot | None = None) -> StepOutput:
        """One control period on the latest state and world."""
        self.last_state = state
        self._tick += 1
        if not self.armed:
            self._flying = False
            self._last_u1 = 0.0
            if not self.landed:
                self._detect(state)
            elif self.home_ned_m is None:  # PX4 sets home on the ground once the position is valid
                self.home_ned_m = state.p_ned_m
            return self.cascade.step(state, Reference(state.p_ned_m), armed=False)
        if self.blind.active:
            self._state_regained(state)
        self._detect(state)
        lost_at = self._gcs_lost_at
        if lost_at is not None:
            self._check_gcs_failsafe(lost_at, state.t_s)
        if self.geofence.enabled and self._tick % self._apf_div == 0:
            self._check_fence(state)
        nav = self.cfg.nav
        goal = self._goal(state, world)
        climb = goal is not None and goal.p_ned_m[2] < state.p_ned_m[2] - 0.3
        if self.landed and not climb:
            landed_since = self.detector.landed_since_s
            if landed_since is not None:
                if state.t_s - landed_since >= nav.disarm_land_s:
                    self.disarm("Disarmed after landing")
                    return self.cascade.step(state, Reference(state.p_ned_m), armed=False)
            elif state.t_s - self._armed_at >= nav.disarm_preflight_s:
                self.disarm("Disarmed: no takeoff")
                return self.cascade.step(state, Reference(state.p_ned_m), armed=False)
            return self._idle(state)
        if not self._flying:
            self._flying = True
            self.refgen.reset(state.p_ned_m, ZERO3)
            self.cascade.reset()
            self._tick = 0
        assert goal is not None
        self.apf.work(self._apf_div)  # the planner's search, a share per control period (before the update's rest)
        if self._tick % self._apf_div == 0:
            obstacles = world.obstacles if world is not None else ()
            tgt = Obstacle("goal", goal.p_ned_m, goal.v_ned_m_s, 0.0)
            home = self.home_ned_m
            box = self.geofence.box_ned_m(home) if self.geofence.enabled else None
            plan = self.apf.update(state.t_s, state.p_ned_m, state.v_ned_m_s, tgt, obstacles, k_p_1_s=goal.k_p_1_s,
                                   ground_z_ned_m=home[2] if home is not None else None, box_ned_m=box)
            self._v_cmd = plan.v_cmd_ned_m_s
            self.apf_escaping = plan.escaping
            if plan.min_rho_m < self.min_clearance_m:
                self.min_clearance_m = plan.min_rho_m
        x_d, v_d, a_d = self.refgen.update(self._v_cmd, state.p_ned_m, self.dt_s, goal.a_ff_ned_m_s2)
        # landed while flying: taking off, still on the ground (the detector has not seen the takeoff yet)
        out = self.cascade.step(state, fast_tuple(Reference, (x_d, v_d, a_d, self.yaw_sp_rad, None)), True,
                                self.landed)
        self._last_u1 = out.status.u[0]
        return out

    def _idle(self, state: VehicleState) -> StepOutput:
        self._flying = False
        self.cascade.reset()
        self._last_u1 = 0.0
        u = self.cfg.nav.idle_throttle
        base = self.cascade.step(state, Reference(state.p_ned_m), armed=False)
        return base._replace(actuators=ActuatorCommand(state.t_s, (u, u, u, u), True))
