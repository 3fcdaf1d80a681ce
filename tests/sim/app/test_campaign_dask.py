"""The campaign on a real Dask cluster on loopback (a `dask scheduler` and `dask worker` processes started here):
the same records and summary as the local pool, resume, a worker killed mid-campaign, mismatched workers refused.
"""

import dataclasses
import json
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from fc.contracts.schema import ConfigError
from sim.app.campaign import FlightStatus, VaryClass, record_key, summarise_campaign
from sim.app.campaign_pool import DaskCluster, LocalPool, identity
from sim.app.campaign_run import plan, read_missions, run_campaign
from sim.app.loopback_cluster import LoopbackCluster

SHORT = str(Path(__file__).resolve().parent / "data" / "campaign-short.yaml")
SEEDS = 3
CLASSES = (VaryClass.OBSTACLES, VaryClass.VEHICLE)  # 6 flights of about a second each


def _flights(path: Path) -> list[dict]:
    return [o for o in map(json.loads, path.read_text().splitlines()) if o["kind"] == "flight"]


def _untimed(recs: list[dict]) -> list[dict]:
    return sorted(({k: v for k, v in r.items() if k != "timing"} for r in recs), key=record_key)


@pytest.fixture(scope="module")
def local_reference() -> list[dict]:
    """The undisturbed campaign on the local pool."""
    return run_campaign([SHORT], SEEDS, jobs=2, progress=False, classes=CLASSES)


@pytest.fixture(scope="module")
def cluster():
    with LoopbackCluster(2) as c:
        yield c


def test_cluster_gives_the_local_pools_records_and_summary(cluster, local_reference, tmp_path):
    out = tmp_path / "c.jsonl"
    res = run_campaign([SHORT], SEEDS, progress=False, classes=CLASSES, scheduler=cluster.address, out=out)
    assert res == local_reference  # bit for bit: every float, in the summary's (mission, seed, variation) order
    assert sorted((r for s in res for r in s["runs"]), key=record_key) == _untimed(_flights(out))
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    assert lines[0]["kind"] == "header" and lines[-1] == {"kind": "summary", "campaign": res}
    assert {r["status"] for r in _flights(out)} == {FlightStatus.OK.value} and len(_flights(out)) == 6


