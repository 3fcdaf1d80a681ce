"""The fc's loop when the state goes bad in a hover, and when the sim link comes back (real sim socket).

The plant is stepped here, its frames sent to a real FcLoop over a real TCP socket (as the benchmark of one
lockstep period does), and the loop's answer drives the plant.
"""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.estimator_status import TRUTH_FLAGS, EstimatorKind, EstimatorStatus, Sensor, SensorFault
from fc.contracts.geometry import euler_from_quat
from fc.contracts.hil_codec import encode_hil_state_quaternion
from fc.contracts.modes import CommandResult, Mode
from fc.estimation.estimator import HomeOrigin, TruthEstimator
from fc.flight.commands import Arm, SetMode
from fc.flight.controller import FlightController
from fc.flight.events import SEV_CRITICAL
from fc.flight.failsafe import FailsafeReason
from fc.links.loop import FcLoop
from fc.links.sim_link import SimClient
from sim.app.bench import hovering_fc
from sim.links.sim_link import SIM_COMPID, SimServer
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import SensorConfig, Sensors

NAN4 = (math.nan,) * 4


class NoGroundStations:
    """The loop's ground-station side, absent (the control path alone)."""

    sim_link_ok = False

    def fds(self):
        return []

    def poll(self):
        pass

    def tick(self, state):
        pass


class LoopRig:
    """A hovering FlightController (Hold at 10 m) behind a real FcLoop and sim socket."""

    def __init__(self, fc_sim=None, estimator_status=None):
        """`estimator_status(t_s)`: a scripted estimator's status, told to the FlightController at the filter
        rate (every 5th period) before the loop's step, as the EKF's feed tells its own."""
        self.fc, sim = fc_sim or hovering_fc()
        self.estimator_status = estimator_status
        self.k = 0
        self.plant = sim.plant
        self.sensors = Sensors(SensorConfig(enabled=False), 500.0)
        self.server = SimServer("127.0.0.1", 0, 1)
        self.client = SimClient(*self.server.address, 1)
        self.loop = FcLoop(self.fc, self.client, TruthEstimator(HomeOrigin()), NoGroundStations())
        assert self.loop.connect_sim(1.0) and self.server.accept(1.0)
        self.t_us = round(self.plant.t_s * 1e6)
        self.last = None

    def period(self, state="good"):
        """One lockstep period: the frames (state "good", "nan": a non-unit quaternion, "none": no
        HIL_STATE_QUATERNION), the loop's step, the plant driven by the answer; returns the answer."""
        plant = self.plant
        x = plant.raw_state
        f = plant.specific_force_frd()
        p, v, q, w = (x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]), (x[10], x[11], x[12])
        truth = self.sensors.truth(p, v, NAN4 if state == "nan" else q, w, f)
        data = self.server.encode(self.t_us, truth, None, self.sensors.imu(q, w, f, 488.0 - x[2]))
        if state == "none":
            data = data[len(encode_hil_state_quaternion(0, 1, SIM_COMPID, self.t_us, *truth)):]
        assert self.server.send(data, self.t_us)
        if self.estimator_status is not None and self.k % 5 == 0:
            self.fc.on_estimator_status(self.estimator_status(self.t_us * 1e-6))
        self.k += 1
        self.loop._serve_sim(1.0, self.loop.spin)
        ans = self.server.wait_answer(None)
        assert ans is not None and ans.time_usec == self.t_us
        for _ in range(2):
            plant.step(ans.motors, 0.001)
        self.t_us += 2000
        self.last = ans
        return ans

    def close(self):
        self.client.close()
        self.server.close()


@pytest.fixture
def rig():
    r = LoopRig()
    yield r
    r.close()


@pytest.mark.parametrize("bad", ["nan", "none"])
def test_a_state_lost_in_a_hover_is_a_level_slow_descent_and_the_motors_stop_only_on_the_ground(rig, bad):
    fc, plant = rig.fc, rig.plant
    for _ in range(50):
        rig.period()
    assert fc.armed and plant.raw_state[2] < -9.0
    t_bad = plant.t_s
    t_failsafe = t_cut = None
    max_tilt = max_vd = 0.0
    spinning_on_ground = 0
    for _ in range(60 * 500):
        ans = rig.period(bad)
        x = plant.raw_state
        phi, theta, _ = euler_from_quat((x[6], x[7], x[8], x[9]))
        if t_failsafe is None and fc.failsafe is FailsafeReason.STATE_LOST:
            t_failsafe = plant.t_s
        if t_failsafe is not None:
            max_tilt = max(max_tilt, abs(phi), abs(theta))
            max_vd = max(max_vd, x[5])
        if not ans.armed:
            t_cut = plant.t_s
            break
        assert max(ans.motors) > 0.0  # never a motor cut in the air
        spinning_on_ground += plant.on_ground
    # Then the failsafe came one state timeout (COM_STATE_TOUT) after the first bad state
    timeout_s = fc.cfg.nav.state_timeout_s
    assert t_failsafe is not None and timeout_s <= t_failsafe - t_bad <= timeout_s + 0.01
    events = list(fc.events)
    assert (SEV_CRITICAL, "State lost: descending") in events
    assert (SEV_CRITICAL, "Touchdown without a state: disarmed") in events
    # and the descent stayed level and slow, and the motors stopped only on the ground
    assert math.degrees(max_tilt) < 5.0
    assert max_vd < fc.cfg.nav.land_speed_m_s + 0.3
    assert t_cut is not None and plant.on_ground and not fc.armed
    assert 0 < spinning_on_ground and spinning_on_ground * 0.002 < 6.0  # touchdown seen within a few s
    assert fc.failsafe is None  # disarmed: cleared
    for _ in range(50):  # and stay off
        assert not rig.period(bad).armed


