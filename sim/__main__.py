"""`python -m sim`: the simulator process (plant + sensors behind PX4's simulator MAVLink API). I/O shell.

Lockstep by default (the sim owns time; the same commands give the same trajectory at any speed), real time
with `--speed X`; `--world` adds the referee. The clocks and options are in sim/README.md.
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import struct
import sys
import threading
import time
from collections.abc import Sequence
from types import FrameType
from typing import TYPE_CHECKING, BinaryIO

from fc.contracts.cli_args import OneLineParser
from fc.contracts.faults import FaultSpec, parse_fault
from fc.contracts.geometry import quat_from_euler
from fc.contracts.mission_file import load_mission
from fc.contracts.schema import ConfigError, from_dict
from fc.contracts.zenoh_config import add_zenoh_arguments, default_endpoint, session_config, settings_from_args
from sim.links.sim_link import BASE_PORT, MOTORS_OFF, SIM_COMPID, SimServer, SpinPolicy
from sim.plant.disturbances import Disturbance, DisturbanceConfig
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import SensorConfig, Sensors
from sim.referee import REPORT_EVERY_PERIODS, RefereeMeter, is_saturated

if TYPE_CHECKING:
    import zenoh

    from sim.links.referee_link import RefereeLink

log = logging.getLogger("sim")

ACTUATOR_TIMEOUT_WALL_S = 0.5  # real time: cut the motors after this long without HIL_ACTUATOR_CONTROLS
REALTIME_SPIN_WALL_S = 0.0003  # real time: poll (no blocking) for the last this much of a period (<= 15 %)
RESYNC_LAG_WALL_S = 1.0  # real time: re-anchor the schedule when this far behind (e.g. the process was stopped)


TRAJECTORY_RECORD = struct.Struct("<q17d")  # t_us, u1..u4, p NED, v NED, q_wxyz, w FRD (before the period)


class _Stop(BaseException):
    """Raised by the SIGINT/SIGTERM handler to unwind any blocking call."""


class _StopGuard:
    """While `active`, the signal handler only records the signal; the guarded code raises _Stop after it."""

    __slots__ = ("active", "pending")

    def __init__(self) -> None:
        self.active = False
        self.pending: int | None = None


_GUARD = _StopGuard()  # the referee's bookkeeping is not interrupted half-way (its final report stays consistent)


def build_parser(add_help: bool = True) -> argparse.ArgumentParser:
    """The simulator's command line (reused by `quadsitl sim`)."""
    p = OneLineParser(prog="python -m sim", add_help=add_help,
                       description="quadsitl simulator: quadrotor plant + sensors, PX4 simulator MAVLink API "
                                   "(TCP server; the fc connects)")
    p.add_argument("-i", "--instance", type=int, default=0, metavar="N",
                   help="instance N: TCP port 4560+N, MAVLink sysid N+1 (default 0)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=None, help="TCP port (default 4560+instance; 0: any free port)")
    p.add_argument("--lockstep", action="store_true",
                   help="the sim waits for the fc every step (default); with --speed X at most X times wall clock")
    p.add_argument("--speed", type=float, default=None, metavar="X",
                   help="real time at X times wall clock, no waiting for the fc; with --lockstep its speed limit "
                        "(PX4_SIM_SPEED_FACTOR)")
    p.add_argument("--profile", default="paper", help="vehicle: paper, paper_decimal, os4 or a YAML path")
    p.add_argument("--rate-hz", type=float, default=500.0, help="HIL_SENSOR = control rate [Hz] (default 500)")
    p.add_argument("--physics-hz", type=float, default=1000.0,
                   help="plant step rate [Hz], an integer multiple of --rate-hz (default 1000)")
    p.add_argument("--spawn", type=float, nargs=3, default=None, metavar=("N", "E", "D"),
                   help="initial position NED [m] (default 0 0 0, on the ground; D < 0 spawns hovering)")
    p.add_argument("--yaw-deg", type=float, default=0.0, help="initial heading [deg], 0 = North, 90 = East")
    p.add_argument("--seed", type=int, default=0, help="sensor noise seed (default 0)")
    p.add_argument("--no-noise", action="store_true", help="ideal sensors (no noise, no bias)")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="inject a sensor fault (repeatable), one mission-file `faults:` entry as a YAML flow mapping, "
                        "e.g. '{type: gps_loss, start_s: 20, duration_s: 30}'; types gps_loss, gps_glitch "
                        "(offset_ned_m), mag_disturbance (field_ned_gauss), stuck and nan (sensor: gyro, accel, mag, "
                        "baro, gps); added to the mission's")
    p.add_argument("--home", type=float, nargs=3, default=None, metavar=("LAT", "LON", "ALT"),
                   help="NED origin: latitude [deg], longitude [deg], altitude AMSL [m] "
                        "(default PX4 SITL 47.397742 8.545594 488.0)")
    p.add_argument("--duration-s", type=float, default=None,
                   help="stop after this much sim time [s] (default: run until stopped)")
    p.add_argument("--trajectory", metavar="PATH",
                   help="write the truth of every period (t_us, motors u1..u4, p, v, q, w) as float64 records")
    p.add_argument("--mission", metavar="FILE",
                   help="mission YAML: spawn, vehicle radius (referee) and disturbance from it (not with --spawn)")
    p.add_argument("--radius-m", type=float, default=None, metavar="R",
                   help="vehicle collision radius for the referee [m] (default: the mission's, else the profile's)")
    p.add_argument("--world", action="store_true",
                   help="referee: subscribe to the Zenoh obstacle stream of vehicle i+1, measure the true "
                        "clearance at physics rate, publish reports on quadsitl/v{i+1}/sim/referee")
    p.add_argument("--log-level", default="info", choices=("debug", "info", "warning", "error"))
    add_zenoh_arguments(p)
    return p


