"""The stacked products on the compiled calls' library (OpenBLAS's AVX-512 kernels, torch's own
MKL: each test on each one here) give torch's numbers, only where a probe found them equal, and
a population's training is the same with them as without."""

import os
import subprocess
import sys

import pytest
import torch

import navbench.agents.common.openblas_products as products
from navbench.agents.common.openblas_calls import wanted
from navbench.agents.td3.config import TD3Config
from navbench.agents.td3.population import TD3Population
from navbench.bench.floor import record_products
from tests.agents.blas import LIBRARIES, needs_openblas, on_each_blas


def test_openblas_is_tried_on_avx512_cpus_other_than_intels():
    assert wanted("AuthenticAMD", "AVX512", "auto")
    assert not wanted("GenuineIntel", "AVX512", "auto")  # MKL runs AVX-512 code there
    assert not wanted("AuthenticAMD", "AVX2", "auto")  # no AVX-512 kernels to gain
    assert not wanted("AuthenticAMD", "AVX512", "torch")
    assert wanted("GenuineIntel", "AVX512", "openblas")
    assert not wanted("GenuineIntel", "AVX2", "openblas")
    assert not wanted("AuthenticAMD", "AVX512", "mkl")  # torch's MKL's calls only


def _layouts(members, batch, inputs, width, g):
    """The products of a stacked layer's forward and backward, as StackedMLP runs them."""
    x = torch.randn(members, batch, inputs, generator=g)
    w = torch.randn(members, inputs, width, generator=g) / inputs**0.5
    b = torch.randn(members, 1, width, generator=g)
    d = torch.randn(members, batch, width, generator=g)
    return [
        ((x, w, b, None), torch.baddbmm(b, x, w)),  # forward
        ((x.transpose(1, 2), d, None, torch.empty(members, inputs, width)),
         torch.bmm(x.transpose(1, 2), d)),  # weight gradient, into a buffer
        ((d, w.transpose(1, 2), None, None), torch.bmm(d, w.transpose(1, 2))),  # input gradient
    ]  # fmt: skip


@on_each_blas
@pytest.mark.parametrize("members", [1, 2, 16, 32])
@pytest.mark.parametrize("batch", [32, 128])
def test_products_are_torchs_bit_for_bit(torch_threads, members, batch):
    """Beyond the probes' inputs, spread over two threads too (32 members of 128-wide layers
    are past the spreading threshold); the 128-wide layers run on OpenBLAS here."""
    g = torch.Generator().manual_seed(members * batch)
    for inputs in (18, 128):
        for _ in range(3):
            for (a, b, bias, out), want in _layouts(members, batch, inputs, 128, g):
                got = products.product(a, b, bias, out)
                assert torch.equal(got, want)
                if out is not None:
                    assert got is out
    wide = (torch.Size([members, batch, 128]), (batch * 128, 128, 1))
    assert any(key[:2] == wide and plan is not None for key, plan in products._plans.items())


@on_each_blas
def test_a_lone_member_gets_its_row_of_a_stack():
    g = torch.Generator().manual_seed(3)
    x, w, b = torch.randn(16, 64, 128, generator=g), torch.randn(16, 128, 128, generator=g), None
    stacked = products.product(x, w, b)
    for m in (0, 7, 15):
        assert torch.equal(products.product(x[m : m + 1], w[m : m + 1])[0], stacked[m])
    assert sum(plan is not None for plan in products._plans.values()) >= 2  # both on OpenBLAS


@on_each_blas
def test_a_layout_whose_probe_differs_keeps_torchs_product(monkeypatch):
    """An OpenBLAS result one ulp off torch's on the probe: the layout stays on torch (and
    runs on OpenBLAS unpatched)."""
    g = torch.Generator().manual_seed(5)
    (a, b, bias, out), want = _layouts(3, 64, 128, 128, g)[0]
    monkeypatch.setattr(products, "_plans", {})
    assert torch.equal(products.product(a, b, bias, out), want)
    assert list(products._plans.values()) != [None]
    run = products._run

    def off_by_an_ulp(*args):
        c = run(*args)
        return torch.nextafter(c, torch.full_like(c, float("inf")))

    monkeypatch.setattr(products, "_run", off_by_an_ulp)
    monkeypatch.setattr(products, "_plans", {})
    assert torch.equal(products.product(a, b, bias, out), want)
    assert list(products._plans.values()) == [None]


