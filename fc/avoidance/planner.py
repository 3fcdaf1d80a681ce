"""`GridSearch`: a time-expanded 3-D grid A* over predicted obstacle motion, run a bounded slice at a time.

Pure: a search is built from a `Scene` (start, goal, spheres, movers' tracks, bounds) and advanced with
`step(n)`, which expands at most n nodes; the whole search never expands more than `PlannerLimits.nodes`.
The specification (moves, costs, the goal condition, the margin near the start) is fc/avoidance/README.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Final, NamedTuple

from fc.contracts.types import mypyc_attr

Vec3 = tuple[float, float, float]

COLLAPSED: Final = -1  # the time index of a node past the movers' horizon: time no longer part of its key
RASTER_WORK: Final = 1  # units of work of indexing one static sphere (one expansion is one unit)
BUCKET: Final = 4  # the static spheres' spatial hash: buckets of this many half-steps per axis
UNKNOWN: Final = 3  # the occupancy code of a half-step point not evaluated yet
START_RELAX_S: Final = 1.0  # during this much plan time the margin may shrink to the start's own clearance [s]
_INF: Final = math.inf


class SearchStatus(Enum):
    """Where a search is."""

    SEARCHING = "searching"  # more expansions to do
    FOUND = "found"  # a path to the goal condition
    PARTIAL = "partial"  # budget spent or space exhausted: a path to the best node reached
    FAILED = "failed"  # nothing to plan from (no node but the start)


@mypyc_attr(native_class=False)
@dataclass(frozen=True, slots=True)
class PlannerLimits:
    """The grid and the vehicle's limits as the search sees them."""

    grid_m: float = 1.0  # lattice step [m]
    v_xy_m_s: float = 2.5  # horizontal speed of a move [m/s]
    v_z_m_s: float = 1.2  # vertical speed of a move [m/s]
    wait_s: float = 0.4  # duration of a wait move; also the time bucket of the node keys [s]
    margin_m: float = 0.5  # clearance kept beyond r + r_uav [m]
    horizon_s: float = 8.0  # movers are predicted (and time is in the key) up to this plan time [s]
    nodes: int = 4000  # expansions per search, in all
    radius_m: float = 30.0  # the search stays within this horizontal distance of the start [m]
    goal_tol_m: float = 1.0  # the goal condition: this close to the goal ...
    weight: float = 2.0  # weighted A*: f = g + weight h
    k_dev_1_m: float = 0.0  # cost per second per metre from the goal (keeps a dodge near a followed goal) [1/m]
    band_m: float = 0.0  # a node farther than this from the goal (at its time) is illegal; 0: no band [m]


class Sphere(NamedTuple):
    """A static keep-out sphere: centre [m] NED and radius r + r_uav [m] (the margin is added by the search)."""

    x: float
    y: float
    z: float
    r: float


