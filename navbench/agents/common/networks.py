"""Stacked MLPs: the networks of K independent agents as one set of batched weights.

Member ``m`` of a :class:`StackedMLP` has its own weights ``W_l[m]`` and biases ``b_l[m]``;
the forward pass is one batched product per layer over all members (``baddbmm``'s numbers,
on OpenBLAS's AVX-512 kernels where torch's run AVX2, elsewhere through compiled calls to
torch's own MKL: :mod:`~navbench.agents.common.openblas_products`; a one- or two-column last
layer by :mod:`~navbench.agents.common.one_column`), so K small networks cost about as much as
one on a CPU. Members never mix: ``out[m]`` depends on ``x[m]`` and member ``m``'s weights only.

All parameters of a stack are views into one flat tensor (:attr:`StackedMLP.flat`), so that an
optimiser step or a target update is a handful of whole-buffer operations (multi-threaded, no
per-tensor dispatch) instead of one small operation per weight matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import torch
from torch import Tensor

from navbench.agents.common import backward_chain, forward_chain
from navbench.agents.common.adam import spread_over
from navbench.agents.common.call_chain import Chain
from navbench.agents.common.forward_chain import chain_key
from navbench.agents.common.grad_mode import without_grad
from navbench.agents.common.narrow_grads import input_grad_of, weight_grad
from navbench.agents.common.one_column import COLUMNS, affine
from navbench.agents.common.openblas_products import active, product, recording_products

#: The most input and buffer layouts a stack keeps chains for (a run has a handful).
MAX_CHAINS = 64
#: No chain made yet for a layout (None: none can be).
_UNMADE = object()


class StackedMLP:
    """``members`` MLPs of layer widths ``sizes`` (input first), ReLU between layers, an
    optional ``tanh`` on the output. ``x`` is ``(members, batch, sizes[0])``.

    Args:
        members: number of independent networks.
        sizes: layer widths, e.g. ``(16, 128, 128, 2)``.
        generators: one ``torch.Generator`` per member, used (in member order, layer by layer)
            for PyTorch's default ``nn.Linear`` initialisation, U(-1/sqrt(fan_in), +1/sqrt(fan_in))
            for weights and biases.
        tanh: squash the output into (-1, 1).
        device: where the weights live (initialised on the CPU from ``generators`` first, so
            every device starts from the same numbers).
    """

    def __init__(
        self,
        members: int,
        sizes: Sequence[int],
        generators: Sequence[torch.Generator],
        tanh: bool = False,
        device: torch.device | str | None = None,
    ) -> None:
        if len(generators) != members:
            raise ValueError(f"generators: need one per member ({members}), got {len(generators)}")
        self.members = members
        self.sizes = tuple(int(s) for s in sizes)
        self.tanh = tanh
        self._allocate(torch.empty(flat_size(members, self.sizes)))
        for m, generator in enumerate(generators):
            for w, b in zip(self.weights, self.biases, strict=True):
                bound = 1.0 / math.sqrt(w.shape[1])
                w[m].uniform_(-bound, bound, generator=generator)
                b[m].uniform_(-bound, bound, generator=generator)
        if device is not None and torch.device(device) != self.flat.device:
            self._allocate(self.flat.to(device))
        for p in self.parameters():
            p.requires_grad_(True)

    def _allocate(self, flat: Tensor) -> None:
        """Make ``flat`` the storage of every parameter (views, layer by layer)."""
        self.flat = flat
        self.weights, self.biases = [], []
        offset = 0
        for i, o in pairwise(self.sizes):
            pieces = (((self.members, i, o), self.weights), ((self.members, 1, o), self.biases))
            for shape, out in pieces:
                size = math.prod(shape)
                out.append(flat[offset : offset + size].view(shape))
                offset += size
        #: each weight's transpose (a view: it follows the weights' in-place updates)
        self.weights_t = [w.transpose(1, 2) for w in self.weights]
        self._views()

    def _views(self) -> None:
        """What is made from the parameters' addresses: a narrow last layer's weights and
        biases as numpy views (for the compiled sums), and no forward chains yet (made per
        input layout, :mod:`~navbench.agents.common.forward_chain`)."""
        w, b = self.weights[-1], self.biases[-1]
        numpy_views = w.shape[-1] <= COLUMNS and w.is_cpu and w.dtype == torch.float32
        self._column = (w.detach().numpy(), b.detach().numpy()) if numpy_views else None
        self._chains: dict[tuple[Any, ...], Chain | None] = {}

    def __getstate__(self) -> dict[str, Any]:
        """The state for ``copy`` and ``pickle``: the flat storage and each parameter's
        ``requires_grad``, not the views of it (``pickle`` would make them tensors of their
        own) nor what holds its addresses; :meth:`__setstate__` makes those again."""
        views = ("weights", "biases", "weights_t", "_column", "_chains")
        state = {k: v for k, v in self.__dict__.items() if k not in views}
        state["_requires_grad"] = [p.requires_grad for p in self.parameters()]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore :meth:`__getstate__`'s state (or a pickle's from before it, with views)."""
        state = dict(state)
        flags = state.pop("_requires_grad", None)
        if flags is None:  # pickled with its views, before __getstate__ existed
            flags = [p.requires_grad for pair in zip(state["weights"], state["biases"],
                                                     strict=True) for p in pair]  # fmt: skip
        self.__dict__.update(
            {k: v for k, v in state.items() if k not in ("weights", "biases", "weights_t")}
        )
        self._allocate(self.flat)
        for p, flag in zip(self.parameters(), flags, strict=True):
            p.requires_grad_(flag)

    def parameters(self) -> list[Tensor]:
        """Weights and biases, layer by layer: ``[W0, b0, W1, b1, ...]``."""
        return [p for pair in zip(self.weights, self.biases, strict=True) for p in pair]

    def __call__(self, x: Tensor, first: int | None = None) -> Tensor:
        """Outputs ``(members, batch, sizes[-1])``; with ``first``, only members
        ``0 .. first - 1`` are evaluated (``x`` then holds ``first`` members)."""
        chained, _ = self._chained(x, first)
        if chained is not None:
            x = chained[-1]
        else:
            for layer in range(len(self.weights)):
                x = self._layer(layer, x, first)
        return torch.tanh(x) if self.tanh else x

    def _chained(self, x: Tensor, first: int | None) -> tuple[list[Tensor] | None, Any]:
        """Every layer's output by one compiled call (:mod:`~navbench.agents.common.
        forward_chain`: the same numbers as :meth:`_layer`'s) and the input layout's key, or
        ``(None, None)`` where this pass cannot take one: gradients recorded, the floor
        recording products, every product torch's for now (a chain made before included:
        :func:`~navbench.agents.common.openblas_products.torch_products`), or a layer that runs
        otherwise."""
        if (
            recording_products()
            or active() is None
            or (torch.is_grad_enabled() and any(p.requires_grad for p in self.parameters()))
        ):
            return None, None
        key = chain_key(x, first)
        if key is None:
            return None, None
        chain = self._chains.get(key, _UNMADE)
        if chain is _UNMADE:
            w, b = self.weights, self.biases
            if first is not None:
                w, b = [p[:first] for p in w], [p[:first] for p in b]
            chain = self._remember(key, forward_chain.make_chain(w, b, x))
        return (None, None) if chain is None else (chain.run((x.data_ptr(),)), key)

    def _remember(self, key: tuple[Any, ...], chain: Chain | None) -> Chain | None:
        """Keep ``chain`` (or that there is none) for ``key``; past :data:`MAX_CHAINS` layouts
        (a caller passing tensors of ever new layouts, say) the kept ones go first."""
        if len(self._chains) >= MAX_CHAINS:
            self._chains.clear()
        self._chains[key] = chain
        return chain

    def _backward_chained(
        self, tape: Tape, d: Tensor, grads: Sequence[Tensor] | None, input_grad: bool
    ) -> list[Tensor] | None:
        """The backward through the hidden layers by one compiled call
        (:mod:`~navbench.agents.common.backward_chain`: the same numbers as the layer-by-layer
        pass's), from ``d``, the gradient of the top hidden layer's output; returns each
        layer's input gradient from the top down, or None where it cannot run so (the tape not
        from a chained forward pass, the floor recording products, every product torch's for
        now, a step that runs otherwise)."""
        hidden = len(self.weights) - 1
        if tape.chain is None or hidden < 1 or recording_products() or active() is None:
            return None
        key = (tape.chain, d.shape, d.stride(), d.data_ptr() % 64, d.dtype, d.is_cpu,
               d.requires_grad, input_grad,
               backward_chain.grads_key(grads, 2 * hidden))  # fmt: skip
        chain = self._chains.get(key, _UNMADE)
        if chain is _UNMADE:
            w_t = self.weights_t[:hidden]
            if tape.first is not None:
                w_t = [w[: tape.first] for w in w_t]
            inputs = tape.inputs[:hidden]
            chain = self._remember(
                key, backward_chain.make_chain(inputs, w_t, d, grads, input_grad)
            )
        if chain is None:
            return None
        table = [x.data_ptr() for x in tape.inputs[:hidden]]
        table.append(d.data_ptr())
        if grads is not None:
            table += [g.data_ptr() for g in grads[: 2 * hidden]]
        outputs = chain.run(tuple(table))
        if input_grad and len(outputs) < hidden:  # the input's gradient is torch's product
            w_t = self.weights_t[0] if tape.first is None else self.weights_t[0][: tape.first]
            outputs.append(input_grad_of(outputs[-1] if outputs else d, w_t))
        return outputs

    def _layer(self, layer: int, x: Tensor, first: int | None) -> Tensor:
        """``relu(b + x W)`` of a hidden ``layer``, ``b + x W`` of the last (``torch.baddbmm``'s
        numbers, then ``relu_``'s; a one- or two-column last layer by
        :func:`~navbench.agents.common.one_column.affine`: the same sums for every stack size)."""
        w, b = self.weights[layer], self.biases[layer]
        if first is not None:
            w, b = w[:first], b[:first]
        if layer < len(self.weights) - 1:
            return product(x, w, b, relu=True)
        arrays = (
            None if self._column is None else (self._column[0][:first], self._column[1][:first])
        )
        return affine(b, x, w, arrays)

    @without_grad
    def forward_taped(self, x: Tensor, first: int | None = None) -> tuple[Tensor, Tape]:
        """The outputs of :meth:`__call__` (no autograd graph) and the :class:`Tape` that
        :meth:`backward` needs."""
        chained, key = self._chained(x, first)
        if chained is not None:
            inputs, x = [x, *chained[:-1]], chained[-1]
        else:
            inputs = []
            for layer in range(len(self.weights)):
                inputs.append(x)
                x = self._layer(layer, x, first)
        out = torch.tanh(x) if self.tanh else x
        return out, Tape(inputs, out, first, key)

    @without_grad
    def backward(
        self,
        tape: Tape,
        grad_output: Tensor,
        grads: Sequence[Tensor] | None = None,
        input_grad: bool = False,
    ) -> Tensor | None:
        """Backpropagate ``grad_output`` (d loss / d output, shaped like the output) through
        the pass recorded in ``tape``.

        Writes d loss / d parameter into ``grads`` (matching :meth:`parameters`; None skips
        them) and returns d loss / d input if ``input_grad`` (else None). The numbers are
        autograd's, without building a graph: its operations, or for a narrow output the forms
        of :mod:`~navbench.agents.common.narrow_grads`, checked on a probe to equal them (the
        hidden layers' steps in one compiled call where they can:
        :mod:`~navbench.agents.common.backward_chain`)."""
        d = torch.ops.aten.tanh_backward(grad_output, tape.output) if self.tanh else grad_output
        for layer in reversed(range(len(self.weights))):
            if layer == len(self.weights) - 2:  # below the last layer: the hidden layers
                chained = self._backward_chained(tape, d, grads, input_grad)
                if chained is not None:
                    return chained[-1] if input_grad else None
            x = tape.inputs[layer]
            if grads is not None:
                weight_grad(x, d, grads[2 * layer])
                torch.sum(d, 1, keepdim=True, out=grads[2 * layer + 1])
            if layer == 0 and not input_grad:
                break
            w_t = self.weights_t[layer]
            w_t = w_t if tape.first is None else w_t[: tape.first]
            # below the first layer, through the ReLU whose output x is (ReLU's backward)
            d = input_grad_of(d, w_t, gate=x if layer > 0 else None)
        return d if input_grad else None

    def clone(self) -> StackedMLP:
        """An independent copy (e.g. a target network), without gradients."""
        copy = object.__new__(StackedMLP)
        copy.members, copy.sizes, copy.tanh = self.members, self.sizes, self.tanh
        copy._allocate(self.flat.detach().clone())
        return copy

    def member(self, m: int) -> list[Tensor]:
        """Member ``m``'s parameters (copies), ``[W0, b0, ...]`` with the member axis dropped."""
        return [p[m].detach().clone() for p in self.parameters()]


