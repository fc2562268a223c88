"""A stacked MLP's forward pass as one compiled call gives the layer-by-layer pass's numbers,
and is taken only where every layer's call is one the products would make."""

import copy
import subprocess
import sys

import pytest
import torch

import navbench.agents.common.openblas_products as products
from navbench.agents.common.forward_chain import make_chain
from navbench.agents.common.networks import StackedMLP
from navbench.bench.floor import record_products
from tests.agents.blas import STACKS, on_each_blas


def _stack(members, sizes, tanh=False):
    generators = [torch.Generator().manual_seed(7 + m) for m in range(members)]
    return StackedMLP(members, sizes, generators, tanh=tanh)


def _layer_by_layer(net, x, first=None):
    with torch.no_grad():
        outputs = []
        for layer in range(len(net.weights)):
            x = net._layer(layer, x, first)
            outputs.append(x)
    return outputs


@on_each_blas
@pytest.mark.parametrize(
    ("members", "batch", "sizes", "tanh"),
    STACKS,
)
def test_a_chained_pass_is_the_layer_by_layer_pass_bit_for_bit(
    torch_threads, members, batch, sizes, tanh
):
    net = _stack(members, sizes, tanh)
    x = torch.randn(members, batch, sizes[0], generator=torch.Generator().manual_seed(1))
    want = _layer_by_layer(net, x)
    with torch.no_grad():
        out = net(x)
        taped, tape = net.forward_taped(x)
    chains = list(net._chains.values())
    assert [chain is not None for chain in chains] == [True]
    if torch_threads == 2 and members in (5, 16):  # the whole chain spreads over both threads
        assert chains[0].threads == 2
    last = torch.tanh(want[-1]) if tanh else want[-1]
    assert torch.equal(out, last) and torch.equal(taped, last)
    for got, expected in zip(tape.inputs, [x, *want[:-1]], strict=True):
        assert torch.equal(got, expected)


@on_each_blas
def test_a_chain_of_the_first_members_is_theirs(one_thread):
    net = _stack(4, (18, 128, 128, 1))
    x = torch.randn(2, 32, 18, generator=torch.Generator().manual_seed(2))
    with torch.no_grad():
        got, _ = net.forward_taped(x, first=2)
    assert torch.equal(got, _layer_by_layer(net, x, first=2)[-1])
    assert next(iter(net._chains))[3] == 2  # its own chain, keyed by the members evaluated


@on_each_blas
def test_a_pass_with_a_layer_on_torch_is_not_chained(one_thread):
    """Single rows (acting) take torch's matrix-vector product: no chain, the same numbers."""
    net = _stack(1, (16, 128, 128, 2), tanh=True)
    x = torch.randn(1, 1, 16)
    assert products.plan_of(torch.empty(1, 1, 128), net.weights[1].detach()) is None
    with torch.no_grad():
        assert torch.equal(net(x), torch.tanh(_layer_by_layer(net, x)[-1]))
    assert list(net._chains.values()) == [None]


def test_no_chain_where_products_run_torchs(monkeypatch):
    monkeypatch.setattr(products, "library", lambda: None)
    net = _stack(2, (18, 128, 128, 1))
    assert make_chain(net.weights, net.biases, torch.randn(2, 32, 18)) is None


def test_a_pass_autograd_records_is_not_chained():
    net = _stack(2, (18, 128, 128, 1))
    x = torch.randn(2, 32, 18)
    out = net(x)
    assert out.requires_grad and out.grad_fn is not None
    assert net._chains == {}
    net.weights[0].requires_grad_(False)  # a frozen first layer: the rest still records
    net.biases[0].requires_grad_(False)
    out = net(x)
    assert out.requires_grad and net._chains == {}


def test_a_network_under_torchs_products_makes_no_chain(monkeypatch):
    monkeypatch.setattr(products, "library", lambda: None)
    net = _stack(2, (18, 128, 128, 1))
    x = torch.randn(2, 32, 18)
    with torch.no_grad():
        want = _layer_by_layer(net, x)[-1]
        assert torch.equal(net(x), want)
    assert net._chains == {}  # none made, none tried


@on_each_blas
@pytest.mark.parametrize("width", [4, 12])
def test_a_wide_last_layer_is_the_layer_by_layer_product(one_thread, width):
    """A last layer over two columns (SAC's actor: mean and log-std) is a product in both
    passes: on OpenBLAS where its probe passes, else torch's (then no chain)."""
    net = _stack(2, (16, 128, 128, width))
    x = torch.randn(2, 128, 16)
    want = _layer_by_layer(net, x)[-1]
    with torch.no_grad():
        got = net(x)
    assert torch.equal(got, want)
    assert torch.equal(
        want, torch.baddbmm(net.biases[2], _layer_by_layer(net, x)[1], net.weights[2])
    )


