"""The links' drop counters told to the ground station: one STATUSTEXT the first time a class drops on a link. Pure."""

from __future__ import annotations

from collections.abc import Sequence

from fc.contracts.link_drops import Drop
from fc.contracts.mav import mav
from fc.mavlink.telemetry import LinkState


class LinkReport:
    """Which (link, drop class) pairs have been told; `check` returns the texts of the new ones."""

    def __init__(self) -> None:
        self.told: set[tuple[str, Drop]] = set()

    def check(self, links: Sequence[LinkState]) -> list[tuple[int, str]]:
        """(severity, text) for every class that dropped frames on a link for the first time."""
        out: list[tuple[int, str]] = []
        for ls in links:
            link = ls.link
            for d, n in link.drops.items():
                if n and (link.name, d) not in self.told:
                    self.told.add((link.name, d))
                    out.append((mav.MAV_SEVERITY_WARNING, f"Link {link.name}: dropped {n} {d.value} frame(s)"))
        return out
