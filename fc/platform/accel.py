"""The compiled cores: which modules mypyc compiles at install, whether they run compiled, and the switch back.

`pip install` compiles COMPILED_MODULES with mypyc where it can (setup.py; about four times as fast in process,
`quadsitl bench`) and writes MANIFEST: the hash of every source the build read, theirs and those of the project
modules they import, transitively (`closure`: their imports, parsed). At `import fc` they load as Python source
instead when QUADSITL_PURE=1 is set, or when a source in the manifest changed since the build: all of them
(compiled modules call each other natively), with one warning naming the files. An edit outside the closure
(the ground-station server, the param service, gcs) leaves them compiled.

Compiled, the modules enforce their annotations: a list where a tuple is annotated, or None where the type
is not optional, raises TypeError (Python would take it). A config dataclass in a compiled module is marked
`@mypyc_attr(native_class=False)` (fc.contracts.types), so that it stays a Python class (copy and
dataclasses.replace work), and quotes its tuple-alias annotations (`"Vec3"`: unquoted, mypyc stores `type`,
which fc.contracts.schema cannot read).

This file is read by setup.py on its own (runpy), so it imports nothing from the project.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import json
import logging
import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

log = logging.getLogger(__name__)

# The modules of a control period's hot path: plant, sensors, codec, estimator, the control laws, the
# FlightController, and the fc's loop and sim link (I/O shells, compiled all the same). They are fully typed:
# mypyc runs an expression of type Any on boxed objects, with generic operations (tests/fc/platform/test_accel.py checks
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
    "fc.estimation.ekf",
    "fc.control.smc",
    "fc.control.attitude",
    "fc.control.position",
    "fc.control.mixer",
    "fc.control.cascade",
    "fc.control.refgen",
    "fc.avoidance.planner",
    "fc.flight.land_detector",
    "fc.flight.failsafe",
    "fc.flight.context",
    "fc.flight.follow",
    "fc.flight.tasks",
    "fc.flight.controller",
    "fc.links.sim_link",
    "fc.links.loop",
    "sim.plant.dynamics",
    "sim.plant.plant",
    "sim.plant.sensors",
)
GROUP = "fc.compiled"  # mypyc's shared library of the group: fc/compiled__mypyc.*.so
PURE_ENV = "QUADSITL_PURE"
PROJECT_PACKAGES = ("fc", "sim", "gcs")

_ROOT = Path(__file__).resolve().parents[2]
MANIFEST = Path(__file__).with_name("compiled.json")  # written by setup.py beside this file (git-ignored)


def _source(module: str, root: Path = _ROOT) -> Path | None:
    """The source file of a project module (a package's __init__.py), None if there is none."""
    base = root.joinpath(*module.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _imports(module: str, src: Path) -> set[str]:
    """The project modules `module` imports, anywhere in its source (functions and TYPE_CHECKING blocks too)."""
    out = set()
    package = module.split(".") if src.name == "__init__.py" else module.split(".")[:-1]
    for node in ast.walk(ast.parse(src.read_bytes(), str(src))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*package[:len(package) - node.level + 1], *([base] if base else [])])
            out.add(base)
            out |= {f"{base}.{a.name}" for a in node.names}  # `from pkg import module` (kept if it is one)
    return {m for m in out if m.split(".")[0] in PROJECT_PACKAGES}


def closure(modules: Iterable[str] = COMPILED_MODULES, root: Path = _ROOT) -> dict[str, Path]:
    """The modules given and every project module they import, transitively: module name -> source file."""
    found: dict[str, Path] = {}
    todo = list(modules)
    while todo:
        m = todo.pop()
        if m in found or (src := _source(m, root)) is None:
            continue
        found[m] = src
        todo += _imports(m, src)
    return found


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def manifest(root: Path = _ROOT) -> dict[str, object]:
    """What a build records: COMPILED_MODULES and the hash of each source of their closure (by relative path)."""
    files = sorted(p.relative_to(root).as_posix() for p in closure(COMPILED_MODULES, root).values())
    return {"compiled": list(COMPILED_MODULES), "sources": {f: _digest(root / f) for f in files}}


def stale_sources(root: Path = _ROOT, recorded: Path = MANIFEST) -> list[str]:
    """The sources changed since the build that wrote `recorded` (relative paths; all, without a manifest)."""
    try:
        built = json.loads(recorded.read_text())
        compiled, sources = built["compiled"], built["sources"]
    except (OSError, ValueError, KeyError, TypeError):
        return [f"{recorded.name} (missing or unreadable)"]
    changed = [f for f, h in sources.items() if not (root / f).is_file() or _digest(root / f) != h]
    if list(compiled) != list(COMPILED_MODULES):
        changed.append("fc/platform/accel.py (COMPILED_MODULES)")
    return changed


class _SourceFinder(importlib.abc.MetaPathFinder):
    """Finds COMPILED_MODULES as their .py source, ahead of the path finder (which prefers the extension)."""

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: object = None) -> importlib.machinery.ModuleSpec | None:
        if fullname not in COMPILED_MODULES:
            return None
        src = _source(fullname)
        return importlib.util.spec_from_file_location(fullname, src) if src is not None else None


def use_source() -> None:
    """Load COMPILED_MODULES from their Python source from now on (call before any of them is imported)."""
    if not any(isinstance(f, _SourceFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _SourceFinder())


def pure_requested() -> bool:
    """QUADSITL_PURE is set (to anything but 0): the cores are to be Python (at install and at run time)."""
    return os.environ.get(PURE_ENV, "") not in ("", "0")


def install_switch() -> None:
    """At package import: QUADSITL_PURE=1, or a source changed since the build, means Python source."""
    if pure_requested():
        use_source()
        return
    stale = stale_sources() if extension_files() else []
    if stale:
        log.warning("running the compiled cores as Python (pip install -e . compiles them again); changed since "
                    "they were built: %s", ", ".join(stale))
        use_source()


def compiled() -> dict[str, bool]:
    """For each of COMPILED_MODULES: is it loaded from a compiled extension (imports them)?"""
    out = {}
    for m in COMPILED_MODULES:
        spec = importlib.import_module(m).__spec__
        out[m] = spec is not None and isinstance(spec.loader, importlib.machinery.ExtensionFileLoader)
    return out


def extension_files(root: Path = _ROOT) -> list[Path]:
    """The compiled extensions present beside the sources (the group library included)."""
    out = []
    for m in (*COMPILED_MODULES, f"{GROUP}__mypyc"):
        base = root.joinpath(*m.split("."))
        out += [p for sfx in importlib.machinery.EXTENSION_SUFFIXES if (p := base.with_name(base.name + sfx)).exists()]
    return out
