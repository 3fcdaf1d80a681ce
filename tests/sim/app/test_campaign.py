"""Campaign variations are deterministic and bounded; summaries report what the runs say."""

import dataclasses
import math
from pathlib import Path

from fc.contracts.schema import from_dict
from sim.app.campaign import percentiles, summarise, vary
from sim.app.simulate import load_checked

M3 = load_checked(Path(__file__).resolve().parents[3] / "missions" / "paper-m3.yaml")


def test_same_seed_same_variation_and_different_seeds_differ():
    a, da = vary(M3, 7)
    b, db = vary(M3, 7)
    assert a == b and da == db
    _, dc = vary(M3, 8)
    assert dc != da


def test_variation_stays_within_its_bounds():
    for seed in range(50):
        m, d = vary(M3, seed)
        assert d["velocity_scale"] in (0.05, 0.1, 0.2)
        assert m.obstacles.velocity_scale == d["velocity_scale"]
        assert all(abs(x) <= 1.0 for x in d["spawn_offset_ne_m"])
        assert m.vehicle.spawn[2] == M3.vehicle.spawn[2]
        assert 0.8 <= d["target_speed_factor"] <= 1.2
        v0 = M3.target.motion.velocity
        assert math.isclose(math.hypot(*m.target.motion.velocity), d["target_speed_factor"] * math.hypot(*v0))
        for it0, it in zip(M3.obstacles.items, m.obstacles.items):
            flipped = it.id in d["flips"]
            assert it.velocity == (tuple(-x for x in it0.velocity) if flipped else it0.velocity)


def test_percentiles_and_summary():
    assert percentiles([]) == {"p5": None, "p50": None, "p95": None, "min": None}
    p = percentiles([float(x) for x in range(101)])
    assert p == {"p5": 5.0, "p50": 50.0, "p95": 95.0, "min": 0.0}
    runs = [
        {"seed": s, "success": s != 2, "collided": s == 2, "min_clearance_m": 1.0 - 0.5 * s,
         "capture_time_s": 20.0 + s, "follow_max_m": 0.3, "variation": {"seed": s}}
        for s in range(4)
    ]
    out = summarise("m", "st_smc", "dynamic", runs, worst_n=2)
    assert out["success_rate"] == 0.75 and out["collision_rate"] == 0.25
    assert out["worst_seeds"][0]["seed"] == 2  # the failure first
    assert out["min_clearance_m"]["min"] == -0.5


SHORT = str(Path(__file__).resolve().parent / "data" / "campaign-short.yaml")


