"""Stacked MLPs: the networks of K independent agents as one set of batched weights.

Member ``m`` of a :class:`StackedMLP` has its own weights ``W_l[m]`` and biases ``b_l[m]``;
the forward pass is one ``baddbmm`` per layer over all members, so K small networks cost about
as much as one on a CPU. Members never mix: ``out[m]`` depends on ``x[m]`` and member ``m``'s
weights only.

All parameters of a stack are views into one flat tensor (:attr:`StackedMLP.flat`), so that an
optimiser step or a target update is a handful of whole-buffer operations (multi-threaded, no
per-tensor dispatch) instead of one small operation per weight matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from itertools import pairwise

import torch
from torch import Tensor

from navbench.agents.common.adam import spread_over
from navbench.agents.common.grad_mode import without_grad
from navbench.agents.common.one_column import affine, column, usable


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
        #: a one-column last layer's weights and biases as numpy views, for the compiled sums
        w, b = self.weights[-1], self.biases[-1]
        self._column = (w.detach().numpy(), b.detach().numpy()) if usable(w) else None

    def parameters(self) -> list[Tensor]:
        """Weights and biases, layer by layer: ``[W0, b0, W1, b1, ...]``."""
        return [p for pair in zip(self.weights, self.biases, strict=True) for p in pair]

    def __call__(self, x: Tensor, first: int | None = None) -> Tensor:
        """Outputs ``(members, batch, sizes[-1])``; with ``first``, only members
        ``0 .. first - 1`` are evaluated (``x`` then holds ``first`` members)."""
        last = len(self.weights) - 1
        for layer in range(last + 1):
            x = self._layer(layer, x, first)
            if layer < last:
                x = torch.relu(x)
        return torch.tanh(x) if self.tanh else x

    def _layer(self, layer: int, x: Tensor, first: int | None) -> Tensor:
        """``b + x W`` of ``layer`` (``torch.baddbmm``): a one-column last layer by
        :func:`~navbench.agents.common.one_column.column`, the same sums for every stack size."""
        w, b = self.weights[layer], self.biases[layer]
        if first is not None:
            w, b = w[:first], b[:first]
        last = self._column is not None and layer == len(self.weights) - 1
        if last and not (torch.is_grad_enabled() and (x.requires_grad or w.requires_grad)):
            w_np, b_np = self._column  # type: ignore[misc]
            return column(x, w_np[:first], b_np[:first])
        return affine(b, x, w)

    @without_grad
    def forward_taped(self, x: Tensor, first: int | None = None) -> tuple[Tensor, Tape]:
        """The outputs of :meth:`__call__` (no autograd graph) and the :class:`Tape` that
        :meth:`backward` needs."""
        inputs = []
        last = len(self.weights) - 1
        for layer in range(last + 1):
            inputs.append(x)
            x = self._layer(layer, x, first)
            if layer < last:
                x = torch.relu(x)
        out = torch.tanh(x) if self.tanh else x
        return out, Tape(inputs, out, first)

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
        them) and returns d loss / d input if ``input_grad``. The operations are the ones
        autograd would run, so the numbers are autograd's, without building a graph.
        """
        d = torch.ops.aten.tanh_backward(grad_output, tape.output) if self.tanh else grad_output
        d_input = None
        narrow = narrow_products_exact()
        for layer in reversed(range(len(self.weights))):
            x = tape.inputs[layer]
            if grads is not None:
                weight_grad(x, d, grads[2 * layer], narrow)
                torch.sum(d, 1, keepdim=True, out=grads[2 * layer + 1])
            if layer == 0 and not input_grad:
                break
            w_t = self.weights_t[layer]
            d_input = input_grad_of(d, w_t if tape.first is None else w_t[: tape.first], narrow)
            if layer > 0:
                d = torch.ops.aten.threshold_backward(d_input, x, 0)
        return d_input

    def clone(self) -> StackedMLP:
        """An independent copy (e.g. a target network), without gradients."""
        copy = object.__new__(StackedMLP)
        copy.members, copy.sizes, copy.tanh = self.members, self.sizes, self.tanh
        copy._allocate(self.flat.detach().clone())
        return copy

    def member(self, m: int) -> list[Tensor]:
        """Member ``m``'s parameters (copies), ``[W0, b0, ...]`` with the member axis dropped."""
        return [p[m].detach().clone() for p in self.parameters()]


#: Output widths up to this get :func:`weight_grad`'s transposed product (an actor's actions,
#: a critic's value): the batched product with a narrow last factor is a slow loop in torch's
#: CPU path (47 us for a (2, 128, 128) x (2, 128, 1) stack on an AMD EPYC, 9 us transposed).
NARROW = 2


def weight_grad(x: Tensor, d: Tensor, out: Tensor, narrow: bool) -> None:
    """Write ``x^T d`` (the weight gradient, ``(members, in, out)``) into ``out``. With
    ``narrow`` and an output width up to :data:`NARROW`, as ``(d^T x)^T``: the same sums in the
    same order on the CPUs :func:`narrow_products_exact` accepts, several times faster."""
    width = d.shape[-1]
    if not narrow or width > NARROW:
        torch.bmm(x.transpose(1, 2), d, out=out)
    elif width == 1:  # (members, in, 1) and (members, 1, in) share one memory layout
        torch.bmm(d.transpose(1, 2), x, out=out.view(out.shape[0], 1, -1))
    else:
        out.copy_(torch.bmm(d.transpose(1, 2), x).transpose(1, 2))


def input_grad_of(d: Tensor, w_t: Tensor, narrow: bool) -> Tensor:
    """``d w^T`` (the gradient of a layer's input) for ``w_t`` = the weights transposed; with
    ``narrow`` and one output column, the broadcast product: a one-term sum is the product,
    rounded once, which is what the batched product computes (and 8 times slower)."""
    if narrow and d.shape[-1] == 1:
        return d * w_t
    return torch.bmm(d, w_t)


@cache
def narrow_products_exact() -> bool:
    """Whether :func:`weight_grad` and :func:`input_grad_of`'s narrow forms give this machine's
    batched products bit for bit, on a probe of stacks, batches and widths (checked once per
    process; where they do not, the backward keeps ``bmm``, and autograd's numbers)."""
    generator = torch.Generator().manual_seed(0)
    for members, batch, width in [(1, 32, 1), (2, 128, 1), (16, 32, 1), (1, 128, 2), (8, 32, 2)]:
        x = torch.randn(members, batch, 128, generator=generator)
        d = torch.randn(members, batch, width, generator=generator)
        w_t = torch.randn(members, width, 128, generator=generator)
        got = torch.empty(members, 128, width)
        weight_grad(x, d, got, True)
        if not torch.equal(got, torch.bmm(x.transpose(1, 2), d)):
            return False
        if not torch.equal(input_grad_of(d, w_t, True), torch.bmm(d, w_t)):
            return False
    return True


@dataclass
class Tape:
    """What :meth:`StackedMLP.backward` needs from a forward pass: each layer's input, the
    output, and the ``first`` members evaluated (None: all)."""

    inputs: list[Tensor]
    output: Tensor
    first: int | None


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
