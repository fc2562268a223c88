"""One optuna trial: a navbench training run of the sampled spec, pruned on its periodic
validations, whose objective is the final validation success rate averaged over its seeds."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from navbench.tracking import is_unreachable
from navbench.tuning.stopping import STOP, TrialStoppedError

#: A trial's user attribute: it was stopped when asked (a FAIL that is no error).
STOPPED = "stopped"


class TrialPruning:
    """Reports the seeds' mean validation success at each validation point to optuna (and to
    the trial's MLflow run as ``intermediate_value``); raises the stop flag when pruned."""

    def __init__(self, trial: Any, seeds: int, tracker: Any) -> None:
        self.trial = trial
        self.seeds = seeds
        self.tracker = tracker
        self.run_id = ""
        self.rates: dict[int, list[float]] = {}
        self.pruned = False
        #: ``intermediate_value`` rows a tracking server that was away has not taken yet
        self.unsent: list[tuple[str, float, int]] = []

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
            say(f"trial {self.trial.number} episode {episode}: validation success {mean:.2f}")
            self.unsent.append(("intermediate_value", mean, episode))
            self.send()
            if self.trial.should_prune():
                self.pruned = True

    def send(self) -> None:
        """Log the intermediate values MLflow does not have yet; a server that is away keeps
        them for the next validation or the trial's end (the training goes on, as its own
        metrics do)."""
        if not self.unsent or not self.tracker.answers():  # (the client's retries take minutes)
            return
        try:
            self.tracker.log_metrics(self.run_id, self.unsent)
        except Exception as error:
            if not is_unreachable(error):
                raise
            return
        self.unsent = []

    def should_stop(self) -> bool:
        """Whether the training should stop now: pruned, or the worker asked to stop."""
        return self.pruned or STOP.is_set()


def _trial_run_spec(trial: Any, sweep: Any, base: Any, values: dict[str, Any]) -> Any:
    """The spec trial ``trial`` trains (``base`` with the sampled ``values``), recorded on the
    trial (its episode budget, the spec itself) and announced."""
    from navbench.tuning.sweep_file import trial_spec

    # a campaign's runs are named as navbench train names them and grouped by configuration:
    # its seeds make one report row; a search's trials are numbered
    fields = dict(values)
    if sweep.grid and base.tracking.group is None and "tracking.group" not in values:
        fields["tracking.group"] = campaign_group(sweep.study, values)
    spec = trial_spec(base, fields, None if sweep.grid else f"trial-{trial.number}")
    trial.set_user_attr("episodes", spec.train.episodes)  # its budget, for the trials table
    trial.set_user_attr("spec", spec.model_dump(mode="json"))  # best.yaml is exactly this
    shown = ", ".join(
        f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in values.items()
    )
    say(f"trial {trial.number} started: {shown} ({spec.train.episodes} episodes)")
    return spec


