"""The README's two-machine wiring on loopback: a Zenoh router, and gcs, sim and fc all as its clients."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import zenoh

from fc.links.world_link import zenoh_config
from sim.app.harness import Stack, free_port

ROOT = Path(__file__).resolve().parents[2]
M1 = ROOT / "missions" / "paper-m1.yaml"


def test_gcs_sim_and_fc_as_clients_of_one_router(tmp_path):
    mission = tmp_path / "short.yaml"  # 8 s of mission clock: enough to see the world and the referee flow
    mission.write_text(M1.read_text().replace("name: paper-m1", "name: short")
                       .replace("duration_s: 60", "duration_s: 8"))
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    client = ("--zenoh-mode", "client", "--zenoh-connect", endpoint)
    with zenoh.open(zenoh_config("router", listen=[endpoint])):
        stack = Stack(tmp_path, sim_args=("--mission", str(mission), "--world", *client), fc_args=("--world", *client))
        gcs = None
        try:
            stack.start_sim()
            stack.start_fc()
            gcs = subprocess.run([sys.executable, "-m", "gcs", str(mission), "--mavlink",
                                  f"udpin:127.0.0.1:{stack.ports.api_remote}", "--referee", "required", "--json",
                                  "--run-dir", str(tmp_path / "run"), "--no-plot", *client],
                                 cwd=tmp_path, capture_output=True, text=True, timeout=180,
                                 env={**os.environ, "PYTHONPATH": str(ROOT)})
        except BaseException:
            sys.stderr.write(stack.logs())
            raise
        finally:
            stack.stop()
    assert gcs.stdout, gcs.stderr[-3000:] + stack.logs()
    res = json.loads(gcs.stdout)
    assert gcs.returncode == 1  # flown, but 8 s is too short to capture the target: failed, as judged
    assert res["referee"] is True and res["world_drops"] == 0 and not res["collided"]
    assert res["min_clearance_m"] is not None and res["min_clearance_m"] > 0.0
    assert res["takeoff_time_s"] is not None and res["sim_time_s"] >= res["takeoff_time_s"] + 8.0
    assert "FOLLOW_TARGET" in gcs.stderr
