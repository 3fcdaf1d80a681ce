"""QGroundControl's connect sequence, replayed step by step with pymavlink against the fc process (sim + fc, lockstep).

Followed from QGC's source (mavlink/qgroundcontrol; 4.4 and master where they differ, said so):
- src/Vehicle/MultiVehicleManager.cc `_vehicleHeartbeatInfo`: on the vehicle's first HEARTBEAT QGC creates the
  Vehicle and sends its own HEARTBEAT at once ("this allows PX4 to start accepting commands"), then at 1 Hz
  (system 255, component 190 MISSIONPLANNER, MAV_TYPE_GCS: `sim.app.harness.Gcs`).
- src/Vehicle/InitialConnectStateMachine.cc, in its order: REQUEST_MESSAGE(AUTOPILOT_VERSION) (on failure QGC
  assumes MAVLINK2 + MISSION_INT + COMMAND_INT + FENCE + RALLY for PX4); REQUEST_MESSAGE(PROTOCOL_VERSION)
  (`_protocolVersionRequestMessageHandler`: its max_version, or 100 on any failure, becomes the highest MAVLink the
  links speak); component information; standard modes; parameters; mission, geofence, rally downloads.
- src/Vehicle/Vehicle.cc `requestMessage` / `sendMavCommand`: COMMAND_LONG to component 1, ACK timeout 3 s, 3 tries;
  after an ACCEPTED ACK the message is awaited 1 s; a NACK ends the request at once (RequestMessageFailureCommandError).
- src/Vehicle/ComponentInformation/ComponentInformationManager.cc: REQUEST_MESSAGE(COMPONENT_METADATA), on failure
  falling back to the deprecated COMPONENT_INFORMATION; both NACKed, QGC uses its built-in metadata.
- src/Vehicle/StandardModes.cc: REQUEST_MESSAGE(AVAILABLE_MODES, index) from 1, then mode_index + 1, until mode_index
  >= number_modes (DAILY_BUILD only in 4.4).
- src/FactSystem/ParameterManager.cc: PARAM_REQUEST_LIST to component 0 (MAV_COMP_ID_ALL), sent again up to 4 times
  5 s apart while nothing comes; missing indices re-read by index in batches of 10, each up to 5 times (3 s apart);
  `_HASH_CHECK` (`_tryCacheHashLoad`): if QGC's cache of this vehicle has the same CRC32 (QGC::crc32 over the names and
  4-byte values, name order), it loads the cache and sends PARAM_SET `_HASH_CHECK` back so PX4 stops the list.
- src/MissionManager/PlanManager.cc: per plan type MISSION_REQUEST_LIST, MISSION_REQUEST_INT per item, MISSION_ACK
  ACCEPTED at the end, also for count 0 (`_readTransactionComplete`); ack timeout 1.5 s, retry 0.25 s, 5 tries.
- Vehicle.cc `_parametersReady`: SYSTEM_TIME twice. Message intervals: QGC's PX4 plugin sets none at connect (its
  ArduPilot plugin asks HOME_POSITION and EXTENDED_SYS_STATE at 1 s; checked here as ACCEPTED all the same); home
  comes from PX4's HOME_POSITION stream (0.5 Hz).

PROTOCOL_VERSION (300) is answered as PX4 answers it (ACCEPTED, then version 200, min 100, max 200, zero hashes;
the message comes from quadsitl's dialect file, fc/contracts/mav.py), for REQUEST_MESSAGE(300) and the deprecated
MAV_CMD_REQUEST_PROTOCOL_VERSION alike. So QGC 4.x keeps its links on MAVLink 2, and the replay speaks what QGC
would after that step (MAVLink 1 below 200). pymavlink's `all` dialect, the replay's, has no message 300: the
replay decodes it as QGC's MAVLink library does, with the fc's dialect (bench.fc_dialect). COMPONENT_METADATA and
COMPONENT_INFORMATION are in no pymavlink 2.4.50 dialect: NACKed UNSUPPORTED at once, and QGC uses its built-in
metadata. The two tests at the end: MAVLink 1 frames (QGC 4.x if PROTOCOL_VERSION were lost) are still dropped by
default with the fc's warning, and answered with `link.mavlink1: accept` (MAV_PROTO_V1).

Fence and rally download with count 0: the fc flies no uploaded fence or rally points (its fence is the GF_*
parameters) and refuses to store them; the mission is uploaded first so its download has items.
The wall bound is a sanity bound for a loaded CI machine, not a speed test (`quadsitl bench` has the speeds).
"""

