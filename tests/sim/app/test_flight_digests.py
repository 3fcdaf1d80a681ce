"""Flights are bit-identical across refactors: S1-S3 and the paper missions, both controllers, against stored digests.

`tests/sim/app/data/flight_digests.json` holds one digest per flight (the first 16 hex digits of a SHA-256 of the flown
trace). A change that is meant to change flights updates it with
`python tests/sim/app/test_flight_digests.py > tests/sim/app/data/flight_digests.json` and says why in its commit.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from fc.contracts.mission_file import load_mission
from sim.app.scenarios import run, scenario
from sim.app.simulate import simulate

ROOT = Path(__file__).resolve().parents[3]
STORED = json.loads((Path(__file__).with_name("data") / "flight_digests.json").read_text())
SCENARIOS = ("S1", "S2", "S3")
MISSIONS = ("paper-m1", "paper-m2", "paper-m3", "paper-m4")
CONTROLLERS = ("st_smc", "nt_st_smc")


def scenario_digest(name: str, controller: str) -> str:
    """The trace of one comparison scenario: positions, attitudes, surfaces and controls."""
    h = hashlib.sha256()
    tr = run(scenario(name), controller)
    for a in (tr.p, tr.eta, tr.s, tr.u):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def mission_digest(name: str, controller: str) -> str:
    """The result (without wall time) and the flown path of one paper mission in process, on the truth (the control
    path alone; the estimator's own flights are in tests/sim/app/test_missions_ekf.py)."""
    h = hashlib.sha256()
    rows: list[dict] = []
    res = simulate(load_mission(ROOT / "missions" / f"{name}.yaml"), controller=controller, record=rows,
                   estimator="truth")
    res.pop("wall_time_s")
    assert res.pop("estimator") == "truth" and res.pop("estimate_error")["pos_max_m"] == 0.0
    h.update(json.dumps(res, sort_keys=True, default=str).encode())
    h.update(json.dumps([r["p"] for r in rows]).encode())
    return h.hexdigest()[:16]


def all_digests() -> dict[str, str]:
    out = {f"{s}/{c}": scenario_digest(s, c) for s in SCENARIOS for c in CONTROLLERS}
    out.update({f"{m}/{c}": mission_digest(m, c) for m in MISSIONS for c in CONTROLLERS})
    return out


def test_every_flight_has_a_stored_digest():
    assert set(STORED) == {f"{n}/{c}" for n in SCENARIOS + MISSIONS for c in CONTROLLERS}


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_flies_the_stored_bits(name, controller):
    assert scenario_digest(name, controller) == STORED[f"{name}/{controller}"]


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("name", MISSIONS)
def test_paper_mission_flies_the_stored_bits(name, controller):
    assert mission_digest(name, controller) == STORED[f"{name}/{controller}"]


if __name__ == "__main__":
    json.dump(all_digests(), sys.stdout, indent=1)
    print()
