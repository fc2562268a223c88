"""Whether a training budget leaves time to learn: until ``learning_starts`` transitions are
stored an off-policy learner only explores (uniformly random actions), so a budget that ends
about then trains nothing, and every trial of a sweep scores the same.

How many episodes that exploration takes depends on the world: random driving collides
early among many obstacles and runs to the time limit in an empty room. It is measured here,
not guessed: random actions are played in the spec's world on scenarios of their own.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Scenario seeds of the exploration estimate (apart from training, validation and
#: evaluation seeds).
ESTIMATE_SEED_BASE = 3_000_000_000
#: A budget whose exploration takes at least this share of it is worth a warning.
WARN_SHARE = 0.5


def random_episode_steps(env_name: str, env_params: dict[str, Any], episodes: int = 200) -> float:
    """The mean length (steps) of ``episodes`` episodes of uniformly random actions in the
    world, on fixed scenarios (the same number every time)."""
    from navbench.envs.rollout import run_episodes

    rng = np.random.default_rng(0)

    def random_actions(obs: np.ndarray) -> np.ndarray:
        return rng.uniform(-1.0, 1.0, size=(len(obs), 2)).astype(np.float32)

    seeds = range(ESTIMATE_SEED_BASE, ESTIMATE_SEED_BASE + episodes)
    results = run_episodes(random_actions, list(seeds), env_params, env_name)
    return float(np.mean([r.steps for r in results]))


def exploration_episodes(spec: Any) -> float | None:
    """About how many of each agent's episodes pass before it learns (its config's
    ``learning_starts`` over the mean length of a random episode in the spec's world); None
    for a learner without ``learning_starts``."""
    found = _exploration(spec)
    return None if found is None else found[1]


def _exploration(spec: Any) -> tuple[int, float] | None:
    """The spec's ``learning_starts`` and the episodes they take (see
    :func:`exploration_episodes`); None without ``learning_starts``."""
    starts = getattr(spec.algo.agent_config(), "learning_starts", None)
    if not starts:
        return None
    return starts, starts / random_episode_steps(spec.env.name, spec.env.params())


def budget_warning(spec: Any, episodes: int) -> str | None:
    """One line when about :data:`WARN_SHARE` or more of a budget of ``episodes`` episodes per
    agent goes by before learning starts (naming both numbers and the fields to change),
    else None."""
    found = _exploration(spec)
    if found is None or found[1] < WARN_SHARE * episodes:
        return None
    starts, before = found
    when = (
        "after the budget ends: it never learns"
        if before >= episodes
        else f"at about episode {before:.0f} of {episodes}"
    )
    return (
        f"learning starts {when} (algo.learning_starts {starts} transitions; random episodes "
        f"here last {starts / before:.0f} steps): give more episodes or a smaller "
        "algo.learning_starts"
    )
