"""Flights on the onboard EKF in process: the result JSON says which estimator flew and how far it was from the
truth, a paper mission on the EKF flies as it does on the truth, and a comparison scenario on the EKF."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sim.app.scenarios import metrics, run, scenario
from sim.app.simulate import load_checked, simulate

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
ERROR_KEYS = {"pos_rms_m", "pos_max_m", "vel_rms_m_s", "att_rms_deg"}


@pytest.fixture(scope="module")
def m1_flights() -> dict[str, dict]:
    mission = load_checked(str(MISSIONS / "paper-m1.yaml"))
    return {est: simulate(mission, estimator=est) for est in ("ekf", "truth")}


def test_the_result_names_the_estimator_and_its_error(m1_flights):
    ekf, truth = m1_flights["ekf"], m1_flights["truth"]
    assert ekf["estimator"] == "ekf" and truth["estimator"] == "truth"
    assert set(ekf["estimate_error"]) == set(truth["estimate_error"]) == ERROR_KEYS
    assert all(v == 0.0 for v in truth["estimate_error"].values())
    e = ekf["estimate_error"]
    # issue 14's goals with the default sensor noise: position RMS < 0.5 m, attitude RMS < 1 deg
    assert 0.0 < e["pos_rms_m"] < 0.5 and e["pos_max_m"] < 1.0 and e["vel_rms_m_s"] < 0.2 and e["att_rms_deg"] < 1.0


def test_a_paper_mission_on_the_ekf_flies_as_on_the_truth(m1_flights):
    ekf, truth = m1_flights["ekf"], m1_flights["truth"]
    assert ekf["success"] and not ekf["collided"]
    assert ekf["min_clearance_m"] == pytest.approx(truth["min_clearance_m"], abs=0.15)
    assert ekf["capture_time_s"] == pytest.approx(truth["capture_time_s"], abs=1.0)
    assert ekf["follow_max_m"] < truth["follow_max_m"] + 0.5
    assert ekf["max_tilt_deg"] < truth["max_tilt_deg"] + 5.0


def test_a_scenario_flown_on_the_ekf_tracks_like_the_truth():
    sc = scenario("S1")
    rigs: list = []
    m_ekf = metrics(sc, run(sc, "nt_st_smc", estimator="ekf", rig_out=rigs))
    m_truth = metrics(sc, run(sc, "nt_st_smc"))
    e = rigs[0].error.result()
    assert e["att_rms_deg"] < 1.0 and e["pos_rms_m"] < 0.5
    # started from the scenario's tilted hover, the attitude converges within the paper's 2 s as on the truth (the
    # last crossing of the 0.01 rad floor comes later: the estimate's own error is about half of that)
    for axis in ("roll", "pitch"):
        assert m_truth["attitude_convergence_s"][axis] < 1.0 and m_ekf["attitude_convergence_s"][axis] < 2.0
    assert math.isfinite(m_ekf["position_rms_m"]) and m_ekf["position_rms_m"] < m_truth["position_rms_m"] + 0.3
