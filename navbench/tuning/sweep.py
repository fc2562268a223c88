"""``navbench sweep``: optuna tunes a RunSpec; every trial is a navbench training run.

A sweep file names the base spec, the search space over any spec field, the objective (the
validation success rate averaged over the trial's seeds, trained as one population), the
per-trial budget, the sampler (TPE, seeded) and the pruner (median; intermediate values are the
periodic validations, so poor trials stop early). The study lives in an optuna RDB storage
(default: ``sqlite:///<out>/optuna.db``) that several worker processes -- or machines, given a
shared ``--storage postgresql://...`` -- share. Re-running the same command continues the
study: finished trials (complete or pruned) are kept and counted, and only the rest is run;
trials of a killed worker are failed by optuna's heartbeat and do not count.

MLflow: one study run (kind ``sweep``) per study; each trial's training run is its child (tags
``navbench.trial``, ``navbench.trial_state``), the seeds' runs are the trial's children.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from navbench.atomic import atomic_write_text
from navbench.spec import (
    RunSpec,
    SpecError,
    apply_overrides,
    build_spec,
    format_validation_error,
    read_spec_file,
)

HEARTBEAT_S = 30
GRACE_S = 120


class Param(BaseModel):
    """One dimension of the search space."""

    model_config = ConfigDict(extra="forbid")
    type: Literal["float", "int", "categorical"]
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: list[Any] | None = None

    @model_validator(mode="after")
    def _complete(self) -> Param:
        if self.type == "categorical":
            if not self.choices:
                raise ValueError("a categorical parameter needs choices")
        elif self.low is None or self.high is None or not self.low <= self.high:
            raise ValueError(f"a {self.type} parameter needs low <= high")
        elif self.log and self.low <= 0:
            raise ValueError("a log-scaled parameter needs low > 0")
        return self

    def values(self) -> list[Any]:
        """The extreme values (used to check that the spec accepts the range)."""
        if self.type == "categorical":
            return list(self.choices or [])
        cast = int if self.type == "int" else float
        return [cast(self.low), cast(self.high)]


class SweepSpec(BaseModel):
    """A sweep: base spec, search space, budget, sampler and pruner."""

    model_config = ConfigDict(extra="forbid")
    base: Annotated[str | None, Field(description="base spec file (relative to the sweep file)")]
    set: Annotated[dict[str, Any], Field(description="overrides of the base (field: value)")] = {}
    space: Annotated[dict[str, Param], Field(min_length=1, description="field -> distribution")]
    episodes: Annotated[int | None, Field(ge=1, description="training episodes per trial")] = None
    direction: Literal["maximize", "minimize"] = "maximize"
    study: Annotated[str, Field(min_length=1, description="optuna study name")] = "navbench-sweep"
    sampler_seed: Annotated[int, Field(description="seed of the TPE sampler")] = 0
    n_startup_trials: Annotated[int, Field(ge=0, description="trials before TPE and pruning")] = 5
    prune: Annotated[bool, Field(description="median pruning on the validation curve")] = True


def load_sweep(
    path: str | Path, study: str | None = None, episodes: int | None = None
) -> tuple[SweepSpec, RunSpec]:
    """The sweep in ``path`` (``study`` and ``episodes`` override the file's) and its base
    spec; every search dimension is checked against the spec (both ends of each range must
    validate). Raises :class:`SpecError`."""
    raw = read_spec_file(path)
    if study is not None:
        raw["study"] = study
    if episodes is not None:
        raw["episodes"] = episodes
    try:
        sweep = SweepSpec.model_validate(raw)
    except ValidationError as error:
        raise SpecError([f"sweep.{line}" for line in format_validation_error(error)]) from None
    base_data: dict[str, Any] = {}
    if sweep.base is not None:
        base_path = (
            (Path(path).parent / sweep.base)
            if not Path(sweep.base).is_absolute()
            else (Path(sweep.base))
        )
        base_data = read_spec_file(base_path)
    overrides = [(k.split("."), v) for k, v in sweep.set.items()]
    if sweep.episodes is not None:
        overrides.append((["train", "episodes"], sweep.episodes))
    base_data = apply_overrides(base_data, overrides)
    base = build_spec(base_data)
    for name, param in sweep.space.items():
        for value in param.values():
            try:
                build_spec(apply_overrides(base_data, [(name.split("."), value)]))
            except SpecError as error:
                raise SpecError([f"sweep.space.{name}: {line}" for line in error.lines]) from None
    return sweep, base


def trial_spec(base: RunSpec, values: Mapping[str, Any], run_name: str) -> RunSpec:
    """``base`` with the sampled ``values`` (``{"algo.actor_lr": 3e-4, ...}``) applied."""
    data = base.model_dump(mode="json")
    overrides = [(k.split("."), v) for k, v in values.items()]
    overrides.append((["tracking", "run_name"], run_name))
    return build_spec(apply_overrides(data, overrides))


def default_storage(out: Path) -> str:
    """The local study storage: ``sqlite:///<abs out>/optuna.db``."""
    return f"sqlite:///{(out / 'optuna.db').resolve()}"


def _storage(url: str) -> Any:
    import optuna

    return optuna.storages.RDBStorage(url, heartbeat_interval=HEARTBEAT_S, grace_period=GRACE_S)


def _quiet_optuna() -> None:
    import warnings

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)


