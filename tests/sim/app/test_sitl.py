"""SITL over MAVLink: sim and fc as processes on loopback in lockstep, driven by a pymavlink script."""

import math
import signal

import pytest

from sim.__main__ import TRAJECTORY_RECORD
from sim.app.harness import running_stack

ARM, TAKEOFF, LAND = 400, 22, 21
SAFETY_ARMED = 128


def local_z(gcs, cond, timeout_s=60.0):
    return gcs.wait("LOCAL_POSITION_NED", cond, timeout_s)


def armed(hb):
    return bool(hb.base_mode & SAFETY_ARMED)


def takeoff_to(gcs, alt):
    gcs.wait_armable()
    assert gcs.command(ARM, 1).result == 0
    assert gcs.command(TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan).result == 0
    # PX4 reads param 7 as AMSL; NaN means MIS_TAKEOFF_ALT (2.5 m). Then we reposition up to `alt`.
    local_z(gcs, lambda m: m.z < -2.3)
    return gcs


def test_arm_takeoff_hover_land_and_disarm(tmp_path):
    with running_stack(tmp_path) as (_stack, gcs):
        hb = gcs.wait("HEARTBEAT")
        assert hb.autopilot == 12 and hb.type == 2 and not armed(hb)  # PX4, quadrotor, disarmed
        gcs.wait_armable()
        assert gcs.command(ARM, 1).result == 0
        # take off to 5 m above home at once (lockstep runs faster than the wall clock: an armed vehicle
        # that does not take off disarms after COM_DISARM_PRFLT of sim time); param 7 is AMSL (home 488 m)
        assert gcs.command(TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 493.0).result == 0
        gcs.wait("HEARTBEAT", armed)
        m = local_z(gcs, lambda m: abs(m.z + 5.0) < 0.3)
        t0 = m.time_boot_ms
        # hover: 5 s of sim time within 0.3 m
        m = local_z(gcs, lambda m: m.time_boot_ms > t0 + 2000)
        worst = 0.0
        while m.time_boot_ms < t0 + 7000:
            m = local_z(gcs, lambda _m: True)
            worst = max(worst, math.dist((m.x, m.y, m.z), (0.0, 0.0, -5.0)))
        assert worst < 0.3
        att = gcs.wait("ATTITUDE")
        assert abs(att.roll) < 0.05 and abs(att.pitch) < 0.05
        assert gcs.command(LAND).result == 0
        gcs.wait("HEARTBEAT", lambda hb: not armed(hb), 120.0)
        m = local_z(gcs, lambda _m: True)
        assert m.z == pytest.approx(0.0, abs=0.05)


def test_fc_restart_mid_hover_comes_up_disarmed(tmp_path):
    with running_stack(tmp_path, fc_args=("--estimator", "truth")) as (stack, gcs):
        takeoff_to(gcs, 2.5)
        t_kill = local_z(gcs, lambda m: abs(m.z + 2.5) < 0.2).time_boot_ms
        stack.kill("fc")
        # the sim waits: its clock does not run while no fc answers; the new fc sees the same time
        stack.start_fc()
        hb = gcs.wait("HEARTBEAT", lambda hb: True, 20.0)
        assert not armed(hb)
        m = local_z(gcs, lambda _m: True, 20.0)
        assert m.time_boot_ms < t_kill + 1000  # time stood still while no fc answered
        assert m.z < -1.0
        assert gcs.command(ARM, 1).result != 0  # falling, not landed: arming refused
        hb = gcs.wait("HEARTBEAT", lambda hb: True, 5.0)
        assert not armed(hb)


def test_fc_restart_mid_hover_on_the_ekf_has_no_state_until_it_aligns_on_the_ground(tmp_path):
    with running_stack(tmp_path) as (stack, gcs):
        takeoff_to(gcs, 2.5)
        local_z(gcs, lambda m: abs(m.z + 2.5) < 0.2)
        stack.kill("fc")
        stack.start_fc()
        hb = gcs.wait("HEARTBEAT", lambda hb: True, 20.0)
        assert not armed(hb)
        assert gcs.command(ARM, 1).result != 0  # no estimate (a falling vehicle cannot align): arming refused
        # the filter aligns only once the vehicle is still on the ground: the first position it gives is there
        m = local_z(gcs, lambda _m: True, 30.0)
        assert abs(m.z) < 0.3


def test_killed_sim_fc_reports_and_keeps_answering(tmp_path):
    with running_stack(tmp_path) as (stack, gcs):
        local_z(gcs, lambda _m: True)
        stack.kill("sim", signal.SIGKILL)
        st = gcs.wait("STATUSTEXT", lambda m: "Simulator link lost" in m.text, 20.0)
        assert st.severity <= 2
        hb = gcs.wait("HEARTBEAT")
        assert hb.autopilot == 12
        ack = gcs.command(ARM, 1)
        assert ack.result != 0  # no state: pre-arm fails, but the command is answered
        status = gcs.wait("SYS_STATUS", lambda _m: True, 10.0)
        assert not status.onboard_control_sensors_health & 0x10000000  # pre-arm check bit cleared


def _scripted_flight(tmp_path, name):
    traj = tmp_path / f"{name}.bin"
    cfg = tmp_path / name / "fc.yaml"
    cfg.write_text("nav: {disarm_preflight_s: 600}\n")  # the script idles armed for a while on purpose
    # on the truth: the estimator's covariance converges for ever (never a fixed point bit for bit), so a command
    # at a wall-clock moment would meet a different filter state
    with running_stack(tmp_path / name, sim_args=("--trajectory", str(traj)),
                       fc_args=("--config", str(cfg), "--estimator", "truth")) as (_stack, gcs):
        gcs.wait_armable()
        assert gcs.command(ARM, 1).result == 0
        t_arm = local_z(gcs, lambda _m: True).time_boot_ms
        local_z(gcs, lambda m: m.time_boot_ms > t_arm + 3000)  # rotors settle at idle: the state is a fixed point
        assert gcs.command(TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 493.0).result == 0
        t_up = local_z(gcs, lambda m: m.z < -4.7).time_boot_ms
        local_z(gcs, lambda m: m.time_boot_ms > t_up + 3000)
    rec = TRAJECTORY_RECORD
    data = traj.read_bytes()
    rows = [rec.unpack_from(data, k) for k in range(0, len(data) - rec.size + 1, rec.size)]
    start = next(i for i, r in enumerate(rows) if max(r[1:5]) > 0.11)  # first command above idle (0.1)
    return rows[start:start + 3000]  # 6 s of climb and hover, before any later wall-clock command


def test_the_same_scripted_flight_twice_gives_identical_trajectories(tmp_path):
    # ArduPilot's rule: wall-clock speed must not change the flight. Commands land at wall-clock moments, so
    # the two runs are compared from the first climbing command on, bit for bit.
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = _scripted_flight(tmp_path, "a")
    b = _scripted_flight(tmp_path, "b")
    assert len(a) == len(b) == 3000
    assert [r[1:] for r in a] == [r[1:] for r in b]
    assert min(r[7] for r in a) < -4.5  # it did climb to 5 m (p_D)
