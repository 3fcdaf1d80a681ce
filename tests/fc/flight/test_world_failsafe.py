"""Follow-target on the world buffer, in process on the fc's exact clock: Hold 1.002 s after the last sample, or
at once when the gcs goes away; the existing resume path afterwards."""

import math

from fc.config.tree import load_config
from fc.contracts.modes import CommandResult, Mode
from fc.contracts.types import Obstacle
from fc.contracts.world_codec import ObstaclesMsg, TargetMsg, WorldBuffer
from fc.flight.commands import Arm, SetMode, Takeoff
from fc.flight.controller import FlightController
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

TARGET = Obstacle("target", (4.0, 2.0, -5.0))


class Flight:
    """FlightController + plant; the world comes from a WorldBuffer fed at 50 Hz while `streaming`."""

    def __init__(self):
        cfg = load_config()
        self.fc = FlightController(cfg)
        self.sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
        self.buf = WorldBuffer()
        self.streaming = False
        self.seq = 0
        self.last_rx_s = math.nan
        self.steps = 0

    def step(self):
        st = self.sim.state()
        if self.streaming and self.steps % 10 == 0:  # 50 Hz on the 500 Hz grid
            self.seq += 1
            assert self.buf.offer_target(TargetMsg(self.seq, self.seq * 0.02, TARGET), st.t_s) is None
            self.last_rx_s = st.t_s
        self.sim.advance(self.fc.step(st, self.buf.snapshot(st.t_s)))
        self.steps += 1
        return st.t_s

    def fly(self, seconds, until=None):
        """Fly `seconds`, or until `until()`: then the fc time of the step that made it true."""
        t = math.nan
        for _ in range(round(seconds * 500)):
            t = self.step()
            if until is not None and until():
                return t
        assert until is None, "condition not reached"
        return t


def following():
    f = Flight()
    f.fly(5, until=f.fc.prearm_ok)
    assert f.fc.command(Arm()) is CommandResult.ACCEPTED
    assert f.fc.command(Takeoff(5.0)) is CommandResult.ACCEPTED
    f.fly(30, until=lambda: f.fc.mode is Mode.HOLD)
    f.streaming = True
    f.fly(0.1)
    assert f.fc.command(SetMode(Mode.FOLLOW_TARGET)) is CommandResult.ACCEPTED
    f.fly(15)
    assert f.fc.mode is Mode.FOLLOW_TARGET and math.dist(f.sim.state().p_ned_m, TARGET.p_ned_m) < 0.3
    return f


def test_stale_target_holds_one_period_after_1_s_of_fc_time_then_resumes():
    f = following()
    for offset in range(10):  # the last sample at every phase of the 50 Hz stream against the stop
        f.streaming = False
        t_hold = f.fly(2, until=lambda: f.fc.mode is Mode.HOLD)
        # served while at most 1 s old (interfaces.md 5: "older than 1 s" is stale): Hold one 2 ms period later
        assert round(t_hold - f.last_rx_s, 6) == 1.002
        assert "Target lost: holding" in [t for _, t in f.fc.events]
        f.fc.events.clear()
        f.streaming = True
        f.steps = offset  # the next sample on another phase of the grid
        t_back = f.fly(1, until=lambda: f.fc.mode is Mode.FOLLOW_TARGET)
        assert t_back == f.last_rx_s  # the first fresh sample resumes at once
        assert "Target back: following" in [t for _, t in f.fc.events]
        f.fly(0.5)


def test_gcs_gone_holds_on_the_same_step_and_obstacles_stay():
    f = following()
    pillar = Obstacle("pillar", (0.0, 10.0, -5.0), (0.0, 0.0, 0.0), 1.0)
    f.buf.offer_obstacles(ObstaclesMsg(1, 0.0, (pillar,)), f.sim.state().t_s)
    f.fly(0.1)
    f.streaming = False
    f.buf.clear_target()  # what WorldLink.drain does on the liveliness DELETE, before the step's snapshot
    t = f.step()
    assert f.fc.mode is Mode.HOLD and t - f.last_rx_s < 0.021  # within one 50 Hz sample period, not 1 s
    assert f.buf.snapshot(t).obstacles == (pillar,)  # kept until stale
