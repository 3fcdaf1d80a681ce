"""The mission's fc parameters as the gcs sends them (gcs.params)."""

from pathlib import Path

import pytest

from fc.contracts.mav import mav
from fc.contracts.mission_file import load_mission
from fc.contracts.param_wire import encode_value
from gcs.params import MissionParamError, mission_params

M1 = Path(__file__).resolve().parents[2] / "missions" / "paper-m1.yaml"


def mission(tmp_path, apf):
    path = tmp_path / "m.yaml"
    path.write_text(M1.read_text().replace("apf: {}", f"apf: {apf}"))
    return load_mission(path)


def test_controller_and_enums_go_as_int32_indices_and_numbers_as_real32(tmp_path):
    sent = {name: (wire, ptype) for name, wire, ptype in mission_params(mission(tmp_path, "{variant: khatib}"),
                                                                         "st_smc")}
    assert sent["SMC_MODE"] == (encode_value("int32", 0), mav.MAV_PARAM_TYPE_INT32)
    assert sent["APF_VARIANT"] == (encode_value("int32", 1), mav.MAV_PARAM_TYPE_INT32)
    assert sent["MIS_TAKEOFF_ALT"][1] == mav.MAV_PARAM_TYPE_REAL32 and "APF_RUAV" in sent


def test_an_override_without_a_parameter_or_an_unknown_enum_value_names_the_file_and_key(tmp_path):
    with pytest.raises(MissionParamError, match=r"m\.yaml: apf\.k_p has no fc parameter"):
        mission_params(mission(tmp_path, "{k_p: 1.0}"))
    with pytest.raises(MissionParamError, match=r"apf\.variant = 'nope' is not one of"):
        mission_params(mission(tmp_path, "{variant: nope}"))
