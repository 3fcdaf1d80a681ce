"""The PX4-like ground-station surface over real UDP sockets, the controller in process (no sim process)."""

import itertools
import math

import pytest
from bench import Bench

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.links.udp import MavUdpLink
from fc.mavlink import builders
from fc.mavlink.builders import CAPABILITIES
from fc.mavlink.server import GcsServer
from sim.app.harness import Gcs, free_port
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

NAN = math.nan
ARM, TAKEOFF, SET_MODE = mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_DO_SET_MODE
REQUEST_MESSAGE, SET_INTERVAL = mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_SET_MESSAGE_INTERVAL



@pytest.fixture
def bench():
    b = Bench()
    b.pump(600)  # the land detector confirms the ground
    yield b
    b.close()


def test_autopilot_version_on_request(bench):
    ack = bench.command(REQUEST_MESSAGE, 148)
    assert ack.result == 0
    av = bench.request(lambda: None, "AUTOPILOT_VERSION", drain=False)
    assert av.capabilities == CAPABILITIES
    for bit in (4, 8, 16, 8192):  # MISSION_INT, COMMAND_INT, PARAM_ENCODE_BYTEWISE, MAVLINK2
        assert av.capabilities & bit


def test_set_message_interval_rules(bench):
    assert bench.command(SET_INTERVAL, 0, 100000).result == 2  # HEARTBEAT: denied
    assert bench.command(SET_INTERVAL, 9999, 100000).result == 3  # unknown: unsupported
    assert bench.command(SET_INTERVAL, 30, 50000).result == 0  # ATTITUDE at 20 Hz
    assert bench.server.links[0].streams["ATTITUDE"].interval_s == pytest.approx(0.05)
    assert bench.command(SET_INTERVAL, 30, -1).result == 0
    assert bench.server.links[0].streams["ATTITUDE"].interval_s == 0.0


def test_ftp_gets_a_fast_nak(bench):
    payload = [0] * 251
    payload[0], payload[3] = 7, 4  # seq 7, OpenFileRO
    reply = bench.request(lambda: bench.gcs.mav.file_transfer_protocol_send(0, 1, 1, payload),
                          "FILE_TRANSFER_PROTOCOL")
    assert reply.payload[3] == 129 and reply.payload[5] == 4 and reply.payload[0] == 8  # NAK to OpenFileRO


