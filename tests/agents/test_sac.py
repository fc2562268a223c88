"""SAC against hand-written formulas on fixed tensors, and its population properties."""

import copy
import math

import pytest
import torch
from torch.distributions import Normal

from navbench.agents import ALGOS
from navbench.agents.common.networks import critic_values
from navbench.agents.sac.population import LOG_STD_MAX, SACPopulation, squashed_log_prob

OBS, ACT, HIDDEN, BATCH = 5, 2, (8, 8), 6


def sac_config(**changes):
    return ALGOS.get("sac").make_config(hidden=HIDDEN, **changes)


def _batch(k, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (
        torch.rand(k, BATCH, OBS, generator=g),
        2 * torch.rand(k, BATCH, ACT, generator=g) - 1,
        torch.randn(k, BATCH, generator=g),
        torch.rand(k, BATCH, OBS, generator=g),
        (torch.rand(k, BATCH, generator=g) < 0.3).float(),
    )


def _by_hand(pop, obs, generator):
    """An action and its log-probability the textbook way: u ~ N(mu, sigma), a = tanh(u),
    log pi(a) = log N(u) - log(1 - tanh(u)^2), from a copy of the population's stream."""
    out = pop.actor(obs)[0]
    mean, log_std = out[:, :ACT], out[:, ACT:].clamp(-20.0, LOG_STD_MAX)
    eps = torch.randn(BATCH, ACT, generator=generator)
    u = mean + log_std.exp() * eps
    log_prob = Normal(mean, log_std.exp()).log_prob(u).sum(1) - torch.log(
        1 - torch.tanh(u) ** 2
    ).sum(1)
    return torch.tanh(u), log_prob


def test_log_probability_has_the_tanh_correction():
    g = torch.Generator().manual_seed(0)
    mean, log_std = torch.randn(4, 3, generator=g), 0.3 * torch.randn(4, 3, generator=g)
    u = mean + log_std.exp() * torch.randn(4, 3, generator=g)
    normal = Normal(mean, log_std.exp()).log_prob(u).sum(1)
    expected = normal - torch.log(1 - torch.tanh(u) ** 2).sum(1)
    torch.testing.assert_close(squashed_log_prob(u, mean, log_std), expected, rtol=1e-5, atol=1e-5)
    # far out in the tail the plain formula underflows to inf; the stable one stays finite
    # and follows log(1 - tanh(u)^2) ~ 2 (log 2 - |u|)
    big = torch.tensor([[30.0]])
    value = squashed_log_prob(big, torch.zeros(1, 1), torch.zeros(1, 1))
    assert math.isfinite(value.item())
    assert value.item() == pytest.approx(
        -0.5 * 900 - 0.5 * math.log(2 * math.pi) - 2 * (math.log(2) - 30)
    )


def test_critics_regress_onto_the_soft_target():
    pop = SACPopulation([sac_config(initial_alpha=0.7)], [0], OBS, ACT)
    obs, act, rew, next_obs, done = _batch(1)
    g = copy.deepcopy(pop.update_generators[0])
    with torch.no_grad():
        next_action, next_log_prob = _by_hand(pop, next_obs, g)
        q_next = critic_values(pop.critic_target, next_obs, next_action[None], 2)[:, 0]
        soft = torch.minimum(q_next[0], q_next[1]) - 0.7 * next_log_prob
        y = rew[0] + 0.99 * (1 - done[0]) * soft
        q_online = critic_values(pop.critic, obs, act, 2)[:, 0]
    stats = pop.update((obs, act, rew, next_obs, done))
    expected = ((q_online - y) ** 2).mean(dim=1).sum()
    torch.testing.assert_close(stats["critic_loss"][0], expected, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(stats["alpha"][0], torch.tensor(0.7), rtol=1e-6, atol=0)


def test_actor_and_temperature_losses():
    cfg = sac_config(initial_alpha=0.5, target_entropy=-1.5, alpha_lr=0.01)
    pop = SACPopulation([cfg], [3], OBS, ACT)
    obs, act, rew, next_obs, done = _batch(1, seed=1)
    g = copy.deepcopy(pop.update_generators[0])
    actor_before = pop.actor.clone()
    log_alpha_before = pop.log_alpha.detach().clone()
    _by_hand(pop, next_obs, g)  # the target's draw comes first from the same stream
    stats = pop.update((obs, act, rew, next_obs, done))
    with torch.no_grad():
        # the actor loss: the actor before its step, the critics after theirs
        out = actor_before(obs)[0]
        mean, log_std = out[:, :ACT], out[:, ACT:].clamp(-20.0, LOG_STD_MAX)
        u = mean + log_std.exp() * torch.randn(BATCH, ACT, generator=g)
        log_prob = Normal(mean, log_std.exp()).log_prob(u).sum(1) - torch.log(
            1 - torch.tanh(u) ** 2
        ).sum(1)
        q = critic_values(pop.critic, obs, torch.tanh(u)[None], 2)[:, 0]
        actor_loss = (0.5 * log_prob - torch.minimum(q[0], q[1])).mean()
    torch.testing.assert_close(stats["actor_loss"][0], actor_loss, rtol=1e-5, atol=1e-5)
    gap = (log_prob + -1.5).mean()
    torch.testing.assert_close(stats["alpha_loss"][0], -math.log(0.5) * gap, rtol=1e-5, atol=1e-6)
    # Adam's first step moves log(alpha) by lr against the sign of its gradient, -gap
    step = pop.log_alpha.detach() - log_alpha_before
    torch.testing.assert_close(step, torch.sign(gap).view(1) * 0.01, rtol=1e-4, atol=1e-7)


def test_targets_are_a_tau_blend_every_update_and_the_actor_has_none():
    pop = SACPopulation([sac_config(tau=0.25)], [0], OBS, ACT)
    before = [t.clone() for t in pop.critic_target.parameters()]
    pop.update(_batch(1))
    for t, old, p in zip(
        pop.critic_target.parameters(), before, pop.critic.parameters(), strict=True
    ):
        torch.testing.assert_close(t, 0.75 * old + 0.25 * p.detach())
    assert not hasattr(pop, "actor_target")


def test_default_target_entropy_is_minus_the_action_size():
    pop = SACPopulation([sac_config(), sac_config(target_entropy=-0.5)], [0, 1], OBS, ACT)
    assert pop._target_entropy.view(-1).tolist() == [-2.0, -0.5]
    assert torch.allclose(pop.alpha, torch.ones(2))


def test_agent_k_of_a_population_updates_like_a_lone_agent():
    cfg = sac_config(actor_lr=1e-2, critic_lr=1e-2, alpha_lr=1e-2)
    pop = SACPopulation([cfg] * 3, [11, 22, 33], OBS, ACT)
    lone = SACPopulation([cfg], [22], OBS, ACT)
    for step in range(4):
        batch = _batch(3, seed=step)
        pop.update(batch)
        lone.update(tuple(t[1:2] for t in batch))
    for net_pop, net_lone in ((pop.actor, lone.actor), (pop.critic_target, lone.critic_target)):
        for a, b in zip(net_pop.parameters(), net_lone.parameters(), strict=True):
            for j in range(a.shape[0] // 3):
                torch.testing.assert_close(a[j * 3 + 1], b[j], rtol=1e-6, atol=1e-7)
    torch.testing.assert_close(pop.log_alpha[1], lone.log_alpha[0])


def test_acting_explores_by_sampling_and_evaluates_on_the_mean():
    pop = SACPopulation([sac_config(learning_starts=0)], [0], OBS, ACT)
    obs = torch.rand(1, 4, OBS)
    deterministic = pop.act(obs, explore=False)
    mean = pop.actor(obs)[..., :ACT]
    torch.testing.assert_close(deterministic, torch.tanh(mean))
    explored = pop.act(obs, explore=True)
    assert not torch.equal(explored, deterministic) and explored.abs().max() < 1
    weights = pop.actor_weights(0)
    from navbench.agents.policy import Policy

    policy = Policy(weights, "sac", {}, pop.architecture)
    torch.testing.assert_close(torch.from_numpy(policy(obs[0].numpy())), deterministic[0])


def test_replay_noise_reaches_sacs_replay():
    pop = SACPopulation([ALGOS.get("dl-sac").make_config(hidden=HIDDEN)], [0], OBS, ACT)
    assert pop.replay.perturb_std == [0.05]
    obs = torch.zeros(1, 3, OBS)
    pop.store(obs, torch.zeros(1, 3, ACT), torch.zeros(1, 3), obs, torch.zeros(1, 3))
    assert pop.replay.obs[0, :3].std() > 0.01 and torch.equal(
        pop.replay.action[0, :3], torch.zeros(3, ACT)
    )


def test_the_hand_backpropagated_actor_step_is_autograds_bit_for_bit():
    pop = SACPopulation([sac_config(actor_lr=1e-2)] * 2, [3, 4], OBS, ACT)
    twin = copy.deepcopy(pop)
    obs = _batch(2)[0]
    alpha = pop.alpha.view(-1, 1)
    loss, log_prob = pop.improve_actor(obs, alpha)
    # the same step, all autograd: sample, both critics, the minimum, the loss
    new_action, expected_log_prob = twin.sample(obs, twin.update_generators)
    q_pi = critic_values(twin.critic, obs, new_action, 2).min(dim=0).values
    expected = (alpha * expected_log_prob - q_pi).mean(dim=1)
    twin.actor_opt.step(torch.autograd.grad(expected.sum(), twin.actor.parameters()))
    assert torch.equal(loss, expected.detach())
    assert torch.equal(log_prob, expected_log_prob.detach())
    for mine, theirs in zip(pop.actor.parameters(), twin.actor.parameters(), strict=True):
        assert torch.equal(mine, theirs)
