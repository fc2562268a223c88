"""Where an evaluation's results go in MLflow: its statistics as metrics of each seed's run
(``eval/<condition>/<statistic>``), its CSV files as artifacts of the training run (or of a
baseline's own run) in a folder of their own."""

from __future__ import annotations

import contextlib
import tempfile
import time
import uuid
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from navbench.evaluation.targets import EvaluationTarget
from navbench.evaluation.world_label import EVAL_ENV_TAG, world_label

#: A seed run's tag prefix (then the condition's key): the largest episode count of the
#: earlier evaluations of that condition which a smaller one replaced (the report says so).
EARLIER_EPISODES_TAG = "navbench.earlier_episodes/"


def log_evaluation(
    target: EvaluationTarget,
    summary_rows: list[dict[str, Any]],
    files: list[Path],
) -> None:
    """Log evaluation metrics to each seed's run (``eval/<condition>/<statistic>``) and the
    CSV files to the parent run (``evaluation/<UTC time>/``)."""
    if target.tracker is None or target.parent_run_id is None:
        return
    from navbench.evaluation.conditions import Condition
    from navbench.evaluation.map_identity import played_maps, played_tags
    from navbench.evaluation.metrics import logged_columns

    stats = logged_columns()
    world = world_label(target.env_name, target.env_params)
    for run_id in {row["run_id"] for row in summary_rows if row["run_id"] is not None}:
        target.tracker.set_tag(run_id, EVAL_ENV_TAG, world)
    played = played_maps(target.env_params, {Condition.of_row(r) for r in summary_rows})
    for key, value in played_tags(played).items():
        target.tracker.set_tag(target.parent_run_id, key, value)
    _mark_replaced(
        target, [(r["run_id"], Condition.of_row(r), r["episodes"]) for r in summary_rows]
    )
    for row in summary_rows:
        if row["run_id"] is None:
            continue
        cond = Condition.of_row(row)
        metrics = [
            (cond.metric(name), float(row[name]), 0)
            for name in stats
            if row[name] == row[name]  # skip NaN (no successful episode)
        ]
        target.tracker.log_metrics(row["run_id"], metrics)
    label = evaluation_folder(time.time())
    for file in files:
        target.tracker.log_artifact(target.parent_run_id, file, label)


def warn_if_replacing(target: EvaluationTarget, conds: Sequence[Any], episodes: int) -> None:
    """Warn, before an evaluation of ``episodes`` a seed plays ``conds``, where it will replace
    a larger earlier evaluation of a training run's seeds in reports (a quick check that
    would replace a long evaluation: Ctrl-C keeps it)."""
    if target.tracker is None:
        return
    plays = [(a.run_id, c, episodes) for a in target.agents for c in conds if a.run_id]
    replaced: dict[str, tuple[str, int, int]] = {}  # by condition: the largest it replaces
    for (_, key), (label, now, largest) in _replacements(target, plays).items():
        replaced[key] = (label, now, max(largest, replaced.get(key, (label, now, 0))[2]))
    if replaced:
        lines = [
            f"{label}: {now} episode{'s' * (now != 1)} a seed will replace the earlier"
            f" {before} in reports"
            for label, now, before in replaced.values()
        ]
        worst = max(before for _, _, before in replaced.values())
        warnings.warn(
            f"{'; '.join(lines)} (a report uses each condition's newest evaluation; Ctrl-C"
            f" keeps the earlier, --episodes {worst} keeps rows comparable)",
            UserWarning,
            stacklevel=2,
        )


def _mark_replaced(target: EvaluationTarget, plays: list[tuple[Any, Any, Any]]) -> None:
    """Tag each seed run whose condition this evaluation plays with fewer episodes than the
    run's earlier evaluation of it (:data:`EARLIER_EPISODES_TAG`, then the condition as the
    report merges it: a fault at probability 0 is none; the largest earlier count), before
    the new metrics replace the old; ``plays`` are ``(run id, condition, episodes)``."""
    assert target.tracker is not None
    for (run_id, key), (_, _, largest) in _replacements(target, plays).items():
        target.tracker.set_tag(run_id, EARLIER_EPISODES_TAG + key, str(largest))


def _replacements(
    target: EvaluationTarget, plays: list[tuple[Any, Any, Any]]
) -> dict[tuple[str, str], tuple[str, int, int]]:
    """Where ``plays`` (``(run id, condition, episodes)``; a None run id: none) evaluate a
    seed run's condition with fewer episodes than its earlier evaluations: by ``(run id,
    condition key)``, ``(label, episodes now, largest earlier)`` (the run's tag of an even
    earlier one included)."""
    from navbench.evaluation.conditions import evaluation_metrics

    assert target.tracker is not None
    runs: dict[str, tuple[Any, dict[Any, float]]] = {}  # id -> run, episodes logged
    found: dict[tuple[str, str], tuple[str, int, int]] = {}
    for run_id, cond, episodes in plays:
        if run_id is None:
            continue
        if run_id not in runs:
            run = target.tracker.get_run(run_id)
            logged = evaluation_metrics(run.data.metrics).items()
            runs[run_id] = run, {c: s.get("episodes", 0.0) for c, s in logged}
        run, logged_episodes = runs[run_id]
        same, now = cond.normalised(), int(episodes)
        before = max((n for c, n in logged_episodes.items() if c.normalised() == same), default=0)
        if before <= now:
            continue
        largest = max(
            int(before), int(float(run.data.tags.get(EARLIER_EPISODES_TAG + same.key, 0)))
        )
        found[(run_id, same.key)] = (same.label, now, largest)
    return found


def evaluation_folder(now: float) -> str:
    """The artifact folder of an evaluation made at ``now`` (Unix seconds): its UTC time to
    the millisecond (names sort oldest first) and a random tag, so two evaluations of one run
    in the same second keep their own files."""
    stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime(now))
    return f"evaluation/{stamp}.{int(now * 1000) % 1000:03d}Z-{uuid.uuid4().hex[:6]}"


def record_evaluation(
    target: EvaluationTarget,
    episode_rows: list[dict[str, Any]],
    summary_rows: list[dict[str, Any]],
    files: list[Path],
) -> None:
    """Log an evaluation to MLflow (:func:`log_evaluation`; the CSVs are written to a
    temporary folder when ``files`` is empty) and finish a baseline's own run."""
    from navbench.evaluation.conditions import write_csvs

    if target.tracker is None or target.parent_run_id is None:
        return
    with tempfile.TemporaryDirectory() as tmp:
        logged = files or write_csvs(Path(tmp), episode_rows, summary_rows)
        log_evaluation(target, summary_rows, logged)
    if target.own_run:
        target.tracker.set_status(target.parent_run_id, "FINISHED")


@contextlib.contextmanager
def discarded_if_unfinished(target: EvaluationTarget) -> Iterator[None]:
    """Around an evaluation: where it raises (Ctrl-C, an error), a baseline's or outside
    agent's own run, made for its results and holding none yet, is deleted, so no empty
    RUNNING run is left behind (a training run is only logged to at the end: untouched)."""
    try:
        yield
    except BaseException:
        if target.own_run and target.tracker is not None and target.parent_run_id is not None:
            with contextlib.suppress(Exception):  # the error that stopped it is the one to see
                target.tracker.delete_run(target.parent_run_id)
        raise