def test_the_probe_compares_bits():
    assert not products._same_bits(torch.tensor([0.0]), torch.tensor([-0.0]))
    assert products._same_bits(torch.tensor([1.5, -0.0]), torch.tensor([1.5, -0.0]))


@on_each_blas
def test_odd_layouts_give_torchs_product():
    """A padded leading dimension (TD3's actor backward reads its action columns of the critic's
    input gradient), a member stride of 0, a broadcast bias, an out of another layout or size,
    an empty stack: OpenBLAS where it can, torch's numbers either way."""
    g = torch.Generator().manual_seed(11)
    wide = torch.randn(8, 64, 146, generator=g)
    w = torch.randn(8, 128, 128, generator=g)
    d = wide[..., 18:]  # (8, 64, 128) with rows 146 apart
    assert torch.equal(products.product(d, w), torch.bmm(d, w))
    shared = torch.randn(1, 128, 128, generator=g).expand(8, 128, 128)
    x = torch.randn(8, 64, 128, generator=g)
    assert torch.equal(products.product(x, shared), torch.bmm(x, shared))
    one_bias = torch.randn(1, 1, 128, generator=g)
    assert torch.equal(products.product(x, w, one_bias), torch.baddbmm(one_bias, x, w))
    strided_out = torch.empty(8, 128, 64).transpose(1, 2)
    products.product(x, w, out=strided_out)
    assert torch.equal(strided_out, torch.bmm(x, w))
    resized = products.product(x, w, out=torch.empty(0))
    assert torch.equal(resized, torch.bmm(x, w))
    empty = torch.empty(0, 64, 128)
    assert products.product(empty, w[:0]).shape == (0, 64, 128)


@on_each_blas
@pytest.mark.parametrize("tanh", [False, True])
def test_a_wide_hand_backward_on_openblas_is_autograd_bit_for_bit(tanh):
    """The learners' 128-wide layers at batch 32: the hand pass runs on OpenBLAS, autograd's
    on torch's products."""
    from navbench.agents.common.networks import StackedMLP
    from navbench.agents.common.seeding import agent_streams

    net = StackedMLP(4, (18, 128, 128, 2), agent_streams(range(4), 0), tanh=tanh)
    g = torch.Generator().manual_seed(2)
    x = torch.randn(4, 32, 18, generator=g, requires_grad=True)
    grad_out = torch.randn(4, 32, 2, generator=g)
    expected = torch.autograd.grad(net(x), [x, *net.parameters()], grad_out)
    products._plans.clear()
    taped, tape = net.forward_taped(x.detach())
    grads = [torch.empty_like(p) for p in net.parameters()]
    grad_x = net.backward(tape, grad_out, grads, input_grad=True)
    assert any(plan is not None for plan in products._plans.values())
    assert torch.equal(taped, net(x).detach())
    assert torch.equal(grad_x, expected[0])
    for mine, theirs in zip(grads, expected[1:], strict=True):
        assert torch.equal(mine, theirs)


def test_autograd_records_torchs_product():
    x = torch.randn(2, 32, 128, requires_grad=True)
    w = torch.randn(2, 128, 128)
    (grad,) = torch.autograd.grad(products.product(x, w).sum(), [x])
    assert torch.equal(grad, torch.ones(2, 32, 128) @ w.transpose(1, 2))


def _trained(on_library=True):
    """A TD3 population of four after 80 steps, its products on the compiled calls' library
    (the test's ``blas``) or, without ``on_library``, all torch's."""
    with pytest.MonkeyPatch.context() as patch:
        if not on_library:
            patch.setattr(products, "library", lambda: None)
        config = TD3Config(learning_starts=64, batch_size=64)
        population = TD3Population([config] * 4, [0, 1, 2, 3], obs_dim=16, act_dim=2)
        g = torch.Generator().manual_seed(9)
        for _ in range(80):
            obs = torch.rand(4, 1, 16, generator=g)
            action = population.act(obs, explore=True)
            reward, done = torch.rand(4, 1, generator=g), torch.zeros(4, 1)
            population.store(obs, action, reward, torch.rand(4, 1, 16, generator=g), done)
            population.learn()
    return population


