"""A stacked MLP's backward through its hidden layers as one compiled call gives the
layer-by-layer backward's numbers, and runs only where each of its steps would."""

import pytest
import torch

import navbench.agents.common.openblas_products as products
from navbench.agents.common.networks import StackedMLP
from tests.agents.blas import STACKS, on_each_blas


def _backward(net, x, grad_output, with_grads, input_grad, chained=True):
    """The gradients (buffers, then the input's) of one taped pass, chained or layer by layer."""
    net._chains.clear()
    grads = [torch.zeros_like(p) for p in net.parameters()] if with_grads else None
    with torch.no_grad():
        if chained:
            _, tape = net.forward_taped(x)
        else:  # a tape made layer by layer: its backward goes layer by layer too
            _, tape = net.forward_taped(x)
            tape.chain = None
        got = net.backward(tape, grad_output, grads, input_grad=input_grad)
    return grads, got, [chain is not None for chain in net._chains.values()]


def _bits(t):
    return t.contiguous().view(torch.int32)


def _chainable(net, members, batch, sizes, with_grads):
    """Whether every product of the backward's chain has a plan on the library: each hidden
    layer's weight gradient ``x^T d`` (with ``with_grads``), and above the first its input's
    gradient ``d W^T`` (a layout's probe may fail, on MKL say: the chain is then not made)."""
    products_ok = True
    for layer in range(len(sizes) - 2):
        x = torch.zeros(members, batch, sizes[layer])
        d = torch.zeros(members, batch, sizes[layer + 1])
        if with_grads:
            buffer = torch.zeros(members, sizes[layer], sizes[layer + 1])
            products_ok &= products.plan_of(x.transpose(1, 2), d, None, buffer) is not None
        if layer > 0:
            products_ok &= products.plan_of(d, net.weights_t[layer]) is not None
    return products_ok


@pytest.mark.parametrize(
    ("members", "batch", "sizes", "tanh"),
    STACKS,
)
@pytest.mark.parametrize("with_grads", [True, False], ids=["grads", "no-grads"])
def test_a_chained_backward_is_the_layer_by_layer_backward_bit_for_bit(
    blas, torch_threads, members, batch, sizes, tanh, with_grads
):
    generators = [torch.Generator().manual_seed(m) for m in range(members)]
    net = StackedMLP(members, sizes, generators, tanh=tanh)
    g = torch.Generator().manual_seed(5)
    x = torch.randn(members, batch, sizes[0], generator=g)
    grad_output = torch.randn(members, batch, sizes[-1], generator=g)
    for input_grad in (False, True):
        if not (with_grads or input_grad):
            continue
        grads, got, made = _backward(net, x, grad_output, with_grads, input_grad)
        want_grads, want, _ = _backward(net, x, grad_output, with_grads, input_grad, chained=False)
        # the forward's chain and the backward's, where each of its products runs on the
        # library (where the input's own gradient runs on torch, 18 wide at batch 32, the
        # chain stops before it and the network makes it)
        assert made == [True, _chainable(net, members, batch, sizes, with_grads)]
        if not input_grad:
            assert got is None and want is None
        else:
            assert torch.equal(_bits(got), _bits(want))
        for a, b in zip(grads or [], want_grads or [], strict=True):
            assert torch.equal(_bits(a), _bits(b))


@on_each_blas
def test_a_new_gradient_buffer_of_the_same_layout_gets_the_gradients(one_thread):
    """The chain writes into the buffers it is given at each pass (their layout is its key)."""
    net = StackedMLP(2, (18, 128, 128, 1), [torch.Generator().manual_seed(m) for m in range(2)])
    x, grad_output = torch.randn(2, 32, 18), torch.randn(2, 32, 1)
    first, _, _ = _backward(net, x, grad_output, True, False)
    with torch.no_grad():
        _, tape = net.forward_taped(x)
        grads = [torch.zeros_like(p) for p in net.parameters()]
        net.backward(tape, grad_output, grads)
        again = [torch.zeros_like(p) for p in net.parameters()]
        net.backward(tape, grad_output, again)
    assert len(net._chains) == 2  # one forward, one backward for every buffer of the layout
    for a, b, c in zip(first, grads, again, strict=True):
        assert torch.equal(a, b) and torch.equal(a, c)


@on_each_blas
def test_one_hidden_layer_with_every_gradient(torch_threads):
    """The input's own gradient on torch (18 wide at batch 32) right after the chain's only
    hidden layer: the network makes it from the top gradient."""
    net = StackedMLP(2, (18, 128, 1), [torch.Generator().manual_seed(m) for m in range(2)])
    x, grad_output = torch.randn(2, 32, 18), torch.randn(2, 32, 1)
    grads, got, made = _backward(net, x, grad_output, True, True)
    want_grads, want, _ = _backward(net, x, grad_output, True, True, chained=False)
    assert made == [True, True]
    assert torch.equal(_bits(got), _bits(want))
    for a, b in zip(grads, want_grads, strict=True):
        assert torch.equal(_bits(a), _bits(b))


@on_each_blas
@pytest.mark.parametrize(("members", "first", "batch"), [(4, 2, 32), (8, 6, 64)])
def test_a_backward_of_the_first_members_is_theirs(torch_threads, members, first, batch):
    """TD3's actor step backpropagates through critic 1 only (``first``); six of eight
    members at batch 64 spread over two threads."""
    generators = [torch.Generator().manual_seed(m) for m in range(members)]
    net = StackedMLP(members, (18, 128, 128, 1), generators)
    x, grad_output = torch.randn(first, batch, 18), torch.randn(first, batch, 1)
    results, made = [], []
    for chained in (True, False):
        net._chains.clear()
        with torch.no_grad():
            out, tape = net.forward_taped(x, first=first)
            if not chained:
                tape.chain = None
            results.append((out, net.backward(tape, grad_output, input_grad=True)))
        made.append(sum(chain is not None for chain in net._chains.values()))
    for a, b in zip(*results, strict=True):
        assert torch.equal(_bits(a), _bits(b))
    assert made == [2, 1]  # forward and backward chained; the forward only


