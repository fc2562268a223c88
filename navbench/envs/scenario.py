"""Scenarios of IndoorNav: obstacle layout, start, goal and initial heading/speed of an episode.

A scenario is drawn from one robot's ``numpy.random.Generator`` as one vector of uniforms
(``rng.random(2 + n_sites + 4 * SPAWN_PAIRS)``), so the same seed always gives the same scenario
whether the robot runs alone or among many:

1. ``u[0]``: the obstacle count, if ``n_obstacles`` is a range (inclusive, uniform);
2. ``u[1 : 1 + n_sites]``: one key per lattice site; the cylinders occupy the sites with the
   smallest keys (a uniform draw without replacement);
3. ``u[1 + n_sites]``: the heading, uniform in [-pi, pi). The initial speed is 0;
4. the rest: :data:`SPAWN_PAIRS` candidate (start, goal) pairs, uniform over the arena shrunk
   by ``robot_radius + spawn_clearance``; the first pair whose two points lie at least
   ``min_start_goal_distance`` apart and both clear every cylinder by ``robot_radius +
   spawn_clearance`` (robot centre to cylinder surface) is used -- rejection sampling, so
   uniform over valid pairs; if none is valid, another batch is drawn.

``reset(options=...)`` may fix any of ``obstacles``, ``start``, ``goal``, ``heading`` and
``speed``; what is not fixed is drawn as above (a given start or goal is kept and only its
partner is drawn).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.compiled import PARALLEL_MIN_ROBOTS
from navbench.envs import cell_kernels
from navbench.envs.config import IndoorNavConfig
from navbench.envs.geometry import EMPTY_SLOT, ObstacleCells
from navbench.envs.pcg64_rows import uniform_rows

#: Candidate (start, goal) pairs drawn per batch of the rejection sampler.
SPAWN_PAIRS = 256
#: Batches tried before giving up on a layout (practically unreachable for the paper's settings).
MAX_SPAWN_BATCHES = 64
#: Pairs far enough apart checked first (one batch); the rest only for robots still without one.
LEADING_PAIRS = 16
SCENARIO_KEYS = ("obstacles", "start", "goal", "heading", "speed")

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Scenario:
    """One episode's world. Positions in metres, heading in radians, speed in m/s."""

    obstacles: NDArray[np.float64]  # (M, 2) cylinder centres
    start: NDArray[np.float64]  # (2,)
    goal: NDArray[np.float64]  # (2,)
    heading: float
    speed: float = 0.0


@dataclass(frozen=True)
class ScenarioBatch:
    """Scenarios of B robots as arrays. Layouts drawn on the lattice are the rows of
    ``occupied`` (B, n_sites); ``explicit`` maps a batch index to the ``(M, 2)`` centres given
    through ``reset(options=...)``. ``start`` and ``goal`` are ``(B, 2)`` (m), ``heading``
    ``(B,)`` (rad), ``speed`` ``(B,)`` (m/s)."""

    occupied: NDArray[np.bool_]
    explicit: dict[int, NDArray[np.float64]]
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    heading: NDArray[np.float64]
    speed: NDArray[np.float64]