class SimSetup:
    """Validated settings of one simulator run (everything `main` derives from the command line)."""

    def __init__(self, args: argparse.Namespace) -> None:
        """Raise ConfigError with a one-line message for any bad value."""
        if args.instance < 0:
            raise ConfigError(f"--instance must be >= 0, got {args.instance}")
        port = BASE_PORT + args.instance if args.port is None else args.port
        if not 0 <= port <= 65535:
            raise ConfigError(f"TCP port must be in 0..65535, got {port}")
        self.host: str = args.host
        self.port: int = port
        self.sysid: int = args.instance + 1
        if self.sysid > 255:
            raise ConfigError(f"--instance must be <= 254 (MAVLink sysid = instance + 1), got {args.instance}")
        speed = args.speed
        if speed is not None and not (math.isfinite(speed) and speed > 0.0):
            raise ConfigError(f"--speed must be a finite number > 0, got {speed}")
        # real time at `speed` (None: lockstep); lockstep's limit (None: as fast as the fc answers)
        self.speed: float | None = None if args.lockstep else speed
        self.lockstep_max_speed: float | None = speed if args.lockstep else None
        rate, phys = args.rate_hz, args.physics_hz
        if not (math.isfinite(rate) and 0.0 < rate <= 10000.0):
            raise ConfigError(f"--rate-hz must be in (0, 10000], got {rate}")
        period_us = 1e6 / rate
        if abs(period_us - round(period_us)) > 1e-6:
            raise ConfigError(f"--rate-hz {rate} must give a whole number of microseconds per period")
        self.rate_hz: float = rate
        self.period_us: int = round(period_us)
        if not (math.isfinite(phys) and phys > 0.0):
            raise ConfigError(f"--physics-hz must be > 0, got {phys}")
        ratio = phys / rate
        n_sub = round(ratio)
        if n_sub < 1 or abs(ratio - n_sub) > 1e-9:
            raise ConfigError(f"--physics-hz {phys} must be an integer multiple of --rate-hz {rate}")
        self.n_sub: int = n_sub
        self.physics_hz: float = phys
        self.model = load_profile(args.profile)
        self.profile: str = args.profile
        self.disturbance: Disturbance | None = None
        self.radius_m: float = self.model.radius_m
        self.mission: str | None = args.mission
        self.faults: tuple[FaultSpec, ...] = tuple(parse_fault(text) for text in args.fault)
        spawn_arg = args.spawn
        if args.mission is not None:
            if spawn_arg is not None:
                raise ConfigError("--spawn and --mission exclude each other (the mission has the spawn)")
            mission = load_mission(args.mission)  # ConfigError names the file and the key (apf: is the fc's)
            spawn_arg = mission.vehicle.spawn
            self.radius_m = mission.vehicle.radius_m
            cfg = from_dict(DisturbanceConfig, dict(mission.disturbance), source=f"{mission.source}: disturbance")
            self.disturbance = Disturbance(cfg)
            self.faults = mission.faults + self.faults
        if args.radius_m is not None:
            if not (math.isfinite(args.radius_m) and args.radius_m >= 0.0):
                raise ConfigError(f"--radius-m must be finite and >= 0, got {args.radius_m}")
            self.radius_m = float(args.radius_m)
        spawn = tuple(float(v) for v in (spawn_arg if spawn_arg is not None else (0.0, 0.0, 0.0)))
        if not all(math.isfinite(v) for v in spawn):
            raise ConfigError(f"--spawn must be finite, got {spawn}")
        if spawn[2] > 0.0:
            raise ConfigError(f"--spawn D must be <= 0 (the ground is D = 0), got {spawn[2]}")
        self.spawn_ned_m: tuple[float, float, float] = (spawn[0], spawn[1], spawn[2])
        if not math.isfinite(args.yaw_deg):
            raise ConfigError(f"--yaw-deg must be finite, got {args.yaw_deg}")
        self.yaw_rad: float = math.radians(args.yaw_deg)
        if args.duration_s is not None and not (math.isfinite(args.duration_s) and args.duration_s > 0.0):
            raise ConfigError(f"--duration-s must be > 0, got {args.duration_s}")
        self.n_steps: int | None = None if args.duration_s is None else math.ceil(
            args.duration_s * 1e6 / self.period_us - 1e-9)
        sensor_cfg: dict[str, object] = {"enabled": not args.no_noise, "seed": args.seed}
        if args.home is not None:
            sensor_cfg.update(home_lat_deg=args.home[0], home_lon_deg=args.home[1], home_alt_m=args.home[2])
        try:
            self.sensors: SensorConfig = from_dict(SensorConfig, sensor_cfg, prefix="sensors")
        except ConfigError as exc:
            raise ConfigError(f"bad sensor option: {exc}") from exc
        self.world: bool = args.world
        self.zenoh_config: zenoh.Config | None = None
        if self.world:
            try:
                import zenoh

                settings = settings_from_args(args, default_connect=(default_endpoint(args.instance),))
                self.zenoh_config = session_config(zenoh, settings)
            except Exception as exc:  # ValueError, zenoh.ZError (a bad endpoint or config file)
                raise ConfigError(f"bad Zenoh option: {exc}") from exc


