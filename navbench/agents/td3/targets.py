"""TD3's critic target, in two compiled passes with torch's numbers.

For agent ``k`` with smoothing std ``sigma_k``, clip ``c_k`` and discount ``gamma_k``:

    a' = clip(actor_target(s') + clip(noise * sigma_k, -c_k, c_k), -1, 1)     (smoothing)
    y  = r + gamma_k * (1 - done) * min_j Q'_j(s', a')                         (target)

:func:`torch_smoothed` and :func:`torch_target` write them as torch operations (the reference,
and what runs off the CPU). As those they were nine small operations an update (a product of
``(K, 1, 1)`` by ``(K, B, A)``, a negation, two clamps, an add, a minimum over the critics, a
subtraction, two products and a sum), each a few microseconds of dispatch for a few hundred
floats: removing them took a TD3 step at K = 1 from 575 to 536 us on an AMD EPYC Zen 5. The
compiled loops do each element's operations in torch's order, every one rounded to float32 as
torch rounds it (a clamp and a minimum round nothing), so the numbers are torch's; whether this
machine's torch agrees is checked once per process on a probe with ties, signed zeros and NaNs
(:func:`matches_torch`), and where it does not the torch operations run. Elementwise, and agent
by agent, so an agent's numbers never depend on the others.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import torch
from torch import Tensor

from navbench.agents.common.call_chain import packed
from navbench.compiled import AVAILABLE, _jit, floats_at


def torch_smoothed(action: Tensor, noise: Tensor, std: Tensor, clip: Tensor) -> Tensor:
    """``clip(action + clip(noise * std, -clip, clip), -1, 1)`` for ``(K, B, A)`` actions and
    N(0, 1) ``noise``, ``std`` and ``clip`` ``(K, 1, 1)``: torch's operations."""
    noise = torch.clamp(noise * std, -clip, clip)
    return (action + noise).clamp(-1.0, 1.0)


def torch_target(q: Tensor, reward: Tensor, done: Tensor, gamma: Tensor) -> Tensor:
    """``reward + gamma * (1 - done) * min_j q_j`` for target values ``q`` ``(copies, K, B)``,
    ``reward`` and ``done`` ``(K, B)``, ``gamma`` ``(K, 1)``: torch's operations."""
    return reward + gamma * (1.0 - done) * q.min(dim=0).values


@_jit
def _smooth(action, noise, std, clip, rows, width):  # type: ignore[no-untyped-def]
    """:func:`torch_smoothed` into ``action`` (packed ``(K, rows, width)`` float32 at the
    addresses ``action`` and ``noise``; ``std``, ``clip``: ``(K,)`` arrays)."""
    low, high = np.float32(-1.0), np.float32(1.0)
    out, draws = floats_at(action), floats_at(noise)
    per = rows * width
    for k in range(std.size):
        top, bottom = clip[k], -clip[k]
        for i in range(k * per, (k + 1) * per):
            n = draws[i] * std[k]
            n = bottom if n < bottom else n
            n = top if n > top else n
            a = out[i] + n
            a = low if a < low else a
            out[i] = high if a > high else a


@_jit
def _target(q, reward, done, gamma, out, copies, rows):  # type: ignore[no-untyped-def]
    """:func:`torch_target` into ``out`` (packed float32 at the addresses ``q`` ``(copies, K,
    rows)``, ``reward``, ``done``, ``out`` ``(K, rows)``; ``gamma``: a ``(K,)`` array); a NaN
    among the critics' values is the minimum, as in torch."""
    one = np.float32(1.0)
    values, r, d, y = floats_at(q), floats_at(reward), floats_at(done), floats_at(out)
    agents = gamma.size
    for k in range(agents):
        for i in range(k * rows, (k + 1) * rows):
            least = values[i]
            for j in range(1, copies):
                v = values[j * agents * rows + i]
                if least == least and (v < least or v != v):  # a NaN stays once it is in
                    least = v
            y[i] = r[i] + gamma[k] * (one - d[i]) * least


