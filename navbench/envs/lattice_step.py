"""The lattice room's step, from the executed actions on, as one compiled loop over robots.

:meth:`~navbench.envs.indoor.IndoorNavCore.step` composes its hooks: the swept contact
(:func:`~navbench.envs.arena.contact`), the end of the move
(:func:`~navbench.envs.motion.advance`), the ray fan and the clearance
(:func:`~navbench.envs.arena.readings`, :func:`~navbench.envs.arena.clearance`), the
observation (:func:`~navbench.envs.sensing.observe`) and the reward terms. Each is a compiled
kernel or a few numpy operations on arrays of the stepped robots, so a training loop's step of
eight robots was about 130 us, most of it the Python between them (AMD EPYC Zen 5).

Where the world is the lattice room itself (no subclass hook, nothing moving, the cells
compiled) and no robot restarts in the same call, :func:`step` runs them as one loop over the
robots, each robot's work done by those kernels' own per-robot functions with the composed
step's floating-point operations in its order. The turned heading, the speed and the heading's
cosine and sine stay numpy's (numpy's ``cos`` and ``sin`` are not the compiled code's, and the
composed step computes them with numpy), as do the sensor-noise draws. The numbers are the
same: ``tests/envs/test_lattice_step.py`` compares both paths on thousands of random steps, bit
for bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.compiled import _loop, np_max, np_min, prange
from navbench.envs import cell_kernels
from navbench.envs.cell_kernels import _box_exit, _cast, _clearance_at, _swept_at
from navbench.envs.geometry import clamp
from navbench.envs.motion import advance_row
from navbench.envs.sensing import observe_row

#: The core's methods this path replaces: a world that overrides one keeps the composed step.
HOOKS = (
    "_move",
    "_sense",
    "_reward_terms",
    "_static_contact",
    "_static_readings",
    "_static_clearance",
    "_moving_contact",
    "_moving_readings",
    "_moving_clearance",
)


_UNSET = object()


def prepared(core: Any, base: type) -> NDArray[np.float64] | None:
    """The constants :func:`step` takes for ``core`` (an
    :class:`~navbench.envs.indoor.IndoorNavCore`, ``base``; made once per core: its config is
    frozen), or None where its steps keep the composed path: one of :data:`HOOKS` overridden,
    or its cells not compiled."""
    numbers = core.__dict__.get("_lattice_numbers", _UNSET)
    if numbers is _UNSET:
        kind = type(core)
        plain = all(getattr(kind, name) is getattr(base, name) for name in HOOKS)
        numbers = core._lattice_numbers = _constants(core) if plain else None
    if numbers is None or not (core.cells.compiled and cell_kernels.AVAILABLE):
        return None
    return numbers  # type: ignore[no-any-return]


def _constants(core: Any) -> NDArray[np.float64]:
    """The config's numbers :func:`_step_robots` reads, packed in its order."""
    cfg, w = core.config, core.config.reward
    width, height = cfg.arena_size
    noise_std = cfg.sensor_noise_std if cfg.sensor_noise_std > 0 else 0.0
    return np.array([
        cfg.dt, cfg.robot_radius, core._max_step, cfg.goal_tolerance, width, height,
        min(cfg.sensor_range, core.cells.reach), cfg.sensor_range, cfg.goal_scale, cfg.max_speed,
        core.clearance_cap, noise_std, w.progress, w.proximity, w.proximity_distance, w.success,
        w.collision, w.time,
    ])  # fmt: skip


