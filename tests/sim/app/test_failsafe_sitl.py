"""Failsafes with sim and fc as processes in lockstep: a replaced simulator, and the GCS link lost under spoofing."""

import math
import os
import signal
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

from fc.contracts.mav import mav
from sim.__main__ import TRAJECTORY_RECORD as RECORD
from sim.app.harness import running_stack

ARM, TAKEOFF = mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_NAV_TAKEOFF
SAFETY_ARMED = mav.MAV_MODE_FLAG_SAFETY_ARMED


def armed(hb):
    return bool(hb.base_mode & SAFETY_ARMED)


def take_off(gcs, alt_amsl_m=493.0):
    gcs.wait_armable()
    assert gcs.command(ARM, 1).result == 0
    assert gcs.command(TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, alt_amsl_m).result == 0


def test_a_new_sim_after_a_kill_is_never_flown_the_fc_disarms_and_says_so(tmp_path):
    traj = tmp_path / "sim.bin"  # each sim writes its own (the new one truncates it): the new vehicle's truth
    with running_stack(tmp_path, sim_args=("--trajectory", str(traj))) as (stack, gcs):
        take_off(gcs)
        gcs.wait("LOCAL_POSITION_NED", lambda m: m.z < -3.0, 60.0)
        stack.kill("sim", signal.SIGKILL)
        gcs.wait("STATUSTEXT", lambda m: "Simulator link lost" in m.text, 20.0)
        stack.start_sim()  # a new vehicle on the ground, same port
        st = gcs.wait("STATUSTEXT", lambda m: "Simulator reconnected: disarmed" in m.text, 30.0)
        assert st.severity == mav.MAV_SEVERITY_CRITICAL
        gcs.wait("HEARTBEAT", lambda hb: hb.get_srcComponent() == 1 and not armed(hb), 10.0)
        # 3 s of the new vehicle's (sim) time
        gcs.wait(("HEARTBEAT", "LOCAL_POSITION_NED"), lambda _m: traj.stat().st_size > 1600 * RECORD.size, 60.0)
        hb = gcs.wait("HEARTBEAT", lambda hb: hb.get_srcComponent() == 1, 10.0)
        assert not armed(hb)
    data = traj.read_bytes()
    rows = [RECORD.unpack_from(data, k) for k in range(0, len(data) - RECORD.size + 1, RECORD.size)]
    assert len(rows) >= 1500 and rows[0][0] == 0  # the new sim's own clock, from 0
    assert all(max(r[1:5]) == 0.0 for r in rows)  # its rotors never turned
    assert all(abs(r[7]) < 1e-9 for r in rows)  # and it stayed on the ground (p_D = 0)


def test_gcs_loss_holds_then_lands_and_spoofed_heartbeats_do_not_delay_it(tmp_path):
    cfg = tmp_path / "fc.yaml"
    tmp_path.mkdir(exist_ok=True)
    cfg.write_text("failsafe: {gcs_loss_s: 5.0, gcs_loss_action: land, action_delay_s: 2.0}\n"
                   "nav: {disarm_preflight_s: 600}\n")
    with running_stack(tmp_path, fc_args=("--config", str(cfg))) as (stack, gcs):
        # spoofs: another system on the API link, and another sysid from our own address on the GCS link (a
        # new address would take the link's replies: the pinned-link work's subject, not this test's)
        spoof = mavutil.mavlink_connection(f"udpout:127.0.0.1:{stack.ports.api_bind}", source_system=254,
                                           source_component=190)
        try:
            take_off(gcs)
            gcs.wait("LOCAL_POSITION_NED", lambda m: m.z < -4.0, 60.0)
            gcs.recv(0.0)  # a last heartbeat now
            gcs.heartbeats = False
            t_last = gcs._heartbeat_due - 1.0  # when it went (wall)
            due = 0.0
            boot_ms = [0]  # the fc's (sim) clock, from its telemetry

            def spoofing(m):
                nonlocal due
                if m.get_type() == "LOCAL_POSITION_NED":
                    boot_ms[0] = m.time_boot_ms
                now = time.monotonic()
                if now >= due:  # other systems' GCS heartbeats, 10 Hz
                    due = now + 0.1
                    spoof.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                    gcs.mav.srcSystem = 254
                    gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                    gcs.mav.srcSystem = 255

            gcs.wait("STATUSTEXT", lambda m: m.text == "GCS link lost: AUTO.LOITER", 20.0, on_message=spoofing)
            t_hold, hold_ms = time.monotonic(), boot_ms[0]
            gcs.wait("STATUSTEXT", lambda m: m.text == "GCS link lost: AUTO.LAND", 30.0, on_message=spoofing)
            t_land, land_ms = time.monotonic(), boot_ms[0]
            # loss -> Hold: COM_DL_LOSS_T of wall time after the last heartbeat (plus the way back)
            assert 5.0 <= t_hold - t_last < 5.0 + 1.0
            # Hold -> Land: COM_FAIL_ACT_T of fc (sim) time (telemetry at 30 Hz: its times are 33 ms apart)
            assert 2.0 - 0.1 <= (land_ms - hold_ms) / 1000.0 <= 2.0 + 0.1
            hb = gcs.wait("HEARTBEAT", lambda hb: hb.get_srcComponent() == 1, 5.0, on_message=spoofing)
            assert hb.system_status == mav.MAV_STATE_CRITICAL
            with open(tmp_path / "latency.txt", "w") as f:
                f.write(f"loss->hold {t_hold - t_last:.3f} s wall, hold->land {(land_ms - hold_ms) / 1000.0:.3f} s sim"
                        f" ({t_land - t_hold:.3f} s wall)\n")
        finally:
            spoof.close()
