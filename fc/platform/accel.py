"""The compiled cores: which modules mypyc compiles at install, whether they run compiled, and the switch back.

`pip install` compiles COMPILED_MODULES with mypyc (setup.py) where it can: the same source, as C
extensions, about twice as fast (in-process flight, `quadsitl bench`). Without mypyc or a C compiler, or
with QUADSITL_PURE=1 at install, they stay Python. At run time they load as Python source instead when

- QUADSITL_PURE=1 is set (to debug, profile or compare: tests/test_accel.py flies both and wants the same
  bits), or
- any of their sources, or of the modules they import (DEPENDENCIES), is newer than the compiled modules
  (an edit since the last `pip install -e .`): then all of them, since compiled modules call each other
  natively and a stale one would still run.

Compiled, the modules enforce their annotations: a list where a tuple is annotated, or None where the type
is not optional, raises TypeError (Python would take it). Frozen dataclasses stay out of them (a compiled
one breaks fc.contracts.schema's type hints and copying): config types live in fc.contracts.types and sim.plant.params.

This file is read by setup.py on its own (runpy), so it imports nothing from the project.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path

log = logging.getLogger(__name__)

# The modules of a control period's hot path: plant, sensors, codec, estimator, the control laws, the
# FlightController, and the fc's loop and sim link (I/O shells, compiled all the same). They are fully typed:
# mypyc runs an expression of type Any on boxed objects, with generic operations (tests/test_accel.py checks
# there is none). Modules with attributes narrowed across a call that changes them stay Python: mypy keeps
# the narrowed type (`self.x = None; self.fill(); if self.x is not None: ...`), and mypyc's checks on it
# then raise TypeError at run time (seen compiling fc.avoidance.apf and sim.links.sim_link;
# `mypy --warn-unreachable` finds the pattern, and finds none in these). Compiling fc.avoidance.apf gained
# 1.6 us a step.
COMPILED_MODULES = (
    "fc.contracts.geometry",
    "fc.contracts.hil_codec",
    "fc.contracts.spin_link",
    "fc.estimation.estimator",
    "fc.control.smc",
    "fc.control.attitude",
    "fc.control.position",
    "fc.control.mixer",
    "fc.control.cascade",
    "fc.control.refgen",
    "fc.flight.controller",
    "fc.links.sim_link",
    "fc.links.loop",
    "sim.plant.dynamics",
    "sim.plant.plant",
    "sim.plant.sensors",
)
# The project modules the compiled ones import (kept Python): compiled code reads NamedTuple fields by
# position and trusts these signatures, so an edit here makes the extensions stale too (tests/test_accel.py
# checks the list against the imports).
DEPENDENCIES = ("fc.contracts.types", "fc.contracts.schema", "fc.contracts.modes", "fc.contracts.mav", "fc.config.tree",
                "fc.avoidance.apf", "fc.flight.commands", "fc.flight.mission", "fc.mavlink.mission_protocol",
                "fc.mavlink.server", "sim.plant.disturbances", "sim.plant.params")
GROUP = "fc.compiled"  # mypyc's shared library of the group: fc/compiled__mypyc.*.so
PURE_ENV = "QUADSITL_PURE"
STALE_SLACK_S = 1.0  # a source this much newer than its extension is an edit (not an install's file order)

_ROOT = Path(__file__).resolve().parents[2]


def _paths(module: str) -> tuple[Path, list[Path]]:
    """The module's source file and the compiled extensions beside it (any ABI suffix)."""
    base = _ROOT.joinpath(*module.split("."))
    exts = [base.with_name(base.name + sfx) for sfx in importlib.machinery.EXTENSION_SUFFIXES]
    return base.with_suffix(".py"), [p for p in exts if p.exists()]


def stale_modules(modules: Sequence[str] = COMPILED_MODULES + DEPENDENCIES) -> list[str]:
    """The sources (compiled modules and their DEPENDENCIES) edited after the oldest extension was built;
    [] when nothing is compiled. (By modification time: a copy that keeps old times is not seen.)"""
    built = [p.stat().st_mtime for m in COMPILED_MODULES for p in _paths(m)[1]]
    if not built:
        return []
    oldest = min(built) + STALE_SLACK_S
    return [m for m in modules if (src := _paths(m)[0]).exists() and src.stat().st_mtime > oldest]


class _SourceFinder(importlib.abc.MetaPathFinder):
    """Finds COMPILED_MODULES as their .py source, ahead of the extension finder."""

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: object = None) -> importlib.machinery.ModuleSpec | None:
        if fullname not in COMPILED_MODULES:
            return None
        src, _ = _paths(fullname)
        return importlib.util.spec_from_file_location(fullname, src) if src.exists() else None


def use_source() -> None:
    """Load COMPILED_MODULES from their Python source from now on (call before any of them is imported)."""
    if not any(isinstance(f, _SourceFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _SourceFinder())


def pure_requested() -> bool:
    """QUADSITL_PURE is set (to anything but 0): the cores are to be Python (at install and at run time)."""
    return os.environ.get(PURE_ENV, "") not in ("", "0")


def install_switch() -> None:
    """At package import: QUADSITL_PURE=1, or a stale extension, means Python source (module docstring)."""
    if pure_requested():
        use_source()
        return
    stale = stale_modules()
    if stale:
        log.warning("running the compiled cores as Python: %s changed since they were built (pip install -e . "
                    "compiles them again)", ", ".join(stale))
        use_source()


def compiled() -> dict[str, bool]:
    """For each of COMPILED_MODULES: is it loaded from a compiled extension (imports them)?"""
    out = {}
    for m in COMPILED_MODULES:
        spec = importlib.import_module(m).__spec__
        out[m] = spec is not None and isinstance(spec.loader, importlib.machinery.ExtensionFileLoader)
    return out


def extension_files() -> list[Path]:
    """The compiled extensions present beside the sources (the group library included)."""
    names = [*COMPILED_MODULES, f"{GROUP}__mypyc"]
    return [p for m in names for p in _paths(m)[1]]