def step(
    core: Any, idx: NDArray[np.int64], a: NDArray[np.float64], numbers: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """Step robots ``idx`` of ``core`` with executed actions ``a`` ``(len(idx), 2)`` and its
    :func:`prepared` ``numbers``: move, sense and score them as the composed step does, into
    the core's arrays. Returns ``(reward, terminated, truncated)``, each ``(N,)`` (0 / False
    for robots not stepped)."""
    cfg, cells, n = core.config, core.cells, core.num_robots
    psi = (core.heading[idx] + a[:, 1] * cfg.max_turn + math.pi) % (2 * math.pi) - math.pi
    v = clamp(core.speed[idx] + a[:, 0] * cfg.max_accel * cfg.dt, 0.0, cfg.max_speed)
    ux, uy = np.cos(psi), np.sin(psi)
    noisy = numbers[11] > 0.0
    noise = core._sensor_draws.take(idx, core.noise_rngs) if noisy else _NO_NOISE
    reward, terminated, truncated = np.zeros(n), np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    terms = core.reward_terms
    cell_kernels.use_threads(len(idx))
    _step_robots(
        cells.table, cells.slots, cells.nx_padded, cells.ny_padded, cells.pad, cells.nx,
        cells.ny, cells.cell_size, cells.radius, cells.max_ray_cells, numbers, cfg.max_steps,
        core._ray_cos[0], core._ray_sin[0], np.ascontiguousarray(idx, dtype=np.int64), psi, v,
        ux, uy, np.ascontiguousarray(noise, dtype=np.float64), core.position, core.heading,
        core.speed, core.goal, core.steps, core.is_success, core.collision, core.distance,
        core.clearance, core.readings, core.obs, terms["progress"], terms["proximity"],
        terms["terminal"], terms["time"], reward, terminated, truncated,
    )  # fmt: skip
    return reward, terminated, truncated


_NO_NOISE = np.zeros((0, 0))


@_loop
def _step_robots(
    table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, max_cells, numbers, max_steps,
    ray_cos, ray_sin, rows, psi, v, ux, uy, noise, position, heading, speed, goal, steps,
    is_success, collision, distance, clearance, readings, obs, progress, proximity, terminal,
    time, reward, terminated, truncated,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """Robot ``rows[i]``'s contact, move, readings, observation and reward terms (``numbers``
    as :func:`step` packs them), each with the composed step's operations."""
    dt, rr, max_step, tolerance, width, height = (
        numbers[0],
        numbers[1],
        numbers[2],
        numbers[3],
        numbers[4],
        numbers[5],
    )
    limit, sensor_range, goal_scale = numbers[6], numbers[7], numbers[8]
    max_speed, cap, noise_std = numbers[9], numbers[10], numbers[11]
    w_progress, w_proximity, proximity_distance = numbers[12], numbers[13], numbers[14]
    w_success, w_collision, w_time = numbers[15], numbers[16], numbers[17]
    reach = radius + rr  # swept_contact_in_box's disc against a cylinder
    r2_swept = reach * reach
    n_swept = math.floor((max_step + 2.0 * rr) / h) + 2
    r2_ray = radius * radius
    sense_cap = cap + rr  # the clearance query's cap, as IndoorNavCore._sense asks it
    n_clear = math.floor(2.0 * sense_cap / h) + 2
    for i in prange(rows.size):
        row = rows[i]
        px, py = position[row, 0], position[row, 1]
        length = v[i] * dt
        hit = _swept_at(
            table, slots, nx_padded, ny_padded, pad, nx, ny, h, r2_swept, row, px, py, ux[i],
            uy[i], length, rr, n_swept,
        )  # fmt: skip
        wall = _box_exit(px, py, ux[i], uy[i], rr, width - rr, rr, height - rr)
        hit = hit if hit <= wall else wall
        gx, gy = goal[row, 0], goal[row, 1]
        won, crashed = advance_row(
            position, heading, speed, row, px, py, psi[i], v[i], ux[i], uy[i], length, hit, gx,
            gy, tolerance * tolerance,
        )  # fmt: skip
        steps[row] += 1
        is_success[row], collision[row] = won, crashed
        terminated[row] = won or crashed
        truncated[row] = steps[row] >= max_steps and not terminated[row]
        before = distance[row]
        x, y, c, s = position[row, 0], position[row, 1], ux[i], uy[i]
        for j in range(ray_cos.size):  # the fan: the heading turned by each ray angle
            dx = c * ray_cos[j] - s * ray_sin[j]
            dy = s * ray_cos[j] + c * ray_sin[j]
            t = _cast(
                table, slots, nx_padded, ny_padded, pad, h, r2_ray, limit, max_cells, row, x,
                y, dx, dy,
            )  # fmt: skip
            wall = _box_exit(x, y, dx, dy, 0.0, width, 0.0, height)
            readings[row, j] = np_min(t if t <= wall else wall, sensor_range)
        near = _clearance_at(
            table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, row, x, y, sense_cap,
            n_clear,
        )  # fmt: skip
        across = x if x <= width - x else width - x
        along = y if y <= height - y else height - y
        wall = across if across <= along else along
        observe_row(
            obs, distance, clearance, row, x, y, c, s, gx, gy, near if near <= wall else wall,
            speed[row], readings, row, noise, i, sensor_range, goal_scale, max_speed, rr, cap,
            noise_std,
        )  # fmt: skip
        gained = w_progress * (before - distance[row])
        near_term = -w_proximity * np_min(
            np_max(1.0 - clearance[row] / proximity_distance, 0.0), 1.0
        )
        end = w_success * (1.0 if won else 0.0) - w_collision * (1.0 if crashed else 0.0)
        progress[row], proximity[row], terminal[row], time[row] = gained, near_term, end, -w_time
        reward[row] = 0.0 + gained + near_term + end + -w_time
