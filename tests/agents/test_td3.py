"""The TD3-family update against a hand-written single-agent reference (CleanRL style)."""

import copy

import pytest
import torch
from torch import nn

from navbench.agents import ALGOS
from navbench.agents.td3.population import TD3Population

OBS, ACT, HIDDEN, BATCH = 5, 2, (8, 8), 6


def td3_config(**changes):
    return ALGOS.get("td3").make_config(**changes)


def ddpg_config(**changes):
    return ALGOS.get("ddpg").make_config(**changes)


def dl_ddpg_config(**changes):
    return ALGOS.get("dl-ddpg").make_config(**changes)


def _population(config, seeds=(0,)):
    configs = [config] * len(seeds)
    return TD3Population(configs, list(seeds), OBS, ACT)


def _linear_stack(stacked, member):
    """nn.Sequential copy of member ``member`` of a StackedMLP."""
    layers = []
    for i, (w, b) in enumerate(zip(stacked.weights, stacked.biases, strict=True)):
        lin = nn.Linear(w.shape[1], w.shape[2])
        with torch.no_grad():
            lin.weight.copy_(w[member].T)
            lin.bias.copy_(b[member, 0])
        layers.append(lin)
        if i < len(stacked.weights) - 1:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Reference:
    """One agent, written out the textbook way with nn.Linear and torch.optim.Adam."""

    def __init__(self, pop, agent, cfg):
        k = pop.agents
        self.cfg = cfg
        self.actor = nn.Sequential(_linear_stack(pop.actor, agent), nn.Tanh())
        self.actor_target = nn.Sequential(_linear_stack(pop.actor_target, agent), nn.Tanh())
        self.critics = [_linear_stack(pop.critic, j * k + agent) for j in range(cfg.n_critics)]
        self.critic_targets = [
            _linear_stack(pop.critic_target, j * k + agent) for j in range(cfg.n_critics)
        ]
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.actor_lr)
        params = [p for c in self.critics for p in c.parameters()]
        self.critic_opt = torch.optim.Adam(params, lr=cfg.critic_lr)
        self.updates = 0

    def update(self, obs, act, rew, next_obs, done, smoothing_noise):
        cfg = self.cfg
        with torch.no_grad():
            noise = (smoothing_noise * cfg.policy_noise).clamp(-cfg.noise_clip, cfg.noise_clip)
            next_act = (self.actor_target(next_obs) + noise).clamp(-1, 1)
            x = torch.cat([next_obs, next_act], 1)
            q_next = torch.stack([c(x).squeeze(1) for c in self.critic_targets]).min(0).values
            y = rew + cfg.gamma * (1 - done) * q_next
        x = torch.cat([obs, act], 1)
        loss = sum(((c(x).squeeze(1) - y) ** 2).mean() for c in self.critics)
        self.critic_opt.zero_grad()
        loss.backward()
        self.critic_opt.step()
        self.updates += 1
        if self.updates % cfg.policy_delay == 0:
            actor_loss = -self.critics[0](torch.cat([obs, self.actor(obs)], 1)).mean()
            self.actor_opt.zero_grad()
            actor_loss.backward()
            self.actor_opt.step()
            with torch.no_grad():
                nets = [
                    (self.actor_target, self.actor),
                    *zip(self.critic_targets, self.critics, strict=True),
                ]
                for target, online in nets:
                    for t, p in zip(target.parameters(), online.parameters(), strict=True):
                        t.mul_(1 - cfg.tau).add_(cfg.tau * p)


