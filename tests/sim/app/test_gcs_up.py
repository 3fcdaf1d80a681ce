"""The paper's missions end to end: `quadsitl up MISSION.yaml` (gcs + sim + fc processes, real Zenoh and MAVLink).

Lockstep on loopback. Each mission must pass with the in-process criteria and agree with `quadsitl
simulate` of the same mission (min clearance within 0.3 m, capture time within 2 s); the run folder must
hold a readable .tlog, the result and the plots. Two instances fly side by side; Ctrl-C lands.
Every wait is a blocking read bounded by wall time; every child is killed in a `finally`.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

from sim.app.harness import LineReader
from sim.app.simulate import load_checked, simulate

ROOT = Path(__file__).resolve().parents[3]
MISSIONS = ROOT / "missions"
RUN_TIMEOUT_S = 240.0  # wall bound of one mission through the stack (about 15 s when the machine is quiet)
_SIMULATED: dict[str, dict] = {}


def simulated(name: str) -> dict:
    if name not in _SIMULATED:
        _SIMULATED[name] = simulate(load_checked(str(MISSIONS / f"{name}.yaml")))
    return _SIMULATED[name]


class Up:
    """One `quadsitl up MISSION --json` child; stderr lines are pumped into a queue."""

    def __init__(self, mission: str, instance: int, run_dir: Path, *extra: str) -> None:
        self.run_dir = run_dir
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sim.app.cli", "up", str(MISSIONS / f"{mission}.yaml"), "-i", str(instance),
             "--run-dir", str(run_dir), "--json", *extra],
            cwd=run_dir.parent, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
            env={**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"})
        self.reader = LineReader(self.proc.stderr)
        self.err = self.reader.seen

    def wait_line(self, needle: str, timeout_s: float = RUN_TIMEOUT_S) -> str:
        return self.reader.wait_line(needle, timeout_s)

    def result(self) -> tuple[int, dict | None]:
        try:
            self.proc.wait(timeout=RUN_TIMEOUT_S)  # stderr is the reader's; stdout holds one JSON line
        finally:
            self.kill()
        self.reader.rest(10)
        assert self.proc.stdout is not None
        text = self.proc.stdout.read().strip()
        return self.proc.returncode, json.loads(text) if text else None

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)

    def logs(self) -> str:
        tail = self.reader.tail()
        for name in ("sim.log", "fc.log"):
            p = self.run_dir / name
            if p.exists():
                tail += f"\n--- {name}\n" + p.read_text(errors="replace")[-2000:]
        return tail


def check_against_simulate(name: str, res: dict) -> None:
    ref = simulated(name)
    assert res["mission"] == name
    assert res["referee"] is True
    assert res["success"] and not res["collided"], res
    assert res["min_clearance_m"] >= 0.2
    assert res["capture_time_s"] is not None and res["capture_time_s"] <= 60.0
    assert res["follow_median_m"] <= 0.5
    assert abs(res["min_clearance_m"] - ref["min_clearance_m"]) <= 0.3, (res, ref)
    assert abs(res["capture_time_s"] - ref["capture_time_s"]) <= 2.0, (res, ref)
    assert res["world_drops"] == 0  # in lockstep the fc waits for a late stream (fc --world-lag-s)
    # both on the onboard EKF (the default), fed the same seeded sensor models: as far from the truth
    assert res["estimator"] == ref["estimator"] == "ekf"
    e, e_ref = res["estimate_error"], ref["estimate_error"]
    assert e["pos_rms_m"] < 0.5 and abs(e["pos_rms_m"] - e_ref["pos_rms_m"]) <= 0.15, (e, e_ref)
    assert 0.0 < e["att_rms_deg"] < 1.5  # the referee's true attitude against ATTITUDE_QUATERNION


def check_run_folder(run_dir: Path, sysid: int) -> None:
    on_disk = json.loads((run_dir / "result.json").read_text())
    assert on_disk["success"] is True
    for name in ("gcs.tlog", "fc-api.tlog"):  # the gcs flies on the fc's API link
        log = mavutil.mavlink_connection(str(run_dir / name))
        types: set[str] = set()
        systems: set[int] = set()
        while (m := log.recv_match()) is not None:
            types.add(m.get_type())
            if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1:
                systems.add(m.get_srcSystem())
        assert {"HEARTBEAT", "LOCAL_POSITION_NED", "COMMAND_ACK"} <= types, (name, types)
        assert systems == {sysid}, (name, systems)
    # the fc's logs run on the sim clock: their span is the flight's sim time, not its (lockstep: shorter) wall time
    stamps = []
    log = mavutil.mavlink_connection(str(run_dir / "fc-gcs.tlog"))
    while (m := log.recv_match(type="LOCAL_POSITION_NED")) is not None:
        stamps.append((m._timestamp, m.time_boot_ms * 1e-3))
    assert len(stamps) > 100
    (w0, b0), (w1, b1) = stamps[0], stamps[-1]
    assert (w1 - w0) == pytest.approx(b1 - b0, abs=0.5)
    pytest.importorskip("matplotlib")
    for png in ("top_down.png", "flight_3d.png"):
        assert (run_dir / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", ["paper-m1", "paper-m2", "paper-m3", "paper-m4"])
def test_paper_mission_through_the_stack_agrees_with_simulate(tmp_path, name):
    up = Up(name, 5, tmp_path / "run")
    try:
        rc, res = up.result()
    except BaseException:
        sys.stderr.write(up.logs())
        raise
    assert res is not None, up.logs()
    check_against_simulate(name, res)
    assert rc == 0
    check_run_folder(tmp_path / "run", 6)


def test_two_instances_fly_side_by_side_without_crosstalk(tmp_path):
    a = Up("paper-m1", 3, tmp_path / "a")
    b = Up("paper-m2", 4, tmp_path / "b")
    try:
        (rc_a, res_a), (rc_b, res_b) = a.result(), b.result()
    except BaseException:
        sys.stderr.write(a.logs() + b.logs())
        raise
    finally:
        a.kill()
        b.kill()
    assert res_a is not None and res_b is not None, a.logs() + b.logs()
    # Each saw its own world only: its figures match its own mission. Six processes share two cores: the fc
    # holds the lockstep when its gcs falls behind, so no world sample goes stale.
    sys.stderr.write("".join(line for line in a.err + b.err if "WD_" in line or "Target" in line))
    check_against_simulate("paper-m1", res_a)
    check_against_simulate("paper-m2", res_b)
    assert rc_a == rc_b == 0
    check_run_folder(tmp_path / "a", 4)
    check_run_folder(tmp_path / "b", 5)


def test_ctrl_c_lands_the_vehicle_and_stops_the_stack(tmp_path):
    up = Up("paper-m1", 6, tmp_path / "run")
    try:
        up.wait_line("mission clock started")
        up.wait_line("FOLLOW_TARGET")
        os.killpg(up.proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole foreground group
        up.wait_line("interrupted: landing")
        up.wait_line("landed and disarmed")
        rc, res = up.result()
    finally:
        up.kill()
    assert rc == 130
    assert res is not None and res["success"] is False and res["interrupted"] is True
