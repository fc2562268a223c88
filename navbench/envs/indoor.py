"""The vectorised IndoorNav simulator: N robots, each in its own world, stepped as arrays.

This is the one implementation of the environment contract (``docs/environment.md``); the
single-robot ``gymnasium.Env`` and the native ``gymnasium.vector.VectorEnv`` both drive it.

One step of robot ``n`` with action ``a`` (clipped to [-1, 1]^2):

1. Actuation fault: with probability ``action_fault_prob`` the command is replaced by the
   previously executed action (``"delay"``; zero at an episode's start) or by a uniform random
   action in [-1, 1]^2 (``"runaway"``). ``info["executed_action"]`` is what was executed and
   ``info["action_replaced"]`` says whether it was replaced.
2. Kinematics, turn first then move straight::

       psi' = wrap(psi + a[1] * max_turn)            wrap to [-pi, pi)
       v'   = clip(v + a[0] * max_accel * dt, 0, max_speed)
       p'   = p + v' * dt * (cos psi', sin psi')

3. Continuous events along the segment p -> p' (length ``v' * dt``): the robot's disc
   (``robot_radius``) swept against every cylinder and the four walls gives the first contact
   distance; the segment's first point within ``goal_tolerance`` of the goal gives the goal
   distance. If the goal comes first (or at the same distance) the step is a success
   (``info["is_success"]``, terminated); otherwise a contact is a collision
   (``info["collision"]``, terminated). The robot never passes through a surface: its final
   position is p' cut at the contact point when there is one, and after a collision its speed is
   0. A success keeps the robot where the step ends (it may overshoot the goal zone's edge).
4. ``max_steps`` steps without either event truncate the episode.

Observation (float32, ``n_rays + 4`` values, 16 by default):
``readings / sensor_range`` (each reading the distance from the robot centre along
``heading + ray_angles[i]`` to the nearest cylinder or wall surface, capped at
``sensor_range``), then ``min(distance_to_goal / arena_diagonal, 1)``, ``sin`` and ``cos`` of the
goal bearing relative to the heading, and ``speed / max_speed``. With ``sensor_noise_std > 0``,
Gaussian noise of that standard deviation is added to the normalised readings, which are then
clipped to [0, 1] (the reward and ``info`` use the true values).

Reward (weights in :class:`~navbench.envs.config.RewardConfig`), each term in
``info["reward_terms"]``:

* ``progress``  = ``reward.progress * (d_before - d_after)``, d the distance to the goal (m);
* ``proximity`` = ``-reward.proximity * max(0, 1 - c / reward.proximity_distance)``, c the
  clearance (robot surface to the nearest cylinder or wall surface, m) after the step;
* ``terminal``  = ``+reward.success`` on success, ``-reward.collision`` on collision, else 0;
* ``time``      = ``-reward.time`` every step.

``info["clearance"]`` is that clearance (m), exact up to ``max(CLEARANCE_CAP,
reward.proximity_distance)`` and capped there (:data:`CLEARANCE_CAP` = 1 m).

Randomness: each robot owns two generators built from its seed ``s``: the scenario generator
``np.random.default_rng(s)`` (gymnasium's ``np_random``) and a noise generator from the first
child of ``SeedSequence(s)``, which feeds the faults and the sensor noise (drawn
:data:`~navbench.envs.noise_streams.DRAW_BLOCK` steps at a time). Scenarios therefore do not
depend on the noise settings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs import arena, lattice_step
from navbench.envs.config import IndoorNavConfig
from navbench.envs.core_state import core_state, restore_core_state
from navbench.envs.geometry import ObstacleCells, clamp
from navbench.envs.motion import Motion, advance
from navbench.envs.noise_streams import BlockDraws, make_generators
from navbench.envs.scenario import Layouts, ScenarioBatch, ScenarioSampler
from navbench.envs.sensing import Scales, SensedState, observe

#: Smallest clearance (m) above which ``info["clearance"]`` is capped.
CLEARANCE_CAP = 1.0
REWARD_TERMS = ("progress", "proximity", "terminal", "time")

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]


class IndoorNavCore:
    """State and dynamics of ``num_robots`` independent IndoorNav robots.

    Positions ``(N, 2)`` in m, headings ``(N,)`` in rad, speeds ``(N,)`` in m/s. Use
    :meth:`reset` then :meth:`step`; :attr:`obs` holds the latest observation of every robot and
    :meth:`info` the per-robot info arrays. No autoreset happens here.
    """

    def __init__(self, num_robots: int, config: IndoorNavConfig) -> None:
        if num_robots < 1:
            raise ValueError(f"num_envs: must be >= 1, got {num_robots}")
        self.config = config
        self.num_robots = n = num_robots
        self.ray_angles = np.asarray(config.ray_angles, dtype=np.float64)
        self._ray_cos = np.cos(self.ray_angles)[None, :]
        self._ray_sin = np.sin(self.ray_angles)[None, :]
        self._build_world()
        self.position = np.zeros((n, 2))
        self.heading = np.zeros(n)
        self.speed = np.zeros(n)
        self.goal = np.zeros((n, 2))
        self.start = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.distance = np.zeros(n)
        self.clearance = np.zeros(n)
        self.readings = np.zeros((n, config.n_rays))
        self.executed_action = np.zeros((n, 2))
        self.action_replaced = np.zeros(n, dtype=bool)
        self.is_success = np.zeros(n, dtype=bool)
        self.collision = np.zeros(n, dtype=bool)
        self.reward_terms = {k: np.zeros(n) for k in REWARD_TERMS}
        self.obs = np.zeros((n, config.n_rays + 4), dtype=np.float32)
        self.seeds = np.zeros(n, dtype=np.int64)
        # Replaced by each robot's own generators at its first reset.
        unseeded = np.random.default_rng(0)
        self.scenario_rngs: list[np.random.Generator] = [unseeded] * n
        self.noise_rngs: list[np.random.Generator] = [unseeded] * n
        self._seeded = np.zeros(n, dtype=bool)
        self._fault_draws = BlockDraws(n, 3, normal=False)
        self._sensor_draws = BlockDraws(n, config.n_rays, normal=True)
        self._faults_on = config.action_fault != "none" and config.action_fault_prob > 0
        self._max_step = config.max_speed * config.dt
        self.clearance_cap = max(CLEARANCE_CAP, config.reward.proximity_distance)
        #: whether a step may run as :mod:`~navbench.envs.lattice_step`'s one call where it
        #: applies (False: always the composed step, the reference; the numbers are the same)
        self.fused_step = True

    # -------------------------------------------------------------------------------- reset
    def reset(
        self,
        robots: IntArray,
        seeds: Sequence[int | None] | None = None,
        options: Sequence[Mapping[str, Any] | None] | None = None,
    ) -> None:
        """Start a new episode for each robot in ``robots``.

        ``seeds[i]`` (if not None) reseeds robot ``robots[i]``; an unseeded robot continues its
        generators (a robot never seeded draws fresh entropy). ``options[i]`` is an explicit,
        possibly partial scenario (see :mod:`navbench.envs.scenario`).
        """
        robots = np.asarray(robots, dtype=np.int64)
        self._begin(robots, seeds, options)
        self._sense(robots)

    def _begin(
        self,
        robots: IntArray,
        seeds: Sequence[int | None] | None,
        options: Sequence[Mapping[str, Any] | None] | None,
    ) -> None:
        """Draw and load new episodes for ``robots`` (their observations are not updated)."""
        seeds = list(seeds) if seeds is not None else [None] * len(robots)
        options = list(options) if options is not None else [None] * len(robots)
        for robot, seed in zip(robots, seeds, strict=True):
            if seed is not None or not self._seeded[robot]:
                scenario_rng, noise_rng, used = make_generators(seed)
                self.scenario_rngs[robot] = scenario_rng
                self.noise_rngs[robot] = noise_rng
                self.seeds[robot] = used
                self._seeded[robot] = True
                self._fault_draws.restart(np.array([robot]))
                self._sensor_draws.restart(np.array([robot]))
        self._load(robots, self._sample(robots, options))

    def _sample(
        self, robots: IntArray, options: Sequence[Mapping[str, Any] | None]
    ) -> ScenarioBatch:
        """One scenario per robot of ``robots``, drawn from its scenario generator (what
        ``options[i]`` fixes is kept), its layout loaded into the world."""
        return self.sampler.sample(robots, [self.scenario_rngs[r] for r in robots], options)

    def _load(self, robots: IntArray, batch: ScenarioBatch) -> None:
        self.obstacles.assign(robots, batch)
        self.position[robots] = batch.start
        self.start[robots] = batch.start
        self.goal[robots] = batch.goal
        self.heading[robots] = (batch.heading + math.pi) % (2 * math.pi) - math.pi
        self.speed[robots] = batch.speed
        self.steps[robots] = 0
        self.executed_action[robots] = 0.0
        self.action_replaced[robots] = False
        self.is_success[robots] = False
        self.collision[robots] = False
        for term in self.reward_terms.values():
            term[robots] = 0.0

    # --------------------------------------------------------------------------------- step
    def step(
        self,
        actions: NDArray[Any],
        robots: IntArray | None = None,
        restart: IntArray | None = None,
    ) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
        """Advance ``robots`` (default: all) by one step with ``actions`` of shape ``(N, 2)``
        (rows of other robots are ignored), and start a new episode for the robots in
        ``restart`` (disjoint from ``robots``; like :meth:`reset` without seeds).

        Returns ``(reward, terminated, truncated)``, arrays of shape ``(N,)`` whose entries for
        robots not stepped are 0 / False.
        """
        cfg = self.config
        n = self.num_robots
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (n, 2):
            raise ValueError(f"action: expected shape ({n}, 2), got {actions.shape}")
        idx = np.arange(n) if robots is None else np.asarray(robots, dtype=np.int64)
        restart = np.zeros(0, dtype=np.int64) if restart is None else np.asarray(restart)
        if restart.size:
            self._begin(restart, None, None)
        if idx.size == 0:
            if restart.size:
                self._sense(restart)
            return np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        a = actions[idx]
        if not np.isfinite(a).all():
            raise ValueError("action: contains NaN or infinite values")
        executed = self._actuate(idx, clamp(a, -1.0, 1.0))
        if self.fused_step and not restart.size:  # the same numbers, in one call where it can
            numbers = lattice_step.prepared(self, IndoorNavCore)
            distinct = robots is None or (idx[0] >= 0 and bool((np.diff(idx) > 0).all()))
            if numbers is not None and distinct:
                return lattice_step.step(self, idx, executed, numbers)
        success, collision = self._move(idx, executed)
        self.steps[idx] += 1
        self.is_success[idx] = success
        self.collision[idx] = collision
        terminated = success | collision
        truncated = (self.steps[idx] >= cfg.max_steps) & ~terminated

        before = self.distance[idx]
        self._sense(np.concatenate([idx, restart]) if restart.size else idx)
        reward = np.zeros(n)
        for name, value in self._reward_terms(idx, before, success, collision).items():
            self.reward_terms[name][idx] = value
            reward[idx] += value
        term_out = np.zeros(n, dtype=bool)
        trunc_out = np.zeros(n, dtype=bool)
        term_out[idx] = terminated
        trunc_out[idx] = truncated
        return reward, term_out, trunc_out

    def _actuate(self, idx: IntArray, a: FloatArray) -> FloatArray:
        """The executed actions of ``idx`` for commands ``a`` (clipped): faults applied."""
        cfg = self.config
        if self._faults_on:
            draws = self._fault_draws.take(idx, self.noise_rngs)
            replaced = draws[:, 0] < cfg.action_fault_prob
            if cfg.action_fault == "delay":
                substitute = self.executed_action[idx]
            else:
                substitute = 2.0 * draws[:, 1:3] - 1.0
            a = np.where(replaced[:, None], substitute, a)
            self.action_replaced[idx] = replaced
        self.executed_action[idx] = a
        return a

    def _move(self, idx: IntArray, a: FloatArray) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Turn, then move straight up to the first contact; returns ``(success, collision)``
        of ``idx`` (see the module docstring)."""
        cfg = self.config
        psi = (self.heading[idx] + a[:, 1] * cfg.max_turn + math.pi) % (2 * math.pi) - math.pi
        v = clamp(self.speed[idx] + a[:, 0] * cfg.max_accel * cfg.dt, 0.0, cfg.max_speed)
        ux, uy = np.cos(psi), np.sin(psi)
        length = v * cfg.dt
        px, py = self.position[idx, 0], self.position[idx, 1]

        contact = self._static_contact(
            idx, px, py, ux, uy, length, cfg.robot_radius, self._max_step
        )
        moving = self._moving_contact(idx, px, py, ux * length, uy * length)
        if moving is not None:
            contact = np.minimum(contact, moving)
        goal = (self.goal[idx, 0], self.goal[idx, 1])
        state = Motion(self.position, self.heading, self.speed)
        return advance(state, idx, (psi, v, ux, uy, length), contact, goal, cfg.goal_tolerance)

    def _reward_terms(
        self,
        idx: IntArray,
        before: FloatArray,
        success: NDArray[np.bool_],
        collision: NDArray[np.bool_],
    ) -> dict[str, FloatArray]:
        """The reward terms of ``idx`` after a step (``before``: goal distances before it)."""
        w = self.config.reward
        return {
            "progress": w.progress * (before - self.distance[idx]),
            "proximity": -w.proximity
            * clamp(1.0 - self.clearance[idx] / w.proximity_distance, 0.0, 1.0),
            "terminal": w.success * success - w.collision * collision,
            "time": np.full(len(idx), -w.time),
        }

    # ------------------------------------------------------------------- the static world
    def _build_world(self) -> None:
        """The static world: the lattice's cylinders of every robot (``cells``), the scenario
        sampler and the layouts (``obstacles``). A world of another kind (a map) builds its own."""
        cfg, n = self.config, self.num_robots
        width, height = cfg.arena_size
        self.cells = ObstacleCells(
            n,
            width,
            height,
            cfg.lattice_pitch,
            cfg.obstacle_radius,
            reach=max(cfg.sensor_range, 2 * cfg.lattice_pitch) + cfg.max_speed * cfg.dt,
        )
        self.sampler = ScenarioSampler(cfg, self.cells)
        self.obstacles = Layouts(self.sampler.sites, n)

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
        """Distance (m) a disc of ``radius`` in robot ``owners[i]``'s world travels from
        ``(px, py)`` along the unit vector ``(ux, uy)`` before touching a cylinder or a wall
        (``inf``: none within ``length``, itself at most ``max_length``)."""
        size = self.config.arena_size
        return arena.contact(self.cells, size, owners, px, py, ux, uy, length, radius, max_length)

    def _static_readings(
        self, idx: IntArray, xs: FloatArray, ys: FloatArray, dx: FloatArray, dy: FloatArray
    ) -> FloatArray:
        """Range (m) along each ray ``(len(idx), n_rays)`` from ``(xs, ys)`` (``(len(idx), 1)``)
        along ``(dx, dy)`` to the nearest cylinder or wall surface (may exceed the sensor's
        range)."""
        size, max_range = self.config.arena_size, self.config.sensor_range
        return arena.readings(self.cells, size, idx, xs[:, 0], ys[:, 0], dx, dy, max_range)

    def _static_clearance(
        self, idx: IntArray, x: FloatArray, y: FloatArray, cap: float
    ) -> FloatArray:
        """Distance (m) from each point of robot ``idx[i]``'s world to the nearest cylinder or
        wall surface (exact up to ``cap``, at most about ``cap`` beyond)."""
        return arena.clearance(self.cells, self.config.arena_size, idx, x, y, cap)

    # ------------------------------------------------------------------- moving obstacles
    def _moving_contact(
        self, idx: IntArray, px: FloatArray, py: FloatArray, mx: FloatArray, my: FloatArray
    ) -> FloatArray | None:
        """Where moving obstacles are (a dynamic world): advance them one step and return the
        distance (m) the robots of ``idx`` travel along their step ``(mx, my)`` from
        ``(px, py)`` before touching one (``inf``: no contact). None here: nothing moves."""
        return None

    def _moving_readings(
        self, idx: IntArray, xs: FloatArray, ys: FloatArray, dx: FloatArray, dy: FloatArray
    ) -> FloatArray | None:
        """Range (m) along each ray ``(len(idx), n_rays)`` to the nearest moving obstacle, or
        None where nothing moves."""
        return None

    def _moving_clearance(self, idx: IntArray, x: FloatArray, y: FloatArray) -> FloatArray | None:
        """Distance (m) from each robot centre to the nearest moving obstacle's surface, or
        None where nothing moves."""
        return None

    # ------------------------------------------------------------------------------ sensing
    def _sense(self, idx: IntArray) -> None:
        """Recompute readings, clearance, goal distance and observation of ``idx``."""
        cfg = self.config
        x, y = self.position[idx, 0], self.position[idx, 1]
        psi = self.heading[idx]
        c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
        # ray directions: the heading rotated by each ray angle
        dx = c * self._ray_cos - s * self._ray_sin
        dy = s * self._ray_cos + c * self._ray_sin
        xs, ys = x[:, None], y[:, None]
        readings = np.minimum(self._static_readings(idx, xs, ys, dx, dy), cfg.sensor_range)
        moving = self._moving_readings(idx, xs, ys, dx, dy)
        if moving is not None:
            readings = np.minimum(readings, moving)
        self.readings[idx] = readings

        rr = cfg.robot_radius
        cap = self.clearance_cap
        nearest = self._static_clearance(idx, x, y, cap + rr)
        moving_clearance = self._moving_clearance(idx, x, y)
        if moving_clearance is not None:
            nearest = np.minimum(nearest, moving_clearance)
        noise = None
        if cfg.sensor_noise_std > 0:
            noise = self._sensor_draws.take(idx, self.noise_rngs)
        scales = Scales(
            cfg.sensor_range, cfg.goal_scale, cfg.max_speed, rr, cap, cfg.sensor_noise_std
        )
        sensed = SensedState(self.obs, self.distance, self.clearance)
        pose = (x, y, c[:, 0], s[:, 0])
        goal = (self.goal[idx, 0], self.goal[idx, 1])
        observe(sensed, idx, pose, goal, readings, nearest, self.speed[idx], noise, scales)

    # --------------------------------------------------------------------------------- info
    def info(self, robots: IntArray | None = None) -> dict[str, Any]:
        """Per-robot info arrays (first axis = robots): ``position`` (m), ``heading`` (rad),
        ``speed`` (m/s), ``distance_to_goal`` (m), ``clearance`` (m), ``is_success``,
        ``collision``, ``executed_action``, ``action_replaced``, ``steps`` and
        ``reward_terms`` (a dict of arrays)."""
        idx = slice(None) if robots is None else np.asarray(robots, dtype=np.int64)
        return {
            "position": self.position[idx].copy(),
            "heading": self.heading[idx].copy(),
            "speed": self.speed[idx].copy(),
            "distance_to_goal": self.distance[idx].copy(),
            "clearance": self.clearance[idx].copy(),
            "is_success": self.is_success[idx].copy(),
            "collision": self.collision[idx].copy(),
            "executed_action": self.executed_action[idx].copy(),
            "action_replaced": self.action_replaced[idx].copy(),
            "steps": self.steps[idx].copy(),
            "reward_terms": {k: v[idx].copy() for k, v in self.reward_terms.items()},
        }

    # -------------------------------------------------------------------------------- state
    def state_dict(self) -> dict[str, Any]:
        """The complete simulator state (numpy arrays, generator states and plain values), so
        that :meth:`load_state_dict` continues with exactly the same numbers."""
        return core_state(self)

    def _world_state(self) -> dict[str, Any]:
        """The static world's part of :meth:`state_dict`: every robot's cylinder grid."""
        return {"cells": self.cells._cells.copy()}

    def _load_world_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`_world_state` returned."""
        cells = np.asarray(state["cells"])
        self.cells._cells = cells.copy()
        self.cells.slots = cells.shape[3]

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned (same number of robots and config)."""
        restore_core_state(self, state)
