"""The parameter wire contract (fc.contracts.param_wire): names written once, the fc's table built from them."""

import dataclasses
import struct

import pytest

from fc.avoidance.apf import ApfConfig
from fc.config.params import PARAMS
from fc.contracts.mav import mav
from fc.contracts.param_wire import (
    BY_PATH,
    MISSION_PARAMS,
    ParamError,
    decode_value,
    encode_value,
    f32,
    mav_param_type,
    param_id_bytes,
    param_id_str,
)

SPECS = {s.path: s for s in PARAMS}


def test_every_contract_name_is_the_fc_parameter_at_that_path():
    for n in MISSION_PARAMS:
        spec = SPECS[n.path]
        assert (spec.name, spec.kind, spec.enum) == (n.name, n.kind, n.enum), n


def test_every_apf_field_a_mission_may_override_has_a_name():
    for f in dataclasses.fields(ApfConfig):
        assert f"apf.{f.name}" in BY_PATH, f.name


def test_names_and_paths_are_unique():
    assert len({n.name for n in MISSION_PARAMS}) == len({n.path for n in MISSION_PARAMS}) == len(MISSION_PARAMS)


def test_int32_goes_bytewise_and_float_as_the_nearest_float32():
    assert struct.pack("<f", encode_value("int32", 1)) == struct.pack("<i", 1)
    assert decode_value("int32", encode_value("int32", 1), mav.MAV_PARAM_TYPE_INT32) == 1
    assert encode_value("float", 0.1) == f32(0.1) != 0.1
    assert decode_value("float", 0.1, mav.MAV_PARAM_TYPE_REAL32) == f32(0.1)
    assert mav_param_type("int32") == mav.MAV_PARAM_TYPE_INT32 and mav_param_type("float") == mav.MAV_PARAM_TYPE_REAL32
    with pytest.raises(ParamError):
        encode_value("int32", 1.5)
    with pytest.raises(ParamError):
        decode_value("float", 1.0, mav.MAV_PARAM_TYPE_INT32)


def test_param_id_is_nul_padded_to_16_and_cut_at_the_first_nul():
    assert param_id_bytes("SMC_MODE") == b"SMC_MODE" + b"\0" * 8
    assert param_id_str(b"SMC_MODE\0\0junk") == "SMC_MODE" == param_id_str("SMC_MODE\0")
    with pytest.raises(ParamError):
        param_id_bytes("A" * 17)
