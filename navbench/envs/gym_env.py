"""gymnasium faces of the IndoorNav core: a single-robot ``Env`` and a native ``VectorEnv``.

Both take the parameters of :class:`~navbench.envs.config.IndoorNavConfig` as keyword arguments
(or a ready ``config=``) and step the same :class:`~navbench.envs.indoor.IndoorNavCore`, so a
vector env seeded with ``s`` and a single env seeded with ``s + i`` produce identical
trajectories for robot ``i``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from navbench.envs.config import IndoorNavConfig
from navbench.envs.features import CONDITION_KEYWORDS, WorldFeatures
from navbench.envs.indoor import IndoorNavCore
from navbench.envs.scenario import Scenario
from navbench.envs.trace import EpisodeTrace

ENV_ID = "navbench/IndoorNav-v0"


def _config(kind: type[Any], config: Any, params: dict[str, Any]) -> Any:
    if config is not None and params:
        raise ValueError(f"config: pass either config= or parameters, not both ({sorted(params)})")
    if config is not None:
        return config
    return kind(**params)  # an unknown parameter is a TypeError naming it


def observation_space(config: IndoorNavConfig) -> spaces.Box:
    """The observation space: ``n_rays`` readings in [0, 1], goal distance in [0, 1], sin and
    cos of the goal bearing in [-1, 1], speed fraction in [0, 1]."""
    r = config.n_rays
    low = np.concatenate([np.zeros(r + 1), [-1.0, -1.0, 0.0]]).astype(np.float32)
    high = np.ones(r + 4, dtype=np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def action_space() -> spaces.Box:
    """The action space: (speed change, heading change) in [-1, 1]^2."""
    return spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)


class IndoorNavEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """One robot delivering goods across a cylinder-cluttered room (``navbench/IndoorNav-v0``).

    The environment contract (units, kinematics, sensors, reward, faults) is documented in
    :mod:`navbench.envs.indoor`; its parameters in :class:`~navbench.envs.config.IndoorNavConfig`.
    ``reset(seed=..., options=...)`` accepts an explicit scenario (``obstacles``, ``start``,
    ``goal``, ``heading``, ``speed``). ``render_mode="rgb_array"`` draws the room, the goal and
    the trajectory so far, coloured by speed.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 4}
    #: The world's parameters and simulator (a dynamic world swaps both).
    config_class: ClassVar[type[Any]] = IndoorNavConfig
    core_class: ClassVar[type[Any]] = IndoorNavCore

    def __init__(
        self,
        render_mode: str | None = None,
        config: IndoorNavConfig | None = None,
        **params: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: must be None or 'rgb_array', got {render_mode!r}")
        self.config = _config(self.config_class, config, params)
        self.render_mode = render_mode
        self.observation_space = observation_space(self.config)
        self.action_space = action_space()
        self._core = self.core_class(1, self.config)
        self._robot = np.zeros(1, dtype=np.int64)
        self._trajectory: list[tuple[float, float, float]] = []
        self._walkers: list[NDArray[np.float64]] = []
        self._initial_heading = 0.0

    # contract attributes
    @property
    def obstacles(self) -> NDArray[np.float64]:
        """The episode's cylinder centres, ``(M, 2)`` in m."""
        return self._core.obstacles[0]

    @property
    def goal(self) -> NDArray[np.float64]:
        """The goal ``(x, y)`` in m."""
        return self._core.goal[0].copy()

    @property
    def start(self) -> NDArray[np.float64]:
        """The episode's start ``(x, y)`` in m."""
        return self._core.start[0].copy()

    @property
    def arena_size(self) -> tuple[float, float]:
        """Arena ``(width, height)`` in m."""
        return self.config.arena_size

    @property
    def ray_angles(self) -> NDArray[np.float64]:
        """Sensor ray angles (rad) relative to the heading."""
        return self._core.ray_angles.copy()

    @property
    def scenario(self) -> Scenario:
        """The current episode's scenario (replayable through ``reset(options=...)``)."""
        core = self._core
        return Scenario(
            obstacles=core.obstacles[0].copy(),
            start=core.start[0].copy(),
            goal=core.goal[0].copy(),
            heading=float(self._initial_heading),
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        self._core.reset(self._robot, [seed], [options])
        # gymnasium's np_random is the robot's scenario generator.
        self._np_random = self._core.scenario_rngs[0]
        self._initial_heading = float(self._core.heading[0])
        self._trajectory = [(*self._core.position[0], self._core.speed[0])]
        self._walkers = self._pedestrians()
        return self._core.obs[0].copy(), self._info()

    def _pedestrians(self) -> list[NDArray[np.float64]]:
        """The moving obstacles' positions now, as a one-item list (none in a static world)."""
        walkers = getattr(self._core, "ped_position", None)
        return [] if walkers is None else [walkers[0].copy()]

    def step(
        self, action: NDArray[Any]
    ) -> tuple[NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64).reshape(1, 2)
        reward, terminated, truncated = self._core.step(action)
        self._trajectory.append((*self._core.position[0], self._core.speed[0]))
        self._walkers += self._pedestrians()
        return (
            self._core.obs[0].copy(),
            float(reward[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            self._info(),
        )

    def _info(self) -> dict[str, Any]:
        info = self._core.info(self._robot)
        out: dict[str, Any] = {}
        for key, value in info.items():
            if key == "reward_terms":
                out[key] = {k: float(v[0]) for k, v in value.items()}
            elif value.ndim > 1:
                out[key] = value[0]
            else:
                out[key] = value[0].item()
        return out

    def render(self) -> NDArray[np.uint8] | None:  # type: ignore[override]
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        from navbench.envs.drawing import render_scene

        return render_scene(self.config, self.trace(), heading=float(self._core.heading[0]))

    def trace(self) -> EpisodeTrace:
        """The current episode so far: its world, path (m) and speeds (m/s)."""
        path = np.asarray(self._trajectory, dtype=np.float64).reshape(-1, 3)
        core = self._core
        outcome = "success" if core.is_success[0] else "collision" if core.collision[0] else ""
        return EpisodeTrace(
            obstacles=self.obstacles.copy(),
            start=self.start,
            goal=self.goal,
            path=path[:, :2],
            speeds=path[:, 2],
            outcome=outcome,
            dt=self.config.dt,
            pedestrians=np.stack(self._walkers) if self._walkers else None,
            map_index=int(core.map_index[0]) if hasattr(core, "map_index") else None,
        )


class IndoorNavVectorEnv(VectorEnv[NDArray[np.float32], NDArray[np.float32], NDArray[Any]]):
    """The paper's room: lattice cylinders, 12 range rays, unicycle robots (N as arrays).

    ``num_envs`` IndoorNav robots in one set of numpy arrays (a native ``VectorEnv``).

    Autoreset follows gymnasium (``autoreset_mode``): ``NEXT_STEP`` (default) resets a finished
    robot on the following ``step`` call, ignoring its action and returning reward 0;
    ``SAME_STEP`` resets it at once and puts the last observation in ``info["final_obs"]`` (a
    float array, rows valid where ``info["_final_obs"]``) and its info in
    ``info["final_info"]``; ``DISABLED`` leaves resets to the caller
    (``reset(options={"reset_mask": mask})``). ``reset(seed=s)`` seeds robot ``i`` with
    ``s + i``. ``options`` may carry an explicit scenario for every robot reset, or
    ``"scenarios"``: a list of ``num_envs`` scenario dicts (or None).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    config_class: ClassVar[type[Any]] = IndoorNavConfig
    core_class: ClassVar[type[Any]] = IndoorNavCore
    #: A static map of cylinders (the oracle plans on it), drawn by navbench, every condition.
    features: ClassVar[WorldFeatures] = WorldFeatures(
        static_map=True,
        scene=True,
        single_env="navbench.envs.gym_env:IndoorNavEnv",
        conditions=CONDITION_KEYWORDS,
    )

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        config: IndoorNavConfig | None = None,
        render_mode: str | None = None,
        **params: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError("render_mode: the vector env does not render; use the single env")
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: must be an integer >= 1, got {num_envs!r}")
        self.config = _config(self.config_class, config, params)
        self.num_envs = num_envs
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = None
        self.single_observation_space = observation_space(self.config)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.core = self.core_class(num_envs, self.config)
        self._pending = np.zeros(num_envs, dtype=bool)
        self._paused = np.zeros(num_envs, dtype=bool)

    def pause(self, robots: Sequence[int] | NDArray[np.int64]) -> None:
        """Stop stepping ``robots`` (until :meth:`reset` resets them): from the next
        :meth:`step` on their actions are ignored and their state stays as it is; their rows
        of the outputs are their last observation, reward 0, not terminated, not truncated.
        The trainer pauses the robots of agents that have finished their episode budget."""
        self._paused[np.asarray(robots, dtype=np.int64)] = True

    @property
    def ray_angles(self) -> NDArray[np.float64]:
        """Sensor ray angles (rad) relative to the heading."""
        return self.core.ray_angles.copy()

    @property
    def arena_size(self) -> tuple[float, float]:
        """Arena ``(width, height)`` in m."""
        return self.config.arena_size

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (self.num_envs,):
            raise ValueError(f"options.reset_mask: must have shape ({self.num_envs},)")
        robots = np.flatnonzero(mask)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: a list of seeds must have {self.num_envs} entries")
        scenarios = options.pop("scenarios", None)
        if scenarios is None:
            per_robot = [options or None] * self.num_envs
        elif options:
            raise ValueError("options: give either 'scenarios' or one shared scenario, not both")
        else:
            per_robot = list(scenarios)
            if len(per_robot) != self.num_envs:
                raise ValueError(f"options.scenarios: must have {self.num_envs} entries")
        self.core.reset(robots, [seeds[r] for r in robots], [per_robot[r] for r in robots])
        self._pending[robots] = False
        self._paused[robots] = False
        return self.core.obs.copy(), self.core.info()

    def step(
        self, actions: NDArray[Any]
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict
    ]:
        actions = np.asarray(actions)
        infos: dict[str, Any] = {}
        paused = self._paused.any()
        if self.autoreset_mode is AutoresetMode.NEXT_STEP and self._pending.any():
            waiting = np.flatnonzero(self._pending & ~self._paused)
            stepping = np.flatnonzero(~self._pending & ~self._paused)
            reward, terminated, truncated = self.core.step(actions, stepping, restart=waiting)
        else:
            if (
                self.autoreset_mode is AutoresetMode.DISABLED
                and (self._pending & ~self._paused).any()
            ):
                raise RuntimeError(
                    "step: some robots finished and autoreset is disabled; reset them with "
                    "reset(options={'reset_mask': mask})"
                )
            stepping = np.flatnonzero(~self._paused) if paused else None
            reward, terminated, truncated = self.core.step(actions, stepping)
        done = terminated | truncated
        if self.autoreset_mode is AutoresetMode.SAME_STEP and done.any():
            finished = np.flatnonzero(done)
            infos["final_obs"] = self.core.obs.copy()
            infos["_final_obs"] = done.copy()
            infos["final_info"] = self.core.info()
            infos["_final_info"] = done.copy()
            self.core.reset(finished)
        else:
            self._pending = done | (self._pending & self._paused)  # a pause keeps its flag
        infos.update(self.core.info())
        if paused:  # a paused robot earned nothing this step
            for terms in infos["reward_terms"].values():
                terms[self._paused] = 0.0
        return self.core.obs.copy(), reward, terminated, truncated, infos

    def state_dict(self) -> dict[str, Any]:
        """The complete state of all robots (see :meth:`IndoorNavCore.state_dict`)."""
        return {
            "core": self.core.state_dict(),
            "pending": self._pending.copy(),
            "paused": self._paused.copy(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned."""
        self.core.load_state_dict(state["core"])
        self._pending[...] = state["pending"]
        self._paused[...] = state.get("paused", False)  # states saved before pausing existed
