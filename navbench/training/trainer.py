"""The training loop: a population of agents on one native vector env, resumable exactly.

Agent ``k`` of the population owns ``robots_per_agent`` robots of the vector env (robots
``k*M .. k*M + M - 1``), its own replay buffer, networks, optimiser moments and random streams,
all derived from its seed; nothing it does depends on the other agents. Each vector-env step:

1. every agent acts on its robots' observations with exploration (its algorithm decides how);
2. the env steps (same-step autoreset); each robot's transition ``(s, a, r, s', terminated)``
   is stored (``s'`` is the final observation of a finished episode; a time-limit truncation
   is not a terminal state, so it bootstraps);
3. every agent learns (its algorithm's updates, once learning has started);
4. finished episodes are reported to the callback as :class:`EpisodeRecord`.

The population is whatever the registered algorithm names
(:class:`~navbench.agents.interface.Population`); the trainer uses only that interface.
An agent's result is the snapshot taken when it reaches its episode budget
(:attr:`PopulationTrainer.final_actor`), so the budget means the same thing for every agent.
From then on the agent is retired: where the population can ``retain`` a subset of its agents
and the env can ``pause`` robots (every built-in algorithm and world), it stops learning and
its robots stop moving, and the others continue with exactly the numbers they would have had;
otherwise it keeps stepping with the others, unreported.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from navbench.agents import ALGOS
from navbench.agents.policy import Policy
from navbench.envs.mapworld.launch_folder import LAUNCH_DIR_KEY, launch_folder, search_also
from navbench.profiling import phase
from navbench.training.checkpoints import (
    TRAINER_FORMAT,
    env_params_from_file,
    load_checkpoint,
    on_cpu,
    plain_params,
    save_checkpoint,
    upgrade_trainer_state,
)
from navbench.training.seeds import training_env_seed
from navbench.training.threads import MULTITHREAD_AGENTS as MULTITHREAD_AGENTS
from navbench.training.threads import ThreadChoice
from navbench.training.threads import configure_torch_threads as configure_torch_threads


@dataclass(frozen=True)
class EpisodeRecord:
    """One finished training episode of one agent.

    ``episode`` counts the agent's episodes from 1; ``length`` is in steps, ``time_s`` in
    seconds of simulated time; ``env_steps`` is the agent's cumulative robot-steps so far.
    """

    agent: int
    seed: int
    episode: int
    episode_return: float
    length: int
    time_s: float
    success: bool
    collision: bool
    timeout: bool
    reward_terms: dict[str, float]
    env_steps: int
    learning: bool


@dataclass
class TrainProgress:
    """Counters of a run: vector-env steps taken, episodes finished per agent, wall seconds."""

    vector_steps: int = 0
    episodes: list[int] = field(default_factory=list)
    wall_seconds: float = 0.0


class PopulationTrainer:
    """Trains K agents of one registered learning algorithm on one vector env.

    Args:
        configs: one config per agent (instances of the algorithm's config class).
        seeds: one seed per agent.
        env_params: keyword parameters of ``IndoorNavVectorEnv`` (the training scenarios).
        robots_per_agent: robots each agent drives (M); the paper uses 1.
        env_name: a registered environment (see ``navbench.envs.ENVS``).
        algo: the registered algorithm (``navbench list algos``): it picks the population
            class, and is recorded in checkpoints and policies.
        device: where the population, its replay and its updates run (``"cpu"``, ``"cuda"``);
            the env always steps on the CPU. Checkpoints and policies hold CPU tensors.
    """

    def __init__(
        self,
        configs: Sequence[Any],
        seeds: Sequence[int],
        env_params: dict[str, Any] | None = None,
        robots_per_agent: int = 1,
        env_name: str = "IndoorNav-v0",
        algo: str = "td3",
        device: str = "cpu",
    ) -> None:
        from navbench.envs import make

        if robots_per_agent < 1:
            raise ValueError(f"robots_per_agent: must be >= 1, got {robots_per_agent}")
        spec = ALGOS.get(algo)
        if not spec.learning:
            raise ValueError(f"algo: {algo} is a baseline and does not train")
        self.algo = algo
        self.env_name = env_name
        self.configs = list(configs)
        self.agents = k = len(configs)
        self.robots_per_agent = m = robots_per_agent
        self.seeds = [int(s) for s in seeds]
        self.env_params = dict(env_params or {})
        # where a relative map entry is found again from elsewhere (None: there is none)
        self.launch_dir = launch_folder(self.env_params)
        self.env = make(env_name, num_envs=k * m, autoreset_mode="SameStep", **self.env_params)
        obs_dim = self.env.single_observation_space.shape[0]
        act_dim = self.env.single_action_space.shape[0]
        self.device = device
        self._to_device = torch.device(device).type != "cpu"
        self.population = spec.build_population(configs, self.seeds, obs_dim, act_dim, device)
        robot_seeds = [training_env_seed(s, j) for s in self.seeds for j in range(m)]
        self.obs, info = self.env.reset(seed=robot_seeds)
        n = k * m
        self._return = np.zeros(n)
        self.reward_terms = tuple(info.get("reward_terms", {}))  # the env's own term names
        self._terms = {name: np.zeros(n) for name in self.reward_terms}
        self.progress = TrainProgress(episodes=[0] * k)
        self.final_actor: dict[int, list[torch.Tensor]] = {}
        self.budget: int | None = None
        #: the agents still training, in the population's order (all of them until one retires)
        self.active: list[int] = list(range(k))
        self._rows: np.ndarray | None = None  # their robots, None while every agent is active
        #: times the learning steps of :meth:`run` to choose torch's threads (None: keep them)
        self.thread_choice: ThreadChoice | None = None

    # -------------------------------------------------------------------------------- loop
    def step(self) -> list[EpisodeRecord]:
        """One vector-env step of every active agent, with learning; returns the finished
        episodes."""
        k, m, rows = len(self.active), self.robots_per_agent, self._rows
        pop = self.population

        def active_rows(values: np.ndarray) -> torch.Tensor:
            """The active agents' robots' rows of ``values``, as a tensor on the device."""
            picked = torch.from_numpy(values if rows is None else values[rows])
            return picked.to(self.device) if self._to_device else picked

        obs = active_rows(self.obs).view(k, m, -1)
        with phase("acting"):
            action = pop.act(obs, explore=True)
        with phase("env"):
            chosen = action.view(k * m, -1).cpu().numpy()
            env_actions = chosen  # retired agents' robots are paused: their rows are ignored
            if rows is not None:
                env_actions = np.zeros((self.env.num_envs, chosen.shape[1]), chosen.dtype)
                env_actions[rows] = chosen
            next_obs, reward, terminated, truncated, info = self.env.step(env_actions)
            done = terminated | truncated
            final = info["final_info"] if done.any() else info
            stored_next = (
                np.where(done[:, None], info["final_obs"], next_obs) if done.any() else next_obs
            )
        with phase("replay insert"):
            pop.store(
                obs,
                action,
                active_rows(reward.astype(np.float32)).view(k, m),
                active_rows(stored_next.astype(np.float32)).view(k, m, -1),
                active_rows(terminated.astype(np.float32)).view(k, m),
            )
        learning = pop.ready()
        pop.learn()
        with phase("bookkeeping"):
            self.obs = next_obs
            self.progress.vector_steps += 1
            self._return += reward
            for name in self.reward_terms:
                self._terms[name] += final["reward_terms"][name]
            records = self._finish(np.flatnonzero(done), final, truncated, learning)
            self._retire_finished()
        return records

    def _retire_finished(self) -> None:
        """Retire the active agents that have reached the budget (see the module docstring)."""
        if self.budget is None or not hasattr(self.population, "retain"):
            return
        if not hasattr(self.env, "pause"):
            return
        keep = [i for i, a in enumerate(self.active) if self.progress.episodes[a] < self.budget]
        if len(keep) == len(self.active) or not keep:
            return  # nobody finished, or everybody did (the run is over)
        self._set_active([self.active[i] for i in keep])

    def _set_active(self, agents: list[int]) -> None:
        """Keep only ``agents`` (a subsequence of :attr:`active`) in the population and pause
        the robots of the others."""
        positions = [self.active.index(a) for a in agents]
        self.population = self.population.retain(positions)  # type: ignore[attr-defined]
        m = self.robots_per_agent
        retired = [a for a in range(self.agents) if a not in agents]
        self.env.pause(np.array([a * m + j for a in retired for j in range(m)], dtype=np.int64))
        self.active = list(agents)
        self._rows = np.array([a * m + j for a in agents for j in range(m)], dtype=np.int64)
        if self.thread_choice is not None:
            self.thread_choice.again()  # fewer agents: the fastest count may differ

    def _actor_weights(self, agent: int) -> list[torch.Tensor]:
        """Agent ``agent``'s current actor weights (its snapshot once retired)."""
        if agent not in self.active:
            return self.final_actor[agent]
        return [w.cpu() for w in self.population.actor_weights(self.active.index(agent))]

    def _finish(
        self, robots: np.ndarray, final: dict[str, Any], truncated: np.ndarray, learning: bool
    ) -> list[EpisodeRecord]:
        records = []
        m = self.robots_per_agent
        dt = self.env.config.dt
        for robot in robots.tolist():
            agent = robot // m
            self.progress.episodes[agent] += 1
            episode = self.progress.episodes[agent]
            length = int(final["steps"][robot])
            success = bool(final["is_success"][robot])
            collision = bool(final["collision"][robot])
            if self.budget is not None and episode == self.budget:
                self.final_actor[agent] = self._actor_weights(agent)
            records.append(
                EpisodeRecord(
                    agent=agent,
                    seed=self.seeds[agent],
                    episode=episode,
                    episode_return=float(self._return[robot]),
                    length=length,
                    time_s=length * dt,
                    success=success,
                    collision=collision,
                    timeout=bool(truncated[robot]),
                    reward_terms={name: float(terms[robot]) for name, terms in self._terms.items()},
                    env_steps=self.progress.vector_steps * m,
                    learning=learning,
                )
            )
            self._return[robot] = 0.0
            for name in self.reward_terms:
                self._terms[name][robot] = 0.0
        return records

    def run(
        self,
        episodes: int,
        callback: Callable[[list[EpisodeRecord]], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> bool:
        """Train until every agent has finished ``episodes`` episodes (records past an agent's
        budget are not reported). Returns True when done, False if ``should_stop`` stopped it
        first (the state is then consistent and can be saved and resumed). Until an agent
        retires, a later call may raise the budget; from then on it is fixed."""
        if episodes < 1:
            raise ValueError(f"episodes: must be >= 1, got {episodes}")
        if len(self.active) < self.agents and episodes != self.budget:
            retired = [str(a) for a in range(self.agents) if a not in self.active]
            raise ValueError(
                f"episodes: agents {', '.join(retired)} of this trainer retired at their "
                f"budget of {self.budget} (their learning state is gone); for {episodes}, "
                "continue a checkpoint saved before any agent reached its budget (it takes "
                "any larger budget) or train a new trainer"
            )
        self.budget = episodes
        start = time.perf_counter()
        try:
            while min(self.progress.episodes) < episodes:
                if should_stop is not None and should_stop():
                    return False
                choice = self.thread_choice
                stepped = (
                    self.step()
                    if choice is None
                    else choice.timed(self.step, self.population.ready())
                )
                records = [r for r in stepped if r.episode <= episodes]
                if callback is not None and records:
                    callback(records)
        finally:
            self.progress.wall_seconds += time.perf_counter() - start
        return True

    def policy(self, agent: int) -> Policy:
        """Agent ``agent``'s deterministic policy (its snapshot at its budget if it reached
        it)."""
        snapshot = self.final_actor.get(agent)
        weights = snapshot or self._actor_weights(agent)
        metadata = {
            "seed": self.seeds[agent],
            "agent": agent,
            # the episodes behind these weights (the budget for a snapshot)
            "episodes": self.budget if snapshot else self.progress.episodes[agent],
            "env": self.env_name,
            # the world it was trained in: evaluating the file uses it (plain values)
            "env_params": plain_params(self.env_params),
            "config": self.configs[agent].to_dict(),
            **self._launch_metadata(),
        }
        return Policy(weights, self.algo, metadata, self.population.architecture)

    def _launch_metadata(self) -> dict[str, str]:
        """``launch_dir`` where the world's map entries are relative (else nothing)."""
        return {} if self.launch_dir is None else {LAUNCH_DIR_KEY: self.launch_dir}

    # ------------------------------------------------------------------------------- state
    def state_dict(self) -> dict[str, Any]:
        """The complete training state: population (weights, targets, Adam moments, replay,
        generators, counters), env (every robot and its generators), episode accumulators."""
        return {
            "format": TRAINER_FORMAT,
            "algo": self.algo,
            "env_name": self.env_name,
            "seeds": list(self.seeds),
            "robots_per_agent": self.robots_per_agent,
            "configs": [c.to_dict() for c in self.configs],
            "env_params": plain_params(self.env_params),
            **self._launch_metadata(),
            "population": on_cpu(self.population.state_dict()),
            "env": self.env.state_dict(),
            "obs": self.obs.copy(),
            "return": self._return.copy(),
            "terms": {k: v.copy() for k, v in self._terms.items()},
            "progress": {
                "vector_steps": self.progress.vector_steps,
                "episodes": list(self.progress.episodes),
                "wall_seconds": self.progress.wall_seconds,
            },
            "final_actor": {k: [w.clone() for w in v] for k, v in self.final_actor.items()},
            "budget": self.budget,
            "active": list(self.active),
            "policy": {
                "architecture": self.population.architecture.to_dict(),
                "weights": [self._actor_weights(a) for a in range(self.agents)],
            },
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned into a freshly built trainer (same configs
        and seeds; format-1 states are upgraded first)."""
        state = upgrade_trainer_state(state)
        if list(state["seeds"]) != self.seeds:
            raise ValueError(f"checkpoint: saved for seeds {state['seeds']}, not {self.seeds}")
        if len(self.active) < self.agents:
            raise ValueError("checkpoint: load it into a new trainer (from_checkpoint)")
        active = [int(a) for a in state.get("active", range(self.agents))]
        if active != self.active:  # the population was saved with retired agents left out
            self.final_actor = {int(k): list(v) for k, v in state["final_actor"].items()}
            self._set_active(active)
        self.population.load_state_dict(state["population"])
        self.env.load_state_dict(state["env"])
        self.obs = np.asarray(state["obs"]).copy()
        self._return[...] = state["return"]
        for k, v in state["terms"].items():
            self._terms[k][...] = v
        p = state["progress"]
        self.progress = TrainProgress(
            int(p["vector_steps"]), [int(e) for e in p["episodes"]], float(p["wall_seconds"])
        )
        self.final_actor = {int(k): list(v) for k, v in state["final_actor"].items()}
        self.budget = state["budget"]

    def save(self, path: str | Path) -> Path:
        """Write the complete state to ``path`` atomically; returns the path."""
        return save_checkpoint(path, self.state_dict())

    @classmethod
    def from_checkpoint(cls, path: str | Path, device: str = "cpu") -> PopulationTrainer:
        """A trainer continuing exactly where the checkpoint at ``path`` stopped, on
        ``device`` (a checkpoint holds CPU tensors and loads on any device)."""
        try:
            state = upgrade_trainer_state(load_checkpoint(path))
        except ValueError:
            raise ValueError(f"{path}: not a navbench trainer checkpoint") from None
        config_class = ALGOS.get(state["algo"]).config
        configs = [config_class.model_validate(c) for c in state["configs"]]
        env_params = env_params_from_file(state["env_params"])
        search_also(state.get(LAUNCH_DIR_KEY))  # a relative map entry: found from there
        trainer = cls(
            configs,
            state["seeds"],
            env_params,
            int(state["robots_per_agent"]),
            env_name=state["env_name"],
            algo=state["algo"],
            device=device,
        )
        trainer.load_state_dict(state)
        return trainer
