"""The geofence (PX4's GF_* failsafe fence plus a box about home) and the physical limits of a target. Pure.

`Geofence.check(p, home)` says whether a NED point is inside and, if not, why (a `FenceVerdict`);
`clamp(p, home)` is the nearest point inside, `margin_m` in from the fence (never past home). Every limit is
about home (the local origin before there is one), so the box and the cylinder move with it.
"""

from __future__ import annotations

import enum
import math

from fc.config.tree import FenceConfig
from fc.contracts.types import ZERO3, Vec3

# Whatever the fence, a target is refused beyond these from home: a client bug or an attack, not a plan.
PHYSICAL_HOR_DIST_M = 100_000.0
PHYSICAL_VER_DIST_M = 10_000.0


class FenceVerdict(enum.Enum):
    """Where a point is with respect to the limits; the value is the words of a refusal."""

    INSIDE = "inside"
    NOT_FINITE = "not a finite position"
    PHYSICAL = "beyond the physical limits"
    MAX_VER_DIST = "above GF_MAX_VER_DIST"
    MAX_HOR_DIST = "beyond GF_MAX_HOR_DIST"
    BOX_NORTH = "outside the fence box (North)"
    BOX_EAST = "outside the fence box (East)"
    BOX_DOWN = "outside the fence box (Down)"

    @property
    def words(self) -> str:
        """The refusal's words (typed: `value` is Any to a type checker)."""
        return str(self.value)

    @property
    def vertical(self) -> bool:
        """The altitude is what is wrong (a mission item's param 7)."""
        return self is FenceVerdict.MAX_VER_DIST or self is FenceVerdict.BOX_DOWN


_INSIDE = FenceVerdict.INSIDE
_PHYSICAL_HOR2 = PHYSICAL_HOR_DIST_M * PHYSICAL_HOR_DIST_M


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


