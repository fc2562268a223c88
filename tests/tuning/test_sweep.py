"""navbench sweep: optuna over run specs, shared by workers, resumable, tracked in MLflow."""

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.tracking import Tracker
from navbench.tuning.trial import TrialPruning
from tests.tiny_specs import tiny_spec

runner = CliRunner()

BASE = tiny_spec(episodes=10, validate_every=5, validation_episodes=4, experiment="sweeps")
SWEEP = {
    "base": "base.yaml",
    "study": "tiny",
    "n_startup_trials": 2,
    "space": {
        "algo.actor_lr": {"type": "float", "low": 1e-4, "high": 1e-2, "log": True},
        "algo.batch_size": {"type": "categorical", "choices": [16, 32]},
    },
}


def _files(folder, sweep=None):
    (folder / "base.yaml").write_text(yaml.safe_dump(BASE))
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep or SWEEP))
    return path


def test_two_workers_then_a_resume(tmp_path):
    sweep_file = _files(tmp_path)
    out = tmp_path / "runs"
    first = runner.invoke(
        app, ["sweep", str(sweep_file), "--trials", "3", "--workers", "2", "--out", str(out)]
    )
    assert first.exit_code == 0, first.output
    trials = pd.read_csv(out / "sweeps" / "tiny" / "trials.csv")
    assert len(trials) == 3 and set(trials["state"]) == {"COMPLETE"}
    params = trials[["param.algo.actor_lr", "param.algo.batch_size"]]
    assert not params.duplicated().any()
    # re-running the same command with a larger budget keeps the finished trials
    again = runner.invoke(app, ["sweep", str(sweep_file), "--trials", "4", "--out", str(out)])
    assert again.exit_code == 0, again.output
    # each trial's start, its validations and its end are printed while it runs
    assert "trial 3 started: algo.actor_lr=" in again.output
    assert "trial 3 episode 5: validation success" in again.output
    assert "trial 3 complete: objective" in again.output
    more = pd.read_csv(out / "sweeps" / "tiny" / "trials.csv")
    assert sorted(more["trial"]) == [0, 1, 2, 3]
    pd.testing.assert_frame_equal(more.iloc[:3].reset_index(drop=True), trials)
    assert not more[["param.algo.actor_lr", "param.algo.batch_size"]].duplicated().any()
    # every trial is an MLflow training run under the study's run
    tracker = Tracker.connect(None, out, create=False)
    experiment = tracker.client.get_experiment_by_name("sweeps")
    runs = tracker.client.search_runs([experiment.experiment_id], max_results=500)
    (study,) = [r for r in runs if r.data.tags.get("navbench.kind") == "sweep"]
    trial_runs = [r for r in runs if r.data.tags.get("navbench.trial") is not None]
    assert len(trial_runs) == 4
    for run in trial_runs:
        assert run.data.tags["mlflow.parentRunId"] == study.info.run_id
        assert run.data.tags["navbench.trial_state"] == "COMPLETE"
        assert "objective" in run.data.metrics and "intermediate_value" in run.data.metrics
    # the best spec is one that navbench train accepts
    best = out / "sweeps" / "tiny" / "best.yaml"
    assert runner.invoke(app, ["spec", "validate", str(best)]).exit_code == 0
    # best.yaml is exactly the best trial's spec; the table says each trial's budget
    best_spec = yaml.safe_load(best.read_text())
    assert best_spec["train"]["episodes"] == 10 and "episodes" in more.columns
    assert set(more["episodes"]) == {10}
    # resuming with another budget would mix them: refused in one line, nothing run
    mixed = runner.invoke(
        app, ["sweep", str(sweep_file), "--trials", "5", "--episodes", "6", "--out", str(out)]
    )
    assert mixed.exit_code == 2 and "would mix budgets" in mixed.output
    assert len(pd.read_csv(out / "sweeps" / "tiny" / "trials.csv")) == 4
    # a finished sweep leaves no run RUNNING, and `latest` is not one of its trials
    assert {r.info.status for r in runs} == {"FINISHED"}
    from navbench.training.run import latest_training_run

    with pytest.raises(Exception, match="no finished training run"):
        latest_training_run(tracker)
    assert latest_training_run(tracker, "trial-3") in {r.info.run_id for r in trial_runs}


