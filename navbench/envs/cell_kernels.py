"""Compiled ray casting, swept-disc contact, clearance and spawn search for
:class:`~navbench.envs.geometry.ObstacleCells` (the lattice room's cylinders), one ray or point
at a time, with numba.

Each ray walks the cells it crosses in order (Amanatides-Woo, as the numpy code does in whole
array passes) and tests each cell's cylinders with the numpy code's floating-point operations
in its order (no fast-math, numpy's error model), so every distance within the ray's range is
the numpy code's bit for bit (tested on thousands of random rays). Beyond the range the two
may say "none" differently (the numpy code's working set carries a finished ray a few cells
on and may report a farther hit; it scores a cylinder behind the ray at its distance plus
1e300, which this leaves out): both are above the range, and the readings are clipped to it.
Swept contact, clearance and the spawn search give the numpy code's numbers exactly; the
kernels ending in ``_in_box`` and :func:`cast_fans` add the arena's walls as
:mod:`~navbench.envs.arena` does in numpy. Why compiled: the numpy traversal costs the longest
ray's cell count in passes of a dozen array operations each; here each ray stops at its own
hit, and a miss costs no square root; and a small world's step is a few kernel calls instead of
dozens of numpy calls on arrays of a few robots.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from navbench.compiled import AVAILABLE, _jit, _loop, prange, use_threads

__all__ = ["AVAILABLE", "cast_rays", "use_threads"]

#: Length standing in for "never" along an axis a ray does not move on (cell_rays.NEVER).
_NEVER = 1.0e300


@_jit
def _cast(table, slots, nx_padded, ny_padded, pad, h, r2, limit, max_cells, robot, ox, oy, dx, dy):  # type: ignore[no-untyped-def]
    ix = math.floor(ox / h)
    iy = math.floor(oy / h)
    next_x = ((ix + (1.0 if dx > 0.0 else 0.0)) * h - ox) / dx if dx != 0.0 else math.inf
    next_y = ((iy + (1.0 if dy > 0.0 else 0.0)) * h - oy) / dy if dy != 0.0 else math.inf
    delta_x = h / abs(dx) if dx != 0.0 else _NEVER
    delta_y = h / abs(dy) if dy != 0.0 else _NEVER
    row = (robot * nx_padded + ix + pad) * ny_padded + iy + pad
    move_y = 1 if dy > 0.0 else -1
    move_x = ny_padded if dx > 0.0 else -ny_padded
    best = math.inf
    for _ in range(max_cells):
        for s in range(slots):
            k = row * slots + s
            ocx = table[k, 0] - ox
            ocy = table[k, 1] - oy
            b = ocx * dx + ocy * dy
            disc = b * b - (ocx * ocx + ocy * ocy - r2)
            if disc >= 0.0:  # else the numpy code's NaN: a miss
                t = b - math.sqrt(disc)
                if 0.0 <= t < best:  # behind (numpy: t + NEVER) is beyond any range
                    best = t
        if min(next_x, next_y) > min(best, limit):
            break
        if next_x < next_y:
            row += move_x
            next_x += delta_x
        else:
            row += move_y
            next_y += delta_y
    return best


@_loop
def cast_rays(
    table, slots, nx_padded, ny_padded, pad, h, r2, limit, max_cells, robots, ox, oy, dx, dy, out
):  # type: ignore[no-untyped-def]
    """Distance (m) along each ray to its first cylinder surface into ``out`` (flat arrays of
    one length: ``robots``, origins ``ox, oy`` inside the arena, unit directions ``dx, dy``);
    ``inf`` where none is within ``limit``. The other arguments are the cells' layout
    (:class:`~navbench.envs.geometry.ObstacleCells`)."""
    for i in prange(out.size):
        out[i] = _cast(
            table, slots, nx_padded, ny_padded, pad, h, r2, limit, max_cells,
            robots[i], ox[i], oy[i], dx[i], dy[i],
        )  # fmt: skip


@_jit
def _clearance_at(
    table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, robot, x, y, cap, n_off
):  # type: ignore[no-untyped-def]
    ix0 = min(max(math.floor((x - cap) / h), -pad), nx + pad - n_off)
    iy0 = min(max(math.floor((y - cap) / h), -pad), ny + pad - n_off)
    base = robot * nx_padded
    best = math.inf
    for a in range(n_off):
        for b in range(n_off):
            row = (base + ix0 + a + pad) * ny_padded + iy0 + b + pad
            for s in range(slots):
                k = row * slots + s
                ex = table[k, 0] - x
                ey = table[k, 1] - y
                d2 = ex * ex + ey * ey
                if d2 < best:
                    best = d2
    return min(math.sqrt(best) - radius, cap)


@_loop
def clearance(table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, robots, px, py, cap, out):  # type: ignore[no-untyped-def]
    """Distance (m) from each point ``(px, py)`` of robot ``robots[i]``'s world to the nearest
    cylinder surface, capped at ``cap``, into ``out``: the nearest of the cylinders registered
    in the block of cells the numpy code searches, with its operations (so the same number)."""
    n_off = math.floor(2.0 * cap / h) + 2
    for i in prange(out.size):
        out[i] = _clearance_at(
            table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius,
            robots[i], px[i], py[i], cap, n_off,
        )  # fmt: skip


@_jit
def _swept_at(
    table,
    slots,
    nx_padded,
    ny_padded,
    pad,
    nx,
    ny,
    h,
    r2,
    robot,
    px,
    py,
    ux,
    uy,
    length,
    disc_radius,
    n_off,
):  # type: ignore[no-untyped-def]
    x_lo = min(px, px + ux * length) - disc_radius
    y_lo = min(py, py + uy * length) - disc_radius
    ix0 = min(max(math.floor(x_lo / h), -pad), nx + pad - n_off)
    iy0 = min(max(math.floor(y_lo / h), -pad), ny + pad - n_off)
    base = robot * nx_padded
    best = math.inf
    for a in range(n_off):
        for b in range(n_off):
            row = (base + ix0 + a + pad) * ny_padded + iy0 + b + pad
            for s in range(slots):
                k = row * slots + s
                ocx = table[k, 0] - px
                ocy = table[k, 1] - py
                along = ocx * ux + ocy * uy
                c = ocx * ocx + ocy * ocy - r2
                disc = along * along - c
                if c <= 0.0:  # already touching
                    t = 0.0
                elif disc >= 0.0 and along >= 0.0:
                    t = along - math.sqrt(disc)
                else:
                    t = math.inf
                if t < best:
                    best = t
    return best if best <= length else math.inf


@_loop
def first_valid_pairs(
    table,
    slots,
    nx_padded,
    ny_padded,
    pad,
    nx,
    ny,
    h,
    radius,
    robots,
    uniforms,
    width,
    height,
    margin,
    min_d2,
    found,
    pairs,
):  # type: ignore[no-untyped-def]
    """Each robot's first candidate (start, goal) pair, in draw order, whose points are at
    least ``sqrt(min_d2)`` apart and both ``margin`` clear of every cylinder, into ``found``
    (B,) and ``pairs`` (B, 4: start x, y, goal x, y); ``uniforms`` (B, 4 P) holds each pair's
    four uniforms. The numpy code's operations, pair by pair, stopping at the first valid."""
    n_off = math.floor(2.0 * margin / h) + 2
    span_x = width - 2.0 * margin
    span_y = height - 2.0 * margin
    for i in prange(found.size):
        found[i] = False
        for p in range(uniforms.shape[1] // 4):
            sx = margin + span_x * uniforms[i, 4 * p]
            sy = margin + span_y * uniforms[i, 4 * p + 1]
            gx = margin + span_x * uniforms[i, 4 * p + 2]
            gy = margin + span_y * uniforms[i, 4 * p + 3]
            ex = sx - gx
            ey = sy - gy
            if not ex * ex + ey * ey >= min_d2:
                continue
            layout = (table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, robots[i])
            if _clearance_at(*layout, sx, sy, margin, n_off) < margin:
                continue
            if _clearance_at(*layout, gx, gy, margin, n_off) < margin:
                continue
            found[i] = True
            pairs[i, 0], pairs[i, 1], pairs[i, 2], pairs[i, 3] = sx, sy, gx, gy
            break


#: Bins of the keys' first pass in :func:`_kth_smallest` (keys are uniforms in [0, 1)).
_BINS = 256


@_jit
def _kth_smallest(keys, k):  # type: ignore[no-untyped-def]
    """The ``k``-th smallest (1-based) of ``keys`` (uniforms in [0, 1)): a histogram over
    ``floor(key * 256)`` (order-preserving) finds the bin holding it, a selection among that
    bin's few keys the value. Exact: the same float as ``np.sort(keys)[k - 1]``, ties
    included; ~3x faster than the sort for 400 keys (no branch to mispredict per key)."""
    counts = np.zeros(_BINS, dtype=np.int64)
    k = min(max(k, 1), keys.size)  # 1 .. all of them (the layouts ask for no other)
    for key in keys:
        counts[min(int(key * _BINS), _BINS - 1)] += 1
    rank, chosen = k, 0
    while rank > counts[chosen]:
        rank -= counts[chosen]
        chosen += 1
    bin_keys = np.empty(counts[chosen])
    filled = 0
    for key in keys:
        if min(int(key * _BINS), _BINS - 1) == chosen:
            bin_keys[filled] = key
            filled += 1
    bin_keys.sort()
    return bin_keys[rank - 1]


@_loop
def lattice_layouts(
    table,
    nx_padded,
    ny_padded,
    pad,
    robots,
    keys,
    counts,
    sites,
    sx,
    sy,
    empty,
    occupied,
):  # type: ignore[no-untyped-def]
    """Each robot's lattice layout from its keys: site ``s = ix * sy + iy`` is occupied when
    ``counts[i] > 0`` and its key is at most the ``counts[i]``-th smallest key
    (:func:`_kth_smallest`), into ``occupied`` (B, sx * sy), and written into the cells'
    one-slot ``table`` with ``set_lattice``'s arithmetic (``x * 1 + empty * 0``,
    ``x * 0 + empty * 1``: no branch per site)."""
    for i in prange(robots.size):
        some = counts[i] > 0
        threshold = _kth_smallest(keys[i], counts[i]) if some else 0.0
        for ix in range(sx):
            row = (robots[i] * nx_padded + ix + pad) * ny_padded + pad
            for iy in range(sy):
                s = ix * sy + iy
                occ = some and keys[i, s] <= threshold
                occupied[i, s] = occ
                full = 1.0 if occ else 0.0
                free = empty * (1.0 - full)
                table[row + iy, 0] = sites[s, 0] * full + free
                table[row + iy, 1] = sites[s, 1] * full + free


@_jit
def _fmax(a, b):  # type: ignore[no-untyped-def]
    return a if a >= b or b != b else b  # np.fmax: a NaN loses


@_jit
def _box_exit(ox, oy, dx, dy, x0, x1, y0, y1):  # type: ignore[no-untyped-def]
    """geometry.ray_box_exit for one ray, with its operations."""
    tx = _fmax((x1 - ox) / dx, (x0 - ox) / dx)
    ty = _fmax((y1 - oy) / dy, (y0 - oy) / dy)
    t = tx if tx <= ty else ty
    return t if t >= 0.0 else 0.0


@_loop
def cast_fans(
    table, slots, nx_padded, ny_padded, pad, h, r2, limit, max_cells, robots, ox, oy, dx, dy,
    x0, x1, y0, y1, out,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """Distance (m) along ray ``j`` of robot ``i``'s fan (origin ``ox[i], oy[i]`` inside the
    box, unit direction ``dx[i, j], dy[i, j]``) to the nearest cylinder of robot
    ``robots[i]``'s world or wall of the box ``[x0, x1] x [y0, y1]``, into ``out[i, j]``."""
    for i in prange(robots.size):
        for j in range(dx.shape[1]):
            t = _cast(
                table, slots, nx_padded, ny_padded, pad, h, r2, limit, max_cells,
                robots[i], ox[i], oy[i], dx[i, j], dy[i, j],
            )  # fmt: skip
            wall = _box_exit(ox[i], oy[i], dx[i, j], dy[i, j], x0, x1, y0, y1)
            out[i, j] = t if t <= wall else wall


@_loop
def swept_contact_in_box(
    table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, robots, px, py, ux, uy, length,
    disc_radius, max_length, x0, x1, y0, y1, out,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """Distance (m) a disc of ``disc_radius`` of robot ``robots[i]``'s world travels from
    ``(px, py)`` along the unit vector ``(ux, uy)`` before touching a cylinder (the cylinders of
    the block of cells the numpy code searches, with its operations) or a wall of the box
    ``[x0, x1] x [y0, y1]`` (the disc centre's box; an infinite box has none), into ``out``:
    ``inf`` where it covers ``length`` (at most ``max_length``) without contact."""
    reach = radius + disc_radius
    r2 = reach * reach
    n_off = math.floor((max_length + 2.0 * disc_radius) / h) + 2
    for i in prange(out.size):
        t = _swept_at(
            table, slots, nx_padded, ny_padded, pad, nx, ny, h, r2,
            robots[i], px[i], py[i], ux[i], uy[i], length[i], disc_radius, n_off,
        )  # fmt: skip
        wall = _box_exit(px[i], py[i], ux[i], uy[i], x0, x1, y0, y1)
        out[i] = t if t <= wall else wall


@_loop
def clearance_in_box(
    table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, robots, px, py, cap, width,
    height, out,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`clearance`, or the distance to the walls of ``[0, width] x [0, height]`` where
    that is nearer, into ``out``."""
    n_off = math.floor(2.0 * cap / h) + 2
    for i in prange(out.size):
        x, y = px[i], py[i]
        d = _clearance_at(
            table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius,
            robots[i], x, y, cap, n_off,
        )  # fmt: skip
        across = x if x <= width - x else width - x
        along = y if y <= height - y else height - y
        wall = across if across <= along else along
        out[i] = d if d <= wall else wall


def _layout(cells: Any) -> tuple[Any, ...]:
    """The cells' table and its shape, as every kernel here takes them."""
    return (cells.table, cells.slots, cells.nx_padded, cells.ny_padded, cells.pad)


def kernel_args(cells: Any, max_range: float) -> tuple[Any, ...]:
    """The layout arguments of :func:`cast_rays` for ``cells`` and a ray range (m)."""
    limit = min(max_range, cells.reach)
    r2 = cells.radius * cells.radius
    return (*_layout(cells), cells.cell_size, r2, limit, cells.max_ray_cells)


def clearance_args(cells: Any) -> tuple[Any, ...]:
    """The layout arguments of :func:`clearance` for ``cells``."""
    return (*_layout(cells), cells.nx, cells.ny, cells.cell_size, cells.radius)
