"""Campaign variations are deterministic and bounded; summaries report what the runs say."""

import math
from pathlib import Path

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
                      (["--jobs", "0"], "--jobs: must be >= 1")):
        assert main(["campaign", SHORT, "--seeds", "1", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and why in err[0], (argv, err)