from __future__ import annotations

import io
import math
import struct
import time
from dataclasses import dataclass, field

from bench import fc_dialect

from fc.contracts.geometry import ned_to_geodetic
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.contracts.param_wire import HASH_CHECK, decode_value, param_id_str
from fc.estimation.estimator import HomeOrigin
from sim.app.harness import running_stack

REQUEST_MESSAGE = mav.MAV_CMD_REQUEST_MESSAGE
AUTOPILOT = mav.MAV_COMP_ID_AUTOPILOT1
ACK_TIMEOUT_S, ACK_TRIES, MESSAGE_WAIT_S = 3.0, 3, 1.0  # Vehicle::sendMavCommand / requestMessage
PARAM_LIST_RETRY_S, PARAM_LIST_TRIES = 5.0, 1 + 4  # ParameterManager: the first request and 4 more
PARAM_READ_WAIT_S, PARAM_READ_TRIES, PARAM_BATCH = 3.0, 5, 10
PLAN_ACK_TIMEOUT_S, PLAN_TRIES = 1.5, 5  # PlanManager
CONNECT_SANITY_S = 30.0  # the whole sequence on a loaded 2-core CI machine (0.2-0.35 s here)
HOME = HomeOrigin()
NAN = math.nan
REL = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
# The ids QGC puts in REQUEST_MESSAGE's param1 for messages no pymavlink 2.4.50 dialect has (so the fc cannot build
# them, and says UNSUPPORTED): QGC's MAVLINK_MSG_ID_COMPONENT_METADATA, _COMPONENT_INFORMATION.
QGC_ONLY_IDS = {"COMPONENT_METADATA": 397, "COMPONENT_INFORMATION": 395}
MAVLINK1_ONLY = 100  # QGC's _maxProtoVersion when PROTOCOL_VERSION failed: its links send MAVLink 1


def at(n: float, e: float) -> tuple[int, int]:
    lat, lon, _ = ned_to_geodetic((n, e, 0.0), HOME.lat_deg, HOME.lon_deg, HOME.alt_m)
    return round(lat * 1e7), round(lon * 1e7)


PLAN = [(REL, mav.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 0.0, NAN, *at(0.0, 0.0), 5.0),
        (REL, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, 0.0, NAN, *at(8.0, 0.0), 5.0),
        (REL, mav.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, NAN, *at(8.0, 4.0), 0.0)]


def qgc4_max_proto_version(result: int, got: list) -> int:
    """InitialConnectStateMachine::_protocolVersionRequestMessageHandler (QGC 4.4): the PROTOCOL_VERSION's
    max_version, or MAVLink 1 only on any failure (a NACK, no ACK, no message)."""
    if result != mav.MAV_RESULT_ACCEPTED or not got:
        return MAVLINK1_ONLY
    return got[0].max_version


def speak(link, max_proto_version: int) -> None:
    """QGC's links after Vehicle::_setMaxProtoVersion: below 200 every frame the MAVLink object `link` sends goes out
    in MAVLink 1 (its `*_send` methods pass force_mavlink1=False to `send`: overridden)."""
    if max_proto_version < 200:
        send = link.send
        link.send = lambda msg, force_mavlink1=False: send(msg, force_mavlink1=True)


def qgc_crc32(data: bytes, state: int) -> int:
    """QGC::crc32 (QGC.cc), bit by bit: the reflected CRC-32 without pre- or post-inversion."""
    for b in data:
        x = (state ^ b) & 0xFF
        for _ in range(8):
            x = (x >> 1) ^ (0xEDB88320 if x & 1 else 0)
        state = x ^ (state >> 8)
    return state


def qgc_cache_hash(values: dict[str, tuple[int, float]]) -> int:
    """ParameterManager::_tryCacheHashLoad over a cache of {name: (MAV_PARAM_TYPE, wire value)} (QMap: name order)."""
    crc = 0
    for name in sorted(values):
        _ptype, wire = values[name]
        raw = struct.pack("<f", wire)  # PX4's bytewise encoding: the wire float's bytes are the value's bytes
        crc = qgc_crc32(name.encode(), crc)
        crc = qgc_crc32(raw, crc)
    return crc


