"""TD3 for a population of K agents -- and, as its special case, DDPG.

TD3 (Fujimoto et al., 2018): twin critics whose minimum forms the target, clipped Gaussian
smoothing of the target policy, and an actor (plus all targets) updated every ``policy_delay``
critic updates. DDPG is this same code path with one critic, no smoothing and no delay
(``DDPG_SETTINGS`` in :mod:`navbench.agents.td3.config`); DL-DDPG is DDPG whose replay buffer
perturbs s and s' as they are stored (``replay_noise_std``, an option of every off-policy
learner's :class:`~navbench.agents.common.replay.PopulationReplay`).

The K agents' networks are stacked (:class:`~navbench.agents.common.networks.StackedMLP`);
every loss is a sum over agents of per-agent means, so each agent's gradients, Adam moments and
targets are its own. One update, for every agent k at once, reads:

    a'    = clip(actor_target(s') + clip(N(0, policy_noise), -noise_clip, noise_clip), -1, 1)
    y     = r + gamma * (1 - done) * min_j critic_target_j(s', a')
    L_Q   = sum_j mean_batch (critic_j(s, a) - y)^2                      -> Adam on the critics
    every policy_delay updates:
    L_pi  = -mean_batch critic_1(s, actor(s))                            -> Adam on the actor
    target <- (1 - tau) * target + tau * online      (actor and every critic)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import torch
from torch import Tensor

from navbench.agents.common.acting import standard_normal, uniform_actions
from navbench.agents.common.adam import StackedAdam
from navbench.agents.common.config import per_agent_tensor, shared_config
from navbench.agents.common.critic import fit_critics, td_loss
from navbench.agents.common.diagnostics import Diagnostics
from navbench.agents.common.grad_mode import without_grad
from navbench.agents.common.networks import (
    StackedMLP,
    critic_input,
    critic_values,
    lerp_toward,
    target_rate,
)
from navbench.agents.common.population_state import (
    StateLayout,
    load_population_state,
    population_state,
    retained_state,
)
from navbench.agents.common.replay import PopulationReplay, replay_updates
from navbench.agents.common.seeding import ACT, INIT, TARGET, agent_streams
from navbench.agents.common.selection import member_rows
from navbench.agents.interface import ActorArchitecture, check_population_args
from navbench.agents.td3.config import TD3Config
from navbench.agents.td3.targets import TD3Targets
from navbench.profiling import phase


class TD3Population:
    """K TD3-family agents trained side by side (one per seed or per configuration); a
    :class:`~navbench.agents.interface.Population`.

    Args:
        configs: one :class:`TD3Config` per agent (shared fields must agree).
        seeds: one integer seed per agent; agent ``k`` draws everything from streams derived
            from ``seeds[k]`` (network init, exploration, replay, target smoothing).
        obs_dim, act_dim: observation and action sizes (actions live in [-1, 1]).
        device: where networks, optimiser state and replay live (``"cpu"``, ``"cuda"``); the
            random streams stay on the CPU, so every device draws the same numbers.
    """

    config_class: ClassVar[type[TD3Config]] = TD3Config

    def __init__(
        self,
        configs: Sequence[TD3Config],
        seeds: Sequence[int],
        obs_dim: int,
        act_dim: int,
        device: torch.device | str = "cpu",
    ) -> None:
        check_population_args(configs, seeds)
        self.configs = list(configs)
        self.seeds = [int(s) for s in seeds]
        self.config = shared = shared_config(self.configs)
        self.agents = k = len(configs)
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.device = device = torch.device(device)
        self.n_critics = nc = shared.n_critics
        self.smoothing = any(c.policy_noise > 0 for c in self.configs)
        per_agent = {
            name: per_agent_tensor(configs, name).to(device)
            for name in TD3Config.per_agent_numbers()
        }
        self.hp = per_agent

        init = agent_streams(self.seeds, INIT)
        hidden = list(shared.hidden)
        self.actor = StackedMLP(k, [obs_dim, *hidden, act_dim], init, tanh=True, device=device)
        # critic j of agent k is member j * K + k, initialised from agent k's stream (after
        # its actor, critic 0 before critic 1 -- as a lone agent would)
        self.critic = StackedMLP(
            nc * k,
            [obs_dim + act_dim, *hidden, 1],
            [init[m % k] for m in range(nc * k)],
            device=device,
        )
        self.actor_target = self.actor.clone()
        self.critic_target = self.critic.clone()
        lr = {name: per_agent_tensor(configs, name) for name in ("actor_lr", "critic_lr")}  # CPU
        self.actor_opt = StackedAdam(self.actor.parameters(), lr["actor_lr"])
        self.critic_opt = StackedAdam(self.critic.parameters(), lr["critic_lr"].repeat(nc))
        self.act_generators = agent_streams(self.seeds, ACT)
        self.target_generators = agent_streams(self.seeds, TARGET)
        self.replay = PopulationReplay.for_agents(configs, self.seeds, obs_dim, act_dim, device)
        self.updates = 0
        tau = per_agent_tensor(configs, "tau")  # on the CPU: see soft_update
        # soft_update's lerp weights, made once: actor, then every critic
        self._target_rates = target_rate(self.actor, tau), target_rate(self.critic, tau.repeat(nc))
        self._targets = TD3Targets(
            per_agent["policy_noise"], per_agent["noise_clip"], per_agent["gamma"]
        )  # the smoothing and the target below, in compiled passes with torch's numbers
        self._exploration = per_agent["exploration_std"].view(k, 1, 1)

    # ------------------------------------------------------------------------------ acting
    @without_grad
    def act(self, obs: Tensor, explore: bool) -> Tensor:
        """Actions ``(K, M, act_dim)`` for observations ``(K, M, obs_dim)``: the actor's, plus
        Gaussian exploration noise (clipped to [-1, 1]) when ``explore``; uniformly random
        before learning starts when exploring."""
        if explore and self.replay.size < self.config.learning_starts:
            return uniform_actions(self.act_generators, obs.shape[1], self.act_dim, self.device)
        action = self.actor(obs)
        if explore:
            noise = standard_normal(self.act_generators, action.shape[1:], self.device)
            action = (action + self._exploration * noise).clamp(-1.0, 1.0)
        return action

    def ready(self) -> bool:
        """Whether enough transitions are stored for learning to start."""
        return self.replay.ready(self.config.learning_starts)

    def store(
        self, obs: Tensor, action: Tensor, reward: Tensor, next_obs: Tensor, terminated: Tensor
    ) -> None:
        """Store one step's transitions (the replay perturbs s and s' for DL-* agents)."""
        self.replay.add(obs, action, reward, next_obs, terminated)

    @property
    def architecture(self) -> ActorArchitecture:
        """ReLU MLP with a tanh output: ``obs_dim, *hidden, act_dim``."""
        return ActorArchitecture(self.actor.sizes)

    def actor_weights(self, agent: int) -> list[Tensor]:
        """Copies of agent ``agent``'s actor weights ``[W0, b0, ...]``."""
        return self.actor.member(agent)

    # ------------------------------------------------------------------------------ update
    def critic_values(self, critic: StackedMLP, obs: Tensor, action: Tensor) -> Tensor:
        """Q-values ``(n_critics, K, B)`` of ``critic`` for ``(K, B, ...)`` inputs."""
        return critic_values(critic, obs, action, self.n_critics)

    @without_grad  # every gradient here is computed by hand
    def update(self, batch: tuple[Tensor, Tensor, Tensor, Tensor, Tensor]) -> Diagnostics:
        """One TD3 update of every agent on ``batch = (s, a, r, s', done)`` (``(K, B, ...)``).

        Returns per-agent diagnostics ``(K,)``: ``critic_loss`` (summed over the critics; made
        when first read) and, on delayed steps, ``actor_loss``.
        """
        obs, action, reward, next_obs, done = batch
        with phase("critic update"):
            next_action = self.actor_target(next_obs)
            if self.smoothing:  # a' = clip(a' + clip(noise * policy_noise, -clip, clip), -1, 1)
                shape = next_action.shape[1:]
                noise = standard_normal(self.target_generators, shape, self.device)
                next_action = self._targets.smoothed(next_action, noise)
            next_q = self.critic_values(self.critic_target, next_obs, next_action)
            target = self._targets.target(next_q, reward, done)  # r + gamma (1 - d) min_j Q'_j

        with phase("critic update"):
            errors = fit_critics(self.critic, self.critic_opt, obs, action, target, self.n_critics)
        stats = Diagnostics(critic_loss=lambda: td_loss(errors).sum(dim=0))  # made when read

        self.updates += 1
        if self.updates % self.config.policy_delay == 0:
            with phase("actor update"):
                stats["actor_loss"] = self.improve_actor(obs)
            with phase("target update"):
                self.soft_update()
        return stats

    def improve_actor(self, obs: Tensor) -> Tensor:
        """One Adam step of the actors on L_pi = -mean_batch critic_1(s, actor(s)); returns
        L_pi per agent ``(K,)``. Backpropagated by hand through critic 1 (members 0 .. K-1 of
        the stacked critics, left unchanged) into the actor: autograd's operations, no graph."""
        k, batch = obs.shape[0], obs.shape[1]
        action, actor_tape = self.actor.forward_taped(obs)
        q_pi, critic_tape = self.critic.forward_taped(critic_input(obs, action, 1), first=k)
        grad_q = torch.full_like(q_pi, -1.0 / batch)  # d L_pi / d Q
        grad_input = self.critic.backward(critic_tape, grad_q, input_grad=True)
        assert grad_input is not None
        self.actor.backward(actor_tape, grad_input[..., self.obs_dim :], self.actor_opt.grads)
        self.actor_opt.step()
        return -q_pi[..., 0].mean(dim=1)

    def soft_update(self) -> None:
        """target <- (1 - tau) * target + tau * online, for the actor and every critic."""
        actor_rate, critic_rate = self._target_rates
        lerp_toward(self.actor_target, self.actor, actor_rate)
        lerp_toward(self.critic_target, self.critic, critic_rate)

    def learn(self) -> Mapping[str, Tensor] | None:
        """``updates_per_step`` updates on fresh minibatches, if learning has started; returns
        the last update's diagnostics (None before learning starts)."""
        return replay_updates(self.replay, self.config, self.update)

    # ------------------------------------------------------------------------------- state
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: weights, targets, Adam moments, replay,
        generator states and the update counter (tensors, ints and lists only)."""
        return population_state(self, STATE)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned."""
        load_population_state(self, STATE, state)

    def retain(self, agents: Sequence[int]) -> TD3Population:
        """A population of only ``agents`` (indices into this one), each continuing exactly
        as it would have here."""
        keep = list(agents)
        critics = member_rows(keep, self.agents, self.n_critics)
        configs, seeds = [self.configs[k] for k in keep], [self.seeds[k] for k in keep]
        survivors = TD3Population(configs, seeds, self.obs_dim, self.act_dim, self.device)
        survivors.load_state_dict(retained_state(self.state_dict(), STATE, keep, critics))
        return survivors

    def _streams(self) -> list[list[torch.Generator]]:
        return [self.act_generators, self.target_generators, self.replay.generators]


#: What a TD3 population's state holds (its generator groups' names: format 1 onwards).
STATE = StateLayout(
    networks={"actor": "agents", "critic": "critics", "actor_target": "agents",
              "critic_target": "critics"},
    streams=("act", "target", "replay"),
    optimisers={"actor_opt": "agents", "critic_opt": "critics"},
)  # fmt: skip
