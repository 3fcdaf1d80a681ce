"""Architecture rules, checked on every module of fc, sim and gcs by parsing its imports (no exemption for shells).

- Shells (may do I/O) are found by place, not by a list: `__main__.py`, `loop.py`, `*_link.py`, every module of
  a `links/` package, and the composition root `sim/app/`. Every other module is pure: no socket, thread,
  zenoh, pymavlink (its generated dialect aside), asyncio, subprocess, selectors or time.sleep; a module
  whose docstring calls itself "Pure." is held to that wherever it is, and only a shell may call itself one.
- Packages: fc imports neither sim nor gcs; sim and gcs import of fc only the bare `fc` package (its import
  sets up the compiled cores) and `fc.contracts.*`, and never each other. Only sim/app imports all three.
- MAVLink numbers and messages come from fc.contracts.mav: no other module imports pymavlink's dialect or the
  generated extension it merges into it (fc.contracts.quadsitl).
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("fc", "sim", "gcs")
IO_MODULES = {"socket", "threading", "zenoh", "pymavlink", "asyncio", "subprocess", "selectors"}
DIALECT = "pymavlink.dialects."  # pymavlink's generated dialect: messages and numbers, no I/O
DIALECT_HOME = "fc/contracts/mav.py"
DIALECT_EXTENSION = "fc.contracts.quadsitl"  # mavgen's output for quadsitl.xml, merged into the dialect by mav.py
COMPOSITION_ROOT = ("sim", "app")
SHELL_NAMES = ("__main__.py", "loop.py")


def modules():
    return [p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))]


def rel(path):
    return path.relative_to(ROOT).as_posix()


def imports(tree):
    """Every module name imported anywhere in the file (function-level imports too), and time.sleep."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module
            for a in node.names:
                if node.module == "time" and a.name == "sleep":
                    yield "time.sleep"


def submodules_imported(tree):
    """`package.name` of every `from package import name` (the name may be a module: `from fc.contracts import x`)."""
    return {f"{n.module}.{a.name}" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
            for a in n.names}


def is_shell(path):
    parts = path.relative_to(ROOT).parts
    return (path.name in SHELL_NAMES or path.name.endswith("_link.py") or "links" in parts[:-1]
            or parts[:2] == COMPOSITION_ROOT)


def first_paragraph(doc):
    return " ".join(doc.split("\n\n")[0].split())


def package_rule_broken(path, name):
    """Why importing `name` from `path` breaks the package rules (None when it does not)."""
    parts = path.relative_to(ROOT).parts
    pkg, root = parts[0], name.split(".")[0]
    if root not in PACKAGES or root == pkg or parts[:2] == COMPOSITION_ROOT:
        return None
    if pkg == "fc":
        return f"fc imports neither sim nor gcs, but {rel(path)} imports {name}"
    if root == "fc":
        if name == "fc" or name.startswith("fc.contracts."):
            return None
        return f"{rel(path)} may import of fc only fc.contracts, not {name}"
    return f"{pkg} and {root} never import each other (only sim/app wires them), but {rel(path)} imports {name}"


@pytest.mark.parametrize("path", modules(), ids=rel)
def test_module_has_a_docstring_and_respects_the_layers(path):
    tree = ast.parse(path.read_text())
    doc = ast.get_docstring(tree)
    assert doc, f"{rel(path)} needs a one-line module docstring"
    names = list(imports(tree))
    if DIALECT_EXTENSION in {*names, *submodules_imported(tree)}:
        assert rel(path) == DIALECT_HOME, f"{rel(path)}: MAVLink messages come from fc.contracts.mav, not its extension"
    for name in names:
        broken = package_rule_broken(path, name)
        assert broken is None, broken
        if name.startswith(DIALECT):
            assert rel(path) == DIALECT_HOME, f"{rel(path)}: MAVLink numbers come from fc.contracts.mav, not {name}"
    says_pure = first_paragraph(doc).endswith("Pure.")
    if is_shell(path) and not says_pure:
        return
    assert "I/O shell" not in first_paragraph(doc), f"{rel(path)} says I/O shell but is not in a shell's place"
    for name in names:
        if name.startswith(DIALECT):
            continue
        assert name.split(".")[0] not in IO_MODULES and name != "time.sleep", f"pure module {rel(path)} imports {name}"


def test_only_the_composition_root_imports_all_three_packages():
    wiring = set()
    for path in modules():
        roots = {name.split(".")[0] for name in imports(ast.parse(path.read_text()))}
        if {"fc", "sim", "gcs"} <= roots | {path.relative_to(ROOT).parts[0]}:
            wiring.add(path.relative_to(ROOT).parts[:2])
    assert wiring <= {COMPOSITION_ROOT}, wiring


def test_the_rules_catch_what_they_forbid():
    gcs_mod, sim_mod, fc_mod = ROOT / "gcs" / "runner_x.py", ROOT / "sim" / "referee_x.py", ROOT / "fc" / "x.py"
    assert package_rule_broken(gcs_mod, "sim.referee") and package_rule_broken(sim_mod, "gcs.judge")
    assert package_rule_broken(gcs_mod, "fc.config.params") and package_rule_broken(fc_mod, "sim.plant.plant")
    assert package_rule_broken(gcs_mod, "fc.contracts.mav") is None and package_rule_broken(sim_mod, "fc") is None
    assert package_rule_broken(ROOT / "sim" / "app" / "cli.py", "gcs.judge") is None
    assert is_shell(ROOT / "gcs" / "links" / "runner.py") and is_shell(ROOT / "sim" / "__main__.py")
    assert not is_shell(ROOT / "gcs" / "procedure.py") and not is_shell(ROOT / "fc" / "contracts" / "types.py")


def subpackage_graph():
    """Which unit imports which: a unit is a subpackage (fc.control, sim.plant, gcs.links, ...), a package's own
    top-level modules (gcs: judge, procedure, ...) or a process entry point (gcs.__main__)."""
    def unit(name):
        parts = name.split(".")
        if len(parts) > 2 or (len(parts) == 2 and ROOT.joinpath(*parts).is_dir()):
            return ".".join(parts[:2])
        return name if parts[-1] == "__main__" else parts[0]

    graph = {}
    for path in modules():
        src = unit(".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__"))
        for name in imports(ast.parse(path.read_text())):
            if name.split(".")[0] in PACKAGES and unit(name) != src:
                graph.setdefault(src, set()).add(unit(name))
    return graph


def find_cycle(graph):
    """One import cycle of `graph` as a list of units ([] when there is none)."""
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return [*path[path.index(nxt):], nxt]
            if nxt not in state and (cycle := visit(nxt, [*path, nxt])):
                return cycle
        state[node] = "done"
        return []

    for node in sorted(graph):
        if node not in state and (cycle := visit(node, [node])):
            return cycle
    return []


def test_no_cycles_between_subpackages():
    """Units import each other in one direction only (fc.contracts <- fc.control <- ... <- fc.links)."""
    graph = subpackage_graph()
    assert "fc.contracts" in graph["fc.control"]  # the graph was read
    assert find_cycle(graph) == [], " -> ".join(find_cycle(graph))
    assert find_cycle({"fc.control": {"fc.config"}, "fc.config": {"fc.control"}}) == ["fc.config", "fc.control",
                                                                                       "fc.config"]
