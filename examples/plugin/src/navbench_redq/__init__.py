"""REDQ with a deterministic actor, as a navbench algorithm plugin.

REDQ (Chen et al., 2021) keeps an ensemble of N critics. For K agents at once, one update reads:

    a'    = actor_target(s')                                          (no target smoothing)
    I     = a random subset of `subset` of the N critics (per agent, per update)
    y     = r + gamma * (1 - done) * min_{j in I} critic_target_j(s', a')
    L_Q   = sum_j mean_batch (critic_j(s, a) - y)^2                    -> Adam on the critics
    L_pi  = -mean_batch mean_j critic_j(s, actor(s))                   -> Adam on the actor
    target <- (1 - tau) * target + tau * online                        (actor and every critic)

Everything else (stacked networks, per-agent Adam, replay with replay noise, random streams
derived from each agent's seed) is navbench's shared parts. The entry point in pyproject.toml
registers :data:`REDQ` as ``redq``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, ClassVar

import torch
from pydantic import Field, model_validator
from torch import Tensor

from navbench.agents.common.acting import standard_normal, uniform_actions
from navbench.agents.common.adam import StackedAdam
from navbench.agents.common.config import OffPolicyConfig, per_agent_tensor, shared_config
from navbench.agents.common.networks import StackedMLP, critic_input, critic_values, soft_update
from navbench.agents.common.population_state import (
    StateLayout,
    load_population_state,
    population_state,
)
from navbench.agents.common.replay import PopulationReplay, replay_updates
from navbench.agents.common.seeding import ACT, INIT, TARGET, agent_streams
from navbench.agents.interface import ActorArchitecture, check_population_args
from navbench.agents.registry import AlgoSpec


class REDQConfig(OffPolicyConfig):
    """REDQ's hyperparameters: the off-policy ones plus the ensemble's."""

    shared_fields: ClassVar[tuple[str, ...]] = (
        *OffPolicyConfig.shared_fields,
        "ensemble",
        "subset",
    )

    ensemble: Annotated[int, Field(ge=2, le=20, description="critics in the ensemble (N)")] = 5
    subset: Annotated[int, Field(ge=1, description="critics the target takes the min over (M)")] = 2
    exploration_std: Annotated[float, Field(ge=0, description="Gaussian exploration std")] = 0.1

    @model_validator(mode="after")
    def _subset_fits(self) -> REDQConfig:
        if self.subset > self.ensemble:
            raise ValueError(f"subset: {self.subset} exceeds ensemble {self.ensemble}")
        return self


class REDQPopulation:
    """K REDQ agents trained side by side (a navbench ``Population``)."""

    config_class: ClassVar[type[REDQConfig]] = REDQConfig

    def __init__(
        self, configs: Sequence[REDQConfig], seeds: Sequence[int], obs_dim: int, act_dim: int
    ) -> None:
        check_population_args(configs, seeds)
        self.configs, self.seeds = list(configs), [int(s) for s in seeds]
        self.config = shared = shared_config(self.configs)
        self.agents = k = len(configs)
        self.n = n = shared.ensemble
        self.act_dim = act_dim

        def per_agent(name: str) -> Tensor:
            return per_agent_tensor(self.configs, name)

        init = agent_streams(self.seeds, INIT)
        hidden = list(shared.hidden)
        self.actor = StackedMLP(k, [obs_dim, *hidden, act_dim], init, tanh=True)
        self.critic = StackedMLP(
            n * k, [obs_dim + act_dim, *hidden, 1], [init[m % k] for m in range(n * k)]
        )
        self.actor_target, self.critic_target = self.actor.clone(), self.critic.clone()
        self.actor_opt = StackedAdam(self.actor.parameters(), per_agent("actor_lr"))
        self.critic_opt = StackedAdam(self.critic.parameters(), per_agent("critic_lr").repeat(n))
        self.act_generators = agent_streams(self.seeds, ACT)
        self.subset_generators = agent_streams(self.seeds, TARGET)
        self.replay = PopulationReplay.for_agents(self.configs, self.seeds, obs_dim, act_dim)
        self.updates = 0
        self._gamma = per_agent("gamma").view(k, 1)
        self._tau = per_agent("tau")
        self._exploration = per_agent("exploration_std").view(k, 1, 1)

    @torch.no_grad()
    def act(self, obs: Tensor, explore: bool) -> Tensor:
        """The actor's actions, plus clipped Gaussian noise when exploring (uniform before
        learning starts)."""
        if explore and self.replay.size < self.config.learning_starts:
            return uniform_actions(self.act_generators, obs.shape[1], self.act_dim)
        action = self.actor(obs)
        if explore:
            noise = standard_normal(self.act_generators, action.shape[1:])
            action = (action + self._exploration * noise).clamp(-1.0, 1.0)
        return action

    def store(
        self, obs: Tensor, action: Tensor, reward: Tensor, next_obs: Tensor, terminated: Tensor
    ) -> None:
        """Store one step's transitions."""
        self.replay.add(obs, action, reward, next_obs, terminated)

    def ready(self) -> bool:
        """Whether learning has started."""
        return self.replay.ready(self.config.learning_starts)

    def update(self, batch: tuple[Tensor, ...]) -> dict[str, Tensor]:
        """One REDQ update of every agent (see the module docstring)."""
        obs, action, reward, next_obs, done = batch
        k = self.agents
        with torch.no_grad():
            next_q = critic_values(
                self.critic_target, next_obs, self.actor_target(next_obs), self.n
            )
            subsets = torch.stack(
                [
                    torch.randperm(self.n, generator=g)[: self.config.subset]
                    for g in self.subset_generators
                ],
                dim=1,
            )  # (subset, K)
            picked = next_q[subsets, torch.arange(k)]  # (subset, K, B)
            target = reward + self._gamma * (1.0 - done) * picked.min(dim=0).values
        q = critic_values(self.critic, obs, action, self.n)
        critic_loss = ((q - target) ** 2).mean(dim=2)  # (N, K)
        self.critic_opt.step(torch.autograd.grad(critic_loss.sum(), self.critic.parameters()))
        q_pi = self.critic(critic_input(obs, self.actor(obs), self.n)).view(self.n, k, -1)
        actor_loss = -q_pi.mean(dim=(0, 2))  # (K,)
        self.actor_opt.step(torch.autograd.grad(actor_loss.sum(), self.actor.parameters()))
        soft_update(self.actor_target, self.actor, self._tau)
        soft_update(self.critic_target, self.critic, self._tau.repeat(self.n))
        self.updates += 1
        return {"critic_loss": critic_loss.detach().sum(dim=0), "actor_loss": actor_loss.detach()}

    def learn(self) -> dict[str, Tensor] | None:
        """``updates_per_step`` updates, once learning has started."""
        return replay_updates(self.replay, self.config, self.update)

    @property
    def architecture(self) -> ActorArchitecture:
        """A ReLU MLP with a tanh output."""
        return ActorArchitecture(self.actor.sizes)

    def actor_weights(self, agent: int) -> list[Tensor]:
        """Agent ``agent``'s actor weights."""
        return self.actor.member(agent)

    def state_dict(self) -> dict[str, Any]:
        """Weights, targets, Adam moments, replay, generators and the update counter."""
        return population_state(self, STATE)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned."""
        load_population_state(self, STATE, state)

    def _streams(self) -> list[list[torch.Generator]]:
        return [self.act_generators, self.subset_generators, self.replay.generators]


#: What a REDQ population's state holds, for navbench's shared state helpers.
STATE = StateLayout(
    networks={"actor": "agents", "critic": "critics", "actor_target": "agents",
              "critic_target": "critics"},
    streams=("act", "subset", "replay"),
    optimisers={"actor_opt": "agents", "critic_opt": "critics"},
)  # fmt: skip

#: The registration (the entry point ``redq`` in pyproject.toml names this object).
REDQ = AlgoSpec(
    "REDQ (plugin): N critics, target min over a random M of them, deterministic actor",
    REDQConfig,
    REDQPopulation,
)