def _batch(k, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (
        torch.rand(k, BATCH, OBS, generator=g),
        2 * torch.rand(k, BATCH, ACT, generator=g) - 1,
        torch.randn(k, BATCH, generator=g),
        torch.rand(k, BATCH, OBS, generator=g),
        (torch.rand(k, BATCH, generator=g) < 0.3).float(),
    )


def _assert_matches(pop, ref, agent=0):
    k = pop.agents
    got = _linear_stack(pop.actor, agent)
    for a, b in zip(got.parameters(), ref.actor[0].parameters(), strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)
    got_t = _linear_stack(pop.actor_target, agent)
    for a, b in zip(got_t.parameters(), ref.actor_target[0].parameters(), strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)
    for j in range(pop.n_critics):
        for net, ref_net in (
            (pop.critic, ref.critics[j]),
            (pop.critic_target, ref.critic_targets[j]),
        ):
            got_c = _linear_stack(net, j * k + agent)
            for a, b in zip(got_c.parameters(), ref_net.parameters(), strict=True):
                torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(
    "config",
    [
        td3_config(hidden=HIDDEN, actor_lr=1e-2, critic_lr=2e-2, tau=0.1),
        ddpg_config(hidden=HIDDEN, actor_lr=1e-2, critic_lr=2e-2, tau=0.1),
    ],
    ids=["td3", "ddpg"],
)
def test_updates_match_the_reference(config):
    pop = _population(config)
    ref = Reference(pop, 0, config)
    for step in range(5):
        batch = _batch(1, seed=step)
        # the smoothing noise the population will draw (TD3 only)
        g = copy.deepcopy(pop.target_generators[0])
        noise = torch.randn(BATCH, ACT, generator=g) if pop.smoothing else torch.zeros(BATCH, ACT)
        stats = pop.update(batch)
        ref.update(*(t[0] for t in batch), noise)
        _assert_matches(pop, ref)
        assert ("actor_loss" in stats) == ((step + 1) % config.policy_delay == 0)


def test_td3_target_is_the_min_of_twin_targets_with_clipped_smoothing():
    cfg = td3_config(hidden=HIDDEN, policy_noise=5.0, noise_clip=0.5)
    pop = _population(cfg)
    obs, act, rew, next_obs, done = _batch(1)
    g = copy.deepcopy(pop.target_generators[0])
    raw = torch.randn(BATCH, ACT, generator=g) * 5.0
    noise = raw.clamp(-0.5, 0.5)
    assert (raw.abs() > 0.5).any()  # the clip matters here
    with torch.no_grad():
        a2 = (pop.actor_target(next_obs)[0] + noise).clamp(-1, 1)
        q = pop.critic_values(pop.critic_target, next_obs, a2[None])[:, 0]
        expected = rew[0] + 0.99 * (1 - done[0]) * torch.minimum(q[0], q[1])
        # what the update regresses the critics onto: recover it from the loss gradient
        q_online = pop.critic_values(pop.critic, obs, act)[:, 0]
    stats = pop.update((obs, act, rew, next_obs, done))
    loss = ((q_online - expected) ** 2).mean(dim=1).sum()
    torch.testing.assert_close(stats["critic_loss"][0], loss, rtol=1e-5, atol=1e-6)


def test_ddpg_target_uses_its_single_critic_without_smoothing():
    cfg = ddpg_config(hidden=HIDDEN)
    pop = _population(cfg)
    assert pop.n_critics == 1 and not pop.smoothing and cfg.policy_delay == 1
    obs, act, rew, next_obs, done = _batch(1)
    with torch.no_grad():
        a2 = pop.actor_target(next_obs)
        expected = rew + 0.99 * (1 - done) * pop.critic_values(pop.critic_target, next_obs, a2)[0]
        q_online = pop.critic_values(pop.critic, obs, act)[0]
    stats = pop.update((obs, act, rew, next_obs, done))
    torch.testing.assert_close(stats["critic_loss"], ((q_online - expected) ** 2).mean(1))
    assert "actor_loss" in stats  # no delay


def test_actor_loss_is_minus_the_first_critic_of_the_actor_action():
    cfg = td3_config(hidden=HIDDEN, policy_delay=1)
    pop = _population(cfg)
    obs = _batch(1)[0]
    actor_before = pop.actor.clone()
    stats = pop.update(_batch(1))
    # the actor loss uses the critic after its own step and the actor before its step
    with torch.no_grad():
        expected = -pop.critic_values(pop.critic, obs, actor_before(obs))[0].mean(1)
    torch.testing.assert_close(stats["actor_loss"], expected, rtol=1e-5, atol=1e-6)


def test_soft_update_is_a_tau_blend():
    cfg = td3_config(hidden=HIDDEN, tau=0.25)
    pop = _population(cfg)
    with torch.no_grad():
        for p in pop.actor.parameters():
            p.add_(1.0)
    targets = [t.clone() for t in pop.actor_target.parameters()]
    online = [p.detach().clone() for p in pop.actor.parameters()]
    pop.soft_update()
    for t, old, p in zip(pop.actor_target.parameters(), targets, online, strict=True):
        torch.testing.assert_close(t, 0.75 * old + 0.25 * p)


def test_td3_delays_the_actor_and_the_targets():
    cfg = td3_config(hidden=HIDDEN, policy_delay=3)
    pop = _population(cfg)
    snapshot = lambda net: [p.detach().clone() for p in net.parameters()]  # noqa: E731
    for step in range(1, 7):
        actor, target, critic_target = (
            snapshot(pop.actor),
            snapshot(pop.actor_target),
            snapshot(pop.critic_target),
        )
        pop.update(_batch(1, seed=step))
        changed = lambda old, net: any(  # noqa: E731
            not torch.equal(a, b) for a, b in zip(old, net.parameters(), strict=True)
        )
        delayed_step = step % 3 == 0
        assert changed(actor, pop.actor) == delayed_step
        assert changed(target, pop.actor_target) == delayed_step
        assert changed(critic_target, pop.critic_target) == delayed_step


def test_agent_k_of_a_population_updates_like_a_lone_agent():
    cfg = td3_config(hidden=HIDDEN, actor_lr=1e-2, critic_lr=1e-2, policy_delay=1)
    seeds = [11, 22, 33]
    pop = _population(cfg, seeds)
    lone = _population(cfg, [22])
    # same initial weights (each agent initialises from its own seed)
    for a, b in zip(pop.actor.parameters(), lone.actor.parameters(), strict=True):
        torch.testing.assert_close(a[1], b[0], rtol=0, atol=0)
    for step in range(4):
        batch = _batch(3, seed=step)
        pop.update(batch)
        lone.update(tuple(t[1:2] for t in batch))
    for net_pop, net_lone in ((pop.actor, lone.actor), (pop.critic_target, lone.critic_target)):
        for a, b in zip(net_pop.parameters(), net_lone.parameters(), strict=True):
            members = a.shape[0] // 3
            for j in range(members):
                torch.testing.assert_close(a[j * 3 + 1], b[j], rtol=1e-6, atol=1e-7)


def test_per_agent_hyperparameters_stay_per_agent():
    slow = td3_config(hidden=HIDDEN, actor_lr=1e-6, critic_lr=1e-6, policy_delay=1)
    fast = slow.with_(actor_lr=1e-2, critic_lr=1e-2)
    pop = TD3Population([slow, fast], [1, 2], OBS, ACT)
    before = [p.detach().clone() for p in pop.critic.parameters()]
    pop.update(_batch(2))
    moved = [
        (p.detach() - b).abs().amax(dim=tuple(range(1, p.dim())))
        for p, b in zip(pop.critic.parameters(), before, strict=True)
    ]
    for m in moved:  # members: critic0 agent0, critic0 agent1, critic1 agent0, critic1 agent1
        assert m[1] > 100 * m[0] and m[3] > 100 * m[2]


def test_shared_fields_must_agree():
    a = td3_config(hidden=HIDDEN)
    with pytest.raises(ValueError, match="batch_size: must be the same"):
        TD3Population([a, a.with_(batch_size=64)], [0, 1], OBS, ACT)


def test_dl_ddpg_is_ddpg_with_a_replay_perturbation():
    dl = dl_ddpg_config()
    plain = ddpg_config()
    assert dl.replay_noise_std == 0.05
    assert dl.with_(replay_noise_std=0.0) == plain