@mypyc_attr(native_class=False)
@dataclass(frozen=True, slots=True)
class Movers:
    """Moving spheres sampled every `dt_s` from plan time 0: `tracks[k][i]` is mover i's centre at k dt_s."""

    dt_s: float
    tracks: "tuple[tuple[Vec3, ...], ...]"  # noqa: UP037 (quoted: fc.platform.accel)
    radii_m: "tuple[float, ...]"  # noqa: UP037  r + r_uav per mover [m]

    @classmethod
    def constant_velocity(cls, movers: Sequence[tuple[Vec3, Vec3, float]], horizon_s: float, dt_s: float) -> Movers:
        """Movers (centre [m], velocity [m/s], r + r_uav [m]) predicted at constant velocity over the horizon."""
        n = max(1, math.ceil(horizon_s / dt_s)) + 1
        tracks = tuple(tuple((c[0] + v[0] * k * dt_s, c[1] + v[1] * k * dt_s, c[2] + v[2] * k * dt_s)
                             for c, v, _ in movers) for k in range(n))
        return cls(dt_s, tracks, tuple(r for _, _, r in movers))

    @property
    def end_s(self) -> float:
        return (len(self.tracks) - 1) * self.dt_s

    def near(self, x: float, y: float, z: float, t: float, reach_m: float, dt_s: float) -> list[int]:
        """The movers that may come within `reach_m` beyond their radius of (x, y, z) during [t, t + dt_s]."""
        u = t / self.dt_s
        k = int(u)
        n = len(self.tracks)
        if k >= n - 1:
            return []
        k1 = min(n - 1, int((t + dt_s) / self.dt_s) + 1)
        out = []
        a, b = self.tracks[k], self.tracks[k1]
        for i, r in enumerate(self.radii_m):
            ax, ay, az = a[i]
            bx, by, bz = b[i]
            # the mover's path over the window lies within half its chord of the chord's midpoint
            mx, my, mz = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
            ux, uy, uz = bx - ax, by - ay, bz - az
            half = 0.5 * math.sqrt(ux * ux + uy * uy + uz * uz)
            dx, dy, dz = x - mx, y - my, z - mz
            if math.sqrt(dx * dx + dy * dy + dz * dz) < r + reach_m + half:
                out.append(i)
        return out

    def clearance_of(self, movers: list[int], x: float, y: float, z: float, t: float) -> float:
        """`clearance_m` over the movers listed only."""
        u = t / self.dt_s
        k = int(u)
        if k >= len(self.tracks) - 1:
            return _INF
        f = u - k
        a, b = self.tracks[k], self.tracks[k + 1]
        best = _INF
        radii = self.radii_m
        for i in movers:
            ax, ay, az = a[i]
            bx, by, bz = b[i]
            dx = x - (ax + f * (bx - ax))
            dy = y - (ay + f * (by - ay))
            dz = z - (az + f * (bz - az))
            c = math.sqrt(dx * dx + dy * dy + dz * dz) - radii[i]
            if c < best:
                best = c
        return best

    def clearance_m(self, x: float, y: float, z: float, t: float) -> float:
        """Smallest distance beyond the keep-out radius from (x, y, z) to a mover at plan time t (linear between
        samples; past the last sample: +inf): `clearance_of` over every mover."""
        return self.clearance_of(list(range(len(self.radii_m))), x, y, z, t)


@mypyc_attr(native_class=False)
@dataclass(frozen=True, slots=True)
class Scene:
    """What one search plans in: NED, plan time 0 at the start."""

    start: "Vec3"  # noqa: UP037
    goal: "Vec3"  # noqa: UP037
    goal_v: "Vec3"  # noqa: UP037  the goal moves at this velocity up to `goal_horizon_s`, then holds [m/s]
    statics: "tuple[Sphere, ...]"  # noqa: UP037
    movers: Movers
    lo: "Vec3"  # noqa: UP037  box the nodes stay in [m] (the fence and the floor, already shrunk by the margin)
    hi: "Vec3"  # noqa: UP037
    goal_horizon_s: float = 2.0  # [s]


class Plan(NamedTuple):
    """A timed path: `points[k] = (t, x, y, z)`, plan time [s] from the search's start and position [m] NED."""

    points: tuple[tuple[float, float, float, float], ...]
    reached: bool  # True: ends in the goal condition; False: at the best node a bounded search reached

    def at(self, t: float) -> tuple[Vec3, Vec3]:
        """Position [m] and velocity [m/s] along the plan at plan time t (held at its ends)."""
        pts = self.points
        if t <= pts[0][0] or len(pts) == 1:
            p = pts[0]
            return (p[1], p[2], p[3]), (0.0, 0.0, 0.0)
        if t >= pts[-1][0]:
            p = pts[-1]
            return (p[1], p[2], p[3]), (0.0, 0.0, 0.0)
        lo, hi = 0, len(pts) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if pts[mid][0] <= t:
                lo = mid
            else:
                hi = mid
        a, b = pts[lo], pts[hi]
        dt = b[0] - a[0]
        f = (t - a[0]) / dt
        v = ((b[1] - a[1]) / dt, (b[2] - a[2]) / dt, (b[3] - a[3]) / dt)
        return (a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]), a[3] + f * (b[3] - a[3])), v

    @property
    def end_s(self) -> float:
        return self.points[-1][0]


