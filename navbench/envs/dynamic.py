"""IndoorNavDynamic-v0: IndoorNav's room with pedestrians walking through it.

Everything of IndoorNav-v0 holds (arena, lattice cylinders, kinematics, sensors, observation,
reward, faults, seeding), plus ``n_pedestrians`` walkers per robot's world:

* a pedestrian is a disc of ``pedestrian_radius`` (0.3 m) walking straight at its own speed,
  drawn uniformly from ``pedestrian_speed`` (0.5-1.5 m/s) at the episode's start, with a
  uniform heading, placed uniformly where it clears every cylinder and wall and stays
  ``pedestrian_spawn_distance`` (3 m) from the robot's start and from the goal;
* each step every pedestrian moves ``speed * dt`` along its heading, unless that step would
  touch a wall or a cylinder (its disc swept along the step): then it stays and turns away, by
  ``pi + PEDESTRIAN_TURN`` rad (a deterministic turn, so a scenario is fixed by its seed);
  pedestrians pass through each other and ignore the robot;
* the robot's rays see pedestrians (ray-disc intersection), its clearance counts them, and the
  robot's disc touching a pedestrian's during a step is a collision (the relative motion of the
  two discs over the step is checked, so a pedestrian walking into a standing robot counts):
  the episode ends as it does on a cylinder;
* ``info["pedestrians"]`` holds their positions ``(N, n_pedestrians, 2)`` (m).

Pedestrians are drawn from a generator of their own, derived from the robot's seed (the second
child of ``SeedSequence(seed)``), after the robot's start and goal are known: a seed fixes the
whole scenario, the walkers' paths included, and the robot's scenarios (start, goal,
cylinders) are those IndoorNav-v0 draws for the same seed. Walkers move without faults or
noise.
The oracle's static-map plan does not apply here (SPL is reported as not applicable).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs.config import IndoorNavConfig, _require, param
from navbench.envs.geometry import ray_circle_entry
from navbench.envs.indoor import IndoorNavCore
from navbench.envs.scenario import ScenarioBatch

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
#: Extra turn (rad) beyond reversing when a pedestrian's step is blocked.
PEDESTRIAN_TURN = 0.7
#: Spawn candidates drawn at a time, and blocks tried before a spawn error.
SPAWN_BLOCK, SPAWN_BLOCKS = 32, 50


@dataclass(frozen=True)
class DynamicNavConfig(IndoorNavConfig):
    """IndoorNav's parameters plus the pedestrians' (units: m, m/s)."""

    n_pedestrians: int = param(8, "walkers per robot's world", ge=0, le=100)
    pedestrian_radius: float = param(0.3, "a walker's disc radius (m)", gt=0)
    pedestrian_speed: tuple[float, float] = param(
        (0.5, 1.5), "range (low, high) a walker's speed is drawn from (m/s)"
    )
    pedestrian_spawn_distance: float = param(
        3.0, "least distance of a walker's start from the robot's start and goal (m)", ge=0
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        count = self.n_pedestrians
        _require(
            isinstance(count, int) and not isinstance(count, bool) and 0 <= count <= 100,
            "n_pedestrians",
            f"must be an integer in [0, 100], got {count!r}",
        )
        _require(
            isinstance(self.pedestrian_radius, (int, float)) and self.pedestrian_radius > 0,
            "pedestrian_radius",
            f"must be a number > 0, got {self.pedestrian_radius!r}",
        )
        speed = tuple(self.pedestrian_speed)
        _require(
            len(speed) == 2 and 0 <= speed[0] <= speed[1],
            "pedestrian_speed",
            f"must be a (low, high) range in m/s with 0 <= low <= high, got {speed!r}",
        )
        object.__setattr__(self, "pedestrian_speed", (float(speed[0]), float(speed[1])))
        _require(
            self.pedestrian_spawn_distance >= 0,
            "pedestrian_spawn_distance",
            f"must be >= 0, got {self.pedestrian_spawn_distance!r}",
        )


def pedestrian_generator(seed: int) -> np.random.Generator:
    """The pedestrians' generator of a robot seeded ``seed``: the second child of
    ``SeedSequence(seed)`` (the first feeds faults and sensor noise), so the walkers neither
    shift the robot's scenarios nor depend on how many robots are reset together."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed).spawn(2)[1]))


