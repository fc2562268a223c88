"""Campaigns: a grid of runs shared by workers, each point trained once, seeds in one row."""

import threading
import time
from pathlib import Path

import optuna
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.reporting.tables import collect
from navbench.spec import SpecError
from navbench.tracking import Tracker
from navbench.tuning import campaign, grid_queue
from navbench.tuning.sweep_file import load_sweep
from tests.tiny_specs import tiny_spec

BASE = tiny_spec(episodes=6, validate_every=3, validation_episodes=3, experiment="campaign")
BASE["eval"] = {"episodes": 4, "obstacles": [0, 3]}
CAMPAIGN = {
    "base": "base.yaml",
    "study": "grid",
    "evaluate": True,
    "grid": {"algo.name": ["td3", "ddpg"], "train.seeds": [[0], [1]]},
}


def _files(folder, data=None):
    (folder / "base.yaml").write_text(yaml.safe_dump(BASE))
    path = folder / "campaign.yaml"
    path.write_text(yaml.safe_dump(data or CAMPAIGN))
    return path


def test_two_workers_train_every_grid_point_once_and_the_report_merges_seeds(tmp_path):
    out = tmp_path / "runs"
    args = ["sweep", str(_files(tmp_path)), "--workers", "2", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "campaign: 4 grid points, no pruning" in result.output
    trials = pd.read_csv(out / "sweeps" / "grid" / "trials.csv")
    ran = trials[trials["state"] == "COMPLETE"]
    points = set(zip(ran["param.algo.name"], ran["param.train.seeds"], strict=True))
    assert len(ran) == 4 and points == {(a, s) for a in ("td3", "ddpg") for s in ("[0]", "[1]")}
    rows = collect(Tracker.connect(None, out, create=False), "campaign")
    seeds = {
        row.label: {r.seed for results in row.conditions.values() for r in results} for row in rows
    }
    assert seeds == {"td3-train": {"0", "1"}, "ddpg-train": {"0", "1"}}
    tracker = Tracker.connect(None, out, create=False)
    groups = {tracker.get_run(r).data.tags.get("navbench.group") for r in ran["mlflow_run_id"]}
    assert groups == {"grid: algo.name=td3", "grid: algo.name=ddpg"}  # its report rows
    again = CliRunner().invoke(app, args)  # the same command again: nothing left to run
    assert again.exit_code == 0, again.output
    assert len(pd.read_csv(out / "sweeps" / "grid" / "trials.csv")) == len(trials)


def test_more_failed_points_than_workers_are_all_trained_in_the_same_command(tmp_path, monkeypatch):
    """Every point's first training fails: the worker queues each failed point again and trains
    it, within its share of trials, and the command goes on while rounds make progress. (optuna's
    own grid sampler stopped a worker once every point had a finished trial, failed ones
    included: one point per round, five rounds here.)"""
    from navbench.training import run
    from navbench.tuning import sweep as sweeping

    real_rounds, rounds = sweeping._run_workers, []

    def counted_rounds(*args, **kwargs):
        rounds.append(1)
        return real_rounds(*args, **kwargs)

    monkeypatch.setattr(sweeping, "_run_workers", counted_rounds)

    real_train, calls = run.train, []

    def train_failing_first(*args, **kwargs):
        calls.append(1)
        if len(calls) <= 4:
            raise RuntimeError("injected: the machine went away")
        return real_train(*args, **kwargs)

    monkeypatch.setattr(run, "train", train_failing_first)
    out = tmp_path / "runs"
    data = {**CAMPAIGN, "evaluate": False}
    args = ["sweep", str(_files(tmp_path, data)), "--workers", "1", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    trials = pd.read_csv(out / "sweeps" / "grid" / "trials.csv")
    ran = trials[trials["state"] == "COMPLETE"]
    points = set(zip(ran["param.algo.name"], ran["param.train.seeds"], strict=True))
    assert list(trials["state"]).count("FAIL") == 4, trials
    assert len(ran) == 4 and points == {(a, s) for a in ("td3", "ddpg") for s in ("[0]", "[1]")}
    assert len(rounds) == 2  # four trials each: the four failures, then the four points


def _study(tmp_path, sweep):
    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    return optuna.create_study(
        study_name="unit", storage=storage, sampler=campaign.grid_sampler(sweep, 0)
    )


def _two_trials_at(study, sweep, point):
    """Two running trials of one grid point (as two workers would hold them)."""
    trials = []
    for _ in range(2):
        study.enqueue_trial(point)
        trials.append(study.ask())
    for trial in trials:
        for name in sweep.grid:
            trial.suggest_categorical(name, [0, 1])
    return trials


def test_a_point_done_elsewhere_is_not_trained_again(tmp_path):
    sweep, _ = load_sweep(_files(tmp_path))
    study = _study(tmp_path, sweep)
    first, second = _two_trials_at(study, sweep, {"algo.name": 0, "train.seeds": 1})
    assert campaign.claim(first, sweep, study)
    study.tell(first, 0.5)
    assert not campaign.claim(second, sweep, study)
    assert second.user_attrs[campaign.STOOD_DOWN] == first.number


def _finish_all_but(study, sweep, points):
    """Complete a trial of every grid point but ``points``."""
    for a in (0, 1):
        for s in (0, 1):
            if {"algo.name": a, "train.seeds": s} not in points:
                study.enqueue_trial({"algo.name": a, "train.seeds": s})
                trial = study.ask()
                for name in sweep.grid:
                    trial.suggest_categorical(name, [0, 1])
                assert campaign.claim(trial, sweep, study)
                study.tell(trial, 0.5)


def test_a_later_trial_waits_for_the_earlier_and_trains_when_it_failed(tmp_path, monkeypatch):
    monkeypatch.setattr(campaign, "WAIT_S", 0.05)
    sweep, _ = load_sweep(_files(tmp_path))
    study = _study(tmp_path, sweep)
    point = {"algo.name": 1, "train.seeds": 0}
    _finish_all_but(study, sweep, [point])  # no other work: the later trial waits
    earlier, later = _two_trials_at(study, sweep, point)
    assert campaign.claim(earlier, sweep, study)
    threading.Timer(0.3, lambda: study.tell(earlier, state=optuna.trial.TrialState.FAIL)).start()
    start = time.perf_counter()
    assert campaign.claim(later, sweep, study)  # waited, then the point was its own
    assert time.perf_counter() - start >= 0.25
    # a failed point with nobody on it is queued again, once
    study.tell(later, state=optuna.trial.TrialState.FAIL)
    assert grid_queue.queue_next_point(study, sweep) and grid_queue.queue_next_point(study, sweep)
    assert [t.system_attrs["fixed_params"] for t in _waiting(study)] == [point]


def _waiting(study):
    return study.get_trials(states=(optuna.trial.TrialState.WAITING,))


def test_a_worker_resumes_stopped_points_first_and_retries_crashed_ones_last(tmp_path):
    """The order open points are taken in: stopped work (its checkpoint resumes), then points
    never started, then crashed ones, fewest crashes first (one that always crashes does not
    hold up the rest)."""
    sweep, _ = load_sweep(_files(tmp_path))
    study = _study(tmp_path, sweep)
    crashed_twice, crashed_once = (
        {"algo.name": 0, "train.seeds": 0},
        {"algo.name": 0, "train.seeds": 1},
    )
    stopped, fresh = {"algo.name": 1, "train.seeds": 0}, {"algo.name": 1, "train.seeds": 1}
    for point, crashed in (
        (crashed_twice, True),
        (crashed_twice, True),
        (crashed_once, True),
        (stopped, False),
    ):
        study.enqueue_trial(point)
        trial = study.ask()
        for name in sweep.grid:
            trial.suggest_categorical(name, [0, 1])
        assert campaign.claim(trial, sweep, study)
        if crashed:
            trial.set_user_attr(grid_queue.CRASHED, True)
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
    assert grid_queue.open_points(study, sweep) == [stopped, fresh, crashed_once, crashed_twice]
    assert grid_queue.queue_next_point(study, sweep)
    assert [t.system_attrs["fixed_params"] for t in _waiting(study)] == [stopped]


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
def test_a_trial_whose_point_runs_elsewhere_leaves_it_for_a_dead_workers_point(tmp_path):
    """Seen in the ray-noise campaign: a worker drew a point another worker was training and
    waited an hour for it while a dead worker's point (its trial failed after its heartbeat)
    waited for the next round. Now the dead trial is failed, its point queued, and the trial
    stands down at once, so its worker takes the queued point next."""
    from navbench.tuning import sweep as sweeping

    campaign_file = _files(tmp_path, {**CAMPAIGN, "study": "busy", "dead_worker_s": 2})
    sweep, _ = load_sweep(campaign_file)
    study = sweeping.create_study(sweep, sweeping.default_storage(tmp_path))
    live_point, dead_point = {"algo.name": 0, "train.seeds": 0}, {"algo.name": 1, "train.seeds": 1}
    _finish_all_but(study, sweep, [live_point, dead_point])
    dead, live, later = [], [], []
    for point, held in ((dead_point, dead), (live_point, live), (live_point, later)):
        study.enqueue_trial(point)
        held.append(study.ask())
        for name in sweep.grid:
            held[0].suggest_categorical(name, [0, 1])
    assert campaign.claim(dead[0], sweep, study) and campaign.claim(live[0], sweep, study)
    study._storage.record_heartbeat(dead[0]._trial_id)
    time.sleep(3.5)  # the dead worker's beat is stale (the store counts whole seconds)
    study._storage.record_heartbeat(live[0]._trial_id)  # the live worker beats on
    start = time.perf_counter()
    assert not campaign.claim(later[0], sweep, study)
    assert time.perf_counter() - start < campaign.WAIT_S  # it did not wait for the live one
    assert later[0].user_attrs[campaign.STOOD_DOWN] == live[0].number
    assert study.trials[dead[0].number].state.name == "FAIL"
    assert [t.system_attrs["fixed_params"] for t in _waiting(study)] == [dead[0].params]


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
def test_a_worker_trains_a_dead_workers_point_and_leaves_a_live_one(tmp_path):
    """The incident of the ray-noise campaign: points done, one running on a live worker, one
    of a dead worker. A worker takes the dead worker's point, then stops (nothing queued)
    rather than waiting for the live one or drawing done points again."""
    from navbench.tuning import sweep as sweeping

    out = tmp_path / "runs"
    out.mkdir()
    data = {**CAMPAIGN, "study": "incident", "evaluate": False, "dead_worker_s": 2}
    campaign_file = _files(tmp_path, data)
    sweep, _ = load_sweep(campaign_file)
    url = sweeping.default_storage(out)
    study = sweeping.create_study(sweep, url)
    live_point, dead_point = {"algo.name": 0, "train.seeds": 0}, {"algo.name": 1, "train.seeds": 1}
    _finish_all_but(study, sweep, [live_point, dead_point])
    held = {}
    for name, point in (("dead", dead_point), ("live", live_point)):
        study.enqueue_trial(point)
        held[name] = study.ask()
        for field in sweep.grid:
            held[name].suggest_categorical(field, [0, 1])
        assert campaign.claim(held[name], sweep, study)
    study._storage.record_heartbeat(held["dead"]._trial_id)
    beating = threading.Event()

    def beat():  # the live worker
        while not beating.wait(0.5):
            study._storage.record_heartbeat(held["live"]._trial_id)

    threading.Thread(target=beat, daemon=True).start()
    try:
        time.sleep(3.5)  # the dead worker's beat is stale (the store counts whole seconds)
        sweeping.run_worker(str(campaign_file), url, 4, str(out), None, None, 0, "incident")
        study = optuna.load_study(study_name="incident", storage=url)
        assert study.trials[held["live"].number].state.name == "RUNNING"  # left alone
    finally:
        beating.set()
    assert study.trials[held["dead"].number].state.name == "FAIL"
    new = study.trials[held["live"].number + 1 :]
    assert [t.state.name for t in new] == ["COMPLETE"], new  # the dead point, no stand-downs
    assert campaign.point_key(new[0], sweep) == campaign.point_of(held["dead"], sweep)


def test_a_campaign_gives_a_grid_or_a_space_not_both(tmp_path):
    both = {**CAMPAIGN, "space": {"algo.actor_lr": {"type": "float", "low": 1e-4, "high": 1e-3}}}
    with pytest.raises(SpecError, match="exactly one of them"):
        load_sweep(_files(tmp_path, both))
    bad = {**CAMPAIGN, "grid": {"algo.name": ["td3", "ppo"]}}
    with pytest.raises(SpecError, match=r"sweep\.grid\.algo\.name"):
        load_sweep(_files(tmp_path, bad))


def test_the_paper_campaign_is_valid():
    from pathlib import Path

    sweep, base = load_sweep(Path(__file__).parents[2] / "examples/paper/campaign.yaml")
    assert sweep.grid_size == 9 and base.tracking.experiment == "paper-campaign"


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
def test_a_killed_workers_point_is_trained_once_by_another(tmp_path, monkeypatch):
    from navbench.tuning import sweep as sweeping

    monkeypatch.setattr(campaign, "WAIT_S", 0.2)
    # a stale heartbeat is a dead worker after 2 s
    campaign_file = _files(
        tmp_path, {**CAMPAIGN, "study": "killed", "evaluate": False, "dead_worker_s": 2}
    )
    out = tmp_path / "runs"
    out.mkdir()
    sweep, _ = load_sweep(campaign_file)
    study = sweeping.create_study(sweep, sweeping.default_storage(out))
    dead = study.ask()  # a worker took grid point 0, beat once and was killed
    for name in sweep.grid:
        dead.suggest_categorical(name, [0, 1])
    assert campaign.claim(dead, sweep, study)
    study._storage.record_heartbeat(dead._trial_id)
    result = CliRunner().invoke(app, ["sweep", str(campaign_file), "--out", str(out)])
    assert result.exit_code == 0, result.output
    study = optuna.load_study(study_name="killed", storage=sweeping.default_storage(out))
    complete = [t for t in study.trials if t.state.name == "COMPLETE"]
    assert len({t.user_attrs[campaign.POINT] for t in complete}) == len(complete) == 4
    assert study.trials[dead.number].state.name == "FAIL"
    assert [t.state.name for t in study.trials].count("FAIL") == 1  # only the dead worker's


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
def test_a_dead_workers_point_is_queued_again_when_the_campaign_restarts(tmp_path):
    """A campaign stopped with a trial running: on restart its point is queued again at once
    (seen: with every point started, the sampler handed a restarted worker a done point and
    the dead worker's point waited for the next round)."""
    from navbench.tuning import sweep as sweeping

    campaign_file = _files(tmp_path, {**CAMPAIGN, "study": "restart", "dead_worker_s": 2})
    sweep, _ = load_sweep(campaign_file)
    study = sweeping.create_study(sweep, sweeping.default_storage(tmp_path))
    dead = study.ask()
    for name in sweep.grid:
        dead.suggest_categorical(name, [0, 1])
    assert campaign.claim(dead, sweep, study)
    study._storage.record_heartbeat(dead._trial_id)
    time.sleep(3.5)  # no beat for longer than dead_worker_s (the store counts whole seconds)
    assert grid_queue.queue_next_point(study, sweep)
    assert study.trials[dead.number].state.name == "FAIL"
    # queued first (before the three points never started), and once
    assert grid_queue.queue_next_point(study, sweep)
    assert [t.system_attrs["fixed_params"] for t in _waiting(study)] == [dead.params]


def test_a_campaign_evaluates_with_each_of_its_evaluations_and_the_report_compares(tmp_path):
    out = tmp_path / "runs"
    data = {
        **CAMPAIGN,
        "grid": {"algo.name": ["td3", "ddpg"], "train.seeds": [[0, 1]]},
        "evaluate": [
            {"episodes": 4, "obstacles": [0, 3]},
            {"episodes": 3, "obstacles": [3], "fault": "runaway", "fault_probs": [0.2]},
        ],
    }
    args = ["sweep", str(_files(tmp_path, data)), "--workers", "1", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "evaluating (2 evaluations)" in result.output
    tracker = Tracker.connect(None, out, create=False)
    rows = collect(tracker, "campaign")
    expected = {(0, "none", 0.0, 0.0), (3, "none", 0.0, 0.0), (3, "runaway", 0.2, 0.0)}
    assert {row.label: set(row.conditions) for row in rows} == {
        "td3-train": expected,
        "ddpg-train": expected,
    }
    # both evaluations ran within a second or so: each keeps its own episodes artifact
    from navbench.reporting.outcomes import load_outcomes

    outcomes = {row.label: row for row in load_outcomes(tracker, rows)}
    assert set(outcomes["td3-train"].conditions) == expected
    assert {
        len(c) for c in outcomes["td3-train"].conditions[(3, "runaway", 0.2, 0.0)].values()
    } == {3}
    report = tmp_path / "report"
    pair = ["--compare", "td3-train:ddpg-train"]
    args = ["report", "--experiment", "campaign", "--out", str(report), "--runs", str(out)]
    made = CliRunner().invoke(app, [*args, *pair, "--no-figures"])
    assert made.exit_code == 0, made.output
    compared = pd.read_csv(report / "comparisons.csv")
    scopes = compared[compared["level"] == "scope"]
    assert list(scopes["scope"]) == ["clean", "runaway"]
    assert list(scopes["seeds_a"]) == [2, 2] and list(scopes["episodes"]) == [4, 3]
    tasks = compared[compared["level"] == "task"]  # the clean scope's two tasks, one by one
    assert list(tasks["tasks"]) == ["0 obst.", "3 obst."]
    assert "## Comparisons" in (report / "report.md").read_text()
    again = tmp_path / "again"  # the committed outcomes alone give the same comparisons
    args = ["report", "--outcomes", str(report / "outcomes.csv"), "--out", str(again)]
    redone = CliRunner().invoke(app, [*args, *pair, "--no-figures"])
    assert redone.exit_code == 0, redone.output
    assert (again / "comparisons.csv").read_text() == (report / "comparisons.csv").read_text()
    # a trial that takes over the finished run later makes only the evaluations not made
    sweep, _ = load_sweep(tmp_path / "campaign.yaml")
    (run,) = next(r for r in rows if r.label == "td3-train").run_ids
    folders = len(tracker.list_artifacts(run, "evaluation"))
    assert campaign.evaluate_trial(run, tracker, sweep.evaluations) == 0
    assert len(tracker.list_artifacts(run, "evaluation")) == folders
    more = [*sweep.evaluations, sweep.evaluations[0].model_copy(update={"episodes": 2})]
    assert campaign.evaluate_trial(run, tracker, more) == 1
    assert len(tracker.list_artifacts(run, "evaluation")) == folders + 1


def test_a_run_still_logging_is_not_taken_over_and_a_quiet_one_is(tmp_path):
    """A failed trial's run that logged within dead_worker_s may have a live worker (a
    database outage fails live trials too): the point is trained anew, not resumed under it."""
    from types import SimpleNamespace

    from navbench.training.run import train
    from navbench.tuning.trial import TrialPruning, configuration, continue_run

    spec = load_sweep(_files(tmp_path))[1]
    out = tmp_path / "runs"
    spec = spec.model_copy(update={"tracking": spec.tracking.model_copy(update={"out": out})})
    tracker = Tracker.connect(None, out)
    run_id = train(spec, tracker=tracker).parent_run_id
    tracker.set_status(run_id, "RUNNING")  # as a worker killed mid-run leaves it
    attrs = {}
    trial = SimpleNamespace(number=7, set_user_attr=attrs.__setitem__)
    pruning = TrialPruning(trial, len(spec.train.seeds), tracker)
    run = tracker.get_run(run_id)
    assert continue_run([run], trial, spec, tracker, pruning, quiet_s=3600) is None
    assert "navbench.trial" not in tracker.get_run(run_id).data.tags  # left alone
    resumed = continue_run([run], trial, spec, tracker, pruning, quiet_s=0)
    assert resumed.parent_run_id == run_id and attrs["mlflow_run_id"] == run_id
    assert tracker.get_run(run_id).data.tags["navbench.trial"] == "7"
    # where a grid point runs is not what it is: another store, threads, device or checkpoint
    # cadence is the same
    dumped = spec.model_dump(mode="json")
    moved = {**dumped, "train": {**dumped["train"], "threads": 1, "device": "cuda"}}
    moved["train"]["checkpoint_every"] = 7  # how often it checkpoints changes no number
    moved["tracking"] = {**dumped["tracking"], "out": "/elsewhere"}
    assert configuration(moved) == configuration(dumped)
    longer = {**dumped, "train": {**dumped["train"], "episodes": 99}}
    assert configuration(longer) != configuration(dumped)


def test_an_evaluation_that_cannot_run_is_refused_before_any_training(tmp_path):
    bad = {**CAMPAIGN, "evaluate": [{"obstacles": [3]}, {"fault_probs": [0.1]}]}
    out = tmp_path / "runs"
    result = CliRunner().invoke(app, ["sweep", str(_files(tmp_path, bad)), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "evaluate: entry 2: fault_probs: set fault to delay or runaway with it" in result.output
    assert "Traceback" not in result.output and not out.exists()


def test_every_campaign_worker_may_take_every_remaining_point(tmp_path):
    from navbench.tuning.sweep import worker_shares

    sweep, _ = load_sweep(_files(tmp_path))
    assert worker_shares(sweep, 3, 2) == [3, 3]  # not [2, 1]: no worker idles while points remain
    search = sweep.model_copy(
        update={"grid": {}, "space": {"algo.tau": {"type": "float", "low": 0.1, "high": 0.2}}}
    )
    assert worker_shares(search, 5, 2) == [3, 2]


def test_a_resumed_point_checkpoints_as_the_campaign_file_now_says(tmp_path):
    from navbench.tuning.trial import with_runtime_of

    spec = load_sweep(_files(tmp_path))[1]
    stored = spec.model_copy(
        update={"train": spec.train.model_copy(update={"checkpoint_every": 9})}
    )
    resumed = with_runtime_of(stored, spec)
    assert resumed.train.checkpoint_every == spec.train.checkpoint_every != 9
    assert resumed.model_copy(update={"train": stored.train}) == stored  # nothing else changes


def test_the_stopped_run_that_got_furthest_is_resumed_not_the_newest(tmp_path):
    """A restart that trained a point anew for a minute leaves a newer run with a checkpoint
    of a few episodes beside the old one of thousands: the old one goes on."""
    from types import SimpleNamespace

    from navbench.training.run import train
    from navbench.tuning.trial import TrialPruning, continue_run

    spec = load_sweep(_files(tmp_path))[1]
    out = tmp_path / "runs"
    spec = spec.model_copy(update={"tracking": spec.tracking.model_copy(update={"out": out})})
    tracker = Tracker.connect(None, out)
    further = train(spec, tracker=tracker).parent_run_id
    short = spec.model_copy(update={"train": spec.train.model_copy(update={"episodes": 1})})
    newer = train(short, tracker=tracker).parent_run_id
    for run_id in (further, newer):
        tracker.set_status(run_id, "RUNNING")  # as killed workers leave them
    attrs = {}
    trial = SimpleNamespace(number=9, set_user_attr=attrs.__setitem__)
    pruning = TrialPruning(trial, len(spec.train.seeds), tracker)
    runs = [tracker.get_run(newer), tracker.get_run(further)]  # newest first
    resumed = continue_run(runs, trial, spec, tracker, pruning, quiet_s=0)
    assert resumed.parent_run_id == further and attrs["mlflow_run_id"] == further


def test_a_terminated_sweep_stops_its_workers_at_checkpoints_and_resumes_there(tmp_path):
    """SIGTERM to `navbench sweep --workers 2` (a scheduler, `kill`): each worker's trial
    checkpoints and stops, the parent waits for them and exits, no worker is left running,
    and the same command resumes the stopped trainings from their checkpoints."""
    import signal
    import subprocess
    import sys

    long = {**BASE, "train": {**BASE["train"], "episodes": 100_000, "checkpoint_every": 10**6}}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(long))
    path = tmp_path / "campaign.yaml"
    path.write_text(yaml.safe_dump({**CAMPAIGN, "evaluate": False}))
    out = tmp_path / "runs"
    navbench = str(Path(sys.executable).parent / "navbench")
    command = [navbench, "sweep", str(path), "--workers", "2"]
    command += ["--out", str(out)]

    def start_and_terminate() -> tuple[str, list[int]]:
        sweep = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        lines = []
        while sum("started:" in line for line in lines) < 2:  # both workers are training
            lines.append(sweep.stdout.readline())
            assert sweep.poll() is None, "".join(lines)
        time.sleep(3)
        workers = [
            int(p)
            for p in subprocess.run(
                ["pgrep", "-P", str(sweep.pid)], capture_output=True, text=True
            ).stdout.split()
        ]
        sweep.send_signal(signal.SIGTERM)
        rest, _ = sweep.communicate(timeout=120)
        assert sweep.returncode == 130, rest  # 128 + SIGINT, as train's
        return "".join(lines) + rest, workers

    first, workers = start_and_terminate()
    assert first.count("stopped at its checkpoint: the same command resumes it") == 2, first
    assert "sweep stopped: the same command resumes it" in first
    assert "stopped with 4 grid points to go; the same command goes on" in first
    assert "error" not in first and "Traceback" not in first  # a stop asked for is no error
    deadline = time.time() + 20  # the workers (and multiprocessing's resource tracker)
    while [p for p in workers if _alive(p)] and time.time() < deadline:
        time.sleep(0.2)
    assert len(workers) >= 2 and not [p for p in workers if _alive(p)]  # none left behind
    assert len(list((out / "checkpoints").glob("*/trainer.pt"))) == 2
    again, _ = start_and_terminate()
    assert again.count("from its checkpoint") == 2, again


def _alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (a zombie does not)."""
    status = Path(f"/proc/{pid}/status")
    return status.exists() and "zombie" not in status.read_text().lower()


@pytest.mark.parametrize("during", ["wait_for_points_elsewhere", "write_results"])
def test_a_ctrl_c_outside_the_trials_stops_the_study_and_leaves_nothing_running(
    tmp_path, monkeypatch, during
):
    """Ctrl-C while the parent waits for points running elsewhere (hours, on several
    machines) raised KeyboardInterrupt there: the study's run stayed RUNNING, no trials table;
    so did one as the trials table was written (past the trials' handler)."""
    import os
    import signal

    from navbench.tuning import sweep as sweep_module
    from navbench.tuning.stopping import STOP

    real = getattr(sweep_module, during)

    def interrupted(*args):
        os.kill(os.getpid(), signal.SIGINT)  # the terminal's Ctrl-C, in this process
        return real(*args)

    monkeypatch.setattr(sweep_module, during, interrupted)
    one_point = {**CAMPAIGN, "evaluate": False, "grid": {"algo.name": ["td3"]}}
    out = tmp_path / "runs"
    try:
        sweep_module.run_sweep(_files(tmp_path, one_point), trials=1, out=out)
    finally:
        STOP.clear()  # (the process goes on with other tests)
    tracker = Tracker.connect(None, out, create=False)
    experiment = tracker.experiment_by_name("campaign")
    (study,) = tracker.search_runs([experiment.experiment_id], "tags.`navbench.kind` = 'sweep'")
    # not RUNNING; and FINISHED, since its one point was done when the Ctrl-C came (a stop
    # that leaves no work undone stops nothing: a review)
    assert study.info.status == "FINISHED"
    assert (out / "sweeps" / "grid" / "trials.csv").exists()


def test_a_second_ctrl_c_while_the_study_closes_stops_at_once(tmp_path, monkeypatch):
    """Every Ctrl-C there only asked for a stop: a server that does not answer held the
    user until a kill."""
    import os
    import signal

    from navbench.interrupts import StoppedHalfDone
    from navbench.tuning import sweep as sweep_module
    from navbench.tuning.stopping import STOP

    def stalled_write(*args):
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGINT)  # the user insists
        pytest.fail("went on after the second Ctrl-C")

    monkeypatch.setattr(sweep_module, "write_results", stalled_write)
    one_point = {**CAMPAIGN, "evaluate": False, "grid": {"algo.name": ["td3"]}}
    try:
        with pytest.raises(StoppedHalfDone):
            sweep_module.run_sweep(_files(tmp_path, one_point), trials=1, out=tmp_path / "runs")
    finally:
        STOP.clear()
