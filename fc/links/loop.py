"""The fc process's loop: driven by HIL_SENSOR from the sim, answering the ground stations meanwhile. I/O shell.

One thread, one `select`. The estimator is the onboard EKF (fc.estimation.ekf, the default) or the truth:
with the EKF, HIL_GPS and every HIL_SENSOR (id 0) feed the filter and HIL_STATE_QUATERNION is never read;
with the truth, HIL_STATE_QUATERNION updates the TruthEstimator. A HIL_SENSOR with id 0 runs exactly one
FlightController step on the sim's clock (after the filter took it) and is answered by exactly one
HIL_ACTUATOR_CONTROLS (zeros while disarmed), echoing its time_usec. After each filter cycle the EKF's
status goes to `FlightController.on_estimator_status`. The ground-station links are served
whenever they are readable and on a wall-clock tick (heartbeat at 1 Hz even when the sim is gone). The
sim link is retried every 0.5 s of wall time until the sim is up, and again after it drops. The optional
world source (fc --world: drain the Zenoh rings, then the fresh snapshot) is called once per control step
on the fc's clock; if it raises, that step runs without a world (counted in `world_errors`).

A HIL_SENSOR with no good state (none, rejected, or older than COM_STATE_TOUT), or with an estimate the
controller will not fly on (`fc.fly_blind`), goes with its IMU sample to the controller's `step_blind` (in the
air a blind descent, never a motor cut). The estimator's status goes to `fc.on_estimator_status` at
the filter rate (fc.estimation.ekf.EkfFeed, the same code as the in-process simulator's); the truth's
(`truth_status`) never changes and is told once, with the first fresh state.
A new sim connection while armed disarms: whatever vehicle is there now is not flown (a stall of the same
connection flies on).
"""

from __future__ import annotations

import logging
import math
import select
import time
from collections import deque
from collections.abc import Callable
from typing import Protocol

from fc.contracts.estimator_status import truth_status
from fc.contracts.hil_codec import MSG_ID_HIL_GPS, MSG_ID_HIL_SENSOR, MSG_ID_HIL_STATE_QUATERNION
from fc.contracts.hil_numbers import HIL_SENSOR_UPDATED_PRESSURE_ALT
from fc.contracts.spin_link import SpinPolicy
from fc.contracts.types import LatestSensor, SensorFields, VehicleState, WorldSnapshot
from fc.estimation.config import EkfConfig
from fc.estimation.ekf import Ekf, EkfFeed
from fc.estimation.estimator import TruthEstimator
from fc.flight.blind_descent import ImuSample
from fc.flight.controller import FlightController
from fc.flight.events import SEV_CRITICAL, SEV_INFO
from fc.links.sim_link import SimClient

log = logging.getLogger(__name__)

RECONNECT_S = 0.5
SIM_TIMEOUT_S = 0.5
GCS_PERIOD_S = 0.002  # serve the ground-station links at least this often [s wall]


class GroundStations(Protocol):
    """What the loop calls on the ground-station server (fc.mavlink.server.GcsServer)."""

    sim_link_ok: bool

    def fds(self) -> list[int]: ...

    def poll(self) -> None: ...

    def tick(self, state: VehicleState | None) -> None: ...


class LoopStats:
    """Counters of the control loop (real time: overruns and late sensor messages)."""

    __slots__ = ("intervals_s", "late", "no_state", "overruns", "sensor_rejected", "sim_connects", "sim_losses",
                 "steps", "world_errors")

    def __init__(self) -> None:
        self.steps = 0
        self.overruns = 0
        self.late = 0
        self.no_state = 0
        self.sim_connects = 0
        self.sim_losses = 0
        self.world_errors = 0  # the world source raised (the step went on without a world)
        self.sensor_rejected = 0  # HIL_SENSOR (id 0) off the sim's clock: answered with the last command, no step
        self.intervals_s: deque[float] = deque(maxlen=200_000)  # control-step intervals, wall [s], if recorded


SENSOR_JUMP_US = 1_000_000  # a HIL_SENSOR more than this after the last one (or not after it) is off the clock
SENSOR_RESTART_RUN = 25  # ... unless this many in a row agree with each other: the sim's clock restarted


