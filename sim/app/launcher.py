"""`quadsitl up [MISSION.yaml]`: start sim + fc (and with a mission the gcs) and supervise them. I/O shell.

Children die with the launcher (PR_SET_PDEATHSIG); the start order and logs are in sim/README.md.
"""

from __future__ import annotations

import ctypes
import logging
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

log = logging.getLogger("quadsitl.up")

PR_SET_PDEATHSIG = 1
STOP_GRACE_S = 5.0


def _die_with_parent() -> None:
    """preexec_fn: the kernel sends SIGTERM to the child when the launcher dies."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


@dataclass
class Child:
    name: str
    proc: subprocess.Popen[bytes]

    def why(self) -> str:
        rc = self.proc.returncode
        if rc is None:
            return "running"
        if rc < 0:
            return f"killed by signal {signal.Signals(-rc).name}"
        return f"exited with code {rc}"


def child_argv(instance: int, lockstep: bool, speed: float | None, extra_sim: Sequence[str] = (),
               extra_fc: Sequence[str] = ()) -> dict[str, list[str]]:
    """The command lines of the children (the same interpreter as ours); `speed` with `lockstep` is its limit."""
    py = sys.executable
    limit = ["--speed", f"{speed}"] if speed is not None else []
    clock_sim = ["--lockstep", *limit] if lockstep else ["--speed", f"{speed}"]
    clock_fc = ["--lockstep"] if lockstep else ["--realtime"]
    return {
        "sim": [py, "-m", "sim", "-i", str(instance), *clock_sim, *extra_sim],
        "fc": [py, "-m", "fc", "-i", str(instance), *clock_fc, *extra_fc],
    }


def clock_words(lockstep: bool, speed: float | None) -> str:
    """The stack's clock in words."""
    if not lockstep:
        return f"real time x{speed}"
    return "lockstep" if speed is None else f"lockstep, at most x{speed} real time"


class Stack:
    """The children of one `quadsitl up`."""

    def __init__(self, argvs: dict[str, list[str]], env: dict[str, str] | None = None,
                 logs: dict[str, Path] | None = None):
        self.argvs = argvs
        self.env = env
        self.logs = logs or {}
        self.children: list[Child] = []
        self._stopping = False

    def start(self) -> None:
        for name, argv in self.argvs.items():
            path = self.logs.get(name)
            err = open(path, "ab") if path is not None else None
            try:
                # own process group: a terminal's Ctrl-C reaches only us, and we decide who hears it
                proc = subprocess.Popen(argv, preexec_fn=_die_with_parent, env=self.env, stderr=err,
                                        process_group=0)
            finally:
                if err is not None:
                    err.close()
            self.children.append(Child(name, proc))
            log.info("started %s (pid %d)", name, proc.pid)

    def child(self, name: str) -> Child | None:
        return next((c for c in self.children if c.name == name), None)

    def stop(self) -> None:
        """SIGTERM every live child (in reverse start order), SIGKILL after a grace period."""
        self._stopping = True
        for c in reversed(self.children):
            if c.proc.poll() is None:
                c.proc.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + STOP_GRACE_S
        for c in self.children:
            remaining = max(0.0, deadline - time.monotonic())
            try:
                c.proc.wait(timeout=remaining)
            except subprocess.TimeoutExpired:
                log.warning("%s did not stop in %.0f s: killing it", c.name, STOP_GRACE_S)
                c.proc.kill()
                c.proc.wait()

    def wait(self, poll_s: float = 0.2) -> Child | None:
        """Block until a child dies (returned) or `stop()` was called (None)."""
        while not self._stopping:
            for c in self.children:
                if c.proc.poll() is not None:
                    return c
            time.sleep(poll_s)  # supervision poll of child processes, not a test synchronisation
        return None


def zenoh_config_files(directory: Path) -> dict[str, Path]:
    """`quadsitl up --zenoh-config DIR`: the Zenoh config file of each process, DIR/{gcs,sim,fc}.json5."""
    return {name: directory / f"{name}.json5" for name in ("gcs", "sim", "fc")}


def signing_argv(signing_key: str | None, gcs_flies: bool) -> tuple[list[str], list[str]]:
    """The fc's and the gcs's signing options for one key file: the gcs flies on the API link, which is then signed
    too; without the gcs the API link stays unsigned for MAVSDK (the fc keeps it on 127.0.0.1)."""
    if signing_key is None:
        return [], []
    fc = ["--signing-key", signing_key, *(["--api-signing", "auto"] if gcs_flies else [])]
    return fc, (["--signing-key", signing_key] if gcs_flies else [])


