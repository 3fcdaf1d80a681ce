"""The many-obstacle path: `ObstacleArrays` (obstacles packed once per world) and `ArrayScan`, which culls
and selects rows with numpy and evaluates the selected ones with the field's own scalar `contribution`.

Packing 1,000 `Obstacle` objects costs several updates (~0.4 ms in CPython): build `ObstacleArrays` once
per received world, or straight from the wire lists (`ArrayScan.packed` caches the last sequence's packing).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from fc.avoidance.config import ApfConfig
from fc.avoidance.fields import Field, ScanResult, vecdot
from fc.avoidance.sidestep import Sidestep
from fc.contracts.types import Obstacle


class ObstacleArrays:
    """Obstacles packed for the numpy path: `data` rows x, y, z [m], vx, vy, vz [m/s] NED, radius [m].

    Rows with a non-finite position or radius are dropped; non-finite velocities become 0.
    """

    __slots__ = ("data", "ids")

    def __init__(self, ids: Sequence[str], data: np.ndarray) -> None:
        data = np.array(data, dtype=float, copy=True).reshape(7, -1)
        if len(ids) != data.shape[1]:
            raise ValueError(f"{len(ids)} ids for {data.shape[1]} obstacles")
        ok = np.isfinite(data[0]) & np.isfinite(data[1]) & np.isfinite(data[2]) & np.isfinite(data[6])
        ids_t = tuple(ids)
        if not ok.all():
            data = data[:, ok]
            ids_t = tuple(i for i, keep in zip(ids_t, ok.tolist()) if keep)
        data[3:6][~np.isfinite(data[3:6])] = 0.0
        data = np.ascontiguousarray(data)
        data.setflags(write=False)
        self.ids: tuple[str, ...] = ids_t
        self.data: np.ndarray = data

    @classmethod
    def from_obstacles(cls, obstacles: Sequence[Obstacle]) -> ObstacleArrays:
        """Pack a sequence of `Obstacle` (O(N) Python work: do it once per world, not per update)."""
        n = len(obstacles)
        chain = itertools.chain.from_iterable
        data = np.empty((7, n))
        data[0:3] = np.fromiter(chain([o.p_ned_m for o in obstacles]), dtype=float, count=3 * n).reshape(n, 3).T
        data[3:6] = np.fromiter(chain([o.v_ned_m_s for o in obstacles]), dtype=float, count=3 * n).reshape(n, 3).T
        data[6] = np.fromiter([o.radius_m for o in obstacles], dtype=float, count=n)
        return cls([o.id for o in obstacles], data)

    def __len__(self) -> int:
        return len(self.ids)


class _ArrayCache:
    """What the scan keeps per `ObstacleArrays` (by identity): views, r + r_uav, largest radius and
    speed, and preallocated scratch buffers (so an update allocates only on the few rows near the vehicle)."""

    __slots__ = ("arr", "buf", "c2_max", "cull", "d2", "m2p", "n", "pcol", "pos", "rows", "rr", "rr_max", "vob_max")

    def __init__(self, arr: ObstacleArrays, r_uav_m: float) -> None:
        self.arr = arr
        data = arr.data
        self.n = n = data.shape[1]
        self.pos = data[0:3]
        self.rr = rr = data[6] + r_uav_m
        self.rr_max = float(rr.max()) if n else 0.0
        self.vob_max = float(np.sqrt((data[3:6] * data[3:6]).sum(axis=0)).max()) if n else 0.0
        self.buf = np.empty((3, n))
        self.d2 = np.empty(n)
        self.pcol = np.empty((6, 1))  # p, v as a column
        c2 = (data[0:3] * data[0:3]).sum(axis=0)  # |c|^2 per row, for the cull
        self.c2_max = float(c2.max()) if n else 0.0
        # the cull's matrix: x, y, z, |c|^2 (with m2p = (-2p, 1): |c|^2 - 2 p.c in one product)
        self.cull = np.ascontiguousarray(np.vstack((data[0:3], c2)))
        self.m2p = np.ones(4)
        # the data rows, r + r_uav and the row index (exact as a float), taken together for the near rows
        self.rows = np.ascontiguousarray(np.vstack((data, rr, np.arange(n, dtype=float))))


class ArrayScan:
    """The field over `ObstacleArrays`: the same result as the field's float scan, in O(N) numpy work.

    1. squared distances of all rows in preallocated buffers against one radius R (the largest reach of any
       term: field, prediction, sidestep, brake; from the cached largest radius and speed);
    2. on the few rows inside R, the field's exact (conservative by 1e-6) activity tests (`Field.select`);
    3. the field's scalar `contribution` on the selected rows (the same float operations as its float scan).
    The clearance minimum is taken on the rows inside R when that is provably the global one. The rows
    inside R go to the sidestep, which takes its threats from them once the command is known.
    """

    __slots__ = ("_cache", "_cfg", "_field", "_packed", "_sidestep")

    def __init__(self, cfg: ApfConfig, field: Field, sidestep: Sidestep | None) -> None:
        self._cfg = cfg
        self._field = field
        self._sidestep = sidestep
        self._cache: _ArrayCache | None = None
        self._packed: tuple[object, ObstacleArrays] | None = None

    def reset(self) -> None:
        """Forget the cached packing of the last sequence."""
        self._packed = None

    def packed(self, obstacles: Sequence[Obstacle]) -> ObstacleArrays:
        """`ObstacleArrays` of `obstacles`, cached for the last sequence object seen (by identity)."""
        packed = self._packed
        if packed is not None and packed[0] is obstacles:
            return packed[1]
        arr = ObstacleArrays.from_obstacles(obstacles)
        self._packed = (obstacles, arr)
        return arr

    def scan(self, arr: ObstacleArrays, px: float, py: float, pz: float, vx: float, vy: float, vz: float,
             ux: float, uy: float, uz: float) -> ScanResult:
        """Unweighted repulsion sum [m/s], smallest clearance [m] and obstacles within rho_0 of `arr`."""
        c = self._cfg
        cache = self._cache
        if cache is None or cache.arr is not arr:
            cache = self._cache = _ArrayCache(arr, c.r_uav_m)
        n = cache.n
        if n == 0:
            return 0.0, 0.0, 0.0, math.inf, 0
        field, sidestep = self._field, self._sidestep
        # the cull: q = |c|^2 - 2 p.c = |p - c|^2 - |p|^2 from one matrix product and the cached |c|^2
        # (cancellation is covered by a slack; the near rows then get exact distances)
        m2p = cache.m2p
        m2p[0], m2p[1], m2p[2] = -2.0 * px, -2.0 * py, -2.0 * pz
        q = cache.d2
        np.dot(m2p, cache.cull, out=q)
        p2 = px * px + py * py + pz * pz
        s_max = math.sqrt(vx * vx + vy * vy + vz * vz) + cache.vob_max
        r_max = field.cull_radius_m(s_max)
        if sidestep is not None:
            r_max = max(r_max, sidestep.cull_radius_m(s_max, cache.vob_max))
        r_out = r_max + cache.rr_max + 1e-6
        slack = 1e-9 * (p2 + cache.c2_max) + 1e-6
        near = (q < np.array(r_out * r_out - p2 + slack)).nonzero()[0]
        k = near.size
        if k == 0:
            return 0.0, 0.0, 0.0, self._min_rho_all(cache, px, py, pz), 0
        rows = cache.rows.take(near, axis=1)  # data rows, r + r_uav, index
        pcol = cache.pcol
        pcol[0, 0] = px
        pcol[1, 0] = py
        pcol[2, 0] = pz
        pcol[3, 0] = vx
        pcol[4, 0] = vy
        pcol[5, 0] = vz
        dpw = (pcol - rows[0:6]).reshape(2, 3, k)  # p - c, v - v_ob
        gram = vecdot(dpw[:, None], dpw[None, :], axis=2)  # (dp.dp, dp.w), (w.dp, w.w)
        rr = rows[7]
        rho = np.sqrt(gram[0, 0])
        rho -= rr
        min_rho = min(rho.tolist())
        if not min_rho <= r_out - cache.rr_max:  # a row outside R might be closer (to its surface)
            min_rho = self._min_rho_all(cache, px, py, pz)
        ids = arr.ids
        sel, line_rho = field.select(rho, dpw, gram, rr)
        if sidestep is not None and line_rho is not None:
            sidestep.defer_rows(rows, rho, line_rho, ids)
        # every obstacle within rho_0 is selected (rho < reach), so n_active is counted on the selection
        if sel.size == 0:
            return 0.0, 0.0, 0.0, min_rho, 0
        contrib = field.contribution
        r_uav, rho_0 = c.r_uav_m, c.rho_0_m
        fx = fy = fz = 0.0
        n_active = 0
        for cx, cy, cz, ovx, ovy, ovz, r, _, i in rows.take(sel, axis=1).T.tolist():
            a, b, e = px - cx, py - cy, pz - cz
            di = math.sqrt(a * a + b * b + e * e)
            rri = r + r_uav
            if di - rri < rho_0:
                n_active += 1
            w1, w2, w3 = vx - ovx, vy - ovy, vz - ovz
            v2 = w1 * w1 + w2 * w2 + w3 * w3
            if not v2 < math.inf:  # as the float scan (unreachable: packing zeroes bad velocities)
                w1, w2, w3 = vx, vy, vz
                v2 = vx * vx + vy * vy + vz * vz
            gx, gy, gz = contrib(ids[int(i)], a, b, e, di, di - rri, rri, w1, w2, w3, v2, ux, uy, uz)
            fx += gx
            fy += gy
            fz += gz
        return fx, fy, fz, min_rho, n_active

    @staticmethod
    def _min_rho_all(cache: _ArrayCache, px: float, py: float, pz: float) -> float:
        """min(|p - c| - r - r_uav) over every row (exact differences, in the cache's buffers)."""
        pcol, buf, d2 = cache.pcol[0:3], cache.buf, cache.d2
        pcol[0, 0] = px
        pcol[1, 0] = py
        pcol[2, 0] = pz
        np.subtract(cache.pos, pcol, out=buf)
        np.multiply(buf, buf, out=buf)
        np.add(buf[0], buf[1], out=d2)
        d2 += buf[2]
        np.sqrt(d2, out=d2)
        d2 -= cache.rr
        return float(d2.min())