def run_trial(trial: Any, sweep: Any, base: Any, tracker: Any, parent: str) -> float:
    """Train the spec ``trial`` samples from ``sweep``'s space over ``base`` as a child of the
    study run ``parent``; returns the objective (the seeds' mean final validation success).
    Raises ``optuna.TrialPruned`` when pruned; the run's ``navbench.trial_state`` tag says
    which."""
    import optuna

    from navbench.training.run import train
    from navbench.tuning.campaign import STOOD_DOWN, claim
    from navbench.tuning.sweep_file import suggest

    values = suggest(trial, sweep)
    if sweep.grid and not claim(trial, sweep, trial.study):
        say(
            f"trial {trial.number}: stood down for trial {trial.user_attrs[STOOD_DOWN]}, which"
            " did its grid point or is doing it"
        )
        raise optuna.TrialPruned()
    spec = _trial_run_spec(trial, sweep, base, values)
    pruning = TrialPruning(trial, len(spec.train.seeds), tracker)
    quiet_s = min(QUIET_S, sweep.dead_worker_s / 2)
    earlier = earlier_runs(trial, spec, tracker) if sweep.grid else []
    outcome = continue_run(earlier, trial, spec, tracker, pruning, quiet_s)
    if outcome is None:
        outcome = train(
            spec,
            observer=pruning,
            should_stop=pruning.should_stop,
            tracker=tracker,
            parent_run_id=parent,
            extra_tags={"navbench.trial": str(trial.number), "navbench.study": sweep.study},
        )
    run = outcome.parent_run_id
    pruning.send()  # the training waited for the server: what it missed goes now
    if outcome.episodes:  # for the trials table: what it trained, where it stopped early
        trial.set_user_attr("trained", min(outcome.episodes))
    if not outcome.finished and not pruning.pruned:
        if STOP.is_set():  # asked (else the tracking server's outage limit stopped it)
            trial.set_user_attr(STOPPED, True)
        again = (
            "at its checkpoint: the same command resumes it"
            if sweep.grid
            else "(a search samples afresh: the same command starts new trials)"
        )
        say(f"trial {trial.number}: stopped {again}")
        raise TrialStoppedError(f"trial {trial.number} stopped")
    if pruning.pruned:
        tracker.set_tag(run, "navbench.trial_state", "PRUNED")
        say(f"trial {trial.number} pruned at episode {max(pruning.rates, default=0)}")
        raise optuna.TrialPruned()
    final = [
        tracker.metric_history(child, "val_success_rate")
        for child in outcome.child_run_ids.values()
    ]
    value = sum(max(h, key=lambda m: m.step).value for h in final) / len(final)
    tracker.log_metrics(run, [("objective", value, trial.number)])
    evaluate_complete(trial.number, run, tracker, sweep.evaluations)
    tracker.set_tag(run, "navbench.trial_state", "COMPLETE")
    say(f"trial {trial.number} complete: objective {value:.3f}")
    return value


def evaluate_complete(number: int, run: str, tracker: Any, plans: list[Any]) -> None:
    """Make the evaluations ``plans`` of trial ``number``'s complete run (those not made
    before, :func:`~navbench.tuning.campaign.evaluate_trial`), saying so."""
    from navbench.tuning.campaign import evaluate_trial

    if plans:
        say(f"trial {number}: evaluating ({len(plans)} evaluations)")
        skipped = len(plans) - evaluate_trial(run, tracker, plans)
        if skipped:
            say(f"trial {number}: {skipped} of them had been made before; not made again")


def earlier_runs(trial: Any, spec: Any, tracker: Any) -> list[Any]:
    """The MLflow training runs that failed trials of this campaign trial's grid point left,
    trained from the same configuration, newest first. A worker that died (a stopped session,
    a killed machine) leaves its run with a checkpoint: the point goes on from there instead of
    starting over."""
    from optuna.trial import TrialState

    from navbench.tuning.campaign import POINT

    point = trial.user_attrs.get(POINT)
    wanted = configuration(spec.model_dump(mode="json"))
    failed = [
        t
        for t in trial.study.get_trials(deepcopy=False, states=(TrialState.FAIL,))
        if t.user_attrs.get(POINT) == point
        and "mlflow_run_id" in t.user_attrs
        and configuration(t.user_attrs.get("spec") or {}) == wanted
    ]
    newest = sorted(failed, key=lambda t: -t.number)
    return [tracker.get_run(t.user_attrs["mlflow_run_id"]) for t in newest]