def create_study(sweep: SweepSpec, storage_url: str, sampler_seed: int | None = None) -> Any:
    """Create (or open) the study; done once before any worker starts. Each worker opens it
    with a sampler seed of its own (``sampler_seed``), so workers never propose the same
    parameters."""
    import optuna

    _quiet_optuna()
    seed = sweep.sampler_seed if sampler_seed is None else sampler_seed
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=sweep.n_startup_trials)
    pruner = (
        optuna.pruners.MedianPruner(n_startup_trials=sweep.n_startup_trials, n_warmup_steps=0)
        if sweep.prune
        else optuna.pruners.NopPruner()
    )
    return optuna.create_study(
        study_name=sweep.study,
        storage=_storage(storage_url),
        direction=sweep.direction,
        sampler=sampler,
        pruner=pruner,
        load_if_exists=True,
    )


def finished_trials(study: Any) -> int:
    """Trials that count toward the budget: complete or pruned."""
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))


def study_run(tracker: Any, experiment_id: str, sweep: SweepSpec, storage_url: str) -> str:
    """The MLflow run of the study (created on the first call, found on the next ones)."""
    from navbench.tracking import KIND_TAG

    found = tracker.client.search_runs(
        [experiment_id],
        filter_string=f"tags.`{KIND_TAG}` = 'sweep' and tags.`navbench.study` = '{sweep.study}'",
        max_results=1,
    )
    if found:
        return found[0].info.run_id
    params = {f"space.{k}": v.model_dump_json() for k, v in sweep.space.items()}
    params["storage"] = storage_url
    return tracker.start_run(
        experiment_id,
        f"sweep-{sweep.study}",
        {KIND_TAG: "sweep", "navbench.study": sweep.study},
        params,
    )


class _Pruning:
    """Reports the seeds' mean validation success at each validation point to optuna (and to
    the trial's MLflow run as ``intermediate_value``); raises the stop flag when pruned."""

    def __init__(self, trial: Any, seeds: int, tracker: Any) -> None:
        self.trial = trial
        self.seeds = seeds
        self.tracker = tracker
        self.run_id = ""
        self.rates: dict[int, list[float]] = {}
        self.pruned = False

    def started(self, spec: Any, parent_id: str, episodes_done: list[int]) -> None:
        self.run_id = parent_id
        self.trial.set_user_attr("mlflow_run_id", parent_id)

    def progressed(self, agent: int, episodes: int, success: float, ret: float, sps: float) -> None:
        pass

    def checkpointed(self, path: Path) -> None:
        pass

    def validated(self, agent: int, episode: int, success_rate: float) -> None:
        rates = self.rates.setdefault(episode, [])
        rates.append(success_rate)
        if len(rates) == self.seeds:
            mean = sum(rates) / len(rates)
            self.trial.report(mean, step=episode)
            self.tracker.log_metrics(self.run_id, [("intermediate_value", mean, episode)])
            if self.trial.should_prune():
                self.pruned = True


