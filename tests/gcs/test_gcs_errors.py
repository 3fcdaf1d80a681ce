"""`quadsitl gcs` error paths: a bad mission file, an unreachable fc, and an fc that refuses to arm (a fake vehicle)."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import zenoh

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

from fc.contracts.world_codec import obstacles_key, target_key
from fc.links.world_link import zenoh_config
from sim.app.harness import free_port

ROOT = Path(__file__).resolve().parents[2]
M1 = ROOT / "missions" / "paper-m1.yaml"
TIMEOUT_S = 60.0


def gcs(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "gcs", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=TIMEOUT_S, env={**os.environ, "PYTHONPATH": str(ROOT)})


def error_line(proc: subprocess.CompletedProcess[str]) -> str:
    lines = [line for line in proc.stderr.splitlines() if "error:" in line]
    assert len(lines) == 1, proc.stderr
    return lines[0]


def test_a_bad_mission_file_is_a_one_line_error_naming_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(M1.read_text().replace("duration_s: 60", "duration_s: 60\nwind_speed: 3"))
    proc = gcs(str(bad), cwd=tmp_path)
    assert proc.returncode == 2
    line = error_line(proc)
    assert "bad.yaml" in line and "wind_speed" in line
    assert proc.stdout == ""


def test_a_mission_override_the_fc_has_no_parameter_for_is_a_one_line_error_before_connecting(tmp_path):
    bad = tmp_path / "apf.yaml"
    bad.write_text(M1.read_text().replace("apf: {}", "apf: {k_p: 1.0}"))
    proc = gcs(str(bad), "--connect-timeout", "1", cwd=tmp_path)
    assert proc.returncode == 2
    assert "apf.k_p" in error_line(proc)
    assert proc.stdout == ""


def test_an_unreachable_fc_is_a_one_line_error(tmp_path):
    port, zport = free_port(), free_port()
    proc = gcs(str(M1), "--mavlink", f"udpin:127.0.0.1:{port}", "--connect-timeout", "1",
               "--zenoh-listen", f"tcp/127.0.0.1:{zport}", "--no-plot", cwd=tmp_path)
    assert proc.returncode == 2
    assert "no heartbeat from system 1" in error_line(proc)
    assert proc.stdout == ""


class FakeVehicle:
    """Just enough of a PX4 autopilot for the gcs to reach its arm command, which it DENIES."""

    def __init__(self, gcs_port: int) -> None:
        self.m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=1, source_component=1)
        self.stop = threading.Event()
        self.arm_requests = 0
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        mav = self.m.mav
        t_ms = 0
        while not self.stop.is_set():
            t_ms += 20
            mav.heartbeat_send(2, 12, 1, (4 << 16) | (3 << 24), 3)  # quadrotor, PX4, AUTO.LOITER, STANDBY
            mav.sys_status_send(0x10000000, 0x10000000, 0x10000000, 0, 12000, -1, 100, 0, 0, 0, 0, 0, 0)
            mav.local_position_ned_send(t_ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            msg = self.m.recv_match(blocking=True, timeout=0.05)  # paces the telemetry: about 20 Hz
            while msg is not None:
                self.answer(msg)
                msg = self.m.recv_match(blocking=False)

    def answer(self, msg) -> None:
        mav = self.m.mav
        t = msg.get_type()
        if t == "PARAM_SET":
            mav.param_value_send(msg.param_id.encode(), msg.param_value, msg.param_type, 100, 0)
        elif t == "PARAM_REQUEST_READ":
            mav.param_value_send(msg.param_id.encode(), 0.2, 9, 100, 0)
        elif t == "COMMAND_LONG":
            if msg.command == 400:
                self.arm_requests += 1
                mav.statustext_send(4, b"Arming denied: fake vehicle")
                mav.command_ack_send(msg.command, 2)  # DENIED
            else:
                mav.command_ack_send(msg.command, 0)

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)
        self.m.close()


def test_a_refused_arm_is_a_one_line_error_with_the_vehicle_s_reason(tmp_path):
    port, zport = free_port(), free_port()
    proc = subprocess.Popen([sys.executable, "-m", "gcs", str(M1), "--mavlink", f"udpin:127.0.0.1:{port}",
                             "--referee", "off", "--zenoh-listen", f"tcp/127.0.0.1:{zport}", "--no-plot"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    vehicle = None
    session = zenoh.open(zenoh_config("peer", connect=[f"tcp/127.0.0.1:{zport}"]))
    try:
        # stand in for the fc's world subscriptions (the gcs waits until both keys are matched)
        subs = [session.declare_subscriber(k(1)) for k in (target_key, obstacles_key)]
        vehicle = FakeVehicle(port)
        out, err = proc.communicate(timeout=TIMEOUT_S)
        for sub in subs:
            sub.undeclare()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if vehicle is not None:
            vehicle.close()
        session.close()
    assert proc.returncode == 2, err
    line = error_line(subprocess.CompletedProcess(proc.args, proc.returncode, out, err))
    assert "arm refused (DENIED): Arming denied: fake vehicle" in line
    assert vehicle.arm_requests == 1
    assert out == ""
