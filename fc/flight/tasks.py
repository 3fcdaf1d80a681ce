"""The flight tasks, one per mode (PX4's FlightTask): `activate(last, state)` on entry, `update` each period. Pure.

`update(state, world) -> Goal | None` gives the mode's goal; None means the task lost its input (`loss` says
which: the failsafe supervisor picks the next mode). A task may hand over itself (takeoff done -> Hold at its
goal; Hold sees the lost target again -> Follow-target) through the context's `switch_mode`. A new task starts
from the goal handed to it or where the vehicle is; the reference generator keeps the setpoint continuous.
"""

from __future__ import annotations

import enum
import math
from collections import deque

from fc.contracts.geometry import wrap_pi
from fc.contracts.modes import Mode
from fc.contracts.types import ZERO3, Obstacle, OffboardSetpoint, Vec3, VehicleState, WorldSnapshot, fast_tuple
from fc.control.attitude import YAW_RATE_MAX_RAD_S
from fc.flight.context import FlightContext, Goal
from fc.flight.events import SEV_INFO
from fc.flight.failsafe import FailsafeReason
from fc.flight.follow import CAPTURE, CROWD_K_1_S, Follower, offset_of, stand_off
from fc.flight.mission import NavAction
from fc.flight.mission_store import MissionStore


def land_goal(ctx: FlightContext, x_m: float, y_m: float) -> Goal:
    """Down to home's height (0 without a home) over (x, y), at the land speed."""
    home = ctx.home_ned_m
    ground = home[2] if home is not None else 0.0
    nav = ctx.cfg.nav
    return Goal((x_m, y_m, ground), (0.0, 0.0, nav.land_speed_m_s), nav.k_goto_1_s)


class FlightTask:
    """The interface of a mode's task."""

    def __init__(self, ctx: FlightContext) -> None:
        self.ctx = ctx
        self.loss: FailsafeReason | None = None  # what an update returning None has lost

    def activate(self, last: Goal | None, state: VehicleState | None) -> None:
        """Entering the mode: `last` the goal handed over (None: a commanded switch), `state` the latest."""

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        raise NotImplementedError


class AnchoredTask(FlightTask):
    """A task that starts at a point: the goal handed over, else where the vehicle is (None before any state)."""

    def __init__(self, ctx: FlightContext) -> None:
        super().__init__(ctx)
        self.p_ned_m: Vec3 | None = None

    def activate(self, last: Goal | None, state: VehicleState | None) -> None:
        if last is not None:
            self.p_ned_m = last.p_ned_m
        else:
            self.p_ned_m = state.p_ned_m if state is not None else None