def test_a_bad_search_dimension_is_refused(tmp_path):
    bad = {**SWEEP, "space": {"algo.actr_lr": {"type": "float", "low": 0.1, "high": 0.2}}}
    result = runner.invoke(
        app, ["sweep", str(_files(tmp_path, bad)), "--out", str(tmp_path / "runs")]
    )
    assert result.exit_code == 2 and "sweep.space.algo.actr_lr" in result.output
    assert "unknown key" in result.output and not (tmp_path / "runs").exists()
    inverted = {**SWEEP, "space": {"algo.tau": {"type": "float", "low": 0.5, "high": 0.1}}}
    result = runner.invoke(
        app, ["sweep", str(_files(tmp_path, inverted)), "--out", str(tmp_path / "runs")]
    )
    assert result.exit_code == 2 and "low <= high" in result.output
    grid = {k: v for k, v in SWEEP.items() if k != "space"} | {"grid": {"algo.actr_lr": [0.1]}}
    result = runner.invoke(
        app, ["sweep", str(_files(tmp_path, grid)), "--out", str(tmp_path / "runs")]
    )
    assert result.exit_code == 2 and "sweep.grid.algo.actr_lr: " in result.output


def test_a_misspelt_sweep_key_gets_the_nearest_key_as_a_spec_key_does(tmp_path):
    from navbench.spec import SpecError
    from navbench.tuning.sweep_file import load_sweep

    with pytest.raises(SpecError) as caught:
        load_sweep(_files(tmp_path, {**SWEEP, "studdy": "x"}))
    (line,) = caught.value.lines
    assert line.startswith("sweep.studdy: unknown key for a sweep file; did you mean study?")
    assert "its keys: base, set, space, grid" in line
    bad = {**SWEEP, "space": {"algo.actr_lr": {"type": "float", "low": 0.1, "high": 0.2}}}
    with pytest.raises(SpecError, match="did you mean actor_lr"):
        load_sweep(_files(tmp_path, bad))


class _FakeTrial:
    number = 0

    def __init__(self, prune_below):
        self.reported = []
        self.prune_below = prune_below
        self.user_attrs = {}

    def set_user_attr(self, key, value):
        self.user_attrs[key] = value

    def report(self, value, step):
        self.reported.append((step, value))

    def should_prune(self):
        return self.reported[-1][1] < self.prune_below


class _FakeTracker:
    def __init__(self):
        self.rows = []

    def log_metrics(self, run_id, rows):
        self.rows.extend(rows)

    def answers(self):
        return True


def test_pruning_reports_the_mean_over_seeds_once_all_seeds_validated():
    trial = _FakeTrial(prune_below=0.5)
    pruning = TrialPruning(trial, seeds=2, tracker=_FakeTracker())
    pruning.started(None, "run", [0, 0])
    pruning.validated(0, 100, 0.9)
    assert trial.reported == [] and not pruning.pruned
    pruning.validated(1, 100, 0.7)
    assert trial.reported == [(100, pytest.approx(0.8))] and not pruning.pruned
    pruning.validated(1, 200, 0.2)
    pruning.validated(0, 200, 0.4)
    assert trial.reported[-1] == (200, pytest.approx(0.3)) and pruning.pruned