class SimWorld:
    """Plant + sensors + the sim clock in whole microseconds; builds each period's frames."""

    __slots__ = ("_alt0", "_dt_phys_s", "_faulted", "_gps_period_us", "_n_sub", "k", "period_s", "period_us",
                 "plant", "sensors", "trajectory")

    def __init__(self, plant: Plant, sensors: Sensors, period_us: int, n_sub: int) -> None:
        self.plant = plant
        self.sensors = sensors
        self.period_us = period_us
        self.period_s = period_us * 1e-6
        self._n_sub = n_sub
        self._dt_phys_s = self.period_s / n_sub
        self._gps_period_us = sensors.gps_period_us
        self._alt0 = sensors.config.home_alt_m
        self._faulted = sensors.faulted
        self.k = 0  # periods done
        self.trajectory: BinaryIO | None = None  # --trajectory: one TRAJECTORY_RECORD per period

    @property
    def t_us(self) -> int:
        """Sim time [us] of the current period (the next HIL_SENSOR)."""
        return self.k * self.period_us

    def frames(self, link: SimServer) -> bytes:
        """HIL_STATE_QUATERNION, HIL_GPS when a GPS tick falls in this period, HIL_SENSOR: for time t_us."""
        plant, sensors = self.plant, self.sensors
        x = plant.raw_state
        q = (x[6], x[7], x[8], x[9])
        w = (x[10], x[11], x[12])
        p = (x[0], x[1], x[2])
        v = (x[3], x[4], x[5])
        f = plant.specific_force_frd()
        t_us = self.k * self.period_us
        gp = self._gps_period_us
        tick = t_us // gp != (t_us - self.period_us) // gp
        f_imu = plant.imu_specific_force_frd(self.period_s)
        if self._faulted:  # fc.contracts.faults: at this period's sim time
            t_s = t_us * 1e-6
            return link.encode(t_us, sensors.truth(p, v, q, w, f), sensors.faulted_gps(t_s, p, v) if tick else None,
                               sensors.faulted_imu(t_s, q, w, f_imu, self._alt0 - x[2]))
        gps = sensors.gps(p, v) if tick else None
        return link.encode(t_us, sensors.truth(p, v, q, w, f), gps, sensors.imu(q, w, f_imu, self._alt0 - x[2]))

    def record(self, motors: Sequence[float]) -> None:
        """--trajectory: this period's record (time, motors, the state before the period)."""
        assert self.trajectory is not None
        self.trajectory.write(TRAJECTORY_RECORD.pack(self.k * self.period_us, *motors[:4], *self.plant.raw_state))

    def advance(self, motors: Sequence[float], armed: bool = False) -> None:
        """Hold `motors` (u_1..u_4) over one period of plant steps (`armed`: for the referee only)."""
        if self.trajectory is not None:
            self.record(motors)
        step, dt = self.plant.step, self._dt_phys_s
        for _ in range(self._n_sub):
            step(motors, dt)
        self.k += 1