@dataclass
class Tape:
    """What :meth:`StackedMLP.backward` needs from a forward pass: each layer's input, the
    output, the ``first`` members evaluated (None: all), and the key of the forward chain
    that made it (None: made layer by layer; a chain's hidden outputs are fresh packed
    tensors, so its backward can be chained too)."""

    inputs: list[Tensor]
    output: Tensor
    first: int | None
    chain: Any = None


def flat_size(members: int, sizes: Sequence[int]) -> int:
    """Number of floats in a stack of ``members`` MLPs of layer widths ``sizes``."""
    return members * sum(i * o + o for i, o in pairwise(sizes))


def critic_input(obs: Tensor, action: Tensor, copies: int) -> Tensor:
    """``(K, B, obs+act)`` repeated for ``copies`` critics per agent: ``(copies * K, B, obs+act)``,
    critic ``j`` of agent ``k`` at index ``j * K + k``."""
    x = torch.cat([obs, action], dim=-1)
    return torch.cat([x] * copies) if copies > 1 else x  # cat: several times faster than repeat


def critic_values(critic: StackedMLP, obs: Tensor, action: Tensor, copies: int) -> Tensor:
    """Q-values ``(copies, K, B)`` of a stack of ``copies`` critics per agent (critic ``j`` of
    agent ``k`` is member ``j * K + k``) for ``(K, B, ...)`` observations and actions."""
    q = critic(critic_input(obs, action, copies))
    return q.view(copies, obs.shape[0], -1)


