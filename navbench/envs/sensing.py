"""What an IndoorNav robot's sensors give it: the observation row from its pose, its goal, its
range readings and its clearance.

For robots ``idx`` at ``(x, y)`` with heading cosine and sine ``(c, s)``, goal ``(gx, gy)``,
readings ``r_j`` (m, at most the sensor range) and nearest obstacle surface ``nearest`` (m,
from the robot's centre):

* ``distance = hypot(gx - x, gy - y)``; the goal's bearing in the robot's frame as
  ``sin_b = left / distance``, ``cos_b = forward / distance`` with ``forward = c dx + s dy``,
  ``left = c dy - s dx`` (``0, 1`` at the goal itself);
* ``clearance = clamp(nearest - robot_radius, 0, cap)``;
* the observation row: ``r_j / range`` (plus ``std * noise_j``, clipped to [0, 1], under sensor
  noise), ``min(distance / goal_scale, 1)``, ``sin_b``, ``cos_b``, ``speed / max_speed``.

:func:`observe` writes them with one compiled loop where numba is (a step's tail was a dozen
numpy operations on ``(N, 12)`` arrays and fancy-indexed writes: ~0.3 ms at N = 1 024, ~35 us at
N = 1); :func:`observe_numpy` is the reference and the fallback, with the same floating-point
operations in the same order (so the same numbers, tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from navbench.compiled import AVAILABLE, _jit, np_max, np_min
from navbench.envs.geometry import clamp

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Scales:
    """The constants of the observation: sensor range, goal-distance and speed scales (m,
    m, m/s), the robot's radius and the clearance cap (m), the sensor noise's std."""

    sensor_range: float
    goal_scale: float
    max_speed: float
    robot_radius: float
    clearance_cap: float
    noise_std: float


@dataclass
class SensedState:
    """The arrays :func:`observe` writes, rows by robot: ``obs`` (N, R + 4) float32, and
    ``distance``, ``clearance`` (N,) in m."""

    obs: NDArray[np.float32]
    distance: FloatArray
    clearance: FloatArray


def observe(
    out: SensedState,
    idx: IntArray,
    pose: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    goal: tuple[FloatArray, FloatArray],
    readings: FloatArray,
    nearest: FloatArray,
    speed: FloatArray,
    noise: FloatArray | None,
    scales: Scales,
) -> None:
    """Write the rows ``idx`` of ``out`` (see the module docstring): ``pose`` is ``(x, y, c,
    s)`` of the robots ``idx`` (m, m, heading cosine and sine), ``goal`` their ``(gx, gy)``,
    ``readings`` ``(B, R)`` and ``nearest`` ``(B,)`` in m, ``speed`` theirs (m/s), ``noise``
    ``(B, R)`` standard normals when ``scales.noise_std > 0``."""
    if not AVAILABLE:
        observe_numpy(out, idx, pose, goal, readings, nearest, speed, noise, scales)
        return
    flat = [np.ascontiguousarray(a, dtype=np.float64) for a in (*pose, *goal, nearest, speed)]
    noisy = scales.noise_std > 0 and noise is not None
    draws = np.ascontiguousarray(noise if noisy else np.zeros((0, 0)), dtype=np.float64)
    _observe(
        out.obs, out.distance, out.clearance, np.ascontiguousarray(idx, dtype=np.int64),
        *flat, np.ascontiguousarray(readings, dtype=np.float64), draws,
        scales.sensor_range, scales.goal_scale, scales.max_speed, scales.robot_radius,
        scales.clearance_cap, scales.noise_std if noisy else 0.0,
    )  # fmt: skip


def observe_numpy(
    out: SensedState,
    idx: IntArray,
    pose: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    goal: tuple[FloatArray, FloatArray],
    readings: FloatArray,
    nearest: FloatArray,
    speed: FloatArray,
    noise: FloatArray | None,
    scales: Scales,
) -> None:
    """:func:`observe` in numpy (the reference)."""
    x, y, c, s = pose
    out.clearance[idx] = clamp(nearest - scales.robot_radius, 0.0, scales.clearance_cap)
    gdx, gdy = goal[0] - x, goal[1] - y
    dist = np.hypot(gdx, gdy)
    out.distance[idx] = dist
    forward = c * gdx + s * gdy
    left = c * gdy - s * gdx
    safe = np.where(dist > 0.0, dist, 1.0)
    sin_b = np.where(dist > 0.0, left / safe, 0.0)
    cos_b = np.where(dist > 0.0, forward / safe, 1.0)
    normalised = readings / scales.sensor_range
    if scales.noise_std > 0 and noise is not None:
        normalised = clamp(normalised + scales.noise_std * noise, 0.0, 1.0)
    r = readings.shape[1]
    obs = out.obs
    obs[idx, :r] = normalised
    obs[idx, r] = np.minimum(dist / scales.goal_scale, 1.0)
    obs[idx, r + 1] = sin_b
    obs[idx, r + 2] = cos_b
    obs[idx, r + 3] = speed / scales.max_speed


@_jit
def _observe(
    obs, distance, clearance, idx, x, y, c, s, gx, gy, nearest, speed, readings, noise,
    sensor_range, goal_scale, max_speed, robot_radius, cap, noise_std,
):  # type: ignore[no-untyped-def]  # fmt: skip
    for i in range(idx.size):
        observe_row(
            obs, distance, clearance, idx[i], x[i], y[i], c[i], s[i], gx[i], gy[i], nearest[i],
            speed[i], readings, i, noise, i, sensor_range, goal_scale, max_speed, robot_radius,
            cap, noise_std,
        )  # fmt: skip


@_jit
def observe_row(
    obs, distance, clearance, row, x, y, c, s, gx, gy, nearest, speed, readings, at, noise,
    noise_at, sensor_range, goal_scale, max_speed, robot_radius, cap, noise_std,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """In a kernel: row ``row`` of ``obs``, ``distance`` and ``clearance`` for one robot
    (:func:`observe_numpy`'s operations), its readings row ``at`` of ``readings`` and, when
    ``noise_std > 0``, its draws row ``noise_at`` of ``noise``."""
    rays = readings.shape[1]
    clearance[row] = np_min(np_max(nearest - robot_radius, 0.0), cap)
    gdx = gx - x
    gdy = gy - y
    dist = math.hypot(gdx, gdy)
    distance[row] = dist
    forward = c * gdx + s * gdy
    left = c * gdy - s * gdx
    sin_b, cos_b = (left / dist, forward / dist) if dist > 0.0 else (0.0, 1.0)
    for j in range(rays):
        value = readings[at, j] / sensor_range
        if noise_std > 0.0:
            value = np_min(np_max(value + noise_std * noise[noise_at, j], 0.0), 1.0)
        obs[row, j] = value
    obs[row, rays] = np_min(dist / goal_scale, 1.0)
    obs[row, rays + 1] = sin_b
    obs[row, rays + 2] = cos_b
    obs[row, rays + 3] = speed / max_speed
