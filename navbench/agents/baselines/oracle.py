"""``oracle``: a planner that sees the whole map, and the robot following its plan.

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
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from navbench.envs.config import IndoorNavConfig

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Plan:
    """A planned path: ``waypoints`` ``(K, 2)`` from start to goal (m), its length (m); None
    waypoints when the goal cannot be reached."""

    waypoints: FloatArray | None
    length_m: float

    @property
    def solvable(self) -> bool:
        """Whether a collision-free path exists (at the planning margin)."""
        return self.waypoints is not None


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


def _nearest_free(free: NDArray[np.bool_], xs: FloatArray, ys: FloatArray, p: FloatArray) -> int:
    """Flat index of the free cell nearest to point ``p`` (-1 if there is none)."""
    fi, fj = np.nonzero(free)
    if fi.size == 0:
        return -1
    d = (xs[fi] - p[0]) ** 2 + (ys[fj] - p[1]) ** 2
    k = int(np.argmin(d))
    return int(fi[k] * ys.size + fj[k])


def _segment_free(
    free: NDArray[np.bool_],
    xs: FloatArray,
    ys: FloatArray,
    a: FloatArray,
    b: FloatArray,
    resolution: float,
) -> bool:
    """Whether the straight segment a-b stays in free cells (sampled at half a cell)."""
    n = max(2, int(np.hypot(*(b - a)) / (resolution / 2)) + 2)
    t = np.linspace(0.0, 1.0, n)
    px = a[0] + t * (b[0] - a[0])
    py = a[1] + t * (b[1] - a[1])
    i = np.clip(np.round(px / resolution - 0.5).astype(int), 0, xs.size - 1)
    j = np.clip(np.round(py / resolution - 0.5).astype(int), 0, ys.size - 1)
    return bool(free[i, j].all())


def plan_path(
    obstacles: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    config: IndoorNavConfig,
    resolution: float = 0.25,
    margin: float = 0.0,
) -> Plan:
    """The shortest collision-free path for the robot's centre from ``start`` to ``goal``
    (see the module docstring); ``Plan(None, inf)`` when there is none."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    free, xs, ys = free_cells(obstacles, config, resolution, margin)
    nx, ny = free.shape
    index = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, weights = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        si, sj = slice(0, nx - di), slice(max(0, -dj), ny - max(0, dj))
        ti, tj = slice(di, nx), slice(max(0, dj), ny - max(0, -dj))
        both = free[si, sj] & free[ti, tj]
        if di and dj:  # a diagonal step may not squeeze between two blocked cells
            both &= free[ti, sj] & free[si, tj]
        rows.append(index[si, sj][both])
        cols.append(index[ti, tj][both])
        weights.append(np.full(int(both.sum()), resolution * math.hypot(di, dj)))
    graph = coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(nx * ny, nx * ny),
    ).tocsr()
    source = _nearest_free(free, xs, ys, np.asarray(start, dtype=float))
    target = _nearest_free(free, xs, ys, np.asarray(goal, dtype=float))
    if source < 0 or target < 0:
        return Plan(None, math.inf)
    dist, pred = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
    if not np.isfinite(dist[target]):
        return Plan(None, math.inf)
    cells = [target]
    while cells[-1] != source:
        cells.append(int(pred[cells[-1]]))
    cells.reverse()
    ci, cj = np.divmod(np.asarray(cells), ny)
    points = np.stack([xs[ci], ys[cj]], axis=1)
    points = np.vstack(
        [np.asarray(start, dtype=float), points[1:-1], np.asarray(goal, dtype=float)]
    )
    # string pulling: keep a corner only where the shortcut past it would leave free space
    kept = [points[0]]
    k = 0
    while k < len(points) - 1:
        far = len(points) - 1
        while far > k + 1 and not _segment_free(free, xs, ys, points[k], points[far], resolution):
            far -= 1
        kept.append(points[far])
        k = far
    waypoints = np.asarray(kept)
    length = float(np.hypot(*np.diff(waypoints, axis=0).T).sum())
    return Plan(waypoints, length)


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
                plan = plan_path(
                    core.obstacles[i],  # type: ignore[attr-defined]
                    core.start[i],  # type: ignore[attr-defined]
                    core.goal[i],  # type: ignore[attr-defined]
                    self.config,
                    self.resolution,
                    margin,
                )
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
