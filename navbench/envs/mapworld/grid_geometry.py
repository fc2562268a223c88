"""Exact 2-D geometry against the blocked cells of an occupancy grid: range-sensor rays, a disc
swept along a step, and the clearance of a point, vectorised over many robots.

A cell ``(row, col)`` is the closed square ``[ox + col r, ox + (col + 1) r] x [oy + row r,
oy + (row + 1) r]`` (``r`` the resolution, row 0 at the bottom, as
:class:`~navbench.envs.mapworld.occupancy.OccupancyMap` stores it). A cell is *blocked*
where the map is not free (occupied or unknown: unknown space is not drivable), and everything
outside the grid is blocked too. Touching counts: a ray that grazes a blocked corner hits it
there, and a disc touches a cell when its distance to the square is its radius.

* :meth:`GridObstacles.cast_rays` walks each ray cell by cell (Amanatides and Woo's traversal;
  where it passes exactly through a corner, all three cells beyond are tested).
* :meth:`GridObstacles.swept_contact` intersects the step with each nearby blocked square
  grown by the disc's radius (two rectangles and four corner circles: the square's Minkowski
  sum with the disc).
* :meth:`GridObstacles.clearance` is the distance from a point to the nearest blocked square.

Lengths are in metres, directions unit vectors ``(dx, dy)``; arrays of shape ``(B,)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs.geometry import ray_circle_entry
from navbench.envs.mapworld import grid_kernels

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class GridObstacles:
    """The blocked cells of one grid (``blocked[row, col]``, row 0 at the bottom) of cells of
    ``resolution`` metres whose corner ``(0, 0)`` lies at ``origin`` ``(x, y)``."""

    def __init__(self, blocked: NDArray[np.bool_], resolution: float, origin: tuple[float, float]):
        if resolution <= 0:
            raise ValueError(f"resolution: must be > 0, got {resolution}")
        self.rows, self.cols = blocked.shape
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        # one ring of blocked cells around the grid: outside is blocked, indices stay in range
        self.padded = np.ones((self.rows + 2, self.cols + 2), dtype=bool)
        self.padded[1:-1, 1:-1] = blocked
        self.centre_distance = _centre_distance(self.padded, self.resolution)

    def is_blocked(self, row: IntArray, col: IntArray) -> NDArray[np.bool_]:
        """Whether cells ``(row, col)`` are blocked (any index outside the grid is)."""
        r = np.clip(row + 1, 0, self.rows + 1)
        c = np.clip(col + 1, 0, self.cols + 1)
        return self.padded[r, c]

    def cell_of(self, x: FloatArray, y: FloatArray) -> tuple[IntArray, IntArray]:
        """The cell ``(row, col)`` holding each point (the lower and left edges belong to it)."""
        col = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(np.int64)
        return row, col

    def cast_rays(
        self, px: FloatArray, py: FloatArray, dx: FloatArray, dy: FloatArray, max_range: float
    ) -> FloatArray:
        """Distance (m) from each ``(px, py)`` along ``(dx, dy)`` to the first blocked cell,
        at most ``max_range`` (0 where the point lies in or on a blocked cell); arrays of one
        shape (or broadcastable to ``dx``'s)."""
        if not grid_kernels.AVAILABLE:
            return self.cast_rays_numpy(px, py, dx, dy, max_range)
        shape = np.broadcast_shapes(np.shape(px), np.shape(py), np.shape(dx), np.shape(dy))
        flat = [grid_kernels.flat(a, shape) for a in (px, py, dx, dy)]
        out = np.empty(flat[0].size)
        ox, oy = self.origin
        grid_kernels.use_threads(shape[0] if shape else 1)  # robots, each with its rays
        grid_kernels.cast_rays(self.padded, self.resolution, ox, oy, *flat, float(max_range), out)
        return out.reshape(shape)

    def cast_fans(
        self, px: FloatArray, py: FloatArray, dx: FloatArray, dy: FloatArray, max_range: float
    ) -> FloatArray:
        """:meth:`cast_rays` for ``(B, R)`` fans of rays from ``(B,)`` origins: ``out[i, j]``
        along ``(dx[i, j], dy[i, j])`` from ``(px[i], py[i])``."""
        if not grid_kernels.AVAILABLE:
            xs, ys = (np.broadcast_to(np.asarray(a)[:, None], np.shape(dx)) for a in (px, py))
            return self.cast_rays_numpy(xs, ys, dx, dy, max_range)
        out = np.empty(np.shape(dx))
        ox, oy = self.origin
        points = [np.ascontiguousarray(a, dtype=np.float64) for a in (px, py, dx, dy)]
        grid_kernels.use_threads(len(px))
        grid_kernels.cast_fans(self.padded, self.resolution, ox, oy, *points, max_range, out)
        return out

    def cast_rays_numpy(
        self, px: FloatArray, py: FloatArray, dx: FloatArray, dy: FloatArray, max_range: float
    ) -> FloatArray:
        """:meth:`cast_rays` in numpy, every ray cell by cell as whole-array passes: the
        reference the compiled kernel equals, and the fallback without numba."""
        res = self.resolution
        u = (np.asarray(px, dtype=np.float64) - self.origin[0]) / res
        v = (np.asarray(py, dtype=np.float64) - self.origin[1]) / res
        col, row = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
        sx, sy = np.sign(dx).astype(np.int64), np.sign(dy).astype(np.int64)
        with np.errstate(divide="ignore", invalid="ignore"):
            step_x = np.where(sx != 0, res / np.abs(dx), np.inf)
            step_y = np.where(sy != 0, res / np.abs(dy), np.inf)
            next_x = np.where(sx > 0, col + 1 - u, u - col) * step_x
            next_y = np.where(sy > 0, row + 1 - v, v - row) * step_y
        next_x = np.where(sx != 0, next_x, np.inf)
        next_y = np.where(sy != 0, next_y, np.inf)
        hit = np.where(self._touches(u, v, row, col), 0.0, np.inf)
        done = hit == 0.0
        for _ in range(2 * math.ceil(max_range / res) + 4):  # cells a ray of max_range crosses
            if done.all():
                break
            t = np.minimum(next_x, next_y)
            across_x, across_y = next_x <= t, next_y <= t  # both: through a corner
            touched = (across_x & self.is_blocked(row, col + sx)) | (
                across_y & self.is_blocked(row + sy, col)
            )
            touched |= across_x & across_y & self.is_blocked(row + sy, col + sx)
            new = ~done & touched & (t <= max_range)
            hit[new] = t[new]
            done |= new | (t > max_range)
            col = col + sx * across_x
            row = row + sy * across_y
            next_x = np.where(across_x, next_x + step_x, next_x)
            next_y = np.where(across_y, next_y + step_y, next_y)
        return np.minimum(hit, max_range)

    def _touches(self, u: FloatArray, v: FloatArray, row: IntArray, col: IntArray) -> Any:
        """Whether points at grid coordinates ``(u, v)`` (cell ``(row, col)``) lie in or on a
        blocked cell: on a cell edge, the cell on its other side counts too."""
        on_u, on_v = u == col, v == row  # on the left / lower edge of their cell
        touched = self.is_blocked(row, col)
        touched |= on_u & self.is_blocked(row, col - 1)
        touched |= on_v & self.is_blocked(row - 1, col)
        return touched | (on_u & on_v & self.is_blocked(row - 1, col - 1))

    def _window(
        self, x_lo: FloatArray, y_lo: FloatArray, span: float
    ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """For each point, the lower-left corners ``(B, K*K)`` of the K x K cells from the one
        below and left of the cell of ``(x_lo, y_lo)`` to past ``span`` metres up and right of
        it, and which of them are blocked."""
        k = math.ceil(span / self.resolution) + 3
        row0, col0 = self.cell_of(x_lo, y_lo)
        offsets = np.arange(-1, k - 1)  # from one cell before: a cell whose edge is x_lo counts
        rows = (row0[:, None] + offsets[None, :])[:, :, None]
        cols = (col0[:, None] + offsets[None, :])[:, None, :]
        rows, cols = np.broadcast_arrays(rows, cols)
        blocked = self.is_blocked(rows, cols).reshape(len(row0), -1)
        x0 = self.origin[0] + cols.reshape(len(row0), -1) * self.resolution
        y0 = self.origin[1] + rows.reshape(len(row0), -1) * self.resolution
        return x0, y0, blocked

    def swept_contact(
        self,
        px: FloatArray,
        py: FloatArray,
        ux: FloatArray,
        uy: FloatArray,
        length: FloatArray,
        disc_radius: float,
        max_length: float,
    ) -> FloatArray:
        """Distance (m) a disc of ``disc_radius`` travels from ``(px, py)`` along ``(ux, uy)``
        before touching a blocked cell (0 if it touches one already); ``inf`` if it covers
        ``length`` (at most ``max_length``) without contact (1-D arrays)."""
        if not grid_kernels.AVAILABLE:
            return self.swept_contact_numpy(px, py, ux, uy, length, disc_radius, max_length)
        shape = (len(px),)
        flat = [grid_kernels.flat(a, shape) for a in (px, py, ux, uy, length)]
        out = np.empty(shape)
        ox, oy = self.origin
        r, longest = float(disc_radius), float(max_length)
        grid_kernels.use_threads(len(out))
        grid_kernels.swept_contact(self.padded, self.resolution, ox, oy, *flat, r, longest, out)
        return out

    def swept_contact_numpy(
        self,
        px: FloatArray,
        py: FloatArray,
        ux: FloatArray,
        uy: FloatArray,
        length: FloatArray,
        disc_radius: float,
        max_length: float,
    ) -> FloatArray:
        """:meth:`swept_contact` in numpy (the reference, and the fallback without numba)."""
        px, py = np.asarray(px, dtype=np.float64), np.asarray(py, dtype=np.float64)
        x_lo = np.minimum(px, px + ux * length) - disc_radius
        y_lo = np.minimum(py, py + uy * length) - disc_radius
        x0, y0, blocked = self._window(x_lo, y_lo, max_length + 2.0 * disc_radius)
        res, r = self.resolution, disc_radius
        p = (px[:, None], py[:, None], np.asarray(ux)[:, None], np.asarray(uy)[:, None])
        t = np.minimum(
            _ray_box_entry(*p, x0 - r, y0, x0 + res + r, y0 + res),
            _ray_box_entry(*p, x0, y0 - r, x0 + res, y0 + res + r),
        )
        for cx, cy in ((x0, y0), (x0 + res, y0), (x0, y0 + res), (x0 + res, y0 + res)):
            t = np.minimum(t, ray_circle_entry(*p, cx, cy, r))
        t = np.where(blocked, t, np.inf).min(axis=-1)
        return np.where(t <= length, t, np.inf)

    def clearance(self, px: FloatArray, py: FloatArray, cap: float) -> FloatArray:
        """Distance (m) from each point to the nearest blocked square, at most ``cap`` (0 in or
        on one; 1-D arrays)."""
        if not grid_kernels.AVAILABLE:
            return self.clearance_numpy(px, py, cap)
        shape = (len(px),)
        out = np.empty(shape)
        x, y = grid_kernels.flat(px, shape), grid_kernels.flat(py, shape)
        ox, oy = self.origin
        grid_kernels.use_threads(len(out))
        grid_kernels.clearance(
            self.padded, self.centre_distance, self.resolution, ox, oy, x, y, float(cap), out
        )
        return out

    def clearance_numpy(self, px: FloatArray, py: FloatArray, cap: float) -> FloatArray:
        """:meth:`clearance` in numpy (the reference, and the fallback without numba)."""
        px, py = np.asarray(px, dtype=np.float64), np.asarray(py, dtype=np.float64)
        x0, y0, blocked = self._window(px - cap, py - cap, 2.0 * cap)
        ex = np.maximum(np.maximum(x0 - px[:, None], px[:, None] - (x0 + self.resolution)), 0.0)
        ey = np.maximum(np.maximum(y0 - py[:, None], py[:, None] - (y0 + self.resolution)), 0.0)
        d = np.where(blocked, np.sqrt(ex * ex + ey * ey), np.inf).min(axis=-1)
        return np.minimum(d, cap)


def _centre_distance(padded: NDArray[np.bool_], resolution: float) -> FloatArray:
    """Each padded cell centre's distance (m) to the nearest blocked cell centre (0 on a blocked
    cell): the bound with which the clearance kernel narrows its search."""
    from scipy import ndimage

    return np.asarray(ndimage.distance_transform_edt(~padded), dtype=np.float64) * resolution


def _ray_box_entry(ox: Any, oy: Any, dx: Any, dy: Any, x0: Any, y0: Any, x1: Any, y1: Any) -> Any:
    """Distance (m) along ``(dx, dy)`` from ``(ox, oy)`` to the closed box ``[x0, x1] x [y0,
    y1]``: 0 from inside or on it, ``inf`` where the ray (t >= 0) misses it."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tx0, tx1 = (x0 - ox) / dx, (x1 - ox) / dx
        ty0, ty1 = (y0 - oy) / dy, (y1 - oy) / dy
    inside_x = (ox >= x0) & (ox <= x1)
    inside_y = (oy >= y0) & (oy <= y1)
    lo_x = np.where(dx == 0, np.where(inside_x, -np.inf, np.inf), np.minimum(tx0, tx1))
    hi_x = np.where(dx == 0, np.where(inside_x, np.inf, -np.inf), np.maximum(tx0, tx1))
    lo_y = np.where(dy == 0, np.where(inside_y, -np.inf, np.inf), np.minimum(ty0, ty1))
    hi_y = np.where(dy == 0, np.where(inside_y, np.inf, -np.inf), np.maximum(ty0, ty1))
    enter, leave = np.maximum(lo_x, lo_y), np.minimum(hi_x, hi_y)
    return np.where((enter <= leave) & (leave >= 0), np.maximum(enter, 0.0), np.inf)
