"""A trained agent's deterministic policy, runnable from its architecture and weights alone,
and its file.

Any registered actor (TD3's tanh MLP, SAC's squashed Gaussian mean, a plugin's) evaluates
without the code that trained it. Policy files (the ``format`` key):

- ``navbench-policy/2``: ``algo``, ``metadata`` (seed, episodes, the world and its
  parameters; ``launch_dir``, the folder its relative map entries were read from:
  :mod:`navbench.envs.mapworld.launch_folder`), ``architecture`` (actor kind, layer sizes,
  activation, head, squashing: :class:`~navbench.agents.interface.ActorArchitecture`) and
  ``weights`` ``[W0, b0, ...]``;
- ``navbench-policy/1`` (no architecture): a ReLU MLP with a tanh output, as every policy of
  navbench 0.1 (``examples/paper/policies/``) was.

:func:`navbench.load_policy` reads these and trainer checkpoints alike.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from navbench.agents.interface import ActorArchitecture

#: Rows of each product a batch of observations is computed in (the last chunk padded with
#: zeros). BLAS's products of a few rows take other summation orders than those of many (here,
#: on an AMD EPYC with MKL, 1-3, 5-7 and 9-11 rows), so an observation's action, and at a
#: near-tie a scenario's outcome, changed with the batch it came in: ``evaluate --episodes 3``
#: against ``--episodes 10``, ``render`` against ``evaluate``. In chunks of one size, a row's
#: action is the same in any batch on any CPU whose products treat rows alike. 256 rows: a
#: batch of 1 000 costs 451 us against 339 in one product (64 rows: 912 us), one row 147 us
#: against 21 (AMD EPYC Zen 5, two threads, ad hoc).
CHUNK_ROWS = 256


class Policy:
    """A deterministic policy: observations ``(N, obs_dim)`` -> actions ``(N, act_dim)`` in
    [-1, 1] (float32 numpy), the trained actor without exploration noise. A batch is
    computed :data:`CHUNK_ROWS` rows at a time, so each row's action is the same whatever
    batch it comes in (``tests/agents/test_policy.py``).

    Attributes:
        architecture: how the weights are run; ``algo``: the algorithm that trained it;
        ``metadata``: seed, episodes, environment and the like.
    """

    def __init__(
        self,
        weights: list[torch.Tensor],
        algo: str,
        metadata: dict[str, Any],
        architecture: ActorArchitecture | None = None,
    ) -> None:
        if len(weights) % 2 or not weights:
            raise ValueError("weights: expected [W0, b0, W1, b1, ...]")
        self.weights = [w.detach().to("cpu", torch.float32).clone() for w in weights]
        sizes = (int(self.weights[0].shape[0]), *(int(w.shape[-1]) for w in self.weights[::2]))
        self.architecture = architecture or ActorArchitecture(sizes)
        if self.architecture.sizes != sizes:
            raise ValueError(
                f"weights: layer sizes {list(sizes)} do not match the architecture's "
                f"{list(self.architecture.sizes)}"
            )
        self.algo = algo
        self.metadata = dict(metadata)
        self.obs_dim = self.architecture.obs_dim
        self.act_dim = self.architecture.act_dim

    @torch.no_grad()
    def __call__(self, obs: NDArray[Any]) -> NDArray[np.float32]:
        """Actions for ``obs`` (see the class docstring)."""
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32))
        if x.ndim != 2 or x.shape[1] != self.obs_dim:
            raise ValueError(f"obs: expected shape (N, {self.obs_dim}), got {tuple(x.shape)}")
        rows = x.shape[0]
        if rows == 0:
            return np.zeros((0, self.act_dim), dtype=np.float32)
        padded = torch.cat([x, x.new_zeros((-rows) % CHUNK_ROWS, self.obs_dim)])
        actions = torch.cat([self._act(chunk) for chunk in padded.split(CHUNK_ROWS)])
        return actions[:rows].numpy()

    def _act(self, x: torch.Tensor) -> torch.Tensor:
        """Actions ``(rows, act_dim)`` of observations ``(rows, obs_dim)``, one product a
        layer."""
        arch = self.architecture
        hidden = torch.relu if arch.activation == "relu" else torch.tanh
        layers = len(self.weights) // 2
        for i in range(layers):
            x = torch.addmm(self.weights[2 * i + 1].reshape(1, -1), x, self.weights[2 * i])
            if i < layers - 1:
                x = hidden(x)
        if arch.head == "gaussian":
            x = x[:, : self.act_dim]
        return torch.tanh(x) if arch.squash == "tanh" else x.clamp(-1.0, 1.0)

    def save(self, path: str | Path) -> Path:
        """Write the policy file (format 2) atomically; returns the path."""
        return save_policy(path, self)


POLICY_FORMAT = "navbench-policy/2"
POLICY_FORMAT_1 = "navbench-policy/1"


def save_policy(path: str | Path, policy: Policy) -> Path:
    """Write ``policy`` as a format-2 policy file, atomically; returns the path."""
    from navbench.checkpoint_io import save_checkpoint

    state = {
        "format": POLICY_FORMAT,
        "algo": policy.algo,
        "metadata": policy.metadata,
        "architecture": policy.architecture.to_dict(),
        "weights": policy.weights,
    }
    return save_checkpoint(path, state)


def policy_from_state(state: dict[str, Any]) -> Policy:
    """The policy a policy file's state holds (format 2, or format 1: a tanh ReLU MLP)."""
    if state.get("format") == POLICY_FORMAT:
        arch = ActorArchitecture.from_dict(state["architecture"])
        return Policy(state["weights"], state["algo"], state["metadata"], arch)
    if state.get("format") == POLICY_FORMAT_1:
        return Policy(state["weights"], state["algo"], state["metadata"])
    raise ValueError(f"not a navbench policy file (format {state.get('format')!r})")