def per_member(stack: StackedMLP, values: Tensor) -> Tensor:
    """``values`` ``(members,)`` spread over :attr:`StackedMLP.flat`: each parameter float gets
    its member's value (float32, same length as ``flat``)."""
    return spread_over(values, stack.parameters())


def soft_update(target: StackedMLP, online: StackedMLP, tau: Tensor) -> None:
    """``target <- (1 - tau) * target + tau * online`` with ``tau`` per member ``(members,)``
    (best kept on the CPU: it is inspected there): one lerp over the whole stack (a member's
    numbers do not depend on the other members' rates). A learner updating the same targets
    at every step makes the rate once (:func:`target_rate`) and calls :func:`lerp_toward`."""
    lerp_toward(target, online, target_rate(target, tau))


def target_rate(stack: StackedMLP, tau: Tensor) -> float | Tensor:
    """The lerp weight of :func:`soft_update` for ``tau`` per member of ``stack``: one float
    when every member's is the same, else each member's spread over :attr:`StackedMLP.flat`."""
    tau = tau.detach().cpu()
    if bool((tau == tau[0]).all()):
        return float(tau[0])
    return per_member(stack, tau)


@without_grad
def lerp_toward(target: StackedMLP, online: StackedMLP, rate: float | Tensor) -> None:
    """``target <- target + rate * (online - target)`` (torch's ``lerp_``) over the whole
    stack, with ``rate`` from :func:`target_rate`."""
    target.flat.lerp_(online.flat, rate)