def test_commands_for_another_system_get_no_ack(bench):
    bench.gcs.mav.command_long_send(7, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    bench.pump(20)
    assert not [m for m in bench.gcs.seen if m.get_type() == "COMMAND_ACK"]
    assert not bench.fc.armed


@pytest.mark.parametrize(("params", "result"), [((0.5,), 2), ((NAN,), 2)])
def test_bad_arm_values_are_denied_and_change_nothing(bench, params, result):
    assert bench.command(ARM, *params).result == result
    assert not bench.fc.armed


def test_bad_mode_requests_are_refused(bench):
    mode = bench.fc.mode
    assert bench.command(SET_MODE, NAN, 4, 3).result == 2
    assert bench.command(SET_MODE, 1, 1, 0).result == 3  # MANUAL: not flown
    assert bench.command(SET_MODE, 1, 6, 0).result == 2  # OFFBOARD without a setpoint stream
    assert bench.fc.mode is mode


def _setpoint(bench, mask, frame=1, x=0.0, y=0.0, z=-3.0, vx=0.0, yaw=0.0):
    bench.gcs.mav.set_position_target_local_ned_send(0, 1, 1, frame, mask, x, y, z, vx, 0, 0, 0, 0, 0, yaw, 0)
    bench.pump(5)


@pytest.mark.parametrize(("mask", "frame", "x", "yaw"), [
    (0x9F8, 1, NAN, 0.0),  # NaN in a used field
    (0x9F8, 1, math.inf, 0.0),  # infinite
    (0x9F8, 1, 1.0, NAN),  # yaw used but NaN
    (0x9F8, 3, 1.0, 0.0),  # a global frame on the local-NED message
    (0x9FA, 1, 1.0, 0.0),  # y ignored, x and z used: partial axis masks
    (0x9F8 | 0x200, 1, 1.0, 0.0),  # force setpoint
    (0xFFF, 1, 0.0, 0.0),  # nothing to control
    (0x9F8, 1, 1e9, 0.0),  # out of range
])
def test_bad_setpoints_are_dropped_counted_and_change_nothing(bench, mask, frame, x, yaw):
    _setpoint(bench, mask, frame, x=x, yaw=yaw)
    assert sum(bench.server.rejected.values()) == 1
    assert bench.command(SET_MODE, 1, 6, 0).result == 2  # still no valid stream: Offboard refused


def test_offboard_position_setpoints_fly_the_vehicle(bench):
    assert bench.command(ARM, 1).result == 0
    for _ in range(5):
        _setpoint(bench, 0x9F8, x=2.0, z=-3.0)
    assert bench.command(SET_MODE, 1, 6, 0).result == 0
    assert bench.fc.mode is Mode.OFFBOARD
    for _ in range(400):  # 20 Hz setpoints for 20 s of sim time
        _setpoint(bench, 0x9F8, x=2.0, z=-3.0)
        bench.pump(20)
    p = bench.sim.state().p_ned_m
    assert math.dist(p, (2.0, 0.0, -3.0)) < 0.3


def test_offboard_stream_loss_gives_hold(bench):
    assert bench.command(ARM, 1).result == 0
    _setpoint(bench, 0x9F8, z=-3.0)
    assert bench.command(SET_MODE, 1, 6, 0).result == 0
    bench.pump(600)  # 1.2 s without setpoints
    assert bench.fc.mode is Mode.HOLD
    while bench.gcs.recv(0.0) is not None:
        pass
    assert any("Offboard setpoints lost" in m.text for m in bench.gcs.seen if m.get_type() == "STATUSTEXT")


def test_telemetry_set(bench):
    bench.pump(1000)
    while bench.gcs.recv(0.0) is not None:
        pass
    seen = {m.get_type() for m in bench.gcs.seen}
    for t in ("HEARTBEAT", "SYS_STATUS", "ATTITUDE", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED",
              "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE", "GPS_RAW_INT", "ALTITUDE", "VFR_HUD", "BATTERY_STATUS"):
        assert t in seen, t


def _param_set(bench, name, value, ptype=9):
    return bench.request(lambda: bench.gcs.mav.param_set_send(1, 1, name.encode(), value, ptype), "PARAM_VALUE",
                         lambda m: m.param_id == name)


def test_full_parameter_list_and_reads(bench):
    bench.gcs.mav.param_request_list_send(1, 1)
    bench.pump(3)
    values = {}
    while (m := bench.gcs.recv(0.05)) is not None:
        if m.get_type() == "PARAM_VALUE":
            values[m.param_id] = m
    count = bench.server.params.count
    hash_check = values.pop("_HASH_CHECK")  # PX4's hash of the set, first, index -1 (65535)
    assert hash_check.param_index == 65535 and hash_check.param_type == mav.MAV_PARAM_TYPE_UINT32
    assert len(values) == count > 60
    assert sorted(m.param_index for m in values.values()) == list(range(count))
    by_name = bench.request(lambda: bench.gcs.mav.param_request_read_send(1, 1, b"MIS_TAKEOFF_ALT", -1), "PARAM_VALUE")
    assert by_name.param_value == pytest.approx(2.5)
    by_index = bench.request(lambda: bench.gcs.mav.param_request_read_send(1, 1, b"", by_name.param_index),
                             "PARAM_VALUE")
    assert by_index.param_id == "MIS_TAKEOFF_ALT"


def test_takeoff_altitude_parameter_is_used_by_takeoff(bench):
    echo = _param_set(bench, "MIS_TAKEOFF_ALT", 4.0)
    assert echo.param_value == pytest.approx(4.0)
    assert bench.command(ARM, 1).result == 0
    assert bench.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN).result == 0
    bench.pump(25 * 500)
    assert bench.sim.state().p_ned_m[2] == pytest.approx(-4.0, abs=0.2)


