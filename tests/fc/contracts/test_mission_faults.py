"""A mission's `faults:` list and the simulator's `--fault` option: one grammar, strict, one-line errors."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from fc.contracts.faults import FaultSpec
from fc.contracts.mission_file import load_mission, parse_mission
from fc.contracts.schema import ConfigError
from sim.__main__ import SimSetup, build_parser, build_world
from sim.__main__ import main as sim_main

MISSIONS = Path(__file__).resolve().parents[3] / "missions"
GLITCH = {"type": "gps_glitch", "start_s": 30, "duration_s": 10, "offset_ned_m": [20, 0, 0]}


def paper(**extra):
    data = yaml.safe_load((MISSIONS / "paper-m1.yaml").read_text())
    data.update(copy.deepcopy(extra))
    return data


def test_a_mission_without_faults_has_none():
    assert load_mission(MISSIONS / "paper-m1.yaml").faults == ()


def test_faults_load_in_order_and_keep_their_named_frame_in_an_enu_mission():
    m = parse_mission(paper(faults=[GLITCH, {"type": "stuck", "start_s": 5, "duration_s": 1, "sensor": "baro"}]),
                      source="m.yaml")
    assert m.frame == "enu"
    assert m.faults == (FaultSpec("gps_glitch", 30.0, 10.0, offset_ned_m=(20.0, 0.0, 0.0)),
                        FaultSpec("stuck", 5.0, 1.0, sensor="baro"))  # offset_ned_m is NED as named: not converted


@pytest.mark.parametrize(("faults", "message"), [
    ({"type": "gps_loss"}, "m.yaml: faults: must be a list, got dict"),
    ([{"type": "gps_loss", "start_s": 1}], "m.yaml: faults[0].duration_s: missing required key"),
    ([GLITCH, {"type": "mag_disturbance", "start_s": 1, "duration_s": 2}],
     "m.yaml: faults[1]: field_ned_gauss: missing required key for type mag_disturbance"),
    ([{"type": "nan", "start_s": 1, "duration_s": 2, "sensor": "gps"}],
     "m.yaml: faults[0]: sensor: HIL_GPS carries integers"),
    ([{**GLITCH, "sensor": "gps"}], "m.yaml: faults[0]: sensor: not a key of type gps_glitch"),
    ([{**GLITCH, "offset_ned_m": [20, 0, ".nan"]}], "m.yaml: faults[0].offset_ned_m[2]: must be a number"),
])
def test_a_bad_fault_entry_is_a_one_line_error_naming_the_file_and_the_key(faults, message):
    with pytest.raises(ConfigError) as err:
        parse_mission(paper(faults=faults), source="m.yaml")
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_the_sim_takes_the_missions_faults_then_its_own_options(tmp_path):
    mission = tmp_path / "m.yaml"
    mission.write_text(yaml.safe_dump(paper(faults=[GLITCH])))
    args = build_parser().parse_args(["--mission", str(mission),
                                      "--fault", "{type: gps_loss, start_s: 50, duration_s: 5}"])
    setup = SimSetup(args)
    assert [f.type for f in setup.faults] == ["gps_glitch", "gps_loss"]
    world = build_world(setup)
    assert world.sensors.faulted_gps(52.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) is None  # the sim's models carry them


def test_a_bad_fault_option_exits_2_with_one_line(capsys):
    assert sim_main(["--fault", "{type: stuck, start_s: 1, duration_s: 1}"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "python -m sim: error: --fault: sensor: missing required key for type stuck"
