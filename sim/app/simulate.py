"""`quadsitl simulate`: fly one mission in one process, the way the SITL stack flies it. Pure.

Spawn on the ground, arm, take off to `takeoff_alt_m`, then start the mission clock and switch to
Follow-target; the world (target and obstacles) is the mission's WorldScript evaluated on the mission
clock, exactly what the gcs streams. The referee measures the clearance from the TRUE state against the
TRUE obstacles at every control step (interfaces.md 1) and the follow figures from capture + 5 s on.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from fc.avoidance.apf import ApfConfig
from fc.config.tree import load_config
from fc.contracts.geometry import euler_from_quat
from fc.contracts.mission_file import Mission, load_mission
from fc.contracts.modes import Mode
from fc.contracts.schema import ConfigError, from_dict
from fc.contracts.types import WorldSnapshot
from fc.flight.commands import Arm, SetMode, Takeoff
from fc.flight.controller import FlightController
from gcs.judge import Judge, tilt_deg
from gcs.world_script import WorldScript
from sim.plant.disturbances import Disturbance, DisturbanceConfig
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

TAKEOFF_TIMEOUT_S = 120.0


def load_checked(path: str) -> Mission:
    """A mission file, with its `apf:` overrides checked against the planner's schema."""
    return load_mission(path, apf_schema=ApfConfig)


def observe(judge: Judge, t_mission_s: float, p: Any, q: Any, world: WorldSnapshot, r_uav_m: float,
            saturated: bool) -> None:
    """One control step of truth for the judge: clearance to every obstacle, target distance, tilt."""
    judge.obstacles(p, world.obstacles, r_uav_m)
    if world.target is not None:
        judge.target_distance(t_mission_s, math.dist(p, world.target.p_ned_m))
    phi, theta, _ = euler_from_quat(q)
    judge.attitude(tilt_deg(phi, theta), int(saturated))


def build_flight(mission: Mission, *, controller: str | None = None, apf_variant: str | None = None,
                 profile: str = "paper", fc_overrides: dict[str, Any] | None = None,
                 physics_hz: float = 1000.0) -> tuple[FlightController, InProcessSim]:
    """The FlightController (model = the plant's profile, the mission's APF overrides) and the plant at spawn."""
    model = dataclasses.replace(load_profile(profile), radius_m=mission.vehicle.radius_m)
    apf = dict(mission.apf)
    apf["r_uav_m"] = mission.vehicle.radius_m
    if apf_variant is not None:
        apf["variant"] = apf_variant
    overrides: dict[str, Any] = {"controller": controller or mission.controller, "apf": apf, **(fc_overrides or {})}
    cfg = load_config(overrides=overrides)
    cfg = dataclasses.replace(cfg, model=model)
    dist = from_dict(DisturbanceConfig, dict(mission.disturbance), source=f"{mission.source}: disturbance")
    plant = Plant(model, Disturbance(dist), p_ned_m=mission.vehicle.spawn)
    sim = InProcessSim(plant, control_hz=cfg.control_rate_hz, physics_hz=physics_hz)
    return FlightController(cfg), sim


def simulate(mission: Mission, *, controller: str | None = None, apf_variant: str | None = None,
             profile: str = "paper", fc_overrides: dict[str, Any] | None = None,
             record: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """Fly `mission` and return the mission result of interfaces.md 1 (plus a few extra keys).

    With `record` (a list), one row per control step of the mission is appended (for plots).
    """
    import time

    wall0 = time.perf_counter()
    fc, sim = build_flight(mission, controller=controller, apf_variant=apf_variant, profile=profile,
                           fc_overrides=fc_overrides)
    world = WorldScript(mission)
    judge = Judge.for_mission(mission)
    r_uav = mission.vehicle.radius_m
    frozen = world.snapshot(0.0)
    # The gcs's script: arm, take off, wait for the climb, then start the mission clock in Follow-target.
    for _ in range(round(10.0 / sim.control_dt_s)):  # the land detector confirms we are on the ground
        sim.advance(fc.step(sim.state(), frozen))
        if fc.prearm_ok():
            break
    for cmd in (Arm(), Takeoff(mission.vehicle.takeoff_alt_m)):
        res = fc.command(cmd)
        if res != 0:
            raise ConfigError(f"{mission.source}: {type(cmd).__name__} refused ({res.name})")
    t_start: float | None = None
    t_limit = TAKEOFF_TIMEOUT_S
    while True:
        st = sim.state()
        if t_start is None:
            if fc.mode is Mode.HOLD and not fc.landed:
                t_start = st.t_s
                fc.command(SetMode(Mode.FOLLOW_TARGET))
            elif st.t_s > t_limit:
                break
        t_m = 0.0 if t_start is None else st.t_s - t_start
        if t_start is not None and t_m >= mission.duration_s:
            break
        snap = world.snapshot(t_m) if t_start is not None else frozen
        out = fc.step(st, snap)
        if t_start is not None:
            observe(judge, t_m, st.p_ned_m, st.q_wxyz, snap, r_uav, out.status.saturated)
            if record is not None:
                tgt = snap.target.p_ned_m if snap.target is not None else None
                record.append({"t": t_m, "p": st.p_ned_m, "target": tgt,
                               "obstacles": [(o.p_ned_m, o.radius_m) for o in snap.obstacles]})
        sim.advance(out)
    res = judge.result(mission.name, fc.cfg.controller, started=t_start is not None, sim_time_s=sim.t_s,
                       wall_time_s=time.perf_counter() - wall0)
    res.update(apf_variant=fc.cfg.apf.variant, takeoff_time_s=t_start, apf_escapes=fc.apf.escapes)
    return res