class RefereeWorld(SimWorld):
    """SimWorld with the referee: the obstacle stream drained each period, the meter fed after every plant step."""

    __slots__ = ("referee",)

    def __init__(self, plant: Plant, sensors: Sensors, period_us: int, n_sub: int, referee: RefereeLink) -> None:
        super().__init__(plant, sensors, period_us, n_sub)
        self.referee = referee

    def advance(self, motors: Sequence[float], armed: bool = False) -> None:
        """Hold `motors` over one period; measure after every step; a report every REPORT_EVERY_PERIODS."""
        ref = self.referee
        meter = ref.meter
        k, plant = self.k, self.plant
        t0_s = k * self.period_us / 1e6
        ref.drain(t0_s)
        if self.trajectory is not None:
            self.record(motors)
        step, observe, dt = plant.step, meter.observe, self._dt_phys_s
        for j in range(1, self._n_sub + 1):  # a stop here leaves the period uncommitted (not reported)
            step(motors, dt)
            observe(t0_s + j * dt, plant.raw_state)
        guard = _GUARD
        guard.active = True
        try:  # the period's bookkeeping and its report: all or nothing
            self.k = k = k + 1
            meter.end_period(k * self.period_us / 1e6, is_saturated(motors, armed))
            if meter.pending:
                ref.log_events()
            if k % REPORT_EVERY_PERIODS == 0:
                ref.publish()
        finally:
            guard.active = False
        if guard.pending is not None:
            raise _Stop(guard.pending)


def build_world(setup: SimSetup, referee: RefereeLink | None = None) -> SimWorld:
    """The plant at the spawn point (hovering if spawned in the air: rotors at hover speed) and its sensors;
    a RefereeWorld when `referee` is given."""
    model = setup.model
    airborne = setup.spawn_ned_m[2] < 0.0
    plant = Plant(model, setup.disturbance, p_ned_m=setup.spawn_ned_m,
                  q_wxyz=quat_from_euler(0.0, 0.0, setup.yaw_rad),
                  omega_rad_s=(model.omega_hover_rad_s,) * 4 if airborne else None)
    sensors = Sensors(setup.sensors, setup.rate_hz, setup.faults)
    for fault in setup.faults:
        log.info("fault: %s from %.3f s to %.3f s of sim time", fault, fault.start_s, fault.end_s)
    if referee is not None:
        return RefereeWorld(plant, sensors, setup.period_us, setup.n_sub, referee)
    return SimWorld(plant, sensors, setup.period_us, setup.n_sub)


def build_meter(setup: SimSetup) -> RefereeMeter:
    """The referee's meter for this run (vehicle radius, spawn at sim time 0)."""
    return RefereeMeter(setup.radius_m, setup.spawn_ned_m, 0.0)


def _done(world: SimWorld, n_steps: int | None) -> bool:
    return n_steps is not None and world.k >= n_steps


def _log_lockstep(k_steps: int, wall_s: float, period_s: float) -> None:
    if k_steps > 0 and wall_s > 0.0:
        log.info("lockstep: %d steps in %.3f s wall: %.0f steps/s, %.1fx real time", k_steps, wall_s,
                 k_steps / wall_s, k_steps * period_s / wall_s)


def clock_words(setup: SimSetup) -> str:
    """The clock in words, for the log."""
    if setup.speed is not None:
        return f"real time x{setup.speed:g}"
    cap = setup.lockstep_max_speed
    return "lockstep" if cap is None else f"lockstep, at most x{cap:g} real time"