def test_a_good_state_back_in_the_blind_descent_lands_under_control(rig):
    fc = rig.fc
    for _ in range(400):
        rig.period("nan")
    assert fc.failsafe is FailsafeReason.STATE_LOST and fc.blind.active
    assert fc.command(SetMode(Mode.HOLD)) is CommandResult.ACCEPTED  # a pilot's mode cannot fly without a state
    rig.period("nan")
    assert fc.failsafe is FailsafeReason.STATE_LOST and fc.blind.active
    rig.period()
    assert fc.failsafe is None and not fc.blind.active and fc.mode is Mode.LAND
    for _ in range(40 * 500):
        if not rig.period().armed:
            break
    assert not fc.armed and rig.plant.on_ground
    assert "Disarmed after landing" in [t for _, t in fc.events]


def test_a_state_lost_on_the_ground_keeps_the_rotors_off():
    fc = FlightController(load_config())
    sim = InProcessSim(Plant(load_profile("paper")), control_hz=fc.cfg.control_rate_hz)
    for _ in range(1000):
        sim.advance(fc.step(sim.state()))
    r = LoopRig((fc, sim))
    try:
        assert fc.landed and fc.command(Arm()) is CommandResult.ACCEPTED
        assert max(r.period().motors) > 0.0  # armed: idling
        outs = [r.period("none") for _ in range(300)]  # stale after COM_STATE_TOUT (0.5 s: 250 periods)
        assert max(outs[0].motors) > 0.0 and all(o.motors == (0.0, 0.0, 0.0, 0.0) for o in outs[260:])
        assert fc.failsafe is None and not fc.blind.active and fc.armed
    finally:
        r.close()


def test_a_new_sim_connection_while_armed_disarms_at_once(rig):
    fc = rig.fc
    rig.period()
    assert fc.armed
    rig.server.disconnect("the sim died")
    rig.loop._serve_sim(1.0, rig.loop.spin)  # the fc sees the end of the stream
    assert not rig.client.connected and fc.armed  # nothing to fly meanwhile
    assert rig.loop.connect_sim(1.0) and rig.server.accept(1.0)
    assert not fc.armed
    assert (SEV_CRITICAL, "Simulator reconnected: disarmed") in list(fc.events)
    assert not rig.period().armed


def test_the_same_connection_resuming_after_a_stall_flies_on(rig):
    fc = rig.fc
    rig.period()
    rig.loop._set_link(False, "Simulator link lost (timeout)")  # real time: no HIL_SENSOR for 0.5 s
    assert rig.period().armed and fc.armed  # the same vehicle: no motor cut in the air


@pytest.mark.parametrize("state", ["good", "none"])
def test_each_period_leaves_its_hil_sensor_for_telemetry(rig, state):
    """The loop keeps the HIL_SENSOR it took (stepped or blind) in its `sensor` holder, for HIGHRES_IMU."""
    assert rig.loop.sensor.fields is None
    for _ in range(3):
        rig.period(state)
    f = rig.loop.sensor.fields
    assert f is not None and f[0] == rig.last.time_usec  # this period's sample
    assert f[3] == pytest.approx(-9.81, abs=0.5) and f[-1] == 0  # hovering: the specific force holds up the weight


def test_a_position_estimate_lost_in_a_hover_descends_blind_and_disarms_on_the_ground():
    """The estimator (scripted: GPS lost at t_lost, its accuracy growing 2 m/s) drives the loop into PX4's Descend."""
    box = {}

    def dead_reckoning(t_s):
        t_lost = box.setdefault("t_lost", t_s + 0.1)
        eph = 0.5 + 2.0 * max(0.0, t_s - t_lost)
        gps = ((Sensor.GPS, SensorFault.TIMEOUT),) if t_s >= t_lost else ()
        return EstimatorStatus(t_s, EstimatorKind.EKF, TRUTH_FLAGS, pos_horiz_accuracy_m=eph, unhealthy=gps)

    rig = LoopRig(estimator_status=dead_reckoning)
    try:
        fc, plant = rig.fc, rig.plant
        t_blind = None
        for _ in range(60 * 500):
            ans = rig.period()
            if t_blind is None and fc.fly_blind:
                t_blind = plant.t_s
                assert fc.blind.active  # the same period flies blind
            if not ans.armed:
                break
            assert max(ans.motors) > 0.0  # never a motor cut in the air
        # Then the descent began once the accuracy passed 2.5 x COM_POS_FS_EPH (12.5 m: 6 s of dead reckoning)
        assert t_blind is not None and 6.0 <= t_blind - box["t_lost"] <= 6.1
        texts = [t for _, t in fc.events]
        assert texts.index("GNSS data fusion stopped") < texts.index("Position estimate lost: descending")
        assert "Touchdown without a position: disarmed" in texts
        assert not fc.armed and plant.on_ground and fc.failsafe is None
    finally:
        rig.close()


def test_the_truths_status_is_told_once():
    truth = LoopRig()
    try:
        for _ in range(5):
            truth.period()
        assert truth.fc.health.status.kind is EstimatorKind.TRUTH
        first = truth.fc.health.status
        truth.period()
        assert truth.fc.health.status is first  # never changes: told once
    finally:
        truth.close()