class FollowTargetTask(AnchoredTask):
    """AUTO.FOLLOW_TARGET: the world's target, else MAVLink FOLLOW_TARGET's while fresh (fc.flight.follow's law).

    With no target yet it waits, holding where the mode began (PX4), and follows once one comes; a target that
    was followed and is then lost is the TARGET_LOST fallback (Hold, following again when it is back)."""

    def __init__(self, ctx: FlightContext) -> None:
        super().__init__(ctx)
        self.loss = FailsafeReason.TARGET_LOST
        self.external: Obstacle | None = None
        self.external_t_s: float | None = None  # the fc time it came [s]
        self.external_v_known = True  # FOLLOW_TARGET's VEL bit (MAVSDK sends positions only)
        self.follower = Follower()
        self.seen = False  # a target was followed since the mode began (a loss after this is TARGET_LOST)

    def activate(self, last: Goal | None, state: VehicleState | None) -> None:
        super().activate(last, state)
        self.follower.reset()
        self.seen = False

    def set_external(self, target: Obstacle | None, t_s: float | None, v_known: bool = True) -> None:
        self.external = target
        self.external_t_s = t_s
        self.external_v_known = v_known

    def target(self, st: VehicleState, world: WorldSnapshot | None) -> Obstacle | None:
        """The target to follow now: the world's, else MAVLink's extrapolated while fresh (None: none)."""
        target = world.target if world is not None else None
        e = self.external
        if target is None and e is not None:
            t_ext = self.external_t_s
            age = math.inf if t_ext is None else st.t_s - t_ext
            if age <= self.ctx.cfg.failsafe.target_loss_s:
                v = e.v_ned_m_s
                target = Obstacle(e.id, (e.p_ned_m[0] + v[0] * age, e.p_ned_m[1] + v[1] * age,
                                         e.p_ned_m[2] + v[2] * age), v, 0.0)
        return target

    def fenced(self, goal: Goal) -> Goal:
        """Stop inside the geofence: a goal beyond it gives the nearest point, at rest."""
        fence = self.ctx.geofence
        if fence.enabled:
            p = fence.clamp(goal.p_ned_m, self.ctx.home_ned_m)
            if p != goal.p_ned_m:
                return Goal(p, ZERO3, None)
        return goal

    def follow_goal(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        """The goal of fc.flight.follow's law on the current target; None when there is none."""
        ctx = self.ctx
        cfg = ctx.cfg
        a_max, loss_s = cfg.refgen.a_max_m_s2, cfg.failsafe.target_loss_s
        follower = self.follower
        wt = world.target if world is not None else None
        if wt is not None:
            assert world is not None
            follower.sample("world", world.t_s, wt.p_ned_m, wt.v_ned_m_s, cfg.follow, a_max, loss_s)
            offset, age = CAPTURE, 0.0
        else:
            e, t_ext = self.external, self.external_t_s
            if e is None or t_ext is None or state.t_s - t_ext > loss_s:
                return None
            follower.sample("mavlink", t_ext, e.p_ned_m, e.v_ned_m_s if self.external_v_known else None,
                            cfg.follow, a_max, loss_s)
            offset, age = offset_of(cfg.follow), state.t_s - t_ext
        home = ctx.home_ned_m
        p, v, a = follower.goal(offset, state.p_ned_m, home[2] if home is not None else 0.0, a_max, ctx.dt_s, age)
        k: float | None = None  # the APF's own gain (APF_KP) ...
        if world is not None and world.obstacles:
            p, crowded = stand_off(p, v, world.obstacles, cfg.apf.r_uav_m)
            if crowded:  # ... but a stiffer pull on a crowded point, where the field's repulsion weight is small
                k = CROWD_K_1_S
        return self.fenced(Goal(p, v, k, a))

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        goal = self.follow_goal(state, world)
        if goal is not None:
            self.seen = True
            return goal
        if self.seen:
            return None  # followed, then lost: TARGET_LOST
        return fast_tuple(Goal, (self.p_ned_m or state.p_ned_m, ZERO3, self.ctx.cfg.nav.k_goto_1_s, ZERO3))  # waiting


class HoldTask(AnchoredTask):
    """AUTO.LOITER: hold a point; while `watching` (the target was lost) follow again once it is back."""

    def __init__(self, ctx: FlightContext, follow: FollowTargetTask) -> None:
        super().__init__(ctx)
        self.follow = follow
        self.watching = False

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        k = self.ctx.cfg.nav.k_goto_1_s
        if self.watching:
            target = self.follow.target(state, world)
            if target is not None:
                self.ctx.switch_mode(Mode.FOLLOW_TARGET)
                self.ctx.event(SEV_INFO, "Target back: following")
                goal = self.follow.update(state, world)
                if goal is not None:
                    return goal
        hold = self.p_ned_m or state.p_ned_m
        return fast_tuple(Goal, (hold, ZERO3, k, ZERO3))


class PositionTask(AnchoredTask):
    """POSCTL (no sticks in SITL): hold where the mode began."""

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        return fast_tuple(Goal, (self.p_ned_m or state.p_ned_m, ZERO3, self.ctx.cfg.nav.k_goto_1_s, ZERO3))


class TakeoffTask(FlightTask):
    """AUTO.TAKEOFF: climb straight up to the takeoff altitude above home, then Hold there."""

    def __init__(self, ctx: FlightContext) -> None:
        super().__init__(ctx)
        self.target_ned_m: Vec3 | None = None  # set by `start` (kept across mode switches, as PX4's)

    def start(self, alt_m: float) -> None:
        """Climb to `alt_m` above home from where the vehicle is (armed: a state and a home)."""
        ctx = self.ctx
        st, home = ctx.last_state, ctx.home_ned_m
        assert st is not None and home is not None
        ctx.takeoff_alt_m = alt_m
        self.target_ned_m = (st.p_ned_m[0], st.p_ned_m[1], home[2] - alt_m)
        ctx.event(SEV_INFO, f"Takeoff to {alt_m:.1f} m")

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        ctx = self.ctx
        nav = ctx.cfg.nav
        k = nav.k_goto_1_s
        tgt = self.target_ned_m
        if tgt is None:
            if not ctx.armed:
                return None
            self.start(ctx.takeoff_alt_m)
            tgt = self.target_ned_m
            assert tgt is not None
        if abs(state.p_ned_m[2] - tgt[2]) < nav.takeoff_tol_m and not ctx.landed:
            self.target_ned_m = None
            goal = Goal(tgt, ZERO3, k)
            ctx.switch_mode(Mode.HOLD, goal)
            ctx.event(SEV_INFO, "Takeoff complete")
            return goal
        return Goal(tgt, ZERO3, k)


class LandTask(AnchoredTask):
    """AUTO.LAND: descend at the land speed over where the mode began."""

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        h = self.p_ned_m or state.p_ned_m
        return land_goal(self.ctx, h[0], h[1])


class RtlPhase(enum.Enum):
    PLAN = "plan"  # fix the return altitude (the higher of here and home's + RTL_RETURN_ALT)
    RETURN = "return"  # climb to it where we are, then fly home at it
    LAND = "land"  # over home: land


class RtlTask(FlightTask):
    """AUTO.RTL: climb to the return altitude, fly home, land."""

    def __init__(self, ctx: FlightContext) -> None:
        super().__init__(ctx)
        self.phase = RtlPhase.PLAN
        self.alt_d_m = 0.0  # the return altitude, down [m]

    def activate(self, last: Goal | None, state: VehicleState | None) -> None:
        self.phase = RtlPhase.PLAN

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        return self.goal(state.p_ned_m)

    def goal(self, p: Vec3) -> Goal:
        ctx = self.ctx
        home = ctx.home_ned_m or p
        nav = ctx.cfg.nav
        phase = self.phase
        if phase is RtlPhase.PLAN:
            alt_d = min(p[2], home[2] - nav.rtl_alt_m)
            ceiling = ctx.geofence.ceiling_d_m(home)  # never above the fence (PX4 caps RTL_RETURN_ALT so too)
            self.alt_d_m = alt_d if ceiling is None or alt_d >= ceiling else ceiling
            phase = self.phase = RtlPhase.RETURN
        if phase is RtlPhase.RETURN:
            alt_d = self.alt_d_m
            if p[2] > alt_d + nav.takeoff_tol_m * 5:
                return Goal((p[0], p[1], alt_d), ZERO3, nav.k_goto_1_s)
            if math.hypot(p[0] - home[0], p[1] - home[1]) < nav.acceptance_radius_m:
                self.phase = RtlPhase.LAND
                ctx.event(SEV_INFO, "RTL: landing")
            else:
                return Goal((home[0], home[1], alt_d), ZERO3, nav.k_goto_1_s)
        return land_goal(ctx, home[0], home[1])


class MissionTask(AnchoredTask):
    """AUTO.MISSION: the mission runner's current item as a goal (its RTL item flies the RTL task's way).

    A mission that ended on the ground stays there (PX4): the goal is where the vehicle rests, never the
    point where the mode began."""

    def __init__(self, ctx: FlightContext, store: MissionStore, reached: deque[int]) -> None:
        super().__init__(ctx)
        self.store = store
        self.reached = reached  # the sequence numbers reached, for MISSION_ITEM_REACHED
        self.rtl = RtlTask(ctx)  # p_ned_m: held when the runner has no item to fly

    def activate(self, last: Goal | None, state: VehicleState | None) -> None:
        super().activate(last, state)
        self.rtl.activate(last, state)

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        ctx = self.ctx
        nav = ctx.cfg.nav
        k = nav.k_goto_1_s
        home_alt = ctx.home_alt_amsl_m()
        if home_alt is None:
            return fast_tuple(Goal, (self.p_ned_m or state.p_ned_m, ZERO3, k, ZERO3))
        runner = self.store.runner
        if runner is None:
            runner = self.store.start_runner(home_alt, ctx.geo_to_ned, nav.acceptance_radius_m,
                                             alt_acceptance_m=nav.takeoff_tol_m * 5)
        step = runner.update(state.t_s, state.p_ned_m, ctx.landed)
        for seq in step.reached:
            self.reached.append(seq)
            ctx.event(SEV_INFO, f"Mission item {seq} reached")
        if step.yaw_rad is not None:
            ctx.yaw_sp_rad = step.yaw_rad
        if step.action is NavAction.LAND and step.p_ned_m is not None:
            p = step.p_ned_m
            return Goal((p[0], p[1], p[2]), (0.0, 0.0, nav.land_speed_m_s), k)
        if step.action is NavAction.RTL:
            return self.rtl.goal(state.p_ned_m)
        if step.p_ned_m is not None and step.action is not NavAction.IDLE:
            return Goal(step.p_ned_m, ZERO3, k)
        if step.action is NavAction.IDLE and ctx.landed:
            # ended on the ground (after LAND / RTL): stay there, so the rotors idle and COM_DISARM_LAND disarms
            # (the point where the mode began may be in the air, and a goal above asks the controller to climb)
            return Goal(state.p_ned_m, ZERO3, k)
        return Goal(self.p_ned_m or state.p_ned_m, ZERO3, k)


class OffboardTask(FlightTask):
    """OFFBOARD: the latest setpoint stream's position, velocity or acceleration while fresh."""

    def __init__(self, ctx: FlightContext) -> None:
        super().__init__(ctx)
        self.loss = FailsafeReason.OFFBOARD_LOST
        self.setpoint: OffboardSetpoint | None = None
        self.setpoint_t_s: float | None = None  # the fc time it came [s]

    def set_setpoint(self, sp: OffboardSetpoint, t_s: float | None) -> None:
        self.setpoint = sp
        self.setpoint_t_s = t_s

    def fresh(self, st: VehicleState | None) -> bool:
        """A setpoint came within COM_OF_LOSS_T of `st`."""
        t = self.setpoint_t_s
        return st is not None and t is not None and st.t_s - t <= self.ctx.cfg.failsafe.offboard_loss_s

    def update(self, state: VehicleState, world: WorldSnapshot | None) -> Goal | None:
        """Position, velocity and acceleration setpoints and their combinations -> a goal; None when stale."""
        ctx = self.ctx
        if not self.fresh(state):
            return None
        sp = self.setpoint
        assert sp is not None
        if sp.yaw_rad is not None:
            ctx.yaw_sp_rad = sp.yaw_rad
        elif sp.yaw_rate_rad_s is not None:  # turned at most at the yaw reference's rate, kept in (-pi, pi]
            r = sp.yaw_rate_rad_s
            r = YAW_RATE_MAX_RAD_S if r > YAW_RATE_MAX_RAD_S else -YAW_RATE_MAX_RAD_S if r < -YAW_RATE_MAX_RAD_S else r
            ctx.yaw_sp_rad = wrap_pi(ctx.yaw_sp_rad + r * ctx.dt_s)
        k = ctx.cfg.nav.k_goto_1_s
        if sp.p_ned_m is not None:
            return Goal(sp.p_ned_m, sp.v_ned_m_s or ZERO3, k)
        p = state.p_ned_m
        v = sp.v_ned_m_s
        if v is None and sp.a_ned_m_s2 is not None:  # acceleration only: the velocity it leads to in 0.5 s
            a, vm = sp.a_ned_m_s2, state.v_ned_m_s
            v = (vm[0] + 0.5 * a[0], vm[1] + 0.5 * a[1], vm[2] + 0.5 * a[2])
        if v is None:
            return Goal(p, ZERO3, k)
        # velocity: pure feed-forward toward a point ahead (so the goal weight of the APF stays 1)
        ahead = ctx.cfg.apf.rho_0_m
        return Goal((p[0] + ahead * v[0], p[1] + ahead * v[1], p[2] + ahead * v[2]), v, 0.0)
