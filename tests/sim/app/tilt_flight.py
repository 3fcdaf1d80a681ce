"""Random hostile flights for the tilt property: offboard bursts, mode switches and a jumping target, seeded.

One flight = the in-process stack (the FlightController and the plant of the SITL stack, no sockets) taken
off to a hover, then driven through a seeded random sequence of segments; each segment holds one action for a
few hundred ms. `fly(seed, controller, n_segments)` returns the worst tilt, whether anything went non-finite,
and whether the vehicle touched the ground while not landing. `python -m tests.sim.app.tilt_flight` searches.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import random
from dataclasses import dataclass, field

from fc.config.tree import load_config
from fc.contracts.geometry import euler_from_quat
from fc.contracts.modes import Mode
from fc.contracts.types import Obstacle, OffboardSetpoint, VehicleState, WorldSnapshot
from fc.flight.commands import Arm, SetMode, Takeoff
from fc.flight.controller import FlightController
from fc.mavlink.offboard import MAX_ACCEL_M_S2, MAX_HORIZONTAL_SPEED_M_S, MAX_VERTICAL_SPEED_M_S
from sim.plant.disturbances import Disturbance, DisturbanceConfig
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

HOVER_ALT_M = 10.0
SEG_MIN_S, SEG_MAX_S = 0.1, 0.6  # one action lasts this long
POS_RANGE_M = 200.0  # position setpoints drawn within +-this (the offboard bound is far wider; the leash makes it moot)
LANDING_MODES = (Mode.LAND, Mode.RTL)  # RTL ends in a landing


@dataclass
class Flight:
    """What one random flight met."""

    max_tilt_deg: float = 0.0
    max_tilt_t_s: float = 0.0
    non_finite: bool = False
    ground_hit: bool = False
    ground_hit_at: tuple[float, str] | None = None  # when and in which mode
    log: list[tuple[float, str]] = field(default_factory=list)


def tilt_deg(q_wxyz: tuple[float, float, float, float]) -> float:
    phi, theta, _ = euler_from_quat(q_wxyz)
    return math.degrees(math.acos(max(-1.0, min(1.0, math.cos(phi) * math.cos(theta)))))


@functools.cache
def _hover(controller: str) -> tuple[FlightController, InProcessSim]:
    """The stack armed and taken off to HOVER_ALT_M, settled in Hold (built once per controller, then copied)."""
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
    """A fresh copy of the hovering stack."""
    return copy.deepcopy(_hover(controller))


def _vec(rng: random.Random, lim: float) -> tuple[float, float, float]:
    return (rng.uniform(-lim, lim), rng.uniform(-lim, lim), rng.uniform(-lim, lim))


def _extreme(rng: random.Random, lim: float) -> float:
    """Mostly the limit itself (bursts of extreme values), sometimes anything below."""
    return rng.choice((lim, -lim, lim * 0.999, rng.uniform(-lim, lim)))


def random_velocity(rng: random.Random) -> tuple[float, float, float]:
    ang = rng.uniform(-math.pi, math.pi)
    vh = abs(_extreme(rng, MAX_HORIZONTAL_SPEED_M_S))
    return (vh * math.cos(ang), vh * math.sin(ang), _extreme(rng, MAX_VERTICAL_SPEED_M_S))


def random_accel(rng: random.Random) -> tuple[float, float, float]:
    a = _vec(rng, 1.0)
    n = math.sqrt(sum(x * x for x in a)) or 1.0
    mag = abs(_extreme(rng, MAX_ACCEL_M_S2))
    return (a[0] / n * mag, a[1] / n * mag, a[2] / n * mag)


def random_setpoint(rng: random.Random, p_ned_m: tuple[float, float, float]) -> OffboardSetpoint:
    """Position, velocity, acceleration, yaw and yaw rate, and their mixes, up to the offboard limits."""
    kind = rng.choice(("p", "v", "a", "pv", "va", "pva", "pa"))
    p = v = a = None
    if "p" in kind:
        p = (p_ned_m[0] + _extreme(rng, POS_RANGE_M), p_ned_m[1] + _extreme(rng, POS_RANGE_M),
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


class TargetScript:
    """A follow target that jumps, moves fast, and appears and disappears."""

    def __init__(self, rng: random.Random, p0: tuple[float, float, float]) -> None:
        self.rng = rng
        self.p = p0
        self.v = (0.0, 0.0, 0.0)
        self.visible = True

    def change(self) -> None:
        rng = self.rng
        r = rng.random()
        if r < 0.3:  # jump
            self.p = (self.p[0] + _extreme(rng, 100.0), self.p[1] + _extreme(rng, 100.0),
                      -HOVER_ALT_M - rng.uniform(-8.0, 30.0))
        elif r < 0.6:  # fast
            self.v = random_velocity(rng)
        elif r < 0.8:
            self.visible = not self.visible
        else:
            self.v = (0.0, 0.0, 0.0)

    def snapshot(self, t_s: float, dt_s: float) -> WorldSnapshot:
        self.p = (self.p[0] + self.v[0] * dt_s, self.p[1] + self.v[1] * dt_s, self.p[2] + self.v[2] * dt_s)
        tgt = Obstacle("target", self.p, self.v, 0.0) if self.visible else None
        return WorldSnapshot(t_s, tgt)


def fly(seed: int, controller: str, n_segments: int = 40) -> Flight:
    """One seeded random flight from the hover; the worst of what it met."""
    rng = random.Random(seed)
    fc, sim = hover(controller)
    st = sim.state()
    target = TargetScript(rng, st.p_ned_m)
    out = Flight()
    dt = sim.control_dt_s
    sp: OffboardSetpoint | None = None
    for _ in range(n_segments):
        r = rng.random()
        if r < 0.55:
            sp = random_setpoint(rng, sim.state().p_ned_m)
            out.log.append((sim.t_s, f"setpoint {sp}"))
        elif r < 0.85:
            mode = rng.choice(MODES)
            if mode is Mode.OFFBOARD and sp is None:
                sp = random_setpoint(rng, sim.state().p_ned_m)
                fc.set_offboard_setpoint(sp)
            res = fc.command(SetMode(mode))
            out.log.append((sim.t_s, f"mode {mode.name} {res.name}"))
        else:
            target.change()
            out.log.append((sim.t_s, f"target p={target.p} v={target.v} visible={target.visible}"))
        seg_steps = round(rng.uniform(SEG_MIN_S, SEG_MAX_S) / dt)
        for _ in range(seg_steps):
            st = sim.state()
            if sp is not None:
                fc.set_offboard_setpoint(sp)
            o = fc.step(st, target.snapshot(st.t_s, dt))
            if not _check(out, st, fc, o.actuators.motors):
                return out
            sim.advance(o)
    return out


def _check(out: Flight, st: VehicleState, fc: FlightController, motors: tuple[float, ...]) -> bool:
    """Record the step; False to stop (non-finite)."""
    vals = (*st.p_ned_m, *st.v_ned_m_s, *st.q_wxyz, *st.w_frd_rad_s, *motors)
    if not all(math.isfinite(x) for x in vals):
        out.non_finite = True
        return False
    t = tilt_deg(st.q_wxyz)
    if t > out.max_tilt_deg:
        out.max_tilt_deg, out.max_tilt_t_s = t, st.t_s
    if st.p_ned_m[2] > -0.05 and not fc.landed and fc.mode not in LANDING_MODES and fc.armed:
        if not out.ground_hit:
            out.ground_hit_at = (st.t_s, fc.mode.name)
        out.ground_hit = True
    return True


def search(seeds: range, controllers: tuple[str, ...] = ("st_smc", "nt_st_smc"), n_segments: int = 40) -> None:
    """Fly many seeds and print the worst tilt per controller (CPU-heavy: run with nice)."""
    import time

    for c in controllers:
        worst = (0.0, -1)
        t0 = time.perf_counter()
        for s in seeds:
            f = fly(s, c, n_segments)
            if f.max_tilt_deg > worst[0]:
                worst = (f.max_tilt_deg, s)
            flag = " NONFINITE" if f.non_finite else ""
            flag += f" GROUND {f.ground_hit_at}" if f.ground_hit else ""
            if f.max_tilt_deg > 40.0 or flag:
                print(f"{c} seed {s}: tilt {f.max_tilt_deg:.1f} deg at t {f.max_tilt_t_s:.2f}{flag}", flush=True)
        print(f"{c}: {len(seeds)} seeds, worst {worst[0]:.1f} deg (seed {worst[1]}), "
              f"{time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    import sys

    a = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    b = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 40
    search(range(a, b), tuple(sys.argv[4].split(",")) if len(sys.argv) > 4 else ("st_smc", "nt_st_smc"), n)
