"""Shared learner parts: hand backpropagation, flat Adam and target updates are exact."""

import copy

import pytest
import torch

from navbench.agents.common.adam import _TINY, FLUSH_EVERY, StackedAdam, flat_view
from navbench.agents.common.critic import fit_critics, td_loss
from navbench.agents.common.networks import StackedMLP, critic_input, per_member, soft_update
from navbench.agents.common.seeding import agent_streams


def _stack(members, sizes, tanh=False, seed=0):
    return StackedMLP(members, sizes, agent_streams(range(seed, seed + members), 0), tanh=tanh)


@pytest.mark.parametrize("hidden", [16, 33])
@pytest.mark.parametrize("width", [1, 2, 3])
@pytest.mark.parametrize("tanh", [False, True])
def test_hand_backward_is_autograd_bit_for_bit(tanh, width, hidden):
    """Output widths 1 and 2 take the narrow forms of narrow_grads where this machine computes
    them exactly for the hidden width (33: where the transposed gradient sums otherwise); 3
    the plain ones."""
    net = _stack(4, (6, hidden, hidden, width), tanh=tanh)
    g = torch.Generator().manual_seed(1)
    x = torch.randn(4, 32, 6, generator=g, requires_grad=True)
    grad_out = torch.randn(4, 32, width, generator=g)
    out = net(x)
    expected = torch.autograd.grad(out, [x, *net.parameters()], grad_out)
    taped, tape = net.forward_taped(x.detach())
    grads = [torch.empty_like(p) for p in net.parameters()]
    grad_x = net.backward(tape, grad_out, grads, input_grad=True)
    assert torch.equal(taped, out.detach())
    assert torch.equal(grad_x, expected[0])
    for mine, theirs in zip(grads, expected[1:], strict=True):
        assert torch.equal(mine, theirs)


def test_hand_backward_through_the_first_members_only():
    net = _stack(6, (5, 8, 1))
    x = torch.randn(3, 10, 5, requires_grad=True)
    (expected,) = torch.autograd.grad(net(x, first=3).sum(), [x])
    _, tape = net.forward_taped(x.detach(), first=3)
    got = net.backward(tape, torch.ones(3, 10, 1), input_grad=True)
    assert torch.equal(got, expected)


