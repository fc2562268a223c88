"""Adam's compiled passes give torch's operations' numbers bit for bit, and StackedAdam uses
them on the CPU."""

import pytest
import torch

import navbench.agents.common.adam_kernels as kernels
from navbench.agents.common.adam import StackedAdam
from navbench.agents.common.networks import StackedMLP
from navbench.agents.common.seeding import agent_streams
from navbench.compiled import launch_threads


def _train(fused: bool, size: int, steps: int) -> tuple[torch.Tensor, ...]:
    """Weights and moments after ``steps`` steps from one start, through either path."""
    g = torch.Generator().manual_seed(7)
    params = torch.randn(size, generator=g) * 0.2
    lr = torch.where(torch.arange(size) < size // 2, 1e-3, 3e-3)  # two members' rates
    grad, m, v, denom = (torch.zeros(size) for _ in range(4))
    for step in range(1, steps + 1):
        grad.copy_(torch.randn(size, generator=g) * 10.0 ** float(step % 5 - 4))
        zeros = max(1, size // 10)
        grad[:zeros] = 0.0  # units that never fire: zero moments, the clamp
        grad[zeros : zeros + max(1, size // 50)] = 1e-37  # moments that become subnormal
        kernels.reference_step(fused, params, (grad, m, v, denom, lr), step, flush=step % 4 == 0)
    return params, m, v


@pytest.fixture(params=[1, 2], ids=["1-thread", "2-threads"])
def torch_threads(request):
    """torch (and with it the compiled passes) on 1 or 2 threads for the test, then as before."""
    before = torch.get_num_threads()
    launch_threads()  # first: numba's pool start resets the OpenMP count torch shares
    torch.set_num_threads(request.param)
    yield request.param
    torch.set_num_threads(before)


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")
@pytest.mark.parametrize("size", [3, 31, 1_000, 100_003])
def test_compiled_passes_are_torchs_operations_bit_for_bit(size, torch_threads):
    """On one thread and spread over two (the loops follow torch's thread count)."""
    if not kernels.matches_torch():
        pytest.skip("this machine's torch rounds otherwise: StackedAdam keeps torch's operations")
    spread = kernels.kernel_for_threads(kernels._moments_kernels) is kernels._moments_kernels[1]
    assert spread == (torch_threads > 1)
    fused, reference = _train(True, size, 9), _train(False, size, 9)
    assert bool((reference[1] == 0.0).any())  # the flush and zero gradients were exercised
    for a, b in zip(fused, reference, strict=True):
        assert torch.equal(a, b)


def test_the_optimiser_takes_the_compiled_passes_exactly_where_they_match_torch():
    """On a CPU stack with the default betas where the probe passes, and never with a first
    beta at most 0.5, whose lerp_ rounds otherwise (torch's numbers kept either way)."""
    net = StackedMLP(2, (4, 8, 1), agent_streams([0, 1], 0))
    lr = torch.tensor([1e-3, 1e-3])
    assert StackedAdam(net.parameters(), lr)._fused == kernels.matches_torch()
    assert not StackedAdam(net.parameters(), lr, betas=(0.4, 0.999))._fused


def test_a_population_member_steps_as_a_lone_optimiser():
    """Member 1 of a stack of three equals a stack of one holding only it: the fused passes
    are elementwise, whatever the offset of a member's slice."""
    trio = StackedMLP(3, (5, 16, 1), agent_streams([0, 1, 2], 0))
    lone = StackedMLP(1, (5, 16, 1), agent_streams([1], 0))
    lr = torch.tensor([1e-2, 3e-3, 1e-3])
    trio_opt = StackedAdam(trio.parameters(), lr)
    lone_opt = StackedAdam(lone.parameters(), lr[1:2])
    g = torch.Generator().manual_seed(3)
    for _ in range(20):
        grads = [torch.randn(p.shape, generator=g) for p in trio.parameters()]
        trio_opt.step(grads)
        lone_opt.step([grad[1:2] for grad in grads])
    for mine, theirs in zip(trio.parameters(), lone.parameters(), strict=True):
        assert torch.equal(mine[1:2], theirs)
