"""Telemetry cannot crash: every stream packs, and decodes back clamped, whatever the vehicle state holds."""

import math
import struct

import pytest

from fc.config.tree import load_config
from fc.contracts.hil_codec import FLOAT32_MAX, OPAQUE, FastFrame, type_range, wire_slots
from fc.contracts.mav import mav
from fc.contracts.types import VehicleState
from fc.estimation.estimator import HomeOrigin
from fc.flight.battery import Battery
from fc.flight.controller import FlightController
from fc.mavlink import builders
from fc.mavlink.builders import BUILDERS, FAST_STREAMS, VALUES, VehicleView
from fc.mavlink.mission_protocol import MissionProtocol

NAN, INF = math.nan, math.inf
T_MAX_S = (2**64 - 1) * 1e-6  # HIL_STATE_QUATERNION.time_usec = 2^64 - 1
ALT_MIN_M = -(2**31) * 1e-3  # HIL_STATE_QUATERNION.alt = -2^31 mm
HOME = HomeOrigin()
Q1 = (1.0, 0.0, 0.0, 0.0)


def _state(t, p, v=(0.0, 0.0, 0.0), q=Q1, w=(0.0, 0.0, 0.0)):
    return VehicleState(t, p, v, q, w, False)


EXTREMES = {
    "time_2^64-1_us": _state(T_MAX_S, (0.0, 0.0, -10.0)),
    "alt_-2^31_mm": _state(1.0, (0.0, 0.0, HOME.alt_m - ALT_MIN_M)),
    "alt_+2^31_mm": _state(1.0, (0.0, 0.0, HOME.alt_m + ALT_MIN_M)),
    "pos_+1e38": _state(1.0, (1e38, 1e38, 1e38), (1e38, 1e38, 1e38), w=(1e38, 1e38, 1e38)),
    "pos_-1e38": _state(1.0, (-1e38, -1e38, -1e38), (-1e38, -1e38, -1e38), w=(-1e38, -1e38, -1e38)),
    "pos_1e300": _state(1e300, (1e300, -1e300, 1e300), (1e300, 1e300, -1e300)),
    "nan": _state(NAN, (NAN, NAN, NAN), (NAN, NAN, NAN), (NAN, NAN, NAN, NAN), (NAN, NAN, NAN)),
    "inf": _state(INF, (INF, -INF, INF), (-INF, INF, INF), (INF, 0.0, 0.0, 0.0), (INF, -INF, INF)),
    "time_negative": _state(-1e12, (0.0, 0.0, -10.0)),
}


# HIL_SENSOR's decoded fields (fc.contracts.types.SensorFields): at rest, and the extremes its wire types allow
SENSOR_AT_REST = (1_000_000, 0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.21, 0.0, 0.42, 1013.25, 0.0, 0.0, 15.0, 0x1FFF, 0)
SENSOR_EXTREMES = {
    "at_rest": SENSOR_AT_REST,
    "time_2^64-1_us": (2**64 - 1, *SENSOR_AT_REST[1:]),
    "flt_max": (1, *(FLOAT32_MAX,) * 13, 2**32 - 1, 255),
    "-flt_max": (0, *(-FLOAT32_MAX,) * 13, 0, 0),
    "nan": (5, *(NAN,) * 13, 0x1FFF, 0),
    "inf": (5, *(INF, -INF) * 6, INF, 2**32 - 1, 0),
    "beyond_float32": (2**70, *(1e300,) * 13, 2**40, 2**9),  # not a decoded frame, but still no raise
}


@pytest.fixture(scope="module")
def view():
    fc = FlightController(load_config())
    v = VehicleView(fc, HOME, 1, True, Battery(), MissionProtocol(fc.mission))
    v.sensor.fields = SENSOR_AT_REST
    return v


def _parse(frames):
    m = mav.MAVLink(None, 1, 1)
    m.robust_parsing = True
    out = []
    for f in frames:
        out.extend(m.parse_buffer(f) or [])
    return out


def _in_range(msg):
    """Every integer field of a decoded message is within its wire type's range (decoding proves it)."""
    for name, ftype in zip(msg.fieldnames, msg.fieldtypes, strict=True):
        slot = type_range(ftype)
        x = getattr(msg, name)
        if slot is None or isinstance(x, (bytes, str)):
            continue
        for e in x if isinstance(x, (list, tuple)) else (x,):
            assert slot[0] <= e <= slot[1], (msg.get_type(), name, e)