def test_mavproxy_takeoff_5_below_home_climbs_to_the_minimum_takeoff_altitude_and_warns(bench):
    # Given an armed vehicle on the ground, home at 488 m AMSL
    assert bench.command(ARM, 1).result == 0
    # When MAVProxy's `takeoff 5` comes (param 7 = 5, which PX4 reads as AMSL: far below home)
    assert bench.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 5.0).result == mav.MAV_RESULT_ACCEPTED
    # Then PX4's warning is sent, and it climbs to MIS_TAKEOFF_ALT (2.5 m) and holds there
    warn = bench.request(lambda: None, "STATUSTEXT", lambda m: "minimum takeoff" in m.text, drain=False)
    assert warn.text == "Using minimum takeoff altitude: 2.50 m" and warn.severity == mav.MAV_SEVERITY_CRITICAL
    bench.pump(15 * 500)
    assert bench.fc.mode is Mode.HOLD
    assert math.dist(bench.sim.state().p_ned_m, (0.0, 0.0, -2.5)) < 0.1


@pytest.mark.parametrize(("name", "value", "ptype"), [("MIS_TAKEOFF_ALT", 1e6, 9), ("MIS_TAKEOFF_ALT", NAN, 9),
                                                      ("SMC_RATE_HZ", 250.0, 9), ("SMC_MODE", 5.0, 6)])
def test_bad_parameter_sets_echo_the_unchanged_value(bench, name, value, ptype):
    before = bench.server.params.get(name)
    if ptype == 6:
        import struct

        value = struct.unpack("<f", struct.pack("<i", int(value)))[0]
    echo = _param_set(bench, name, value, ptype)
    assert bench.server.params.get(name) == before
    assert bench.fc.cfg == bench.server.params.cfg
    assert echo.param_value == pytest.approx(before) or ptype == 6


def test_switching_the_controller_in_flight_is_bumpless(bench):
    assert bench.command(ARM, 1).result == 0
    assert bench.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN).result == 0
    bench.pump(20 * 500)
    import struct

    st = struct.unpack("<f", struct.pack("<i", 0))[0]
    _param_set(bench, "SMC_MODE", st, 6)
    assert bench.fc.cfg.controller == "st_smc"
    worst = 0.0
    for _ in range(5 * 500):
        bench.pump(1)
        worst = max(worst, math.dist(bench.sim.state().p_ned_m, (0.0, 0.0, -2.5)))
    assert worst < 0.1


def _command_int(bench, cmd, frame, x=0, y=0, z=0.0, params=(0.0, 0.0, 0.0, 0.0)):
    return bench.request(lambda: bench.gcs.mav.command_int_send(1, 1, frame, cmd, 0, 0, *params, x, y, z),
                         "COMMAND_ACK", lambda m: m.command == cmd)


def test_command_validation_classes(bench):
    # Given an armed vehicle in the air, holding
    assert bench.command(ARM, 1).result == 0
    assert bench.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN).result == 0
    bench.pump(15 * 500)
    mode, hold = bench.fc.mode, bench.fc.hold_ned_m
    # unknown command: UNSUPPORTED
    assert bench.command(31000).result == 3
    # DO_REPOSITION as COMMAND_LONG (PX4: COMMAND_INT only): UNSUPPORTED
    assert bench.command(192, -1, 1, 0, NAN, 47.4, 8.5, 500).result == 3
    # DO_REPOSITION in a local frame: UNSUPPORTED; with NaN altitude or lat out of range: DENIED
    assert _command_int(bench, 192, 1, 473977420, 85455940, 500.0).result == 3
    assert _command_int(bench, 192, 0, 473977420, 85455940, NAN).result == 2
    assert _command_int(bench, 192, 0, 2_000_000_000, 85455940, 500.0).result == 2
    # takeoff in the air and an absurd takeoff altitude: DENIED
    assert bench.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 1e7).result == 2
    # disarm in the air without the magic number: DENIED
    assert bench.command(ARM, 0).result == 2
    # Then nothing changed
    assert bench.fc.armed and bench.fc.mode is mode and bench.fc.hold_ned_m == hold