def run_lockstep(link: SimServer, world: SimWorld, n_steps: int | None, max_speed: float | None = None) -> None:
    """Lockstep clock (module docstring); returns after n_steps periods (None: never). `max_speed`: sim time
    runs at most that many times wall clock (a period ends no earlier than period / max_speed of wall time
    after the lockstep began, on absolute deadlines; None: as fast as the fc answers)."""
    sleep, monotonic = time.sleep, time.monotonic
    dt_wall = world.period_s / max_speed if max_speed is not None else 0.0
    frames = world.frames(link)
    freewheel = True
    fw_deadline = 0.0
    ls_wall = 0.0  # wall time and period count when this connection's lockstep started
    ls_k = -1
    try:
        while not _done(world, n_steps):
            if not link.connected:
                if ls_k >= 0:
                    _log_lockstep(world.k - ls_k, time.monotonic() - ls_wall, world.period_s)
                    ls_k = -1
                link.accept(None)  # time stands still until an fc connects
                freewheel = True
                fw_deadline = time.monotonic()
            if not link.send(frames, world.t_us):
                continue  # gone: re-send the same instant to the next fc
            if freewheel:
                fw_deadline += world.period_s
                while link.latest is None and link.connected:
                    remaining = fw_deadline - time.monotonic()
                    if remaining <= 0.0:
                        break
                    link.receive(remaining)
                if not link.connected:
                    continue
                if link.latest is None:  # no actuator message yet: freewheel with the motors off
                    world.advance(MOTORS_OFF)
                    frames = world.frames(link)
                    continue
                freewheel = False
                ls_wall, ls_k = time.monotonic(), world.k
                log.info("lockstep: first HIL_ACTUATOR_CONTROLS at t = %.3f s; the sim now waits for the fc",
                         world.t_us * 1e-6)
            ans = link.wait_answer(None)
            if ans is None:
                continue  # disconnected while waiting: keep the state, wait for the next fc
            world.advance(ans.motors, ans.armed)
            frames = world.frames(link)
            if dt_wall > 0.0:
                ahead = ls_wall + (world.k - ls_k) * dt_wall - monotonic()
                if ahead > 0.0:
                    sleep(ahead)
    finally:
        if ls_k >= 0:
            _log_lockstep(world.k - ls_k, time.monotonic() - ls_wall, world.period_s)


def _pace(link: SimServer, deadline: float, spin_s: float) -> None:
    """Serve the link until the time.monotonic() `deadline`: block (select, microsecond timeouts) until
    spin_s before it, then poll without blocking, so the period ends on time even when a timer wake-up is
    late; one last poll at or after the deadline."""
    monotonic = time.monotonic
    while True:
        remaining = deadline - monotonic()
        if remaining > spin_s:
            if not link.wait_readable(remaining - spin_s):
                continue
        if link.connected:
            link.receive(0.0)
        else:
            link.accept(0.0)
        if remaining <= 0.0:
            return


def run_realtime(link: SimServer, world: SimWorld, speed: float, n_steps: int | None) -> None:
    """Real-time clock at `speed` times wall clock (module docstring); returns after n_steps periods."""
    dt_wall = world.period_s / speed
    spin = SpinPolicy(min(REALTIME_SPIN_WALL_S, 0.15 * dt_wall))  # no spin while the machine is crowded
    t0 = time.monotonic()
    k0 = world.k
    cut = True
    late = 0
    while not _done(world, n_steps):
        frames = world.frames(link)
        if link.connected:
            link.send(frames, world.t_us)
        deadline = t0 + (world.k - k0 + 1) * dt_wall
        _pace(link, deadline, spin.budget_s())
        now = time.monotonic()
        latest = link.latest
        armed = False
        if latest is not None and now - latest.wall_s <= ACTUATOR_TIMEOUT_WALL_S:
            motors = latest.motors
            armed = latest.armed
            if cut:
                cut = False
                log.info("real time: motor commands from the fc at t = %.3f s", world.t_us * 1e-6)
        else:
            motors = MOTORS_OFF
            if not cut:
                cut = True
                log.warning("real time: no HIL_ACTUATOR_CONTROLS for %.1f s (wall): motors cut at t = %.3f s",
                            ACTUATOR_TIMEOUT_WALL_S, world.t_us * 1e-6)
        world.advance(motors, armed)
        if now - deadline > RESYNC_LAG_WALL_S:
            late += 1
            log.warning("real time: %.2f s behind the schedule; re-anchoring (%d times)", now - deadline, late)
            t0 = now
            k0 = world.k


def _install_signals() -> dict[int, object]:
    """SIGINT/SIGTERM raise _Stop (interrupting any blocking socket call); returns the old handlers."""
    if threading.current_thread() is not threading.main_thread():
        return {}

    def handler(signum: int, frame: FrameType | None) -> None:
        if _GUARD.active:
            _GUARD.pending = signum
            return
        raise _Stop(signum)

    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        old[sig] = signal.signal(sig, handler)
    return old


