"""A refused parameter request on the wire, read by pymavlink: PARAM_ERROR to the sender (MAVLink's parameter error,
read by MAVSDK), and for a PARAM_SET of a known parameter then the PARAM_VALUE still in force (PX4's echo)."""

import pytest
from bench import Bench

from fc.contracts.mav import mav
from fc.contracts.param_wire import encode_value, param_id_str

GCS_SYSID, GCS_COMPID = 255, 190  # the bench client's ids


@pytest.fixture(scope="module")
def bench():
    b = Bench()
    yield b
    b.close()


def answers(bench, send, steps=10):
    """Every PARAM_ERROR and PARAM_VALUE the fc sends within `steps` control steps of `send()`, in order."""
    bench.gcs.drain()
    send()
    got = []
    for _ in range(steps):
        bench.pump(1)
        while (m := bench.gcs.recv(0.01)) is not None:
            if m.get_type() in ("PARAM_ERROR", "PARAM_VALUE"):
                got.append(m)
    return got


def test_an_out_of_range_set_is_answered_param_error_then_the_kept_value(bench):
    store = bench.server.params
    old = store.get("MPC_LAND_SPEED")  # 0.1..5 m/s
    got = answers(bench, lambda: bench.gcs.mav.param_set_send(1, 1, b"MPC_LAND_SPEED", 50.0,
                                                              mav.MAV_PARAM_TYPE_REAL32))
    assert [m.get_type() for m in got] == ["PARAM_ERROR", "PARAM_VALUE"]
    err, value = got
    assert (err.target_system, err.target_component) == (GCS_SYSID, GCS_COMPID)
    assert param_id_str(err.param_id) == "MPC_LAND_SPEED" and err.param_index == -1
    assert err.error == mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert param_id_str(value.param_id) == "MPC_LAND_SPEED" and value.param_value == pytest.approx(old)
    assert store.get("MPC_LAND_SPEED") == old


def test_a_set_past_the_enum_is_out_of_range_too(bench):
    store = bench.server.params
    spec = store.spec("SMC_MODE")
    bad = len(spec.enum)  # past the enum
    got = answers(bench, lambda: bench.gcs.mav.param_set_send(1, 1, b"SMC_MODE", encode_value("int32", bad),
                                                              spec.mav_type))
    assert [m.get_type() for m in got] == ["PARAM_ERROR", "PARAM_VALUE"]
    assert got[0].error == mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert got[1].param_value == encode_value("int32", store.get("SMC_MODE"))


def test_a_set_of_an_unknown_name_is_does_not_exist_without_a_value(bench):
    got = answers(bench, lambda: bench.gcs.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1.0, mav.MAV_PARAM_TYPE_REAL32))
    assert [m.get_type() for m in got] == ["PARAM_ERROR"]
    assert param_id_str(got[0].param_id) == "NO_SUCH_PARAM"
    assert got[0].error == mav.MAV_PARAM_ERROR_DOES_NOT_EXIST


def test_a_read_of_an_unknown_name_or_index_is_does_not_exist(bench):
    by_name = answers(bench, lambda: bench.gcs.mav.param_request_read_send(1, 1, b"NO_SUCH_PARAM", -1))
    assert [(m.get_type(), param_id_str(m.param_id), m.param_index, m.error) for m in by_name] == [
        ("PARAM_ERROR", "NO_SUCH_PARAM", -1, mav.MAV_PARAM_ERROR_DOES_NOT_EXIST)]
    past = bench.server.params.count
    by_index = answers(bench, lambda: bench.gcs.mav.param_request_read_send(1, 1, b"", past))
    assert [(m.get_type(), m.param_index, m.error) for m in by_index] == [
        ("PARAM_ERROR", past, mav.MAV_PARAM_ERROR_DOES_NOT_EXIST)]


def test_a_wrong_param_type_gets_the_value_alone_and_a_good_set_no_error(bench):
    # a param_type that is not the parameter's has no MAV_PARAM_ERROR in pymavlink's dialect: the PARAM_VALUE
    # (with the right type) is the whole answer
    store = bench.server.params
    got = answers(bench, lambda: bench.gcs.mav.param_set_send(1, 1, b"MPC_LAND_SPEED", 1.0, mav.MAV_PARAM_TYPE_INT32))
    assert [m.get_type() for m in got] == ["PARAM_VALUE"] and got[0].param_type == mav.MAV_PARAM_TYPE_REAL32
    got = answers(bench, lambda: bench.gcs.mav.param_set_send(1, 1, b"MPC_LAND_SPEED", 0.9, mav.MAV_PARAM_TYPE_REAL32))
    assert [m.get_type() for m in got] == ["PARAM_VALUE"] and got[0].param_value == pytest.approx(0.9)
    assert store.get("MPC_LAND_SPEED") == pytest.approx(0.9)
