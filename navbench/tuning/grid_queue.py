"""A campaign's queue: which grid point a worker takes next, by optuna's queue of trials.

A point is *open* when it has no complete trial and none running or queued. Before each trial
a worker queues the open point to take next -- first a point whose training was stopped (a
killed worker's trial, failed by optuna's heartbeat after ``dead_worker_s``, or one stopped on
purpose: its checkpoint resumes), then a point never started, then a point whose training
crashed, fewest crashes first (a point that always crashes does not hold up the rest) -- and
stops when none is open. Points are queued one at a time, so the order is decided when a
worker is free, not when the campaign starts.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import time
import warnings
from collections import Counter
from collections.abc import Callable
from typing import Any

from navbench.tuning.stopping import STOP, TrialStoppedError

#: The user attribute naming a trial's grid point (the indices of its values, as JSON).
POINT = "grid_point"
#: The user attribute of a trial that stood down for an earlier trial of its point.
STOOD_DOWN = "stood_down_for"
#: The user attribute of a trial whose training raised an error (not stopped, not killed).
CRASHED = "crashed"
#: Seconds between two looks at a grid point's trial running elsewhere.
WAIT_S = 5.0


def point_key(trial: Any, sweep: Any) -> str | None:
    """The grid point of any trial of the campaign, as JSON indices in grid order: the one it
    claimed, else the one it was queued with, else its parameters; None before it has one."""
    if POINT in trial.user_attrs:
        return str(trial.user_attrs[POINT])
    for values in (trial.system_attrs.get("fixed_params", {}), trial.params):
        if set(sweep.grid) <= set(values):
            return json.dumps([int(values[name]) for name in sweep.grid])
    return None


def marking_crashes(objective: Callable[[Any], float]) -> Callable[[Any], float]:
    """``objective`` that marks its trial :data:`CRASHED` when the training raised an error
    (not when it was pruned or stopped), so a campaign retries that point after the others."""
    import optuna

    def marked(trial: Any) -> float:
        try:
            return objective(trial)
        except (optuna.TrialPruned, TrialStoppedError):
            raise
        except Exception:
            with contextlib.suppress(Exception):  # the error itself is what optuna records
                trial.set_user_attr(CRASHED, True)
            raise

    return marked


def grid_points(sweep: Any) -> list[dict[str, int]]:
    """Every grid point, as the indices of its values, in the grid's order."""
    names = list(sweep.grid)
    ranges = [range(len(sweep.grid[name])) for name in names]
    return [dict(zip(names, indices, strict=True)) for indices in itertools.product(*ranges)]


def done_points(study: Any) -> set[str]:
    """The grid points with a complete or pruned trial."""
    from optuna.trial import TrialState

    states = (TrialState.COMPLETE, TrialState.PRUNED)
    return {
        t.user_attrs[POINT]
        for t in study.get_trials(deepcopy=False, states=states)
        if POINT in t.user_attrs and STOOD_DOWN not in t.user_attrs
    }


def fail_dead_trials(study: Any) -> None:
    """Fail the running trials whose worker is gone (no heartbeat for ``dead_worker_s``)."""
    from optuna.exceptions import ExperimentalWarning
    from optuna.storages import fail_stale_trials

    with warnings.catch_warnings():  # experimental in optuna 5, stable in behaviour
        warnings.simplefilter("ignore", ExperimentalWarning)
        fail_stale_trials(study)


def open_points(study: Any, sweep: Any) -> list[dict[str, int]]:
    """The open grid points in the order workers take them: stopped ones, then never started,
    then crashed ones by their number of crashes (each group in grid order); dead workers'
    trials are failed first."""
    from optuna.trial import TrialState

    fail_dead_trials(study)
    trials = study.get_trials(deepcopy=False)
    taken = done_points(study) | {
        point_key(t, sweep) for t in trials if t.state in (TrialState.RUNNING, TrialState.WAITING)
    }
    failed = [t for t in trials if t.state == TrialState.FAIL]
    stopped = {point_key(t, sweep) for t in failed if CRASHED not in t.user_attrs}
    crashes = Counter(point_key(t, sweep) for t in failed if CRASHED in t.user_attrs)

    def rank(point: dict[str, int]) -> tuple[int, int]:
        key = json.dumps(list(point.values()))
        return (0 if key in stopped else 1 if key not in crashes else 2, crashes[key])

    points = [p for p in grid_points(sweep) if json.dumps(list(p.values())) not in taken]
    return sorted(points, key=rank)  # stable: grid order within a rank


def queue_next_point(study: Any, sweep: Any) -> bool:
    """Whether a queued trial waits for a worker, queueing the first open point if none does."""
    from optuna.trial import TrialState

    if study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        return True
    points = open_points(study, sweep)
    if points:
        study.enqueue_trial(points[0])
    return bool(points)


def wait_for_points_elsewhere(study: Any, sweep: Any, say: Any) -> None:
    """Return once every grid point is done, or one is open or queued (its trial elsewhere
    failed), or none runs: points running in another command (another machine) are waited
    for here, and taken over if their worker dies."""
    from optuna.trial import TrialState

    told = False
    while not STOP.is_set():
        left = sweep.grid_size - len(done_points(study))
        running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
        if left == 0 or not running or queue_next_point(study, sweep):
            return
        if not told:
            say(f"waiting for {left} grid point(s) running elsewhere")
            told = True
        time.sleep(WAIT_S)
