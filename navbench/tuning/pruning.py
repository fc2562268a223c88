"""The sweep's pruners: which trials stop early, compared at their periodic validations.

* ``median`` (default): a trial stops when its validation success rate is below the median of
  the earlier trials' at the same episode (after ``n_startup_trials`` trials). It compares
  every trial at every validation, so a slow starter can be stopped early.
* ``hyperband``: successive halving in several brackets (Li et al., 2018), as optuna's
  ``HyperbandPruner``. Bracket ``b`` compares trials at ``min_resource * reduction_factor **
  (b + k)`` episodes (k = 0, 1, ... up to ``max_resource``) and lets the best
  ``1 / reduction_factor`` of the trials that reached a rung go on; a bracket with a larger
  ``b`` looks later and so judges longer-trained policies. It compares trials only against
  trials at the same rung of their own bracket, not against every earlier trial at every
  validation as the median pruner does, which suits ranking final policies.
* ``prune: false``, and every campaign (a sweep with ``grid:``): no pruning, every trial runs
  its budget.

Trials report their success rate at each validation (``train.validate_every`` episodes), so a
rung is judged at the first validation at or after it: rungs should be multiples of it.
"""

from __future__ import annotations

import math
from typing import Any


def hyperband_rungs(min_resource: int, max_resource: int, reduction_factor: int) -> list[list[int]]:
    """The rungs (episodes) of each Hyperband bracket, as optuna's ``HyperbandPruner`` builds
    them: ``floor(log_eta(max / min)) + 1`` brackets, bracket ``b`` at ``min * eta ** (b + k)``
    up to ``max_resource``."""
    brackets = math.floor(math.log(max_resource / min_resource, reduction_factor) + 1e-9) + 1
    out = []
    for b in range(brackets):
        rungs, k = [], 0
        while min_resource * reduction_factor ** (b + k) <= max_resource:
            rungs.append(min_resource * reduction_factor ** (b + k))
            k += 1
        out.append(rungs)
    return out


def make_pruner(sweep: Any) -> Any:
    """The optuna pruner the sweep file asks for (see the module docstring)."""
    import optuna

    if not sweep.prune or sweep.grid:  # a campaign's runs all run their whole budget
        return optuna.pruners.NopPruner()
    if sweep.pruner == "hyperband":
        return optuna.pruners.HyperbandPruner(
            min_resource=sweep.min_resource,
            max_resource=sweep.max_resource,
            reduction_factor=sweep.reduction_factor,
        )
    return optuna.pruners.MedianPruner(n_startup_trials=sweep.n_startup_trials, n_warmup_steps=0)


def describe(sweep: Any) -> str:
    """One line saying how trials are pruned (for the sweep's first output line)."""
    if sweep.grid:
        return f"campaign: {sweep.grid_size} grid points, no pruning (every run its budget)"
    if not sweep.prune:
        return "pruning: none (every trial runs its budget)"
    if sweep.pruner == "median":
        return f"pruning: median of earlier trials, after {sweep.n_startup_trials} trials"
    rungs = hyperband_rungs(sweep.min_resource, sweep.max_resource, sweep.reduction_factor)
    brackets = "; ".join(", ".join(str(r) for r in bracket) for bracket in rungs)
    return f"pruning: hyperband, eta {sweep.reduction_factor}, rungs (episodes) {brackets}"
