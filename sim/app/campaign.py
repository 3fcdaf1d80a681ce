"""`quadsitl campaign`: Monte Carlo over seeded variations of missions. The pure core: variation, one flight, summary.

A flight is a pure function of (mission content, seed, variation class, controller, APF variant): `fly(spec)`,
run the same by the local process pool and by Dask workers (sim.app.campaign_pool), streamed to a file by
sim.app.campaign_store. Each variation class draws from its own generator seeded by (mission, seed, class), so
the same seed gives the same world for every APF variant and every class shares the seed's obstacle timing;
`quadsitl simulate MISSION --seed N` re-flies the obstacle variation of one seed. What each class draws is in
README.md ("Campaigns").
"""

from __future__ import annotations

import dataclasses
import enum
import math
import random
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from fc.avoidance.apf import ApfConfig
from fc.contracts.mission_file import Mission, MotionSpec, parse_mission
from sim.plant.disturbances import Gust, add_wind
from sim.plant.params import derate_motor, load_profile, vary_model

VELOCITY_SCALES = (0.05, 0.1, 0.2)
RECORD_FORMAT = "quadsitl-campaign/1"  # the `format` of a campaign file's header line (campaign_store)


class VaryClass(enum.Enum):
    """What a flight varies besides nothing: each class is one arm of the campaign (its own summary rows).

    OBSTACLES is the seed's obstacle timing, spawn and target speed (`vary`); every other class flies the
    same obstacle variation plus its own draw; ALL flies all the draws at once.
    """

    OBSTACLES = "obstacles"
    SENSORS = "sensors"
    WIND = "wind"
    VEHICLE = "vehicle"
    ALL = "all"


_EXTRA = (VaryClass.SENSORS, VaryClass.WIND, VaryClass.VEHICLE)  # the draws ALL combines


class FlightStatus(enum.Enum):
    """How a flight ended: it flew (its result judged), or it raised (recorded with its traceback)."""

    OK = "ok"
    ERROR = "error"


# ---------------------------------------------------------------------------------------------- variation
def _neg(v: Any) -> Any:
    return None if v is None else tuple(-x for x in v)


def _scale_speed(m: MotionSpec, k: float) -> MotionSpec:
    if m.type == "linear" and m.velocity is not None:
        return dataclasses.replace(m, velocity=tuple(k * x for x in m.velocity))
    if m.type == "waypoints" and m.speed is not None:
        return dataclasses.replace(m, speed=k * m.speed)
    if m.type == "circle" and m.angular_speed is not None:
        return dataclasses.replace(m, angular_speed=k * m.angular_speed)
    return m


def vary(mission: Mission, seed: int) -> tuple[Mission, dict[str, Any]]:
    """The seed's obstacle variation of `mission` (NED) and a description of what was drawn.

    Each obstacle's velocity sign flips with probability 1/2, velocity_scale is drawn from VELOCITY_SCALES,
    the spawn moves up to +-1 m North and East and the target's speed scales by a factor in [0.8, 1.2].
    """
    rng = random.Random(f"{mission.name}:{seed}")
    flips = [rng.random() < 0.5 for _ in mission.obstacles.items]
    scale = rng.choice(VELOCITY_SCALES)
    dn, de = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)
    k_target = rng.uniform(0.8, 1.2)
    items = []
    for it, flip in zip(mission.obstacles.items, flips):
        if flip:
            it = dataclasses.replace(it, velocity=_neg(it.velocity),
                                     motion=None if it.motion is None else dataclasses.replace(
                                         it.motion, velocity=_neg(it.motion.velocity),
                                         angular_speed=None if it.motion.angular_speed is None
                                         else -it.motion.angular_speed))
        items.append(it)
    sp = mission.vehicle.spawn
    out = dataclasses.replace(
        mission,
        vehicle=dataclasses.replace(mission.vehicle, spawn=(sp[0] + dn, sp[1] + de, sp[2])),
        target=dataclasses.replace(mission.target, motion=_scale_speed(mission.target.motion, k_target)),
        obstacles=dataclasses.replace(mission.obstacles, items=tuple(items), velocity_scale=scale),
    )
    desc = {"seed": seed, "flips": [it.id for it, f in zip(mission.obstacles.items, flips) if f],
            "velocity_scale": scale, "spawn_offset_ne_m": [dn, de], "target_speed_factor": k_target}
    return out, desc


def class_rng(mission: Mission, seed: int, cls: VaryClass) -> random.Random:
    """The generator of one variation class's draw for one (mission, seed)."""
    return random.Random(f"{mission.name}:{seed}:{cls.value}")


