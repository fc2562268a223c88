"""The lattice room's step, from the executed actions on, as one compiled loop over robots.

:meth:`~navbench.envs.indoor.IndoorNavCore.step` composes its hooks: the swept contact
(:func:`~navbench.envs.arena.contact`), the end of the move
(:func:`~navbench.envs.motion.advance`), the ray fan and the clearance
(:func:`~navbench.envs.arena.readings`, :func:`~navbench.envs.arena.clearance`), the
observation (:func:`~navbench.envs.sensing.observe`) and the reward terms. Each is a compiled
kernel or a few numpy operations on arrays of the stepped robots, so a training loop's step of
eight robots was about 130 us, most of it the Python between them (AMD EPYC Zen 5).

Where the world is the lattice room itself (no subclass hook, nothing moving, the cells
compiled), no robot restarts in the same call and the call names each robot once, in
increasing order, :func:`step` runs them as one loop over the robots, each robot's work done
by those kernels' own per-robot functions with the composed step's floating-point operations
in its order. The turned heading, the speed and the heading's cosine and sine stay numpy's
(numpy's ``cos`` and ``sin`` are not the compiled code's, and the composed step computes them
with numpy), as do the sensor-noise draws. The numbers are the same:
``tests/envs/test_lattice_step.py`` compares both paths on thousands of random steps, bit for
bit.

numba's on-disk cache keys a kernel on its own module's source only: after editing a per-robot
function of ``cell_kernels``, ``motion`` or ``sensing``, clear ``navbench/envs/__pycache__``
(its ``*.nbi`` and ``*.nbc`` files), or this module's kernel keeps the old code.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.compiled import _jit, _loop, np_max, np_min, prange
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

#: Where :func:`prepared` packs each of the config's numbers (the kernels read them so).
(DT, RADIUS, MAX_STEP, TOLERANCE, WIDTH, HEIGHT, RAY_LIMIT, RANGE, GOAL_SCALE, MAX_SPEED, CAP,
 NOISE_STD, PROGRESS, NEG_PROXIMITY, PROXIMITY_DISTANCE, SUCCESS, COLLISION,
 NEG_TIME) = range(18)  # fmt: skip

_UNSET = object()
_NO_NOISE = np.zeros((0, 0))


def prepared(core: Any, base: type) -> NDArray[np.float64] | None:
    """The numbers :func:`step` takes for ``core``, an instance of ``base``
    (:class:`~navbench.envs.indoor.IndoorNavCore`) or of a subclass: made once per core (its
    config is frozen). None where its steps keep the composed path: its class overrides one of
    :data:`HOOKS`, or its cells do not run compiled."""
    numbers = core.__dict__.get("_lattice_numbers", _UNSET)
    if numbers is _UNSET:
        kind = type(core)
        plain = all(getattr(kind, name) is getattr(base, name) for name in HOOKS)
        numbers = core._lattice_numbers = _constants(core) if plain else None
    if numbers is None or not (core.cells.compiled and cell_kernels.AVAILABLE):
        return None
    return numbers  # type: ignore[no-any-return]


def _constants(core: Any) -> NDArray[np.float64]:
    """The config's numbers the kernels read, at their indices (:data:`DT` ...). The negated
    weights are negated here, as the composed step negates them (an integer weight of 0 gives
    +0.0 there, not -0.0)."""
    cfg, w = core.config, core.config.reward
    values = {
        DT: cfg.dt, RADIUS: cfg.robot_radius, MAX_STEP: core._max_step,
        TOLERANCE: cfg.goal_tolerance, WIDTH: cfg.arena_size[0], HEIGHT: cfg.arena_size[1],
        RAY_LIMIT: min(cfg.sensor_range, core.cells.reach), RANGE: cfg.sensor_range,
        GOAL_SCALE: cfg.goal_scale, MAX_SPEED: cfg.max_speed, CAP: core.clearance_cap,
        NOISE_STD: cfg.sensor_noise_std if cfg.sensor_noise_std > 0 else 0.0,
        PROGRESS: w.progress, NEG_PROXIMITY: -w.proximity,
        PROXIMITY_DISTANCE: w.proximity_distance, SUCCESS: w.success, COLLISION: w.collision,
        NEG_TIME: -w.time,
    }  # fmt: skip
    numbers = np.empty(len(values))
    for index, value in values.items():
        numbers[index] = value
    return numbers


def step(
    core: Any, idx: NDArray[np.int64], a: NDArray[np.float64], numbers: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """Step robots ``idx`` of ``core`` (distinct, in increasing order) with executed actions
    ``a`` ``(len(idx), 2)`` and its :func:`prepared` ``numbers``: move, sense and score them as
    the composed step does, into the core's arrays. Returns ``(reward, terminated,
    truncated)``, each ``(N,)`` (0 / False for robots not stepped)."""
    cfg, cells, n = core.config, core.cells, core.num_robots
    psi = (core.heading[idx] + a[:, 1] * cfg.max_turn + math.pi) % (2 * math.pi) - math.pi
    v = clamp(core.speed[idx] + a[:, 0] * cfg.max_accel * cfg.dt, 0.0, cfg.max_speed)
    ux, uy = np.cos(psi), np.sin(psi)
    noisy = numbers[NOISE_STD] > 0.0
    noise = core._sensor_draws.take(idx, core.noise_rngs) if noisy else _NO_NOISE
    reward, terminated, truncated = np.zeros(n), np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    terms = core.reward_terms
    world = (cells.table, cells.slots, cells.nx_padded, cells.ny_padded, cells.pad, cells.nx,
             cells.ny, cells.cell_size, cells.radius, cells.max_ray_cells)  # fmt: skip
    cell_kernels.use_threads(len(idx))
    _step_robots(
        world, numbers, cfg.max_steps, core._ray_cos[0], core._ray_sin[0],
        np.ascontiguousarray(idx, dtype=np.int64), psi, v, ux, uy,
        np.ascontiguousarray(noise, dtype=np.float64), core.position, core.heading, core.speed,
        core.goal, core.steps, core.is_success, core.collision, core.distance, core.clearance,
        core.readings, core.obs, terms["progress"], terms["proximity"], terms["terminal"],
        terms["time"], reward, terminated, truncated,
    )  # fmt: skip
    return reward, terminated, truncated


@_loop
def _step_robots(
    world, numbers, max_steps, ray_cos, ray_sin, rows, psi, v, ux, uy, noise, position,
    heading, speed, goal, steps, is_success, collision, distance, clearance, readings, obs,
    progress, proximity, terminal, time_term, reward, terminated, truncated,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """Robot ``rows[i]``'s contact, move, readings, observation and reward terms, each with the
    composed step's operations (``world``: the cells' layout as :func:`step` passes it)."""
    table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, _ = world
    rr, width, height = numbers[RADIUS], numbers[WIDTH], numbers[HEIGHT]
    reach = radius + rr  # swept_contact_in_box's disc against a cylinder
    r2_swept = reach * reach
    n_swept = math.floor((numbers[MAX_STEP] + 2.0 * rr) / h) + 2
    r2_goal = numbers[TOLERANCE] * numbers[TOLERANCE]
    for i in prange(rows.size):
        row = rows[i]
        px, py = position[row, 0], position[row, 1]
        length = v[i] * numbers[DT]
        hit = _swept_at(
            table, slots, nx_padded, ny_padded, pad, nx, ny, h, r2_swept, row, px, py, ux[i],
            uy[i], length, rr, n_swept,
        )  # fmt: skip
        wall = _box_exit(px, py, ux[i], uy[i], rr, width - rr, rr, height - rr)
        won, crashed = advance_row(
            position, heading, speed, row, px, py, psi[i], v[i], ux[i], uy[i], length,
            hit if hit <= wall else wall, goal[row, 0], goal[row, 1], r2_goal,
        )  # fmt: skip
        steps[row] += 1
        is_success[row], collision[row] = won, crashed
        terminated[row] = won or crashed
        truncated[row] = steps[row] >= max_steps and not terminated[row]
        before = distance[row]
        _sense_row(world, numbers, ray_cos, ray_sin, row, ux[i], uy[i], noise, i, position,
                   speed, goal, distance, clearance, readings, obs)  # fmt: skip
        gained = numbers[PROGRESS] * (before - distance[row])
        nearness = 1.0 - clearance[row] / numbers[PROXIMITY_DISTANCE]
        near = numbers[NEG_PROXIMITY] * np_min(np_max(nearness, 0.0), 1.0)
        end = numbers[SUCCESS] * (1.0 if won else 0.0) - numbers[COLLISION] * (
            1.0 if crashed else 0.0
        )
        progress[row], proximity[row], terminal[row] = gained, near, end
        time_term[row] = numbers[NEG_TIME]
        reward[row] = 0.0 + gained + near + end + numbers[NEG_TIME]


@_jit
def _sense_row(
    world, numbers, ray_cos, ray_sin, row, c, s, noise, noise_at, position, speed, goal,
    distance, clearance, readings, obs,
):  # type: ignore[no-untyped-def]  # fmt: skip
    """Robot ``row``'s readings (its fan of rays: its heading, cosine ``c`` and sine ``s``,
    turned by each ray angle), clearance and observation at its position, as
    ``IndoorNavCore._sense`` makes them (sensor-noise draws row ``noise_at``)."""
    table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, max_cells = world
    rr, width, height, cap = numbers[RADIUS], numbers[WIDTH], numbers[HEIGHT], numbers[CAP]
    sensor_range, r2_ray = numbers[RANGE], radius * radius
    x, y = position[row, 0], position[row, 1]
    for j in range(ray_cos.size):
        dx = c * ray_cos[j] - s * ray_sin[j]
        dy = s * ray_cos[j] + c * ray_sin[j]
        t = _cast(
            table, slots, nx_padded, ny_padded, pad, h, r2_ray, numbers[RAY_LIMIT], max_cells,
            row, x, y, dx, dy,
        )  # fmt: skip
        wall = _box_exit(x, y, dx, dy, 0.0, width, 0.0, height)
        readings[row, j] = np_min(t if t <= wall else wall, sensor_range)
    sense_cap = cap + rr  # the clearance query's cap, as _sense asks it
    nearest = _clearance_at(
        table, slots, nx_padded, ny_padded, pad, nx, ny, h, radius, row, x, y, sense_cap,
        math.floor(2.0 * sense_cap / h) + 2,
    )  # fmt: skip
    across = x if x <= width - x else width - x
    along = y if y <= height - y else height - y
    wall = across if across <= along else along
    observe_row(
        obs, distance, clearance, row, x, y, c, s, goal[row, 0], goal[row, 1],
        nearest if nearest <= wall else wall, speed[row], readings, row, noise, noise_at,
        sensor_range, numbers[GOAL_SCALE], numbers[MAX_SPEED], rr, cap, numbers[NOISE_STD],
    )  # fmt: skip
