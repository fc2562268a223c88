"""The critics' regression step shared by the TD3 family and SAC.

For ``copies`` critics per agent (critic ``j`` of agent ``k`` is member ``j * K + k`` of one
:class:`~navbench.agents.common.networks.StackedMLP`) and targets ``y`` ``(K, B)``:

    L_Q = sum_j mean_batch (Q_j(s, a) - y)^2,    d L_Q / d Q_j = 2 (Q_j - y) / B

and one Adam step on every critic. The gradient is backpropagated by
:meth:`~navbench.agents.common.networks.StackedMLP.backward` straight into the optimiser's
buffer: the same operations autograd would run, without building a graph.
"""

from __future__ import annotations

from torch import Tensor

from navbench.agents.common.adam import StackedAdam
from navbench.agents.common.networks import StackedMLP, critic_input


def fit_critics(
    critic: StackedMLP,
    optimizer: StackedAdam,
    obs: Tensor,
    action: Tensor,
    target: Tensor,
    copies: int,
) -> Tensor:
    """One Adam step of the critics towards ``target`` on ``(obs, action)`` (``(K, B, ...)``);
    returns each critic's TD errors ``Q_j - y``, ``(copies, K, B)`` (:func:`td_loss` makes
    their loss)."""
    agents, batch = target.shape
    q, tape = critic.forward_taped(critic_input(obs, action, copies))
    error = q.view(copies, agents, batch) - target
    grad_q = (error * (2.0 / batch)).view(copies * agents, batch, 1)
    critic.backward(tape, grad_q, optimizer.grads)
    optimizer.step()
    return error


def td_loss(error: Tensor) -> Tensor:
    """The loss of each critic of each agent, ``(copies, K)``, for TD errors ``(copies, K, B)``:
    the mean squared error over the batch."""
    return (error**2).mean(dim=2)