@pytest.mark.parametrize("case", sorted(EXTREMES))
@pytest.mark.parametrize("home", [None, "same"])
def test_every_stream_packs_and_decodes_on_an_extreme_state(view, case, home):
    st = EXTREMES[case]
    view.state = st
    view.fc.home_ned_m = None if home is None else st.p_ned_m
    frames = [ff.frame(7, 1, 1, *VALUES[name](view)) for name, ff in FAST_STREAMS.items()]
    got = _parse(frames)
    assert [m.get_type() for m in got] == list(FAST_STREAMS)
    for m in got:
        _in_range(m)
    link = mav.MAVLink(None, 1, 1)
    for name, build in BUILDERS.items():
        msg = build(view)
        if msg is None:
            continue
        (back,) = _parse([msg.pack(link)])
        assert back.get_type() == name
        _in_range(back)
    view.fc.home_ned_m = None


@pytest.mark.parametrize("case", sorted(SENSOR_EXTREMES))
def test_the_sensor_streams_pack_and_decode_on_an_extreme_sample(view, case):
    view.state = EXTREMES["nan"]
    view.sensor.fields = SENSOR_EXTREMES[case]
    try:
        names = ("HIGHRES_IMU", "SCALED_PRESSURE")
        got = _parse([FAST_STREAMS[name].frame(7, 1, 1, *VALUES[name](view)) for name in names])
        link = mav.MAVLink(None, 1, 1)
        got += _parse([BUILDERS[name](view).pack(link) for name in names])
        assert [m.get_type() for m in got] == [*names, *names]
        for m in got:
            _in_range(m)
    finally:
        view.sensor.fields = SENSOR_AT_REST


def test_an_extreme_sample_decodes_back_clamped(view):
    view.sensor.fields = SENSOR_EXTREMES["inf"]
    try:
        (imu,) = _parse([FAST_STREAMS["HIGHRES_IMU"].frame(0, 1, 1, *VALUES["HIGHRES_IMU"](view))])
        assert (imu.xacc, imu.yacc, imu.fields_updated) == (INF, -INF, 0x1FFF)  # floats as they are, bits masked
        (sp,) = _parse([FAST_STREAMS["SCALED_PRESSURE"].frame(0, 1, 1, *VALUES["SCALED_PRESSURE"](view))])
        assert sp.temperature == 32767  # +Inf degC: int16's top
        view.sensor.fields = SENSOR_EXTREMES["nan"]
        (sp,) = _parse([builders.scaled_pressure(view).pack(mav.MAVLink(None, 1, 1))])
        assert sp.temperature == 0 and math.isnan(sp.press_abs)
    finally:
        view.sensor.fields = SENSOR_AT_REST


def test_values_decode_back_clamped_to_the_wire_range(view):
    view.fc.home_ned_m = None
    view.state = EXTREMES["alt_-2^31_mm"]  # 2147 km below home: relative_alt beyond int32
    (gpi,) = _parse([FAST_STREAMS["GLOBAL_POSITION_INT"].frame(0, 1, 1, *VALUES["GLOBAL_POSITION_INT"](view))])
    assert gpi.relative_alt == -(2**31) and gpi.alt == -(2**31)
    view.state = EXTREMES["time_2^64-1_us"]
    (gps,) = _parse([FAST_STREAMS["GPS_RAW_INT"].frame(0, 1, 1, *VALUES["GPS_RAW_INT"](view))])
    assert gps.time_usec == 2**64 - 1  # truncation of (2^64-1) * 1e-6 * 1e6 lands beyond: clamped to the top
    view.state = EXTREMES["pos_+1e38"]
    (gpi,) = _parse([FAST_STREAMS["GLOBAL_POSITION_INT"].frame(0, 1, 1, *VALUES["GLOBAL_POSITION_INT"](view))])
    assert gpi.vx == 32767 and gpi.relative_alt == -(2**31)
    view.state = EXTREMES["pos_1e300"]
    (lp,) = _parse([FAST_STREAMS["LOCAL_POSITION_NED"].frame(0, 1, 1, *VALUES["LOCAL_POSITION_NED"](view))])
    assert (lp.x, lp.y, lp.vz) == (FLOAT32_MAX, -FLOAT32_MAX, -FLOAT32_MAX)
    view.state = EXTREMES["nan"]
    (lp,) = _parse([FAST_STREAMS["LOCAL_POSITION_NED"].frame(0, 1, 1, *VALUES["LOCAL_POSITION_NED"](view))])
    assert lp.time_boot_ms == 0 and all(math.isnan(getattr(lp, k)) for k in ("x", "y", "z", "vx", "vy", "vz"))
    (gpi,) = _parse([FAST_STREAMS["GLOBAL_POSITION_INT"].frame(0, 1, 1, *VALUES["GLOBAL_POSITION_INT"](view))])
    assert (gpi.lat, gpi.lon, gpi.alt, gpi.vx) == (0, 0, 0, 0)


