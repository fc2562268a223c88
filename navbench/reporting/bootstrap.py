"""The report's two-level bootstrap over one row's seeds and the scenarios they played.

In each replicate a row's seeds are drawn with replacement once (the same draw serves every
task of a scope, since one agent plays them all), then each task's scenarios are drawn with
replacement (the same draw for every row compared on that task: the pairing), and every drawn
seed is scored on the drawn scenarios. This is not rliable's stratified bootstrap, which
resamples runs only, within each task; it is written here, on numpy, in a few lines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Bootstrap replicates of every interval.
REPLICATES = 2000


@dataclass(frozen=True)
class Estimate:
    """A statistic and its 95 % interval."""

    value: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.value:.1f} [{self.low:.1f}, {self.high:.1f}]"

    @property
    def excludes_zero(self) -> bool:
        """Whether the interval lies wholly above or wholly below zero."""
        return self.low > 0.0 or self.high < 0.0


def seed_draws(seeds: int, replicates: int, rng: np.random.Generator) -> np.ndarray:
    """Seed indices drawn with replacement, (replicates, seeds)."""
    return rng.integers(0, seeds, size=(replicates, seeds))


def scenario_weights(episodes: int, replicates: int, rng: np.random.Generator) -> np.ndarray:
    """How often each scenario is drawn (with replacement) in each replicate, (replicates,
    episodes)."""
    draws = rng.integers(0, episodes, size=(replicates, episodes))
    cells = (np.arange(replicates)[:, None] * episodes + draws).ravel()  # (replicate, scenario)
    counts = np.bincount(cells, minlength=replicates * episodes)  # np.add.at's, 3x sooner
    return counts.reshape(replicates, episodes).astype(float)


def drawn_rates(success: np.ndarray, weights: np.ndarray, picks: np.ndarray) -> np.ndarray:
    """The success rates (0-1) of the drawn seeds on the drawn scenarios, (replicates, seeds),
    from a (seeds, scenarios) array of successes."""
    every = weights @ success.T / success.shape[1]  # every seed under each replicate's draw
    return np.take_along_axis(every, picks, axis=1)


def task_mean(per_task: list[tuple[np.ndarray, float]], scale: float) -> Estimate:
    """The mean over tasks of a statistic (each task's replicates and point value), scaled by
    ``scale`` (100 for percentages), with its 95 % percentile interval."""
    replicates = np.mean([r for r, _ in per_task], axis=0)
    point = float(np.mean([p for _, p in per_task]))
    low, high = np.quantile(replicates, [0.025, 0.975])
    return Estimate(scale * point, scale * float(low), scale * float(high))
