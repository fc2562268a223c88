"""Adam's one-pass step gives torch's operations' numbers bit for bit, its square roots are
torch's ``sqrt``'s, and StackedAdam takes it exactly where the probe says so."""

import pickle

import numpy as np
import pytest
import torch

import navbench.agents.common.adam_kernels as kernels
import navbench.agents.common.adam_one_pass as one_pass
from navbench.agents.common.adam import StackedAdam
from navbench.agents.common.networks import StackedMLP
from navbench.agents.common.seeding import agent_streams

needs_torchs_roots = pytest.mark.skipif(
    not one_pass.roots_match_torch(),
    reason="this machine's torch takes another square root (not MKL's SSE kernel, or no MKL): "
    "StackedAdam keeps its three passes",
)


def _train(use_one_pass: bool, size: int, steps: int) -> tuple[torch.Tensor, ...]:
    """Weights and moments after ``steps`` steps from one start, one pass or torch's
    operations (gradients of many sizes, zeros, subnormal moments, flushes, two rates)."""
    g = torch.Generator().manual_seed(7)
    params = torch.randn(size, generator=g) * 0.2
    lr = torch.where(torch.arange(size) < size // 2, 1e-3, 3e-3)
    grad, m, v, denom = (torch.zeros(size) for _ in range(4))
    tiny = torch.finfo(torch.float32).tiny
    for step in range(1, steps + 1):
        grad.copy_(torch.randn(size, generator=g) * 10.0 ** float(step % 5 - 4))
        zeros = max(1, size // 10)
        grad[:zeros] = 0.0
        grad[zeros : zeros + max(1, size // 50)] = 1e-37
        flush = step % 4 == 0
        if use_one_pass:
            correction = ((1.0 - 0.999**step) ** 0.5, 1e-8, -1.0 / (1.0 - 0.9**step))
            state = (grad, m, v, denom, lr, params)
            one_pass.step(state, (0.9, 0.999), tiny, flush, True, correction, True)
        else:
            kernels.reference_step(False, params, (grad, m, v, denom, lr), step, flush)
    return params, m, v


@needs_torchs_roots
@pytest.mark.parametrize("size", [3, 31, one_pass.BLOCK + 7, 100_003])
def test_one_pass_steps_are_torchs_operations_bit_for_bit(size, torch_threads):
    """On one thread and with the blocks spread over two; sizes under a block, over one and
    not a multiple of the eight lanes."""
    mine, torchs = _train(True, size, 9), _train(False, size, 9)
    assert bool((torchs[1] == 0.0).any())  # the flush and zero gradients were exercised
    for a, b in zip(mine, torchs, strict=True):
        assert torch.equal(a.view(torch.int32), b.view(torch.int32))


@needs_torchs_roots
def test_roots_of_signed_zeros_negatives_and_nans_are_torchs():
    """-0 stays -0 and a negative's root is +NaN, as torch's; LLVM, which takes any NaN for
    another, once folded that +NaN into the CPU's -NaN."""
    values = torch.tensor([-0.0, 0.0, -1.0, -1e-40, float("-inf"), float("nan"), -float("nan")])
    got = values.clone()
    one_pass.roots(got.numpy())
    assert got.view(torch.int32).tolist() == torch.sqrt(values).view(torch.int32).tolist()
    assert got.view(torch.int32)[2].item() == 0x7FC00000


def test_the_optimiser_takes_one_pass_exactly_where_it_matches_torch():
    net = StackedMLP(2, (4, 8, 1), agent_streams([0, 1], 0))
    lr = torch.tensor([1e-3, 1e-3])
    optimiser = StackedAdam(net.parameters(), lr)
    assert optimiser._one_pass == (optimiser._fused and one_pass.matches_torch())
    assert not StackedAdam(net.parameters(), lr, betas=(0.4, 0.999))._one_pass


def test_an_optimiser_pickled_before_the_one_pass_step_loads_and_steps():
    """A pickle without ``_one_pass`` (written by an older navbench) takes the three passes."""
    net = StackedMLP(1, (4, 8, 1), agent_streams([0], 0))
    optimiser = StackedAdam(net.parameters(), torch.tensor([1e-3]))
    state = optimiser.__getstate__()
    del state["_one_pass"]
    old = object.__new__(StackedAdam)
    old.__setstate__(pickle.loads(pickle.dumps(state)))
    assert old._one_pass is False
    old.step([torch.ones_like(p) for p in net.parameters()])
    assert old.step_count == 1


@pytest.mark.exhaustive
@needs_torchs_roots
def test_roots_are_torchs_sqrt_for_every_float32():
    """All 2^32 bit patterns, in chunks of 2^24 (about 30 s)."""
    chunk = 1 << 24
    for start in range(0, 1 << 32, chunk):
        bits = np.arange(start, start + chunk, dtype=np.uint64).astype(np.uint32)
        values = torch.from_numpy(bits.view(np.float32))
        got = values.clone()
        one_pass.roots(got.numpy())
        want = torch.sqrt(values)
        if not torch.equal(got.view(torch.int32), want.view(torch.int32)):
            wrong = (got.view(torch.int32) != want.view(torch.int32)).nonzero()[0].item()
            pytest.fail(f"root of {hex(int(bits[wrong]))} differs from torch's sqrt")