# Bounds of the draws (README "Campaigns").
MASS_FACTOR = (0.8, 1.2)
INERTIA_FACTOR = (0.7, 1.3)
MOTOR_EFFICIENCY = (0.65, 1.0)
WIND_MEAN_M_S = (0.0, 3.0)  # horizontal, any direction
WIND_GUST_M_S = (0.0, 3.0)  # peak of one horizontal 1-cos gust
WIND_GUST_S = (1.0, 5.0)  # its duration
WIND_TURBULENCE_M_S = (0.0, 1.0)  # per-axis standard deviation


@dataclass(frozen=True, slots=True)
class FlightSetup:
    """Everything one flight flies besides the mission: the plant's vehicle and what the sensors are seeded with."""

    mass_factor: float = 1.0
    inertia_factors: tuple[float, float, float] = (1.0, 1.0, 1.0)
    weak_motor: int = 0
    motor_efficiency: float = 1.0
    sensor_seed: int = 0


def _draw_sensors(rng: random.Random, mission: Mission, setup: FlightSetup) -> tuple[Mission, FlightSetup,
                                                                                      dict[str, Any]]:
    seed = rng.randrange(2**31)
    return mission, dataclasses.replace(setup, sensor_seed=seed), {"sensor_seed": seed}


def _draw_wind(rng: random.Random, mission: Mission, setup: FlightSetup) -> tuple[Mission, FlightSetup,
                                                                                   dict[str, Any]]:
    speed, heading = rng.uniform(*WIND_MEAN_M_S), rng.uniform(0.0, 2.0 * math.pi)
    mean = (speed * math.cos(heading), speed * math.sin(heading), 0.0)
    peak, g_heading = rng.uniform(*WIND_GUST_M_S), rng.uniform(0.0, 2.0 * math.pi)
    g_len = rng.uniform(*WIND_GUST_S)
    g_start = rng.uniform(0.0, max(mission.duration_s - g_len, 0.0))
    gust = Gust(start_s=g_start, duration_s=g_len,
                amplitude_ned_m_s=(peak * math.cos(g_heading), peak * math.sin(g_heading), 0.0))
    sigma = rng.uniform(*WIND_TURBULENCE_M_S)
    t_seed = rng.randrange(2**31)
    raw = add_wind(mission.disturbance, mean, gust, sigma, t_seed)
    desc = {"wind_mean_ned_m_s": list(mean), "gust_start_s": g_start, "gust_duration_s": g_len,
            "gust_ned_m_s": list(gust.amplitude_ned_m_s), "turbulence_m_s": sigma, "turbulence_seed": t_seed}
    return dataclasses.replace(mission, disturbance=raw), setup, desc


def _draw_vehicle(rng: random.Random, mission: Mission, setup: FlightSetup) -> tuple[Mission, FlightSetup,
                                                                                      dict[str, Any]]:
    mass = rng.uniform(*MASS_FACTOR)
    inertia = (rng.uniform(*INERTIA_FACTOR), rng.uniform(*INERTIA_FACTOR), rng.uniform(*INERTIA_FACTOR))
    motor, eff = rng.randrange(4), rng.uniform(*MOTOR_EFFICIENCY)
    desc = {"mass_factor": mass, "inertia_factors": list(inertia), "weak_motor": motor, "motor_efficiency": eff}
    return mission, dataclasses.replace(setup, mass_factor=mass, inertia_factors=inertia, weak_motor=motor,
                                        motor_efficiency=eff), desc


Draw = Callable[[random.Random, Mission, FlightSetup], tuple[Mission, FlightSetup, dict[str, Any]]]
DRAWS: dict[VaryClass, Draw] = {VaryClass.SENSORS: _draw_sensors, VaryClass.WIND: _draw_wind,
                                VaryClass.VEHICLE: _draw_vehicle}
CLASS_DRAWS: dict[VaryClass, tuple[VaryClass, ...]] = {VaryClass.OBSTACLES: (), **{c: (c,) for c in _EXTRA},
                                                       VaryClass.ALL: _EXTRA}


def vary_flight(mission: Mission, seed: int, cls: VaryClass) -> tuple[Mission, FlightSetup, dict[str, Any]]:
    """The mission, vehicle and sensor seed one flight of class `cls` flies, and what was drawn (pure)."""
    mission, desc = vary(mission, seed)
    setup = FlightSetup(sensor_seed=seed)  # the seed also seeds the sensor noise; the sensors class draws anew
    for c in CLASS_DRAWS[cls]:
        mission, setup, drawn = DRAWS[c](class_rng(mission, seed, c), mission, setup)
        desc |= drawn
    return mission, setup, desc


