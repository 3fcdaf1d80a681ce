"""Seeded hostile flights for the tilt property: offboard bursts, mode switches and a jumping target.

A flight is the in-process stack (the FlightController and the plant of the SITL stack, no sockets) taken off
to a hover at HOVER_NED_M, then driven by a script: (duration [s], action) pairs, each action held for its
duration. `random_script(seed)` draws one; `fly(controller, script)` flies it and returns the worst of what it
met (tilt, non-finite values, ground contact while not landing). `python -m tests.sim.app.tilt_flight A B N`
searches seeds A..B-1 with N segments each.
"""

from __future__ import annotations

import dataclasses
import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field

from fc.config.tree import load_config
from fc.contracts.geometry import euler_from_quat
from fc.contracts.modes import Mode
from fc.contracts.types import Obstacle, OffboardSetpoint, Vec3, VehicleState, WorldSnapshot
from fc.flight.commands import Arm, SetMode, Takeoff
from fc.flight.controller import FlightController
from fc.mavlink.offboard import MAX_ACCEL_M_S2, MAX_HORIZONTAL_SPEED_M_S, MAX_VERTICAL_SPEED_M_S
from sim.plant.disturbances import Disturbance, DisturbanceConfig
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

HOVER_ALT_M = 10.0
HOVER_NED_M = (0.0, 0.0, -HOVER_ALT_M)
SEG_MIN_S, SEG_MAX_S = 0.1, 0.6  # one action lasts this long
POS_RANGE_M = 200.0  # offboard positions within +-this of the hover (the leash makes anything farther alike)
TARGET_MIN_ALT_M = 3.0  # the target stays above this height (a target underground is another part's clamp)
# where the vehicle may meet the ground: landing, and the modes whose goal the operator or a mission sets
GROUND_OK_MODES = (Mode.LAND, Mode.RTL, Mode.OFFBOARD, Mode.MISSION)
GROUND_GRACE_S = 2.0  # ... and this long after leaving one (a dive at 1.5 m/s needs room to stop)
CONTROLLERS = ("st_smc", "nt_st_smc")


@dataclass(frozen=True)
class TargetGone:
    """The follow target disappears."""


Action = OffboardSetpoint | Mode | Obstacle | TargetGone | None  # None: keep going
Script = list[tuple[float, Action]]


@dataclass
class Flight:
    """What one flight met."""

    max_tilt_deg: float = 0.0
    max_tilt_t_s: float = 0.0
    non_finite: bool = False
    ground_hit_at: tuple[float, str] | None = None  # when and in which mode it first touched down while not landing
    on_ground: bool = False  # touching the ground at the last step
    ground_ok_until_s: float = 0.0  # a touchdown before this is allowed (a ground-OK mode was on)
    log: list[tuple[float, str]] = field(default_factory=list)


def tilt_deg(q_wxyz: tuple[float, float, float, float]) -> float:
    """Angle between body z and world z [deg]."""
    phi, theta, _ = euler_from_quat(q_wxyz)
    return math.degrees(math.acos(max(-1.0, min(1.0, math.cos(phi) * math.cos(theta)))))


def _hover(controller: str) -> tuple[FlightController, InProcessSim]:
    """The stack armed and taken off to HOVER_NED_M, settled in Hold (built afresh: deterministic, and the
    compiled FlightController cannot be deep-copied)."""
    model = load_profile("paper")
    cfg = dataclasses.replace(load_config(overrides={"controller": controller}), model=model)
    fc = FlightController(cfg)
    sim = InProcessSim(Plant(model, Disturbance(DisturbanceConfig())), control_hz=cfg.control_rate_hz)
    while not fc.prearm_ok():
        sim.advance(fc.step(sim.state()))
        assert sim.t_s < 10.0, "no pre-arm"
    assert fc.command(Arm()).name == "ACCEPTED"
    assert fc.command(Takeoff(HOVER_ALT_M)).name == "ACCEPTED"
    while fc.mode is not Mode.HOLD or sim.t_s < 12.0:
        sim.advance(fc.step(sim.state()))
        assert sim.t_s < 60.0, "takeoff did not finish"
    for _ in range(500):
        sim.advance(fc.step(sim.state()))
    return fc, sim


def hover(controller: str) -> tuple[FlightController, InProcessSim]:
    """A fresh hovering stack."""
    return _hover(controller)


