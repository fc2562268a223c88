"""The end of an IndoorNav robot's step: from its turned heading, speed and first contact to
where it stops, and whether it reached its goal or collided.

A robot at ``(px, py)`` moving along the unit vector ``(ux, uy)`` for ``length = v dt`` metres
with its first contact ``contact`` metres ahead (``inf``: none) reaches its goal when the goal
disc (``tolerance``) is entered (:func:`~navbench.envs.geometry.ray_circle_entry`) no later than
both; it collides when the contact comes within ``length`` and it did not reach the goal. It
travels ``min(length, contact)``; a collision stops it (speed 0).

:func:`advance` is one compiled loop where numba is (two dozen numpy operations on a few robots
were ~30 us of a single robot's ~300 us step); :func:`advance_numpy` is the reference and the
fallback, with the same floating-point operations (the same numbers, tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from navbench.compiled import AVAILABLE, _jit, np_max, np_min
from navbench.envs.geometry import ray_circle_entry

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Flags = NDArray[np.bool_]


@dataclass
class Motion:
    """The robots' kinematic state, rows by robot: ``position`` (N, 2) m, ``heading`` (N,)
    rad, ``speed`` (N,) m/s."""

    position: FloatArray
    heading: FloatArray
    speed: FloatArray


def advance(
    state: Motion,
    idx: IntArray,
    step: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray],
    contact: FloatArray,
    goal: tuple[FloatArray, FloatArray],
    tolerance: float,
) -> tuple[Flags, Flags]:
    """Move the robots ``idx`` of ``state`` to the end of their step and return ``(success,
    collision)``: ``step`` is their ``(psi, v, ux, uy, length)`` (new heading in rad, speed
    in m/s, unit direction, metres to travel), ``contact`` their first contact (m), ``goal``
    their ``(gx, gy)``."""
    if not AVAILABLE:
        return advance_numpy(state, idx, step, contact, goal, tolerance)
    n = len(idx)
    success, collision = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    start = (state.position[idx, 0], state.position[idx, 1])  # all read before any is written
    flat = [np.ascontiguousarray(a, dtype=np.float64) for a in (*start, *step, contact, *goal)]
    rows = np.ascontiguousarray(idx, dtype=np.int64)
    _advance(state.position, state.heading, state.speed, rows, *flat, tolerance, success, collision)
    return success, collision


def advance_numpy(
    state: Motion,
    idx: IntArray,
    step: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray],
    contact: FloatArray,
    goal: tuple[FloatArray, FloatArray],
    tolerance: float,
) -> tuple[Flags, Flags]:
    """:func:`advance` in numpy (the reference)."""
    psi, v, ux, uy, length = step
    px, py = state.position[idx, 0], state.position[idx, 1]
    reach = ray_circle_entry(px, py, ux, uy, goal[0], goal[1], tolerance)
    success = (reach <= length) & (reach <= contact)
    collision = (contact <= length) & ~success
    travel = np.minimum(length, contact)
    state.position[idx, 0] = px + travel * ux
    state.position[idx, 1] = py + travel * uy
    state.heading[idx] = psi
    state.speed[idx] = np.where(collision, 0.0, v)
    return success, collision


@_jit
def _advance(
    position, heading, speed, idx, start_x, start_y, psi, v, ux, uy, length, contact, gx, gy,
    tolerance, success, collision,
):  # type: ignore[no-untyped-def]  # fmt: skip
    r2 = tolerance * tolerance
    for i in range(idx.size):
        success[i], collision[i] = advance_row(
            position, heading, speed, idx[i], start_x[i], start_y[i], psi[i], v[i], ux[i], uy[i],
            length[i], contact[i], gx[i], gy[i], r2,
        )  # fmt: skip


@_jit
def advance_row(position, heading, speed, row, px, py, psi, v, ux, uy, length, hit, gx, gy, r2):  # type: ignore[no-untyped-def]
    """In a kernel: robot ``row``'s end of step (:func:`advance_numpy`'s operations for one
    robot, ``r2`` the goal tolerance squared), written into ``position``, ``heading`` and
    ``speed``; returns ``(success, collision)``."""
    ocx, ocy = gx - px, gy - py  # ray_circle_entry's operations
    b = ocx * ux + ocy * uy
    c = ocx * ocx + ocy * ocy - r2
    disc = b * b - c
    if c <= 0.0:
        reach = 0.0
    elif disc >= 0.0 and b >= 0.0:
        reach = b - math.sqrt(np_max(disc, 0.0))
    else:
        reach = math.inf
    success = reach <= length and reach <= hit
    collision = hit <= length and not success
    travel = np_min(length, hit)
    position[row, 0] = px + travel * ux
    position[row, 1] = py + travel * uy
    heading[row] = psi
    speed[row] = 0.0 if collision else v
    return success, collision
