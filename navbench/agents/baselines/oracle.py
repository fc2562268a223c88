"""``oracle``: a planner that sees the whole map, and the robot following its plan.

(The grid planner itself is :mod:`navbench.envs.planning`; a map world gives its own grid.)

Planning: the room is rasterised at ``resolution`` metres; a cell is free when its centre is at
least ``robot_radius + margin`` from every wall and cylinder surface (the configuration space of
the robot's centre). Dijkstra on the 8-connected free cells (scipy) finds the shortest grid
path from start to goal, which is then shortened by string pulling (a corner is dropped when
the straight segment past it stays in free space). With ``margin = 0`` the plan answers "can
this scenario be solved at all?", and its length is the shortest path used for SPL (up to the
grid's resolution).

Following: the robot turns toward its next waypoint (at most ``max_turn`` per step) and drives
at a speed that falls with the remaining turn and with the distance to that waypoint, so it
never cuts a corner by more than a step. It uses the env's true state (the "oracle" sees
everything), not the observation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs.config import IndoorNavConfig
from navbench.envs.planning import Plan, plan_on_grid

FloatArray = NDArray[np.float64]


def free_cells(
    obstacles: FloatArray, config: IndoorNavConfig, resolution: float, margin: float
) -> tuple[NDArray[np.bool_], FloatArray, FloatArray]:
    """The configuration-space grid: ``free[i, j]`` for cell centres ``xs[i], ys[j]``."""
    width, height = config.arena_size
    xs = np.arange(resolution / 2, width, resolution)
    ys = np.arange(resolution / 2, height, resolution)
    keep_out = config.robot_radius + margin
    free = np.ones((xs.size, ys.size), dtype=bool)
    free[xs < keep_out, :] = False
    free[xs > width - keep_out, :] = False
    free[:, ys < keep_out] = False
    free[:, ys > height - keep_out] = False
    reach = config.obstacle_radius + keep_out
    span = math.ceil(reach / resolution) + 1
    for cx, cy in np.asarray(obstacles, dtype=np.float64).reshape(-1, 2):
        i0 = max(int((cx - reach) / resolution) - 1, 0)
        j0 = max(int((cy - reach) / resolution) - 1, 0)
        i1, j1 = min(i0 + 2 * span + 2, xs.size), min(j0 + 2 * span + 2, ys.size)
        dx = xs[i0:i1, None] - cx
        dy = ys[None, j0:j1] - cy
        free[i0:i1, j0:j1] &= dx * dx + dy * dy >= reach * reach
    return free, xs, ys


def plan_path(
    obstacles: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    config: IndoorNavConfig,
    resolution: float = 0.25,
    margin: float = 0.0,
) -> Plan:
    """The shortest collision-free path for the robot's centre from ``start`` to ``goal`` among
    the cylinders ``obstacles`` (see the module docstring); ``Plan(None, inf)`` when there is
    none."""
    free, xs, ys = free_cells(obstacles, config, resolution, margin)
    return plan_on_grid(free, xs, ys, start, goal, resolution)


def plan_for(core: Any, robot: int, config: Any, resolution: float, margin: float) -> Plan:
    """The plan of robot ``robot``'s episode in a world's ``core``: on the configuration space
    its ``free_space(robot, resolution, keep_out)`` gives (a map world), else among its
    cylinders ``core.obstacles[robot]`` (IndoorNav's room)."""
    start, goal = core.start[robot], core.goal[robot]
    space = getattr(core, "free_space", None)
    if space is None:
        return plan_path(core.obstacles[robot], start, goal, config, resolution, margin)
    grid = space(robot, resolution, config.robot_radius + margin)
    return plan_on_grid(grid.free, grid.xs, grid.ys, start, goal, grid.resolution, grid.graph)


class OracleController:
    """Follows :func:`plan_path`'s plan for every robot of a vector env (map-aware baseline).

    Call :meth:`begin` with the env's core after each reset; then call it with observations
    like any controller (the observations are not used: the oracle reads the true state).

    Args:
        config: the env's parameters.
        resolution: planning grid (m).
        margin: extra clearance (m) the plan keeps from every surface.
        waypoint_reach: distance (m) at which a waypoint counts as reached.
    """

    def __init__(
        self,
        config: IndoorNavConfig,
        resolution: float = 0.25,
        margin: float = 0.3,
        waypoint_reach: float = 0.4,
    ) -> None:
        self.config = config
        self.resolution = resolution
        self.margin = margin
        self.waypoint_reach = waypoint_reach
        self.core = None
        self.waypoints = np.zeros((0, 1, 2))
        self.count = np.zeros(0, dtype=int)
        self.next = np.zeros(0, dtype=int)

    def begin(self, core: object) -> None:
        """Plan every robot's current episode (``core`` is an ``IndoorNavCore``)."""
        self.core = core
        plans = []
        for i in range(core.num_robots):  # type: ignore[attr-defined]
            # the widest berth that still finds a way: margin, then half of it, then none
            for margin in (self.margin, self.margin / 2, 0.0):
                plan = plan_for(core, i, self.config, self.resolution, margin)
                if plan.solvable:
                    break
            plans.append(plan)
        longest = max((len(p.waypoints) for p in plans if p.solvable), default=1)
        self.waypoints = np.zeros((len(plans), longest, 2))
        self.count = np.zeros(len(plans), dtype=int)
        for i, p in enumerate(plans):
            if p.solvable:
                self.waypoints[i, : len(p.waypoints)] = p.waypoints
                self.waypoints[i, len(p.waypoints) :] = p.waypoints[-1]
                self.count[i] = len(p.waypoints)
        self.next = np.minimum(1, np.maximum(self.count - 1, 0))

    def __call__(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        core = self.core
        if core is None:
            raise RuntimeError("OracleController: call begin(core) after each reset")
        cfg = self.config
        pos, psi, v = core.position, core.heading, core.speed  # type: ignore[attr-defined]
        rows = np.arange(len(pos))
        for _ in range(4):  # skip waypoints already reached
            target = self.waypoints[rows, self.next]
            close = np.hypot(*(target - pos).T) < self.waypoint_reach
            self.next = np.where(close & (self.next < self.count - 1), self.next + 1, self.next)
        target = self.waypoints[rows, self.next]
        delta = np.arctan2(target[:, 1] - pos[:, 1], target[:, 0] - pos[:, 0]) - psi
        delta = (delta + math.pi) % (2 * math.pi) - math.pi
        turn = np.clip(delta / cfg.max_turn, -1.0, 1.0)
        left_over = np.abs(delta) - np.minimum(np.abs(delta), cfg.max_turn)
        distance = np.hypot(*(target - pos).T)
        # drive only when aligned, and never past the waypoint: the step lands on the plan
        desired = np.minimum(cfg.max_speed, distance / cfg.dt)
        desired = np.where(left_over > 0.02, 0.0, desired)
        desired = np.where(self.count > 0, desired, 0.0)  # unsolvable: stay put
        accel = np.clip((desired - v) / (cfg.max_accel * cfg.dt), -1.0, 1.0)
        return np.stack([accel, turn], axis=1).astype(np.float32)