@on_each_blas
def test_a_population_trains_to_the_same_numbers_on_either_kernels():
    on_library = _trained()
    assert sum(plan is not None for plan in products._plans.values()) >= 4
    on_torch = _trained(on_library=False)
    assert on_library.updates == on_torch.updates > 0
    for name in ("actor", "critic", "actor_target", "critic_target"):
        assert torch.equal(getattr(on_library, name).flat, getattr(on_torch, name).flat)


@on_each_blas
def test_the_floor_records_the_products_run_on_the_library(monkeypatch):
    population = _trained()
    batch = population.replay.sample(population.config.batch_size)

    def cycle():  # a whole policy-delay cycle: one update with the actor's, one without
        population.update(batch)
        population.update(batch)

    on_library = record_products(cycle)
    monkeypatch.setattr(products, "library", lambda: None)
    on_torch = record_products(cycle)
    assert len(on_library) == len(on_torch)
    assert any(p.op is products.replay for p in on_library)
    assert sum(p.flops for p in on_library) == sum(p.flops for p in on_torch)


@on_each_blas
def test_a_layout_probed_while_the_floor_records_counts_once(monkeypatch):
    """The probe's own torch products (two per layout) are not the step's."""
    monkeypatch.setattr(products, "_plans", {})
    x, w = torch.randn(4, 64, 128), torch.randn(4, 128, 128)
    recorded = record_products(lambda: products.product(x, w))
    assert [p.op for p in recorded] == [products.replay]


def _kernels_in_a_fresh_process(code, **env):
    script = f"{code}\nfrom navbench.agents.common.openblas_products import kernels\n"
    script += "import os; print(kernels()); print(os.environ.get('OPENBLAS_CORETYPE'))"
    environment = {
        k: v for k, v in os.environ.items() if k not in ("NAVBENCH_BLAS", "OPENBLAS_CORETYPE")
    }
    result = subprocess.run(
        [sys.executable, "-c", script], env=environment | env, capture_output=True, text=True,
        check=True,
    )  # fmt: skip
    return result.stdout.splitlines()


@needs_openblas
def test_loading_names_the_kernels_and_restores_the_environment():
    described, coretype = _kernels_in_a_fresh_process("", OPENBLAS_CORETYPE="Haswell")
    assert described.startswith("OpenBLAS 0.3.") and "SkylakeX" in described
    assert coretype == "Haswell"  # the environment's setting, for numpy's: back as it was
    assert _kernels_in_a_fresh_process("")[1] == "None"
    assert _kernels_in_a_fresh_process("", NAVBENCH_BLAS="torch")[0] == "torch"


def test_without_numbas_compiler_the_products_stay_torchs():
    code = "import torch; from navbench.agents.common.openblas_products import product\n"
    code += "x, w = torch.randn(4, 64, 128), torch.randn(4, 128, 128)\n"
    code += "assert torch.equal(product(x, w), torch.bmm(x, w))"
    assert _kernels_in_a_fresh_process(code, NUMBA_DISABLE_JIT="1")[0] == "torch"


@needs_openblas
def test_an_openblas_the_process_loaded_first_without_avx512_kernels_is_not_used():
    """scipy_openblas32's import loads the library as the environment says (here: Haswell's
    AVX2 kernels); navbench's load then returns that library, and takes torch's MKL instead
    (torch's products where it has none)."""
    code = "import scipy_openblas32"
    described = _kernels_in_a_fresh_process(code, OPENBLAS_CORETYPE="Haswell")[0]
    assert described.startswith("MKL 20" if "mkl" in LIBRARIES else "torch")
    forced = _kernels_in_a_fresh_process(
        code, OPENBLAS_CORETYPE="Haswell", NAVBENCH_BLAS="openblas"
    )
    assert forced[0] == "torch"  # OpenBLAS's or nothing


@pytest.mark.skipif("mkl" not in LIBRARIES, reason="torch has no MKL here")
def test_mkl_is_the_compiled_calls_library_where_openblas_is_not_taken():
    """``NAVBENCH_BLAS=mkl``, or an automatic choice where OpenBLAS is not wanted: torch's own
    MKL, named with its version."""
    described = _kernels_in_a_fresh_process("", NAVBENCH_BLAS="mkl")[0]
    assert described.startswith("MKL 20") and "(torch's), where equal to torch's" in described
    if "openblas" not in LIBRARIES:
        assert _kernels_in_a_fresh_process("")[0] == described


