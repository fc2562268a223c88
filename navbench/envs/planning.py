"""Shortest paths on a grid of free cells: Dijkstra on the 8-connected cells, then string
pulling (a corner is dropped when the straight segment past it stays in free space).

The oracle baseline follows these plans and SPL divides by their length. A world gives the
grid: IndoorNav's room rasterises its cylinders (:func:`navbench.agents.baselines.oracle.
free_cells`), a map world uses its map's cells (:meth:`~navbench.envs.mapworld.scenarios.
MapRoom.free_space`). Lengths are exact up to the grid's resolution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Plan:
    """A planned path: ``waypoints`` ``(K, 2)`` from start to goal (m), its length (m); None
    waypoints when the goal cannot be reached."""

    waypoints: FloatArray | None
    length_m: float

    @property
    def solvable(self) -> bool:
        """Whether a collision-free path exists (at the planning margin)."""
        return self.waypoints is not None


def _nearest_free(free: NDArray[np.bool_], xs: FloatArray, ys: FloatArray, p: FloatArray) -> int:
    """Flat index of the free cell nearest to point ``p`` (-1 if there is none)."""
    fi, fj = np.nonzero(free)
    if fi.size == 0:
        return -1
    d = (xs[fi] - p[0]) ** 2 + (ys[fj] - p[1]) ** 2
    k = int(np.argmin(d))
    return int(fi[k] * ys.size + fj[k])


def _segment_free(
    free: NDArray[np.bool_],
    xs: FloatArray,
    ys: FloatArray,
    a: FloatArray,
    b: FloatArray,
    resolution: float,
) -> bool:
    """Whether the straight segment a-b stays in free cells (sampled at half a cell)."""
    n = max(2, int(np.hypot(*(b - a)) / (resolution / 2)) + 2)
    t = np.linspace(0.0, 1.0, n)
    px = a[0] + t * (b[0] - a[0])
    py = a[1] + t * (b[1] - a[1])
    x0, y0 = xs[0] - resolution / 2, ys[0] - resolution / 2  # the grid's lower-left corner
    i = np.clip(np.round((px - x0) / resolution - 0.5).astype(int), 0, xs.size - 1)
    j = np.clip(np.round((py - y0) / resolution - 0.5).astype(int), 0, ys.size - 1)
    return bool(free[i, j].all())


def grid_graph(free: NDArray[np.bool_], resolution: float) -> Any:
    """The 8-connected graph of the ``free`` cells (a scipy CSR matrix, edge weights in m); a
    diagonal step may not squeeze between two blocked cells."""
    from scipy.sparse import coo_matrix

    nx, ny = free.shape
    index = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, weights = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        si, sj = slice(0, nx - di), slice(max(0, -dj), ny - max(0, dj))
        ti, tj = slice(di, nx), slice(max(0, dj), ny - max(0, -dj))
        both = free[si, sj] & free[ti, tj]
        if di and dj:  # a diagonal step may not squeeze between two blocked cells
            both &= free[ti, sj] & free[si, tj]
        rows.append(index[si, sj][both])
        cols.append(index[ti, tj][both])
        weights.append(np.full(int(both.sum()), resolution * math.hypot(di, dj)))
    return coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(nx * ny, nx * ny),
    ).tocsr()


def plan_on_grid(
    free: NDArray[np.bool_],
    xs: FloatArray,
    ys: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    resolution: float,
    graph: Any = None,
) -> Plan:
    """The shortest path (m) from ``start`` to ``goal`` through the ``free`` cells (centres
    ``xs[i], ys[j]``, ``resolution`` apart; ``graph``: :func:`grid_graph` of them, built if
    not given), string-pulled; ``Plan(None, inf)`` when there is none."""
    from scipy.sparse.csgraph import dijkstra

    ny = free.shape[1]
    graph = grid_graph(free, resolution) if graph is None else graph
    source = _nearest_free(free, xs, ys, np.asarray(start, dtype=float))
    target = _nearest_free(free, xs, ys, np.asarray(goal, dtype=float))
    if source < 0 or target < 0:
        return Plan(None, math.inf)
    dist, pred = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
    if not np.isfinite(dist[target]):
        return Plan(None, math.inf)
    cells = [target]
    while cells[-1] != source:
        cells.append(int(pred[cells[-1]]))
    cells.reverse()
    ci, cj = np.divmod(np.asarray(cells), ny)
    points = np.stack([xs[ci], ys[cj]], axis=1)
    points = np.vstack(
        [np.asarray(start, dtype=float), points[1:-1], np.asarray(goal, dtype=float)]
    )
    # string pulling: keep a corner only where the shortcut past it would leave free space
    kept = [points[0]]
    k = 0
    while k < len(points) - 1:
        far = len(points) - 1
        while far > k + 1 and not _segment_free(free, xs, ys, points[k], points[far], resolution):
            far -= 1
        kept.append(points[far])
        k = far
    waypoints = np.asarray(kept)
    length = float(np.hypot(*np.diff(waypoints, axis=0).T).sum())
    return Plan(waypoints, length)