def test_follow_target_message_is_followed_at_px4s_distance_and_height(bench):
    from fc.contracts.geometry import ned_to_geodetic

    assert bench.command(ARM, 1).result == 0
    assert bench.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN).result == 0
    bench.pump(15 * 500)
    assert bench.command(SET_MODE, 1, 4, 8).result == 0  # AUTO.FOLLOW_TARGET
    lat, lon, alt = ned_to_geodetic((6.0, -3.0, -4.0), 47.397742, 8.545594, 488.0)
    for _ in range(300):  # 10 Hz for 30 s of sim time
        bench.gcs.mav.follow_target_send(0, 1, round(lat * 1e7), round(lon * 1e7), alt, [0, 0, 0], [0, 0, 0],
                                         [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], 0)
        bench.pump(50)
    # PX4's Follow Target: FLW_TGT_DST (8 m) from the target, FLW_TGT_HT (8 m) above home; a target at rest has
    # no course yet, so the vehicle stays on the side it came from (its bearing from the target when it began)
    assert bench.fc.mode is Mode.FOLLOW_TARGET
    p, home = bench.sim.state().p_ned_m, bench.fc.home_ned_m
    assert math.hypot(p[0] - 6.0, p[1] + 3.0) == pytest.approx(8.0, abs=0.3)
    assert p[2] == pytest.approx(home[2] - 8.0, abs=0.3)
    assert math.atan2(p[1] + 3.0, p[0] - 6.0) == pytest.approx(math.atan2(3.0 + home[1], home[0] - 6.0), abs=0.1)


def test_every_frame_on_a_link_takes_the_next_sequence_number(bench):
    bench.gcs.drain()
    seqs = []
    for _ in range(1000):  # 2 s of the fc's clock
        bench.pump(1)
        while (m := bench.gcs.recv(0.0)) is not None:
            seqs.append(m.get_seq())
    assert len(seqs) > 50  # streams, fast-packed and pymavlink-packed alike
    assert all(b == (a + 1) % 256 for a, b in itertools.pairwise(seqs)), seqs


def test_tlog_is_readable_by_pymavlink_and_flushed(tmp_path):
    # Given a link that logs, when messages go both ways, then the file parses with pymavlink record by
    # record, without closing it (flushed per record: a killed process leaves a readable log)
    from pymavlink import mavutil

    from fc.contracts.tlog import TlogWriter

    tlog = TlogWriter(tmp_path / "x.tlog")
    client_port = free_port(2)
    link = MavUdpLink("gcs", ("127.0.0.1", free_port(2)), ("127.0.0.1", client_port), 1, tlog=tlog)
    gcs = Gcs(client_port)
    try:
        for k in range(20):
            link.send(link.mav.heartbeat_encode(2, 12, 1, k, 3, 3))
        gcs.wait("HEARTBEAT", timeout_s=5)
        gcs.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        import select

        assert select.select([link.fileno()], [], [], 5.0)[0]
        assert link.recv()
        log = mavutil.mavlink_connection(str(tmp_path / "x.tlog"))
        types = []
        while (m := log.recv_match()) is not None:
            types.append(m.get_type())
        assert types.count("HEARTBEAT") == 20 and types.count("COMMAND_LONG") == 1
    finally:
        gcs.close()
        link.close()
        tlog.close()


def test_gcs_heartbeat_loss_is_detected_on_the_wall_clock(bench):
    # Given a ground station that sent heartbeats and an armed vehicle in the air

    assert bench.command(ARM, 1).result == 0
    assert bench.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN).result == 0
    bench.pump(15 * 500)
    bench.gcs.mav.heartbeat_send(6, 8, 0, 0, 4)  # MAV_TYPE_GCS
    bench.pump(2)
    seen = bench.server.gcs_watch.heartbeat_wall_s
    assert seen is not None
    # When the link checks the clock past COM_DL_LOSS_T, then Hold with the failsafe flagged (CRITICAL)
    bench.server.gcs_watch.check(seen + bench.fc.cfg.failsafe.gcs_loss_s + 0.1)
    assert bench.fc.failsafe == "GCS link lost" and bench.fc.mode is Mode.HOLD
    assert builders.heartbeat(bench.server.view).system_status == 5  # MAV_STATE_CRITICAL
    # and a new heartbeat clears it
    bench.gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
    bench.pump(2)
    assert bench.fc.failsafe is None
    assert bench.server.gcs_watch.heartbeat_wall_s > seen  # the new heartbeat was taken


