"""The lattice room's ray casting in numpy: the reference of the compiled kernels
(:mod:`~navbench.envs.cell_kernels`) and the path without numba.

:func:`cast_traversal` walks each ray's cells in order (Amanatides-Woo) as whole-array passes
over the rays still going; :func:`cast_all_cells` tests few rays against every cell of their
robot's arena at once (fewer numpy calls, the same hits). Lengths in metres.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from navbench.envs.geometry import ObstacleCells

FloatArray = NDArray[np.float64]

#: Ray-cylinder tests below which a ray is tested against all of its robot's cells at once.
BRUTE_FORCE_TESTS = 20_000
#: Length standing in for "never" along an axis a ray does not move on (finite, so 0 * it = 0).
NEVER = 1.0e300


def ray_hits(
    cx: FloatArray,
    cy: FloatArray,
    ox: FloatArray,
    oy: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    r2: float,
) -> FloatArray:
    """Ray-circle entry distances for origins outside every circle (radius**2 = ``r2``): a hit
    has t >= 0; a miss gives NaN (skipped by ``np.fmin``), a circle behind a huge t."""
    ocx = cx - ox
    ocy = cy - oy
    b = ocx * dx + ocy * dy
    t = b - np.sqrt(b * b - (ocx * ocx + ocy * ocy - r2))
    t += NEVER * (t < 0.0)  # arithmetic, not a mask: random masks branch badly
    return t


def nearest_hit(
    centres: FloatArray, ox: FloatArray, oy: FloatArray, dx: FloatArray, dy: FloatArray, r2: float
) -> FloatArray:
    """For rays ``(A,)`` and candidate centres ``(A, K, 2)``: the nearest hit of each ray
    (``inf`` if none), as :func:`ray_hits` over the candidates."""
    t = ray_hits(
        centres[..., 0], centres[..., 1], ox[:, None], oy[:, None], dx[:, None], dy[:, None], r2
    )
    return np.fmin.reduce(t, axis=1, initial=np.inf)


def _traversal_start(
    cells: ObstacleCells,
    robots: NDArray[np.int64],
    ox: FloatArray,
    oy: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
) -> tuple[FloatArray, NDArray[np.int64]]:
    """The traversal's working set at the rays' origins: ``state`` (9, rays) -- origin (m),
    direction, ray length (m) to the next x and y cell boundary, length per cell along x and
    y, nearest hit so far (inf) -- and ``moves`` (4, rays) -- ray index, current cell's row in
    the table, row change for a step along x minus that along y, row change along y."""
    h = cells.cell_size
    ix = np.floor(ox / h).astype(np.int64)
    iy = np.floor(oy / h).astype(np.int64)
    # Working set, one row per quantity so that dropping finished rays is one take each.
    # Steps along an axis the ray does not move on get a huge finite length (never taken,
    # and 0 * length stays 0).
    state = np.empty((9, ox.size))
    state[0], state[1], state[2], state[3] = ox, oy, dx, dy
    with np.errstate(divide="ignore", invalid="ignore"):
        state[4] = np.where(dx != 0.0, ((ix + (dx > 0.0)) * h - ox) / dx, np.inf)
        state[5] = np.where(dy != 0.0, ((iy + (dy > 0.0)) * h - oy) / dy, np.inf)
        state[6] = np.where(dx != 0.0, h / np.abs(dx), NEVER)
        state[7] = np.where(dy != 0.0, h / np.abs(dy), NEVER)
    state[8] = np.inf  # nearest hit so far
    moves = np.empty((4, ox.size), dtype=np.int64)
    moves[0] = np.arange(ox.size)  # which ray
    moves[1] = cells.cell_row(robots, ix, iy)  # current cell
    moves[3] = np.where(dy > 0.0, 1, -1)  # row change for a step along y
    moves[2] = np.where(dx > 0.0, cells.ny_padded, -cells.ny_padded) - moves[3]
    return state, moves


def cast_traversal(
    cells: ObstacleCells,
    robots: NDArray[np.int64],
    ox: FloatArray,
    oy: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    max_range: float,
) -> FloatArray:
    """Distance (m) along each flat ray to the first cylinder of ``cells`` (see
    :meth:`~navbench.envs.geometry.ObstacleCells.cast_rays`): the cells' traversal as
    whole-array passes."""
    state, moves = _traversal_start(cells, robots, ox, oy, dx, dy)
    result = np.full(ox.size, np.inf)
    slots = np.arange(cells.slots)
    table = cells.table
    r2 = cells.radius * cells.radius
    limit = min(max_range, cells.reach)
    with np.errstate(invalid="ignore"):
        for _ in range(cells.max_ray_cells):
            ox, oy, dx, dy, next_x, next_y, delta_x, delta_y, best = state
            alive, row, move_x_minus_y, move_y = moves
            if cells.slots == 1:
                centres = np.take(table, row, axis=0)  # (A, 2)
                t = ray_hits(centres[:, 0], centres[:, 1], ox, oy, dx, dy, r2)
            else:
                centres = np.take(table, (row * cells.slots)[:, None] + slots, axis=0)
                t = nearest_hit(centres, ox, oy, dx, dy, r2)
            np.fmin(best, t, out=best)
            go_x = next_x < next_y
            going = np.minimum(next_x, next_y) <= np.minimum(best, limit)
            n_going = int(np.count_nonzero(going))
            if n_going == 0:
                break
            row += move_y + go_x * move_x_minus_y
            next_x += go_x * delta_x
            next_y += ~go_x * delta_y
            if n_going < 0.6 * going.size:
                result[alive] = best
                keep = np.flatnonzero(going)
                state = np.take(state, keep, axis=1)
                moves = np.take(moves, keep, axis=1)
    result[moves[0]] = state[8]
    return result


def cast_all_cells(
    cells: ObstacleCells,
    robots: NDArray[np.int64],
    ox: FloatArray,
    oy: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
) -> FloatArray:
    """:func:`cast_traversal` for few rays: every ray against every slot of its robot's arena
    cells (fewer numpy calls than the traversal; the same hits)."""
    pad = cells.pad
    inner = cells._cells[robots, pad : pad + cells.nx, pad : pad + cells.ny]
    centres = inner.reshape(len(robots), -1, 2)  # (A, C*S, 2)
    with np.errstate(invalid="ignore"):
        return nearest_hit(centres, ox, oy, dx, dy, cells.radius * cells.radius)