class TD3Targets:
    """The two passes for agents with smoothing std, clip and discount ``(K,)`` each: compiled
    where :func:`matches_torch` and the call's tensors are packed float32 CPU ones without a
    gradient, of the shapes the loops index (``(K, B, A)`` actions and noise; ``(copies, K, B)``
    values with ``(K, B)`` rewards and flags), else torch's operations."""

    def __init__(self, std: Tensor, clip: Tensor, gamma: Tensor) -> None:
        self.std, self.clip = std.view(-1, 1, 1), clip.view(-1, 1, 1)
        self.gamma = gamma.view(-1, 1)
        values = (std, clip, gamma)
        on_cpu = all(v.is_cpu and v.dtype == torch.float32 for v in values)
        self._arrays = (
            tuple(v.reshape(-1).contiguous().numpy() for v in values)
            if on_cpu and matches_torch()
            else None
        )

    def smoothed(self, action: Tensor, noise: Tensor) -> Tensor:
        """The smoothed target actions (:func:`torch_smoothed`); ``action``, the target actor's
        fresh output, may be overwritten."""
        fits = action.dim() == 3 and action.shape == noise.shape
        fits = fits and action.shape[0] == self.std.shape[0]
        if self._arrays is None or not fits or not packed(action, noise):
            return torch_smoothed(action, noise, self.std, self.clip)
        return _compiled_smoothed(action, noise, *self._arrays[:2])

    def target(self, q: Tensor, reward: Tensor, done: Tensor) -> Tensor:
        """The critics' target ``(K, B)`` (:func:`torch_target`) for ``q`` ``(copies, K, B)``."""
        fits = q.dim() == 3 and q.shape[0] >= 1 and q.shape[1:] == reward.shape == done.shape
        fits = fits and q.shape[1] == self.gamma.shape[0]
        if self._arrays is None or not fits or not packed(q, reward, done):
            return torch_target(q, reward, done, self.gamma)
        return _compiled_target(q, reward, done, self._arrays[2])


def _compiled_smoothed(action: Tensor, noise: Tensor, std: np.ndarray, clip: np.ndarray) -> Tensor:
    _smooth(action.data_ptr(), noise.data_ptr(), std, clip, action.shape[1], action.shape[2])
    return action


def _compiled_target(q: Tensor, reward: Tensor, done: Tensor, gamma: np.ndarray) -> Tensor:
    out = torch.empty(reward.shape, dtype=torch.float32)
    copies, rows = q.shape[0], q.shape[2]
    _target(q.data_ptr(), reward.data_ptr(), done.data_ptr(), gamma, out.data_ptr(), copies, rows)
    return out


@cache
def matches_torch() -> bool:
    """Whether the compiled passes give the torch operations' numbers bit for bit here: random
    values of 3 agents with a few exactly at the clips, signed zeros, ties between the critics
    and NaNs (once per process)."""
    if not AVAILABLE:
        return False
    g = torch.Generator().manual_seed(0)
    std, clip, gamma = torch.tensor([0.2, 0.0, 1.5]), torch.tensor([0.5, 0.3, 0.0]), torch.rand(3)
    action = torch.rand(3, 64, 2, generator=g) * 2.2 - 1.1
    noise = torch.randn(3, 64, 2, generator=g)
    noise[:, :4] = torch.tensor([[2.5, -2.5], [-0.0, 0.0], [float("nan"), 1.0], [5.0, -5.0]])
    action[:, 4:6] = torch.tensor([[-0.0, 0.0], [float("nan"), -1.0]])
    q = torch.randn(2, 3, 64, generator=g)
    q[1, :, :8] = q[0, :, :8]  # ties
    edges = torch.tensor([[-0.0, 0.0, float("nan"), 1.0], [0.0, -0.0, 1.0, float("nan")]])
    q[:, :, 8:12] = edges[:, None]
    reward, done = torch.randn(3, 64, generator=g), (torch.rand(3, 64, generator=g) < 0.3).float()
    reward[:, 12] = -0.0
    arrays = std.numpy(), clip.numpy(), gamma.numpy()
    pairs = [
        (_compiled_smoothed(action.clone(), noise, *arrays[:2]),
         torch_smoothed(action, noise, std.view(-1, 1, 1), clip.view(-1, 1, 1))),
    ]  # fmt: skip
    for critics in (q, q[:1].clone()):  # TD3's twins, DDPG's one
        want = torch_target(critics, reward, done, gamma.view(-1, 1))
        pairs.append((_compiled_target(critics, reward, done, arrays[2]), want))
    return all(torch.equal(a.view(torch.int32), b.view(torch.int32)) for a, b in pairs)
