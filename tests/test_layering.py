"""Architecture rules: pure cores never import I/O; sim and gcs import only fc's shared modules."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
IO_MODULES = {"socket", "threading", "zenoh", "pymavlink", "asyncio", "subprocess", "selectors"}
PURE_CODECS = ("pymavlink.dialects.",)  # pymavlink's generated dialect: messages and numbers, no I/O
# Modules allowed to do I/O: links, loops, process entry points and the command line.
SHELLS = {"__main__.py", "cli.py", "loop.py", "bench.py", "campaign.py", "launcher.py", "report.py", "harness.py",
          "runner.py", "udp.py"}
FC_SHARED = {"fc.contracts.types", "fc.contracts.schema", "fc.contracts.geometry",
             "fc.contracts.hil_codec", "fc.contracts.world_codec"}
# Composition roots wire fc, sim and gcs together (pure, but they may import any of fc).
COMPOSITION_ROOTS = {"inprocess.py", "scenarios.py", "mission_run.py"}


def modules(pkg):
    return sorted((ROOT / pkg).rglob("*.py"))


def imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module
            for a in node.names:
                if node.module == "time" and a.name == "sleep":
                    yield "time.sleep"


def is_shell(path):
    return path.name in SHELLS or path.name.endswith("_link.py")


@pytest.mark.parametrize("path", [p for pkg in ("fc", "sim", "gcs") for p in modules(pkg)],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_module_has_a_docstring_and_respects_layers(path):
    tree = ast.parse(path.read_text())
    doc = ast.get_docstring(tree)
    assert doc, f"{path} needs a one-line module docstring"
    if is_shell(path):
        return
    for name in imports(path):
        root = name.split(".")[0]
        if name.startswith(PURE_CODECS):
            continue
        assert root not in IO_MODULES and name != "time.sleep", f"pure module {path} imports {name}"
        pkg = path.relative_to(ROOT).parts[0]
        root_module = path.relative_to(ROOT).parts[:2] == ("sim", "app") or path.name in COMPOSITION_ROOTS
        if pkg in ("sim", "gcs") and root == "fc" and not root_module:
            assert name.startswith("fc.contracts.") or name == "fc", f"{path} may import only fc.contracts, not {name}"
