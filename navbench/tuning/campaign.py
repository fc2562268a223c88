"""Campaigns: a sweep whose ``grid:`` lists the runs to make, shared by any number of workers.

optuna's ``GridSampler`` hands every grid point out once; when all have started, it hands out
points still running elsewhere. A trial given such a point stands down at once while other
work waits (a queued point, or one never started), so its worker takes that instead; with
nothing else to do it waits for the earlier trial of its point (failing it first if its worker
is gone, as optuna's heartbeat says) and then either stands down -- the point is done -- or
trains it, if the earlier trial failed. A point whose trial failed is queued again by the next
worker that finishes a trial, or when the campaign is next started. So a finished grid point
is never trained twice, a killed worker's point is trained again, and no worker idles while a
point waits.
"""

from __future__ import annotations

import hashlib
import json
import time
import warnings
from typing import Any

from navbench.tuning.stopping import STOP, TrialStoppedError

#: Seconds between two looks at the trial of the same grid point that runs elsewhere.
WAIT_S = 5.0
#: The user attribute naming a trial's grid point (the indices of its values, as JSON).
POINT = "grid_point"
#: The user attribute of a trial that stood down for an earlier trial of its point.
STOOD_DOWN = "stood_down_for"


def grid_sampler(sweep: Any, seed: int) -> Any:
    """optuna's grid sampler over the indices of each grid field's values (its ``seed`` orders
    the grid: every worker of a campaign must use the same one)."""
    import optuna

    space = {name: list(range(len(values))) for name, values in sweep.grid.items()}
    return optuna.samplers.GridSampler(space, seed=seed)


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
            and t.user_attrs.get(POINT) == point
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
        if looked and work_waiting(study, sweep):  # other work for this worker: leave the point
            trial.set_user_attr(STOOD_DOWN, earlier[0].number)
            return False
        if looked:
            time.sleep(WAIT_S)
        requeue_failed(study, sweep)  # a killed worker's trial fails, after its heartbeat
        looked = True


def work_waiting(study: Any, sweep: Any) -> bool:
    """Whether a grid point waits for a worker: a queued trial, or a point no trial started."""
    from optuna.trial import TrialState

    started = set()
    for t in study.get_trials(deepcopy=False):
        if t.state == TrialState.WAITING:
            return True
        if set(sweep.grid) <= set(t.params):
            started.add(tuple(int(t.params[name]) for name in sweep.grid))
    return len(started) < sweep.grid_size


def done_points(study: Any) -> set[str]:
    """The grid points with a complete or pruned trial."""
    from optuna.trial import TrialState

    states = (TrialState.COMPLETE, TrialState.PRUNED)
    return {
        t.user_attrs[POINT]
        for t in study.get_trials(deepcopy=False, states=states)
        if POINT in t.user_attrs and STOOD_DOWN not in t.user_attrs
    }


def requeue_failed(study: Any, sweep: Any) -> int:
    """Queue again every grid point whose trials all failed and none of which is running or
    queued; returns how many were queued. A trial whose worker is gone (its heartbeat is
    older than ``dead_worker_s``) is failed first: a campaign started again after a stop
    queues the points its dead workers held, instead of leaving them to optuna's grid sampler,
    which counts every started point as visited and would hand out done points at random."""
    from optuna.exceptions import ExperimentalWarning
    from optuna.storages import fail_stale_trials
    from optuna.trial import TrialState

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)
        fail_stale_trials(study)
    trials = study.get_trials(deepcopy=False)
    pending = set()  # points running or queued
    for t in trials:
        if t.state == TrialState.RUNNING and POINT in t.user_attrs:
            pending.add(t.user_attrs[POINT])
        elif t.state == TrialState.WAITING:
            fixed = t.system_attrs.get("fixed_params", {})
            if set(sweep.grid) <= set(fixed):
                pending.add(json.dumps([int(fixed[name]) for name in sweep.grid]))
    done = done_points(study)
    failed = {
        t.user_attrs[POINT]: t
        for t in trials
        if t.state == TrialState.FAIL and POINT in t.user_attrs
    }
    queued = 0
    for point, trial in failed.items():
        if point not in done and point not in pending:
            study.enqueue_trial(dict(trial.params))
            queued += 1
    return queued


def evaluate_trial(run_id: str, tracker: Any, plans: list[Any] | None = None) -> int:
    """Evaluate a complete trial's policies with each of ``plans`` in turn (an ``EvalSection``,
    or ``None`` for its run's ``eval:`` section, the default) and log the results to its seeds'
    runs, as ``navbench evaluate RUN`` does once per plan; returns how many plans were run.
    A plan the run has a finished evaluation of (tag ``navbench.evaluated.<digest>``, set once
    its episodes are logged) is not run again: a trial that takes over a dead worker's
    finished run evaluates only what is missing."""
    from navbench.evaluation.conditions import evaluate_agents
    from navbench.evaluation.recording import record_evaluation
    from navbench.evaluation.targets import evaluation_plan, run_target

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