def lattice_sites(config: IndoorNavConfig) -> NDArray[np.float64]:
    """Centres ``(n_sites, 2)`` of the obstacle lattice: ``pitch/2 + k*pitch`` on each axis,
    ordered x-major."""
    nx, ny = config.sites_per_axis
    pitch = config.lattice_pitch
    xs = pitch / 2 + pitch * np.arange(nx)
    ys = pitch / 2 + pitch * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def check_scenario_options(options: Mapping[str, Any], config: IndoorNavConfig) -> dict[str, Any]:
    """Validate an explicit (possibly partial) scenario; returns it as numpy values.

    Raises ``ValueError`` naming the option for an unknown key, a wrong shape, a point outside
    the arena, a non-finite number or a negative speed.
    """
    unknown = sorted(set(options) - set(SCENARIO_KEYS))
    if unknown:
        raise ValueError(
            f"options: unknown scenario key(s) {', '.join(unknown)}; "
            f"allowed: {', '.join(SCENARIO_KEYS)}"
        )
    width, height = config.arena_size
    out: dict[str, Any] = {}
    if "obstacles" in options:
        obstacles = np.asarray(options["obstacles"], dtype=np.float64)
        if obstacles.size == 0:
            obstacles = obstacles.reshape(0, 2)
        if obstacles.ndim != 2 or obstacles.shape[1] != 2 or not np.isfinite(obstacles).all():
            raise ValueError("options.obstacles: must be a list of finite [x, y] centres")
        out["obstacles"] = obstacles
    for key in ("start", "goal"):
        if key in options:
            point = np.asarray(options[key], dtype=np.float64)
            if point.shape != (2,) or not np.isfinite(point).all():
                raise ValueError(f"options.{key}: must be a finite [x, y] point")
            if not (0.0 <= point[0] <= width and 0.0 <= point[1] <= height):
                raise ValueError(
                    f"options.{key}: {point.tolist()} lies outside the {width:g}x{height:g} m arena"
                )
            out[key] = point
    if "heading" in options:
        heading = float(options["heading"])
        if not math.isfinite(heading):
            raise ValueError("options.heading: must be a finite angle in radians")
        out["heading"] = heading
    if "speed" in options:
        speed = float(options["speed"])
        if not (0.0 <= speed <= config.max_speed):
            raise ValueError(f"options.speed: must be in [0, max_speed={config.max_speed}]")
        out["speed"] = speed
    return out


