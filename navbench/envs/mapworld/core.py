"""The map world's simulator: IndoorNav's robots (and pedestrians) on occupancy-grid maps.

Everything of :mod:`navbench.envs.indoor` and :mod:`navbench.envs.dynamic` holds (kinematics,
events along a step, sensors, observation, reward, faults, noise, seeding, pedestrians); what a
map changes is the static world:

* the obstacles are the map's blocked cells (occupied or unknown; outside the map is blocked
  too): rays stop at the first blocked square, the robot's disc swept along its step stops at
  its first contact with one, the clearance is the distance to the nearest one
  (:class:`~navbench.envs.mapworld.grid_geometry.GridObstacles`, exact);
* an episode's map is drawn first (``rng.integers(len(maps))``, only when there are several),
  then its start, goal and heading (:func:`~navbench.envs.mapworld.scenarios.draw_many`), all from
  the robot's scenario generator;
* the goal range is divided by ``goal_distance_scale`` (the same on every map);
* pedestrians are drawn in the map room's bounding box where they clear every blocked cell.

``info["map_index"]`` is the episode's map (its index in ``config.maps``).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs.dynamic import DynamicNavCore
from navbench.envs.mapworld.config import MapNavConfig, room_of
from navbench.envs.mapworld.scenarios import FreeSpace, MapRoom, draw_many
from navbench.envs.scenario import Layouts, ScenarioBatch

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]
SCENARIO_KEYS = ("start", "goal", "heading", "speed", "map")


class MapNavCore(DynamicNavCore):
    """``num_robots`` robots on the maps of a :class:`MapNavConfig` (see the module
    docstring); ``map_index`` ``(N,)`` is each robot's current map."""

    config: MapNavConfig

    def _build_world(self) -> None:
        cfg, n = self.config, self.num_robots
        self.rooms: list[MapRoom] = [
            room_of(name, cfg.robot_radius, cfg.spawn_clearance, cfg.stations) for name in cfg.maps
        ]
        self.map_index = np.zeros(n, dtype=np.int64)
        self.obstacles = Layouts(np.zeros((0, 2)), n)  # no cylinders

    # ------------------------------------------------------------------------ scenarios
    def _sample(
        self, robots: IntArray, options: Sequence[Mapping[str, Any] | None]
    ) -> ScenarioBatch:
        """One scenario per robot of ``robots`` from its scenario generator: its map (when
        there are several), then its start, goal and heading (:func:`draw_many`, robots of a
        map together); what ``options[i]`` fixes replaces what is drawn."""
        given = [self._checked_options(o) for o in options]
        rngs = [self.scenario_rngs[r] for r in robots.tolist()]
        maps = np.zeros(len(robots), dtype=np.int64)
        if len(self.rooms) > 1:
            maps = np.array([rng.integers(len(self.rooms)) for rng in rngs], dtype=np.int64)
        maps = np.array([g.get("map", m) for g, m in zip(given, maps, strict=True)], dtype=np.int64)
        start, goal = np.zeros((len(robots), 2)), np.zeros((len(robots), 2))
        heading = np.zeros(len(robots))
        for m in np.unique(maps).tolist():
            rows = np.flatnonzero(maps == m)
            drawn = draw_many(
                self.rooms[m], [rngs[i] for i in rows], self.config.min_start_goal_distance
            )
            start[rows], goal[rows], heading[rows] = drawn
        speed = np.zeros(len(robots))
        for i, fixed in enumerate(given):
            start[i] = fixed.get("start", start[i])
            goal[i] = fixed.get("goal", goal[i])
            heading[i] = fixed.get("heading", heading[i])
            speed[i] = fixed.get("speed", 0.0)
        self.map_index[robots] = maps
        empty = np.zeros((len(robots), 0), dtype=bool)
        return ScenarioBatch(empty, {}, start, goal, heading, speed)

    def _checked_options(self, options: Mapping[str, Any] | None) -> dict[str, Any]:
        """An explicit (partial) scenario, checked: ``ValueError`` naming the option."""
        if not options:
            return {}
        unknown = sorted(set(options) - set(SCENARIO_KEYS))
        if unknown:
            raise ValueError(
                f"options: unknown scenario key(s) {', '.join(unknown)} in the map world; "
                f"allowed: {', '.join(SCENARIO_KEYS)}"
            )
        out: dict[str, Any] = dict(options)
        if "map" in out:
            index = out["map"]
            if not isinstance(index, (int, np.integer)) or not 0 <= index < len(self.rooms):
                raise ValueError(f"options.map: must be a map's index, 0 to {len(self.rooms) - 1}")
        for key in ("start", "goal"):
            if key in out:
                point = np.asarray(out[key], dtype=np.float64)
                if point.shape != (2,) or not np.isfinite(point).all():
                    raise ValueError(f"options.{key}: must be a finite [x, y] point")
                out[key] = point
        if "start" in out:
            room = self.rooms[int(out.get("map", 0))]
            x, y, r = out["start"][:1], out["start"][1:], self.config.robot_radius
            if room.obstacles.clearance(x, y, r)[0] < r:
                raise ValueError(
                    f"options.start: the robot (radius {r} m) at "
                    f"{out['start'].tolist()} overlaps a blocked cell; move it into free space"
                )
        if "goal" in out:  # a point: reached from free space unless it lies in a wall
            obstacles = self.rooms[int(out.get("map", 0))].obstacles
            x, y = out["goal"][:1], out["goal"][1:]
            if obstacles.clearance(x, y, obstacles.resolution)[0] <= 0.0:
                raise ValueError(
                    f"options.goal: {out['goal'].tolist()} lies in a blocked cell or outside "
                    "the map, where no episode reaches it; move it into free space"
                )
        return out

    # --------------------------------------------------------------------- the static map
    def _by_map(self, owners: IntArray) -> Iterator[tuple[Any, MapRoom]]:
        """``(rows, room)`` for each map the robots ``owners`` are on (``rows`` selects them)."""
        if len(self.rooms) == 1:
            yield slice(None), self.rooms[0]
            return
        maps = self.map_index[owners]
        for m in np.unique(maps).tolist():
            yield maps == m, self.rooms[m]

    def _static_contact(
        self,
        owners: IntArray,
        px: FloatArray,
        py: FloatArray,
        ux: FloatArray,
        uy: FloatArray,
        length: FloatArray,
        radius: float,
        max_length: float,
    ) -> FloatArray:
        out = np.empty(len(owners))
        length = np.broadcast_to(length, px.shape)
        for rows, room in self._by_map(owners):
            out[rows] = room.obstacles.swept_contact(
                px[rows], py[rows], ux[rows], uy[rows], length[rows], radius, max_length
            )
        return out

    def _static_readings(
        self, idx: IntArray, xs: FloatArray, ys: FloatArray, dx: FloatArray, dy: FloatArray
    ) -> FloatArray:
        x, y = xs[:, 0], ys[:, 0]  # each robot's fan starts at its centre
        out = np.empty(dx.shape)
        for rows, room in self._by_map(idx):
            out[rows] = room.obstacles.cast_fans(
                x[rows], y[rows], dx[rows], dy[rows], float(self.config.sensor_range)
            )
        return out

    def _static_clearance(
        self, idx: IntArray, x: FloatArray, y: FloatArray, cap: float
    ) -> FloatArray:
        out = np.empty(len(idx))
        for rows, room in self._by_map(idx):
            out[rows] = room.obstacles.clearance(x[rows], y[rows], cap)
        return out

    def _walking_box(self, robot: int) -> tuple[tuple[float, float], tuple[float, float]]:
        (x0, y0), (x1, y1) = self.rooms[int(self.map_index[robot])].bounds
        pr = self.config.pedestrian_radius
        return (x0 + pr, y0 + pr), (x1 - pr, y1 - pr)

    # ------------------------------------------------------------------- oracle and state
    def free_space(self, robot: int, resolution: float, keep_out: float) -> FreeSpace:
        """The configuration space of robot ``robot``'s map for the planner: cell centres at
        least ``keep_out`` (m) from every blocked square, at the map's own resolution (the
        ``resolution`` asked for is not used)."""
        del resolution
        return self.rooms[int(self.map_index[robot])].free_space(keep_out)

    def info(self, robots: IntArray | None = None) -> dict[str, Any]:
        """The dynamic world's info plus ``map_index``: each robot's map."""
        out = super().info(robots)
        idx = slice(None) if robots is None else np.asarray(robots, dtype=np.int64)
        out["map_index"] = self.map_index[idx].copy()
        if self.config.n_pedestrians == 0:
            del out["pedestrians"]
        return out

    def _world_state(self) -> dict[str, Any]:
        return {"map_index": self.map_index.copy()}

    def _load_world_state(self, state: dict[str, Any]) -> None:
        self.map_index[...] = state["map_index"]
