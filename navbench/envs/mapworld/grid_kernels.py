"""Compiled kernels of :class:`~navbench.envs.mapworld.grid_geometry.GridObstacles`: rays,
swept discs and clearance against a grid's blocked cells, one point at a time, with numba.

Each kernel gives, per point, the numpy code's result of
:mod:`~navbench.envs.mapworld.grid_geometry` bit for bit (tested on thousands of random
poses): rays and swept discs do its floating-point operations in its order (no fast-math,
numpy's error model: ``x / 0`` is ``inf``); the clearance leaves out only squares that cannot
be the nearest; numpy's code stays the reference and the fallback where numba is
not installed. Why numba: the numpy code walks every ray cell by cell as whole-array passes, so
its cost is the longest ray's (a 5 m ray on a 5 cm map: 200 passes of a dozen array
operations) times Python's overhead; compiled, each ray stops where it hits.

``padded`` is the grid of blocked cells with a ring of blocked cells around it (index ``(row +
1, col + 1)``); ``res`` the cell size (m); ``ox, oy`` the grid's lower-left corner (m).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from navbench.compiled import (  # noqa: F401 (the map world's names since 0.4)
    AVAILABLE,
    PARALLEL_MIN_ROBOTS,
    _jit,
    _loop,
    prange,
    use_threads,
)


@_jit
def _blocked(padded: Any, row: int, col: int) -> bool:
    r = min(max(row + 1, 0), padded.shape[0] - 1)
    c = min(max(col + 1, 0), padded.shape[1] - 1)
    return bool(padded[r, c])


@_jit
def _cast(padded, res, ox, oy, px, py, dx, dy, max_range, iters):  # type: ignore[no-untyped-def]
    u = (px - ox) / res
    v = (py - oy) / res
    col = math.floor(u)
    row = math.floor(v)
    sx = 1 if dx > 0 else (-1 if dx < 0 else 0)
    sy = 1 if dy > 0 else (-1 if dy < 0 else 0)
    step_x = res / abs(dx) if sx != 0 else math.inf
    step_y = res / abs(dy) if sy != 0 else math.inf
    next_x = ((col + 1 - u) if sx > 0 else (u - col)) * step_x if sx != 0 else math.inf
    next_y = ((row + 1 - v) if sy > 0 else (v - row)) * step_y if sy != 0 else math.inf
    on_u, on_v = u == col, v == row
    touched = _blocked(padded, row, col)
    touched = touched or (on_u and _blocked(padded, row, col - 1))
    touched = touched or (on_v and _blocked(padded, row - 1, col))
    if touched or (on_u and on_v and _blocked(padded, row - 1, col - 1)):
        return 0.0
    # the origin's cell is in the grid (any index outside clamps onto the blocked ring) and
    # free, and the walk only enters free cells, so every neighbour it looks at is in the
    # padded grid: its cells are read by flat index, without _blocked's clamps
    cells = padded.reshape(-1)
    at = (row + 1) * padded.shape[1] + col + 1
    step_col, step_row = sx, sy * padded.shape[1]
    for _ in range(iters):
        t = min(next_x, next_y)
        across_x, across_y = next_x <= t, next_y <= t
        hit = (across_x and cells[at + step_col]) or (across_y and cells[at + step_row])
        hit = hit or (across_x and across_y and cells[at + step_col + step_row])
        if hit and t <= max_range:
            return min(t, max_range)
        if t > max_range:
            return max_range
        if across_x:
            at += step_col
            next_x = next_x + step_x
        if across_y:
            at += step_row
            next_y = next_y + step_y
    return max_range


@_loop
def cast_rays(padded, res, ox, oy, px, py, dx, dy, max_range, out):  # type: ignore[no-untyped-def]
    """Fill ``out[i]`` with the range (m) along ``(dx[i], dy[i])`` from ``(px[i], py[i])`` to
    the first blocked cell, at most ``max_range`` (flat float64 arrays)."""
    iters = 2 * math.ceil(max_range / res) + 4
    for i in prange(px.shape[0]):
        out[i] = _cast(padded, res, ox, oy, px[i], py[i], dx[i], dy[i], max_range, iters)


@_loop
def cast_fans(padded, res, ox, oy, px, py, dx, dy, max_range, out):  # type: ignore[no-untyped-def]
    """:func:`cast_rays` for fans of rays: ``out[i, j]`` along ``(dx[i, j], dy[i, j])`` from
    ``(px[i], py[i])`` (no origin copied once per ray)."""
    iters = 2 * math.ceil(max_range / res) + 4
    for i in prange(px.shape[0]):
        for j in range(dx.shape[1]):
            out[i, j] = _cast(
                padded, res, ox, oy, px[i], py[i], dx[i, j], dy[i, j], max_range, iters
            )


@_jit
def _box_entry(ox, oy, dx, dy, x0, y0, x1, y1):  # type: ignore[no-untyped-def]
    inside_x = ox >= x0 and ox <= x1
    inside_y = oy >= y0 and oy <= y1
    if dx == 0:
        lo_x, hi_x = (-math.inf, math.inf) if inside_x else (math.inf, -math.inf)
    else:
        tx0, tx1 = (x0 - ox) / dx, (x1 - ox) / dx
        lo_x, hi_x = min(tx0, tx1), max(tx0, tx1)
    if dy == 0:
        lo_y, hi_y = (-math.inf, math.inf) if inside_y else (math.inf, -math.inf)
    else:
        ty0, ty1 = (y0 - oy) / dy, (y1 - oy) / dy
        lo_y, hi_y = min(ty0, ty1), max(ty0, ty1)
    enter, leave = max(lo_x, lo_y), min(hi_x, hi_y)
    return max(enter, 0.0) if enter <= leave and leave >= 0 else math.inf


@_jit
def _circle_entry(ox, oy, dx, dy, cx, cy, radius):  # type: ignore[no-untyped-def]
    ocx, ocy = cx - ox, cy - oy
    b = ocx * dx + ocy * dy
    c = ocx * ocx + ocy * ocy - radius * radius
    disc = b * b - c
    if c <= 0.0:
        return 0.0
    if disc >= 0.0 and b >= 0.0:
        return b - math.sqrt(max(disc, 0.0))
    return math.inf


@_loop
def swept_contact(padded, res, ox, oy, px, py, ux, uy, length, r, max_length, out):  # type: ignore[no-untyped-def]
    """Fill ``out[i]`` with the distance (m) a disc of radius ``r`` travels from ``(px[i],
    py[i])`` along ``(ux[i], uy[i])`` before touching a blocked cell, ``inf`` if it covers
    ``length[i]`` without contact (``max_length`` bounds every length).

    The numpy code searches a square of cells sized by ``max_length``; each disc here searches
    the cells of its own step's box, with the same margin of cells (a cell beyond it is at
    least a cell's width from anything the disc sweeps, so it can only give a distance beyond
    the step): the same result, a slow or axis-aligned step searching fewer cells."""
    k = math.ceil((max_length + 2.0 * r) / res) + 3
    for i in prange(px.shape[0]):
        x, y, dx, dy = px[i], py[i], ux[i], uy[i]
        col0 = math.floor((min(x, x + dx * length[i]) - r - ox) / res)
        row0 = math.floor((min(y, y + dy * length[i]) - r - oy) / res)
        k_row = min(math.ceil((abs(dy) * length[i] + 2.0 * r) / res) + 3, k)
        k_col = min(math.ceil((abs(dx) * length[i] + 2.0 * r) / res) + 3, k)
        best = math.inf
        for a in range(-1, k_row - 1):
            for b in range(-1, k_col - 1):
                row, col = row0 + a, col0 + b
                if not _blocked(padded, row, col):
                    continue
                x0, y0 = ox + col * res, oy + row * res
                t = min(
                    _box_entry(x, y, dx, dy, x0 - r, y0, x0 + res + r, y0 + res),
                    _box_entry(x, y, dx, dy, x0, y0 - r, x0 + res, y0 + res + r),
                )
                t = min(t, _circle_entry(x, y, dx, dy, x0, y0, r))
                t = min(t, _circle_entry(x, y, dx, dy, x0 + res, y0, r))
                t = min(t, _circle_entry(x, y, dx, dy, x0, y0 + res, r))
                t = min(t, _circle_entry(x, y, dx, dy, x0 + res, y0 + res, r))
                best = min(best, t)
        out[i] = best if best <= length[i] else math.inf


@_loop
def clearance(padded, centre, res, ox, oy, px, py, cap, out):  # type: ignore[no-untyped-def]
    """Fill ``out[i]`` with the distance (m) from ``(px[i], py[i])`` to the nearest blocked
    square, at most ``cap``; ``centre`` is each padded cell centre's distance (m) to the nearest
    blocked centre.

    A point of a cell whose centre is ``d`` from the nearest blocked centre is at most ``d +
    res / sqrt(2)`` from that square and at least ``d - res sqrt(2)`` from every blocked square
    (a point and a square's points lie within ``res / sqrt(2)`` of their centres), so only the
    squares within ``min(cap, d + res / sqrt(2))`` are searched, and none where the lower bound
    reaches ``cap``: the nearest square is the same one the full search over ``cap`` finds.
    """
    for i in prange(px.shape[0]):
        out[i] = _clearance_of(padded, centre, res, ox, oy, px[i], py[i], cap)


@_jit
def _clearance_of(padded, centre, res, ox, oy, x, y, cap):  # type: ignore[no-untyped-def]
    """:func:`clearance` of one point."""
    near, far = 0.70711 * res, 1.41422 * res  # just above res / sqrt(2) and res sqrt(2)
    reach = cap
    row = math.floor((y - oy) / res) + 1
    col = math.floor((x - ox) / res) + 1
    if 0 < row < padded.shape[0] - 1 and 0 < col < padded.shape[1] - 1:
        d = centre[row, col]
        if d - far >= cap:
            return cap
        reach = min(cap, d + near)
    return min(_nearest_square(padded, res, ox, oy, x, y, reach), cap)


@_jit
def _in_room(padded, centre, mask, res, ox, oy, margin, x, y):  # type: ignore[no-untyped-def]
    """scenarios.in_room for one point: in a cell of the room (``mask``) and ``margin`` clear."""
    row = math.floor((y - oy) / res)
    col = math.floor((x - ox) / res)
    if not (0 <= row < mask.shape[0] and 0 <= col < mask.shape[1] and mask[row, col]):
        return False
    return _clearance_of(padded, centre, res, ox, oy, x, y, margin) >= margin


@_jit
def first_pairs(
    padded, centre, mask, cells, res, ox, oy, margin, min_distance, uniforms, found, points
):  # type: ignore[no-untyped-def]
    """Each row's first candidate (start, goal) pair, in draw order, at least ``min_distance``
    apart with both points in the room (scenarios._first_pairs: per pair six uniforms, the
    two cells' picks among ``cells`` (row, col) and the points' offsets in them), into
    ``found`` (B,) and ``points`` (B, 4: start x, y, goal x, y); numpy's operations, pair by
    pair, stopping at the first valid."""
    count = cells.shape[0]
    for i in range(found.size):
        found[i] = False
        for p in range(uniforms.shape[1] // 6):
            u = uniforms[i, 6 * p : 6 * p + 6]
            first = min(math.floor(u[0] * count), count - 1)
            second = min(math.floor(u[1] * count), count - 1)
            sx = ox + (cells[first, 1] + u[2]) * res
            gx = ox + (cells[second, 1] + u[3]) * res
            sy = oy + (cells[first, 0] + u[4]) * res
            gy = oy + (cells[second, 0] + u[5]) * res
            if not math.hypot(gx - sx, gy - sy) >= min_distance:
                continue
            room = (padded, centre, mask, res, ox, oy, margin)
            if _in_room(*room, sx, sy) and _in_room(*room, gx, gy):
                found[i] = True
                points[i, 0], points[i, 1], points[i, 2], points[i, 3] = sx, sy, gx, gy
                break


@_jit
def _nearest_square(padded, res, ox, oy, x, y, reach):  # type: ignore[no-untyped-def]
    k = math.ceil(2.0 * reach / res) + 3
    col0 = math.floor((x - reach - ox) / res)
    row0 = math.floor((y - reach - oy) / res)
    best = math.inf
    for a in range(-1, k - 1):
        for b in range(-1, k - 1):
            row, col = row0 + a, col0 + b
            if not _blocked(padded, row, col):
                continue
            x0, y0 = ox + col * res, oy + row * res
            ex = max(max(x0 - x, x - (x0 + res)), 0.0)
            ey = max(max(y0 - y, y - (y0 + res)), 0.0)
            best = min(best, ex * ex + ey * ey)
    return math.sqrt(best)  # one square root: sqrt is correctly rounded, so monotonic


def flat(values: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``values`` broadcast to ``shape`` as a contiguous flat float64 array."""
    if isinstance(values, np.ndarray) and values.shape == shape and values.dtype == np.float64:
        return np.ascontiguousarray(values).ravel()  # no broadcast: ~5 us a call saved
    return np.ascontiguousarray(
        np.broadcast_to(np.asarray(values, dtype=np.float64), shape)
    ).ravel()