class SensorClock:
    """The sim's clock as HIL_SENSOR (id 0) tells it: each time must follow the last one by at most
    SENSOR_JUMP_US. One frame off the clock (a forged or corrupt time) is refused, not a step and not a lost
    state; SENSOR_RESTART_RUN consistent frames in a row off the old clock are a restarted clock, taken. A frame
    taken but not flown on (`allow_repeat`: the estimator dropped its bad IMU sample) lets one more frame carry its
    time, so a forged bad frame sent just before the sim's own cannot displace it."""

    __slots__ = ("last_us", "repeat_us", "run", "run_us")

    def __init__(self) -> None:
        self.last_us = -1
        self.repeat_us = -1
        self.run = 0
        self.run_us = -1

    def reset(self) -> None:
        self.last_us = -1
        self.repeat_us = -1
        self.run = 0

    def allow_repeat(self) -> None:
        """The frame just taken was not flown on: one more frame of its time may be taken."""
        self.repeat_us = self.last_us

    def accept(self, time_usec: int) -> bool:
        last = self.last_us
        if last < 0 or last < time_usec <= last + SENSOR_JUMP_US:
            self.last_us = time_usec
            self.repeat_us = -1
            self.run = 0
            return True
        if time_usec == self.repeat_us and time_usec == last:
            self.repeat_us = -1
            self.run = 0
            return True
        run_us = self.run_us
        if self.run > 0 and run_us < time_usec <= run_us + SENSOR_JUMP_US:
            self.run += 1
        else:
            self.run = 1
        self.run_us = time_usec
        if self.run >= SENSOR_RESTART_RUN:
            self.last_us = time_usec
            self.run = 0
            return True
        return False