def _restore_signals(old: dict[int, object]) -> None:
    for sig, h in old.items():
        signal.signal(sig, h)  # type: ignore[arg-type]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the simulator; 0 on a clean stop (SIGINT/SIGTERM or --duration-s), 2 on bad input, 1 on I/O errors."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2, already printed as one line)
        return int(exc.code or 0)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s sim %(levelname)s: %(message)s")
    logging.getLogger("sim").setLevel(args.log_level.upper())  # also when a caller configured logging first
    try:
        setup = SimSetup(args)
    except ConfigError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    old = _install_signals()
    link: SimServer | None = None
    wall0, cpu0 = time.monotonic(), time.process_time()
    world: SimWorld | None = None
    session: zenoh.Session | None = None
    referee: RefereeLink | None = None
    try:
        try:
            link = SimServer(setup.host, setup.port, setup.sysid, SIM_COMPID)
        except OSError as exc:
            print(f"{parser.prog}: error: cannot listen on {setup.host}:{setup.port}: {exc.strerror or exc}",
                  file=sys.stderr)
            return 1
        if setup.world:
            import zenoh

            from sim.links.referee_link import RefereeLink

            try:
                session = zenoh.open(setup.zenoh_config)
            except Exception as exc:  # zenoh.ZError: e.g. a listen endpoint that is taken
                print(f"{parser.prog}: error: cannot open the Zenoh session ({exc})", file=sys.stderr)
                return 1
            referee = RefereeLink(session, setup.sysid, build_meter(setup))
        world = build_world(setup, referee)
        if args.trajectory:
            world.trajectory = open(args.trajectory, "wb")
        host, port = link.address
        log.info("listening on %s:%d (sysid %d, compid %d), %s, profile %s, %g Hz control / %g Hz physics, "
                 "spawn NED %s m", host, port, setup.sysid, SIM_COMPID,
                 clock_words(setup), setup.profile,
                 setup.rate_hz, setup.physics_hz, setup.spawn_ned_m)
        wall0, cpu0 = time.monotonic(), time.process_time()
        if setup.speed is None:
            run_lockstep(link, world, setup.n_steps, setup.lockstep_max_speed)
        else:
            run_realtime(link, world, setup.speed, setup.n_steps)
        log.info("done: %.3f s of sim time", world.t_us * 1e-6)
    except _Stop as stop:
        log.info("stopping (signal %s)", stop.args[0] if stop.args else "?")
    finally:
        # no second signal may interrupt the cleanup
        for sig in old:
            signal.signal(sig, signal.SIG_IGN)
        if world is not None and world.trajectory is not None:
            world.trajectory.close()
        if referee is not None:
            _final_report(referee)
        if session is not None:
            session.close()
        if link is not None:
            link.close()
            if world is not None:
                _log_stats(link, world, time.monotonic() - wall0, time.process_time() - cpu0)
        _restore_signals(old)
    return 0


def _final_report(referee: RefereeLink) -> None:
    """Publish the report of the periods since the last one (possibly none), log the summary, undeclare."""
    try:
        if referee.meter.pending:
            referee.log_events()
        r = referee.publish()
        if r is not None:
            log.info("referee: final report %d at t = %.3f s: min clearance %s, collided %s", r.seq, r.t1_s,
                     "none" if r.min_clearance_m is None else f"{r.min_clearance_m:.3f} m", r.collided)
        log.info("referee: %s", referee.summary())
    except Exception as exc:  # zenoh.ZError: the final report is best effort once the session is failing
        log.warning("referee: final report not sent: %s", exc)
    finally:
        referee.close()


def _log_stats(link: SimServer, world: SimWorld, wall_s: float, cpu_s: float) -> None:
    st = link.stats
    sim_s = world.t_us * 1e-6
    log.info("stats: %d periods, %.3f s sim in %.3f s wall (%.1fx), %.1f us CPU per period; %d connections, "
             "%d actuator msgs, %d stale, %d other msgs, %d frames dropped %s",
             world.k, sim_s, wall_s, sim_s / wall_s if wall_s > 0 else 0.0,
             cpu_s / world.k * 1e6 if world.k else 0.0, st.connections, st.actuator_msgs, st.stale_answers,
             st.other_msgs, link.dropped_frames(), link.drops())
    if link.spin is not None and link.spin.hits + link.spin.misses:
        log.info("lockstep spin: %d waits answered while polling, %d blocked", link.spin.hits, link.spin.misses)


if __name__ == "__main__":
    sys.exit(main())
