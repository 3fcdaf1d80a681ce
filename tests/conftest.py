"""Test-run configuration: how the default run spreads over processes (pytest-xdist, `-n auto` in pyproject).

Tests run in parallel workers, one per core (at most MAX_WORKERS). The modules below run whole on one worker, in
groups (`--dist loadgroup`): those that use fixed, well-known ports (`quadsitl up -i N`, the ground-station port
14550: two of them at once would hear each other's vehicles) share one group, so they never overlap; those with
an expensive module-scoped fixture (a report, a Dask cluster, a MAVSDK stack) keep it built once.
"""

import os

import pytest

MAX_WORKERS = 4  # every stack test runs two or three busy processes: more workers than this only contend

# module path (from tests/) -> its xdist group
GROUPS = {
    "sim/app/test_launcher.py": "fixed-ports",
    "sim/app/test_gcs_up.py": "fixed-ports",
    "sim/app/test_up_options.py": "fixed-ports",
    "sim/app/test_up_zenoh_config.py": "fixed-ports",
    "sim/app/test_launcher_signing.py": "fixed-ports",
    "fc/links/test_world_link.py": "fixed-ports",
    "sim/app/test_report.py": "report",
    "sim/app/test_campaign_dask.py": "dask",
    "fc/mavlink/test_mavsdk.py": "mavsdk",
}
_TESTS = os.path.dirname(os.path.abspath(__file__))


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(cores, MAX_WORKERS))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        group = GROUPS.get(os.path.relpath(str(item.path), _TESTS))
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