@dataclass
class Replay:
    """What the replay saw: the answer time of each step [s of wall time] and the answers themselves."""

    gcs: object
    steps: dict[str, float] = field(default_factory=dict)
    max_proto_version: int = 0  # QGC's _maxProtoVersion (0: not known yet)

    def timed(self, name: str, t0: float) -> None:
        self.steps[name] = time.monotonic() - t0

    def recv(self, timeout_s: float):
        """The next message, as QGC's MAVLink library decodes it (bench.fc_dialect)."""
        return fc_dialect(self.gcs.recv(timeout_s))

    def request_message(self, msgid: int, param2: float = 0.0, want: str | None = None) -> tuple[int, list]:
        """QGC's Vehicle::requestMessage: the ACK result and the messages of type `want` that came with it."""
        return self.request(REQUEST_MESSAGE, (msgid, param2), want)

    def request(self, cmd: int, params: tuple[float, ...], want: str | None) -> tuple[int, list]:
        """A command answered by a message: the ACK result (3 tries) and the `want` messages, awaited 1 s after an
        ACCEPTED ACK (PX4 sends the message before the ACK, the fc after it)."""
        gcs = self.gcs
        p = list(params) + [0.0] * (7 - len(params))
        for _ in range(ACK_TRIES):
            gcs.mav.command_long_send(1, AUTOPILOT, cmd, 0, *p)
            got: list = []
            ack = None
            deadline = time.monotonic() + ACK_TIMEOUT_S
            while ack is None and time.monotonic() < deadline:
                m = self.recv(0.2)
                if m is None:
                    continue
                if m.get_type() == "COMMAND_ACK" and m.command == cmd:
                    ack = m
                elif want is not None and m.get_type() == want:
                    got.append(m)
            if ack is None:
                continue
            deadline = time.monotonic() + MESSAGE_WAIT_S
            while ack.result == mav.MAV_RESULT_ACCEPTED and want is not None and not got:
                assert time.monotonic() < deadline, f"{want} not sent within {MESSAGE_WAIT_S} s of the ACK"
                m = self.recv(0.2)
                if m is not None and m.get_type() == want:
                    got.append(m)
            return ack.result, got
        raise AssertionError(f"command {cmd} ({params}) never acked in {ACK_TRIES} tries")

    def command(self, cmd: int, *params: float) -> int:
        """Vehicle::sendMavCommand: the ACK result."""
        for _ in range(ACK_TRIES):
            try:
                return self.gcs.command(cmd, *params, timeout_s=ACK_TIMEOUT_S, target=(1, AUTOPILOT)).result
            except TimeoutError:
                continue
        raise AssertionError(f"command {cmd} never acked")

    def param_load(self) -> tuple[dict[str, tuple[int, float]], object, int]:
        """ParameterManager's load: the values, the _HASH_CHECK PARAM_VALUE, and how many reads were re-sent."""
        gcs = self.gcs
        values: dict[str, tuple[int, float]] = {}
        by_index: dict[int, str] = {}
        count = None
        hash_msg = None
        for _ in range(PARAM_LIST_TRIES):
            gcs.mav.param_request_list_send(1, 0)  # MAV_COMP_ID_ALL
            deadline = time.monotonic() + PARAM_LIST_RETRY_S
            while time.monotonic() < deadline:
                m = gcs.recv(0.2)
                if m is None:
                    if values:
                        break  # the burst ended: on to the missing ones
                    continue
                if m.get_type() != "PARAM_VALUE":
                    continue
                name = param_id_str(m.param_id)
                if name == HASH_CHECK:
                    hash_msg = m
                    continue
                values[name] = (m.param_type, m.param_value)
                by_index[m.param_index] = name
                count = m.param_count
                if len(values) == count:
                    break
            if values:
                break
        assert count is not None, "no PARAM_VALUE for PARAM_REQUEST_LIST"
        rereads = 0
        for _ in range(PARAM_READ_TRIES):
            missing = [i for i in range(count) if i not in by_index][:PARAM_BATCH]
            if not missing:
                break
            for i in missing:
                gcs.mav.param_request_read_send(1, AUTOPILOT, b"", i)
                rereads += 1
            deadline = time.monotonic() + PARAM_READ_WAIT_S
            while time.monotonic() < deadline and any(i not in by_index for i in missing):
                m = gcs.recv(0.2)
                if m is not None and m.get_type() == "PARAM_VALUE" and param_id_str(m.param_id) != HASH_CHECK:
                    values[param_id_str(m.param_id)] = (m.param_type, m.param_value)
                    by_index[m.param_index] = param_id_str(m.param_id)
        assert len(by_index) == count, f"parameters missing after the re-reads: {count - len(by_index)}"
        return values, hash_msg, rereads

    def download(self, mission_type: int) -> list:
        """PlanManager's read of one plan type: its MISSION_ITEM_INTs (MISSION_ACK ACCEPTED sent at the end)."""
        gcs = self.gcs
        count = None
        for _ in range(PLAN_TRIES):
            gcs.mav.mission_request_list_send(1, AUTOPILOT, mission_type)
            try:
                count = gcs.wait("MISSION_COUNT", lambda m: m.mission_type == mission_type, PLAN_ACK_TIMEOUT_S)
                break
            except TimeoutError:
                continue
        assert count is not None, f"no MISSION_COUNT for type {mission_type}"
        items = []
        for seq in range(count.count):
            item = None
            for _ in range(PLAN_TRIES):
                gcs.mav.mission_request_int_send(1, AUTOPILOT, seq, mission_type)
                try:
                    item = gcs.wait("MISSION_ITEM_INT", lambda m, s=seq: m.seq == s and m.mission_type == mission_type,
                                    PLAN_ACK_TIMEOUT_S)
                    break
                except TimeoutError:
                    continue
            assert item is not None, f"no MISSION_ITEM_INT {seq}"
            items.append(item)
        gcs.mav.mission_ack_send(1, AUTOPILOT, mav.MAV_MISSION_ACCEPTED, mission_type)
        return items