class DynamicNavCore(IndoorNavCore):
    """IndoorNav's core with pedestrians (see the module docstring); positions ``(N, P, 2)``,
    headings ``(N, P)`` in rad, speeds ``(N, P)`` in m/s."""

    config: DynamicNavConfig

    def __init__(self, num_robots: int, config: DynamicNavConfig) -> None:
        super().__init__(num_robots, config)
        p = config.n_pedestrians
        self.ped_position = np.zeros((num_robots, p, 2))
        self.ped_heading = np.zeros((num_robots, p))
        self.ped_speed = np.zeros((num_robots, p))
        self.ped_rngs: list[np.random.Generator | None] = [None] * num_robots
        self._reseeded: set[int] = set()

    # -------------------------------------------------------------------------- spawning
    def _begin(self, robots: IntArray, seeds: Any, options: Any) -> None:
        seeds = list(seeds) if seeds is not None else [None] * len(robots)
        pairs = zip(robots.tolist(), seeds, strict=True)
        self._reseeded = {r for r, seed in pairs if seed is not None or not self._seeded[r]}
        super()._begin(robots, seeds, options)

    def _load(self, robots: IntArray, batch: ScenarioBatch) -> None:
        super()._load(robots, batch)
        for robot in robots.tolist():
            if robot in getattr(self, "_reseeded", ()) or self.ped_rngs[robot] is None:
                self.ped_rngs[robot] = pedestrian_generator(int(self.seeds[robot]))
            self._spawn(robot, self.ped_rngs[robot])
        self._reseeded = set()

    def _spawn(self, robot: int, rng: np.random.Generator) -> None:
        """Place robot ``robot``'s pedestrians: candidates drawn in blocks from its scenario
        stream, the first ``n_pedestrians`` that are clear kept (rejection sampling)."""
        cfg = self.config
        p = cfg.n_pedestrians
        if p == 0:
            return
        pr = cfg.pedestrian_radius
        low, high = self._walking_box(robot)
        keep_away = np.stack([self.start[robot], self.goal[robot]])
        chosen: list[FloatArray] = []
        for _ in range(SPAWN_BLOCKS):
            xy = rng.uniform(low, high, size=(SPAWN_BLOCK, 2))
            near = np.hypot(*(xy[:, None, :] - keep_away[None]).transpose(2, 0, 1)).min(axis=1)
            rows = np.full(SPAWN_BLOCK, robot)
            clear = self._static_clearance(rows, xy[:, 0], xy[:, 1], pr) >= pr
            chosen += list(xy[clear & (near >= cfg.pedestrian_spawn_distance)])
            if len(chosen) >= p:
                break
        else:
            raise ValueError(f"n_pedestrians: no free place for {p} pedestrians in this room")
        self.ped_position[robot] = np.asarray(chosen[:p]).reshape(p, 2)
        self.ped_heading[robot] = rng.uniform(-math.pi, math.pi, size=p)
        self.ped_speed[robot] = rng.uniform(*cfg.pedestrian_speed, size=p)

    def _walking_box(self, robot: int) -> tuple[tuple[float, float], tuple[float, float]]:
        """The box ``(low, high)`` (m) where pedestrians of robot ``robot``'s world are drawn:
        the arena less a pedestrian's radius (a map world: its room's bounding box)."""
        pr, (width, height) = self.config.pedestrian_radius, self.config.arena_size
        return (pr, pr), (width - pr, height - pr)

    # ------------------------------------------------------------------------- walking
    def _moving_contact(
        self, idx: IntArray, px: FloatArray, py: FloatArray, mx: FloatArray, my: FloatArray
    ) -> FloatArray | None:
        if self.config.n_pedestrians == 0:
            return None
        before = self.ped_position[idx].copy()  # (B, P, 2)
        self._walk(idx)
        moved = self.ped_position[idx] - before
        # the robot's motion relative to each pedestrian, from the step's start
        rx, ry = mx[:, None] - moved[..., 0], my[:, None] - moved[..., 1]
        rel = np.hypot(rx, ry)
        safe = np.where(rel > 0.0, rel, 1.0)
        reach = self.config.robot_radius + self.config.pedestrian_radius
        s = ray_circle_entry(
            px[:, None], py[:, None], rx / safe, ry / safe, before[..., 0], before[..., 1], reach
        )
        hit = np.where(rel > 0.0, s <= rel, s == 0.0)  # s == 0: already touching
        fraction = np.where(hit, np.where(rel > 0.0, s / safe, 0.0), np.inf).min(axis=1)
        finite = np.isfinite(fraction)
        return np.where(finite, np.where(finite, fraction, 0.0) * np.hypot(mx, my), np.inf)

    def _walk(self, idx: IntArray) -> None:
        """Advance the pedestrians of ``idx`` one step; a blocked one stays and turns away."""
        cfg = self.config
        p = cfg.n_pedestrians
        pr = cfg.pedestrian_radius
        x, y = self.ped_position[idx, :, 0].ravel(), self.ped_position[idx, :, 1].ravel()
        heading = self.ped_heading[idx].ravel()
        length = self.ped_speed[idx].ravel() * cfg.dt
        ux, uy = np.cos(heading), np.sin(heading)
        owners = np.repeat(idx, p)
        longest = cfg.pedestrian_speed[1] * cfg.dt
        contact = self._static_contact(owners, x, y, ux, uy, length, pr, longest)
        blocked = contact <= length
        step = np.where(blocked, 0.0, length)
        self.ped_position[idx, :, 0] = (x + step * ux).reshape(-1, p)
        self.ped_position[idx, :, 1] = (y + step * uy).reshape(-1, p)
        turned = np.where(blocked, heading + math.pi + PEDESTRIAN_TURN, heading)
        self.ped_heading[idx] = ((turned + math.pi) % (2 * math.pi) - math.pi).reshape(-1, p)

    # -------------------------------------------------------------------------- sensing
    def _moving_readings(
        self, idx: IntArray, xs: FloatArray, ys: FloatArray, dx: FloatArray, dy: FloatArray
    ) -> FloatArray | None:
        if self.config.n_pedestrians == 0:
            return None
        cx = self.ped_position[idx, None, :, 0]  # (B, 1, P)
        cy = self.ped_position[idx, None, :, 1]
        hits = ray_circle_entry(
            xs[..., None],
            ys[..., None],
            dx[..., None],
            dy[..., None],
            cx,
            cy,
            self.config.pedestrian_radius,
        )
        return hits.min(axis=-1)

    def _moving_clearance(self, idx: IntArray, x: FloatArray, y: FloatArray) -> FloatArray | None:
        if self.config.n_pedestrians == 0:
            return None
        d = np.hypot(
            self.ped_position[idx, :, 0] - x[:, None], self.ped_position[idx, :, 1] - y[:, None]
        )
        return d.min(axis=1) - self.config.pedestrian_radius

    # ----------------------------------------------------------------------------- info
    def info(self, robots: IntArray | None = None) -> dict[str, Any]:
        """IndoorNav's info plus ``pedestrians``: positions ``(N, P, 2)`` (m)."""
        out = super().info(robots)
        idx = slice(None) if robots is None else np.asarray(robots, dtype=np.int64)
        out["pedestrians"] = self.ped_position[idx].copy()
        return out

    def state_dict(self) -> dict[str, Any]:
        """IndoorNav's state plus the pedestrians'."""
        return {
            **super().state_dict(),
            "pedestrians": {
                "position": self.ped_position.copy(),
                "heading": self.ped_heading.copy(),
                "speed": self.ped_speed.copy(),
                "rngs": [None if g is None else g.bit_generator.state for g in self.ped_rngs],
            },
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned."""
        super().load_state_dict(state)
        saved = state["pedestrians"]
        self.ped_position[...] = saved["position"]
        self.ped_heading[...] = saved["heading"]
        self.ped_speed[...] = saved["speed"]
        self.ped_rngs = [None if st is None else _restored(st) for st in saved["rngs"]]


def _restored(state: dict[str, Any]) -> np.random.Generator:
    g = np.random.Generator(np.random.PCG64())
    g.bit_generator.state = state
    return g
