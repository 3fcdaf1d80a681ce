"""Every paper mission succeeds in the in-process simulator with both controllers (issue criteria), flown on the
onboard EKF (the default estimator; on the truth the flight digests hold them bit for bit)."""

import functools
from pathlib import Path

import pytest

from sim.app.simulate import load_checked, simulate

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
PAPER = ("paper-m1", "paper-m2", "paper-m3", "paper-m4")


@functools.cache
def flown(name, controller, variant="dynamic", estimator=None):
    return simulate(load_checked(MISSIONS / f"{name}.yaml"), controller=controller, apf_variant=variant,
                    estimator=estimator)


@pytest.mark.parametrize("controller", ("st_smc", "nt_st_smc"))
@pytest.mark.parametrize("name", PAPER)
def test_paper_mission_succeeds(name, controller):
    r = flown(name, controller)
    assert not r["collided"]
    assert r["min_clearance_m"] >= 0.2
    assert r["capture_time_s"] is not None and r["capture_time_s"] <= 60.0
    assert r["follow_median_m"] <= 0.5
    assert r["success"]
    assert r["max_tilt_deg"] <= 35.0
    # on the estimator, and it was close to the truth (issue 14's goals: position RMS < 0.5 m, attitude < 1 deg;
    # measured 0.15-0.18 m and 0.08-0.10 deg)
    e = r["estimate_error"]
    assert r["estimator"] == "ekf"
    assert 0.0 < e["pos_rms_m"] < 0.5 and e["pos_max_m"] < 1.0 and e["vel_rms_m_s"] < 0.1 and e["att_rms_deg"] < 0.5


def test_plain_khatib_field_collides_where_the_dynamic_one_passes():
    # The paper's field (corrected) is the baseline: on M1 it flies into an obstacle (control.md 5)
    r = flown("paper-m1", "st_smc", "khatib", "truth")  # the field's failure, not the estimator's
    assert r["collided"] and not r["success"]


def test_result_has_the_interface_keys():
    r = flown("paper-m4", "nt_st_smc")
    keys = {"mission", "controller", "success", "collided", "min_clearance_m", "capture_time_s", "follow_median_m",
            "follow_max_m", "max_tilt_deg", "motor_saturation_fraction", "sim_time_s", "wall_time_s"}
    assert keys <= r.keys()
    assert r["mission"] == "paper-m4" and r["controller"] == "nt_st_smc"


@pytest.mark.parametrize("controller", (None, "st_smc"))
def test_the_gcs_sets_exactly_the_parameters_of_the_config_simulate_flies(controller, tmp_path):
    from fc.config.params import ParamStore
    from fc.contracts.param_wire import encode_value
    from gcs.params import mission_params
    from sim.app.simulate import build_flight

    text = (MISSIONS / "paper-m3.yaml").read_text().replace("apf: {}", "apf: {eta_m3_s: 8, variant: khatib}")
    path = tmp_path / "m.yaml"
    path.write_text(text)
    mission = load_checked(path)
    fc, _ = build_flight(mission, controller=controller)
    store = ParamStore(fc.cfg)
    sent = mission_params(mission, controller)
    assert {name for name, _, _ in sent} >= {"SMC_MODE", "APF_RUAV", "MIS_TAKEOFF_ALT", "APF_ETA", "APF_VARIANT"}
    for name, wire, ptype in sent:
        spec = store.spec(name)
        assert ptype == spec.mav_type and wire == encode_value(spec.kind, store.get(name)), name
