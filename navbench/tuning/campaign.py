"""Campaigns: a sweep whose ``grid:`` lists the runs to make, shared by any number of workers.

The grid's points are handed out through optuna's queue of trials: before each trial a worker
queues the next open point (:mod:`navbench.tuning.grid_queue`: neither done, running nor
queued; stopped work first) and stops when none is left. Two trials of one point (queued twice
by two workers at once, or handed out by the sampler when the queue was empty) settle it in
:func:`claim`: the later stands down at once while other work waits, and otherwise waits for
the earlier and stands down -- the point is done -- or trains it, if the earlier failed. So
a finished grid point is never trained twice, a killed worker's point is trained again, and no
worker idles while a point waits.
"""

from __future__ import annotations

import hashlib
import json
import time
from typing import Any

from navbench.tuning.grid_queue import (
    POINT,
    STOOD_DOWN,
    WAIT_S,
    fail_dead_trials,
    point_key,
    queue_next_point,
)
from navbench.tuning.stopping import STOP, TrialStoppedError


def grid_sampler(sweep: Any, seed: int) -> Any:
    """optuna's grid sampler over the indices of each grid field's values (its ``seed`` orders
    the grid: every worker of a campaign must use the same one), which never stops the study:
    a campaign's worker stops when no queued trial is left (optuna's stops once every grid
    point has a finished trial, failed ones included, leaving their queued points behind)."""
    import optuna

    class CampaignGrid(optuna.samplers.GridSampler):  # type: ignore[misc]
        def after_trial(self, study: Any, trial: Any, state: Any, values: Any) -> None:
            return None

    space = {name: list(range(len(values))) for name, values in sweep.grid.items()}
    return CampaignGrid(space, seed=seed)


def point_of(trial: Any, sweep: Any) -> str:
    """The grid point of a trial whose parameters are set, as JSON indices in grid order."""
    return json.dumps([int(trial.params[name]) for name in sweep.grid])


def claim(trial: Any, sweep: Any, study: Any) -> bool:
    """Whether ``trial`` should train its grid point: False when another trial of the point
    finished (complete or pruned), or when an earlier one still runs and other work waits;
    with no other work, after waiting for the earlier one."""
    from optuna.trial import TrialState

    point = point_of(trial, sweep)
    trial.set_user_attr(POINT, point)
    looked = False  # whether dead workers' trials were failed since the last look
    while True:
        others = [
            t
            for t in study.get_trials(deepcopy=False)
            if t.number != trial.number
            and point_key(t, sweep) == point
            and STOOD_DOWN not in t.user_attrs
        ]
        done = [t for t in others if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
        if done:
            trial.set_user_attr(STOOD_DOWN, done[0].number)
            return False
        earlier = [t for t in others if t.state == TrialState.RUNNING and t.number < trial.number]
        if not earlier:
            return True
        if STOP.is_set():  # asked to stop while waiting: take nothing
            raise TrialStoppedError(f"trial {trial.number}: stopped while waiting for its point")
        if looked and queue_next_point(study, sweep):  # other work for this worker
            trial.set_user_attr(STOOD_DOWN, earlier[0].number)  # the point is the earlier's
            return False
        if looked:
            time.sleep(WAIT_S)
        fail_dead_trials(study)
        looked = True


def evaluate_trial(run_id: str, tracker: Any, plans: list[Any] | None = None) -> int:
    """Evaluate a complete trial's policies with each of ``plans`` in turn (an ``EvalSection``,
    or ``None`` for its run's ``eval:`` section, the default) and log the results to its seeds'
    runs, as ``navbench evaluate RUN`` does once per plan; returns how many plans were run.
    A plan the run has a finished evaluation of (tag ``navbench.evaluated.<digest>``, set once
    its episodes are logged) is not run again: a trial that takes over a dead worker's
    finished run evaluates only what is missing."""
    from navbench.evaluation.conditions import evaluate_agents
    from navbench.evaluation.recording import record_evaluation
    from navbench.evaluation.run_targets import run_target
    from navbench.evaluation.targets import evaluation_plan

    target = run_target(tracker, run_id)
    tags = tracker.get_run(run_id).data.tags
    made = 0
    for plan in plans or [None]:
        if plan is not None:
            target.eval_defaults = plan
        conds, episodes = evaluation_plan(target)
        tag = evaluated_tag(conds, episodes)
        if tags.get(tag):
            continue
        episode_rows, summary_rows = evaluate_agents(
            target.agents, conds, episodes, target.env_params, target.env_name
        )
        record_evaluation(target, episode_rows, summary_rows, [])
        tracker.set_tag(run_id, tag, "1")
        tags[tag] = "1"  # a plan listed twice is made once
        made += 1
    return made


def evaluated_tag(conds: list[Any], episodes: int) -> str:
    """The tag marking a run evaluated in ``conds`` on ``episodes`` held-out scenarios each
    (the scenarios follow from the condition and the count)."""
    plan = repr((sorted(c.key for c in conds), episodes)).encode()
    return f"navbench.evaluated.{hashlib.blake2s(plan, digest_size=8).hexdigest()}"
