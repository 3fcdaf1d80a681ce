"""`quadsitl campaign`'s shell: the flights to fly, where they run, the file they stream to, the progress shown.

The flights and the summary are sim.app.campaign's (pure); this wires them to a runner (sim.app.campaign_pool),
a campaign file (sim.app.campaign_store) and the progress display (sim.app.progress). Ctrl-C cancels what has
not run, shuts the runner down and keeps what finished in the file (no summary line then).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fc.contracts.schema import ConfigError
from sim.app.campaign import Arm, FlightSpec, VaryClass, parse_text, record_key, summarise_campaign
from sim.app.campaign_pool import Backend, open_runner
from sim.app.campaign_store import CampaignFile, campaign_header
from sim.app.progress import Progress

log = logging.getLogger("quadsitl.campaign")


def read_missions(paths: Sequence[str]) -> dict[str, tuple[str, str]]:
    """Each mission file's name -> (text, file): read and checked here, so a bad file fails before any flight."""
    out: dict[str, tuple[str, str]] = {}
    for p in paths:
        try:
            text = Path(p).read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"{p}: cannot read ({exc.strerror or exc})") from None
        except UnicodeDecodeError:
            raise ConfigError(f"{p}: not a text file") from None
        try:
            m = parse_text(text, p)
        except ConfigError:
            raise
        except Exception as exc:  # YAML syntax
            raise ConfigError(f"{p}: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}") from None
        if m.name in out:
            raise ConfigError(f"{p}: mission name {m.name!r} is also {out[m.name][1]}'s (names key the flights)")
        out[m.name] = (text, p)
    return out


def plan(missions: dict[str, tuple[str, str]], seeds: int, controller: str | None, variants: Sequence[str],
         classes: Sequence[VaryClass], sitl: bool = False,
         estimator: str | None = None) -> tuple[list[Arm], list[FlightSpec]]:
    """The summary rows and the flights of a campaign (pure), the long dimension (seeds) innermost."""
    arms, specs = [], []
    for name, (text, src) in missions.items():
        ctrl = controller or parse_text(text, src).controller
        for v in variants:
            for c in classes:
                arms.append(Arm(name, ctrl, v, c))
                specs += [FlightSpec(text, src, name, s, c, v, controller, sitl, estimator) for s in range(seeds)]
    return arms, specs


def run_campaign(paths: Sequence[str], seeds: int, jobs: int | None = None, controller: str | None = None,
                 variants: Sequence[str] = ("dynamic",), progress: bool = True, *, scheduler: str | None = None,
                 out: str | Path | None = None, resume: str | Path | None = None,
                 classes: Sequence[VaryClass] = (VaryClass.OBSTACLES,), sitl: bool = False,
                 estimator: str | None = None) -> list[dict[str, Any]]:
    """Every (mission, variant, variation class, seed) on the local pool or the cluster at `scheduler`; one summary
    per (mission, variant, class); `estimator` (None: the fc config's, ekf) is what every flight flies on. `out`
    streams a new campaign file, `resume` completes an existing one."""
    if out is not None and resume is not None and Path(out) != Path(resume):
        raise ConfigError("--out and --resume: give one file (--resume FILE appends to FILE)")
    arms, specs = plan(read_missions(paths), seeds, controller, list(dict.fromkeys(variants)),
                       list(dict.fromkeys(classes)), sitl, estimator)
    path = Path(resume if resume is not None else out) if (resume or out) else None
    store = CampaignFile(path, campaign_header(specs), resume is not None) if path is not None else None
    wanted = {s.key for s in specs}
    have = {record_key(r): r for r in (store.done if store else ()) if record_key(r) in wanted}
    todo = [s for s in specs if s.key not in have]
    if have:
        log.info("campaign: %d of %d flights already in %s", len(have), len(specs), path)
    records = list(have.values())
    try:
        runner = open_runner(Backend.DASK if scheduler else Backend.LOCAL, jobs=jobs, address=scheduler) if todo \
            else None
    except BaseException:
        if store is not None:
            store.finish(None, discard_new=True)  # a campaign that never started leaves no file
        raise
    bar = Progress(len(specs), "campaign", log, initial=len(have), enabled=progress)
    finished = False
    try:
        for rec in runner.run(todo) if runner is not None else ():
            records.append(rec)
            if store is not None:
                store.add(rec)
            bar.update(rec)
        finished = True
    finally:
        bar.close()
        for rec in runner.close() if runner is not None else ():  # flights that ended while it shut down
            records.append(rec)
            if store is not None:
                store.add(rec)
        summaries = summarise_campaign(arms, records) if finished else None
        if store is not None:
            store.finish(summaries)
        if not finished:
            log.warning("campaign: stopped after %d of %d flights%s", len(records), len(specs),
                        f" (kept in {path}; --resume {path} completes it)" if path else "")
    return summaries or []