def _moves(lim: PlannerLimits) -> tuple[tuple[int, int, int, float, float], ...]:
    """(di, dj, dk, duration [s], length [m]) of the 26 lattice moves."""
    out = []
    h = lim.grid_m
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            for dk in (-1, 0, 1):
                if di == dj == dk == 0:
                    continue
                dt = max(math.hypot(di, dj) * h / lim.v_xy_m_s, abs(dk) * h / lim.v_z_m_s)
                out.append((di, dj, dk, dt, h * math.sqrt(di * di + dj * dj + dk * dk)))
    return tuple(out)


MEMORY_CELL_M: Final = 2.0  # the visited-places memory's cell [m]
MEMORY_FULL_S: Final = 4.0  # a cell visited this long costs the whole cost [s]
MEMORY_CELLS: Final = 4096  # at most this many cells remembered (the oldest are forgotten first)
_MEM_OFF: Final = 1 << 15  # a memory cell index is clamped to +-(_MEM_OFF - 1) per axis and packed into one int
_MEM_SPAN: Final = 1 << 16


def _mem_axis(v: float) -> int:
    c = math.floor(v / MEMORY_CELL_M)
    return _MEM_OFF + (c if -_MEM_OFF < c < _MEM_OFF else (_MEM_OFF - 1 if c > 0 else 1 - _MEM_OFF))


class VisitMemory:
    """Seconds spent per cell of MEMORY_CELL_M (cells packed into int keys); a plan pays `cost_s`
    min(seconds / MEMORY_FULL_S, 1) to enter one."""

    def __init__(self, cost_s: float) -> None:
        self.cost_s = cost_s
        self._cells: dict[int, float] = {}

    def reset(self) -> None:
        self._cells.clear()

    def __len__(self) -> int:
        return len(self._cells)

    def visit(self, p: Vec3, dt_s: float) -> None:
        key = (_mem_axis(p[0]) * _MEM_SPAN + _mem_axis(p[1])) * _MEM_SPAN + _mem_axis(p[2])
        cells = self._cells
        if key not in cells and len(cells) >= MEMORY_CELLS:
            del cells[next(iter(cells))]
        cells[key] = cells.get(key, 0.0) + dt_s

    def cost(self, x: float, y: float, z: float) -> float:
        s = self._cells.get((_mem_axis(x) * _MEM_SPAN + _mem_axis(y)) * _MEM_SPAN + _mem_axis(z), -1.0)
        if s < 0.0:
            return 0.0
        return self.cost_s * (s / MEMORY_FULL_S if s < MEMORY_FULL_S else 1.0)


def _heap_push(hf: list[float], hc: list[int], hn: list[int], f: float, c: int, node: int) -> None:
    """Push (f, c, node) on the binary heap kept in three parallel lists, ordered by (f, c)."""
    hf.append(f)
    hc.append(c)
    hn.append(node)
    pos = len(hf) - 1
    while pos > 0:
        up = (pos - 1) >> 1
        uf = hf[up]
        if uf < f or (uf == f and hc[up] < c):
            break
        hf[pos], hc[pos], hn[pos] = uf, hc[up], hn[up]
        pos = up
    hf[pos], hc[pos], hn[pos] = f, c, node