def test_normal_values_are_not_touched(view):
    """A state that packs gives the same bytes as pymavlink, and no payload counted as clamped."""
    view.fc.home_ned_m = (0.0, 0.0, 0.0)
    view.state = _state(12.5, (1.5, -2.25, -10.0), (0.3, -0.2, 0.1), (0.99, 0.01, 0.02, 0.1), (0.01, 0.02, 0.03))
    link = mav.MAVLink(None, 1, 1)
    for name, ff in FAST_STREAMS.items():
        before = ff.clamped
        link.seq = 3
        assert ff.frame(3, 1, 1, *VALUES[name](view)) == BUILDERS[name](view).pack(link)
        assert ff.clamped == before
    view.fc.home_ned_m = None


def test_wire_slots_match_the_struct_format_of_every_message():
    for cls in mav.mavlink_map.values():
        slots = wire_slots(cls)
        codes = struct.Struct(cls.unpacker.format)
        # one value per slot: the struct packs exactly that many
        assert len(slots) == len(codes.unpack(bytes(codes.size))), cls.msgname
        for slot in slots:
            assert slot is None or slot == OPAQUE or slot[0] < slot[1]


@pytest.mark.parametrize("x, slot, f32, want", [
    (NAN, (0, 65535), False, 0), (INF, (-128, 127), False, 127), (-INF, (0, 255), False, 0),
    (70000, (0, 65535), False, 65535), (-5, (0, 255), False, 0), (2.6, (-10, 10), False, 3),
    (True, (0, 255), False, 0), ("x", (0, 255), False, 0), (1e39, None, True, FLOAT32_MAX),
    (-1e39, None, True, -FLOAT32_MAX), (1e39, None, False, 1e39), (7, None, True, 7.0),
])
def test_clamp_value(x, slot, f32, want):
    from fc.contracts.hil_codec import clamp_value
    assert clamp_value(x, slot, f32) == want


def test_a_payload_of_the_wrong_length_is_still_an_error():
    ff = FastFrame(mav.MAVLink_attitude_message)
    with pytest.raises(ValueError):
        ff.frame(0, 1, 1, "not", "seven")


def test_boot_ms_never_raises(view):
    view.state = EXTREMES["nan"]
    assert builders.boot_ms(view) == 0
    view.state = EXTREMES["inf"]
    assert builders.boot_ms(view) == 0  # +Inf: 2^64, wrapped to 32 bits


def test_the_reported_frames_go_through_parser_estimator_and_telemetry():
    """The two HIL_STATE_QUATERNION that ended the fc (time_usec 2^64-1; alt -2^31 mm) after a good one."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from fake_link import FakeLink

    from fc.contracts.hil_codec import HilStreamParser, encode_hil_state_quaternion
    from fc.estimation.estimator import Reject, TruthEstimator
    from fc.mavlink.server import GcsServer

    lat, lon = round(HOME.lat_deg * 1e7), round(HOME.lon_deg * 1e7)
    frames = [encode_hil_state_quaternion(0, 1, 1, 1_000_000, Q1, 0.0, 0.0, 0.0, lat, lon, 498_000, 0, 0, 0,
                                          0, 0, 0, 0, 0),
              encode_hil_state_quaternion(1, 1, 1, 2**64 - 1, Q1, 0.0, 0.0, 0.0, lat, lon, 498_000, 0, 0, 0,
                                          0, 0, 0, 0, 0),
              encode_hil_state_quaternion(2, 1, 1, 1_002_000, Q1, 0.0, 0.0, 0.0, lat, lon, -(2**31), 0, 0, 0,
                                          0, 0, 0, 0, 0)]
    fc = FlightController(load_config())
    link = FakeLink(onboard=True)
    server = GcsServer(fc, [link], HOME, 1)
    server.sim_link_ok = True
    est = TruthEstimator(HOME)
    parser = HilStreamParser()
    for f in parser.feed(b"".join(frames)):
        est.update_hil_fields(f.fields)
        st = est.state()
        fc.step(st)
        server.tick(st)
    assert est.rejected[Reject.TIME_JUMP] == 1 and est.rejected[Reject.ALTITUDE] == 1
    assert est.state().t_s == 1.0 and link.frames  # the good state kept, telemetry went out
    # and if an estimator had taken them, telemetry still packs
    for t, z in ((T_MAX_S, -10.0), (1.0, HOME.alt_m - ALT_MIN_M)):
        server.tick(_state(t, (0.0, 0.0, z)))
