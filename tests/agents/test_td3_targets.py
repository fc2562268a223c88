"""TD3's target smoothing and critic target in compiled passes give torch's operations' numbers,
and a population trains the same with them as with the torch operations."""

import pytest
import torch

import navbench.agents.td3.targets as targets
from navbench.agents import ALGOS
from navbench.agents.td3.population import TD3Population
from navbench.agents.td3.targets import TD3Targets, torch_smoothed, torch_target

compiled = pytest.mark.skipif(
    not targets.matches_torch(), reason="this machine's torch rounds otherwise"
)


def _bits(t):
    return t.contiguous().view(torch.int32)


@compiled
@pytest.mark.parametrize("agents", [1, 3, 8])
@pytest.mark.parametrize("copies", [1, 2])
def test_the_compiled_passes_are_torchs_bit_for_bit(agents, copies):
    g = torch.Generator().manual_seed(agents * 10 + copies)
    std, clip = torch.rand(agents, generator=g) * 2.0, torch.rand(agents, generator=g) + 0.1
    gamma = torch.rand(agents, generator=g)
    fused = TD3Targets(std, clip, gamma)
    assert fused._arrays is not None
    for batch in (1, 32, 129):
        action = torch.rand(agents, batch, 2, generator=g) * 2.0 - 1.0
        noise = torch.randn(agents, batch, 2, generator=g)
        want = torch_smoothed(action, noise, std.view(-1, 1, 1), clip.view(-1, 1, 1))
        assert torch.equal(_bits(fused.smoothed(action.clone(), noise)), _bits(want))
        q = torch.randn(copies, agents, batch, generator=g)
        reward = torch.randn(agents, batch, generator=g)
        done = (torch.rand(agents, batch, generator=g) < 0.3).float()
        want = torch_target(q, reward, done, gamma.view(-1, 1))
        assert torch.equal(_bits(fused.target(q, reward, done)), _bits(want))


def test_a_layout_the_loops_do_not_take_gets_torchs_operations():
    """Strided critic values (and a gradient-carrying input) go to the torch operations."""
    fused = TD3Targets(torch.tensor([0.2]), torch.tensor([0.5]), torch.tensor([0.9]))
    q = torch.randn(1, 6, 2).permute(2, 0, 1)  # (2, 1, 6), not contiguous
    reward, done = torch.randn(1, 6), torch.zeros(1, 6)
    want = torch_target(q, reward, done, torch.tensor([[0.9]]))
    assert torch.equal(fused.target(q, reward, done), want)
    action = torch.zeros(1, 6, 2, requires_grad=True)
    noise = torch.randn(1, 6, 2)
    got = fused.smoothed(action, noise)
    assert got is not action and got.requires_grad


@compiled
def test_the_probe_refuses_loops_one_ulp_off(monkeypatch):
    real = targets._compiled_target

    def off(q, reward, done, gamma):
        out = real(q, reward, done, gamma)
        return torch.nextafter(out, torch.full_like(out, float("inf")))

    monkeypatch.setattr(targets, "_compiled_target", off)
    assert not targets.matches_torch.__wrapped__()
    monkeypatch.setattr(targets, "_compiled_target", real)
    assert targets.matches_torch.__wrapped__() == targets.matches_torch()


@compiled
@pytest.mark.parametrize("algo", ["td3", "ddpg"])
def test_a_population_trains_the_same_with_the_torch_operations(algo):
    config = ALGOS.get(algo).make_config(hidden=(16, 16), learning_starts=10, batch_size=16)
    pops = [TD3Population([config] * 2, [1, 2], 5, 2) for _ in range(2)]
    pops[1]._targets._arrays = None  # the torch operations
    g = torch.Generator().manual_seed(0)
    for _ in range(20):
        step = (torch.rand(2, 3, 5, generator=g), torch.rand(2, 3, 2, generator=g) * 2 - 1,
                torch.randn(2, 3, generator=g), torch.rand(2, 3, 5, generator=g),
                (torch.rand(2, 3, generator=g) < 0.2).float())  # fmt: skip
        for pop in pops:
            pop.store(*step)
            pop.learn()
    assert pops[0].updates == pops[1].updates > 0
    for name in ("actor", "critic", "actor_target", "critic_target"):
        assert torch.equal(getattr(pops[0], name).flat, getattr(pops[1], name).flat)


def test_shapes_the_loops_do_not_fit_get_torchs_operations():
    """A reward broadcast against the critics' values, or noise of another shape, is torch's
    broadcasting to do (the loops index packed arrays of one shape)."""
    fused = TD3Targets(torch.tensor([0.2, 0.1]), torch.tensor([0.5, 0.5]), torch.tensor([0.9, 0.8]))
    q, done = torch.randn(2, 2, 6), torch.zeros(2, 6)
    reward = torch.randn(2, 1)  # one reward per agent, broadcast
    want = torch_target(q, reward, done, fused.gamma)
    assert torch.equal(fused.target(q, reward, done), want)
    action, noise = torch.zeros(2, 6, 2), torch.randn(2, 1, 2)
    want = torch_smoothed(action, noise, fused.std, fused.clip)
    assert torch.equal(fused.smoothed(action.clone(), noise), want)
