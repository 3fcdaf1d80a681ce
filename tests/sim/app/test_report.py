"""quadsitl report: the figures are valid PNGs named after the paper's figures, report.md shows every one and puts
the paper's numbers beside ours, and the EKF's runs (the same scenarios and missions) beside truth's with their
estimate errors; the snapshots are at the moments claimed, the JSON is the compare result (truth's and the
EKF's), parallel equals serial, `--estimator` picks one estimator alone, and bad input exits 2."""

import json
import logging
import math
import re
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs.track import Track
from sim.app.cli import main
from sim.app.report import (
    DEFAULT_OUT,
    ERROR_HEAD,
    LABEL,
    MISSIONS_DIR,
    PAPER_MISSIONS,
    _f,
    _track,
    check_out_dir,
    closest_table,
    error_row,
    mission_figures,
    parse_scenario_key,
    render_markdown,
    snapshot_moments,
)
from sim.app.scenarios import compare

ROOT = Path(__file__).resolve().parents[3]
M1 = str(MISSIONS_DIR / "paper-m1.yaml")
M3 = str(MISSIONS_DIR / "paper-m3.yaml")
M3_SNAPSHOT = re.compile(r"fig(18|19|20|21)_paper-m3_t\d+\.\ds\.png")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SCENARIO_FIGS = [f"fig{n:02d}_{c}_{stem}.png" for c, base in (("st_smc", 0), ("nt_st_smc", 6))
                 for n, stem in enumerate(("position_surfaces", "attitude_surfaces", "thrust_U1", "torques_U2_U4",
                                           "attitude", "position_3d"), start=base + 1)]


def png_size(path):
    """(width, height) of a well-formed PNG: signature, IHDR first, IEND last."""
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    assert data[-12:] == b"\x00\x00\x00\x00IEND\xaeB`\x82", f"{path} is truncated"
    return struct.unpack(">II", data[16:24])


def links(md):
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)


def row_of(md, first_cell, after=None):
    """The cells of the first table row starting with `first_cell` (after the heading `after`, if given)."""
    text = md if after is None else md[md.index(after):]
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_cell:
            return cells
    raise AssertionError(f"no row {first_cell!r}")