class Geofence:
    """The configured fence (`enabled`: some limit is set) and the physical limits, about home."""

    __slots__ = ("_box", "_hor", "_margin", "_ver", "action", "enabled")

    def __init__(self, cfg: FenceConfig) -> None:
        self.action = cfg.action
        self._hor = cfg.max_hor_dist_m  # 0: off
        self._ver = cfg.max_ver_dist_m  # 0: off
        boxes = ((cfg.box_n_min_m, cfg.box_n_max_m), (cfg.box_e_min_m, cfg.box_e_max_m),
                 (cfg.box_d_min_m, cfg.box_d_max_m))
        # an axis of zero size is unbounded
        self._box: tuple[tuple[float, float] | None, ...] = tuple(b if b[1] > b[0] else None for b in boxes)
        self._margin = cfg.margin_m
        self.enabled = self._hor > 0.0 or self._ver > 0.0 or any(b is not None for b in self._box)

    def check(self, p_ned_m: Vec3, home_ned_m: Vec3 | None) -> FenceVerdict:
        """INSIDE, or the first limit `p_ned_m` breaks (finite, physical, height, distance, box N, E, D).

        (Written flat: it runs on every setpoint datagram and at the APF rate.)
        """
        h = home_ned_m if home_ned_m is not None else ZERO3
        dn, de, dd = p_ned_m[0] - h[0], p_ned_m[1] - h[1], p_ned_m[2] - h[2]
        r2 = dn * dn + de * de
        if not (r2 <= _PHYSICAL_HOR2 and -PHYSICAL_VER_DIST_M <= dd <= PHYSICAL_VER_DIST_M):  # NaN lands here too
            finite = abs(dn) < math.inf and abs(de) < math.inf and abs(dd) < math.inf
            return FenceVerdict.PHYSICAL if finite else FenceVerdict.NOT_FINITE
        if not self.enabled:
            return _INSIDE
        if self._ver > 0.0 and -dd > self._ver:
            return FenceVerdict.MAX_VER_DIST
        if self._hor > 0.0 and r2 > self._hor * self._hor:
            return FenceVerdict.MAX_HOR_DIST
        bn, be, bd = self._box
        if bn is not None and not bn[0] <= dn <= bn[1]:
            return FenceVerdict.BOX_NORTH
        if be is not None and not be[0] <= de <= be[1]:
            return FenceVerdict.BOX_EAST
        if bd is not None and not bd[0] <= dd <= bd[1]:
            return FenceVerdict.BOX_DOWN
        return _INSIDE

    def box_ned_m(self, home_ned_m: Vec3 | None) -> tuple[Vec3, Vec3] | None:
        """The fence's box (and height limit) shrunk by the margin, as (min, max) corners [m] NED; an unfenced side
        at the physical limit; None without a box or a height limit (where a planner may plan)."""
        bn, be, bd = self._box
        if bn is None and be is None and bd is None and not self._ver > 0.0:
            return None
        h = home_ned_m if home_ned_m is not None else ZERO3
        m = self._margin
        lo: list[float] = []
        hi: list[float] = []
        for k, (b, lim) in enumerate(((bn, PHYSICAL_HOR_DIST_M), (be, PHYSICAL_HOR_DIST_M), (bd, PHYSICAL_VER_DIST_M))):
            a0, a1 = (b[0] + m, b[1] - m) if b is not None else (-lim, lim)
            if k == 2 and self._ver > 0.0:
                a0 = max(a0, -self._ver + m)
            lo.append(h[k] + a0)
            hi.append(h[k] + max(a1, a0))
        return (lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])

    def inside(self, p_ned_m: Vec3, home_ned_m: Vec3 | None) -> bool:
        return self.check(p_ned_m, home_ned_m) is FenceVerdict.INSIDE

    def clamp(self, p_ned_m: Vec3, home_ned_m: Vec3 | None) -> Vec3:
        """The nearest point to `p_ned_m` inside the fence shrunk by the margin (home for a non-finite point).

        A point already inside is returned as it is (the same object: no rounding through home).
        """
        h = home_ned_m if home_ned_m is not None else ZERO3
        dn, de, dd = p_ned_m[0] - h[0], p_ned_m[1] - h[1], p_ned_m[2] - h[2]
        if not (abs(dn) < math.inf and abs(de) < math.inf and abs(dd) < math.inf):
            return h
        m = self._margin
        limits = ((-PHYSICAL_HOR_DIST_M, PHYSICAL_HOR_DIST_M), (-PHYSICAL_HOR_DIST_M, PHYSICAL_HOR_DIST_M),
                  (-PHYSICAL_VER_DIST_M, PHYSICAL_VER_DIST_M))
        d = [dn, de, dd]
        moved = False
        for i in range(3):
            b = self._box[i]
            lo, hi = limits[i]
            if b is not None:
                lo, hi = min(b[0] + m, 0.0), max(b[1] - m, 0.0)
            x = _clip(d[i], lo, hi)
            if x != d[i]:
                d[i], moved = x, True
        if self._ver > 0.0 and d[2] < -max(self._ver - m, 0.0):
            d[2], moved = -max(self._ver - m, 0.0), True
        r_max = max(self._hor - m, 0.0) if self._hor > 0.0 else PHYSICAL_HOR_DIST_M
        r = math.hypot(d[0], d[1])
        if r > r_max:  # toward home: stays inside the box, which holds home
            s = r_max / r
            d[0], d[1], moved = d[0] * s, d[1] * s, True
        if not moved:
            return p_ned_m
        return (h[0] + d[0], h[1] + d[1], h[2] + d[2])

    def ceiling_d_m(self, home_ned_m: Vec3) -> float | None:
        """The NED z of the fence's ceiling less the margin (None: no ceiling); never below home."""
        up = math.inf
        if self._ver > 0.0:
            up = self._ver
        bd = self._box[2]
        if bd is not None:
            up = min(up, -bd[0])
        if up == math.inf:
            return None
        return home_ned_m[2] - max(up - self._margin, 0.0)
