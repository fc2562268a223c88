"""A study's files under ``<out>/sweeps/<study>/``: ``best.yaml`` (a spec ``navbench train``
accepts: what the best trial trained) and the trials table (``trials.csv``, ``trials.md``)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from navbench.atomic import atomic_write_text
from navbench.spec import RunSpec, build_spec
from navbench.tuning.grid_queue import STOOD_DOWN
from navbench.tuning.sweep_file import SweepSpec, trial_spec
from navbench.tuning.trial import STOPPED


def write_results(study: Any, sweep: SweepSpec, base: RunSpec, folder: Path) -> list[Path]:
    """``best.yaml`` (the base spec with the best parameters) and the trials table."""
    import pandas as pd
    from optuna.trial import TrialState

    rows = []
    for t in study.get_trials(deepcopy=False):
        duration = (
            (t.datetime_complete - t.datetime_start).total_seconds()
            if (t.datetime_complete and t.datetime_start)
            else math.nan
        )
        rows.append(
            {
                "trial": t.number,
                "state": _state(t),
                "value": t.value,
                "episodes": t.user_attrs.get("episodes"),  # its budget
                "trained": t.user_attrs.get("trained"),  # episodes a seed trained
                **{f"param.{k}": _shown(sweep, k, v) for k, v in t.params.items()},
                "duration_s": duration,
                "mlflow_run_id": t.user_attrs.get("mlflow_run_id"),
            }
        )
    frame = pd.DataFrame(rows)
    for column in ("episodes", "trained"):  # counts, some missing: 12345, not 1.234e+04
        frame[column] = frame[column].astype("Int64")
    files = [atomic_write_text(folder / "trials.csv", frame.to_csv(index=False))]
    files.append(atomic_write_text(folder / "trials.md", _markdown(frame)))
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if complete:
        best = study.best_trial
        if "spec" in best.user_attrs:  # exactly what the trial trained (its budget included)
            data = best.user_attrs["spec"]
            tracking = {**data["tracking"], "run_name": f"best-of-{sweep.study}"}
            spec = build_spec({**data, "tracking": tracking})
        else:  # trials of navbench before 0.2
            spec = trial_spec(base, best.params, f"best-of-{sweep.study}")
        header = f"# best of study {sweep.study}: trial {best.number}, objective {best.value:.4f}\n"
        tie = tie_note(study)
        header += f"# {tie}\n" if tie else ""
        files.append(atomic_write_text(folder / "best.yaml", header + spec.to_yaml()))
    return files


def _state(trial: Any) -> str:
    """A trial's state in the table: optuna's, or ``STOOD_DOWN`` (another trial did its grid
    point) or ``STOPPED`` (stopped when asked: optuna's FAIL, but no error)."""
    if STOOD_DOWN in trial.user_attrs:
        return "STOOD_DOWN"
    if trial.state.name == "FAIL" and trial.user_attrs.get(STOPPED):
        return "STOPPED"
    return str(trial.state.name)


def tie_note(study: Any) -> str:
    """One line when other finished trials of ``study`` scored the same as its best one (then
    ``best.yaml`` is the first of them, not a better setting; at zero nothing was learned),
    else ""."""
    from optuna.trial import TrialState

    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        return ""
    best = study.best_value
    tied = sum(t.value == best for t in complete)
    if tied < 2:
        return ""
    every = "every finished trial" if tied == len(complete) else f"{tied} finished trials"
    why = " (nothing learned: train longer with --episodes)" if best == 0 else ""
    return f"a tie: {every} scored {best:.4f}{why}; this is the first of them, not a better setting"


def _shown(sweep: SweepSpec, name: str, value: Any) -> Any:
    """A trial's parameter as the trials table shows it: a grid field's value, not its index."""
    if name in sweep.grid:
        chosen = sweep.grid[name][int(value)]
        return chosen if isinstance(chosen, (str, int, float, bool)) else json.dumps(chosen)
    return value


def _markdown(frame: Any) -> str:
    """The trials table as Markdown: floats to 4 significant digits, counts as integers, a
    missing value (None, NaN, pandas' NA) as ``-``."""
    import pandas as pd

    columns = list(frame.columns)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, row in frame.iterrows():
        cells = []
        for c in columns:
            v = row[c]
            missing = v is None or (pd.api.types.is_scalar(v) and bool(pd.isna(v)))
            cells.append("-" if missing else f"{v:.4g}" if isinstance(v, float) else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