class FcLoop:
    """Wires sim link, estimator, FlightController and ground-station server together."""

    def __init__(self, fc: FlightController, sim: SimClient, estimator: TruthEstimator | Ekf, gcs: GroundStations, *,
                 lockstep: bool = True, world: Callable[[float], WorldSnapshot | None] | None = None,
                 record_intervals: bool = False, sensor: LatestSensor | None = None):
        self.fc = fc
        self.sim = sim
        self.est = estimator
        self.ekf: Ekf | None = estimator if isinstance(estimator, Ekf) else None
        self.truth: TruthEstimator | None = estimator if isinstance(estimator, TruthEstimator) else None
        # the EKF's feed, the same code as the in-process simulator's (its status told after each filter cycle)
        self.feed: EkfFeed | None = (EkfFeed(self.ekf, self._ekf_params, fc.on_estimator_status)
                                     if self.ekf is not None else None)
        self.gcs = gcs
        self.lockstep = lockstep
        self.world = world
        self.stats = LoopStats()
        self.record_intervals = record_intervals
        self._period_s = fc.cfg.control_dt_s
        self._next_connect = 0.0
        self._last_sensor_wall: float | None = None
        self._link_was_up = False
        self.clock = SensorClock()
        self._motors: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # the last command sent, and
        self._armed = False  # its armed flag (the answer to a HIL_SENSOR off the clock)
        self.spin: SpinPolicy | None = SpinPolicy() if lockstep else None  # busy-poll the sim link (lockstep)
        self.sensor = sensor if sensor is not None else LatestSensor()  # the last HIL_SENSOR taken (telemetry)
        self.stopped = False

    def _ekf_params(self) -> EkfConfig:
        return self.fc.cfg.ekf

    def stop(self) -> None:
        self.stopped = True

    def run(self, until: Callable[[], bool] | None = None) -> None:
        """Serve until `stop()` (or `until()` turns true).

        With the sim up, the loop blocks on the sim socket (the sim drives time) and serves the ground
        stations every GCS_PERIOD_S of wall time; without it, it waits on the ground-station sockets.
        """
        gcs_fds = self.gcs.fds()
        last_gcs = 0.0
        while not self.stopped and (until is None or not until()):
            now = time.monotonic()
            if not self.sim.connected and now >= self._next_connect:
                self._next_connect = now + RECONNECT_S
                self.connect_sim()
            if self.sim.connected and not self.lockstep:
                # real time: one select over every socket, so a ground-station message is answered at once
                try:
                    ready, _, _ = select.select([*gcs_fds, self.sim.fileno()], [], [], 0.05)
                except InterruptedError:
                    continue
                if self.sim.fileno() in ready:
                    self._serve_sim(0.0)
                if self.sim.connected and self._last_sensor_wall is not None:
                    if time.monotonic() - self._last_sensor_wall > SIM_TIMEOUT_S:
                        self._set_link(False, "Simulator link lost (timeout)")
                        self._last_sensor_wall = None
                if len(ready) > (self.sim.fileno() in ready):
                    self.gcs.poll()
                now = time.monotonic()
                if now - last_gcs >= GCS_PERIOD_S:
                    last_gcs = now
                    self.gcs.tick(self.est.state() if self._link_was_up else None)
                continue
            if self.sim.connected:
                self._serve_sim(GCS_PERIOD_S, self.spin)
                if not self.lockstep and self._last_sensor_wall is not None:
                    if time.monotonic() - self._last_sensor_wall > SIM_TIMEOUT_S:
                        self._set_link(False, "Simulator link lost (timeout)")
                        self._last_sensor_wall = None
                now = time.monotonic()
                if now - last_gcs < GCS_PERIOD_S:
                    continue
                wait = 0.0
            else:
                wait = 0.05
            last_gcs = now
            try:
                ready, _, _ = select.select(gcs_fds, [], [], wait)
            except InterruptedError:
                continue
            if ready:
                self.gcs.poll()
            self.gcs.tick(self.est.state() if self._link_was_up else None)

    def connect_sim(self, timeout_s: float = 0.2) -> bool:
        """Try to (re)connect the sim link; a reconnection while armed disarms (a new vehicle is not flown)."""
        if not self.sim.try_connect(timeout_s=timeout_s):
            return False
        self.stats.sim_connects += 1
        self.clock.reset()
        if self.stats.sim_connects > 1:
            self.est.reset()  # a new sim: its clock and vehicle start afresh (not a time jump of the old one)
        if self.stats.sim_connects > 1 and self.fc.armed:
            log.warning("simulator reconnected while armed: disarming")
            self.fc.simulator_reconnected()
        self._set_link(True, "Simulator connected")
        return True

    def _set_link(self, up: bool, text: str) -> None:
        if up != self._link_was_up:
            self.fc.events.append((SEV_INFO if up else SEV_CRITICAL, text))
            (log.info if up else log.warning)(text)
            if not up:
                self.stats.sim_losses += 1
        self._link_was_up = up
        self.gcs.sim_link_ok = up

    def _serve_sim(self, timeout_s: float, spin: SpinPolicy | None = None) -> None:
        frames = self.sim.recv(timeout_s, spin)
        if frames is None:
            self._set_link(False, "Simulator link lost")
            self._last_sensor_wall = None
            return
        truth, feed = self.truth, self.feed
        for f in frames:
            fields = f.fields
            if fields is None:
                continue
            if f.msgid == MSG_ID_HIL_STATE_QUATERNION:
                if truth is not None:
                    truth.update_hil_fields(fields)
            elif f.msgid == MSG_ID_HIL_GPS:
                if feed is not None:
                    feed.gps(fields)
            elif f.msgid == MSG_ID_HIL_SENSOR:
                sensor_id: int = fields[-1]
                if sensor_id == 0:
                    time_usec: int = fields[0]
                    self._control_step(time_usec, fields)
        if frames and not self._link_was_up:
            self._set_link(True, "Simulator connected")

    def _world(self, t_s: float) -> WorldSnapshot | None:
        """The world source's snapshot at fc time `t_s`; None (no world this step) if it raises."""
        assert self.world is not None
        try:
            return self.world(t_s)
        except Exception:
            self.stats.world_errors += 1
            if self.stats.world_errors in (1, 10, 100, 1000) or self.stats.world_errors % 10000 == 0:
                log.exception("world source failed (%d times)", self.stats.world_errors)
            return None

    def _control_step(self, time_usec: int, sensor: tuple) -> None:
        if not self.clock.accept(time_usec):
            self.stats.sensor_rejected += 1
            self.sim.send_actuators(time_usec, self._motors, self._armed, self.lockstep)
            return
        self.sensor.fields = sensor
        t0 = time.monotonic()
        feed = self.feed
        if feed is not None:
            if not feed.sensor(sensor):  # its sample dropped: the sim's own frame of this time may follow
                self.clock.allow_repeat()
        st = self.est.state()
        last = self._last_sensor_wall
        if last is not None:
            dt = t0 - last
            if not self.lockstep and dt > 1.5 * self._period_s:
                self.stats.late += 1
            if self.record_intervals:
                self.stats.intervals_s.append(dt)
        self._last_sensor_wall = t0
        fresh = st is not None and not abs(st.t_s - time_usec * 1e-6) > self.fc.cfg.nav.state_timeout_s
        if feed is None and fresh and st is not None and self.fc.health.status is None:
            self.fc.on_estimator_status(truth_status(st.t_s))  # the truth's status never changes: told once
        if st is None or not fresh or self.fc.fly_blind:
            if not fresh:
                self.stats.no_state += 1
            blind = self.fc.step_blind(imu_sample(time_usec, sensor, self.ekf))
            self._motors, self._armed = blind.motors, blind.armed
            self.sim.send_actuators(time_usec, blind.motors, blind.armed, self.lockstep)
            return
        world = self._world(st.t_s) if self.world is not None else None
        out = self.fc.step(st, world)
        a = out.actuators
        self._motors, self._armed = a.motors, a.armed
        self.sim.send_actuators(time_usec, a.motors, a.armed, self.lockstep)
        self.stats.steps += 1
        if not self.lockstep and time.monotonic() - t0 > self._period_s:
            self.stats.overruns += 1


def imu_sample(time_usec: int, f: tuple, ekf: Ekf | None = None) -> ImuSample:
    """The inertial part of HIL_SENSOR's decoded fields; the baro only if it is marked updated; a sensor the EKF
    judges stale as NaN (`Ekf.usable_imu`)."""
    s: SensorFields = f  # typed: compiled, the arithmetic below is native
    baro = s[12] if s[14] & HIL_SENSOR_UPDATED_PRESSURE_ALT else math.nan
    acc, gyro = (s[1], s[2], s[3]), (s[4], s[5], s[6])
    if ekf is not None:
        acc, gyro = ekf.usable_imu(acc, gyro)
    return ImuSample(time_usec * 1e-6, acc, gyro, baro)