# ---------------------------------------------------------------------------------------------- one flight
@dataclass(frozen=True, slots=True)
class FlightSpec:
    """One flight of a campaign, self-contained (a worker needs quadsitl, nothing else): the mission travels as
    its file's text."""

    mission_text: str
    mission_source: str  # the file name, for messages only
    mission: str  # the mission's name (the key)
    seed: int
    variation: VaryClass
    apf_variant: str
    controller: str | None = None
    sitl: bool = False
    estimator: str | None = None  # None: the fc config's (ekf)

    @property
    def key(self) -> tuple[str, str, int, str]:
        return flight_key(self.mission, self.apf_variant, self.seed, self.variation.value)


def flight_key(mission: str, apf_variant: str, seed: int, variation: str) -> tuple[str, str, int, str]:
    """What identifies a flight in a campaign (and in its file)."""
    return (mission, apf_variant, seed, variation)


def record_key(rec: dict[str, Any]) -> tuple[str, str, int, str]:
    return flight_key(rec["mission"], rec["apf_variant"], rec["seed"], rec["variation_class"])


def parse_text(text: str, source: str) -> Mission:
    """A mission from its file's text (what travels to the workers)."""
    return parse_mission(yaml.safe_load(text), source=source, apf_schema=ApfConfig)


def plant_hooks(setup: FlightSetup, profile: str = "paper") -> dict[str, Any]:
    """simulate()'s keyword arguments that fly `setup`'s vehicle: the plant's model and the weak motor."""
    motor_map = None if setup.motor_efficiency == 1.0 else (
        lambda u: derate_motor(u, setup.weak_motor, setup.motor_efficiency))
    return {"plant_model": vary_model(load_profile(profile), setup.mass_factor, setup.inertia_factors),
            "motor_map": motor_map}


def _fly_inprocess(mission: Mission, setup: FlightSetup, spec: FlightSpec) -> dict[str, Any]:
    from sim.app.simulate import simulate

    return simulate(mission, controller=spec.controller, apf_variant=spec.apf_variant, estimator=spec.estimator,
                    sensor_seed=setup.sensor_seed, **plant_hooks(setup))


def _fly_sitl(mission: Mission, setup: FlightSetup, spec: FlightSpec) -> dict[str, Any]:
    from sim.app.campaign_sitl import fly_sitl

    return fly_sitl(mission, setup, spec)


FLYERS: dict[bool, Callable[[Mission, FlightSetup, FlightSpec], dict[str, Any]]] = {False: _fly_inprocess,
                                                                                      True: _fly_sitl}
TIMING_KEYS = ("wall_time_s",)  # the only part of a flight's result that is not a function of its spec


def fly(spec: FlightSpec) -> dict[str, Any]:
    """One flight's record: the mission result (interfaces.md 1) with its key and what was drawn, or, if anything
    raised, an error record with the traceback. Never raises (a campaign outlives its flights)."""
    rec: dict[str, Any] = {"kind": "flight", "mission": spec.mission, "apf_variant": spec.apf_variant,
                           "seed": spec.seed, "variation_class": spec.variation.value}
    try:
        mission, setup, desc = vary_flight(parse_text(spec.mission_text, spec.mission_source), spec.seed,
                                           spec.variation)
        res = FLYERS[spec.sitl](mission, setup, spec)
    except Exception as exc:  # a flight that raises is data, not a crashed campaign
        return rec | {"status": FlightStatus.ERROR.value, "error": f"{type(exc).__name__}: {exc}",
                      "traceback": traceback.format_exc()}
    timing = {k: res.pop(k) for k in TIMING_KEYS if k in res}
    return rec | {"status": FlightStatus.OK.value} | res | {"variation": desc, "timing": timing}


# ---------------------------------------------------------------------------------------------- summary
def percentiles(xs: Sequence[float]) -> dict[str, float | None]:
    """p5 / p50 / p95 (linear interpolation) and the minimum; None when empty."""
    s = sorted(xs)
    if not s:
        return {"p5": None, "p50": None, "p95": None, "min": None}

    def q(p: float) -> float:
        x = p * (len(s) - 1)
        lo = math.floor(x)
        hi = min(lo + 1, len(s) - 1)
        return s[lo] + (s[hi] - s[lo]) * (x - lo)

    return {"p5": q(0.05), "p50": q(0.5), "p95": q(0.95), "min": s[0]}


