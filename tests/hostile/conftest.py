"""Fixtures of the hostile-input suite: the fc hovering behind its real links (sim/app/fuzz/target.py)."""

from collections.abc import Iterator

import pytest

from sim.app.fuzz.target import HostileTarget


@pytest.fixture
def hovering() -> Iterator[HostileTarget]:
    t = HostileTarget()
    try:
        t.hover()
        yield t
    finally:
        t.close()