def _heap_pop(hf: list[float], hc: list[int], hn: list[int]) -> int:
    """Pop the node of the smallest (f, c) from the heap of `_heap_push` (not empty)."""
    top = hn[0]
    f, c, node = hf.pop(), hc.pop(), hn.pop()
    size = len(hf)
    if size == 0:
        return top
    pos = 0
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        right = child + 1
        if right < size and (hf[right] < hf[child] or (hf[right] == hf[child] and hc[right] < hc[child])):
            child = right
        cf = hf[child]
        if f < cf or (f == cf and c < hc[child]):
            break
        hf[pos], hc[pos], hn[pos] = cf, hc[child], hn[child]
        pos = child
    hf[pos], hc[pos], hn[pos] = f, c, node
    return top


class GridSearch:
    """One weighted A* over (lattice cell, time bucket) from a `Scene`; `step(n)` does at most n units of work.

    The statics are first indexed in a spatial hash of `BUCKET` half-steps round the start (one sphere per unit
    of work), then nodes are expanded (one node per unit). The half-step occupancy is evaluated lazily, once per
    lattice point, from the few spheres of its bucket (the same arithmetic as rasterising them). Moves: the 26
    lattice neighbours at (v_xy, v_z), and waiting `wait_s` (only before the horizon). A node is legal inside the
    box and the search radius with clearance >= margin to every static sphere and to every mover at its time, and
    so is the midpoint of the move to it, and (`band_m` > 0) within band_m of the goal at its time. Cost: time,
    times (1 + k_dev min(d_goal, 10)), plus the memory's cost of the cell. Goal condition: within goal_tol of the
    goal at a plan time >= `t_clear_s` (after every predicted mover has left the goal's surroundings). `memory` is
    the visited-places memory (None: none).
    Nodes live in flat arrays indexed by their creation order (an int key per (cell, time bucket) maps to the
    index); the open set is a binary heap on three parallel lists ordered by (f, push count).
    """

    def __init__(self, scene: Scene, lim: PlannerLimits,
                 memory: VisitMemory | None = None) -> None:
        self.scene = scene
        self.lim = lim
        self.status = SearchStatus.SEARCHING
        self.expanded = 0  # nodes expanded
        self.work = 0  # units of work done (spheres indexed + nodes expanded)
        self.plan: Plan | None = None
        self._moves = _moves(lim)
        self._moves_wait = (*self._moves, (0, 0, 0, lim.wait_s, 0.0))
        self._dt_max = max(m[3] for m in self._moves_wait)
        self._memory = memory
        h = lim.grid_m
        self._h = h
        self._h2 = 0.5 * h
        self._margin = lim.margin_m
        sx, sy, sz = scene.start
        self._sx, self._sy, self._sz = sx, sy, sz
        # the half-step lattice: a = 2 i in [-na, na] (and b), c = 2 k in [c_lo, c_hi]
        n = max(1, int(lim.radius_m / h))
        self._na = 2 * n
        self._c_lo = max(-4 * n, math.ceil(2.0 * (scene.lo[2] - sz) / h))
        self._c_hi = min(4 * n, math.floor(2.0 * (scene.hi[2] - sz) / h))
        self._dim_b = 4 * n + 1
        self._dim_c = max(self._c_hi - self._c_lo + 1, 1)
        self._occ = bytearray(b"\x03") * (self._dim_b * self._dim_b * self._dim_c)  # 3: not evaluated yet
        self._nbb = self._dim_b // BUCKET + 1
        self._nbc = self._dim_c // BUCKET + 1
        self._buckets: dict[int, list[int]] = {}
        self._px: list[float] = []
        self._py: list[float] = []
        self._pz: list[float] = []
        self._pr: list[float] = []
        # the movers' tracks flattened (sample k, mover i at k * nm + i), read natively by `_near`, `_mover_clear`
        mv = scene.movers
        self._nm = len(mv.radii_m)
        self._m_dt = mv.dt_s
        self._m_samples = len(mv.tracks)
        self._m_r: list[float] = list(mv.radii_m)
        self._m_x: list[float] = []
        self._m_y: list[float] = []
        self._m_z: list[float] = []
        for centres in mv.tracks:
            for c in centres:
                self._m_x.append(c[0])
                self._m_y.append(c[1])
                self._m_z.append(c[2])
        statics = list(scene.statics)
        statics.reverse()
        self._raster: list[Sphere] = statics
        self._start_clear = min(self._static_clearance(sx, sy, sz), scene.movers.clearance_m(sx, sy, sz, 0.0))
        self._relax_m = min(lim.margin_m, max(0.0, self._start_clear - 0.05))
        self._t_clear = self._clear_time()
        # node store: key per (i, j, k, time bucket) -> index into the flat arrays
        self._span_b = 2 * n + 3
        self._span_c = (self._c_hi - self._c_lo) // 2 + 3
        self._k_off = -(self._c_lo // 2) + 1
        self._span_t = int(lim.horizon_s / lim.wait_s) + 3
        tb0 = 0 if scene.movers.radii_m else COLLAPSED
        self._index: dict[int, int] = {self._key(0, 0, 0, tb0): 0}
        self._g: list[float] = [0.0]
        self._t: list[float] = [0.0]
        self._parent: list[int] = [-1]
        self._ni: list[int] = [0]
        self._nj: list[int] = [0]
        self._nk: list[int] = [0]
        self._ntb: list[int] = [tb0]
        self._closed: list[bool] = [False]
        self._open_f: list[float] = [self._heuristic(sx, sy, sz, 0.0)]  # the open heap: (f, push count, node)
        self._open_c: list[int] = [0]
        self._open_n: list[int] = [0]
        self._count = 1
        self._best = 0
        self._best_d = self._goal_dist(sx, sy, sz, 0.0) + lim.v_xy_m_s * self._t_clear

    def _key(self, i: int, j: int, k: int, tb: int) -> int:
        n1 = self._span_b // 2
        return (((i + n1) * self._span_b + j + n1) * self._span_c + k + self._k_off) * self._span_t + tb + 1

    # ------------------------------------------------------------------ geometry
    def _static_clearance(self, x: float, y: float, z: float) -> float:
        best = _INF
        for s in self.scene.statics:
            dx, dy, dz = x - s.x, y - s.y, z - s.z
            d = math.sqrt(dx * dx + dy * dy + dz * dz) - s.r
            if d < best:
                best = d
        return best

    def _goal_at(self, t: float) -> Vec3:
        g, v = self.scene.goal, self.scene.goal_v
        tc = min(t, self.scene.goal_horizon_s)
        return g[0] + v[0] * tc, g[1] + v[1] * tc, g[2] + v[2] * tc

    def _goal_dist(self, x: float, y: float, z: float, t: float) -> float:
        gx, gy, gz = self._goal_at(t)
        return math.sqrt((x - gx) * (x - gx) + (y - gy) * (y - gy) + (z - gz) * (z - gz))

    def _heuristic(self, x: float, y: float, z: float, t: float) -> float:
        d = self._goal_dist(x, y, z, t) - self.lim.goal_tol_m
        return self.lim.weight * max(max(d, 0.0) / self.lim.v_xy_m_s, self._t_clear - t)

    def _clear_time(self) -> float:
        """The first sampled plan time after which no mover comes within reach of the goal (0: none does)."""
        mv = self.scene.movers
        reach = self.lim.goal_tol_m + self.lim.margin_m + self.lim.grid_m
        t_clear = 0.0
        radii = mv.radii_m
        for k, centres in enumerate(mv.tracks):
            t = k * mv.dt_s
            gx, gy, gz = self._goal_at(t)
            for m, c in enumerate(centres):
                dx, dy, dz = c[0] - gx, c[1] - gy, c[2] - gz
                if math.sqrt(dx * dx + dy * dy + dz * dz) < radii[m] + reach:
                    t_clear = t + mv.dt_s
        return min(t_clear, mv.end_s)

    def _near(self, x: float, y: float, z: float, t: float, reach_m: float, dt_s: float) -> list[int]:
        """`Movers.near` on the flattened tracks."""
        out: list[int] = []
        n, nm = self._m_samples, self._nm
        k = int(t / self._m_dt)
        if k >= n - 1:
            return out
        k1 = min(n - 1, int((t + dt_s) / self._m_dt) + 1)
        mx_, my_, mz_, radii = self._m_x, self._m_y, self._m_z, self._m_r
        for i in range(nm):
            ia, ib = k * nm + i, k1 * nm + i
            ax, ay, az = mx_[ia], my_[ia], mz_[ia]
            bx, by, bz = mx_[ib], my_[ib], mz_[ib]
            mx, my, mz = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
            ux, uy, uz = bx - ax, by - ay, bz - az
            half = 0.5 * math.sqrt(ux * ux + uy * uy + uz * uz)
            dx, dy, dz = x - mx, y - my, z - mz
            if math.sqrt(dx * dx + dy * dy + dz * dz) < radii[i] + reach_m + half:
                out.append(i)
        return out

    def _mover_clear(self, movers: list[int], x: float, y: float, z: float, t: float) -> float:
        """`Movers.clearance_of` on the flattened tracks."""
        u = t / self._m_dt
        k = int(u)
        if k >= self._m_samples - 1:
            return _INF
        f = u - k
        nm = self._nm
        mx_, my_, mz_, radii = self._m_x, self._m_y, self._m_z, self._m_r
        best = _INF
        for i in movers:
            ia, ib = k * nm + i, (k + 1) * nm + i
            ax, ay, az = mx_[ia], my_[ia], mz_[ia]
            dx = x - (ax + f * (mx_[ib] - ax))
            dy = y - (ay + f * (my_[ib] - ay))
            dz = z - (az + f * (mz_[ib] - az))
            c = math.sqrt(dx * dx + dy * dy + dz * dz) - radii[i]
            if c < best:
                best = c
        return best

    def _index_sphere(self, s: Sphere) -> None:
        """Put a static sphere in every bucket its reach (r + margin) overlaps on the half-step lattice."""
        h2 = self._h2
        reach = s.r + self._margin
        na, c_lo, c_hi = self._na, self._c_lo, self._c_hi
        a0 = max(-na, math.ceil((s.x - reach - self._sx) / h2))
        a1 = min(na, math.floor((s.x + reach - self._sx) / h2))
        b0 = max(-na, math.ceil((s.y - reach - self._sy) / h2))
        b1 = min(na, math.floor((s.y + reach - self._sy) / h2))
        c0 = max(c_lo, math.ceil((s.z - reach - self._sz) / h2))
        c1 = min(c_hi, math.floor((s.z + reach - self._sz) / h2))
        if a1 < a0 or b1 < b0 or c1 < c0:
            return
        m = len(self._pr)
        self._px.append(s.x)
        self._py.append(s.y)
        self._pz.append(s.z)
        self._pr.append(s.r)
        nbb, nbc, buckets = self._nbb, self._nbc, self._buckets
        for ba in range((a0 + na) // BUCKET, (a1 + na) // BUCKET + 1):
            for bb in range((b0 + na) // BUCKET, (b1 + na) // BUCKET + 1):
                for bc in range((c0 - c_lo) // BUCKET, (c1 - c_lo) // BUCKET + 1):
                    key = (ba * nbb + bb) * nbc + bc
                    row = buckets.get(key)
                    if row is None:
                        buckets[key] = [m]
                    else:
                        row.append(m)

    def _occupancy(self, a: int, b: int, c: int) -> int:
        """The half-step point's code: 2 within r + relaxed margin of a static sphere, 1 within r + margin, else 0."""
        na, c_lo = self._na, self._c_lo
        row = self._buckets.get((((a + na) // BUCKET) * self._nbb + (b + na) // BUCKET) * self._nbc
                                + (c - c_lo) // BUCKET)
        if row is None:
            return 0
        h2 = self._h2
        x, y, z = self._sx + h2 * a, self._sy + h2 * b, self._sz + h2 * c
        margin, relax = self._margin, self._relax_m
        px, py, pz, pr = self._px, self._py, self._pz, self._pr
        code = 0
        for m in row:
            dx, dy, dz = x - px[m], y - py[m], z - pz[m]
            d = math.sqrt(dx * dx + dy * dy + dz * dz) - pr[m]
            if d < margin:
                if d < relax:
                    return 2
                code = 1
        return code

    # ------------------------------------------------------------------ search
    def step(self, n: int) -> SearchStatus:
        """Do at most n units of work (never past the budget: `nodes` expansions; one sphere at least); the status
        after them."""
        if self.status is not SearchStatus.SEARCHING:
            return self.status
        budget = n
        raster = self._raster
        while raster and budget >= RASTER_WORK:
            self._index_sphere(raster.pop())
            budget -= RASTER_WORK
            self.work += RASTER_WORK
        if raster or budget <= 0:
            return self.status
        return self._expand(budget)

    def _expand(self, budget: int) -> SearchStatus:
        lim = self.lim
        h = self._h
        sx, sy, sz = self._sx, self._sy, self._sz
        na, c_lo, c_hi = self._na, self._c_lo, self._c_hi
        dim_b, dim_c = self._dim_b, self._dim_c
        lo, hi = self.scene.lo, self.scene.hi
        lo_x, lo_y, lo_z = lo
        hi_x, hi_y, hi_z = hi
        r2 = lim.radius_m * lim.radius_m
        horizon, wait_s, margin, relax = lim.horizon_s, lim.wait_s, lim.margin_m, self._relax_m
        goal_tol, k_dev, weight, v_xy = lim.goal_tol_m, lim.k_dev_1_m, lim.weight, lim.v_xy_m_s
        band = lim.band_m
        mv = self.scene.movers
        timed = len(mv.radii_m) > 0
        mover_end = mv.end_s
        occ = self._occ
        gx0, gy0, gz0 = self.scene.goal
        gvx, gvy, gvz = self.scene.goal_v
        goal_h = self.scene.goal_horizon_s
        memory = self._memory if self._memory is not None and len(self._memory) > 0 else None
        t_clear = self._t_clear
        dt_max = self._dt_max
        open_f, open_c, open_n, index = self._open_f, self._open_c, self._open_n, self._index
        g_, t_, parent_, i_, j_, k_, tb_, closed = (self._g, self._t, self._parent, self._ni, self._nj, self._nk,
                                                    self._ntb, self._closed)
        n1, span_b, span_c, k_off, span_t = self._span_b // 2, self._span_b, self._span_c, self._k_off, self._span_t
        moves, moves_wait = self._moves, self._moves_wait
        budget = min(budget, lim.nodes - self.expanded)
        while budget > 0:
            if not open_f:
                return self._finish(self._best, reached=False)
            node = _heap_pop(open_f, open_c, open_n)
            if closed[node]:
                continue
            closed[node] = True
            budget -= 1
            self.expanded += 1
            self.work += 1
            g, t, i, j, k, tb = g_[node], t_[node], i_[node], j_[node], k_[node], tb_[node]
            x, y, z = sx + i * h, sy + j * h, sz + k * h
            tc = t if t < goal_h else goal_h
            ex, ey, ez = x - gx0 - gvx * tc, y - gy0 - gvy * tc, z - gz0 - gvz * tc
            d_goal = math.sqrt(ex * ex + ey * ey + ez * ez)
            if d_goal <= goal_tol and t >= t_clear:
                return self._finish(node, reached=True)
            rest = d_goal + v_xy * (t_clear - t if t < t_clear else 0.0)  # metres to go, the wait as metres
            if rest < self._best_d:
                self._best, self._best_d = node, rest
            near: list[int] = []
            if timed and t < mover_end:
                near = self._near(x, y, z, t, margin + 1.8 * h, dt_max)
            for di, dj, dk, dt, _ in (moves if tb == COLLAPSED else moves_wait):
                ni, nj, nk = i + di, j + dj, k + dk
                a, b, c = 2 * ni, 2 * nj, 2 * nk
                if not (-na <= a <= na and -na <= b <= na and c_lo <= c <= c_hi):
                    continue
                nx, ny, nz = sx + ni * h, sy + nj * h, sz + nk * h
                if not (lo_x <= nx <= hi_x and lo_y <= ny <= hi_y and lo_z <= nz <= hi_z):
                    continue
                if (nx - sx) * (nx - sx) + (ny - sy) * (ny - sy) > r2:
                    continue
                nt = t + dt
                relaxed = nt < START_RELAX_S
                level = 2 if relaxed else 1
                cell = ((a + na) * dim_b + b + na) * dim_c + c - c_lo
                code = occ[cell]
                if code == UNKNOWN:
                    code = self._occupancy(a, b, c)
                    occ[cell] = code
                if code >= level:
                    continue
                cell = ((a - di + na) * dim_b + b - dj + na) * dim_c + c - dk - c_lo
                code = occ[cell]
                if code == UNKNOWN:
                    code = self._occupancy(a - di, b - dj, c - dk)
                    occ[cell] = code
                if code >= level:
                    continue
                ntb = int(nt / wait_s) if timed and nt < horizon else COLLAPSED
                nkey = (((ni + n1) * span_b + nj + n1) * span_c + nk + k_off) * span_t + ntb + 1
                old = index.get(nkey, -1)
                if old >= 0 and closed[old]:
                    continue
                if near:
                    need = relax if relaxed else margin
                    if self._mover_clear(near, nx, ny, nz, nt) < need:
                        continue
                    if self._mover_clear(near, 0.5 * (x + nx), 0.5 * (y + ny), 0.5 * (z + nz), t + 0.5 * dt) < need:
                        continue
                tc = nt if nt < goal_h else goal_h
                ex, ey, ez = nx - gx0 - gvx * tc, ny - gy0 - gvy * tc, nz - gz0 - gvz * tc
                dn = math.sqrt(ex * ex + ey * ey + ez * ez)
                if band > 0.0 and dn > band:
                    continue
                cost = dt * (1.0 + k_dev * (dn if dn < 10.0 else 10.0)) if k_dev > 0.0 else dt
                if memory is not None:
                    cost += memory.cost(nx, ny, nz)
                ng = g + cost
                if old >= 0:
                    if g_[old] <= ng:
                        continue
                    g_[old], t_[old], parent_[old] = ng, nt, node
                    target = old
                else:
                    target = len(g_)
                    index[nkey] = target
                    g_.append(ng)
                    t_.append(nt)
                    parent_.append(node)
                    i_.append(ni)
                    j_.append(nj)
                    k_.append(nk)
                    tb_.append(ntb)
                    closed.append(False)
                self._count += 1
                hn = (dn - goal_tol if dn > goal_tol else 0.0) / v_xy
                if t_clear - nt > hn:
                    hn = t_clear - nt
                _heap_push(open_f, open_c, open_n, ng + weight * hn, self._count, target)
        if self.expanded >= lim.nodes:
            return self._finish(self._best, reached=False)
        return self.status

    def _finish(self, node: int, *, reached: bool) -> SearchStatus:
        h = self._h
        sx, sy, sz = self._sx, self._sy, self._sz
        pts: list[tuple[float, float, float, float]] = []
        while node >= 0:
            pts.append((self._t[node], sx + self._ni[node] * h, sy + self._nj[node] * h, sz + self._nk[node] * h))
            node = self._parent[node]
        pts.reverse()
        if len(pts) < 2 and not reached:
            self.status = SearchStatus.FAILED
            self.plan = None
            return self.status
        self.plan = Plan(tuple(pts), reached)
        self.status = SearchStatus.FOUND if reached else SearchStatus.PARTIAL
        return self.status
