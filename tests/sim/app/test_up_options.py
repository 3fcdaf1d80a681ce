"""`quadsitl up`'s clock default and --gcs-remote: real time without a mission (flying by hand), lockstep with one
(interfaces.md 8), and the ground-station link pointed where the user says."""

import socket
import subprocess
import sys

import pytest

from sim.app import cli, launcher
from sim.app.harness import ROOT, Gcs, free_port


def up_args(monkeypatch, argv):
    """The run_up arguments `quadsitl up ARGV` would start with (run_up itself not called)."""
    seen = {}

    def fake_run_up(instance, lockstep, speed, **kw):
        seen.update(instance=instance, lockstep=lockstep, speed=speed, **kw)
        return 0

    monkeypatch.setattr(launcher, "run_up", fake_run_up)
    args = cli.build_parser().parse_args(["up", *argv])
    assert args.func(args) == 0
    return seen


def test_without_a_mission_up_runs_in_real_time(monkeypatch):
    seen = up_args(monkeypatch, [])
    assert (seen["lockstep"], seen["speed"]) == (False, 1.0)


def test_with_a_mission_up_runs_in_lockstep(monkeypatch):
    seen = up_args(monkeypatch, [str(ROOT / "missions/paper-m1.yaml")])
    assert (seen["lockstep"], seen["speed"]) == (True, None)


def test_the_clock_flags_still_choose(monkeypatch):
    assert up_args(monkeypatch, ["--lockstep"])["lockstep"] is True
    seen = up_args(monkeypatch, [str(ROOT / "missions/paper-m1.yaml"), "--speed", "2"])
    assert (seen["lockstep"], seen["speed"]) == (False, 2.0)


def test_lockstep_with_a_speed_is_lockstep_at_most_that_fast(monkeypatch):
    seen = up_args(monkeypatch, ["--lockstep", "--speed", "1"])
    assert (seen["lockstep"], seen["speed"]) == (True, 1.0)
    assert launcher.child_argv(0, True, 1.0)["sim"][-3:] == ["--lockstep", "--speed", "1.0"]
    assert launcher.child_argv(0, True, None)["sim"][-1] == "--lockstep"
    assert launcher.clock_words(True, 1.0) == "lockstep, at most x1.0 real time"


def test_gcs_remote_goes_to_the_fc(monkeypatch):
    assert up_args(monkeypatch, ["--gcs-remote", "10.0.0.5:14551"])["extra_fc"] == ["--gcs-remote", "10.0.0.5:14551"]
    argv = launcher.mission_argv("m.yaml", 0, True, None, ROOT, extra_fc=["--gcs-remote", "h:1"])
    assert argv["fc"][-2:] == ["--gcs-remote", "h:1"]


@pytest.mark.parametrize("bad", ["nohost", "h:0", "h:99999", "h:x"])
def test_a_bad_gcs_remote_is_a_one_line_error(bad):
    r = subprocess.run([sys.executable, "-m", "sim.app.cli", "up", "--gcs-remote", bad], capture_output=True,
                       text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "--gcs-remote" in r.stderr


def test_the_fc_sends_its_ground_station_link_where_gcs_remote_says(tmp_path):
    """A real fc process: its HEARTBEATs arrive on the port --gcs-remote named, not on 14550."""
    port = free_port(socket.SOCK_DGRAM)
    gcs = Gcs(port)
    argv = launcher.child_argv(0, False, 1.0, extra_fc=["--gcs-remote", f"127.0.0.1:{port}",
                                                        "--gcs-bind", str(free_port(socket.SOCK_DGRAM)),
                                                        "--api-bind", str(free_port(socket.SOCK_DGRAM)),
                                                        "--sim", f"127.0.0.1:{free_port()}",
                                                        "--tlog", str(tmp_path / "fc.tlog")])["fc"]
    proc = subprocess.Popen(argv, cwd=tmp_path, stderr=subprocess.DEVNULL, env={"PYTHONPATH": str(ROOT)})
    try:
        hb = gcs.wait("HEARTBEAT", lambda m: m.get_srcSystem() == 1, 30.0)
        assert hb.autopilot == 12
    finally:
        proc.terminate()
        proc.wait(timeout=20)
        gcs.close()