# ---------------------------------------------------------------------------------------------- drawing
def _extreme(rng: random.Random, lim: float) -> float:
    """Mostly the limit itself (bursts of extreme values), sometimes anything within it."""
    return rng.choice((lim, -lim, lim * 0.999, rng.uniform(-lim, lim)))


def random_velocity(rng: random.Random) -> Vec3:
    ang = rng.uniform(-math.pi, math.pi)
    vh = abs(_extreme(rng, MAX_HORIZONTAL_SPEED_M_S))
    return (vh * math.cos(ang), vh * math.sin(ang), _extreme(rng, MAX_VERTICAL_SPEED_M_S))


def random_accel(rng: random.Random) -> Vec3:
    a = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0))
    n = math.sqrt(sum(x * x for x in a)) or 1.0
    mag = abs(_extreme(rng, MAX_ACCEL_M_S2))
    return (a[0] / n * mag, a[1] / n * mag, a[2] / n * mag)


def random_setpoint(rng: random.Random) -> OffboardSetpoint:
    """Position, velocity, acceleration, yaw and yaw rate, and their mixes, up to the offboard limits."""
    kind = rng.choice(("p", "v", "a", "pv", "va", "pva", "pa"))
    p = v = a = None
    if "p" in kind:
        p = (_extreme(rng, POS_RANGE_M), _extreme(rng, POS_RANGE_M),
             rng.choice((-HOVER_ALT_M - _extreme(rng, 50.0), 0.0, -1.0, -200.0)))
    if "v" in kind:
        v = random_velocity(rng)
    if "a" in kind:
        a = random_accel(rng)
    yaw = rate = None
    r = rng.random()
    if r < 0.4:
        yaw = rng.choice((math.pi, -math.pi, rng.uniform(-4 * math.pi, 4 * math.pi)))
    elif r < 0.8:
        rate = rng.choice((1.0, -1.0)) * rng.choice((math.pi, 10.0, 100.0, rng.uniform(0.0, 20.0)))
    return OffboardSetpoint(p, v, a, yaw, rate)


MODES = (Mode.OFFBOARD, Mode.OFFBOARD, Mode.OFFBOARD, Mode.HOLD, Mode.POSCTL, Mode.FOLLOW_TARGET,
         Mode.FOLLOW_TARGET, Mode.LAND, Mode.RTL, Mode.MISSION, Mode.TAKEOFF)


def random_target(rng: random.Random) -> Obstacle | TargetGone:
    """A target that jumps (anywhere within 100 m), moves fast (up to the offboard speeds), or disappears."""
    r = rng.random()
    if r < 0.25:
        return TargetGone()
    p = (_extreme(rng, 100.0), _extreme(rng, 100.0), -TARGET_MIN_ALT_M - rng.uniform(0.0, 40.0))
    v = random_velocity(rng) if r < 0.75 else (0.0, 0.0, 0.0)
    return Obstacle("target", p, v, 0.0)


def random_script(seed: int, n_segments: int = 40) -> Script:
    """`n_segments` seeded (duration, action) pairs: setpoints, mode switches, target changes."""
    rng = random.Random(seed)
    out: Script = [(0.0, Obstacle("target", HOVER_NED_M, (0.0, 0.0, 0.0), 0.0))]
    for _ in range(n_segments):
        r = rng.random()
        action: Action
        if r < 0.55:
            action = random_setpoint(rng)
        elif r < 0.85:
            action = rng.choice(MODES)
        else:
            action = random_target(rng)
        out.append((rng.uniform(SEG_MIN_S, SEG_MAX_S), action))
    return out


