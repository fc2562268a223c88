"""``navbench sweep``: optuna tunes a RunSpec; every trial is a navbench training run.

A sweep file names the base spec, the search space over any spec field, the objective (the
validation success rate averaged over the trial's seeds, trained as one population), the
per-trial budget, the sampler (TPE, seeded) and the pruner (median or Hyperband, see
:mod:`navbench.tuning.pruning`; intermediate values are the periodic validations, so poor
trials stop early). The study lives in an optuna RDB storage
(default: ``sqlite:///<out>/optuna.db``) that several worker processes -- or machines, given a
shared ``--storage postgresql+psycopg://...`` -- share. Re-running the same command continues the
study: finished trials (complete or pruned) are kept and counted, and only the rest is run;
trials of a killed worker are failed by optuna's heartbeat and do not count.

MLflow: one study run (kind ``sweep``) per study; each trial's training run is its child (tags
``navbench.trial``, ``navbench.trial_state``), the seeds' runs are the trial's children.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from pathlib import Path
from typing import Any

from navbench.interrupts import held_interrupt
from navbench.redaction import mask_uri
from navbench.spec import RunSpec
from navbench.tuning.campaign import grid_sampler
from navbench.tuning.grid_queue import (
    STOOD_DOWN,
    done_points,
    marking_crashes,
    queue_next_point,
    wait_for_points_elsewhere,
)
from navbench.tuning.pruning import make_pruner
from navbench.tuning.results import write_results
from navbench.tuning.stopping import STOP, pass_on_to, stop_when_asked
from navbench.tuning.sweep_file import SweepSpec, load_sweep
from navbench.tuning.trial import STOPPED, run_trial, say

__all__ = ["SweepSpec", "create_study", "default_storage", "load_sweep", "run_sweep"]

#: Passes in a row that may finish nothing before one command gives up on the work left (a
#: campaign's grid, or a search's missing trials). Passes that finish something go on.
ROUNDS = 3


def default_storage(out: Path) -> str:
    """The local study storage: ``sqlite:///<abs out>/optuna.db``."""
    return f"sqlite:///{(out / 'optuna.db').resolve()}"


def _storage(url: str, sweep: SweepSpec) -> Any:
    from navbench.tuning.storage import open_storage

    return open_storage(url, sweep.dead_worker_s)


def _quiet_optuna() -> None:
    import warnings

    import optuna

    from navbench.tuning.stopping import quiet_stops

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    quiet_stops()


def create_study(sweep: SweepSpec, storage_url: str, sampler_seed: int | None = None) -> Any:
    """Create (or open) the study; done once before any worker starts. Each worker opens it
    with a sampler seed of its own (``sampler_seed``), so workers never propose the same
    parameters."""
    import optuna

    _quiet_optuna()
    seed = sweep.sampler_seed if sampler_seed is None else sampler_seed
    if sweep.grid:  # one seed for every worker: grid ids must name the same points everywhere
        sampler = grid_sampler(sweep, sweep.sampler_seed)
    else:
        sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=sweep.n_startup_trials)
    pruner = make_pruner(sweep)
    return optuna.create_study(
        study_name=sweep.study,
        storage=_storage(storage_url, sweep),
        direction=sweep.direction,
        sampler=sampler,
        pruner=pruner,
        load_if_exists=True,
    )


def check_budget(sweep: SweepSpec, base: RunSpec, storage_url: str) -> None:
    """Refuse (``SpecError``, one line) to resume a study with another per-trial budget than
    its trials ran with: budgets would be mixed in one study (unless its space or grid varies
    ``train.episodes``: then each trial's budget is its own)."""
    import optuna

    from navbench.spec import SpecError

    if "train.episodes" in {*sweep.space, *(sweep.grid or {})}:
        return
    _quiet_optuna()
    if storage_url.startswith("sqlite:///") and not Path(storage_url[10:]).exists():
        return  # no store yet: nothing to resume (and nothing is created here)
    try:
        study = optuna.load_study(study_name=sweep.study, storage=_storage(storage_url, sweep))
    except KeyError:
        return  # a new study
    ran = {t.user_attrs.get("episodes") for t in study.get_trials(deepcopy=False)} - {None}
    if ran and ran != {base.train.episodes}:
        raise SpecError(
            [
                f"--episodes: study {sweep.study} ran its trials with {sorted(ran)} episodes; "
                f"{base.train.episodes} would mix budgets: give --study NEW_NAME, or the same "
                "budget"
            ]
        )