@pytest.fixture(scope="module")
def cli_report(tmp_path_factory):
    """The real command line, in parallel, on a subset: S1 for both controllers and missions 1 and 3 for both,
    on truth, and (the default) again on the EKF: S1 and mission 1."""
    pytest.importorskip("matplotlib")
    out = tmp_path_factory.mktemp("rep") / "new" / "report"  # missing parents are created
    proc = subprocess.run([sys.executable, "-m", "sim.app.cli", "report", "--out", str(out), "--jobs", "2",
                           "--scenarios", "S1", "--missions", M1, M3, "--ekf-missions", M1, "--json"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, "--json prints exactly one JSON object"
    return out, json.loads(lines[0])


def test_writes_valid_pngs_named_after_the_paper_figures(cli_report):
    out, res = cli_report
    pngs = sorted(p.name for p in out.glob("*.png"))
    snapshots = [p for p in pngs if M3_SNAPSHOT.fullmatch(p)]
    assert [p[:5] for p in snapshots] == ["fig18", "fig19", "fig20", "fig21"]  # one per paper snapshot figure
    assert pngs == sorted([*SCENARIO_FIGS, "fig14_paper-m1_top_down.png", "fig15_paper-m1_3d.png",
                           "fig22_paper-m3_top_down.png", "fig23_paper-m3_3d.png", *snapshots])
    assert sorted(f["file"] for f in res["figures"]) == pngs  # the JSON lists the snapshots like the others
    assert sorted(res["files"]) == sorted([str(out / p) for p in pngs] + [str(out / "report.md")])
    for p in pngs:
        w, h = png_size(out / p)
        assert w > 300 and h > 200
    assert not [p for p in out.iterdir() if p.is_dir()], "no temporary plot folders are left behind"
    assert res["out"] == str(out) and res["report"] == str(out / "report.md")
    assert res["figure_scenario"] == "S1"  # S3 not selected: the figures come from the first scenario


def test_report_md_shows_every_png_with_relative_links(cli_report):
    out, _res = cli_report
    md = (out / "report.md").read_text()
    linked = links(md)
    assert sorted(linked) == sorted(p.name for p in out.glob("*.png"))
    assert all("/" not in link for link in linked)
    for n in (*range(1, 13), 14, 15, *range(18, 24)):
        assert f"**Figure {n}** (paper: *" in md
    assert "*The sliding surface of the quadrotor position using nonsingular terminal ST-SMC*" in md
    # the snapshots: the paper's captions verbatim, our moment and what the paper shows, in the mission section
    missions_md = md[md.index("## Obstacle-avoidance missions"):]
    for num, _kind, caption, shows in PAPER_MISSIONS["paper-m3"]["snapshots"]:
        para = next(line for line in missions_md.splitlines() if line.startswith(f"**Figure {num}**"))
        assert f"(paper: *{caption}*). Ours: paper-m3, NT-ST-SMC, top-down at t = " in para
        assert para.endswith(f"The paper shows {shows}.")
    assert "*Obstacle avoidance with dynamic obstacles and moving target at the beginning of the mission*" in md
    assert "tightest pass of a moving obstacle before capture" in md and "the target moved to (38, 43)" in md


def test_report_md_tables_put_the_paper_numbers_beside_ours(cli_report):
    out, res = cli_report
    md = (out / "report.md").read_text()
    assert res["estimator"] == "truth" and list(res["beside"]) == ["ekf"]
    st = res["scenarios"]["S1"]["controllers"]["st_smc"]
    nt = res["scenarios"]["S1"]["controllers"]["nt_st_smc"]
    ratio = res["scenarios"]["S1"]["nt_over_st"]
    ekf = res["beside"]["ekf"]["scenarios"]["S1"]
    est, ent, eratio = ekf["controllers"]["st_smc"], ekf["controllers"]["nt_st_smc"], ekf["nt_over_st"]
    # the paper's NT figures (Figs 7-8 text and Table 3) and ours, side by side; then the EKF's
    assert row_of(md, "s_y") == ["s_y", "all < 0.8 (Figs 1-2)", "-", "0.0145", "1", "-", "-", "-", "-"]  # x, y off
    assert row_of(md, "s_pitch") == ["s_pitch", "all < 0.8 (Figs 1-2)", _f(st["surface_convergence_s"]["pitch"]),
                                     "0.23", "0.701", _f(nt["surface_convergence_s"]["pitch"]),
                                     _f(ratio["surface_convergence_s"]["pitch"]),
                                     _f(est["surface_convergence_s"]["pitch"]),
                                     _f(ent["surface_convergence_s"]["pitch"])]
    roll = row_of(md, "roll")
    assert roll[:6] == ["roll", "all < 2 (Fig 5)", _f(st["attitude_convergence_s"]["roll"]), "1",
                        _f(nt["attitude_convergence_s"]["roll"]), _f(ratio["attitude_convergence_s"]["roll"])]
    assert roll[6:9] == ["< 5 (Fig 5)", _f(st["overshoot_pct"]["roll"]), _f(nt["overshoot_pct"]["roll"])]
    assert roll[9:] == [_f(est["attitude_convergence_s"]["roll"]), _f(ent["attitude_convergence_s"]["roll"]),
                        _f(est["overshoot_pct"]["roll"]), _f(ent["overshoot_pct"]["roll"])]
    tv = row_of(md, "total variation U3 [N m/s]")
    assert tv[1:4] == [_f(st["control_tv_per_s"]["U3"]), _f(nt["control_tv_per_s"]["U3"]),
                       _f(ratio["control_tv_per_s"]["U3"])]
    assert tv[4:7] == [_f(est["control_tv_per_s"]["U3"]), _f(ent["control_tv_per_s"]["U3"]),
                       _f(eratio["control_tv_per_s"]["U3"])]
    assert row_of(md, "position RMS [m]")[1] == _f(st["position_rms_m"])
    assert row_of(md, "position RMS [m]")[4] == _f(est["position_rms_m"])
    # the EKF flies on noisy sensors: the same scenario, a real (not a copied) run; noise shows as chattering
    assert ekf["estimator"] == "ekf" and res["scenarios"]["S1"]["estimator"] == "truth"
    for c in ("st_smc", "nt_st_smc"):
        assert ekf["controllers"][c]["control_tv_per_s"]["U2"] > res["scenarios"]["S1"]["controllers"][c][
            "control_tv_per_s"]["U2"]
        e = ekf["estimate_error"][c]
        assert 0.0 < e["pos_rms_m"] <= e["pos_max_m"] < 0.5 and 0.0 < e["vel_rms_m_s"] < 0.2
        assert 0.0 < e["att_rms_deg"] < 1.5
        assert res["scenarios"]["S1"]["estimate_error"][c] == dict.fromkeys(e, 0.0)  # truth's: zeros
    g = math.exp(sum(math.log(est["control_tv_per_s"][u] / st["control_tv_per_s"][u]) for u in
                     ("U1", "U2", "U3", "U4")) / 4)  # the chattering the noise costs, in the observations
    assert (f"- **S1 on the EKF**: control total variation (chattering) EKF / truth, geometric mean over U1-U4: "
            f"ST-SMC {_f(g)}, ") in md and g > 2.0
    s1_md = md[md.index("### S1, physical inner loop"):]
    assert row_of(s1_md, "ST-SMC", after="Estimate error of the EKF runs") == error_row(
        "ST-SMC", ekf["estimate_error"]["st_smc"])
    assert "NT/ST convergence time, geometric mean" in md and "control.md 2.9" in md
    assert "control-research.md 3" in md
    # the missions: both controllers, success, clearance, capture, follow, beside what the paper reports
    assert [(m["mission"], m["controller"]) for m in res["missions"]] == [
        ("paper-m1", "st_smc"), ("paper-m1", "nt_st_smc"), ("paper-m3", "st_smc"), ("paper-m3", "nt_st_smc")]
    ekf_missions = res["beside"]["ekf"]["missions"]
    assert [(m["mission"], m["controller"]) for m in ekf_missions] == [(m["mission"], m["controller"])
                                                                       for m in res["missions"][:2]]
    assert "the same scenarios and missions (of the missions: paper-m1) flown again on the EKF" in md
    results_md, closest_md = md.split("Closest approach to each obstacle in the pictured runs")
    mission_rows = [line for line in results_md.splitlines() if line.startswith("| paper-m1 |")]
    assert len(mission_rows) == 4  # each run on truth, then on the EKF
    assert len([line for line in results_md.splitlines() if line.startswith("| paper-m3 |")]) == 2  # truth alone
    for k, line in enumerate(mission_rows):
        m = (res["missions"] if k % 2 == 0 else ekf_missions)[k // 2]
        r = m["result"]
        assert r["estimator"] == ("truth" if k % 2 == 0 else "ekf")
        assert r["success"] and not r["collided"] and r["min_clearance_m"] > 0.2
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[2] == ("truth" if k % 2 == 0 else "EKF")
        assert cells[3:7] == ["yes", "no", _f(r["min_clearance_m"], " m"), _f(r["capture_time_s"], " s")]
        assert cells[8:10] == [_f(r["follow_median_m"], " m"), _f(r["follow_max_m"], " m")]
        assert "(20, 43)" in cells[-1]  # the paper's capture point of mission 1
        e, n = m["capture_point_enu"]
        assert abs(n - 43.0) < 0.01 and abs(e - 20.0) < 0.01  # fixed target: captured where the paper says
    # the EKF's mission runs: every one a success with its estimate error tabulated (issue 14's goals)
    errors_md = results_md[results_md.index("Estimate error of the EKF mission runs"):]
    for m in ekf_missions:
        r = m["result"]
        assert r["success"] and not r["collided"] and r["min_clearance_m"] > 0.2
        e = r["estimate_error"]
        assert 0.0 < e["pos_rms_m"] < 0.5 and e["pos_rms_m"] <= e["pos_max_m"] < 1.0 and 0.0 < e["att_rms_deg"] < 1.5
        assert m["closest_approach"] is None  # not pictured
        run = f"{m['mission']}, {LABEL[m['controller']]}"
        assert row_of(errors_md, run) == error_row(run, e)
    assert row_of(errors_md, "run") == list(ERROR_HEAD)
    # each obstacle's closest approach, for the pictured run of each mission (its own controller, NT-ST-SMC)
    for m in (res["missions"][1], res["missions"][3]):
        for c in m["closest_approach"]:
            assert (f"| {m['mission']} | NT-ST-SMC | {c['id']} | {_f(c['moving'])} | {c['t_s']:.1f} s | "
                    f"{_f(c['clearance_m'], ' m')} |") in closest_md
    assert res["missions"][0]["closest_approach"] is None  # not pictured: no table rows


def test_snapshots_are_at_the_moments_claimed(cli_report):
    """Re-fly the pictured mission-3 run and find the moments independently: the start, the argmin of the surface
    distance over the moving obstacles up to capture, the capture sample, the end; and each obstacle's closest
    approach in the table is the argmin of its distance."""
    from sim.app.simulate import load_checked, simulate

    _out, res = cli_report
    mission = load_checked(M3)
    record = []
    result = simulate(mission, controller="nt_st_smc", record=record, estimator="truth")  # as the report flies
    pictured = next(m for m in res["missions"] if m["mission"] == "paper-m3" and m["controller"] == "nt_st_smc")
    assert pictured["result"]["capture_time_s"] == result["capture_time_s"]  # the same (deterministic) flight
    tr = _track(record, [it.id for it in mission.obstacles.items])
    t = np.array(tr.t_s)
    veh = np.array(tr.vehicle)
    cen = np.array([[c for _i, c, _r in obs] for obs in tr.obstacles])  # sample, obstacle, xyz
    rad = np.array([[r for _i, _c, r in obs] for obs in tr.obstacles])
    ids = [i for i, _c, _r in tr.obstacles[0]]
    dist = np.linalg.norm(cen - veh[:, None, :], axis=2) - rad  # surface distance to the vehicle's centre
    k_cap = int(np.argmax(t >= result["capture_time_s"] - 1e-9))
    assert t[k_cap] - result["capture_time_s"] < 0.021  # the first 50 Hz sample at or after the capture
    moving = np.ptp(cen, axis=0).max(axis=1) > 1e-6
    assert moving.all()  # every obstacle of mission 3 moves
    k_x, j_x = np.unravel_index(np.argmin(dist[: k_cap + 1]), dist[: k_cap + 1].shape)
    figs = {f["figure"]: f for f in res["figures"] if f.get("moment")}
    expect = {18: ("start", 0, None), 19: ("crossing", k_x, ids[j_x]), 20: ("capture", k_cap, None),
              21: ("end", len(t) - 1, None)}
    for num, (kind, k, oid) in expect.items():
        f = figs[num]
        assert (f["moment"], f["t_s"], f["obstacle"]) == (kind, t[k], oid)
        assert f["file"] == f"fig{num}_paper-m3_t{t[k]:.1f}s.png"
    assert t[-1] > mission.duration_s - 0.05 and 0.0 < t[k_x] < t[k_cap]
    clearance = dist[k_x, j_x] - mission.vehicle.radius_m
    assert f"{ids[j_x]}, clearance {clearance:.2f} m" in figs[19]["ours"]
    table = {c["id"]: c for c in pictured["closest_approach"]}
    for j, oid in enumerate(ids):
        k = int(np.argmin(dist[:, j]))
        assert table[oid]["t_s"] == t[k] and table[oid]["moving"]
        assert table[oid]["clearance_m"] == pytest.approx(dist[k, j] - mission.vehicle.radius_m)
    assert min(c["clearance_m"] for c in table.values()) >= result["min_clearance_m"] - 1e-9


def synthetic_track():
    """Two seconds at 10 Hz: the vehicle flies north along x; a static obstacle s comes within 0.5 m at 1.0 s,
    a moving one m, 2 m below, within 1.0 m at 0.5 s (its centre crosses from east to west)."""
    tr = Track()
    for k in range(21):
        tt = 0.1 * k
        p = (float(k), 0.0, -5.0)
        tr.t_s.append(tt)
        tr.vehicle.append(p)
        tr.target.append((30.0, 10.0 - tt, -5.0))
        tr.obstacles.append([("s", (10.0, 1.5, -5.0), 1.0), ("m", (5.0, 10.0 - 20.0 * tt, -7.0), 1.0)])
    return tr


def test_snapshot_moments_on_a_synthetic_track():
    tr = synthetic_track()
    m = snapshot_moments(tr, capture_time_s=1.55)
    # the closer static obstacle is passed over: the crossing is the moving one's closest sample, 0.5 s
    assert m == {"start": (0, None), "crossing": (5, "m"), "capture": (16, None), "end": (20, None)}
    early = snapshot_moments(tr, capture_time_s=0.3)  # only the samples up to the capture count for the crossing
    assert early["crossing"] == (3, "m") and early["capture"] == (3, None)
    none = snapshot_moments(tr, capture_time_s=None, kinds=("capture", "crossing", "end"))
    assert none == {"crossing": (5, "m"), "end": (20, None)}  # no capture: no capture moment
    static = synthetic_track()
    static.obstacles = [[obs[0]] for obs in static.obstacles]
    assert snapshot_moments(static, None, ("crossing",)) == {"crossing": (10, "s")}  # nothing moves: any obstacle
    assert snapshot_moments(Track(), 1.0) == {}


def test_a_mission_without_a_track_draws_nothing(tmp_path, caplog):
    """The mission clock never started (e.g. the takeoff timed out): no pictures, no table rows, no crash."""
    from sim.app.simulate import load_checked

    mission = load_checked(str(MISSIONS_DIR / "paper-m3.yaml"))
    assert mission_figures(tmp_path, Track(), mission, capture_time_s=None) == []
    assert closest_table(Track(), mission.vehicle.radius_m) == []
    assert list(tmp_path.iterdir()) == [] and "no mission track" in caplog.text


def test_plot_snapshot_writes_a_png_and_checks_the_sample(tmp_path):
    pytest.importorskip("matplotlib")
    from gcs.plots import plot_snapshot

    tr = synthetic_track()
    path = plot_snapshot(tmp_path / "snap.png", tr, 5, "t = 0.5 s", highlight="m")
    assert path == tmp_path / "snap.png"
    w, h = png_size(path)
    assert w > 300 and h > 300
    with pytest.raises(ValueError, match="outside the track"):
        plot_snapshot(tmp_path / "bad.png", tr, 21, "x")
    assert not (tmp_path / "bad.png").exists()


def test_json_scenarios_are_the_compare_results(cli_report):
    _out, res = cli_report
    assert res["scenarios"]["S1"] == json.loads(json.dumps(compare("S1")))
    assert res["beside"]["ekf"]["scenarios"]["S1"] == json.loads(json.dumps(compare("S1", estimator="ekf")))


def test_serial_default_out_equals_parallel(cli_report, tmp_path, monkeypatch, capsys):
    """jobs 1 (default) gives the same numbers as jobs 2; the default folder is runs/report under the cwd."""
    _out, par = cli_report
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--scenarios", "S1", "--missions", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    out = tmp_path / DEFAULT_OUT
    assert res["out"] == str(DEFAULT_OUT) and (out / "report.md").is_file()
    assert res["scenarios"] == par["scenarios"]
    assert res["beside"]["ekf"]["scenarios"] == par["beside"]["ekf"]["scenarios"]
    assert res["beside"]["ekf"]["missions"] == []
    assert res["missions"] == [] and sorted(p.name for p in out.glob("*.png")) == sorted(SCENARIO_FIGS)
    md = (out / "report.md").read_text()
    assert "## Obstacle-avoidance missions" not in md and sorted(links(md)) == sorted(SCENARIO_FIGS)


@pytest.mark.parametrize(("argv", "flown", "again"), [
    ([], ("truth", "ekf"), None), (["--estimator", "truth"], ("truth",), None),
    (["--estimator", "ekf"], ("ekf",), None), (["--ekf-missions", M1], ("truth", "ekf"), [M1])])
def test_estimator_option_picks_what_flies(monkeypatch, tmp_path, capsys, argv, flown, again):
    """Default: truth for the figures and tables, the EKF beside (on every mission, or --ekf-missions); --estimator
    NAME: that one alone."""
    pytest.importorskip("matplotlib")
    import sim.app.report as report

    seen = {}

    def fake(out, **kw):
        seen.update(kw)
        return {"report": str(out / "report.md"), "figures": [], "wall_time_s": 0.0}

    monkeypatch.setattr(report, "build_report", fake)
    assert main(["report", "--out", str(tmp_path), "--scenarios", "S1", "--missions", M1, *argv]) == 0
    assert tuple(seen["estimators"]) == flown and seen["beside_missions"] == again
    capsys.readouterr()


def test_truth_alone_renders_the_tables_without_the_ekf_columns(cli_report):
    """The same data without the EKF's runs beside (--estimator truth): the tables as before, no EKF rows."""
    _out, res = cli_report
    md = render_markdown({**res, "beside": {}})
    assert len(row_of(md, "s_y")) == 7 and len(row_of(md, "roll")) == 9
    assert row_of(md, "position RMS [m]")[4] == "tracks the reference path well (Figs 6, 12)"
    assert "Estimate error" not in md and "| EKF |" not in md
    results_md = md.split("Closest approach to each obstacle in the pictured runs")[0]
    assert len([line for line in results_md.splitlines() if line.startswith("| paper-m1 |")]) == 2


def test_bad_estimators_are_refused(tmp_path, capsys):
    from sim.app.report import build_report

    for bad in ((), ("kalman",)):
        with pytest.raises(ValueError, match="--estimator"):
            build_report(tmp_path / "x", scenarios=(), missions=(), estimators=bad)
    with pytest.raises(ValueError, match="--ekf-missions: each must be one of the report's missions"):
        build_report(tmp_path / "x", scenarios=(), missions=(M1,), beside_missions=(M3,))
    assert not (tmp_path / "x").exists()
    pytest.importorskip("matplotlib")
    assert "only without --estimator" in one_line_error(capsys, ["report", "--out", str(tmp_path / "y"),
                                                                "--estimator", "truth", "--ekf-missions", M1])


def one_line_error(capsys, argv):
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("quadsitl: error: ") and "Traceback" not in cap.err
    return err[0]


def test_out_that_is_a_file_exits_2(tmp_path, capsys):
    pytest.importorskip("matplotlib")  # without it the one line says so first
    f = tmp_path / "taken"
    f.write_text("x")
    assert "is not a directory" in one_line_error(capsys, ["report", "--out", str(f)])
    assert "cannot create" in one_line_error(capsys, ["report", "--out", str(f / "sub")])
    assert f.read_text() == "x"


def test_bad_jobs_and_bad_mission_exit_2(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert "--jobs" in one_line_error(capsys, ["report", "--out", str(tmp_path / "a"), "--jobs", "0"])
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nbogus_key: 1\n")
    assert "bad.yaml" in one_line_error(capsys, ["report", "--out", str(tmp_path / "b"), "--missions", str(bad)])
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()  # nothing is written on bad input


def test_unknown_scenario_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["report", "--out", str(tmp_path), "--scenarios", "S9"])
    assert exc.value.code == 2 and "S9" in capsys.readouterr().err
    with pytest.raises(ValueError, match="S4"):
        parse_scenario_key("S4")


def test_without_matplotlib_exits_2_naming_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now raises ImportError
    assert "quadsitl[plot]" in one_line_error(capsys, ["report", "--out", str(tmp_path / "r")])
    assert not (tmp_path / "r").exists()


def test_check_out_dir_creates_missing_parents(tmp_path):
    out = check_out_dir(tmp_path / "a" / "b")
    assert out.is_dir()
    assert check_out_dir(out) == out  # an existing folder is fine


def _square(x, _label):
    return x * x


@pytest.mark.parametrize("jobs", [1, 2])
def test_run_jobs_says_each_finished_flight_and_keeps_the_order(caplog, jobs):
    from sim.app.report import run_jobs

    caplog.set_level(logging.INFO, logger="quadsitl.report")
    assert run_jobs([(_square, (k, "st_smc")) for k in range(4)], jobs) == [0, 1, 4, 9]
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("report: ")]
    assert [line.split(",")[0] for line in lines] == [f"report: {k}/4" for k in range(1, 5)]  # not a terminal
    assert all("/s, ETA " in line for line in lines)