def test_the_example_sweep_is_valid():
    from pathlib import Path

    from navbench.tuning.sweep import load_sweep

    sweep, base = load_sweep(Path(__file__).resolve().parents[2] / "examples" / "sweep.yaml")
    assert sweep.episodes == 1000 and base.train.episodes == 1000
    assert "algo.noise_std" in sweep.space


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
def test_a_killed_trial_is_replaced_not_counted(tmp_path):
    import optuna

    from navbench.tuning.sweep import create_study, default_storage, load_sweep

    sweep_file = _files(tmp_path, {**SWEEP, "study": "killed"})
    out = tmp_path / "runs"
    out.mkdir()
    sweep, _ = load_sweep(sweep_file)
    study = create_study(sweep, default_storage(out))
    study.ask()  # a worker took this trial and was killed: it never reports back
    result = runner.invoke(app, ["sweep", str(sweep_file), "--trials", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    study = optuna.load_study(study_name="killed", storage=default_storage(out))
    states = [t.state.name for t in study.trials]
    assert states.count("COMPLETE") == 2 and len(states) == 3
    assert "2 finished trials" in result.output


def test_a_search_whose_trials_always_fail_gives_up_after_rounds_passes(tmp_path, monkeypatch):
    """Passes go on only while they finish something: ``ROUNDS`` passes in a row that finish
    nothing end the command (here each pass asks for the 2 missing trials, and all fail), which
    then says how much work is left and exits with 1."""
    from navbench.training import run
    from navbench.tuning.sweep import ROUNDS

    def broken_train(*args, **kwargs):
        raise RuntimeError("injected: every training fails")

    monkeypatch.setattr(run, "train", broken_train)
    sweep_file = _files(tmp_path, {**SWEEP, "study": "broken"})
    out = tmp_path / "runs"
    result = runner.invoke(app, ["sweep", str(sweep_file), "--trials", "2", "--out", str(out)])
    assert result.exit_code == 1, result.output
    trials = pd.read_csv(out / "sweeps" / "broken" / "trials.csv")
    assert list(trials["state"]) == ["FAIL"] * (2 * ROUNDS)
    assert "0 finished trials" in result.output
    assert (
        f"error: study broken: 2 trials not finished after {ROUNDS} passes in a row that finished "
        "nothing" in " ".join(result.output.split())
    )


def test_study_and_episodes_flags_override_the_file(tmp_path):
    sweep_file = _files(tmp_path)
    out = tmp_path / "runs"
    result = runner.invoke(
        app,
        [
            "sweep",
            str(sweep_file),
            "--trials",
            "1",
            "--study",
            "other",
            "--episodes",
            "4",
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    trials = pd.read_csv(out / "sweeps" / "other" / "trials.csv")
    assert len(trials) == 1
    tracker = Tracker.connect(None, out, create=False)
    run = tracker.get_run(trials["mlflow_run_id"][0])
    assert run.data.params["train.episodes"] == "4"
    refused = runner.invoke(
        app, ["sweep", str(sweep_file), "--episodes", "0", "--out", str(tmp_path / "none")]
    )
    assert refused.exit_code == 2 and not (tmp_path / "none").exists()


def test_a_budget_that_ends_before_learning_warns_and_a_tie_at_zero_says_so(tmp_path):
    """Seen: ``--episodes 150`` with ``learning_starts: 2000`` ran a whole study that learned
    nothing, and ``best.yaml`` presented the first of its zero-scoring trials as the best."""
    base = {**BASE, "algo": {**BASE["algo"], "learning_starts": 1900}}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    sweep_file = tmp_path / "sweep.yaml"
    sweep_file.write_text(yaml.safe_dump({**SWEEP, "study": "early", "n_startup_trials": 1}))
    out = tmp_path / "runs"
    args = ["sweep", str(sweep_file), "--trials", "2", "--episodes", "4", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "warning: each trial's learning starts after the budget ends: it never learns" in (
        result.output
    )
    assert "(algo.learning_starts 1900 transitions" in result.output
    best = (out / "sweeps" / "early" / "best.yaml").read_text()
    tie = (
        "a tie: every finished trial scored 0.0000 (nothing learned: train longer with --episodes)"
    )
    assert f"# {tie}" in best and tie in result.output


def test_a_budget_with_time_to_learn_gets_no_warning():
    from navbench.spec import build_spec
    from navbench.training.budget import budget_warning, exploration_episodes

    spec = build_spec(BASE)  # 100 transitions to start: a few random episodes of 30 steps
    assert 1 < exploration_episodes(spec) < 10
    assert budget_warning(spec, 100) is None
    assert "at about episode" in budget_warning(spec, int(exploration_episodes(spec)) + 2)


def test_a_study_whose_space_varies_the_episodes_is_resumed_without_a_budget_refusal(tmp_path):
    """Each trial's budget is its own when the space (or a grid) varies train.episodes: the
    trials ran with several, and running the study again is not mixing budgets."""
    import optuna

    from navbench.spec import SpecError
    from navbench.tuning.sweep import check_budget, load_sweep

    budgets = {"type": "categorical", "choices": [100, 200]}
    varied = {**SWEEP, "space": {**SWEEP["space"], "train.episodes": budgets}}
    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    study = optuna.create_study(study_name="tiny", storage=storage)
    for episodes in (100, 200):
        trial = study.ask()
        trial.set_user_attr("episodes", episodes)
        study.tell(trial, 0.5)
    sweep, base = load_sweep(_files(tmp_path, varied), None, None)
    check_budget(sweep, base, storage)  # its trials' budgets are the space's
    fixed, base = load_sweep(_files(tmp_path, SWEEP), None, None)
    with pytest.raises(SpecError, match="would mix budgets"):
        check_budget(fixed, base, storage)


def test_a_sweep_whose_trials_could_not_train_is_refused_before_any_trial(tmp_path):
    """A baseline trains nothing: each trial crashed in turn (a traceback, three passes)."""
    (tmp_path / "base.yaml").write_text("algo:\n  name: reactive\ntrain:\n  episodes: 10\n")
    space = {"env.max_steps": {"type": "int", "low": 100, "high": 200}}
    (tmp_path / "s.yaml").write_text(
        yaml.safe_dump({"base": "base.yaml", "study": "s", "space": space})
    )
    out = tmp_path / "runs"
    result = runner.invoke(app, ["sweep", str(tmp_path / "s.yaml"), "--out", str(out)])
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith("error: algo.name: reactive is a baseline and does not train")
    grid = {"base": "base.yaml", "study": "g", "grid": {"algo.name": ["td3", "oracle"]}}
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(grid))
    result = runner.invoke(app, ["sweep", str(tmp_path / "g.yaml"), "--out", str(out)])
    assert result.exit_code == 2 and "sweep.grid.algo.name: algo.name: oracle is a" in result.output
    assert not out.exists()


def test_a_trials_intermediate_values_outlive_a_tracking_server_away(tmp_path, monkeypatch):
    """The trial's own ``intermediate_value`` went straight to MLflow: a server away at a
    validation killed the training. Now it is kept and sent once the server answers."""
    send, state = Tracker.log_stamped, {"down": True}

    def log_stamped(self, run_id, rows):
        if state["down"]:
            raise RuntimeError(f"API request to {self.uri} failed with exception: refused")
        send(self, run_id, rows)

    tracker = Tracker(f"sqlite:///{tmp_path / 'mlflow.db'}")
    run_id = tracker.start_run(tracker.experiment_id("trials"), "trial", {}, {})
    monkeypatch.setattr(Tracker, "log_stamped", log_stamped)
    trial = _FakeTrial(prune_below=0.0)
    pruning = TrialPruning(trial, seeds=1, tracker=tracker)
    pruning.started(None, run_id, [0])
    pruning.validated(0, 100, 0.5)  # the server is away: the training goes on
    state["down"] = False
    pruning.validated(0, 200, 0.75)
    history = tracker.metric_history(run_id, "intermediate_value")
    assert sorted((m.step, m.value) for m in history) == [(100, 0.5), (200, 0.75)]
    assert trial.reported == [(100, 0.5), (200, 0.75)]


@pytest.mark.parametrize(
    ("options", "env", "start"),
    [
        (["--storage", "foo://bob:pw@x"], {}, "error: --storage: foo://bob:***@x is not a"),
        ([], {"MLFLOW_TRACKING_URI": "http://127.0.0.1:9"}, "error: tracking.tracking_uri: "),
        (
            ["--storage", "sqlite:////no-such-navbench-folder/optuna.db"],
            {},
            "error: --storage: sqlite:////no-such-navbench-folder/optuna.db: folder "
            "/no-such-navbench-folder does not exist",
        ),
        (  # a dialect whose driver is not installed (MySQLdb) was optuna's ImportError
            ["--storage", "mysql://bob:pw@127.0.0.1/optuna"],
            {},
            "error: --storage: mysql://bob:***@127.0.0.1/optuna: its database driver is not "
            "installed (No module named 'MySQLdb')",
        ),
    ],
)
def test_a_store_a_sweep_cannot_use_is_one_line_before_anything_is_made(
    options, env, start, tmp_path
):
    """A storage URL SQLAlchemy has no dialect for was its traceback, and so was a SQLite
    file in a folder that does not exist; an unreachable MLFLOW_TRACKING_URI was found only
    after optuna.db was made."""
    out = tmp_path / "runs"
    result = runner.invoke(
        app, ["sweep", str(_files(tmp_path)), *options, "--out", str(out)], env=env
    )
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith(start) and not out.exists()


def test_a_bad_storage_is_one_line_when_the_space_varies_the_episodes_too(tmp_path):
    """The budget check (which opened the storage) is skipped for such a study: the storage
    URL is checked on its own."""
    budgets = {"type": "categorical", "choices": [10, 20]}
    varied = {**SWEEP, "space": {**SWEEP["space"], "train.episodes": budgets}}
    out = tmp_path / "runs"
    result = runner.invoke(
        app, ["sweep", str(_files(tmp_path, varied)), "--storage", "foo://x", "--out", str(out)]
    )
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith("error: --storage: foo://x is not a database URL")


def test_a_store_of_another_optuna_schema_is_one_line(tmp_path):
    """The default store under --runs, made by an optuna whose table schema differs (its
    version row changed here), was optuna's RuntimeError traceback."""
    import sqlite3

    import optuna

    out = tmp_path / "runs"
    out.mkdir()
    optuna.storages.RDBStorage(f"sqlite:///{out / 'optuna.db'}")
    with sqlite3.connect(out / "optuna.db") as db:
        db.execute("UPDATE alembic_version SET version_num = 'v3.0.0.a'")
    result = runner.invoke(app, ["sweep", str(_files(tmp_path)), "--out", str(out)])
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith(f"error: --storage: sqlite:///{out / 'optuna.db'}: The runtime optuna")
    assert "optuna storage upgrade" in line and not (out / "mlflow.db").exists()


def test_a_database_that_never_answers_is_waited_for_then_one_line(tmp_path, monkeypatch):
    """A PostgreSQL that refuses (nothing listens on the port) was retried in silence for ten
    minutes, then a traceback: now the wait is said, and its end is one line."""
    from navbench.tuning import storage

    monkeypatch.setattr(storage, "RETRY_S", 2.0)
    out = tmp_path / "runs"
    url = "postgresql://bob:pw@127.0.0.1:9/optuna"
    args = ["sweep", str(_files(tmp_path)), "--storage", url, "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    waiting, line = result.output.strip().splitlines()
    assert waiting.startswith("waiting: the study database does not answer (") and "2 s" in waiting
    assert line.startswith("error: --storage: postgresql://bob:***@127.0.0.1:9/optuna did not ")
    assert "refused" in line and not out.exists()


def test_a_bases_own_field_is_not_blamed_on_the_grid(tmp_path):
    from navbench.spec import SpecError
    from navbench.tuning.sweep import load_sweep

    (tmp_path / "base.yaml").write_text("train:\n  episodes: 10\n  device: cuda:7\n")
    grid = {"base": "base.yaml", "study": "g", "grid": {"algo.name": ["td3", "sac"]}}
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(grid))
    with pytest.raises(SpecError) as caught:
        load_sweep(tmp_path / "g.yaml")
    (line,) = caught.value.lines
    assert line.startswith("train.device: cuda:7 ")


def test_a_missing_base_and_a_bad_set_key_are_named_as_the_sweep_files(tmp_path):
    """Seen in a walk: ``base: quik.yaml`` said "spec file: quik.yaml does not exist" and a typo
    under ``set:`` was named as a spec's key, with no word of the sweep file."""
    from navbench.spec import SpecError
    from navbench.tuning.sweep import load_sweep

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({**SWEEP, "base": "quik.yaml"}))
    with pytest.raises(SpecError) as caught:
        load_sweep(path)
    (line,) = caught.value.lines
    folder = f"read from the sweep file's folder: {tmp_path / 'quik.yaml'}"
    assert line == f"sweep.base: quik.yaml does not exist ({folder})"
    for base, said in (
        (tmp_path, "is a folder, not a spec file"),
        (tmp_path / "no.yaml", "does not exist"),
    ):
        path.write_text(yaml.safe_dump({**SWEEP, "base": str(base)}))  # absolute: no folder said
        with pytest.raises(SpecError) as caught:
            load_sweep(path)
        assert caught.value.lines == [f"sweep.base: {base} {said}"]
    _files(tmp_path)
    path.write_text(yaml.safe_dump({**SWEEP, "set": {"train.validate_evry": 5}}))
    with pytest.raises(SpecError) as caught:
        load_sweep(path)
    (line,) = caught.value.lines
    assert line.startswith("sweep.set.train.validate_evry: ") and "validate_every" in line


def test_a_search_stopped_with_ctrl_c_says_so_in_its_own_words_and_exits_130(tmp_path):
    """Seen in a walk: Ctrl-C of a search printed optuna's warning and traceback, called the
    stop an error (exit 1), and the trials table said FAIL and the episode budget."""
    from tests.stopping import stop_once_started

    long = {**BASE, "train": {**BASE["train"], "episodes": 100_000, "checkpoint_every": 10**6}}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(long))
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(SWEEP))
    args = ["sweep", "sweep.yaml", "--trials", "2", "--runs", "runs"]
    code, output = stop_once_started(args, tmp_path, "started:", wait_s=3.0)
    assert code == 130, output
    assert "trial 0: stopped (a search samples afresh" in output
    assert "study tiny: stopped with 2 trials to go; the same command goes on" in output
    assert "Traceback" not in output and "failed with" not in output and "error" not in output
    (trial,) = pd.read_csv(tmp_path / "runs" / "sweeps" / "tiny" / "trials.csv").itertuples()
    assert trial.state == "STOPPED" and trial.episodes == 100_000 and 0 < trial.trained < 1000
    tracker = Tracker.connect(None, tmp_path / "runs", create=False)
    run = tracker.get_run(trial.mlflow_run_id)
    assert run.data.tags["navbench.trial_state"] == "STOPPED"  # as trials.csv says, not FAIL
    table = (tmp_path / "runs" / "sweeps" / "tiny" / "trials.md").read_text()
    assert "| 100000 |" in table and "e+05" not in table  # a count, not 1e+05


def test_optuna_hears_no_stop_but_a_failure_of_its_own():
    """Only a stop asked for is kept quiet, both its lines; another study's trial of the same
    number that fails is shown whole."""
    import logging

    from navbench.tuning.stopping import QuietStops, TrialStoppedError

    def record(message, error=None):
        exc = (type(error), error, None) if error else None
        return logging.LogRecord("optuna", logging.WARNING, "", 0, message, (), exc)

    quiet = QuietStops()
    stop = TrialStoppedError("trial 0 stopped")
    assert not quiet.filter(record("Trial 0 failed with parameters: {} because of ...", stop))
    assert not quiet.filter(record("Trial 0 failed with value None."))
    crash = ValueError("boom")
    assert quiet.filter(record("Trial 0 failed with parameters: {} because of ...", crash))
    assert quiet.filter(record("Trial 0 failed with value None."))  # the crash's own line
    assert quiet.filter(record("Trial 3 finished with value: 0.5"))


def test_the_trials_table_writes_counts_as_integers_and_a_missing_one_as_a_dash():
    """A trial with no ``trained`` (stood down, crashed, or from before the column) made the
    counts float (12345 as 1.234e+04), and then pandas' NA broke the Markdown."""
    from navbench.tuning.results import _markdown

    frame = pd.DataFrame(
        [
            {"trial": 0, "state": "COMPLETE", "value": 0.5, "episodes": 12345, "trained": None},
            {"trial": 1, "state": "FAIL", "value": None, "episodes": 20000, "trained": 7},
        ]
    )
    for column in ("episodes", "trained"):
        frame[column] = frame[column].astype("Int64")
    lines = _markdown(frame).splitlines()
    assert lines[2:] == ["| 0 | COMPLETE | 0.5 | 12345 | - |", "| 1 | FAIL | - | 20000 | 7 |"]