# ---------------------------------------------------------------------------------------------- flying
def fly(controller: str, script: Script, tail_s: float = 3.0) -> Flight:
    """Fly `script` from the hover, then `tail_s` more; a setpoint is streamed from when it is given.

    A mode switch to Offboard before any setpoint comes with a hover setpoint (as a ground station sends one).
    """
    fc, sim = hover(controller)
    out = Flight()
    dt = sim.control_dt_s
    sp: OffboardSetpoint | None = None
    target: Obstacle | None = None
    for duration, action in [*script, (tail_s, None)]:
        if isinstance(action, OffboardSetpoint):
            sp = action
            fc.set_offboard_setpoint(sp)
            out.log.append((sim.t_s, repr(sp)))
        elif isinstance(action, Mode):
            if action is Mode.OFFBOARD and sp is None:
                sp = OffboardSetpoint(v_ned_m_s=(0.0, 0.0, 0.0))
                fc.set_offboard_setpoint(sp)
            out.log.append((sim.t_s, f"mode {action.name} {fc.command(SetMode(action)).name}"))
        elif isinstance(action, Obstacle):
            target = action
            out.log.append((sim.t_s, repr(target)))
        elif isinstance(action, TargetGone):
            target = None
            out.log.append((sim.t_s, "target gone"))
        for _ in range(round(duration / dt)):
            st = sim.state()
            if sp is not None:
                fc.set_offboard_setpoint(sp)
            target = _move(target, dt)
            o = fc.step(st, WorldSnapshot(st.t_s, target))
            if not _check(out, st, fc, o.actuators.motors):
                return out
            sim.advance(o)
    return out


def _move(target: Obstacle | None, dt: float) -> Obstacle | None:
    """The target one period on; its vertical speed turns back at its height limits."""
    if target is None:
        return None
    (n, e, d), (vn, ve, vd) = target.p_ned_m, target.v_ned_m_s
    if vn == 0.0 and ve == 0.0 and vd == 0.0:
        return target
    if (d > -TARGET_MIN_ALT_M and vd > 0.0) or (d < -60.0 and vd < 0.0):
        vd = -vd
    return Obstacle(target.id, (n + vn * dt, e + ve * dt, d + vd * dt), (vn, ve, vd), 0.0)


def _check(out: Flight, st: VehicleState, fc: FlightController, motors: tuple[float, ...]) -> bool:
    """Record one step; False to stop (a non-finite value)."""
    vals = (*st.p_ned_m, *st.v_ned_m_s, *st.q_wxyz, *st.w_frd_rad_s, *motors)
    if not all(math.isfinite(x) for x in vals):
        out.non_finite = True
        return False
    t = tilt_deg(st.q_wxyz)
    if t > out.max_tilt_deg:
        out.max_tilt_deg, out.max_tilt_t_s = t, st.t_s
    touching = st.p_ned_m[2] > -0.05
    if fc.mode in GROUND_OK_MODES:
        out.ground_ok_until_s = st.t_s + GROUND_GRACE_S
    if (touching and not out.on_ground and out.ground_hit_at is None and fc.armed and not fc.landed
            and st.t_s > out.ground_ok_until_s):  # a touchdown, not a contact that began where one is allowed
        out.ground_hit_at = (st.t_s, fc.mode.name)
    out.on_ground = touching
    return True


def shrink(controller: str, script: Script, failing: Callable[[Flight], bool]) -> Script:
    """A smaller script that still fails: drop actions one at a time while it does (greedy delta debugging)."""
    best = list(script)
    changed = True
    while changed:
        changed = False
        for i in range(len(best) - 1, -1, -1):
            trial = best[:i] + best[i + 1:]
            if failing(fly(controller, trial)):
                best = trial
                changed = True
    return best


def search(seeds: range, controllers: tuple[str, ...] = CONTROLLERS, n_segments: int = 40,
           report_deg: float = 40.0) -> dict[str, tuple[float, int]]:
    """Fly many seeds per controller; print each seed over `report_deg` and the worst (CPU-heavy: use nice)."""
    import time

    worst: dict[str, tuple[float, int]] = {}
    for c in controllers:
        w = (0.0, -1)
        t0 = time.perf_counter()
        for s in seeds:
            f = fly(c, random_script(s, n_segments))
            if f.max_tilt_deg > w[0]:
                w = (f.max_tilt_deg, s)
            flag = (" NON-FINITE" if f.non_finite else "") + (f" GROUND {f.ground_hit_at}" if f.ground_hit_at else "")
            if f.max_tilt_deg > report_deg or flag:
                print(f"{c} seed {s}: tilt {f.max_tilt_deg:.1f} deg at t {f.max_tilt_t_s:.2f}{flag}", flush=True)
        worst[c] = w
        print(f"{c}: {len(seeds)} seeds x {n_segments} segments, worst {w[0]:.1f} deg (seed {w[1]}), "
              f"{time.perf_counter() - t0:.0f} s", flush=True)
    return worst


if __name__ == "__main__":
    import sys

    a = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    b = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 40
    search(range(a, b), tuple(sys.argv[4].split(",")) if len(sys.argv) > 4 else CONTROLLERS, n)