@on_each_blas
def test_a_chain_made_before_the_default_dtype_changed_still_gives_float32(one_thread):
    net = _stack(2, (18, 128, 128, 1))
    x = torch.randn(2, 32, 18)
    with torch.no_grad():
        want = net(x)
        before = torch.get_default_dtype()
        torch.set_default_dtype(torch.float64)
        try:
            got = net(x)
        finally:
            torch.set_default_dtype(before)
    assert got.dtype == torch.float32 and torch.equal(got, want)


def test_a_pickled_network_keeps_its_views_and_flags():
    """After ``pickle`` the parameters are views of the flat storage again (an optimiser's
    update of ``flat`` reaches the passes) and keep ``requires_grad``."""
    import pickle

    net = _stack(2, (18, 128, 128, 1))
    net.biases[1].requires_grad_(False)
    twin = pickle.loads(pickle.dumps(net))
    x = torch.randn(2, 32, 18)
    with torch.no_grad():
        twin.flat.mul_(0.5)
        net.flat.mul_(0.5)
        assert torch.equal(twin(x), net(x))
    assert [p.requires_grad for p in twin.parameters()] == [True] * 3 + [False] + [True] * 2
    storage = twin.flat.untyped_storage().data_ptr()
    assert all(p.untyped_storage().data_ptr() == storage for p in twin.parameters())


@on_each_blas
def test_the_floor_still_sees_a_chained_pass_products(one_thread):
    """While the floor records, passes go layer by layer, so it counts their products."""
    net = _stack(2, (18, 128, 128, 1))
    x = torch.randn(2, 32, 18)
    with torch.no_grad():
        net(x)  # the chain is made
        recorded = record_products(lambda: net(x))
    assert sum(p.op is products.replay for p in recorded) == 2  # the two hidden layers


def test_a_copied_network_computes_with_its_own_weights(one_thread):
    """A deep copy's passes read the copy's parameters, not the original's (the chains hold
    the weights' addresses, and the narrow last layer numpy views of them: both made again)."""
    net = _stack(2, (18, 128, 128, 1))
    x = torch.randn(2, 32, 18)
    with torch.no_grad():
        net(x)
        twin = copy.deepcopy(net)
        twin.flat.mul_(0.5)
        want = torch.baddbmm(twin.biases[2], _layer_by_layer(twin, x)[1], twin.weights[2])
        assert torch.equal(twin(x), want)
        assert not torch.equal(net(x), want)


@on_each_blas
def test_a_chained_pass_runs_before_numbas_threads_start():
    """A one-thread chain runs in a process that never started numba's thread pool (its
    kernel calls no parallel code: one that did crashed there)."""
    code = (
        "import torch; torch.set_num_threads(1)\n"
        "from navbench.agents.common.networks import StackedMLP\n"
        "net = StackedMLP(2, [18, 128, 128, 1], [torch.Generator() for _ in range(2)])\n"
        "with torch.no_grad():\n"
        "    net(torch.randn(2, 32, 18))\n"
        "print([c is not None for c in net._chains.values()])\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip() == "[True]"


@on_each_blas
def test_inside_torch_products_a_chain_made_before_is_not_run(one_thread, monkeypatch):
    """A network keeps its chains, each calling the library it was made with: inside
    torch_products none runs, forward or backward (a review found the forward's ran)."""
    from navbench.agents.common.call_chain import Chain

    net = _stack(2, (18, 128, 128, 1))
    x = torch.randn(2, 32, 18)
    with torch.no_grad():
        want = net(x)
        _, tape = net.forward_taped(x)
    assert any(chain is not None for chain in net._chains.values())  # made outside
    runs = []
    real = Chain.run
    monkeypatch.setattr(Chain, "run", lambda self, table: runs.append(1) or real(self, table))
    with products.torch_products(), torch.no_grad():
        assert torch.equal(net(x), want)
        _, inside = net.forward_taped(x)
        grads = [torch.zeros_like(p) for p in net.parameters()]
        net.backward(tape, torch.ones(2, 32, 1), grads)  # a tape from a chained pass
    assert runs == [] and inside.chain is None
    with torch.no_grad():
        net(x)
    assert runs == [1]  # outside again: the chain