def test_resume_completes_a_cut_file_to_the_same_summary(cluster, local_reference, tmp_path):
    out = tmp_path / "c.jsonl"
    run_campaign([SHORT], SEEDS, progress=False, classes=CLASSES, scheduler=cluster.address, out=out)
    lines = out.read_text().splitlines()
    out.write_text("\n".join(lines[:3]) + "\n" + lines[3][: len(lines[3]) // 2])  # 2 flights, a 3rd cut mid-write
    kept = [json.loads(x) for x in lines[1:3]]
    res = run_campaign([SHORT], SEEDS, progress=False, classes=CLASSES, scheduler=cluster.address, resume=out)
    assert res == local_reference
    after = _flights(out)
    assert len(after) == 6 and after[:2] == kept  # the 2 kept, not flown again; 4 new


def test_resume_refuses_a_foreign_or_other_campaigns_file(tmp_path):
    foreign = tmp_path / "f.jsonl"
    foreign.write_text('{"a": 1}\n')
    with pytest.raises(ConfigError, match="not a quadsitl campaign file"):
        run_campaign([SHORT], 1, progress=False, resume=foreign)
    other = tmp_path / "o.jsonl"
    other.write_text(json.dumps({"kind": "header", "format": "quadsitl-campaign/1",
                                 "campaign": {"missions": {"campaign-short": "0" * 64}, "controller": None,
                                              "sitl": False}}) + "\n")
    with pytest.raises(ConfigError, match=r"another campaign .*mission campaign-short"):
        run_campaign([SHORT], 1, progress=False, resume=other)
    with pytest.raises(ConfigError, match="cannot read"):
        run_campaign([SHORT], 1, progress=False, resume=tmp_path / "missing.jsonl")


def test_a_worker_killed_mid_campaign_costs_nothing(local_reference):
    arms, specs = plan(read_missions([SHORT]), SEEDS, None, ["dynamic"], CLASSES)
    with LoopbackCluster(2) as c:
        runner = DaskCluster(c.address)
        try:
            records = []
            for rec in runner.run(specs):
                if not records:  # the first flight is in: both workers hold the rest
                    c.kill_worker(1)
                records.append(rec)
            alive = runner.client.nthreads()
        finally:
            runner.close()
    assert len(alive) == 1 and c.worker_addresses[1] not in alive
    assert summarise_campaign(arms, records) == local_reference


def test_a_flight_that_raises_is_recorded_with_its_seed_and_traceback(cluster):
    arms, specs = plan(read_missions([SHORT]), 2, None, ["dynamic"], (VaryClass.OBSTACLES,))
    broken = [specs[0], dataclasses.replace(specs[1], mission_text=specs[1].mission_text.replace(
        "duration_s: 15", "duration_s: -1"))]  # seed 1's mission text no longer validates on the worker
    runner = DaskCluster(cluster.address)
    try:
        records = list(runner.run(broken))
    finally:
        runner.close()
    (err,) = [r for r in records if r["status"] == FlightStatus.ERROR.value]
    assert err["seed"] == 1 and err["mission"] == "campaign-short" and "duration_s" in err["error"]
    assert "Traceback" in err["traceback"] and "ConfigError" in err["traceback"]
    (s,) = summarise_campaign(arms, records)
    assert s["error_rate"] == 0.5 and s["errors"][0]["seed"] == 1 and s["success_rate"] == 0.0


def _other_version_site(root: Path) -> Path:
    """A folder holding another quadsitl's package metadata: a worker with it first on PYTHONPATH reports that
    version (importlib.metadata reads the first distribution on sys.path), as a worker with another install would."""
    info = root / "quadsitl-0.0.0+other.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: quadsitl\nVersion: 0.0.0+other\n")
    return root


def test_workers_of_another_version_or_core_state_are_refused_by_name(tmp_path):
    mine = identity()
    odd = [{"PYTHONPATH": str(_other_version_site(tmp_path / "site"))}]
    if mine["cores"] == "compiled":  # the project's switch to the pure-Python cores: a second kind of odd worker
        odd.append({"QUADSITL_PURE": "1"})
    with LoopbackCluster(len(odd), worker_env=odd) as c:
        with pytest.raises(ConfigError) as exc:
            run_campaign([SHORT], 1, progress=False, scheduler=c.address, out=tmp_path / "c.jsonl")
        msg = str(exc.value)
    assert "\n" not in msg and "refusing workers" in msg
    assert c.worker_addresses[0] in msg and "quadsitl 0.0.0+other" in msg
    if len(odd) == 2:
        assert c.worker_addresses[1] in msg and "cores pure" in msg
    assert not (tmp_path / "c.jsonl").exists()  # refused before any file or flight


def test_local_pool_is_the_default_runner(local_reference):
    _, specs = plan(read_missions([SHORT]), 1, None, ["dynamic"], (VaryClass.OBSTACLES,))
    pool = LocalPool(1)
    try:
        (rec,) = list(pool.run(specs))
    finally:
        pool.close()
    assert {k: v for k, v in rec.items() if k != "timing"} == local_reference[0]["runs"][0]


def test_ctrl_c_cancels_keeps_the_finished_flights_and_resume_completes_them(cluster, local_reference, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "c.jsonl"
    argv = [sys.executable, "-m", "sim.app.cli", "campaign", SHORT, "--seeds", str(SEEDS), "--vary",
            *(c.value for c in CLASSES), "--scheduler", cluster.address, "--out", str(out)]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # a terminal's Ctrl-C
    try:
        deadline = time.monotonic() + 120.0
        while not (out.exists() and '"kind": "flight"' in out.read_text()):  # the first flight is in the file
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read().decode()
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err.decode()
    kinds = [json.loads(x)["kind"] for x in out.read_text().splitlines()]
    assert kinds[0] == "header" and "summary" not in kinds and 1 <= kinds.count("flight") < 6
    assert run_campaign([SHORT], SEEDS, progress=False, classes=CLASSES, scheduler=cluster.address,
                        resume=out) == local_reference
