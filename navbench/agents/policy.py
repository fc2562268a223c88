"""A trained agent's deterministic policy, runnable from its architecture and weights alone.

Reading and writing policy files is :mod:`navbench.training.checkpoints`' job; this module only
runs the network, so any registered actor (TD3's tanh MLP, SAC's squashed Gaussian mean, a
plugin's) evaluates without the code that trained it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from navbench.agents.interface import ActorArchitecture


class Policy:
    """A deterministic policy: observations ``(N, obs_dim)`` -> actions ``(N, act_dim)`` in
    [-1, 1] (float32 numpy), the trained actor without exploration noise.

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
        arch = self.architecture
        hidden = torch.relu if arch.activation == "relu" else torch.tanh
        layers = len(self.weights) // 2
        for i in range(layers):
            x = torch.addmm(self.weights[2 * i + 1].reshape(1, -1), x, self.weights[2 * i])
            if i < layers - 1:
                x = hidden(x)
        if arch.head == "gaussian":
            x = x[:, : self.act_dim]
        x = torch.tanh(x) if arch.squash == "tanh" else x.clamp(-1.0, 1.0)
        return x.numpy()

    def save(self, path: str | Path) -> Path:
        """Write the policy file (format 2) atomically; returns the path."""
        from navbench.training.checkpoints import save_policy

        return save_policy(path, self)
