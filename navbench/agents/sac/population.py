"""Soft Actor-Critic (Haarnoja et al., 2018) for a population of K agents.

The actor outputs a Gaussian ``N(mu(s), sigma(s)^2)`` over pre-squash actions ``u``
(``log sigma`` clipped to [-20, 2], as Stable-Baselines3); the action is ``a = tanh(u)``, whose
log-density carries the change-of-variables correction. Twin critics with target networks and
a learned temperature alpha per agent. The networks of the K agents are stacked like TD3's
(:class:`~navbench.agents.common.networks.StackedMLP`); every loss is a sum over agents of
per-agent means, so agent k's gradients, Adam moments, targets and temperature are its own.
One update, for every agent k at once, reads:

    log pi(a|s) = sum_i [ log N(u_i; mu_i, sigma_i) - log(1 - tanh(u_i)^2) ],  a = tanh(u)
    a' ~ pi(.|s'),  y = r + gamma * (1 - done) * (min_j Q_target_j(s', a') - alpha * log pi(a'|s'))
    L_Q     = sum_j mean_batch (Q_j(s, a) - y)^2                              -> Adam on critics
    a~ ~ pi(.|s) (reparameterised), with the critics just updated:
    L_pi    = mean_batch (alpha * log pi(a~|s) - min_j Q_j(s, a~))           -> Adam on actor
    L_alpha = -mean_batch log(alpha) * (log pi(a~|s) + target_entropy)       -> Adam on log alpha
    Q_target <- (1 - tau) * Q_target + tau * Q        (every update; the actor has no target)

alpha is read once at the start of an update (the critic target and the actor loss use the
same value). ``log(1 - tanh(u)^2)`` is computed as ``2 (log 2 - u - softplus(-2u))``, which is
exact and does not underflow for large ``|u|``. The deterministic policy is ``tanh(mu(s))``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import torch
from torch import Tensor
from torch.nn.functional import softplus

from navbench.agents.common.acting import standard_normal, uniform_actions
from navbench.agents.common.adam import StackedAdam
from navbench.agents.common.config import per_agent_tensor, shared_config
from navbench.agents.common.critic import fit_critics, td_loss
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
from navbench.agents.sac.config import SACConfig
from navbench.profiling import phase

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
N_CRITICS = 2
_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


def squashed_log_prob(u: Tensor, mean: Tensor, log_std: Tensor) -> Tensor:
    """log pi(tanh(u)) summed over the last axis: the Gaussian log-density of ``u`` minus the
    tanh correction ``sum log(1 - tanh(u)^2)`` (nats)."""
    gaussian = -0.5 * ((u - mean) / log_std.exp()) ** 2 - log_std - _LOG_SQRT_2PI
    correction = 2.0 * (math.log(2.0) - u - softplus(-2.0 * u))
    return (gaussian - correction).sum(dim=-1)


class SACPopulation:
    """K SAC agents trained side by side; a :class:`~navbench.agents.interface.Population`.

    Args:
        configs: one :class:`SACConfig` per agent (shared fields must agree).
        seeds: one integer seed per agent; agent ``k`` draws everything from streams derived
            from ``seeds[k]`` (network init, exploration, replay, the update's samples).
        obs_dim, act_dim: observation and action sizes (actions live in [-1, 1]).
        device: where networks, optimiser state and replay live (``"cpu"``, ``"cuda"``); the
            random streams stay on the CPU, so every device draws the same numbers.
    """

    config_class: ClassVar[type[SACConfig]] = SACConfig

    def __init__(
        self,
        configs: Sequence[SACConfig],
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

        def per_agent(name: str) -> Tensor:
            return per_agent_tensor(self.configs, name).to(device)

        init = agent_streams(self.seeds, INIT)
        hidden = list(shared.hidden)
        self.actor = StackedMLP(k, [obs_dim, *hidden, 2 * act_dim], init, device=device)
        # critic j of agent k is member j * K + k, initialised from agent k's stream after its
        # actor (critic 0 before critic 1), as a lone agent would
        self.critic = StackedMLP(
            N_CRITICS * k,
            [obs_dim + act_dim, *hidden, 1],
            [init[m % k] for m in range(N_CRITICS * k)],
            device=device,
        )
        self.critic_target = self.critic.clone()
        self.log_alpha = torch.log(per_agent("initial_alpha")).requires_grad_(True)

        def rate(name: str) -> Tensor:  # learning rates stay on the CPU (Adam spreads them)
            return per_agent_tensor(self.configs, name)

        self.actor_opt = StackedAdam(self.actor.parameters(), rate("actor_lr"))
        self.critic_opt = StackedAdam(self.critic.parameters(), rate("critic_lr").repeat(N_CRITICS))
        self.alpha_opt = StackedAdam([self.log_alpha], rate("alpha_lr"))
        self.act_generators = agent_streams(self.seeds, ACT)
        self.update_generators = agent_streams(self.seeds, TARGET)
        self.replay = PopulationReplay.for_agents(configs, self.seeds, obs_dim, act_dim, device)
        self.updates = 0
        self._gamma = per_agent("gamma").view(k, 1)
        tau = per_agent_tensor(self.configs, "tau")  # on the CPU: see soft_update
        self._critic_rate = target_rate(self.critic, tau.repeat(N_CRITICS))  # made once
        self._target_entropy = (
            torch.tensor(
                [
                    -float(act_dim) if c.target_entropy is None else float(c.target_entropy)
                    for c in self.configs
                ]
            )
            .view(k, 1)
            .to(device)
        )

    # ------------------------------------------------------------------------------ acting
    def gaussian(self, obs: Tensor) -> tuple[Tensor, Tensor]:
        """The actor's ``(mean, log_std)``, each ``(K, B, act_dim)``, log_std clipped."""
        out = self.actor(obs)
        mean, log_std = out[..., : self.act_dim], out[..., self.act_dim :]
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)

    def sample(self, obs: Tensor, generators: Sequence[torch.Generator]) -> tuple[Tensor, Tensor]:
        """A reparameterised action ``tanh(mean + std * eps)`` ``(K, B, act_dim)`` and its
        log-probability ``(K, B)``; agent k's ``eps`` comes from ``generators[k]``."""
        mean, log_std = self.gaussian(obs)
        eps = standard_normal(generators, mean.shape[1:], self.device)
        u = mean + log_std.exp() * eps
        return torch.tanh(u), squashed_log_prob(u, mean, log_std)

    @without_grad
    def act(self, obs: Tensor, explore: bool) -> Tensor:
        """Actions ``(K, M, act_dim)``: sampled from the policy when ``explore`` (uniformly
        random before learning starts), ``tanh(mean)`` otherwise."""
        if explore and self.replay.size < self.config.learning_starts:
            return uniform_actions(self.act_generators, obs.shape[1], self.act_dim, self.device)
        if explore:
            return self.sample(obs, self.act_generators)[0]
        return torch.tanh(self.gaussian(obs)[0])

    def store(
        self, obs: Tensor, action: Tensor, reward: Tensor, next_obs: Tensor, terminated: Tensor
    ) -> None:
        """Store one step's transitions (the replay perturbs s and s' for DL-SAC agents)."""
        self.replay.add(obs, action, reward, next_obs, terminated)

    def ready(self) -> bool:
        """Whether enough transitions are stored for learning to start."""
        return self.replay.ready(self.config.learning_starts)

    @property
    def alpha(self) -> Tensor:
        """Each agent's temperature ``(K,)`` (detached)."""
        return self.log_alpha.detach().exp()

    # ------------------------------------------------------------------------------ update
    def update(self, batch: tuple[Tensor, Tensor, Tensor, Tensor, Tensor]) -> dict[str, Tensor]:
        """One SAC update of every agent on ``batch = (s, a, r, s', done)`` (``(K, B, ...)``).

        Returns per-agent diagnostics ``(K,)``: ``critic_loss`` (summed over the critics),
        ``actor_loss``, ``alpha_loss`` and ``alpha`` (the value used in this update)."""
        obs, action, reward, next_obs, done = batch
        alpha = self.alpha.view(-1, 1)
        with phase("critic update"), torch.no_grad():
            next_action, next_log_prob = self.sample(next_obs, self.update_generators)
            next_q = critic_values(self.critic_target, next_obs, next_action, N_CRITICS)
            soft_value = next_q.min(dim=0).values - alpha * next_log_prob
            target = reward + self._gamma * (1.0 - done) * soft_value

        with phase("critic update"):
            errors = fit_critics(self.critic, self.critic_opt, obs, action, target, N_CRITICS)
            critic_loss = td_loss(errors)

        with phase("actor update"):
            actor_loss, log_prob = self.improve_actor(obs, alpha)

        with phase("temperature update"):
            entropy_gap = (log_prob + self._target_entropy).mean(dim=1)
            alpha_loss = -self.log_alpha.detach() * entropy_gap  # (K,)
            self.alpha_opt.step([-entropy_gap])  # d alpha_loss / d log(alpha), exactly

        with phase("target update"):
            lerp_toward(self.critic_target, self.critic, self._critic_rate)
        self.updates += 1
        return {
            "critic_loss": critic_loss.sum(dim=0),
            "actor_loss": actor_loss.detach(),
            "alpha_loss": alpha_loss.detach(),
            "alpha": alpha.view(-1),
        }

    def improve_actor(self, obs: Tensor, alpha: Tensor) -> tuple[Tensor, Tensor]:
        """One Adam step of the actors on L_pi = mean_batch(alpha log pi(a|s) - min_j Q_j(s, a))
        with a = tanh(mean + std * eps) reparameterised; returns L_pi ``(K,)`` and
        log pi ``(K, B)``. The actor's network and the critics are backpropagated by hand
        (:meth:`StackedMLP.backward`), the Gaussian head in between by autograd."""
        k, batch = obs.shape[0], obs.shape[1]
        out, actor_tape = self.actor.forward_taped(obs)
        head = out.detach().requires_grad_(True)
        mean, log_std = head[..., : self.act_dim], head[..., self.act_dim :]
        log_std = log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
        eps = standard_normal(self.update_generators, mean.shape[1:], self.device)
        u = mean + log_std.exp() * eps
        action = torch.tanh(u)
        log_prob = squashed_log_prob(u, mean, log_std)
        q, critic_tape = self.critic.forward_taped(critic_input(obs, action.detach(), N_CRITICS))
        q = q.view(N_CRITICS, k, batch)
        q_pi, which = q.min(dim=0)
        grad_q = torch.zeros_like(q).scatter_(0, which[None], -1.0 / batch)  # d L_pi / d Q_j
        grad_input = self.critic.backward(
            critic_tape, grad_q.view(N_CRITICS * k, batch, 1), input_grad=True
        )
        assert grad_input is not None
        grad_action = grad_input.view(N_CRITICS, k, batch, -1).sum(dim=0)[..., self.obs_dim :]
        entropy_term = (alpha * log_prob).mean(dim=1)
        torch.autograd.backward([entropy_term.sum(), action], [None, grad_action])
        assert head.grad is not None
        self.actor.backward(actor_tape, head.grad, self.actor_opt.grads)
        self.actor_opt.step()
        log_prob = log_prob.detach()
        return (alpha * log_prob - q_pi).mean(dim=1), log_prob

    def learn(self) -> dict[str, Tensor] | None:
        """``updates_per_step`` updates on fresh minibatches, if learning has started; returns
        the last update's diagnostics (None before learning starts)."""
        return replay_updates(self.replay, self.config, self.update)

    # ------------------------------------------------------------------------------ policy
    @property
    def architecture(self) -> ActorArchitecture:
        """ReLU MLP with a Gaussian head; the policy acts on ``tanh(mean)``."""
        return ActorArchitecture(self.actor.sizes, head="gaussian")

    def actor_weights(self, agent: int) -> list[Tensor]:
        """Copies of agent ``agent``'s actor weights ``[W0, b0, ...]``."""
        return self.actor.member(agent)

    # ------------------------------------------------------------------------------- state
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: weights, targets, temperatures, Adam
        moments, replay, generator states and the update counter."""
        return population_state(self, STATE)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned (or navbench 0.2 wrote)."""
        load_population_state(self, STATE, state)

    def retain(self, agents: Sequence[int]) -> SACPopulation:
        """A population of only ``agents`` (indices into this one), each continuing exactly
        as it would have here."""
        keep = list(agents)
        critics = member_rows(keep, self.agents, N_CRITICS)
        configs, seeds = [self.configs[k] for k in keep], [self.seeds[k] for k in keep]
        survivors = SACPopulation(configs, seeds, self.obs_dim, self.act_dim, self.device)
        survivors.load_state_dict(retained_state(self.state_dict(), STATE, keep, critics))
        return survivors

    def _streams(self) -> list[list[torch.Generator]]:
        return [self.act_generators, self.update_generators, self.replay.generators]


#: What a SAC population's state holds (navbench 0.2 wrote its generator groups as a list in
#: this order).
STATE = StateLayout(
    networks={"actor": "agents", "critic": "critics", "critic_target": "critics"},
    streams=("act", "update", "replay"),
    optimisers={"actor_opt": "agents", "critic_opt": "critics", "alpha_opt": "agents"},
    tensors={"log_alpha": "agents"},
)
