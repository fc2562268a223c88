"""A one- or two-column layer (a critic's value, an actor's actions) sums the same way for every
stack size."""

import numpy as np
import pytest
import torch

from navbench.agents import ALGOS
from navbench.agents.common.one_column import (
    TORCH_LOOP_BELOW,
    affine,
    column_product,
    matches_torch,
)

needs_loop = pytest.mark.skipif(
    not matches_torch(), reason="this machine's torch sums stacks otherwise: baddbmm is kept"
)


def _factors(members, rows, inputs, seed=0, width=1):
    g = torch.Generator().manual_seed(seed)
    x = torch.randn(members, rows, inputs, generator=g)
    w = torch.randn(members, inputs, width, generator=g) / inputs**0.5
    b = torch.randn(members, 1, width, generator=g)
    return x, w, b


def _sums_in_order(x, w, b, bias_first):
    """The loop's sums written out in float32 scalars: input order, from the bias or from zero
    with the bias added last."""
    out = np.empty((x.shape[0], x.shape[1], w.shape[2]), dtype=np.float32)
    for s, i, j in np.ndindex(out.shape):
        acc = b[s, 0, j] if bias_first else np.float32(0.0)
        for k in range(x.shape[2]):
            acc = np.float32(acc + np.float32(x[s, i, k] * w[s, k, j]))
        out[s, i, j] = acc if bias_first else np.float32(b[s, 0, j] + acc)
    return out


@pytest.mark.parametrize("rows, width, bias_first", [(12, 2, False), (13, 2, True), (25, 1, True)])
def test_the_threshold_counts_every_column_s_multiply_adds(rows, width, bias_first):
    """16 inputs: 12 rows x 2 columns (384 multiply-adds a member) sum from zero, 13 x 2 (416)
    and 25 x 1 (400) from the bias, as torch's product does."""
    x, w, b = (t.numpy() for t in _factors(2, rows, 16, seed=rows, width=width))
    got = column_product(torch.from_numpy(x), w, b).numpy()
    assert np.array_equal(got, _sums_in_order(x, w, b, bias_first))
    assert not np.array_equal(got, _sums_in_order(x, w, b, not bias_first))


@pytest.mark.skipif(not matches_torch(2), reason="this machine's torch sums two columns otherwise")
@pytest.mark.parametrize("members", [1, 2, 8])
@pytest.mark.parametrize("rows, inputs", [(12, 16), (13, 16), (25, 16), (32, 128), (128, 128)])
def test_two_columns_are_torch_s_stacked_product(members, rows, inputs):
    """An actor's two actions: torch's loops column by column, its threshold counting both
    columns' multiply-adds (12 x 16 x 2 = 384 from zero, 13 x 16 x 2 = 416 from the bias)."""
    x, w, b = _factors(members, rows, inputs, seed=rows, width=2)
    stacked = column_product(x, w.numpy(), b.numpy())
    assert torch.equal(stacked, torch.baddbmm(b, x, w))
    assert torch.equal(affine(b, x, w), stacked)
    alone = column_product(x[-1:], w[-1:].numpy(), b[-1:].numpy())
    assert torch.equal(alone, stacked[-1:])


@needs_loop
@pytest.mark.parametrize("rows, inputs", [(3, 18), (24, 16), (25, 16), (32, 128), (256, 128)])
def test_the_loop_is_torch_s_stacked_product_and_a_lone_member_s_too(rows, inputs):
    """Below and above torch's own-loop size (TORCH_LOOP_BELOW multiply-adds), bit for bit;
    member 1 alone gives its row of the stack (torch's stack of one does not, above it)."""
    x, w, b = _factors(4, rows, inputs)
    stacked = column_product(x, w.numpy(), b.numpy())
    assert torch.equal(stacked, torch.baddbmm(b, x, w))
    alone = column_product(x[1:2], w[1:2].numpy(), b[1:2].numpy())
    assert torch.equal(alone, stacked[1:2])
    if (
        rows * inputs >= TORCH_LOOP_BELOW
    ):  # what the loop is for: MKL's kernel for one member sums otherwise
        assert not torch.equal(torch.baddbmm(b[1:2], x[1:2], w[1:2]), stacked[1:2])


@needs_loop
def test_gradients_through_the_loop_are_autograd_s_through_baddbmm():
    x, w, b = _factors(3, 40, 128, seed=1)
    grad = torch.randn(3, 40, 1, generator=torch.Generator().manual_seed(2))
    ours = [t.clone().requires_grad_(True) for t in (b, x, w)]
    theirs = [t.clone().requires_grad_(True) for t in (b, x, w)]
    out = affine(*ours)
    expected = torch.baddbmm(*theirs)
    assert torch.equal(out.detach(), expected.detach())
    for mine, other in zip(
        torch.autograd.grad(out, ours, grad),
        torch.autograd.grad(expected, theirs, grad),
        strict=True,
    ):
        assert torch.equal(mine, other)


def test_a_bias_per_row_keeps_baddbmm():
    """``baddbmm`` takes a bias ``(S, B, 1)`` too; the loop adds one bias per member, so such
    a call is left to torch."""
    x, w, _ = _factors(2, 32, 128)
    b = torch.randn(2, 32, 1, generator=torch.Generator().manual_seed(5))
    assert torch.equal(affine(b, x, w), torch.baddbmm(b, x, w))


def test_other_widths_and_dtypes_keep_baddbmm():
    g = torch.Generator().manual_seed(3)
    x, w, b = (
        torch.randn(2, 8, 5, generator=g),
        torch.randn(2, 5, 3, generator=g),
        torch.zeros(2, 1, 3),
    )
    assert torch.equal(affine(b, x, w), torch.baddbmm(b, x, w))
    x64, w64, b64 = x.double(), w[..., :1].double(), b[..., :1].double()
    assert affine(b64, x64, w64).dtype == torch.float64


@needs_loop
def test_a_lone_ddpg_agent_learns_as_agent_k_of_a_population_bit_for_bit():
    """The paper's 128-wide critic, one per agent: a lone agent's critic is a stack of one,
    the population's a stack of two. They drifted apart by about 1e-9 an update (MKL's kernel
    for the lone one); now the actor weights are equal after 61 updates."""
    spec = ALGOS.get("ddpg")
    config = spec.make_config(learning_starts=40, batch_size=32)
    pair = spec.build_population([config] * 2, [11, 23], 18, 2)
    lone = spec.build_population([config], [23], 18, 2)
    g = torch.Generator().manual_seed(0)
    for _ in range(100):
        obs = torch.rand((2, 1, 18), generator=g)
        both, alone = pair.act(obs, explore=True), lone.act(obs[1:], explore=True)
        reward, next_obs = torch.rand((2, 1), generator=g), torch.rand((2, 1, 18), generator=g)
        done = torch.zeros(2, 1)
        pair.store(obs, both, reward, next_obs, done)
        lone.store(obs[1:], alone, reward[1:], next_obs[1:], done[1:])
        pair.learn()
        lone.learn()
    assert lone.updates == 61
    for a, b in zip(pair.actor_weights(1), lone.actor_weights(0), strict=True):
        assert torch.equal(a, b)
