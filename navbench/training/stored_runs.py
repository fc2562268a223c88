"""The training runs a store holds, as ``--resume`` and ``evaluate`` find them: ``latest``
(``latest:<name>``), whether a stopped run can be resumed, where its checkpoint is, its seeds'
runs."""

from __future__ import annotations

import json
from pathlib import Path

from navbench.spec import DEFAULT_RUNS_DIR, RunSpec
from navbench.tracking import CHECKPOINTED_TAG, KIND_TAG, Tracker, TrackingError
from navbench.training.tracked_loop import CHECKPOINT_NAME, run_dir

#: The tag that marks a sweep's trial run (``latest`` leaves them out unless named).
TRIAL_TAG = "navbench.trial"


def children_by_agent(tracker: Tracker, run_id: str, experiment_id: str) -> dict[int, str]:
    """The seed runs of training run ``run_id``: agent index -> run id."""
    return {
        int(child.data.tags["agent"]): child.info.run_id
        for child in tracker.children(run_id, experiment_id)
    }


def can_resume(tracker: Tracker, run_id: str, out: Path) -> bool:
    """Whether :func:`open_resume` can continue training run ``run_id``: it has a checkpoint,
    or it stopped before its first one reached the store, with its spec and every seed's run
    made (it then trains again from the start)."""
    if has_checkpoint(tracker, run_id, out):
        return True
    run = tracker.get_run(run_id)
    if CHECKPOINTED_TAG in run.data.tags:  # its checkpoint is out of reach: not restartable
        return False
    if "spec.yaml" not in {a.path for a in tracker.list_artifacts(run_id)}:
        return False
    seeds = json.loads(run.data.params.get("train.seeds", "[]"))
    return len(children_by_agent(tracker, run_id, run.info.experiment_id)) == len(seeds)


def has_checkpoint(tracker: Tracker, run_id: str, out: Path) -> bool:
    """Whether training run ``run_id`` has a checkpoint to resume from, here (under ``out``)
    or in the tracking store."""
    from navbench.spec import TrackingSection

    spec_out = RunSpec().model_copy(update={"tracking": TrackingSection(out=out)})
    if (run_dir(spec_out, run_id) / CHECKPOINT_NAME).exists():
        return True
    stored = tracker.list_artifacts(run_id, "checkpoints")
    return any(Path(a.path).name == CHECKPOINT_NAME for a in stored)


def resolve_latest(
    tracker: Tracker, target: str, *, resumable: bool = False, out: Path = DEFAULT_RUNS_DIR
) -> str:
    """``target`` as a run id: ``latest`` is the newest training run of the store and
    ``latest:<run name>`` the newest of that name (:func:`latest_training_run`, finished ones
    or, with ``resumable``, ones that can be resumed); anything else is returned as it is."""
    if target == "latest":
        return latest_training_run(tracker, resumable=resumable, out=out)
    if target.startswith("latest:"):
        name = target.removeprefix("latest:")
        return latest_training_run(tracker, name, resumable=resumable, out=out)
    return target


def latest_training_run(
    tracker: Tracker,
    run_name: str | None = None,
    *,
    resumable: bool = False,
    out: Path = DEFAULT_RUNS_DIR,
) -> str:
    """The id of the most recently started finished training run in the store (of that
    ``run_name`` if given); with ``resumable``, of the most recently started one that can be
    resumed instead: stopped (not finished, not marked RUNNING: that one may be training now,
    and is resumed by its id), and with a checkpoint or complete enough to train again
    (:func:`can_resume`). A sweep's trials count only when named. Raises
    :class:`TrackingError` (one line) if there is none."""
    option = "--resume" if resumable else "TARGET"
    experiments = [e.experiment_id for e in tracker.experiments()]
    status = "!=" if resumable else "="
    query = f"tags.`{KIND_TAG}` = 'train' and attributes.status {status} 'FINISHED'"
    if run_name is not None:
        if "'" in run_name:
            raise TrackingError(f"{option}: a run name with a quote: {run_name}")
        query += f" and attributes.run_name = '{run_name}'"
    runs = tracker.search_runs(
        experiments, query, order_by=["attributes.start_time DESC"], max_results=200
    )
    # a sweep's trials are not what a user means by "latest" (name one to evaluate it)
    runs = [r for r in runs if run_name is not None or TRIAL_TAG not in r.data.tags]
    # a RUNNING run may be training now in another terminal: only named by its id
    stopped = [r for r in runs if not resumable or r.info.status != "RUNNING"]
    ids = (r.info.run_id for r in stopped)
    if resumable:
        ids = (run_id for run_id in ids if can_resume(tracker, run_id, out))
    found = next(ids, None)
    if found is None:
        which = "training run" if run_name is None else f"training run named {run_name!r}"
        if resumable:
            running = [r.info.run_id for r in runs if r.info.status == "RUNNING"]
            hint = (
                f"; run {running[0]} is marked RUNNING (training elsewhere, or killed with "
                "kill -9? resume it by its id)"
                if running
                else "; navbench train starts one"
            )
            raise TrackingError(
                f"{option}: no stopped {which} that can be resumed in the store (nothing to "
                f"resume{hint})"
            )
        meant = "" if run_name is None else _nearest_run_name(tracker, experiments, run_name)
        raise TrackingError(f"{option}: no finished {which} in the store yet{meant}")
    return found


def _nearest_run_name(tracker: Tracker, experiments: list[str], name: str) -> str:
    """``"; did you mean NAME?"`` for the finished training run whose name is nearest
    ``name`` (a typo in ``latest:NAME``), or ""."""
    from navbench.spec.keys import did_you_mean

    query = f"tags.`{KIND_TAG}` = 'train' and attributes.status = 'FINISHED'"
    runs = tracker.search_runs(experiments, query, max_results=1000)
    return did_you_mean(name, {r.info.run_name for r in runs if r.info.run_name})