def continue_run(
    runs: list[Any], trial: Any, spec: Any, tracker: Any, pruning: TrialPruning, quiet_s: float
) -> Any | None:
    """Take over one of ``runs`` (failed trials' runs of this grid point, newest first): a
    finished training is kept as it is (its trial failed later, e.g. while evaluating);
    otherwise the stopped run that got furthest (most episodes logged; the newest among equals)
    is resumed from its checkpoint (the same numbers as never stopping), and one without a
    checkpoint yet is marked FAILED and the next looked at. Returns the training's outcome, or
    None (train anew) when there is none or any of them still says RUNNING and logged in the
    last ``quiet_s`` seconds (its worker may live on: a database outage longer than the
    heartbeat fails live trials too; a run that stopped itself says KILLED)."""
    from navbench.training.run import children_by_agent, has_checkpoint, open_resume, resume
    from navbench.training.tracked_loop import TrainOutcome

    for run in runs:
        if run.info.status == "FINISHED":
            run_id = run.info.run_id
            take_over(run_id, trial, tracker)
            say(f"trial {trial.number}: run {run_id} of its grid point finished training; kept")
            children = children_by_agent(tracker, run_id, run.info.experiment_id)
            budget = [spec.train.episodes] * len(children)  # it trained them all
            return TrainOutcome(run_id, children, True, Path(), episodes=budget)
    logs = {run.info.run_id: episodes_logged(tracker, run) for run in runs}
    for run in runs:  # a run that stopped itself (KILLED) has no worker left
        if run.info.status == "RUNNING" and time.time() - logs[run.info.run_id][0] < quiet_s:
            say(f"trial {trial.number}: run {run.info.run_id} of its grid point is still logging")
            return None
    for run in sorted(runs, key=lambda r: -logs[r.info.run_id][1]):  # stable: newest first
        run_id = run.info.run_id
        if has_checkpoint(tracker, run_id, spec.tracking.out):
            stopped = open_resume(run_id, tracker.uri, spec.tracking.out)
            stopped = replace(stopped, spec=with_runtime_of(stopped.spec, spec))
            take_over(run_id, trial, tracker)
            say(
                f"trial {trial.number}: resuming run {run_id} of its grid point from its checkpoint"
            )
            return resume(stopped, observer=pruning, should_stop=pruning.should_stop)
        tracker.set_tag(run_id, "navbench.trial_state", "FAIL")
        tracker.set_status(run_id, "FAILED")
        say(f"trial {trial.number}: run {run_id} of its grid point had no checkpoint yet")
    return None


def episodes_logged(tracker: Any, run: Any) -> tuple[float, int]:
    """When (Unix seconds) a training run's first seed last logged an episode (its start if
    none has), and how many episodes it has logged."""
    from navbench.training.run import children_by_agent

    children = children_by_agent(tracker, run.info.run_id, run.info.experiment_id)
    stamps, count = [run.info.start_time], 0
    if children:
        history = tracker.metric_history(children[min(children)], "env_steps")
        stamps += [m.timestamp for m in history]
        count = len(history)
    return max(stamps) / 1000.0, count


def with_runtime_of(stopped: Any, campaign: Any) -> Any:
    """The spec ``stopped`` (a stopped run's) checkpointing as ``campaign`` (the campaign's
    spec of the grid point) now says: a campaign file's changed ``train.checkpoint_every``
    applies to the points it resumes as to the ones it starts (it changes no number)."""
    every = campaign.train.checkpoint_every
    train = stopped.train.model_copy(update={"checkpoint_every": every})
    return stopped.model_copy(update={"train": train})


def configuration(dump: dict[str, Any]) -> dict[str, Any]:
    """A spec (as JSON) without where and how fast it runs (store, threads, device): two
    trials of one grid point on different machines have the same configuration."""
    from navbench.spec import RUNTIME_FIELDS

    out = {section: dict(values) for section, values in dump.items() if isinstance(values, dict)}
    for section, field in (name.split(".") for name in RUNTIME_FIELDS):
        out.get(section, {}).pop(field, None)
    return out


def take_over(run_id: str, trial: Any, tracker: Any) -> None:
    """Make ``run_id`` the run of ``trial`` (in optuna and in the run's tags)."""
    tracker.set_tag(run_id, "navbench.trial", str(trial.number))
    trial.set_user_attr("mlflow_run_id", run_id)


def campaign_group(study: str, values: dict[str, Any]) -> str:
    """The report group of a campaign trial: its study and grid values apart from the seeds,
    e.g. ``paper-campaign: algo.name=td3`` (every seed of a configuration is one row)."""
    shown = [f"{k}={v}" for k, v in values.items() if k != "train.seeds"]
    return f"{study}: {', '.join(shown)}"


#: A failed trial's run that logged within this many seconds (at most half of dead_worker_s)
#: may still have its worker: a live worker's episodes are stamped every few seconds, while
#: a dead one's trial fails dead_worker_s after its last heartbeat (beats are at most 30 s
#: apart), so a dead worker's run has been silent for well over this.
QUIET_S = 30.0


def say(line: str) -> None:
    """One progress line of a sweep (workers are processes of their own: plain, flushed)."""
    print(line, flush=True)