def run_worker(
    sweep_path: str,
    storage_url: str,
    trials: int,
    out: str,
    tracking_uri: str | None,
    experiment: str | None,
    sampler_seed: int,
    study_name: str | None = None,
    episodes: int | None = None,
) -> None:
    """One worker: run ``trials`` trials of the study (a process of ``--workers``)."""
    import optuna

    from navbench.tracking import Tracker
    from navbench.training.run import train

    _quiet_optuna()
    sweep, base = load_sweep(sweep_path, study_name, episodes)
    out_path = Path(out)
    base = base.model_copy(
        update={
            "tracking": base.tracking.model_copy(
                update={
                    "out": out_path,
                    "tracking_uri": tracking_uri,
                    "experiment": experiment or base.tracking.experiment,
                }
            )
        }
    )
    tracker = Tracker.connect(tracking_uri, out_path)
    experiment_id = tracker.experiment_id(base.tracking.experiment)
    parent = study_run(tracker, experiment_id, sweep, storage_url)
    study = create_study(sweep, storage_url, sampler_seed)

    def objective(trial: Any) -> float:
        values = {}
        for name, p in sweep.space.items():
            if p.type == "categorical":
                values[name] = trial.suggest_categorical(name, p.choices)
            elif p.type == "int":
                values[name] = trial.suggest_int(name, int(p.low), int(p.high), log=p.log)
            else:
                values[name] = trial.suggest_float(name, float(p.low), float(p.high), log=p.log)
        spec = trial_spec(base, values, f"trial-{trial.number}")
        pruning = _Pruning(trial, len(spec.train.seeds), tracker)
        outcome = train(
            spec,
            observer=pruning,
            should_stop=lambda: pruning.pruned,
            tracker=tracker,
            parent_run_id=parent,
            extra_tags={"navbench.trial": str(trial.number), "navbench.study": sweep.study},
        )
        run = outcome.parent_run_id
        if pruning.pruned:
            tracker.client.set_tag(run, "navbench.trial_state", "PRUNED")
            raise optuna.TrialPruned()
        final = [
            tracker.client.get_metric_history(child, "val_success_rate")
            for child in outcome.child_run_ids.values()
        ]
        value = sum(max(h, key=lambda m: m.step).value for h in final) / len(final)
        tracker.log_metrics(run, [("objective", value, trial.number)])
        tracker.client.set_tag(run, "navbench.trial_state", "COMPLETE")
        return value

    def mark_failed(study: Any, trial: Any) -> None:
        if trial.state.name == "FAIL" and "mlflow_run_id" in trial.user_attrs:
            with contextlib.suppress(Exception):
                tracker.client.set_tag(
                    trial.user_attrs["mlflow_run_id"], "navbench.trial_state", "FAIL"
                )

    study.optimize(objective, n_trials=trials, callbacks=[mark_failed], catch=(Exception,))


def run_sweep(
    sweep_path: str | Path,
    trials: int,
    workers: int = 1,
    storage: str | None = None,
    out: Path = Path("runs"),
    tracking_uri: str | None = None,
    experiment: str | None = None,
    study: str | None = None,
    episodes: int | None = None,
) -> Any:
    """Run the study in ``sweep_path`` (``study`` and ``episodes`` override the file's) until
    it holds ``trials`` finished trials, on ``workers`` processes; returns the study. Writes
    ``best.yaml`` (a spec ``navbench train`` accepts) and the trials table (``trials.md``,
    ``trials.csv``) under ``<out>/sweeps/<study>/``."""
    from navbench.tracking import Tracker

    sweep, base = load_sweep(sweep_path, study, episodes)
    url = storage or default_storage(out)
    out.mkdir(parents=True, exist_ok=True)
    optuna_study = create_study(sweep, url)
    # create the MLflow store, experiment and study run before any worker starts
    tracker = Tracker.connect(tracking_uri, out)
    study_run(tracker, tracker.experiment_id(experiment or base.tracking.experiment), sweep, url)
    remaining = max(0, trials - finished_trials(optuna_study))
    shares = [remaining // workers + (1 if i < remaining % workers else 0) for i in range(workers)]
    started = len(optuna_study.get_trials(deepcopy=False))  # a resumed study samples afresh
    args = [
        (
            str(sweep_path),
            url,
            n,
            str(out),
            tracking_uri,
            experiment,
            sweep.sampler_seed + 7919 * started + i,
            sweep.study,
            episodes,
        )
        for i, n in enumerate(shares)
        if n
    ]
    if len(args) == 1:
        run_worker(*args[0])
    elif args:
        context = multiprocessing.get_context("spawn")
        processes = [context.Process(target=run_worker, args=a) for a in args]
        for p in processes:
            p.start()
        for p in processes:
            p.join()
    optuna_study = create_study(sweep, url)
    write_results(optuna_study, sweep, base, out / "sweeps" / sweep.study)
    return optuna_study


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
                "state": t.state.name,
                "value": t.value,
                **{f"param.{k}": v for k, v in t.params.items()},
                "duration_s": duration,
                "mlflow_run_id": t.user_attrs.get("mlflow_run_id"),
            }
        )
    frame = pd.DataFrame(rows)
    files = [atomic_write_text(folder / "trials.csv", frame.to_csv(index=False))]
    files.append(atomic_write_text(folder / "trials.md", _markdown(frame)))
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if complete:
        best = study.best_trial
        spec = trial_spec(base, best.params, f"best-of-{sweep.study}")
        header = f"# best of study {sweep.study}: trial {best.number}, objective {best.value:.4f}\n"
        files.append(atomic_write_text(folder / "best.yaml", header + spec.to_yaml()))
    return files


def _markdown(frame: Any) -> str:
    columns = list(frame.columns)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, row in frame.iterrows():
        cells = []
        for c in columns:
            v = row[c]
            cells.append(
                f"{v:.4g}"
                if isinstance(v, float) and v == v
                else ("-" if v is None or v != v else str(v))
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
