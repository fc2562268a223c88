"""Vectorised 2-D geometry of IndoorNav: rays, swept discs, circles and the arena box.

Everything here is plain numpy on float64 arrays that broadcast against each other. Lengths are
in metres, directions are unit vectors ``(dx, dy)``. Two primitives cover the whole simulator:

* :func:`ray_circle_entry` -- how far a point can travel along a direction before it is within a
  given radius of a circle centre. With the obstacle radius it is a range-sensor ray hitting a
  cylinder; with ``obstacle_radius + robot_radius`` it is the robot's disc, swept along its step,
  touching a cylinder; with the goal tolerance it is the step entering the goal zone.
* :func:`ray_box_exit` -- how far a point inside an axis-aligned box can travel before leaving
  it. The arena box gives a sensor ray's wall reading; the box shrunk by the robot radius gives
  the swept disc's wall contact.

:class:`ObstacleCells` buckets each robot's cylinders into the cells of a uniform grid (by
default one cell per lattice site, so a lattice cylinder lives in exactly one cell) so that a ray
only tests the cylinders of the cells it crosses and a step only those of the cells it sweeps.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs import cell_kernels, cell_rays

FloatArray = NDArray[np.float64]

#: Coordinate of the empty-slot sentinel: a cylinder this far away is never hit within range.
EMPTY_SLOT = 1.0e6


def clamp(x: Any, low: Any, high: Any) -> Any:
    """``np.clip`` without its Python-level overhead (two ufunc calls)."""
    return np.minimum(np.maximum(x, low), high)


def ray_circle_entry(
    ox: FloatArray | float,
    oy: FloatArray | float,
    dx: FloatArray | float,
    dy: FloatArray | float,
    cx: FloatArray | float,
    cy: FloatArray | float,
    radius: float,
) -> FloatArray:
    """Distance (m) along the unit direction ``(dx, dy)`` from ``(ox, oy)`` to the first point
    within ``radius`` of ``(cx, cy)``.

    Returns 0 where the origin is already within ``radius``, ``inf`` where the ray (t >= 0)
    never comes that close. A tangent ray returns the distance to the tangent point.
    """
    ocx = np.subtract(cx, ox)
    ocy = np.subtract(cy, oy)
    b = ocx * dx + ocy * dy  # projection of the centre on the ray
    c = ocx * ocx + ocy * ocy - radius * radius  # > 0 when the origin is outside
    disc = b * b - c
    ahead = (disc >= 0.0) & (b >= 0.0)
    t = b - np.sqrt(np.maximum(disc, 0.0))
    return np.where(c <= 0.0, 0.0, np.where(ahead, t, np.inf))


def ray_box_exit(
    ox: FloatArray | float,
    oy: FloatArray | float,
    dx: FloatArray | float,
    dy: FloatArray | float,
    x_min: float,
    x_max: float,
    y_min: float,
    y_max: float,
) -> FloatArray:
    """Distance (m) along the unit direction ``(dx, dy)`` from ``(ox, oy)``, inside the box
    ``[x_min, x_max] x [y_min, y_max]``, to the box boundary (clamped at 0)."""
    dx = np.asarray(dx, dtype=np.float64)
    dy = np.asarray(dy, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        # of the two walls of an axis the one ahead gives the positive distance; a ray along
        # the other axis gives +-inf (fmax skips the NaN of 0/0 on a wall)
        tx = np.fmax((x_max - ox) / dx, (x_min - ox) / dx)
        ty = np.fmax((y_max - oy) / dy, (y_min - oy) / dy)
    return np.maximum(np.minimum(tx, ty), 0.0)


class ObstacleCells:
    """Per-robot buckets of cylinder centres on a uniform grid of square cells.

    Cell ``(i, j)`` covers ``[i*h, (i+1)*h) x [j*h, (j+1)*h)``. A cylinder is registered in every
    cell of the arena that its bounding square overlaps, so every point of a cylinder inside the
    arena is found in the cell containing it. The grid is padded with empty cells on every side,
    wide enough that a query reaching ``reach`` metres beyond the arena never leaves the array.
    A query near a wall may miss the part of a cylinder lying outside the arena, which nothing
    inside the walls can touch or see.

    ``table[row]`` holds ``(x, y)`` centres, ``row = cell_row(robot, i, j) * slots + slot``;
    empty slots hold :data:`EMPTY_SLOT`.

    Args:
        num_robots: robots (independent obstacle layouts).
        width, height: arena size (m).
        cell_size: side of a cell (m).
        radius: cylinder radius (m).
        reach: the farthest any query looks (m), e.g. the sensor range.
    """

    def __init__(
        self,
        num_robots: int,
        width: float,
        height: float,
        cell_size: float,
        radius: float,
        reach: float,
    ) -> None:
        self.num_robots = num_robots
        self.cell_size = h = float(cell_size)
        self.radius = float(radius)
        self.nx = max(1, math.ceil(width / h))
        self.ny = max(1, math.ceil(height / h))
        #: cells a ray may step through (Amanatides-Woo) before passing ``reach``
        self.reach = float(reach)
        self.max_ray_cells = 2 * (math.ceil(reach / h) + 1) + 1
        self.pad = self.max_ray_cells + 1
        self.nx_padded = self.nx + 2 * self.pad
        self.ny_padded = self.ny + 2 * self.pad
        self.slots = 1
        #: whether ray casting, clearance and the spawn search run compiled
        #: (:mod:`~navbench.envs.cell_kernels`, the same numbers); False: numpy
        self.compiled = True
        self._cells = np.full((num_robots, self.nx_padded, self.ny_padded, 1, 2), EMPTY_SLOT)

    @property
    def table(self) -> FloatArray:
        """All registered centres as rows ``(x, y)``, see the class docstring."""
        return self._cells.reshape(-1, 2)

    def cell_row(self, robots: NDArray[np.int64], ix: NDArray[np.int64], iy: NDArray[np.int64]):
        """Row index (before the slot) of arena cell ``(ix, iy)`` of ``robots``."""
        return (robots * self.nx_padded + ix + self.pad) * self.ny_padded + iy + self.pad

    # ----------------------------------------------------------------------------- building
    def _inner(self, robots: NDArray[np.int64]) -> tuple[Any, ...]:
        inner_x = slice(self.pad, self.pad + self.nx)
        inner_y = slice(self.pad, self.pad + self.ny)
        return (robots, inner_x, inner_y)

    def lattice_shape(self, sites: FloatArray) -> tuple[int, int] | None:
        """``(sites_x, sites_y)`` if the x-major lattice ``sites`` puts site ``(i, j)`` and its
        whole cylinder inside cell ``(i, j)`` (so :meth:`set_lattice` applies), else None."""
        n_sites = len(sites)
        if n_sites == 0:
            return None
        sx = round(sites[-1, 0] / self.cell_size - 0.5) + 1
        sy = n_sites // sx
        if sx > self.nx or sy > self.ny or sx * sy != n_sites:
            return None
        expected = np.stack(
            np.meshgrid(np.arange(sx), np.arange(sy), indexing="ij"), axis=-1
        ).reshape(-1, 2)
        lo = np.floor((sites - self.radius) / self.cell_size)
        hi = np.floor((sites + self.radius) / self.cell_size)
        if np.array_equal(lo, expected) and np.array_equal(hi, expected):
            return sx, sy
        return None

    def set_lattice(
        self,
        robots: NDArray[np.int64],
        occupied: NDArray[np.bool_],
        sites: FloatArray,
        shape: tuple[int, int],
    ) -> None:
        """Fast path of :meth:`set_obstacles` for layouts on a lattice that fits the grid
        (``shape`` from :meth:`lattice_shape`); ``occupied`` is ``(B, n_sites)``."""
        robots = np.asarray(robots, dtype=np.int64)
        sx, sy = shape
        if self.slots > 1 or (sx, sy) != (self.nx, self.ny):  # else every inner cell is rewritten
            self._cells[self._inner(robots)] = EMPTY_SLOT
        # x * 1 + E * 0 == x and x * 0 + E * 1 == E exactly, without a branch per site
        full = occupied.astype(np.float64)
        empty = EMPTY_SLOT * (1.0 - full)
        inner = (robots, slice(self.pad, self.pad + sx), slice(self.pad, self.pad + sy), 0)
        for axis in (0, 1):
            plane = (sites[:, axis] * full + empty).reshape(len(robots), sx, sy)
            self._cells[(*inner, axis)] = plane

    def set_obstacles(self, robots: NDArray[np.int64], centres: list[FloatArray]) -> None:
        """Replace the cylinders of each robot in ``robots`` by the matching ``(M_i, 2)`` array."""
        robots = np.asarray(robots, dtype=np.int64)
        self._cells[self._inner(robots)] = EMPTY_SLOT
        counts = np.array([len(c) for c in centres], dtype=np.int64)
        if counts.sum() == 0:
            return
        pts = np.concatenate([np.asarray(c, dtype=np.float64).reshape(-1, 2) for c in centres])
        owner = np.repeat(robots, counts)
        h, r = self.cell_size, self.radius
        ix_lo = clamp(np.floor((pts[:, 0] - r) / h).astype(np.int64), 0, self.nx - 1)
        ix_hi = clamp(np.floor((pts[:, 0] + r) / h).astype(np.int64), 0, self.nx - 1)
        iy_lo = clamp(np.floor((pts[:, 1] - r) / h).astype(np.int64), 0, self.ny - 1)
        iy_hi = clamp(np.floor((pts[:, 1] + r) / h).astype(np.int64), 0, self.ny - 1)
        inside = (pts[:, 0] + r >= 0) & (pts[:, 1] + r >= 0)
        inside &= (pts[:, 0] - r < self.nx * h) & (pts[:, 1] - r < self.ny * h)
        keys, members = [], []
        for ox in range(int((ix_hi - ix_lo).max()) + 1):
            for oy in range(int((iy_hi - iy_lo).max()) + 1):
                ok = inside & (ix_lo + ox <= ix_hi) & (iy_lo + oy <= iy_hi)
                keys.append(self.cell_row(owner, ix_lo + ox, iy_lo + oy)[ok])
                members.append(np.flatnonzero(ok))
        key = np.concatenate(keys)
        if key.size == 0:
            return
        member = np.concatenate(members)
        order = np.argsort(key, kind="stable")
        key, member = key[order], member[order]
        first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        rank = np.arange(key.size) - np.repeat(first, np.diff(np.r_[first, key.size]))
        needed = int(rank.max()) + 1
        if needed > self.slots:
            pad = ((0, 0), (0, 0), (0, 0), (0, needed - self.slots), (0, 0))
            self._cells = np.pad(self._cells, pad, constant_values=EMPTY_SLOT)
            self.slots = needed
        self.table[key * self.slots + rank] = pts[member]

    # ------------------------------------------------------------------------------ queries
    def _block_centres(
        self, robots: NDArray[np.int64], x_lo: FloatArray, y_lo: FloatArray, span: float
    ) -> tuple[FloatArray, FloatArray]:
        """Centres ``(B, K)`` registered in the cells covering the squares
        ``[x_lo, x_lo + span] x [y_lo, y_lo + span]`` of each robot (empty slots included)."""
        h = self.cell_size
        off = np.arange(math.floor(span / h) + 2)
        lim_x, lim_y = self.nx + self.pad - off.size, self.ny + self.pad - off.size
        ix = clamp(np.floor(x_lo / h).astype(np.int64), -self.pad, lim_x)[:, None] + off
        iy = clamp(np.floor(y_lo / h).astype(np.int64), -self.pad, lim_y)[:, None] + off
        rows = self.cell_row(robots[:, None, None], ix[:, :, None], iy[:, None, :])
        k2 = off.size * off.size
        rows = rows.reshape(len(robots), k2)
        if self.slots > 1:
            rows = (rows * self.slots)[..., None] + np.arange(self.slots)
            rows = rows.reshape(len(robots), k2 * self.slots)
        centres = np.take(self.table, rows, axis=0)
        return centres[..., 0], centres[..., 1]

    def cast_rays(
        self,
        robots: NDArray[np.int64],
        ox: FloatArray,
        oy: FloatArray,
        dx: FloatArray,
        dy: FloatArray,
        max_range: float,
    ) -> FloatArray:
        """Distance (m) along each ray to the first cylinder surface; a value above
        ``max_range`` (at most the grid's ``reach``) means none is within it.

        ``robots``, ``ox``, ``oy``, ``dx``, ``dy`` broadcast to one shape (e.g. ``(B, 1)``
        origins inside the arena and ``(B, R)`` unit directions). The cells each ray crosses
        are visited in order (Amanatides-Woo traversal); a ray is finished once its next cell
        starts beyond ``max_range`` or beyond its nearest hit, and finished rays are dropped
        from the working set whenever they make up a good share of it.
        """
        shape = np.broadcast_shapes(np.shape(robots), np.shape(ox), np.shape(dx))
        robots, ox, oy, dx, dy = (
            np.broadcast_to(a, shape).ravel() for a in (robots, ox, oy, dx, dy)
        )
        if self.compiled and cell_kernels.AVAILABLE:
            out = np.empty(ox.size)
            flat = [np.ascontiguousarray(a, dtype=np.float64) for a in (ox, oy, dx, dy)]
            cell_kernels.use_threads(shape[0] if shape else 1)  # robots, each with its rays
            args = cell_kernels.kernel_args(self, max_range)
            cell_kernels.cast_rays(*args, robots.astype(np.int64), *flat, out)
            return out.reshape(shape)
        if ox.size * self.nx * self.ny * self.slots <= cell_rays.BRUTE_FORCE_TESTS:
            return cell_rays.cast_all_cells(self, robots, ox, oy, dx, dy).reshape(shape)
        return cell_rays.cast_traversal(self, robots, ox, oy, dx, dy, max_range).reshape(shape)

    def swept_contact(
        self,
        robots: NDArray[np.int64],
        px: FloatArray,
        py: FloatArray,
        ux: FloatArray,
        uy: FloatArray,
        length: FloatArray,
        disc_radius: float,
        max_length: float,
    ) -> FloatArray:
        """Distance (m) a disc of ``disc_radius`` travels from ``(px, py)`` along ``(ux, uy)``
        before touching a cylinder; ``inf`` if it covers ``length`` without contact.

        All arrays have shape ``(B,)``; ``max_length`` bounds every ``length`` (it sizes the block
        of cells searched).
        """
        if self.compiled and cell_kernels.AVAILABLE:
            out = np.empty(len(px))
            cell_kernels.use_threads(len(px))
            flat = [np.ascontiguousarray(a, dtype=np.float64) for a in (px, py, ux, uy, length)]
            owners = np.ascontiguousarray(robots, dtype=np.int64)
            unbounded = (-math.inf, math.inf, -math.inf, math.inf)  # no walls: cylinders only
            args = (*cell_kernels.clearance_args(self), owners, *flat, disc_radius, max_length)
            cell_kernels.swept_contact_in_box(*args, *unbounded, out)
            return out
        x_lo = np.minimum(px, px + ux * length) - disc_radius
        y_lo = np.minimum(py, py + uy * length) - disc_radius
        cx, cy = self._block_centres(robots, x_lo, y_lo, max_length + 2.0 * disc_radius)
        t = ray_circle_entry(
            px[:, None], py[:, None], ux[:, None], uy[:, None], cx, cy, self.radius + disc_radius
        ).min(axis=-1)
        return np.where(t <= length, t, np.inf)

    def clearance(
        self, robots: NDArray[np.int64], px: FloatArray, py: FloatArray, cap: float
    ) -> FloatArray:
        """Distance (m) from each point to the nearest cylinder surface, capped at ``cap``."""
        if self.compiled and cell_kernels.AVAILABLE:
            out = np.empty(len(px))
            cell_kernels.use_threads(len(px))
            flat = [np.ascontiguousarray(a, dtype=np.float64) for a in (px, py)]
            owners = np.ascontiguousarray(robots, dtype=np.int64)
            cell_kernels.clearance(*cell_kernels.clearance_args(self), owners, *flat, cap, out)
            return out
        cx, cy = self._block_centres(robots, px - cap, py - cap, 2.0 * cap)
        ex, ey = cx - px[:, None], cy - py[:, None]
        d = np.sqrt((ex * ex + ey * ey).min(axis=-1)) - self.radius
        return np.minimum(d, cap)
