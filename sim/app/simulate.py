"""`quadsitl simulate`: fly one mission in one process, the way the SITL stack flies it. Pure.

The gcs's flight procedure (gcs.procedure) and mission-to-config mapping (config_overrides) drive the
FlightController directly; the world is the mission's WorldScript on the mission clock, and the judge sees
the TRUE state at every control step (interfaces.md 1).

The FlightController flies on what `--estimator` names (default ekf, the fc config's EKF2_EN): the onboard
EKF fed by the sim process's own sensor models (`InProcessSim.sensor_frame`, seeded by `sensor_seed`) and
the same estimator class as in the fc process, or the truth. Without a valid estimate a period goes to
`step_blind`, as in the fc's loop. The result adds `estimator` and `estimate_error` (the estimate against
the truth over the mission; zeros on truth).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable
from typing import Any

from fc.avoidance.apf import ApfConfig
from fc.config.tree import load_config
from fc.contracts.estimate_error import EstimateError
from fc.contracts.geometry import euler_from_quat
from fc.contracts.mission_file import Mission, config_overrides, load_mission
from fc.contracts.modes import CommandResult, Mode
from fc.contracts.schema import ConfigError, from_dict
from fc.contracts.types import StepOutput, VehicleModel, VehicleState, WorldSnapshot
from fc.estimation.config import EkfConfig
from fc.estimation.ekf import Ekf, EkfFeed
from fc.estimation.estimator import HomeOrigin
from fc.flight.blind_descent import ImuSample as BlindImu
from fc.flight.commands import Arm, SetMode, Takeoff
from fc.flight.controller import FlightController
from gcs.judge import Judge, tilt_deg
from gcs.procedure import Action, FlightProcedure, Observation, Plan
from gcs.world_script import WorldScript
from sim.plant.disturbances import Disturbance, DisturbanceConfig
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import HIL_SENSOR_FIELDS_UPDATED, ImuSample, SensorConfig, Sensors

log = logging.getLogger(__name__)

PREARM_TIMEOUT_S = 10.0  # fc time: arm anyway then (the fc refuses, with its reason)
TAKEOFF_TIMEOUT_S = 120.0  # fc time by which the takeoff must be complete
MotorMap = Callable[[tuple[float, float, float, float]], tuple[float, float, float, float]]


def load_checked(path: str) -> Mission:
    """A mission file, with its `apf:` overrides checked against the planner's schema."""
    return load_mission(path, apf_schema=ApfConfig)


def nested(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """(dotted path, value) pairs as the nested mapping load_config merges (later pairs win)."""
    out: dict[str, Any] = {}
    for path, value in pairs:
        *parents, leaf = path.split(".")
        node = out
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = value
    return out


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
                 physics_hz: float = 1000.0, plant_model: VehicleModel | None = None, estimator: str | None = None,
                 sensor_seed: int = 0) -> tuple[FlightController, InProcessSim]:
    """The FlightController (model = the plant's profile, the mission's APF overrides, `estimator` overriding the
    config's) and the plant at spawn, with the sim's sensor models (noise seed `sensor_seed`, the mission's faults).

    `plant_model` (a campaign's vehicle variation) is what the plant flies instead; the fc keeps the profile's.
    """
    model = dataclasses.replace(load_profile(profile), radius_m=mission.vehicle.radius_m)
    pairs = list(config_overrides(mission, controller))
    if apf_variant is not None:
        pairs.append(("apf.variant", apf_variant))
    if estimator is not None:
        pairs.append(("estimator", estimator))
    cfg = load_config(overrides={**nested(pairs), **(fc_overrides or {})})
    cfg = dataclasses.replace(cfg, model=model)
    dist = from_dict(DisturbanceConfig, dict(mission.disturbance), source=f"{mission.source}: disturbance")
    flown = model if plant_model is None else dataclasses.replace(plant_model, radius_m=mission.vehicle.radius_m)
    plant = Plant(flown, Disturbance(dist), p_ned_m=mission.vehicle.spawn)
    sensors = Sensors(SensorConfig(seed=sensor_seed), cfg.control_rate_hz, tuple(mission.faults))
    sim = InProcessSim(plant, control_hz=cfg.control_rate_hz, physics_hz=physics_hz, sensors=sensors)
    return FlightController(cfg), sim


def feed_sensor_frame(feed: EkfFeed, sim: InProcessSim) -> ImuSample:
    """This period's frames of the in-process sim to the filter, in the sim process's order (HIL_GPS, then
    HIL_SENSOR: sim/__main__.py) and as their decoded fields (float64 here); returns the HIL_SENSOR sample."""
    imu, gps = sim.sensor_frame()
    t_us = sim.t_us
    if gps is not None:
        feed.gps((t_us, *gps))
    feed.sensor((t_us, *imu, HIL_SENSOR_FIELDS_UPDATED, 0))
    return imu


