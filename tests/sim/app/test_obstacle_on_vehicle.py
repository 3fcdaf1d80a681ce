"""In process: a hovering vehicle with the largest obstacle the world stream takes placed on it gets out of it, above
the floor and within the tilt limit, with both controllers."""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.geometry import euler_from_quat
from fc.contracts.modes import Mode
from fc.contracts.types import Obstacle, WorldSnapshot
from fc.contracts.world_codec import MAX_RADIUS_M
from fc.flight.commands import Arm, Takeoff
from fc.flight.controller import FlightController
from gcs.judge import tilt_deg
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

ALT_M = 5.0
HOLD_S = 10.0


def hover(controller):
    """FlightController and plant hovering in HOLD at ALT_M over home."""
    cfg = load_config(overrides={"controller": controller})
    fc = FlightController(cfg)
    sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
    for _ in range(round(60 * cfg.control_rate_hz)):
        st = sim.state()
        if not fc.armed and fc.prearm_ok():
            assert fc.command(Arm()).name == "ACCEPTED" and fc.command(Takeoff(ALT_M)).name == "ACCEPTED"
        sim.advance(fc.step(st, None))
        if fc.mode is Mode.HOLD and abs(st.p_ned_m[2] + ALT_M) < 0.05 and math.hypot(*st.v_ned_m_s) < 0.05:
            return cfg, fc, sim
    raise AssertionError("no hover")


@pytest.mark.parametrize("controller", ["st_smc", "nt_st_smc"])
@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 0.0, -40.0), (3.0, 0.0, -5.0),
                                    (0.0, 0.0, 30.0)], ids=str)
def test_an_obstacle_placed_on_the_hovering_vehicle(controller, offset):
    cfg, fc, sim = hover(controller)
    st = sim.state()
    centre = tuple(p + o for p, o in zip(st.p_ned_m, offset))
    obstacles = (Obstacle("huge", centre, (0.0, 0.0, 0.0), MAX_RADIUS_M),)
    rr = MAX_RADIUS_M + cfg.apf.r_uav_m
    lowest, steepest, left = math.inf, 0.0, None
    for k in range(round(HOLD_S * cfg.control_rate_hz)):
        st = sim.state()
        sim.advance(fc.step(st, WorldSnapshot(st.t_s, None, obstacles)))
        lowest = min(lowest, -st.p_ned_m[2])
        steepest = max(steepest, tilt_deg(*euler_from_quat(st.q_wxyz)[:2]))
        if left is None and math.dist(st.p_ned_m, centre) > rr:
            left = k
    assert fc.armed and fc.failsafe is None
    assert lowest > 1.0, lowest
    assert steepest < cfg.position.tilt_max_deg, steepest
    # it is on its way out: outside, or at least 5 m closer to the surface than where it started
    assert left is not None or math.dist(sim.state().p_ned_m, centre) > math.dist((0.0, 0.0, 0.0), offset) + 5.0
