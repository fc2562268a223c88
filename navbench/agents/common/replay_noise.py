"""Replay noise (the paper's idea, DL-*): Gaussian noise on s and s' of a transition as the
replay stores it, on the components its target names, optionally clipped to their range.

The observation is navbench's (:mod:`navbench.deploy.layout`): ``obs_dim - 4`` range readings
in [0, 1], then the goal range in [0, 1], the sine and cosine of the goal bearing in [-1, 1]
and the speed in [0, 1]. Target ``all`` perturbs every component (the paper's literal reading
and navbench's default), ``rays`` the range readings only (what test-time sensor noise
touches), a tuple of indices just those. With clipping, a perturbed component is clipped to
the range it takes at test time, as the sensor-noise condition clips its readings.

The draw does not depend on the target: an agent's generator gives ``obs_dim`` normal values
per stored observation whatever is perturbed, so target ``all`` without clipping stores the
same numbers as before these options existed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from torch import Tensor

#: Components after the range readings: goal range, bearing sine and cosine, speed.
EXTRA = 4
#: Each extra component's test-time range (low, high), in the observation's order.
_EXTRA_RANGES = ((0.0, 1.0), (-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0))


def perturbed_indices(target: str | tuple[int, ...], obs_dim: int) -> list[int]:
    """The observation indices ``target`` names in an observation of ``obs_dim`` values;
    ``ValueError`` naming ``replay_noise_target`` when it does not fit the observation."""
    if target == "all":
        return list(range(obs_dim))
    if target == "rays":
        if obs_dim <= EXTRA:
            raise ValueError(
                f"replay_noise_target: rays needs navbench's observation (range readings, then "
                f"{EXTRA} values), got {obs_dim} values; name the indices instead"
            )
        return list(range(obs_dim - EXTRA))
    outside = [i for i in target if i >= obs_dim]
    if outside:
        raise ValueError(
            f"replay_noise_target: index {outside[0]} is outside the observation "
            f"({obs_dim} values: 0-{obs_dim - 1})"
        )
    return sorted(target)


def test_time_range(obs_dim: int) -> tuple[Tensor, Tensor]:
    """Each component's range at test time in navbench's observation, ``(low, high)`` of
    shape ``(obs_dim,)``."""
    n_rays = max(obs_dim - EXTRA, 0)
    extra = _EXTRA_RANGES[: obs_dim - n_rays]
    low = [0.0] * n_rays + [lo for lo, _ in extra]
    high = [1.0] * n_rays + [hi for _, hi in extra]
    return torch.tensor(low), torch.tensor(high)


@dataclass(frozen=True)
class ReplayNoise:
    """One agent's replay noise: its std (observation units), the components it perturbs
    (``mask`` 1.0 there, None for all) and the clip bounds of perturbed components (None: no
    clipping)."""

    std: float
    mask: Tensor | None = None
    bounds: tuple[Tensor, Tensor] | None = None

    @classmethod
    def of(cls, config: Any, obs_dim: int) -> ReplayNoise:
        """An agent's replay noise from its config (``replay_noise_std``, and where the config
        has them ``replay_noise_target`` and ``replay_noise_clipped``); ``ValueError`` naming the
        field when the target does not fit ``obs_dim``."""
        std = float(getattr(config, "replay_noise_std", 0.0) or 0.0)
        target = getattr(config, "replay_noise_target", "all")
        indices = perturbed_indices(target, obs_dim)
        mask = None
        if len(indices) < obs_dim:
            mask = torch.zeros(obs_dim)
            mask[indices] = 1.0
        bounds = (
            test_time_range(obs_dim) if getattr(config, "replay_noise_clipped", False) else None
        )
        return cls(std, mask, bounds)

    def apply(self, obs: Tensor, generator: torch.Generator) -> None:
        """Perturb ``obs`` ``(M, obs_dim)`` in place with noise drawn from ``generator``."""
        noise = self.std * torch.randn(obs.shape, generator=generator).to(obs.device)
        if self.mask is not None:
            noise *= self.mask.to(obs.device)
        obs += noise
        if self.bounds is not None:
            low, high = (b.to(obs.device) for b in self.bounds)
            clipped = torch.clamp(obs, low, high)
            obs.copy_(clipped if self.mask is None else torch.where(self.mask > 0, clipped, obs))