def test_bad_campaign_options_are_one_line_errors(tmp_path, capsys):
    from sim.app.cli import main

    exists = tmp_path / "c.jsonl"
    exists.write_text("")
    for argv, why in ((["--scheduler", "nonsense"], "--scheduler: expected tcp://HOST:PORT"),
                      (["--vary", "bogus"], "--vary: must be among"),
                      (["--out", str(exists)], "exists (complete it with --resume"),
                      (["--resume", str(tmp_path / "none.jsonl")], "cannot read"),
                      (["--jobs", "0"], "--jobs: must be >= 1"),
                      (["--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"], "--jobs: not with --scheduler")):
        assert main(["campaign", SHORT, "--seeds", "1", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and why in err[0], (argv, err)


def test_each_class_draws_reproducibly_within_its_bounds_on_the_seeds_obstacle_variation():
    from sim.app.campaign import VaryClass, vary_flight
    from sim.plant.disturbances import DisturbanceConfig

    for seed in range(20):
        base, _ = vary(M3, seed)
        for cls in VaryClass:
            m, setup, desc = vary_flight(M3, seed, cls)
            assert (m, setup, desc) == vary_flight(M3, seed, cls)  # a function of (mission, seed, class)
            assert m.obstacles == base.obstacles and m.vehicle == base.vehicle  # the seed's obstacle timing
        _, v, dv = vary_flight(M3, seed, VaryClass.VEHICLE)
        assert 0.8 <= v.mass_factor <= 1.2 and all(0.7 <= k <= 1.3 for k in v.inertia_factors)
        assert 0.65 <= v.motor_efficiency <= 1.0 and v.weak_motor in range(4) and dv["weak_motor"] == v.weak_motor
        w, _, dw = vary_flight(M3, seed, VaryClass.WIND)
        cfg = from_dict(DisturbanceConfig, dict(w.disturbance))
        assert math.hypot(*cfg.wind.mean_ned_m_s) <= 3.0 and len(cfg.wind.gusts) == 1
        assert cfg.wind.turbulence_m_s <= 1.0 and cfg.wind.seed == dw["turbulence_seed"]
        _, s, ds = vary_flight(M3, seed, VaryClass.SENSORS)
        assert s.sensor_seed == ds["sensor_seed"] and s.mass_factor == 1.0
        m_all, s_all, d_all = vary_flight(M3, seed, VaryClass.ALL)  # all = the same draws, together
        assert m_all.disturbance == w.disturbance and s_all == dataclasses.replace(v, sensor_seed=s.sensor_seed)
        assert d_all == dv | dw | ds


def test_vehicle_variation_keeps_the_motors_top_speed_and_derates_one_motors_thrust():
    from sim.plant.params import derate_motor, load_profile, vary_model

    m0 = load_profile("paper")
    m = vary_model(m0, 1.2, (0.7, 1.0, 1.3))
    assert math.isclose(m.mass_kg, 1.2 * m0.mass_kg) and math.isclose(m.inertia_kg_m2[2], 1.3 * m0.inertia_kg_m2[2])
    assert math.isclose(m.omega_max_rad_s, m0.omega_max_rad_s)  # the rotors, not the airframe, set it
    u = derate_motor((0.5, 0.5, 0.5, 0.5), 2, 0.64)
    assert u[:2] == (0.5, 0.5) and u[3] == 0.5 and math.isclose(u[2], 0.4)  # thrust ~ Omega^2: 0.8^2 = 0.64


def _file_with_two_flights(tmp_path):
    from sim.app.campaign import FlightStatus, VaryClass
    from sim.app.campaign_run import plan, read_missions
    from sim.app.campaign_store import CampaignFile, campaign_header

    _, specs = plan(read_missions([SHORT]), 2, None, ["dynamic"], (VaryClass.OBSTACLES,))
    path = tmp_path / "c.jsonl"
    store = CampaignFile(path, campaign_header(specs), resume=False)
    key = {"kind": "flight", "mission": "campaign-short", "apf_variant": "dynamic", "variation_class": "obstacles"}
    store.add(key | {"seed": 0, "status": FlightStatus.OK.value, "success": True, "collided": False,
                     "min_clearance_m": 0.5, "variation": {"seed": 0}})
    store.add(key | {"seed": 1, "status": FlightStatus.ERROR.value, "error": "ValueError: x", "traceback": "T"})
    store.finish([])
    return path


def test_a_corrupt_line_before_the_last_is_refused_but_a_cut_last_line_is_dropped(tmp_path):
    import pytest

    from fc.contracts.schema import ConfigError
    from sim.app.campaign_store import read_campaign_file

    path = _file_with_two_flights(tmp_path)
    lines = path.read_text().splitlines()
    assert [len(read_campaign_file(path).records), lines[-1]] == [2, '{"kind": "summary", "campaign": []}']
    path.write_text("\n".join(lines[:-1]) + "\n" + lines[-1][:9])
    assert len(read_campaign_file(path).records) == 2
    path.write_text("\n".join([lines[0], "{oops", *lines[1:]]) + "\n")
    with pytest.raises(ConfigError, match="line 2 is not JSON"):
        read_campaign_file(path)


def test_the_parquet_file_holds_one_row_per_flight(tmp_path):
    import pytest

    pq = pytest.importorskip("pyarrow.parquet")
    t = pq.read_table(_file_with_two_flights(tmp_path).with_suffix(".parquet")).to_pylist()
    assert [(r["seed"], r["status"], r["success"], r["error"]) for r in t] == [(0, "ok", True, None),
                                                                             (1, "error", None, "ValueError: x")]
    assert t[0]["variation"] == '{"seed": 0}' and t[1]["min_clearance_m"] is None


def test_simulate_seed_vary_re_flies_the_campaigns_flight(capsys):
    import json

    from sim.app.campaign import VaryClass
    from sim.app.campaign_run import run_campaign
    from sim.app.cli import build_parser, main

    sub = next(a for a in build_parser()._actions if a.dest == "command").choices["simulate"]
    assert next(a for a in sub._actions if a.dest == "vary").choices == tuple(c.value for c in VaryClass)
    (s,) = run_campaign([SHORT], 2, jobs=1, progress=False, classes=(VaryClass.VEHICLE,))
    assert main(["simulate", SHORT, "--seed", "1", "--vary", "vehicle", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    run = s["runs"][1]
    assert run["seed"] == 1 and all(res[k] == run[k] for k in ("min_clearance_m", "max_tilt_deg", "sim_time_s"))
