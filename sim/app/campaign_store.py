"""A campaign's file: JSON Lines, a header, one flight a line as flights complete, the summary last. I/O shell.

The header names the format and what the flights depend on besides their key (the missions' content hashes,
the controller, in process or SITL), so `--resume` refuses a foreign file or one from another campaign; a
truncated last line (a kill mid-write) is dropped. With pyarrow importable, FILE.parquet holds one row per
flight (the key, status and result scalars, the drawn variation as JSON text), rewritten at the end.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from fc.contracts.schema import ConfigError
from sim.app.campaign import RECORD_FORMAT, FlightSpec, record_key

log = logging.getLogger("quadsitl.campaign")

PARQUET_COLUMNS = ("mission", "apf_variant", "variation_class", "seed", "status", "success", "collided",
                   "min_clearance_m", "capture_time_s", "follow_median_m", "follow_max_m", "max_tilt_deg", "error")


def campaign_header(specs: Sequence[FlightSpec]) -> dict[str, Any]:
    """What a campaign file's flights depend on besides their key (pure)."""
    missions = {s.mission: hashlib.sha256(s.mission_text.encode()).hexdigest() for s in specs}
    s0 = specs[0] if specs else None
    return {"kind": "header", "format": RECORD_FORMAT,
            "campaign": {"missions": dict(sorted(missions.items())),
                         "controller": None if s0 is None else s0.controller, "sitl": bool(s0 and s0.sitl),
                         "estimator": None if s0 is None else s0.estimator}}


@dataclass
class Loaded:
    """What a campaign file holds: its header, its flight records, and the byte length of its valid part."""

    header: dict[str, Any]
    records: list[dict[str, Any]] = field(default_factory=list)
    valid_bytes: int = 0


def read_campaign_file(path: Path) -> Loaded:
    """Parse a campaign file; ConfigError (one line) for a missing, foreign or corrupt one. A last line that does
    not parse (the write a kill cut short) is dropped; the summary lines are skipped."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"--resume {path}: cannot read ({exc.strerror or exc})") from None
    lines = data.split(b"\n")
    offset, loaded = 0, None
    for i, raw in enumerate(lines):
        end = offset + len(raw) + 1
        last = i == len(lines) - 1 or (i == len(lines) - 2 and lines[-1] == b"")
        if raw.strip() == b"":
            offset = end
            continue
        try:
            obj = json.loads(raw)
        except ValueError:
            if last and loaded is not None:
                log.warning("campaign: %s: dropping a truncated last line (%d bytes)", path, len(raw))
                break
            raise ConfigError(f"--resume {path}: line {i + 1} is not JSON (not a campaign file, or corrupt)") from None
        if loaded is None:
            if not (isinstance(obj, dict) and obj.get("kind") == "header" and obj.get("format") == RECORD_FORMAT):
                raise ConfigError(f"--resume {path}: not a quadsitl campaign file (no {RECORD_FORMAT} header)")
            loaded = Loaded(obj)
        elif isinstance(obj, dict) and obj.get("kind") == "flight":
            try:
                record_key(obj)
            except (KeyError, TypeError):
                raise ConfigError(f"--resume {path}: line {i + 1} is a flight without its key") from None
            loaded.records.append(obj)
        elif not (isinstance(obj, dict) and obj.get("kind") == "summary"):
            raise ConfigError(f"--resume {path}: line {i + 1} is neither a flight nor a summary")
        offset = min(end, len(data))
        loaded.valid_bytes = offset
    if loaded is None:
        raise ConfigError(f"--resume {path}: empty file")
    return loaded


def check_same_campaign(path: Path, found: dict[str, Any], expected: dict[str, Any]) -> None:
    """ConfigError unless the file's campaign is this one (the same content of each mission flown, controller,
    in process or SITL); more seeds, variants or variation classes may be added."""
    f, e = found.get("campaign", {}), expected["campaign"]
    diff = [k for k in ("controller", "sitl") if f.get(k) != e[k]]
    diff += [f"mission {m}" for m, h in e["missions"].items() if f.get("missions", {}).get(m, h) != h]
    if diff:
        raise ConfigError(f"--resume {path}: written by another campaign (differs in {', '.join(diff)})")


class CampaignFile:
    """The open campaign file: the header (new file) or what it holds (resumed), then one flight per line."""

    def __init__(self, path: Path, header: dict[str, Any], resume: bool) -> None:
        self.path = path
        self.done: list[dict[str, Any]] = []
        self.created = not resume
        if resume:
            loaded = read_campaign_file(path)
            check_same_campaign(path, loaded.header, header)
            self.done = loaded.records
            tmp = path.with_name(path.name + ".tmp")  # rewritten: no cut-off last line, no old summary
            tmp.write_text("".join(json.dumps(o) + "\n" for o in (loaded.header, *loaded.records)), encoding="utf-8")
            os.replace(tmp, path)
            self._f: IO[str] = path.open("a", encoding="utf-8")
        else:
            if path.exists():
                raise ConfigError(f"--out {path}: exists (complete it with --resume {path}, or remove it)")
            try:
                self._f = path.open("x", encoding="utf-8")
            except OSError as exc:
                raise ConfigError(f"--out {path}: cannot create ({exc.strerror or exc})") from None
            self._write(header)

    def _write(self, obj: dict[str, Any]) -> None:
        self._f.write(json.dumps(obj) + "\n")
        self._f.flush()

    def add(self, rec: dict[str, Any]) -> None:
        self._write(rec)

    def finish(self, summaries: list[dict[str, Any]] | None, discard_new: bool = False) -> None:
        """The summary line (None: interrupted, no summary), then the Parquet file if pyarrow is there.
        `discard_new`: the campaign never started; a file this run created is removed."""
        if summaries is not None:
            self._write({"kind": "summary", "campaign": summaries})
        self._f.close()
        if discard_new:
            if self.created:
                self.path.unlink(missing_ok=True)
            return
        write_parquet(self.path, read_campaign_file(self.path).records)


def parquet_rows(records: Sequence[dict[str, Any]]) -> dict[str, list[Any]]:
    """The Parquet table's columns: PARQUET_COLUMNS (None where a record has no such field), `variation` as JSON."""
    cols: dict[str, list[Any]] = {c: [r.get(c) for r in records] for c in PARQUET_COLUMNS}
    cols["variation"] = [json.dumps(r.get("variation")) for r in records]
    return cols


def write_parquet(path: Path, records: Sequence[dict[str, Any]]) -> Path | None:
    """FILE.parquet beside FILE.jsonl, if pyarrow is importable (else nothing)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        log.debug("campaign: pyarrow not importable, no Parquet file")
        return None
    out = path.with_suffix(".parquet")
    pq.write_table(pa.table(parquet_rows(records)), out)
    return out