def _run_key(r: dict[str, Any]) -> tuple[Any, ...]:
    return (r.get("mission", ""), r["seed"], r.get("variation_class", VaryClass.OBSTACLES.value))


def summarise(mission: str, controller: str, variant: str, runs: list[dict[str, Any]],
              worst_n: int = 5, variation: str = VaryClass.OBSTACLES.value) -> dict[str, Any]:
    """One campaign element: success rate, percentiles, worst seeds (lowest clearance first among failures).

    Flights that raised count as failures and are listed under `errors` (seed, error, traceback); the runs are
    sorted by (mission, seed, variation) and carry no timing, so a summary is the same in any completion order.
    """
    runs = sorted(runs, key=_run_key)
    errors = [r for r in runs if r.get("status", FlightStatus.OK.value) == FlightStatus.ERROR.value]
    flown = [r for r in runs if r.get("status", FlightStatus.OK.value) == FlightStatus.OK.value]
    ok = [r for r in flown if r["success"]]
    clear = [r["min_clearance_m"] for r in flown if r["min_clearance_m"] is not None]
    cap = [r["capture_time_s"] for r in flown if r["capture_time_s"] is not None]
    worst = sorted(flown, key=lambda r: (r["success"], r["min_clearance_m"] if r["min_clearance_m"] is not None
                                         else math.inf))[:worst_n]
    return {
        "mission": mission,
        "controller": controller,
        "apf_variant": variant,
        "variation_class": variation,
        "seeds": len(runs),
        "success_rate": len(ok) / len(runs) if runs else 0.0,
        "collision_rate": sum(r["collided"] for r in flown) / len(runs) if runs else 0.0,
        "error_rate": len(errors) / len(runs) if runs else 0.0,
        "min_clearance_m": percentiles(clear),
        "capture_time_s": percentiles(cap),
        "worst_seeds": [{k: r[k] for k in ("seed", "success", "collided", "min_clearance_m", "capture_time_s",
                                           "follow_max_m")} | {"variation": r["variation"]} for r in worst],
        "errors": [{k: r[k] for k in ("seed", "error", "traceback")} for r in errors],
        "runs": [{k: v for k, v in r.items() if k != "timing"} for r in runs],
    }


@dataclass(frozen=True, slots=True)
class Arm:
    """One summary row of a campaign: a mission flown with one APF variant under one variation class."""

    mission: str
    controller: str
    apf_variant: str
    variation: VaryClass


def summarise_campaign(arms: Iterable[Arm], records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One summary per arm, in the arms' order, from the flight records in any order (both backends use this)."""
    arms = list(arms)
    by_arm: dict[tuple[str, str, str], list[dict[str, Any]]] = {(a.mission, a.apf_variant, a.variation.value): []
                                                                for a in arms}
    for r in records:
        by_arm[(r["mission"], r["apf_variant"], r["variation_class"])].append(r)
    return [summarise(a.mission, a.controller, a.apf_variant, by_arm[(a.mission, a.apf_variant, a.variation.value)],
                      variation=a.variation.value) for a in arms]


def format_campaign(summaries: list[dict[str, Any]]) -> str:
    """A readable table of campaign summaries."""
    def f(x: Any) -> str:
        return "-" if x is None else f"{x:.2f}"

    head = (f"{'mission':<20}{'apf':<9}{'vary':<10}{'seeds':>6}{'success':>9}{'collide':>9}{'error':>7}"
            f"{'clear p5':>10}{'p50':>7}{'min':>7}{'capture p50':>13}{'p95':>7}   worst seeds")
    lines = [head, "-" * len(head)]
    for s in summaries:
        c, t = s["min_clearance_m"], s["capture_time_s"]
        worst = ", ".join(f"{w['seed']}{'' if w['success'] else '!'}" for w in s["worst_seeds"])
        lines.append(f"{s['mission']:<20}{s['apf_variant']:<9}{s['variation_class']:<10}{s['seeds']:>6}"
                     f"{100 * s['success_rate']:>8.1f}%{100 * s['collision_rate']:>8.1f}%"
                     f"{100 * s['error_rate']:>6.1f}%{f(c['p5']):>10}{f(c['p50']):>7}{f(c['min']):>7}"
                     f"{f(t['p50']):>13}{f(t['p95']):>7}   {worst}")
    lines.append("(! = failed; re-fly one with: quadsitl simulate MISSION --seed N --vary CLASS --apf-variant V)")
    for s in summaries:
        for e in s["errors"]:
            lines.append(f"error: {s['mission']} seed {e['seed']} ({s['variation_class']}): {e['error']}")
    return "\n".join(lines)