def test_a_tape_made_layer_by_layer_is_not_chained(one_thread, monkeypatch):
    monkeypatch.setattr(products, "library", lambda: None)
    net = StackedMLP(2, (18, 128, 128, 1), [torch.Generator().manual_seed(m) for m in range(2)])
    grads, _, made = _backward(net, torch.randn(2, 32, 18), torch.randn(2, 32, 1), True, False)
    assert made == []  # no chain tried, forward or backward
    assert all(g.abs().sum() > 0 for g in grads)


@on_each_blas
def test_new_buffers_at_every_pass_keep_a_bounded_number_of_chains(one_thread):
    """A caller passing fresh gradient buffers to every backward gets the same gradients and
    no growing cache (each buffer is a layout of its own)."""
    from navbench.agents.common.networks import MAX_CHAINS

    net = StackedMLP(2, (18, 128, 128, 1), [torch.Generator().manual_seed(m) for m in range(2)])
    x, grad_output = torch.randn(2, 32, 18), torch.randn(2, 32, 1)
    want, _, _ = _backward(net, x, grad_output, True, False, chained=False)
    kept = []
    with torch.no_grad():
        for _ in range(MAX_CHAINS + 8):
            _, tape = net.forward_taped(x)
            grads = [torch.zeros_like(p) for p in net.parameters()]
            net.backward(tape, grad_output, grads)
            kept.append(grads)  # alive, so every pass's buffers have addresses of their own
            assert len(net._chains) <= MAX_CHAINS
    for grads in kept:
        for a, b in zip(grads, want, strict=True):
            assert torch.equal(a, b)


@on_each_blas
def test_a_gradient_of_another_dtype_takes_the_layer_by_layer_backward(one_thread):
    """A chain reads float32 by address: a float64 gradient of the same shape is another
    layout (torch then raises as it does without chains), not float32 read from its bytes."""
    net = StackedMLP(2, (18, 128, 128, 1), [torch.Generator().manual_seed(m) for m in range(2)])
    x, grad_output = torch.randn(2, 32, 18), torch.randn(2, 32, 1)
    with torch.no_grad():
        _, tape = net.forward_taped(x)
        net.backward(tape, grad_output, input_grad=True)  # the chain is made
        with pytest.raises(RuntimeError):
            net.backward(tape, grad_output.double(), input_grad=True)


def _strided_inputs():
    """Five members' inputs whose member stride is not their packed size: one input shared by
    every member (stride 0), a slice of wider rows, every other member of ten."""
    g = torch.Generator().manual_seed(3)
    return {
        "shared": torch.randn(1, 64, 18, generator=g).expand(5, 64, 18),
        "sliced": torch.randn(5, 64, 24, generator=g)[..., 3:21],
        "every-other": torch.randn(10, 64, 18, generator=g)[::2],
    }


@on_each_blas
@pytest.mark.parametrize("layout", ["shared", "sliced", "every-other"])
def test_a_spread_chain_of_strided_inputs_is_the_layer_by_layer_pass(torch_threads, layout):
    """Each thread's members start where their strides put them (a packed stride would read
    another member's rows); forward and backward, every gradient."""
    x = _strided_inputs()[layout]
    net = StackedMLP(5, (18, 128, 128, 1), [torch.Generator().manual_seed(m) for m in range(5)])
    grad_output = torch.randn(5, 64, 1, generator=torch.Generator().manual_seed(4))
    grads, got, made = _backward(net, x, grad_output, True, True)
    want_grads, want, _ = _backward(net, x, grad_output, True, True, chained=False)
    assert made == [True, True]
    if torch_threads == 2:
        assert all(chain.threads == 2 for chain in net._chains.values())
    with torch.no_grad():
        chained, layered = net(x), x
        for layer in range(len(net.weights)):
            layered = net._layer(layer, layered, None)
    assert torch.equal(_bits(chained), _bits(layered))
    assert torch.equal(_bits(got), _bits(want))
    for a, b in zip(grads, want_grads, strict=True):
        assert torch.equal(_bits(a), _bits(b))


@on_each_blas
def test_a_backward_of_one_hidden_layer_without_gradients_is_none(torch_threads):
    """Nothing to compute below the last layer: an empty chain, which runs nothing."""
    net = StackedMLP(2, (18, 128, 1), [torch.Generator().manual_seed(m) for m in range(2)])
    with torch.no_grad():
        _, tape = net.forward_taped(torch.randn(2, 64, 18))
        assert net.backward(tape, torch.ones(2, 64, 1)) is None


@on_each_blas
def test_a_td3_agents_critics_backward_chains_on_each_library(one_thread):
    """The test above expects a chain where each product has a plan; here one is made on
    every library, so the chained backward is exercised on each."""
    members, batch, sizes, _ = STACKS[0]
    net = StackedMLP(members, sizes, [torch.Generator().manual_seed(m) for m in range(members)])
    x = torch.randn(members, batch, sizes[0])
    _, _, made = _backward(net, x, torch.randn(members, batch, 1), True, False)
    assert made == [True, True]