def test_streams_due_together_share_a_datagram_and_each_is_a_tlog_record(tmp_path):
    """PX4 fills a datagram with what is due: one sendto per link per tick; pymavlink reads every frame in it."""
    import socket

    from pymavlink import mavutil

    from fc.contracts.tlog import TlogWriter
    from fc.links.udp import DATAGRAM_BYTES

    cfg = load_config()
    fc = FlightController(cfg)
    sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.setblocking(False)
    tlog = TlogWriter(tmp_path / "fc.tlog")
    link = MavUdpLink("api", ("127.0.0.1", free_port(2)), rx.getsockname(), 1, tlog=tlog, onboard=True)
    server = GcsServer(fc, [link], HomeOrigin(), 1)
    server.view.sensor.fields = (0, 0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.2, 0.0, 0.4, 1013.25, 0.0, 0.0, 15.0, 0x1FFF, 0)
    server.tick(sim.state())  # t = 0: every stream is due (and the heartbeat, on its own)
    tlog.close()
    mav = mavutil.mavlink.MAVLink(None)
    datagrams, sent = [], []
    while True:
        try:
            d = rx.recv(65536)
        except BlockingIOError:
            break
        datagrams.append(d)
        sent += [(m.get_type(), m.get_seq()) for m in mav.parse_buffer(d) or []]
    rx.close()
    link.close()
    streams = [n for n, s in server.links[0].streams.items() if s.interval_s > 0.0]
    names = [n for n, _ in sent]
    assert names[:2] == ["HEARTBEAT", "MISSION_CURRENT"]  # sent at once, each on its own
    assert names[2:] == [n for n in streams if n != "HOME_POSITION"]  # no home yet; the rest in one tick
    assert len(datagrams) < len(sent) and all(len(d) <= DATAGRAM_BYTES for d in datagrams)
    assert [q for _, q in sent] == list(range(len(sent)))  # one sequence, no gap
    logged = mavutil.mavlink_connection(str(tmp_path / "fc.tlog"))
    records = []
    while (m := logged.recv_match()) is not None:
        records.append((m.get_type(), m.get_seq()))
    assert records == sent  # each frame its own record, in the order sent


def test_status_messages_carry_their_fields_fast_or_not(bench):
    # SYS_STATUS, EXTENDED_SYS_STATE, GPS_RAW_INT and VFR_HUD go out through FastFrame from their wire-order
    # values: field by field, the message says what it should (that the fast frame is its pymavlink packing,
    # test_hil_codec's test_fast_telemetry_streams_equal_the_pymavlink_messages checks for every fast stream)
    from fc.contracts.geometry import ned_to_geodetic
    from fc.contracts.types import VehicleState

    srv = bench.server
    srv.view.state = VehicleState(12.5, (3.0, 4.0, -10.0), (1.0, 1.0, -0.5), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    s = builders.sys_status(srv.view)
    assert (s.load, s.voltage_battery, s.current_battery, s.battery_remaining) == (0, 16000, -1, -1)
    assert s.drop_rate_comm == s.errors_comm == 0
    assert s.onboard_control_sensors_present == s.onboard_control_sensors_enabled != 0
    e = builders.extended_sys_state(srv.view)
    assert (e.vtol_state, e.landed_state) == (0, int(bench.fc.landed_state()))
    g = builders.gps_raw_int(srv.view)
    h = srv.home
    lat, lon, alt = ned_to_geodetic((3.0, 4.0, -10.0), h.lat_deg, h.lon_deg, h.alt_m)
    assert (g.time_usec, g.fix_type, g.eph, g.epv, g.satellites_visible) == (12_500_000, 3, 70, 100, 10)
    assert (g.lat, g.lon, g.alt, g.vel, g.cog) == (round(lat * 1e7), round(lon * 1e7), round(alt * 1000), 141, 4500)
    v = builders.vfr_hud(srv.view)
    assert v.airspeed == v.groundspeed == pytest.approx(math.sqrt(2.0), rel=1e-6)
    assert (v.heading, v.alt, v.climb) == (0, pytest.approx(h.alt_m + 10.0), pytest.approx(0.5))


def test_a_refused_param_set_names_the_parameter_once_and_echoes_the_old_value(bench):
    old = bench.fc.cfg.apf.k_p_1_s
    pv = bench.request(lambda: bench.gcs.mav.param_set_send(1, 1, b"APF_KP", 1e38, mav.MAV_PARAM_TYPE_REAL32),
                       "PARAM_VALUE", lambda m: m.param_id == "APF_KP")
    assert pv.param_value == pytest.approx(old)
    text = bench.request(lambda: None, "STATUSTEXT", lambda m: "APF_KP" in m.text, drain=False).text
    assert text.count("APF_KP") == 1 and text.startswith("APF_KP")
