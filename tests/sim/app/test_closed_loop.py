"""Closed loop in the in-process simulator: hover, and the paper scenarios S1-S3 with both controllers."""

import functools
import math

import pytest

from fc.contracts.types import Reference
from sim.app.scenarios import Scenario, build_sim, metrics, run, scenario

CONTROLLERS = ("st_smc", "nt_st_smc")


@functools.cache
def result(name, controller, inner_loop="physical"):
    sc = scenario(name)
    return metrics(sc, run(sc, controller, inner_loop))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_hover_holds_within_a_centimetre_for_ten_seconds(controller):
    # Given a hover at the reference, level, rotors at hover speed
    ref = Reference((0.0, 0.0, -10.0))
    rig = build_sim(Scenario("hover", 10.0, lambda _t: ref, {}), controller, "physical")
    rig.sim.plant.set_state(p_ned_m=(0.0, 0.0, -10.0), q_wxyz=(1.0, 0.0, 0.0, 0.0))
    worst = 0.0
    # When flown for 10 s
    for _ in range(5000):
        out = rig.step(ref)
        p = rig.sim.state().p_ned_m
        worst = max(worst, math.dist(p, ref.p_ned_m))
    # Then it never leaves a 1 cm ball and the four rotors run at equal speed
    assert worst < 0.01
    m = out.actuators.motors
    assert max(m) - min(m) < 1e-6
    assert m[0] == pytest.approx(1 / math.sqrt(2), abs=1e-4)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_s1_attitude_converges_within_two_seconds_without_overshoot(controller):
    m = result("S1", controller)
    for axis in ("roll", "pitch"):
        assert m["attitude_convergence_s"][axis] < 2.0
        assert m["overshoot_pct"][axis] < 5.0
    assert m["attitude_convergence_s"]["yaw"] < 5.0


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_s2_spiral_tracking_error_after_ten_seconds(controller):
    m = result("S2", controller)
    assert m["position_rms_m"] < 0.05


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_s3_rejects_the_disturbances(controller):
    m = result("S3", controller)
    assert m["disturbance_peak_m"] < 0.10
    assert m["post_disturbance_rms_m"] < 0.02
    # and the disturbance is felt: S3 tracks worse than the undisturbed S2
    assert m["position_rms_m"] > result("S2", controller)["position_rms_m"]


@pytest.mark.parametrize("name", ("S1", "S2", "S3"))
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_ideal_inner_loop_runs_and_reports(name, controller):
    m = result(name, controller, "ideal")
    flat = [v for v in m.values() if isinstance(v, float)]
    flat += [x for v in m.values() if isinstance(v, dict) for x in v.values() if x is not None]
    assert flat and all(math.isfinite(x) for x in flat)
    if name != "S1":
        # the paper's instant inner loop tracks at least as well as the physical cascade
        assert m["position_rms_m"] < 0.05


def test_surfaces_of_inactive_channels_are_not_reported_in_s1():
    m = result("S1", "st_smc")
    assert m["surface_convergence_s"]["x"] is None and m["surface_convergence_s"]["y"] is None
    assert m["surface_convergence_s"]["roll"] is not None