def upload_plan(gcs) -> int:
    """The plan already on the vehicle when QGC connects (uploaded before the replay): the MISSION_ACK type."""
    gcs.mav.mission_count_send(1, AUTOPILOT, len(PLAN), mav.MAV_MISSION_TYPE_MISSION)
    while True:
        m = gcs.wait(("MISSION_REQUEST_INT", "MISSION_ACK"), timeout_s=10.0)
        if m.get_type() == "MISSION_ACK":
            return m.type
        frame, cmd, p1, p2, p3, p4, x, y, z = PLAN[m.seq]
        gcs.mav.mission_item_int_send(1, AUTOPILOT, m.seq, frame, cmd, int(m.seq == 0), 1, p1, p2, p3, p4, x, y, z,
                                      mav.MAV_MISSION_TYPE_MISSION)


def replay(gcs) -> Replay:
    """QGC's InitialConnectStateMachine against the vehicle `gcs` talks to, asserting every answer."""
    r = Replay(gcs)
    t_all = time.monotonic()

    # 1. AUTOPILOT_VERSION: PX4 v1.16.0 official, the capabilities QGC reads, a uid
    t0 = time.monotonic()
    result, (av, *_) = r.request_message(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, want="AUTOPILOT_VERSION")
    r.timed("autopilot_version", t0)
    assert result == mav.MAV_RESULT_ACCEPTED
    version = [(av.flight_sw_version >> s) & 0xFF for s in (24, 16, 8, 0)]
    assert version == [1, 16, 0, mav.FIRMWARE_VERSION_TYPE_OFFICIAL]
    for cap in (mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2, mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
                mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT, mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
                mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE, mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY):
        assert av.capabilities & cap, cap
    assert av.uid != 0

    # 2. PROTOCOL_VERSION as PX4 sends it, in MAVLink 2 (also for the deprecated command): QGC stays on MAVLink 2
    for name, msgid in QGC_ONLY_IDS.items():
        assert msgid not in mav.mavlink_map, f"pymavlink has {name} now: the fc can build and send it"
    t0 = time.monotonic()
    result, got = r.request_message(mav.MAVLINK_MSG_ID_PROTOCOL_VERSION, want="PROTOCOL_VERSION")
    r.timed("protocol_version", t0)
    assert result == mav.MAV_RESULT_ACCEPTED and len(got) == 1
    pv = got[0]
    assert (pv.version, pv.min_version, pv.max_version) == (200, 100, 200)
    assert pv.spec_version_hash == [0] * 8 and pv.library_version_hash == [0] * 8  # no git hash known
    assert pv.get_msgbuf()[0] == 0xFD  # MAVLink 2, which a link QGC had set to MAVLink 1 would still read
    r.max_proto_version = qgc4_max_proto_version(result, got)
    assert r.max_proto_version == 200  # no fallback to MAVLink 1
    speak(gcs.mav, r.max_proto_version)
    result, got = r.request(mav.MAV_CMD_REQUEST_PROTOCOL_VERSION, (mav.MAV_BOOL_TRUE,), "PROTOCOL_VERSION")
    assert result == mav.MAV_RESULT_ACCEPTED and [m.max_version for m in got] == [200]

    # 3. component information: COMPONENT_METADATA, then COMPONENT_INFORMATION, both NACKed at once
    t0 = time.monotonic()
    assert r.request_message(QGC_ONLY_IDS["COMPONENT_METADATA"])[0] == mav.MAV_RESULT_UNSUPPORTED
    assert r.request_message(QGC_ONLY_IDS["COMPONENT_INFORMATION"])[0] == mav.MAV_RESULT_UNSUPPORTED
    r.timed("component_information", t0)

    # 4. standard modes, one index at a time
    t0 = time.monotonic()
    modes, index = [], 1
    while True:
        result, got = r.request_message(mav.MAVLINK_MSG_ID_AVAILABLE_MODES, index, want="AVAILABLE_MODES")
        assert result == mav.MAV_RESULT_ACCEPTED and [m.mode_index for m in got] == [index]
        modes.append(got[0])
        if got[0].mode_index >= got[0].number_modes:
            break
        index += 1
    r.timed("standard_modes", t0)
    assert {Mode.from_custom_mode(m.custom_mode) for m in modes} == set(Mode)
    by_mode = {Mode.from_custom_mode(m.custom_mode): m for m in modes}
    assert by_mode[Mode.MISSION].standard_mode == mav.MAV_STANDARD_MODE_MISSION
    assert by_mode[Mode.HOLD].mode_name == "Hold"

    # 5. parameters, with _HASH_CHECK: first a load without a cache, then the cache check QGC makes next time
    t0 = time.monotonic()
    values, hash_msg, rereads = r.param_load()
    r.timed("parameters", t0)
    assert rereads == 0  # the list came whole
    assert hash_msg is not None and hash_msg.param_type == mav.MAV_PARAM_TYPE_UINT32
    vehicle_hash = struct.unpack("<I", struct.pack("<f", hash_msg.param_value))[0]
    assert vehicle_hash == qgc_cache_hash(values), "QGC's cache check would never match"
    assert decode_value("float", values["MIS_TAKEOFF_ALT"][1], values["MIS_TAKEOFF_ALT"][0]) > 0.0
    # (the next connect, the cache matching): PARAM_SET _HASH_CHECK is taken without a word
    gcs.mav.param_set_send(1, 0, HASH_CHECK.encode(), hash_msg.param_value, mav.MAV_PARAM_TYPE_UINT32)
    gcs.mav.param_request_read_send(1, AUTOPILOT, b"MIS_TAKEOFF_ALT", -1)
    seen = []
    gcs.wait("PARAM_VALUE", lambda m: param_id_str(m.param_id) == "MIS_TAKEOFF_ALT", 5.0, on_message=seen.append)
    assert not [m for m in seen if m.get_type() in ("PARAM_ERROR", "PARAM_VALUE")
                and param_id_str(m.param_id) == HASH_CHECK]
    # Vehicle::_parametersReady: SYSTEM_TIME twice (the fc keeps its sim clock: ignored)
    for _ in range(2):
        gcs.mav.system_time_send(int(time.time() * 1e6), 0)

    # 6. mission, geofence, rally
    t0 = time.monotonic()
    items = r.download(mav.MAV_MISSION_TYPE_MISSION)
    fence = r.download(mav.MAV_MISSION_TYPE_FENCE)
    rally = r.download(mav.MAV_MISSION_TYPE_RALLY)
    r.timed("plan", t0)
    assert [(m.seq, m.command, m.frame, m.x, m.y) for m in items] == [
        (i, cmd, frame, x, y) for i, (frame, cmd, _p1, _p2, _p3, _p4, x, y, _z) in enumerate(PLAN)]
    assert [m.z for m in items] == [z for *_, z in PLAN]
    assert fence == [] and rally == []

    # home from the HOME_POSITION stream; the intervals QGC's ArduPilot plugin sets are accepted too
    t0 = time.monotonic()
    home = gcs.wait("HOME_POSITION", timeout_s=10.0)
    r.timed("home_position", t0)
    assert abs(home.latitude * 1e-7 - HOME.lat_deg) < 1e-5 and abs(home.longitude * 1e-7 - HOME.lon_deg) < 1e-5
    assert abs(home.altitude * 1e-3 - HOME.alt_m) < 1.0
    for msgid in (mav.MAVLINK_MSG_ID_HOME_POSITION, mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE):
        assert r.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, 1e6) == mav.MAV_RESULT_ACCEPTED

    r.timed("total", t_all)
    return r


