"""The campaign's throughput: flights per wall second on the local pool and on a 2-worker loopback Dask cluster.

The same campaign (paper-m1, `seeds` seeds, the obstacle variation) both ways; the cluster's time counts the
client's connection and worker check, not the cluster's start. `python -m sim.app.benchmarks.campaign` prints it.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

from sim.app.campaign_run import run_campaign

log = logging.getLogger("quadsitl.bench")

MISSION = str(Path(__file__).resolve().parents[3] / "missions" / "paper-m1.yaml")


def _rate(seeds: int, **kw: object) -> float:
    t0 = time.perf_counter()
    run_campaign([MISSION], seeds, progress=False, **kw)  # type: ignore[arg-type]
    return seeds / (time.perf_counter() - t0)


def campaign_flights_per_s(seeds: int = 8, workers: int = 2) -> dict[str, float | None]:
    """{"local": flights/s with `workers` processes, "cluster": the same on `workers` loopback Dask workers, None
    (with a log line) when Dask distributed is not installed}."""
    out: dict[str, float | None] = {"local": _rate(seeds, jobs=workers), "cluster": None}
    try:
        import distributed  # noqa: F401  (the cluster extra)
    except ImportError:
        log.warning("bench: Dask distributed not installed (pip install 'quadsitl[cluster]'): no cluster figure")
        return out
    from sim.app.loopback_cluster import LoopbackCluster

    with LoopbackCluster(workers) as c:
        out["cluster"] = _rate(seeds, scheduler=c.address)
    return out


def main() -> None:
    p = argparse.ArgumentParser(prog="python -m sim.app.benchmarks.campaign")
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    print(json.dumps(campaign_flights_per_s(a.seeds, a.workers)))


if __name__ == "__main__":
    main()
