"""A Dask cluster on loopback: a real `dask scheduler` and `dask worker` processes on free ports. I/O shell.

For the bench and the tests (`quadsitl bench`'s cluster figure, tests/sim/app/test_campaign_dask.py): every
process is started here, waited for on conditions (the scheduler answering, the workers registered), and
killed on exit, also when the body raised. They run in a folder of their own, not the client's: a worker
sees the installed quadsitl and what the client sends, nothing of the client's checkout.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

from sim.app.harness import free_port

log = logging.getLogger("quadsitl.campaign")

START_TIMEOUT_S = 60.0  # for the scheduler to answer and the workers to register (2 shared cores: imports are slow)


class LoopbackCluster:
    """`with LoopbackCluster(2) as c:` c.address is the scheduler's; worker k runs with `worker_env[k]` added."""

    def __init__(self, workers: int = 2, worker_env: Sequence[Mapping[str, str]] = (),
                 log_dir: Path | None = None) -> None:
        self.n = workers
        self.worker_env = list(worker_env) + [{}] * (workers - len(worker_env))
        self._tmp = None if log_dir is not None else tempfile.TemporaryDirectory(prefix="quadsitl-dask-")
        self.log_dir = log_dir if log_dir is not None else Path(self._tmp.name)  # type: ignore[union-attr]
        self.address = f"tcp://127.0.0.1:{free_port()}"
        self.scheduler: subprocess.Popen[bytes] | None = None
        self.workers: list[subprocess.Popen[bytes]] = []
        self.worker_addresses: list[str] = []

    def _spawn(self, argv: list[str], name: str, env: Mapping[str, str] | None = None) -> subprocess.Popen[bytes]:
        out = (self.log_dir / f"{name}.log").open("wb")
        try:
            return subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    env={**os.environ, **(env or {})}, cwd=self.log_dir)  # not the checkout
        finally:
            out.close()

    def start(self) -> LoopbackCluster:
        from distributed import Client

        py = sys.executable
        port = self.address.rsplit(":", 1)[1]
        self.scheduler = self._spawn([py, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port",
                                      port, "--no-dashboard"], "scheduler")
        for k, env in enumerate(self.worker_env):
            wport = free_port()
            self.workers.append(self._spawn([py, "-m", "distributed.cli.dask_worker", self.address, "--host",
                                             "127.0.0.1", "--worker-port", str(wport), "--nthreads", "1",
                                             "--no-nanny", "--no-dashboard", "--name", f"w{k}"], f"worker{k}", env))
            self.worker_addresses.append(f"tcp://127.0.0.1:{wport}")
        self._wait_scheduler()
        with Client(self.address, timeout=START_TIMEOUT_S, set_as_default=False) as client:
            try:
                client.wait_for_workers(self.n, timeout=START_TIMEOUT_S)
            except TimeoutError:
                raise RuntimeError(f"loopback cluster: {self.n} workers did not register in {START_TIMEOUT_S:.0f} "
                                   f"s\n{self.logs()}") from None
        log.info("loopback cluster: scheduler %s, %d workers", self.address, self.n)
        return self

    def _wait_scheduler(self) -> None:
        """Until the scheduler accepts a TCP connection (bounded; at once if it exited, with its log)."""
        assert self.scheduler is not None
        port = int(self.address.rsplit(":", 1)[1])
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            if self.scheduler.poll() is not None:
                raise RuntimeError(f"loopback cluster: the scheduler exited {self.scheduler.returncode}\n{self.logs()}")
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
                return
            except OSError:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"loopback cluster: no scheduler on port {port} after {START_TIMEOUT_S:.0f} s"
                                       f"\n{self.logs()}") from None
            time.sleep(0.1)  # polling a condition (the port open), bounded by the deadline

    def kill_worker(self, k: int, sig: int = signal.SIGKILL) -> None:
        """Kill worker k (kill -9 by default) and reap it."""
        self.workers[k].send_signal(sig)
        self.workers[k].wait(timeout=START_TIMEOUT_S)

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text(errors='replace')[-3000:]}"
                         for p in sorted(self.log_dir.glob("*.log")))

    def stop(self) -> None:
        """Kill every process started (workers first), reap them, remove the log folder if it is ours."""
        for p in [*self.workers, *([self.scheduler] if self.scheduler is not None else [])]:
            if p.poll() is None:
                p.kill()
        for p in [*self.workers, *([self.scheduler] if self.scheduler is not None else [])]:
            p.wait(timeout=START_TIMEOUT_S)
        if self._tmp is not None:
            self._tmp.cleanup()

    def __enter__(self) -> LoopbackCluster:
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None) -> Any:
        self.stop()
        return None
