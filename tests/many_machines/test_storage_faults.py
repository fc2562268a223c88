"""Sweeps on a real PostgreSQL storage that goes away mid-sweep, and a worker killed with
SIGKILL: no trial is lost or trained twice. Each test runs ``navbench sweep`` as a process of
its own (killed, with its workers, if it outlives its time) against a PostgreSQL of its own
(the ``postgres`` fixture)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from navbench.reporting.tables import collect
from navbench.tracking import Tracker
from tests.tiny_specs import tiny_spec

pytestmark = pytest.mark.servers

NAVBENCH = str(Path(sys.executable).with_name("navbench"))
EPISODES = 40


def _sweep_files(tmp_path, sweep):
    spec = tiny_spec(episodes=EPISODES, validate_every=10, validation_episodes=3, experiment="x")
    spec["eval"] = {"episodes": 3, "obstacles": [0, 3]}
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(spec))
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump({"base": "tiny.yaml", **sweep}))
    return tmp_path / "sweep.yaml"


class Sweep:
    """``navbench sweep`` running in the background, its output in a file."""

    def __init__(self, args, folder):
        self.log = folder / "sweep.log"
        self.process = subprocess.Popen(
            [NAVBENCH, "sweep", *map(str, args)],
            stdout=open(self.log, "w"),  # noqa: SIM115 (closed with the process)
            stderr=subprocess.STDOUT,
            start_new_session=True,  # its own group: its workers are killed with it
        )

    def output(self):
        return self.log.read_text()

    def wait_for(self, text, count, timeout_s=120):
        deadline = time.monotonic() + timeout_s
        while self.output().count(text) < count:
            assert self.process.poll() is None, self.output()
            assert time.monotonic() < deadline, f"no {count} x {text!r}:\n{self.output()}"
            time.sleep(0.2)

    def workers(self):
        """The pids of its worker processes."""
        found = []
        pid = self.process.pid
        for child in Path(f"/proc/{pid}/task/{pid}/children").read_text().split():
            if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes():
                found.append(int(child))
        return found

    def finish(self, timeout_s):
        try:
            return self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()
            pytest.fail(f"the sweep did not end within {timeout_s} s:\n{self.output()}")
        finally:
            if self.process.poll() is None:
                os.killpg(self.process.pid, signal.SIGKILL)


def _wait_for_running_trials(storage, study, count, timeout_s=120):
    """Wait until ``count`` trials of ``study`` run and have recorded their MLflow run."""
    import optuna
    from sqlalchemy.exc import SQLAlchemyError

    # one storage (one connection pool) for the whole wait: a storage per poll left a pool of
    # connections behind each time, and PostgreSQL ran out of clients ("too many clients")
    rdb = None
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            rdb = rdb or optuna.storages.RDBStorage(storage)
            trials = optuna.load_study(study_name=study, storage=rdb).get_trials()
        except KeyError:  # not created yet
            trials = []
        except SQLAlchemyError:  # its tables were being created by a worker: the next poll
            rdb, trials = None, []
        running = [
            t for t in trials if t.state.name == "RUNNING" and "mlflow_run_id" in t.user_attrs
        ]
        if len(running) >= count:
            return
        time.sleep(0.2)
    pytest.fail(f"{count} trials of {study} did not start within {timeout_s} s")


def _episodes_logged_once(out, experiment):
    tracker = Tracker.connect(None, out, create=False)
    runs = tracker.search_runs([tracker.experiment_by_name(experiment).experiment_id])
    seeds = [r for r in runs if "seed" in r.data.tags]
    for run in seeds:
        steps = [m.step for m in tracker.metric_history(run.info.run_id, "episode_return")]
        assert sorted(steps) == list(range(1, EPISODES + 1)), run.data.tags["seed"]
    return runs


def test_a_sweep_outlives_its_database_going_away(postgres, tmp_path):
    """PostgreSQL stops for 8 s while both workers train and starts again: every trial
    completes, none fails, none runs twice, every episode is logged once."""
    space = {"algo.actor_lr": {"type": "float", "low": 1e-4, "high": 1e-3, "log": True}}
    sweep_file = _sweep_files(tmp_path, {"study": "outage", "prune": False, "space": space})
    out = tmp_path / "runs"
    storage = f"{postgres.url}/optuna"
    sweep = Sweep(
        [sweep_file, "--trials", 4, "--workers", 2, "--storage", storage, "--runs", out], tmp_path
    )
    sweep.wait_for("started", 2)
    postgres.stop()
    time.sleep(8.0)
    postgres.start()
    assert sweep.finish(timeout_s=400) == 0, sweep.output()
    trials = pd.read_csv(out / "sweeps" / "outage" / "trials.csv")
    assert list(trials["state"]) == ["COMPLETE"] * 4, sweep.output()
    runs = _episodes_logged_once(out, "x")
    trial_runs = [r for r in runs if "navbench.trial" in r.data.tags]
    assert [r.data.tags.get("navbench.trial_state") for r in trial_runs] == ["COMPLETE"] * 4


def _dead_run_closed_or_taken_over(tracker, trials, experiment):
    """The killed worker's MLflow run is not left RUNNING: either it is marked FAILED (killed
    before its first checkpoint), or the trial that replaced it took it over (tagged with that
    trial's number) and resumed it to the end; a worker killed before it made a run left none."""
    failed = trials[trials["state"] == "FAIL"].iloc[0]
    dead = tracker.search_runs([experiment], f"tags.`navbench.trial` = '{failed['trial']}'")
    states = [(r.info.status, r.data.tags["navbench.trial_state"]) for r in dead]
    if states or not isinstance(failed["mlflow_run_id"], str):
        assert states in ([], [("FAILED", "FAIL")]), states
        return
    run = tracker.get_run(failed["mlflow_run_id"])
    heir = trials[trials["trial"].astype(str) == run.data.tags["navbench.trial"]].iloc[0]
    assert (heir["state"], heir["mlflow_run_id"]) == ("COMPLETE", failed["mlflow_run_id"])
    assert run.info.status == "FINISHED"


def test_a_worker_killed_on_postgres_is_replaced(postgres, tmp_path):
    """One of two campaign workers is killed with SIGKILL mid-trial: its trial is failed (its
    heartbeat stopped) and its grid point trained once by another worker."""
    grid = {"algo.name": ["td3", "ddpg"], "train.seeds": [[0], [1]]}
    sweep_file = _sweep_files(
        tmp_path, {"study": "killed", "grid": grid, "dead_worker_s": 4, "evaluate": True}
    )
    out = tmp_path / "runs"
    storage = f"{postgres.url}/optuna"
    sweep = Sweep([sweep_file, "--workers", 2, "--storage", storage, "--runs", out], tmp_path)
    _wait_for_running_trials(storage, "killed", 2)  # both workers hold a trial and its run
    victim = sweep.workers()[0]
    os.kill(victim, signal.SIGKILL)
    assert sweep.finish(timeout_s=400) == 0, sweep.output()
    trials = pd.read_csv(out / "sweeps" / "killed" / "trials.csv")
    assert list(trials["state"]).count("FAIL") == 1, trials
    complete = trials[trials["state"] == "COMPLETE"]
    points = set(zip(complete["param.algo.name"], complete["param.train.seeds"], strict=True))
    assert len(complete) == len(points) == 4, trials
    tracker = Tracker.connect(None, out, create=False)
    _dead_run_closed_or_taken_over(tracker, trials, tracker.experiment_by_name("x").experiment_id)
    rows = collect(tracker, "x")
    seeds = {
        row.label: {r.seed for results in row.conditions.values() for r in results} for row in rows
    }
    assert seeds == {"td3-train": {"0", "1"}, "ddpg-train": {"0", "1"}}


def test_a_stopped_campaign_goes_on_from_its_checkpoint(tmp_path):
    """The whole sweep command is killed (a session that stops) once its trial's run has a
    checkpoint; the same command again fails the dead trial (no heartbeat) and resumes its run
    from the checkpoint: one training run, every episode logged once, evaluated, one row."""
    from navbench.training.tracked_loop import CHECKPOINT_NAME

    grid = {"algo.name": ["td3"], "train.seeds": [[0, 1]]}
    sweep = {"study": "stopped", "grid": grid, "dead_worker_s": 2, "evaluate": True}
    sweep_file = _sweep_files(tmp_path, {**sweep, "set": {"train.checkpoint_every": 20}})
    out = tmp_path / "runs"
    first = Sweep([sweep_file, "--workers", 1, "--runs", out], tmp_path)
    deadline = time.monotonic() + 120
    while not list(out.glob(f"checkpoints/*/{CHECKPOINT_NAME}")):
        assert first.process.poll() is None, first.output()
        assert time.monotonic() < deadline, first.output()
        time.sleep(0.05)
    os.killpg(first.process.pid, signal.SIGKILL)
    first.process.wait()
    (run_id,) = [p.parent.name for p in out.glob(f"checkpoints/*/{CHECKPOINT_NAME}")]
    (tmp_path / "again").mkdir()
    again = Sweep([sweep_file, "--workers", 1, "--runs", out], tmp_path / "again")
    assert again.finish(timeout_s=300) == 0, again.output()
    assert f"resuming run {run_id} of its grid point from its checkpoint" in again.output()
    trials = pd.read_csv(out / "sweeps" / "stopped" / "trials.csv")
    assert sorted(trials["state"]) == ["COMPLETE", "FAIL"], trials
    runs = _episodes_logged_once(out, "x")
    training = [r for r in runs if r.data.tags.get("navbench.kind") == "train"]
    assert [(r.info.run_id, r.info.status) for r in training] == [(run_id, "FINISHED")]
    rows = collect(Tracker.connect(None, out, create=False), "x")
    seeds = {row.label: {r.seed for res in row.conditions.values() for r in res} for row in rows}
    assert seeds == {"td3-train": {"0", "1"}}