def test_qgc_connect_sequence_gets_every_answer(tmp_path):
    with running_stack(tmp_path) as (_stack, gcs):
        # GIVEN a vehicle on the ground with a plan on it (QGC's HEARTBEAT goes out with the first read)
        gcs.wait_armable()
        assert upload_plan(gcs) == mav.MAV_MISSION_ACCEPTED
        gcs.drain()
        # WHEN QGC connects  THEN every step is answered, with the right content
        r = replay(gcs)
        assert r.steps["total"] < CONNECT_SANITY_S, r.steps
        # AND QGC 4.x spoke MAVLink 2 throughout: nothing was dropped as MAVLink 1
        assert r.max_proto_version == 200
        assert not [m for m in gcs.seen if m.get_type() == "STATUSTEXT" and "mavlink1" in m.text]
        # AND the vehicle is still fine: the GCS link up, nothing armed
        hb = gcs.wait("HEARTBEAT", lambda m: m.get_srcComponent() == AUTOPILOT, 5.0)
        assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED


def send_v1(gcs, msg) -> None:
    """One frame in MAVLink 1, as QGC 4.x sends after `_setMaxProtoVersion(100)`."""
    gcs.m.write(msg.pack(gcs.mav, force_mavlink1=True))
    gcs.mav.seq = (gcs.mav.seq + 1) & 0xFF