def _autograd_adam_critics(critic, lr, obs, action, target, copies, steps):
    """The critics' step written with autograd and a per-tensor Adam, the textbook way."""
    params = [p.detach().clone().requires_grad_(True) for p in critic.parameters()]
    m = [torch.zeros_like(p) for p in params]
    v = [torch.zeros_like(p) for p in params]
    for t in range(1, steps + 1):
        x = critic_input(obs, action, copies)
        for layer in range(len(params) // 2):
            x = torch.baddbmm(params[2 * layer + 1], x, params[2 * layer])
            if layer < len(params) // 2 - 1:
                x = torch.relu(x)
        q = x.view(copies, obs.shape[0], -1)
        grads = torch.autograd.grad(((q - target) ** 2).mean(dim=2).sum(), params)
        with torch.no_grad():
            for p, g, mi, vi in zip(params, grads, m, v, strict=True):
                mi.lerp_(g, 0.1)
                vi.mul_(0.999).addcmul_(g, g, value=0.001)
                denom = torch.sqrt(vi) / ((1 - 0.999**t) ** 0.5) + 1e-8
                ratio = (mi / denom) * lr.view(-1, *([1] * (p.dim() - 1)))
                p.add_(ratio, alpha=-1.0 / (1 - 0.9**t))
    return params


def test_fit_critics_is_autograd_and_textbook_adam_bit_for_bit():
    k, copies = 3, 2
    critic = _stack(copies * k, (7, 16, 16, 1))
    lr = torch.tensor([1e-2, 3e-3, 1e-3]).repeat(copies)
    g = torch.Generator().manual_seed(2)
    obs = torch.randn(k, 8, 5, generator=g)
    obs[..., 0] = -50.0  # some units never fire: zero gradients, zero second moments
    action = torch.rand(k, 8, 2, generator=g)
    target = torch.randn(k, 8, generator=g)
    expected = _autograd_adam_critics(critic, lr, obs, action, target, copies, steps=6)
    opt = StackedAdam(critic.parameters(), lr)
    for _ in range(6):
        loss = td_loss(fit_critics(critic, opt, obs, action, target, copies))
    assert loss.shape == (copies, k)
    assert any(bool((v == 0).any()) for v in opt.exp_avg_sq)
    for mine, theirs in zip(critic.parameters(), expected, strict=True):
        assert torch.equal(mine.detach(), theirs.detach())


def test_adam_updates_scattered_tensors_like_a_flat_stack():
    net = _stack(2, (4, 8, 2))
    loose = [p.detach().clone() for p in net.parameters()]
    assert flat_view(net.parameters()) is not None and flat_view(loose) is None
    lr = torch.tensor([1e-2, 1e-3])
    flat_opt, loose_opt = StackedAdam(net.parameters(), lr), StackedAdam(loose, lr)
    g = torch.Generator().manual_seed(3)
    for _ in range(3):
        grads = [torch.randn(p.shape, generator=g) for p in loose]
        flat_opt.step(grads)
        loose_opt.step(grads)
    for a, b in zip(net.parameters(), loose, strict=True):
        assert torch.equal(a.detach(), b)


def test_a_copied_optimiser_steps_its_own_copy_of_the_parameters():
    """A deep copy (of a population, say) updates the copied weights, not arrays of its own:
    the compiled passes' numpy views are made again for the copy; changed learning rates
    reach them too."""
    net = _stack(2, (4, 8, 2))
    opt = StackedAdam(net.parameters(), torch.tensor([1e-2, 1e-3]))
    twin_net, twin = copy.deepcopy((net, opt))
    g = torch.Generator().manual_seed(4)
    for lr in (None, torch.tensor([3e-2, 0.0])):
        if lr is not None:
            opt.lr = twin.lr = lr
        grads = [torch.randn(p.shape, generator=g) for p in net.parameters()]
        before = twin_net.flat.clone()
        opt.step(grads)
        twin.step(grads)
        assert torch.equal(twin_net.flat, net.flat) and not torch.equal(twin_net.flat, before)


def test_subnormal_moments_are_flushed_to_zero_without_changing_a_weight(monkeypatch):
    import navbench.agents.common.adam as adam

    g = torch.Generator().manual_seed(4)
    start = 0.1 * torch.randn(2, 64, generator=g)
    grads = [torch.randn(2, 64, generator=g) for _ in range(2 * FLUSH_EVERY)]
    for grad in grads:
        grad[:, :16] = 0.0  # weights whose gradient stopped (a ReLU that no longer fires)

    def train(flush_every):
        monkeypatch.setattr(adam, "FLUSH_EVERY", flush_every)
        p = start.clone()
        opt = StackedAdam([p], torch.tensor([1e-3, 1e-2]))
        opt.step([torch.randn(2, 64, generator=torch.Generator().manual_seed(5))])
        opt.exp_avg[0][:, :16] = 1e-40  # their first moments decayed into the subnormals
        opt.exp_avg_sq[0][:, :8] = 1e-41
        for grad in grads:
            opt.step([grad])
        return p, opt

    flushed, opt = train(FLUSH_EVERY)
    kept, unflushed = train(10**9)
    assert bool((opt.exp_avg[0][:, :16] == 0.0).all())
    assert bool((opt.exp_avg_sq[0][:, :8] == 0.0).all())
    assert bool((unflushed.exp_avg[0][:, :16] != 0.0).any())  # the control kept them
    assert bool((opt.exp_avg[0][:, 16:].abs() >= _TINY).all())  # normal moments untouched
    assert torch.equal(flushed, kept)  # and no weight moved differently


def test_soft_update_of_a_member_ignores_the_other_members_rates():
    online, target = _stack(3, (4, 8, 1)), _stack(3, (4, 8, 1), seed=10)
    lone_online, lone_target = _stack(1, (4, 8, 1), seed=1), _stack(1, (4, 8, 1), seed=11)
    soft_update(target, online, torch.tensor([0.5, 0.005, 0.2]))
    soft_update(lone_target, lone_online, torch.tensor([0.005]))
    for a, b in zip(target.parameters(), lone_target.parameters(), strict=True):
        assert torch.equal(a[1], b[0])


def test_per_member_spreads_values_over_the_flat_buffer():
    net = _stack(2, (3, 4, 1))
    spread = per_member(net, torch.tensor([1.0, 2.0]))
    params = net.parameters()
    for p, piece in zip(params, spread.split([p.numel() for p in params]), strict=True):
        piece = piece.view(p.shape)
        assert bool((piece[0] == 1.0).all()) and bool((piece[1] == 2.0).all())


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_a_population_on_another_device_keeps_everything_there(algo):
    """The meta device computes shapes only and refuses to mix with CPU tensors, so a full
    step there shows nothing of a GPU population would be left on (or copied to) the CPU."""
    from navbench.agents import ALGOS

    spec = ALGOS.get(algo)
    config = spec.make_config(hidden=(8, 8), batch_size=4, learning_starts=1, buffer_size=16)
    pop = spec.build_population([config] * 2, [0, 1], 5, 2, device="meta")
    obs = torch.zeros(2, 3, 5, device="meta")
    action = pop.act(obs, explore=True)
    assert action.device.type == "meta" and action.shape == (2, 3, 2)
    reward = torch.zeros(2, 3, device="meta")
    pop.store(obs, action, reward, obs, reward)
    assert pop.learn() is not None and pop.learn() is not None  # critics, actor, targets
    assert pop.act(obs, explore=False).device.type == "meta"
    survivors = pop.retain([1])
    assert survivors.agents == 1 and survivors.act(obs[:1], explore=True).device.type == "meta"
    assert survivors.learn() is not None


def test_a_plugin_population_without_a_device_argument_trains_on_the_cpu_only():
    from navbench.agents.registry import AlgoSpec
    from navbench.agents.td3.config import TD3Config

    class CpuOnly:
        def __init__(self, configs, seeds, obs_dim, act_dim):
            pass

    spec = AlgoSpec("cpu only", TD3Config, CpuOnly)
    with pytest.raises(TypeError, match="CpuOnly trains on the CPU only"):
        spec.build_population([TD3Config()], [0], 5, 2, device="cuda")