@needs_openblas
def test_a_raised_openblas_thread_count_goes_back_to_one(monkeypatch):
    """threadpoolctl's limits reach every OpenBLAS in the process; the probes ran on one
    thread, so each call sets it back."""
    openblas = LIBRARIES["openblas"]
    monkeypatch.setattr(products, "library", lambda: openblas)
    monkeypatch.setattr(products, "_plans", {})
    handle = openblas.handle
    x, w = torch.randn(4, 64, 128), torch.randn(4, 128, 128)
    products.product(x, w)  # probed
    handle.scipy_openblas_set_num_threads(2)
    try:
        assert handle.scipy_openblas_get_num_threads() == 2
        assert torch.equal(products.product(x, w), torch.bmm(x, w))
        assert handle.scipy_openblas_get_num_threads() == 1
    finally:
        handle.scipy_openblas_set_num_threads(1)


def _same_bits(x, y):
    return torch.equal(x.contiguous().view(torch.int32), y.contiguous().view(torch.int32))


@on_each_blas
@pytest.mark.parametrize("members", [1, 2, 16, 32])
def test_a_product_through_relu_or_its_backward_is_torchs(torch_threads, members):
    """The fused ReLU and ReLU's backward give ``relu_``'s and ``threshold_backward``'s numbers
    bit for bit, a NaN bias included, on one thread and spread over two (32 members); the
    compiled steps' signed zeros: the test after the next."""
    g = torch.Generator().manual_seed(members)
    x = torch.randn(members, 32, 128, generator=g)
    w = torch.randn(members, 128, 128, generator=g) / 128**0.5
    b = torch.randn(members, 1, 128, generator=g)
    b[:, 0, 3] = float("nan")
    want = torch.relu_(torch.baddbmm(b, x, w))
    got = products.product(x, w, b, relu=True)
    assert _same_bits(got, want) and got[:, :, 3].isnan().all()
    gate = torch.randn(members, 32, 128, generator=g).relu_()
    gate[:, 1, :4] = torch.tensor([0.0, -0.0, float("nan"), 1e-40])  # zeros, NaN, a subnormal
    d = torch.randn(members, 32, 128, generator=g)
    raw = torch.bmm(d, w.transpose(1, 2))
    want = torch.ops.aten.threshold_backward(raw, gate, 0)
    assert _same_bits(products.product(d, w.transpose(1, 2), gate=gate), want)
    assert products.fused_steps_exact()  # both layouts ran on OpenBLAS, with the fused steps
    assert products._plans[products._key(x, w, b, None)] is not None
    assert products._plans[products._key(d, w.transpose(1, 2), None, None)] is not None


def test_the_fused_steps_keep_torchs_numbers_where_the_product_is_torchs():
    """A layout OpenBLAS never runs (a bias broadcast over the members; a gate not packed)
    still goes through the ReLU or its backward."""
    g = torch.Generator().manual_seed(5)
    x, w = torch.randn(2, 32, 128, generator=g), torch.randn(2, 128, 128, generator=g)
    b = torch.randn(1, 1, 128, generator=g)  # one bias for both members: torch's product
    assert _same_bits(products.product(x, w, b, relu=True), torch.relu_(torch.baddbmm(b, x, w)))
    assert products._plans.get(products._key(x, w, b, None), None) is None
    d = torch.randn(2, 32, 128, generator=g)
    gate = torch.randn(2, 128, 32, generator=g).transpose(1, 2)  # strided: not packed
    raw = torch.bmm(d, w.transpose(1, 2))
    want = torch.ops.aten.threshold_backward(raw, gate, 0)
    assert _same_bits(products.product(d, w.transpose(1, 2), gate=gate), want)


def test_the_compiled_relu_and_its_backward_treat_zeros_and_nan_as_torch():
    """-0.0 and NaN pass ReLU unchanged, as torch's ``relu_`` leaves them; the backward zeroes
    where the gate is +-0.0 or below and keeps a NaN gate's value, as ``threshold_backward``."""
    from navbench.agents.common.openblas_calls import GATED, RELU, run_after

    values = torch.tensor([-0.0, 0.0, float("nan"), -1e-40, -2.0, 3.0, float("-inf"), 1e-40])
    got = values.clone()
    run_after(got, None, RELU)
    assert _same_bits(got, torch.relu_(values.clone()))
    gate = values.flip(0).contiguous()
    grad = torch.arange(1.0, 9.0)
    got = grad.clone()
    run_after(got, gate, GATED)
    assert _same_bits(got, torch.ops.aten.threshold_backward(grad, gate, 0))