def finished_trials(study: Any) -> int:
    """Trials that count toward the budget: complete or pruned (not those that stood down for
    an earlier trial of their campaign grid point)."""
    from optuna.trial import TrialState

    states = (TrialState.COMPLETE, TrialState.PRUNED)
    return sum(
        STOOD_DOWN not in t.user_attrs for t in study.get_trials(deepcopy=False, states=states)
    )


def study_run(tracker: Any, experiment_id: str, sweep: SweepSpec, storage_url: str) -> str:
    """The MLflow run of the study (created on the first call, found on the next ones)."""
    from navbench.tracking import KIND_TAG

    query = f"tags.`{KIND_TAG}` = 'sweep' and tags.`navbench.study` = '{sweep.study}'"
    found = tracker.search_runs([experiment_id], query, max_results=1)
    if found:
        return found[0].info.run_id
    params = {f"space.{k}": v.model_dump_json() for k, v in sweep.space.items()}
    params["storage"] = str(mask_uri(storage_url))
    return tracker.start_run(
        experiment_id,
        f"sweep-{sweep.study}",
        {KIND_TAG: "sweep", "navbench.study": sweep.study},
        params,
    )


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
    metric_writer: bool = True,
) -> None:
    """One worker: run ``trials`` trials of the study (a process of ``--workers``); a campaign's
    worker stops sooner when no grid point is left open. Without ``metric_writer`` its
    trainings write their metrics in-process (workers that fill the cores)."""
    from navbench.tracking import Tracker
    from navbench.training.tracked_loop import WRITER_ENV

    if not metric_writer:
        os.environ[WRITER_ENV] = "0"

    _quiet_optuna()
    sweep, base = load_sweep(sweep_path, study_name, episodes)
    out_path = Path(out)
    experiment = experiment or base.tracking.experiment
    base = base.with_tracking(out=out_path, tracking_uri=tracking_uri, experiment=experiment)
    tracker = Tracker.connect(tracking_uri, out_path)
    experiment_id = tracker.experiment_id(base.tracking.experiment)
    parent = study_run(tracker, experiment_id, sweep, storage_url)
    study = create_study(sweep, storage_url, sampler_seed)

    @marking_crashes
    def objective(trial: Any) -> float:
        return run_trial(trial, sweep, base, tracker, parent)

    def mark_failed(study: Any, trial: Any) -> None:
        if trial.state.name == "FAIL" and "mlflow_run_id" in trial.user_attrs:
            state = "STOPPED" if trial.user_attrs.get(STOPPED) else "FAIL"  # asked, no error
            with contextlib.suppress(Exception):
                tracker.set_tag(trial.user_attrs["mlflow_run_id"], "navbench.trial_state", state)

    def stop_if_asked(study: Any, trial: Any) -> None:
        if STOP.is_set():
            study.stop()

    def take_next_point(study: Any, trial: Any) -> None:  # a campaign's work is its queue
        if sweep.grid and not STOP.is_set() and not queue_next_point(study, sweep):
            study.stop()

    if sweep.grid and not queue_next_point(study, sweep):
        return  # every open point is taken already
    with stop_when_asked():
        callbacks = [mark_failed, stop_if_asked, take_next_point]
        study.optimize(objective, n_trials=trials, callbacks=callbacks, catch=(Exception,))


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
    experiment_id = tracker.experiment_id(experiment or base.tracking.experiment)
    parent = study_run(tracker, experiment_id, sweep, url)
    worker_args = (sweep_path, url, out, tracking_uri, experiment, episodes)
    # from the RUNNING mark to the last status a Ctrl-C stops the trials, and then the run is
    # closed (a second Ctrl-C there stops at once: a server that does not answer, say)
    with stop_when_asked():  # between the workers' passes too (a wait for points elsewhere)
        tracker.set_status(parent, "RUNNING")  # a resumed study's run runs again
        remaining, stalled = unfinished(optuna_study, sweep, trials), 0
        while remaining > 0 and stalled < ROUNDS and not STOP.is_set():  # again for failures
            _run_workers(sweep, optuna_study, remaining, workers, *worker_args)
            if sweep.grid:
                wait_for_points_elsewhere(optuna_study, sweep, say)
            before, remaining = remaining, unfinished(optuna_study, sweep, trials)
            stalled = stalled + 1 if remaining >= before else 0
        stopped = STOP.is_set() and remaining > 0  # a stop as the last trial ended stops nothing
        if stopped:
            say(
                "sweep stopped: the same command resumes it from the grid points' checkpoints"
                if sweep.grid
                else "sweep stopped: the same command goes on with new trials (a search "
                "samples afresh; its stopped trials are not resumed)"
            )
    with held_interrupt(say, "writing the trials table and closing the study's run"):
        optuna_study = create_study(sweep, url)
        close_failed_runs(optuna_study, tracker, experiment_id)
        write_results(optuna_study, sweep, base, out / "sweeps" / sweep.study)
        # the study run is done for now (a re-run marks it RUNNING again): none stays RUNNING
        tracker.set_status(parent, "KILLED" if stopped else "FINISHED")
    return optuna_study


