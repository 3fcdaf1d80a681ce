"""`campaign --sitl`: a flight through the real process stack (gcs + sim + fc, lockstep) gives a summary of the
in-process format; the varied mission it writes reads back as the same mission."""

from pathlib import Path

import yaml

from fc.avoidance.apf import ApfConfig
from fc.contracts.mission_file import parse_mission
from sim.app.campaign import FlightStatus, VaryClass, vary_flight
from sim.app.campaign_run import run_campaign
from sim.app.campaign_sitl import free_instance, mission_data
from sim.app.simulate import load_checked

ROOT = Path(__file__).resolve().parents[3]
SHORT = str(Path(__file__).resolve().parent / "data" / "campaign-short.yaml")


def test_the_written_mission_reads_back_as_the_varied_one():
    for name in ("paper-m1", "paper-m3", "paper-m4"):
        m, _, _ = vary_flight(load_checked(ROOT / "missions" / f"{name}.yaml"), 5, VaryClass.WIND)
        back = parse_mission(yaml.safe_load(yaml.safe_dump(mission_data(m))), source="x", apf_schema=ApfConfig)
        assert mission_data(back) == mission_data(m)
        assert back.obstacles == m.obstacles and back.vehicle == m.vehicle and back.target == m.target


def test_instances_held_at_once_are_distinct():
    with free_instance() as a, free_instance() as b:
        assert a != b


def test_a_sitl_flight_gives_the_in_process_summary_format():
    (s,) = run_campaign([SHORT], 1, jobs=1, progress=False, classes=(VaryClass.SENSORS,), sitl=True)
    (ref,) = run_campaign([SHORT], 1, jobs=1, progress=False, classes=(VaryClass.SENSORS,))
    assert s.keys() == ref.keys() and s["seeds"] == 1 and s["variation_class"] == "sensors"
    (run,) = s["runs"]
    assert run["status"] == FlightStatus.OK.value, run.get("traceback")
    assert "referee" in run and run["variation"] == ref["runs"][0]["variation"]  # the sim's referee judged it
    assert set(ref["runs"][0]) - {"apf_escapes"} <= set(run) | {"apf_escapes"}
    assert abs(run["min_clearance_m"] - ref["runs"][0]["min_clearance_m"]) < 0.1  # the same world, flown twice