class OnboardEstimate:
    """The fc loop's estimator path in process: the EKF fed each period's sensor frame through the fc loop's own
    feed (fc.estimation.ekf.EkfFeed, the frames as the decoded HIL_GPS and HIL_SENSOR fields, float64 here), or
    the truth. `state()` is what the controller flies on."""

    def __init__(self, fc: FlightController, sim: InProcessSim, motor_map: MotorMap | None = None) -> None:
        self.fc = fc
        self.sim = sim
        self.motor_map = motor_map  # a campaign's weak motor, on the blind descent's commands too
        self.ekf: Ekf | None = None
        self.feed: EkfFeed | None = None
        if fc.cfg.estimator == "ekf":
            sc = sim.sensors.config if sim.sensors is not None else SensorConfig()
            self.ekf = Ekf(fc.cfg.ekf, HomeOrigin(sc.home_lat_deg, sc.home_lon_deg, sc.home_alt_m),
                           fc.cfg.control_rate_hz)
            self.feed = EkfFeed(self.ekf, self._ekf_params, fc.on_estimator_status)
        self._imu = BlindImu(0.0, (0.0, 0.0, -9.81), (0.0, 0.0, 0.0), math.nan)

    def _ekf_params(self) -> EkfConfig:
        return self.fc.cfg.ekf

    def state(self, truth: VehicleState) -> VehicleState | None:
        feed = self.feed
        if feed is None:
            return truth
        imu = feed_sensor_frame(feed, self.sim)
        acc, gyro = feed.ekf.usable_imu((imu[0], imu[1], imu[2]), (imu[3], imu[4], imu[5]))
        self._imu = BlindImu(self.sim.t_us * 1e-6, acc, gyro, imu[11])
        return feed.ekf.state()

    def step(self, st: VehicleState | None, world: WorldSnapshot | None) -> StepOutput | None:
        """One control step on `st`; None when there is no state (the blind step's motors are then held)."""
        if st is not None:
            return self.fc.step(st, world)
        blind = self.fc.step_blind(self._imu)
        mm = self.motor_map
        self.sim.hold(blind.motors if mm is None else mm(blind.motors))
        return None


def simulate(mission: Mission, *, controller: str | None = None, apf_variant: str | None = None,
             profile: str = "paper", fc_overrides: dict[str, Any] | None = None,
             record: list[dict[str, Any]] | None = None, plant_model: VehicleModel | None = None,
             motor_map: MotorMap | None = None, estimator: str | None = None,
             sensor_seed: int = 0) -> dict[str, Any]:
    """Fly `mission` and return the mission result of interfaces.md 1 (plus a few extra keys).

    With `record` (a list), one row per control step of the mission is appended (for plots). `plant_model`
    (build_flight) and `motor_map` (what the rotors make of the fc's commands, e.g. a weak motor:
    sim.plant.params.derate_motor) are a campaign's vehicle variation.
    """
    import time

    wall0 = time.perf_counter()
    fc, sim = build_flight(mission, controller=controller, apf_variant=apf_variant, profile=profile,
                           fc_overrides=fc_overrides, plant_model=plant_model, estimator=estimator,
                           sensor_seed=sensor_seed)
    onboard = OnboardEstimate(fc, sim, motor_map)
    err = EstimateError()
    world = WorldScript(mission)
    judge = Judge.for_mission(mission)
    r_uav = mission.vehicle.radius_m
    frozen = world.snapshot(0.0)
    proc = FlightProcedure(Plan(mission.vehicle.takeoff_alt_m, mission.duration_s,
                                prearm_timeout_s=PREARM_TIMEOUT_S, takeoff_deadline_s=TAKEOFF_TIMEOUT_S))
    commands = {Action.ARM: Arm(), Action.TAKEOFF: Takeoff(mission.vehicle.takeoff_alt_m),
                Action.START_MISSION: SetMode(Mode.FOLLOW_TARGET)}
    if onboard.ekf is None:
        fc.on_estimator_status(sim.estimator_status())  # the truth's: it never changes (told once, as the fc loop)
        if mission.faults:
            log.warning("%s: %d sensor fault(s) ignored: this flight reads the truth, not the sensors",
                        mission.source or mission.name, len(mission.faults))
    while True:
        truth = sim.state()
        st = onboard.state(truth)
        actions = proc.next(Observation(truth.t_s, fc.armed, fc.mode, fc.landed, fc.prearm_ok()))
        if Action.LAND in actions or Action.ABORT in actions:  # in process the flight ends at the duration
            break
        for action in actions:
            res = fc.command(commands[action])
            if res is not CommandResult.ACCEPTED and action is not Action.START_MISSION:
                raise ConfigError(f"{mission.source}: {type(commands[action]).__name__} refused ({res.name})")
        started = proc.started
        t_m = proc.mission_time_s(truth.t_s)
        snap = world.snapshot(t_m) if started else frozen
        out = onboard.step(st, snap)
        if started:
            observe(judge, t_m, truth.p_ned_m, truth.q_wxyz, snap, r_uav, out is not None and out.status.saturated)
            if st is not None and onboard.ekf is not None:
                err.add(truth.p_ned_m, truth.v_ned_m_s, truth.q_wxyz, st.p_ned_m, st.v_ned_m_s, st.q_wxyz)
            if record is not None:
                tgt = snap.target.p_ned_m if snap.target is not None else None
                record.append({"t": t_m, "p": truth.p_ned_m, "target": tgt,
                               "obstacles": [(o.p_ned_m, o.radius_m) for o in snap.obstacles]})
        if out is not None:
            if motor_map is not None:
                out = out._replace(actuators=out.actuators._replace(motors=motor_map(out.actuators.motors)))
            sim.advance(out)
    res = judge.result(mission.name, fc.cfg.controller, started=proc.started, sim_time_s=sim.t_s,
                       wall_time_s=time.perf_counter() - wall0)
    res.update(apf_variant=fc.cfg.apf.variant, takeoff_time_s=proc.t_start_s, apf_escapes=fc.apf.escapes,
               estimator=fc.cfg.estimator, estimate_error=err.result())
    return res
