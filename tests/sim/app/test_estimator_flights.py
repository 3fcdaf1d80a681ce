"""Flights in process: the result JSON says which estimator flew (zeros for the truth), a comparison scenario
on the EKF tracks as on the truth, and the gyro low-pass and the output predictor take chattering out. (The paper
missions on the EKF: test_missions_inprocess.py.)"""

from __future__ import annotations

import math
from pathlib import Path

from sim.app.scenarios import metrics, run, scenario
from sim.app.simulate import load_checked, simulate

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
ERROR_KEYS = {"pos_rms_m", "pos_max_m", "vel_rms_m_s", "att_rms_deg", "vel_max_m_s", "att_max_deg"}


def test_the_result_names_the_estimator_and_its_error_zero_on_the_truth():
    # the EKF flights of the paper missions are asserted in test_missions_inprocess.py; here the truth's zeros
    res = simulate(load_checked(str(MISSIONS / "paper-m1.yaml")), estimator="truth")
    assert res["estimator"] == "truth" and set(res["estimate_error"]) == ERROR_KEYS
    assert all(v == 0.0 for v in res["estimate_error"].values())


def test_a_scenario_flown_on_the_ekf_tracks_like_the_truth():
    sc = scenario("S1")
    rigs: list = []
    m_ekf = metrics(sc, run(sc, "nt_st_smc", estimator="ekf", rig_out=rigs))
    m_truth = metrics(sc, run(sc, "nt_st_smc"))
    e = rigs[0].error.result()
    # (1.04 deg, 0.88 before PX4's accelerometer bias observability test: nearly all of it the first second after
    # the harness's warm start in a tilted hover, 1.3-1.5 deg of tilt there; 0.1-0.46 deg per half second after)
    assert e["att_rms_deg"] < 1.1 and e["pos_rms_m"] < 0.5
    # started from the scenario's tilted hover, the attitude converges within the paper's 2 s as on the truth (the
    # last crossing of the 0.01 rad floor comes later: the estimate's own error is about half of that)
    for axis in ("roll", "pitch"):
        assert m_truth["attitude_convergence_s"][axis] < 1.0 and m_ekf["attitude_convergence_s"][axis] < 2.0
    assert math.isfinite(m_ekf["position_rms_m"]) and m_ekf["position_rms_m"] < m_truth["position_rms_m"] + 0.3


def test_the_gyro_low_pass_and_the_output_predictor_take_chattering_out_on_the_ekf():
    """Sliding-mode control under measurement noise chatters: on the EKF the commands' total variation is 7-77 times
    the truth's in S3 with the raw gyro and the filter's corrections as steps. PX4's gyro low-pass (IMU_GYRO_CUTOFF,
    on by default) and its output predictor (EKF2_TAU_VEL / EKF2_TAU_POS, off by default) each take part of it out."""
    sc = scenario("S3")

    def tv(ekf: dict) -> dict[str, float]:
        return metrics(sc, run(sc, "st_smc", estimator="ekf", fc_overrides={"ekf": ekf}))["control_tv_per_s"]

    raw = tv({"gyro_cutoff_hz": 0.0})
    lpf = tv({})  # the defaults
    both = tv({"tau_vel_s": 0.1, "tau_pos_s": 0.1})
    # the torques (U2..U4) chatter on the gyro's noise: the low-pass takes a quarter to four fifths of it out
    assert lpf["U2"] < 0.8 * raw["U2"] and lpf["U3"] < 0.8 * raw["U3"] and lpf["U4"] < 0.5 * raw["U4"], (raw, lpf)
    # the thrust chatters on the vertical corrections: the output predictor takes half of it out
    assert lpf["U1"] > 0.9 * raw["U1"] and both["U1"] < 0.5 * lpf["U1"], (lpf, both)
    assert all(both[u] < lpf[u] for u in ("U2", "U3")), (lpf, both)
