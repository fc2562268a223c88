"""Scenario seeds: which scenarios training, validation and evaluation see.

A scenario is fixed by its seed. Evaluation uses seeds ``EVALUATION_SEED_BASE + i``, the same
for every algorithm and condition (paired comparisons); validation during training uses
``VALIDATION_SEED_BASE + i``; training robots draw seeds at or above ``TRAINING_SEED_FLOOR``
(:func:`navbench.training.seeds.training_env_seed`), so a held-out scenario is never a
training one.
"""

from __future__ import annotations

#: Training robots' scenario seeds are >= this; held-out seeds (evaluation, validation) are
#: below it, so the two never coincide.
TRAINING_SEED_FLOOR = 1 << 62
#: First scenario seed of the held-out evaluation scenarios (scenario i has seed base + i).
EVALUATION_SEED_BASE = 1_000_000_000
#: First scenario seed of the validation scenarios used during training.
VALIDATION_SEED_BASE = 2_000_000_000


def evaluation_seeds(episodes: int, base: int = EVALUATION_SEED_BASE) -> list[int]:
    """The held-out scenario seeds ``base, base + 1, ...`` (disjoint from training seeds)."""
    return list(range(base, base + episodes))


def seen_in_training(seed: int) -> str | None:
    """Which of training's seeds ``seed`` is among: ``"validation"`` (from
    :data:`VALIDATION_SEED_BASE`: a run's first ``validation_episodes`` of them chose the policy
    it kept), ``"training"`` (a training robot's), or None (never training's: evaluation's
    seeds, and any below them)."""
    if seed >= TRAINING_SEED_FLOOR:
        return "training"
    return "validation" if seed >= VALIDATION_SEED_BASE else None
