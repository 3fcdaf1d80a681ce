"""`quadsitl campaign --sitl`: one campaign flight through the process stack (gcs + sim + fc, lockstep). I/O shell.

The varied mission is written as a NED mission file and flown by the processes `quadsitl up MISSION` starts
(sim.app.launcher.mission_argv), on an instance number this process holds: a lock file per number, and its
ports probed free, so pool processes and Dask workers on one machine never share one. The sim draws its sensor
noise from the flight's sensor seed; the result is the gcs's result.json (the same judge as in process).
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import fcntl
import json
import logging
import signal
import socket
import subprocess
import tempfile
import types
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from fc.contracts.mission_file import Mission

if TYPE_CHECKING:
    from sim.app.campaign import FlightSetup, FlightSpec

log = logging.getLogger("quadsitl.campaign")

INSTANCES = range(9, -1, -1)  # `quadsitl up`'s 0..9, from the top: 0 is the one people fly by hand
LOCK_DIR = Path(tempfile.gettempdir()) / "quadsitl-instances"
STOP_GRACE_S = 5.0
FLIGHT_TIMEOUT_FACTOR = 5.0  # wall seconds per mission second (plus the takeoff's) before a flight is abandoned
TAKEOFF_ALLOWANCE_S = 120.0


class SitlError(RuntimeError):
    """A SITL flight that could not be flown (no free instance, the gcs died, no result): an error record."""


def mission_data(m: Mission) -> dict[str, Any]:
    """A loaded mission as the mapping of a NED mission file (parse_mission reads it back to the same mission)."""
    def data(x: Any) -> Any:
        if dataclasses.is_dataclass(x) and not isinstance(x, type):
            return {f.name: data(getattr(x, f.name)) for f in dataclasses.fields(x)}
        if isinstance(x, tuple | list):
            return [data(v) for v in x]
        if isinstance(x, dict | types.MappingProxyType):
            return {str(k): data(v) for k, v in x.items()}
        if isinstance(x, enum.Enum):
            return x.value
        return x

    out = data(m)
    out.pop("source")
    out["frame"] = "ned"
    return out


def _ports_free(instance: int) -> bool:
    """The TCP and UDP ports instance N's processes bind (sim 4560+N, gcs Zenoh 7447+N and MAVLink 14540+N, fc
    14580+N and 18570+N) are free on loopback now."""
    for kind, port in ((socket.SOCK_STREAM, 4560), (socket.SOCK_STREAM, 7447), (socket.SOCK_DGRAM, 14540),
                       (socket.SOCK_DGRAM, 14580), (socket.SOCK_DGRAM, 18570)):
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("127.0.0.1", port + instance))
            except OSError:
                return False
    return True


@contextlib.contextmanager
def free_instance() -> Iterator[int]:
    """Hold an instance number (a lock file per number, its ports probed free) for the duration of a flight."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    for i in INSTANCES:
        f = (LOCK_DIR / f"{i}.lock").open("w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        try:
            if _ports_free(i):
                yield i
                return
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
            f.close()
    raise SitlError(f"no free SITL instance among {min(INSTANCES)}..{max(INSTANCES)} on {socket.gethostname()}")


def _stop(procs: dict[str, subprocess.Popen[bytes]]) -> None:
    for p in reversed(procs.values()):
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for name, p in procs.items():
        try:
            p.wait(timeout=STOP_GRACE_S)
        except subprocess.TimeoutExpired:
            log.warning("sitl: %s did not stop in %.0f s: killing it", name, STOP_GRACE_S)
            p.kill()
            p.wait()


def fly_sitl(mission: Mission, setup: FlightSetup, spec: FlightSpec) -> dict[str, Any]:
    """Fly the varied mission through gcs + sim + fc on a free instance; the gcs's mission result."""
    from sim.app.launcher import mission_argv

    if (setup.mass_factor, setup.inertia_factors, setup.motor_efficiency) != (1.0, (1.0, 1.0, 1.0), 1.0):
        raise SitlError("the vehicle variation is not modelled by the sim process (fly it in process)")
    apf = {**mission.apf, "variant": spec.apf_variant}
    m = dataclasses.replace(mission, apf=apf, controller=spec.controller or mission.controller)
    with tempfile.TemporaryDirectory(prefix="quadsitl-sitl-") as tmp, free_instance() as i:
        d = Path(tmp)
        path = d / "mission.yaml"
        path.write_text(yaml.safe_dump(mission_data(m), sort_keys=False), encoding="utf-8")
        run_dir = d / "run"
        run_dir.mkdir()
        argvs = mission_argv(str(path), i, True, None, run_dir)
        argvs["sim"] += ["--seed", str(setup.sensor_seed)]
        if spec.estimator is not None:
            argvs["fc"] += ["--estimator", spec.estimator]
        procs: dict[str, subprocess.Popen[bytes]] = {}
        try:
            for name, argv in argvs.items():
                with (run_dir / f"{name}.log").open("ab") as err:
                    procs[name] = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=err,
                                                   stdin=subprocess.DEVNULL, cwd=d, start_new_session=True)
            limit = FLIGHT_TIMEOUT_FACTOR * (m.duration_s + TAKEOFF_ALLOWANCE_S)
            try:
                procs["gcs"].wait(timeout=limit)
            except subprocess.TimeoutExpired:
                raise SitlError(f"instance {i}: no result within {limit:.0f} s") from None
        finally:
            _stop(procs)
        result = run_dir / "result.json"
        if not result.is_file():
            tail = (run_dir / "gcs.log").read_text(errors="replace")[-800:] if (run_dir / "gcs.log").exists() else ""
            raise SitlError(f"instance {i}: the gcs exited {procs['gcs'].returncode} without a result: {tail}")
        res: dict[str, Any] = json.loads(result.read_text(encoding="utf-8"))
    res.pop("run_dir", None)
    return res