@on_each_blas
def test_where_the_fused_steps_differ_from_torch_torchs_operations_follow(monkeypatch):
    """A probe that finds the compiled ReLU one ulp off refuses it; the products then run
    without it and torch's ``relu_`` / ``threshold_backward`` follow."""
    from navbench.agents.common import openblas_calls

    real = openblas_calls.run_after

    def off(values, gate, after):
        real(values, gate, after)
        values.view(torch.int32)[-1] += 1

    monkeypatch.setattr(products, "run_after", off)
    assert not products.fused_steps_exact.__wrapped__()
    monkeypatch.setattr(products, "fused_steps_exact", lambda: False)
    g = torch.Generator().manual_seed(8)
    x, w = torch.randn(2, 32, 128, generator=g), torch.randn(2, 128, 128, generator=g)
    b = torch.randn(2, 1, 128, generator=g)
    products.plan_of(x, w, b)  # probed first (the probe's own calls are not the product's)
    steps = []
    real_run = products._run
    monkeypatch.setattr(products, "_run", lambda *args: steps.append(args[6:]) or real_run(*args))
    want = torch.relu_(torch.baddbmm(b, x, w))
    assert _same_bits(products.product(x, w, b, relu=True), want)
    assert steps == [()]  # the product alone: no fused step


@on_each_blas
def test_inside_torch_products_every_product_and_pass_is_torchs(monkeypatch):
    """A benchmark's baseline in the process that runs the compiled calls: no plan, no call,
    no chain inside; the library again after."""
    from navbench.agents.common import call_chain

    calls = []
    real_run = products._run
    monkeypatch.setattr(products, "_run", lambda *args: calls.append(1) or real_run(*args))
    x, w = torch.randn(4, 64, 128), torch.randn(4, 128, 128)
    with products.torch_products():
        assert products.active() is None and call_chain.library() is None
        assert products.kernels() == "torch" and products.plan_of(x, w) is None
        assert torch.equal(products.product(x, w), torch.bmm(x, w))
    assert calls == [] and products._plans == {}
    assert products.active() is products.library()
    assert torch.equal(products.product(x, w), torch.bmm(x, w)) and calls


@pytest.mark.skipif("mkl" not in LIBRARIES, reason="torch has no MKL here")
def test_a_stack_of_more_members_than_an_mkl_call_takes_is_torchs_bit_for_bit(
    one_thread, monkeypatch
):
    """MKL's calls take at most CHUNK members (the pointer arrays on the stack); a stack of
    CHUNK + 1 on one thread is two calls, the second from member CHUNK on."""
    from navbench.agents.common.mkl_calls import CHUNK

    mkl = LIBRARIES["mkl"]
    monkeypatch.setattr(products, "library", lambda: mkl)
    monkeypatch.setattr(products, "_plans", {})
    g = torch.Generator().manual_seed(13)
    members = CHUNK + 1
    x, w = torch.randn(members, 32, 64, generator=g), torch.randn(members, 64, 48, generator=g)
    b = torch.randn(members, 1, 48, generator=g)
    assert products.plan_of(x, w, b) is not None
    assert products.spread_threads(members, members * 32 * 64 * 48) == 1  # one thread: one run
    assert _same_bits(products.product(x, w, b), torch.baddbmm(b, x, w))
    assert _same_bits(products.product(x.transpose(1, 2).contiguous().transpose(1, 2), w),
                      torch.bmm(x, w))  # fmt: skip


def test_an_unknown_navbench_blas_setting_warns_and_is_taken_as_auto():
    script = "import warnings; warnings.simplefilter('always')\n"
    script += "from navbench.agents.common.openblas_products import kernels; print(kernels())"
    environment = {k: v for k, v in os.environ.items() if k != "NAVBENCH_BLAS"}
    run = subprocess.run(
        [sys.executable, "-c", script], env=environment | {"NAVBENCH_BLAS": "off"},
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert "NAVBENCH_BLAS='off' is not one of auto, openblas, mkl, torch: taken as auto" in (
        run.stderr
    )
    auto = subprocess.run(
        [sys.executable, "-c", script], env=environment, capture_output=True, text=True, check=True
    )
    assert run.stdout == auto.stdout
