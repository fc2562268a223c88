"""The lattice room's static world as three queries: its cylinders and its walls together.

Each query is answered by one compiled kernel of :mod:`~navbench.envs.cell_kernels` when the
cells run compiled, else by the numpy composition written out here (the reference): the cells'
cylinder query, then the arena box. Both give the same numbers (within the sensor's range for
the readings; tests on thousands of random poses). Lengths in metres; ``size`` is the arena's
``(width, height)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from navbench.envs import cell_kernels
from navbench.envs.geometry import FloatArray, ObstacleCells, ray_box_exit

IntArray = NDArray[np.int64]


def _compiled(cells: ObstacleCells) -> bool:
    return cells.compiled and cell_kernels.AVAILABLE


def _flat(*arrays: FloatArray) -> list[FloatArray]:
    return [np.ascontiguousarray(a, dtype=np.float64) for a in arrays]


def readings(
    cells: ObstacleCells,
    size: tuple[float, float],
    robots: IntArray,
    x: FloatArray,
    y: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    max_range: float,
) -> FloatArray:
    """Range (m) along each ray ``(B, R)`` from robot ``robots[i]``'s position ``(x[i], y[i])``
    along the unit directions ``(dx[i, j], dy[i, j])`` to the nearest cylinder or wall (may
    exceed ``max_range`` where nothing is within it)."""
    width, height = size
    if _compiled(cells):
        out = np.empty(np.shape(dx))
        cell_kernels.use_threads(len(robots))
        args = cell_kernels.kernel_args(cells, max_range)
        owners = np.ascontiguousarray(robots, dtype=np.int64)
        cell_kernels.cast_fans(*args, owners, *_flat(x, y, dx, dy), 0.0, width, 0.0, height, out)
        return out
    xs, ys = x[:, None], y[:, None]
    to_cylinder = cells.cast_rays(robots[:, None], xs, ys, dx, dy, max_range)
    return np.minimum(to_cylinder, ray_box_exit(xs, ys, dx, dy, 0.0, width, 0.0, height))


def contact(
    cells: ObstacleCells,
    size: tuple[float, float],
    robots: IntArray,
    px: FloatArray,
    py: FloatArray,
    ux: FloatArray,
    uy: FloatArray,
    length: FloatArray,
    radius: float,
    max_length: float,
) -> FloatArray:
    """Distance (m) a disc of ``radius`` in robot ``robots[i]``'s world travels from
    ``(px, py)`` along the unit vector ``(ux, uy)`` before touching a cylinder or a wall
    (``inf``: no cylinder within ``length``, itself at most ``max_length``, and no wall)."""
    width, height = size
    r = radius
    if _compiled(cells):
        out = np.empty(len(px))
        cell_kernels.use_threads(len(px))
        owners = np.ascontiguousarray(robots, dtype=np.int64)
        steps = _flat(px, py, ux, uy, length)
        box = (r, width - r, r, height - r)
        args = (*cell_kernels.clearance_args(cells), owners, *steps, r, max_length, *box)
        cell_kernels.swept_contact_in_box(*args, out)
        return out
    return np.minimum(
        cells.swept_contact(robots, px, py, ux, uy, length, r, max_length),
        ray_box_exit(px, py, ux, uy, r, width - r, r, height - r),
    )


def clearance(
    cells: ObstacleCells,
    size: tuple[float, float],
    robots: IntArray,
    x: FloatArray,
    y: FloatArray,
    cap: float,
) -> FloatArray:
    """Distance (m) from each point of robot ``robots[i]``'s world to the nearest cylinder or
    wall surface (exact up to ``cap``, at most about ``cap`` beyond)."""
    width, height = size
    if _compiled(cells):
        out = np.empty(len(x))
        cell_kernels.use_threads(len(x))
        owners = np.ascontiguousarray(robots, dtype=np.int64)
        args = (*cell_kernels.clearance_args(cells), owners, *_flat(x, y), cap, width, height)
        cell_kernels.clearance_in_box(*args, out)
        return out
    to_cylinders = cells.clearance(robots, x, y, cap)
    to_walls = np.minimum(np.minimum(x, width - x), np.minimum(y, height - y))
    return np.minimum(to_cylinders, to_walls)