def test_qgc4_would_fall_back_only_without_the_answer():
    # the handler's rule itself: any failure means MAVLink 1, the answer's max_version otherwise
    assert qgc4_max_proto_version(mav.MAV_RESULT_UNSUPPORTED, []) == MAVLINK1_ONLY
    assert qgc4_max_proto_version(mav.MAV_RESULT_ACCEPTED, []) == MAVLINK1_ONLY  # acked, message lost
    pv = mav.MAVLink_protocol_version_message(200, 100, 200, [0] * 8, [0] * 8)
    assert qgc4_max_proto_version(mav.MAV_RESULT_ACCEPTED, [pv]) == 200
    # and what the replay then sends: MAVLink 2 frames at 200, MAVLink 1 frames below
    for version, marker in ((200, 0xFD), (MAVLINK1_ONLY, 0xFE)):
        out = io.BytesIO()
        link = mav.MAVLink(out, 255, 190)
        speak(link, version)
        link.param_request_list_send(1, 0)
        assert out.getvalue()[0] == marker, version


def test_mavlink1_frames_are_still_dropped_with_a_warning_by_default(tmp_path):
    with running_stack(tmp_path) as (_stack, gcs):
        # GIVEN a ground station speaking MAVLink 1 (QGC 4.x had PROTOCOL_VERSION been lost)
        gcs.drain()
        send_v1(gcs, mav.MAVLink_param_request_list_message(1, 0))
        # THEN the frame is dropped, and the fc says so once
        text = gcs.wait("STATUSTEXT", lambda m: "mavlink1" in m.text, 10.0)
        assert text.text == "Link gcs: dropped 1 mavlink1 frame(s)"
        assert not [m for m in gcs.seen if m.get_type() == "PARAM_VALUE"]


def test_a_mavlink1_ground_station_connects_with_link_mavlink1_accept(tmp_path):
    cfg = tmp_path / "v1.yaml"
    cfg.write_text("link: {mavlink1: accept}\n")  # MAV_PROTO_V1 (README)
    with running_stack(tmp_path, fc_args=("--config", str(cfg))) as (_stack, gcs):
        gcs.drain()
        send_v1(gcs, mav.MAVLink_param_request_list_message(1, 0))
        first = gcs.wait("PARAM_VALUE", timeout_s=10.0)
        names = {param_id_str(first.param_id)}
        while len(names) < first.param_count + 1:  # and _HASH_CHECK
            names.add(param_id_str(gcs.wait("PARAM_VALUE", timeout_s=5.0).param_id))
        assert HASH_CHECK in names
        # the mission download in MAVLink 1 (no mission_type extension: the mission)
        send_v1(gcs, mav.MAVLink_mission_request_list_message(1, AUTOPILOT))
        count = gcs.wait("MISSION_COUNT", timeout_s=5.0)
        assert (count.count, count.mission_type) == (0, mav.MAV_MISSION_TYPE_MISSION)
