"""Where a campaign's flights run: the local process pool (the default) or a Dask distributed cluster. I/O shell.

Both run `sim.app.campaign.fly` on self-contained FlightSpecs and yield the records as flights complete; the
cluster is used only after every worker reported the client's quadsitl version and compiled/pure state.
"""

from __future__ import annotations

import enum
import logging
import os
import signal
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol

from fc.contracts.schema import ConfigError
from sim.app.campaign import FlightSpec, FlightStatus, fly

log = logging.getLogger("quadsitl.campaign")

CONNECT_TIMEOUT_S = 10.0  # to reach the scheduler
WORKER_WAIT_S = 30.0  # for a first worker to join it


class Backend(enum.Enum):
    LOCAL = "local"  # a process pool on this machine
    DASK = "dask"  # the workers of a Dask distributed scheduler


def identity() -> dict[str, str]:
    """What must agree between the client and every worker: the quadsitl version (package metadata) and whether
    the cores run compiled, pure Python, or mixed (fc.platform.accel)."""
    from importlib.metadata import PackageNotFoundError, version

    from fc.platform import accel

    try:
        v = version("quadsitl")
    except PackageNotFoundError:
        v = "not installed"
    state = set(accel.compiled().values())
    return {"quadsitl": v, "cores": "compiled" if state == {True} else "pure" if state == {False} else "mixed"}


def mismatched(mine: dict[str, str], theirs: dict[str, Any]) -> dict[str, str]:
    """Workers whose identity differs from `mine` (or could not tell it): address -> what they reported (pure)."""
    out = {}
    for addr, ident in sorted(theirs.items()):
        if not isinstance(ident, dict):
            out[addr] = f"no identity ({type(ident).__name__}: {ident})"
        elif ident != mine:
            out[addr] = ", ".join(f"{k} {ident.get(k)}" for k in mine if ident.get(k) != mine[k])
    return out


class Runner(Protocol):
    def run(self, specs: Sequence[FlightSpec]) -> Iterator[dict[str, Any]]:
        """The records of `specs` as their flights complete (any order)."""

    def close(self) -> list[dict[str, Any]]:
        """Cancel what has not run, release the workers (also on Ctrl-C); the records of flights that completed
        meanwhile and were not yielded."""


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle: it cancels, then shuts down


def _crashed(spec: FlightSpec, exc: BaseException) -> dict[str, Any]:
    """The record of a flight whose process or worker failed under it (fly itself never raises)."""
    return {"kind": "flight", "mission": spec.mission, "apf_variant": spec.apf_variant, "seed": spec.seed,
            "variation_class": spec.variation.value, "status": FlightStatus.ERROR.value,
            "error": f"{type(exc).__name__}: {exc}", "traceback": ""}


class LocalPool:
    """`--jobs` worker processes on this machine."""

    def __init__(self, jobs: int | None) -> None:
        self.jobs = jobs or os.cpu_count() or 1
        self._pool: ProcessPoolExecutor | None = None
        self._futs: dict[Future[dict[str, Any]], FlightSpec] = {}
        self._pending: set[Future[dict[str, Any]]] = set()

    def run(self, specs: Sequence[FlightSpec]) -> Iterator[dict[str, Any]]:
        self._pool = ProcessPoolExecutor(max_workers=self.jobs, initializer=_ignore_sigint)
        self._futs = {self._pool.submit(fly, s): s for s in specs}
        self._pending = set(self._futs)
        while self._pending:
            done, _ = wait(self._pending, return_when=FIRST_COMPLETED)
            for f in done:
                self._pending.discard(f)
                yield self._record(f)

    def _record(self, f: Future[dict[str, Any]]) -> dict[str, Any]:
        exc = f.exception()
        return _crashed(self._futs[f], exc) if exc is not None else f.result()

    def close(self) -> list[dict[str, Any]]:
        if self._pool is None:
            return []
        self._pool.shutdown(wait=True, cancel_futures=True)  # the flights in progress end (seconds each) ...
        self._pool = None
        late = [self._record(f) for f in self._pending if f.done() and not f.cancelled()]  # ... and are kept
        self._pending = set()
        return late


def check_address(address: str) -> str:
    """A scheduler address tcp://HOST:PORT (or tls://, or HOST:PORT for tcp); ConfigError otherwise (pure)."""
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    host, _, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls") or not host or "/" in host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"--scheduler: expected tcp://HOST:PORT, got {address!r}")
    return f"{scheme}://{host}:{port}"


class DaskCluster:
    """The workers of the scheduler at `address`, checked before anything is submitted."""

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError("--scheduler needs Dask distributed: pip install 'quadsitl[cluster]'") from None
        address = check_address(address)
        try:
            self.client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, ValueError, TypeError) as exc:
            raise ConfigError(f"--scheduler {address}: cannot connect ({type(exc).__name__}: {exc})") from None
        try:
            self._check(address)
        except BaseException:
            self.client.close()
            raise
        self._futures: list[Any] = []

    def _check(self, address: str) -> None:
        try:
            self.client.wait_for_workers(1, timeout=WORKER_WAIT_S)
        except TimeoutError:
            raise ConfigError(f"--scheduler {address}: no worker joined within {WORKER_WAIT_S:.0f} s") from None
        mine = identity()
        bad = mismatched(mine, self._identities())
        if bad:
            raise ConfigError(f"--scheduler {address}: refusing workers that differ from this client (quadsitl "
                              f"{mine['quadsitl']}, cores {mine['cores']}): "
                              + "; ".join(f"{a}: {why}" for a, why in bad.items()))
        log.info("campaign: %d workers at %s, quadsitl %s (%s)", len(self.client.nthreads()),
                 address, mine["quadsitl"], mine["cores"])

    def _identities(self) -> dict[str, Any]:
        """Each worker's identity, asked as a task pinned to it (where its flights would run: its task threads,
        not its event loop); an exception or no answer in WORKER_WAIT_S stands for the identity."""
        workers = list(self.client.nthreads())  # every worker (scheduler_info may list only some)
        futs = {w: self.client.submit(identity, workers=[w], allow_other_workers=False, pure=False) for w in workers}
        out: dict[str, Any] = {}
        for w, f in futs.items():
            try:
                out[w] = f.result(timeout=WORKER_WAIT_S)
            except Exception as exc:  # e.g. an older quadsitl without this function, or a worker gone
                out[w] = exc
        self.client.cancel(list(futs.values()))
        return out

    def run(self, specs: Sequence[FlightSpec]) -> Iterator[dict[str, Any]]:
        from distributed import as_completed

        self._futures = self.client.map(fly, list(specs), pure=False)
        by_key = {f.key: s for f, s in zip(self._futures, specs)}
        for fut in as_completed(self._futures, loop=self.client.loop):
            try:
                yield fut.result()
            except Exception as exc:  # e.g. KilledWorker: the flight took down every worker it was given
                yield _crashed(by_key[fut.key], exc)

    def close(self) -> list[dict[str, Any]]:
        if self._futures:
            self.client.cancel(self._futures)
            self._futures = []
        self.client.close()
        return []  # a cancelled task's result is not waited for


def open_runner(backend: Backend, *, jobs: int | None = None, address: str | None = None) -> Runner:
    """The runner of `backend` (dispatch by table); ConfigError if it cannot start."""
    makers: dict[Backend, Any] = {Backend.LOCAL: lambda: LocalPool(jobs),
                                  Backend.DASK: lambda: DaskCluster(address or "")}
    return makers[backend]()
