"""Adam's one-pass step gives torch's operations' numbers bit for bit, its square roots are
torch's ``sqrt``'s, and StackedAdam takes it exactly where the probe says so."""

import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
import torch

import navbench.agents.common.adam_kernels as kernels
import navbench.agents.common.adam_one_pass as one_pass
from navbench.agents.common.adam import StackedAdam
from navbench.agents.common.networks import StackedMLP
from navbench.agents.common.seeding import agent_streams

needs_torchs_roots = pytest.mark.skipif(
    one_pass.root_kind() != one_pass.MKL_SSE,
    reason="this machine's torch takes another square root than MKL's SSE kernel (the "
    "correctly rounded one, checked below, or one no pass reproduces)",
)


def _correctly_rounded(x: torch.Tensor) -> torch.Tensor:
    """The correctly rounded float32 square roots of ``x`` (through float64: exact for sqrt)."""
    return x.double().sqrt().float()


def _steps(use_one_pass: bool, size: int, raise_zeros: bool, accumulate: bool, kind=None):
    """Parameters (or, without ``accumulate``, the last ratio) and moments after nine steps
    from one start, one pass or torch's operations with the same flags (gradients of many
    sizes, zeros, subnormal moments, a flush every fourth step, two learning rates); ``kind``
    :data:`~one_pass.CORRECT`: the correctly rounded roots on both sides."""
    g = torch.Generator().manual_seed(7)
    params = torch.randn(size, generator=g) * 0.2
    lr = torch.where(torch.arange(size) < size // 2, 1e-3, 3e-3)
    grad, m, v, denom = (torch.zeros(size) for _ in range(4))
    for step in range(1, 10):
        grad.copy_(torch.randn(size, generator=g) * 10.0 ** float(step % 5 - 4))
        grad[: max(1, size // 10)] = 0.0
        grad[size // 10 : size // 10 + max(1, size // 50)] = 1e-37
        flush, bias2_sqrt, alpha = step % 4 == 0, (1.0 - 0.999**step) ** 0.5, -1 / (1 - 0.9**step)
        if use_one_pass:
            state = (grad, m, v, denom, lr, params)
            one_pass.step(state, (0.9, 0.999), 1e-8, bias2_sqrt, alpha, flush=flush,
                          raise_zeros=raise_zeros, accumulate=accumulate,
                          kind=kind or one_pass.MKL_SSE)  # fmt: skip
        else:
            kernels.torch_moments(grad, m, v, denom, (0.9, 0.999), kernels.TINY, flush, raise_zeros)
            denom.copy_(_correctly_rounded(denom)) if kind else denom.sqrt_()
            kernels.torch_apply(denom, m, lr, params, bias2_sqrt, 1e-8, alpha, accumulate)
    return params, m, v


@needs_torchs_roots
@pytest.mark.parametrize("size", [3, 31, one_pass.BLOCK + 7, 100_003])
@pytest.mark.parametrize(
    ("raise_zeros", "accumulate"), [(True, True), (False, True), (True, False)]
)
def test_one_pass_steps_are_torchs_operations_bit_for_bit(
    size, raise_zeros, accumulate, torch_threads
):
    """On one thread and with the blocks spread over two; sizes under a block, over one and
    not a multiple of the eight lanes; zeros raised or not, weights updated or the ratio
    written (parameters that are not one tensor)."""
    mine = _steps(True, size, raise_zeros, accumulate)
    torchs = _steps(False, size, raise_zeros, accumulate)
    assert bool((torchs[2] == 0.0).any())  # second moments of gradients that stayed zero
    assert kernels.same_runs(mine, torchs)


@needs_torchs_roots
def test_roots_of_signed_zeros_negatives_and_nans_are_torchs():
    """-0 stays -0 and a negative's root is +NaN, as torch's; LLVM, which takes any NaN for
    another, once folded that +NaN into the CPU's -NaN."""
    values = torch.tensor([-0.0, 0.0, -1.0, -1e-40, float("-inf"), float("nan"), -float("nan")])
    got = values.clone()
    one_pass.roots(got.numpy())
    assert got.view(torch.int32).tolist() == torch.sqrt(values).view(torch.int32).tolist()
    assert got.view(torch.int32)[2].item() == 0x7FC00000


@needs_torchs_roots
def test_zeros_among_positive_floats_keep_their_sign_and_the_rest_torchs_roots():
    """Zeros (a dead unit's second moments) take the estimate path with the positive floats
    beside them, not the exact one: every lane still equals torch's sqrt bit for bit."""
    rng = np.random.default_rng(5)
    values = torch.from_numpy(rng.uniform(1e-12, 10.0, 40_003).astype(np.float32))
    values[torch.from_numpy(rng.random(values.numel()) < 0.1)] = 0.0
    values[torch.from_numpy(rng.random(values.numel()) < 0.01)] = -0.0
    got = values.clone()
    one_pass.roots(got.numpy())
    assert got.view(torch.int32).tolist() == torch.sqrt(values).view(torch.int32).tolist()


@needs_torchs_roots
def test_the_probe_fails_where_torchs_root_is_the_correctly_rounded_one(monkeypatch):
    """A torch whose sqrt rounds correctly (another build) is told apart: 16 % of random
    floats differ from MKL's kernel here."""
    assert one_pass.roots_match_torch()
    monkeypatch.setattr(torch, "sqrt", lambda x: x.double().sqrt().float())
    assert not one_pass.roots_match_torch()


def _cpus_roots(x: torch.Tensor) -> torch.Tensor:
    """The CPU's own float32 square roots of ``x`` (numpy's: its instruction, its NaNs)."""
    with np.errstate(invalid="ignore"):
        return torch.from_numpy(np.sqrt(x.numpy()))


def _mkl_nan_roots(x: torch.Tensor) -> torch.Tensor:
    """The CPU's roots of ``x`` with MKL's +NaN for a negative."""
    roots = _cpus_roots(x)
    roots.view(torch.int32)[x < 0] = 0x7FC00000
    return roots


#: Each correctly rounded kind and a torch sqrt that gives its roots: the CPU's NaN for a
#: negative, or MKL's +NaN.
_CORRECT_ROOTS = {one_pass.CORRECT: _cpus_roots, one_pass.CORRECT_MKL_NAN: _mkl_nan_roots}


@pytest.mark.parametrize("size", [3, 31, one_pass.BLOCK + 7, 100_003])
def test_correct_one_pass_steps_are_the_three_passes_with_correctly_rounded_roots(
    size, torch_threads
):
    """What a torch whose sqrt rounds correctly (no MKL, or an MKL kernel that does) gets
    from the one pass: its three passes' numbers, bit for bit, at one and two threads."""
    mine = _steps(True, size, True, True, kind=one_pass.CORRECT)
    theirs = _steps(False, size, True, True, kind=one_pass.CORRECT)
    assert kernels.same_runs(mine, theirs)


@pytest.mark.parametrize("kind", list(_CORRECT_ROOTS))
def test_correct_roots_are_the_correctly_rounded_ones_with_their_nans(kind):
    """Positive floats of every exponent, zeros, subnormals and infinity as float64's rounded
    roots; negatives and NaNs as the kind's torch gives them."""
    bits = torch.randint(0, 1 << 32, (200_003,), generator=torch.Generator().manual_seed(3))
    values = torch.cat([bits.to(torch.int32).view(torch.float32), one_pass.root_probe()])
    got = values.clone()
    one_pass.roots(got.numpy(), kind)
    ordinary = values >= 0
    want = _correctly_rounded(values[ordinary]).view(torch.int32)
    assert torch.equal(got[ordinary].view(torch.int32), want)
    assert torch.equal(got.view(torch.int32), _CORRECT_ROOTS[kind](values).view(torch.int32))
    assert one_pass.roots_match_torch(kind=kind) == (one_pass.root_kind() == kind)


@pytest.mark.parametrize("kind", list(_CORRECT_ROOTS))
def test_the_correctly_rounded_kind_is_found_where_torchs_sqrt_is(kind, monkeypatch):
    """Where torch's sqrt (and ``sqrt_``) round correctly the one pass takes those roots,
    with that torch's NaNs."""
    root = _CORRECT_ROOTS[kind]
    monkeypatch.setattr(torch, "sqrt", root)
    monkeypatch.setattr(torch.Tensor, "sqrt_", lambda x: x.copy_(root(x)))
    assert one_pass.find_root_kind() == (kind if kernels.matches_torch() else None)


def test_roots_refuse_an_array_they_would_misread():
    with pytest.raises(ValueError, match="1-D contiguous float32"):
        one_pass.roots(np.ones(16, dtype=np.float32)[::2])
    with pytest.raises(ValueError, match="1-D contiguous float32"):
        one_pass.roots(np.ones(8))


def _optimiser(members: int = 2) -> tuple[StackedMLP, StackedAdam]:
    net = StackedMLP(members, (4, 8, 1), agent_streams(list(range(members)), 0))
    return net, StackedAdam(net.parameters(), torch.full((members,), 1e-3))


@needs_torchs_roots
def test_the_optimiser_steps_in_one_pass_where_the_probe_passes(monkeypatch):
    calls = []
    monkeypatch.setattr(one_pass, "step", lambda *args, **kw: calls.append(kw))
    net, optimiser = _optimiser()
    assert optimiser._one_pass
    optimiser.step([torch.ones_like(p) for p in net.parameters()])
    want = {"flush": False, "raise_zeros": True, "accumulate": True, "kind": one_pass.root_kind()}
    assert calls == [want]


def test_the_optimiser_takes_the_roots_the_probe_found(monkeypatch):
    """A machine whose torch rounds its roots correctly steps in one pass with those."""
    calls = []
    monkeypatch.setattr(one_pass, "root_kind", lambda: one_pass.CORRECT)
    monkeypatch.setattr(one_pass, "step", lambda *args, **kw: calls.append(kw["kind"]))
    net, optimiser = _optimiser()
    if not optimiser._fused:
        pytest.skip("the compiled passes do not give torch's numbers here")
    optimiser.step([torch.ones_like(p) for p in net.parameters()])
    assert calls == [one_pass.CORRECT]


def test_the_optimiser_keeps_three_passes_where_the_probe_fails(monkeypatch):
    monkeypatch.setattr(one_pass, "root_kind", lambda: None)
    monkeypatch.setattr(one_pass, "step", lambda *args, **kw: pytest.fail("one pass taken"))
    net, optimiser = _optimiser()
    assert not optimiser._one_pass
    optimiser.step([torch.ones_like(p) for p in net.parameters()])
    assert optimiser.step_count == 1
    net, optimiser = _optimiser()
    assert not StackedAdam(net.parameters(), torch.ones(2), betas=(0.4, 0.999))._one_pass


def test_a_pickled_optimiser_chooses_its_passes_where_it_is_loaded():
    """A pickle without the flag (an older navbench), or one that says one pass where the
    probe fails (another machine), steps as this machine's probes say."""
    net, optimiser = _optimiser(1)
    state = optimiser.__getstate__()
    del state["_one_pass"]
    state["_fused"] = False
    old = object.__new__(StackedAdam)
    old.__setstate__(pickle.loads(pickle.dumps(state)))
    assert old._fused == kernels.matches_torch()
    assert old._one_pass == (old._fused and one_pass.matches_torch())
    old.step([torch.ones_like(p) for p in net.parameters()])
    assert old.step_count == 1


@pytest.mark.exhaustive
@needs_torchs_roots
def test_roots_are_torchs_sqrt_for_every_float32():
    """All 2^32 bit patterns, in chunks of 2^24 (about 15 s)."""
    chunk = 1 << 24
    for start in range(0, 1 << 32, chunk):
        bits = np.arange(start, start + chunk, dtype=np.uint32)  # (the last one ends at 2^32 - 1)
        values = torch.from_numpy(bits.view(np.float32))
        got = values.clone()
        one_pass.roots(got.numpy())
        want = torch.sqrt(values)
        if not torch.equal(got.view(torch.int32), want.view(torch.int32)):
            wrong = (got.view(torch.int32) != want.view(torch.int32)).nonzero()[0].item()
            pytest.fail(f"root of {hex(int(bits[wrong]))} differs from torch's sqrt")


@needs_torchs_roots
def test_roots_compile_in_a_fresh_process_before_anything_else(tmp_path):
    """The exact roots are inline assembly, which LLVM aborts the process on unless its
    parser was started: a process whose first call is ``roots``, compiling with an empty
    cache, gets torch's roots (the parser starts at import, not at the first probe)."""
    script = (
        "import numpy as np, torch\n"
        "import navbench.agents.common.adam_one_pass as one_pass\n"
        "x = np.array([4.0, -1.0, 0.0, 2.0] * 5, dtype=np.float32)\n"
        "want = torch.sqrt(torch.from_numpy(x.copy())).numpy()\n"
        "one_pass.roots(x)\n"
        "print(np.array_equal(x.view(np.int32), want.view(np.int32)))\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "True"