class ScenarioSampler:
    """Draws scenarios for a batch of robots and loads their layouts into ``cells``.

    Args:
        config: the environment parameters.
        cells: the per-robot obstacle grid that the drawn layouts are written into.
    """

    def __init__(self, config: IndoorNavConfig, cells: ObstacleCells) -> None:
        self.config = config
        self.cells = cells
        self.sites = lattice_sites(config)
        self.margin = config.robot_radius + config.spawn_clearance
        self._lattice_shape = cells.lattice_shape(self.sites)

    def sample(
        self,
        robots: NDArray[np.int64],
        rngs: Sequence[np.random.Generator],
        options: Sequence[Mapping[str, Any] | None],
    ) -> ScenarioBatch:
        """One scenario per robot (``rngs[i]`` and ``options[i]`` belong to ``robots[i]``)."""
        cfg = self.config
        fixed = [check_scenario_options(o, cfg) if o else {} for o in options]
        n_sites = len(self.sites)
        world = self.cells.num_robots  # sizes the kernels' threads: see use_threads
        draws = uniform_rows(rngs, 2 + n_sites + 4 * SPAWN_PAIRS, world)  # rngs[i].random(...)
        count = cfg.n_obstacles
        if isinstance(count, tuple):
            counts = count[0] + np.floor(draws[:, 0] * (count[1] - count[0] + 1)).astype(int)
        else:
            counts = np.full(len(rngs), count)
        keys = draws[:, 1 : 1 + n_sites]
        explicit = {i: f["obstacles"] for i, f in enumerate(fixed) if "obstacles" in f}
        occupied = self._load_layouts(robots, keys, counts, explicit)
        for robot, f in zip(robots, fixed, strict=True):
            if "start" in f:
                self._check_start(int(robot), f["start"])
        headings = -math.pi + 2.0 * math.pi * draws[:, 1 + n_sites]
        found, starts, goals = self._first_valid_pairs(robots, draws[:, 2 + n_sites :], fixed)
        for i in np.flatnonzero(~found):
            batches = 1
            while not found[i]:
                if batches >= MAX_SPAWN_BATCHES:
                    raise RuntimeError(
                        "could not place a start and goal "
                        f"{cfg.min_start_goal_distance} m apart in free space after "
                        f"{batches * SPAWN_PAIRS} tries; lower n_obstacles or "
                        "min_start_goal_distance"
                    )
                extra = rngs[i].random((1, 4 * SPAWN_PAIRS))
                ok, start, goal = self._first_valid_pairs(
                    robots[i : i + 1], extra, fixed[i : i + 1]
                )
                found[i], starts[i], goals[i] = ok[0], start[0], goal[0]
                batches += 1
        speeds = np.zeros(len(robots))
        for i, f in enumerate(fixed):
            if f:
                headings[i] = f.get("heading", headings[i])
                speeds[i] = f.get("speed", 0.0)
        return ScenarioBatch(occupied, explicit, starts, goals, headings, speeds)

    def _load_layouts(
        self,
        robots: NDArray[np.int64],
        keys: NDArray[np.float64],
        counts: NDArray[np.int64],
        explicit: Mapping[int, NDArray[np.float64]],
    ) -> NDArray[np.bool_]:
        """Which lattice sites ``(B, n_sites)`` each robot's layout occupies (a site is when
        its key is among the robot's ``counts[i]`` smallest), loaded into the cells with the
        ``explicit`` layouts (by row) in their place."""
        cells, shape = self.cells, self._lattice_shape
        whole = shape is not None and cells.slots == 1 and shape == (cells.nx, cells.ny)
        if keys.shape[1] and not explicit and whole and cells.compiled and cell_kernels.AVAILABLE:
            occupied = np.empty(keys.shape, dtype=np.bool_)
            # a big world's resets are a big call; a robot named twice keeps one thread (the
            # kernel writes each named robot's cells: in order, the last one stays)
            world = cells.num_robots
            if world >= PARALLEL_MIN_ROBOTS and len(np.unique(robots)) < len(robots):
                world = 1
            cell_kernels.use_threads(world)
            cell_kernels.lattice_layouts(
                cells.table, cells.nx_padded, cells.ny_padded, cells.pad,
                np.ascontiguousarray(robots, dtype=np.int64), np.ascontiguousarray(keys),
                counts.astype(np.int64), self.sites, *shape, EMPTY_SLOT, occupied,
            )  # fmt: skip
            return occupied
        if keys.shape[1]:
            threshold = np.sort(keys, axis=1)[np.arange(len(keys)), np.maximum(counts - 1, 0)]
            occupied = (keys <= threshold[:, None]) & (counts[:, None] > 0)
        else:
            occupied = np.zeros(keys.shape, dtype=bool)
        if explicit or shape is None:
            layouts = [explicit.get(i, self.sites[row]) for i, row in enumerate(occupied)]
            cells.set_obstacles(robots, layouts)
        else:
            cells.set_lattice(robots, occupied, self.sites, shape)
        return occupied

    def _first_valid_pairs(
        self,
        robots: NDArray[np.int64],
        uniforms: NDArray[np.float64],
        fixed: Sequence[Mapping[str, Any]],
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
        """The first valid (start, goal) among each robot's candidate pairs (``uniforms`` holds
        ``4 * SPAWN_PAIRS`` uniforms per robot: x, y of the start, x, y of the goal).

        Returns ``(found (B,), starts (B, 2), goals (B, 2))``; rows not found are meaningless.
        """
        if self.cells.compiled and cell_kernels.AVAILABLE and not any(fixed):
            return self._first_valid_pairs_compiled(robots, uniforms)
        width, height = self.config.arena_size
        m = self.margin
        u = uniforms.reshape(len(robots), SPAWN_PAIRS, 4)
        # planes (B, P) of start x, start y, goal x, goal y (whole planes: fast broadcasting)
        pairs = np.empty((4, len(robots), SPAWN_PAIRS))
        for k, extent in enumerate((width, height, width, height)):
            pairs[k] = m + (extent - 2 * m) * u[..., k]
        for i, f in enumerate(fixed):
            if "start" in f:
                pairs[0:2, i, :] = f["start"][:, None]
            if "goal" in f:
                pairs[2:4, i, :] = f["goal"][:, None]
        ex, ey = pairs[0] - pairs[2], pairs[1] - pairs[3]
        apart = ex * ex + ey * ey >= self.config.min_start_goal_distance**2
        # Only pairs far enough apart are checked against the cylinders: first the leading few
        # of each robot (enough almost always), then, for robots without a valid one, the rest.
        rank = np.cumsum(apart, axis=1)
        valid = self._clear_pairs(robots, pairs, apart & (rank <= LEADING_PAIRS), fixed)
        retry = ~valid.any(axis=1)
        if retry.any():
            later = apart & (rank > LEADING_PAIRS) & retry[:, None]
            valid |= self._clear_pairs(robots, pairs, later, fixed)
        first = pairs[:, np.arange(len(robots)), np.argmax(valid, axis=1)].T
        found = valid.any(axis=1)
        for i, f in enumerate(fixed):
            if "start" in f and "goal" in f:
                found[i] = True
        return found, first[:, :2].copy(), first[:, 2:].copy()

    def _first_valid_pairs_compiled(
        self, robots: NDArray[np.int64], uniforms: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`_first_valid_pairs` without given points, compiled
        (:func:`~navbench.envs.cell_kernels.first_valid_pairs`: the same pairs)."""
        width, height = self.config.arena_size
        found = np.empty(len(robots), dtype=np.bool_)
        pairs = np.zeros((len(robots), 4))
        cell_kernels.use_threads(self.cells.num_robots)  # a big world's resets
        cell_kernels.first_valid_pairs(
            *cell_kernels.clearance_args(self.cells),
            np.ascontiguousarray(robots, dtype=np.int64),
            np.ascontiguousarray(uniforms, dtype=np.float64),
            float(width),
            float(height),
            self.margin,
            self.config.min_start_goal_distance**2,
            found,
            pairs,
        )
        return found, pairs[:, :2].copy(), pairs[:, 2:].copy()

    def _clear_pairs(
        self,
        robots: NDArray[np.int64],
        pairs: NDArray[np.float64],
        candidates: NDArray[np.bool_],
        fixed: Sequence[Mapping[str, Any]],
    ) -> NDArray[np.bool_]:
        """Which ``candidates`` (B, P) of the pairs (planes ``(4, B, P)``) have both drawn points
        clear of the cylinders."""
        m = self.margin
        ib, ip = np.nonzero(candidates)
        owner = np.asarray(robots, dtype=np.int64)[ib]
        # one clearance query for the starts and the goals together (given points pass)
        px = np.concatenate([pairs[0, ib, ip], pairs[2, ib, ip]])
        py = np.concatenate([pairs[1, ib, ip], pairs[3, ib, ip]])
        clear = self.cells.clearance(np.concatenate([owner, owner]), px, py, m) >= m
        given_start = np.array(["start" in f for f in fixed], dtype=bool)[ib]
        given_goal = np.array(["goal" in f for f in fixed], dtype=bool)[ib]
        valid = np.zeros(candidates.shape, dtype=bool)
        valid[ib, ip] = (clear[: ib.size] | given_start) & (clear[ib.size :] | given_goal)
        return valid

    def _check_start(self, robot: int, point: NDArray[np.float64]) -> None:
        """A given start must leave the robot's disc clear of every cylinder and wall."""
        r = self.config.robot_radius
        width, height = self.config.arena_size
        clear = self.cells.clearance(np.array([robot]), point[:1].copy(), point[1:].copy(), r)[0]
        inside = r <= point[0] <= width - r and r <= point[1] <= height - r
        if clear < r or not inside:
            raise ValueError(
                f"options.start: the robot (radius {r} m) at {point.tolist()} overlaps an "
                "obstacle or a wall; move it into free space"
            )


class Layouts(Sequence[FloatArray]):
    """The obstacle centres of each robot's episode: ``layouts[i]`` is an ``(M_i, 2)`` array
    (m), built on demand from the lattice occupancy (or the explicit centres given)."""

    def __init__(self, sites: FloatArray, num_robots: int) -> None:
        self.sites = sites
        self.occupied = np.zeros((num_robots, len(sites)), dtype=bool)
        self.explicit: dict[int, FloatArray] = {}

    def assign(self, robots: IntArray, batch: ScenarioBatch) -> None:
        """Take the layouts of ``batch`` for ``robots``."""
        self.occupied[robots] = batch.occupied
        if self.explicit:
            for robot in robots.tolist():
                self.explicit.pop(robot, None)
        for i, centres in batch.explicit.items():
            self.explicit[int(robots[i])] = centres

    def __getitem__(self, robot: int) -> FloatArray:  # type: ignore[override]
        robot = int(robot)
        if robot in self.explicit:
            return self.explicit[robot]
        return self.sites[self.occupied[robot]]

    def __len__(self) -> int:
        return len(self.occupied)