def unfinished(optuna_study: Any, sweep: SweepSpec, trials: int) -> int:
    """A campaign's grid points not done, or a search's finished trials missing out of
    ``trials`` (0 when the study holds its whole work)."""
    if sweep.grid:
        return sweep.grid_size - len(done_points(optuna_study))
    return max(0, trials - finished_trials(optuna_study))


def worker_shares(sweep: SweepSpec, remaining: int, workers: int) -> list[int]:
    """How many trials each worker asks for. A search splits its budget evenly. A campaign's
    every worker may take every remaining point: points differ in length, and a worker that
    ran out of its share would leave its core idle while points remain (a worker stops when no
    queued point is left; the command then waits for points running elsewhere)."""
    if sweep.grid:
        return [remaining] * workers
    return [remaining // workers + (1 if i < remaining % workers else 0) for i in range(workers)]


def _run_workers(
    sweep: SweepSpec,
    optuna_study: Any,
    remaining: int,
    workers: int,
    sweep_path: str | Path,
    url: str,
    out: Path,
    tracking_uri: str | None,
    experiment: str | None,
    episodes: int | None,
) -> None:
    """Run ``remaining`` trials shared by ``workers`` processes (one: in this process)."""
    shares = worker_shares(sweep, remaining, workers)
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
        from navbench.training.threads import usable_cores

        writer = len(args) < usable_cores()  # a writer process each only with a core spare
        context = multiprocessing.get_context("spawn")
        processes = [context.Process(target=run_worker, args=(*a, writer)) for a in args]
        for p in processes:
            p.start()
        with pass_on_to(processes, say):
            for p in processes:
                p.join()


def close_failed_runs(study: Any, tracker: Any, experiment_id: str) -> list[str]:
    """Mark the MLflow runs of failed trials that still say RUNNING (their worker died: optuna
    failed the trial after its heartbeat stopped) as FAILED, tagged ``navbench.trial_state``
    FAIL, with their seeds' runs; returns their ids. A trial killed before it recorded its
    run's id is found by its tags."""
    from optuna.trial import TrialState

    closed = []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.FAIL,)):
        query = (
            f"tags.`navbench.study` = '{study.study_name}' "
            f"and tags.`navbench.trial` = '{trial.number}' and attributes.status = 'RUNNING'"
        )
        for run in tracker.search_runs([experiment_id], query):
            run_id = run.info.run_id
            tracker.set_tag(run_id, "navbench.trial_state", "FAIL")
            for child in tracker.children(run_id, experiment_id):
                tracker.set_status(child.info.run_id, "FAILED")
            tracker.set_status(run_id, "FAILED")
            closed.append(run_id)
    return closed