def mission_argv(mission: str, instance: int, lockstep: bool, speed: float | None, run_dir: Path,
                 json_out: bool = False, extra_gcs: Sequence[str] = (),
                 zenoh_configs: Mapping[str, Path] | None = None,
                 signing_key: str | None = None, extra_fc: Sequence[str] = ()) -> dict[str, list[str]]:
    """gcs, sim and fc command lines for flying `mission` (the gcs first: it listens for Zenoh).

    `zenoh_configs` (zenoh_config_files): each process gets `--zenoh-config FILE` and keeps the file's endpoints.
    `signing_key`: the MAVLink signing key file of the fc and the gcs.
    """
    zc = {name: ["--zenoh-config", str(path)] for name, path in (zenoh_configs or {}).items()}
    fc_sign, gcs_sign = signing_argv(signing_key, gcs_flies=True)
    base = child_argv(instance, lockstep, speed,
                      extra_sim=["--mission", mission, "--world", "--log-level", "warning", *zc.get("sim", [])],
                      extra_fc=["--world", "--tlog", str(run_dir / "fc.tlog"), "--log-level", "warning",
                                *zc.get("fc", []), *fc_sign, *extra_fc])
    gcs = [sys.executable, "-m", "gcs", mission, "-i", str(instance), "--run-dir", str(run_dir),
           "--referee", "required", *(["--json"] if json_out else []), *zc.get("gcs", []), *gcs_sign, *extra_gcs]
    return {"gcs": gcs, **base}


def run_up(instance: int = 0, lockstep: bool = True, speed: float | None = None,
           extra_sim: Sequence[str] = (), extra_fc: Sequence[str] = (), mission: str | None = None,
           run_dir: Path | None = None, json_out: bool = False, zenoh_dir: Path | None = None,
           signing_key: str | None = None) -> int:
    """Start sim + fc (and the gcs flying `mission`), print the connection points, supervise; the exit code.

    `zenoh_dir` (with a mission): the directory of the processes' Zenoh config files (zenoh_config_files).
    `signing_key`: the MAVLink signing key file of the fc (and of the gcs).
    """
    if mission is not None:
        if run_dir is None:
            from fc.contracts.mission_file import load_mission
            from gcs.links.runner import default_run_dir

            run_dir = default_run_dir(load_mission(mission).name, instance)
        run_dir.mkdir(parents=True, exist_ok=True)
        configs = zenoh_config_files(zenoh_dir) if zenoh_dir is not None else None
        stack = Stack(mission_argv(mission, instance, lockstep, speed, run_dir, json_out, zenoh_configs=configs,
                                   signing_key=signing_key, extra_fc=extra_fc),
                      logs={"sim": run_dir / "sim.log", "fc": run_dir / "fc.log"})
    else:
        stack = Stack(child_argv(instance, lockstep, speed, extra_sim,
                                 [*extra_fc, *signing_argv(signing_key, gcs_flies=False)[0]]))

    def _on_signal(sig: int, _frame: FrameType | None) -> None:
        gcs = stack.child("gcs")
        if gcs is not None and gcs.proc.poll() is None:  # the gcs lands the vehicle, then exits
            gcs.proc.send_signal(signal.SIGTERM if sig == signal.SIGTERM else signal.SIGINT)
            return
        stack._stopping = True

    old = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        stack.start()
        i = instance
        gcs_to = next((extra_fc[k + 1] for k, a in enumerate(extra_fc[:-1]) if a == "--gcs-remote"), None)
        gcs_where = f"udpin {gcs_to}" if gcs_to else "udpin 0.0.0.0:14550"
        print(f"quadsitl up: instance {i} ({clock_words(lockstep, speed)}), sysid {i + 1}"
              + (f", mission {mission}, run folder {run_dir}" if mission else "") + "\n"
              f"  QGroundControl / MAVProxy: {gcs_where}  (fc sends from udp {18570 + i})"
              + (f"  [signed: {signing_key}]" if signing_key else "") + "\n"
              f"  MAVSDK / offboard API:     udpin://0.0.0.0:{14540 + i}  (fc sends from udp {14580 + i})"
              + ("  [the gcs uses it]" if mission else "")
              + ("  [unsigned, 127.0.0.1 only]" if signing_key and not mission else "") + "\n"
              f"  simulator link:            tcp 127.0.0.1:{4560 + i}\n"
              f"  Ctrl-C {'lands and ' if mission else ''}stops everything.", file=sys.stderr, flush=True)
        dead = stack.wait()
        if dead is not None and dead.name == "gcs":
            stack.stop()
            rc = dead.proc.returncode
            return rc if rc is not None and rc >= 0 else 1
        if dead is not None:
            where = f" (see {stack.logs[dead.name]})" if dead.name in stack.logs else ""
            print(f"quadsitl up: {dead.name} {dead.why()}{where}; stopping the rest", file=sys.stderr)
        stack.stop()
        return 1 if dead is not None else 0
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if any(c.proc.poll() is None for c in stack.children):
            stack.stop()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry for `python -m sim.app.launcher` (the CLI's `up` calls `run_up`)."""
    import argparse

    p = argparse.ArgumentParser(prog="quadsitl up")
    p.add_argument("-i", "--instance", type=int, default=0)
    p.add_argument("--speed", type=float, default=1.0)
    a = p.parse_args(argv)
    return run_up(a.instance, False, a.speed)


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO)
    sys.exit(main())
