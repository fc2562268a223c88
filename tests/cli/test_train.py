"""navbench train / evaluate / spec as a user runs them, with a real local MLflow store."""

import json
from pathlib import Path

import pandas as pd
import pytest
import torch
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.evaluation import targets
from navbench.spec import load_spec
from navbench.tracking import Tracker, TrackingError
from navbench.training import run as training_run
from navbench.training.threads import candidate_counts
from tests.tiny_specs import tiny_spec

runner = CliRunner()
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

TINY = tiny_spec(episodes=12, validate_every=6, validation_episodes=5, experiment="tests")
TINY["train"]["checkpoint_every"] = 50


def _spec_file(folder: Path, data=None) -> Path:
    path = folder / "tiny.yaml"
    path.write_text(yaml.safe_dump(data or TINY))
    return path


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    folder = tmp_path_factory.mktemp("trained")
    out = folder / "runs"
    result = runner.invoke(app, ["train", str(_spec_file(folder)), "--out", str(out)])
    assert result.exit_code == 0, result.output
    run_id = next(
        line.split()[-1]
        for line in result.output.splitlines()
        if line.startswith("finished MLflow run")
    )
    return folder, out, run_id, result.output


def _tracker(out):
    return Tracker.connect(None, out, create=False)


def test_train_logs_parent_and_child_runs(trained):
    folder, out, run_id, output = trained
    assert f"navbench evaluate {run_id}" in output
    tracker = _tracker(out)
    parent = tracker.get_run(run_id)
    assert parent.info.status == "FINISHED"
    tags = parent.data.tags
    assert tags["navbench.kind"] == "train" and tags["algo"] == "td3"
    assert tags["navbench.git_commit"] and tags["navbench.version"]
    assert parent.data.params["train.episodes"] == "12"
    assert parent.data.params["train.device"] == "cpu"  # where the agents learned
    assert json.loads(parent.data.params["train.seeds"]) == [0, 1]
    artifacts = {a.path for a in tracker.client.list_artifacts(run_id)}
    assert {"spec.yaml", "checkpoints", "policies"} <= artifacts
    threads = tracker.client.get_metric_history(run_id, "torch_threads")  # what it ran with
    assert threads and threads[0].value in candidate_counts() and threads[0].step >= 1
    children = tracker.children(run_id, parent.info.experiment_id)
    assert sorted(c.data.tags["seed"] for c in children) == ["0", "1"]
    for child in children:
        history = tracker.client.get_metric_history(child.info.run_id, "episode_return")
        assert sorted(m.step for m in history) == list(range(1, 13))
        for key in (
            "success",
            "collision",
            "episode_length",
            "reward_progress",
            "steps_per_second",
        ):
            assert tracker.client.get_metric_history(child.info.run_id, key)
        val = tracker.client.get_metric_history(child.info.run_id, "val_success_rate")
        assert sorted(m.step for m in val) == [6, 12]
        policy = {a.path for a in tracker.client.list_artifacts(child.info.run_id, "policy")}
        assert policy == {f"policy/td3_seed{child.data.tags['seed']}.pt"}
    spec_text = tracker.download(run_id, "spec.yaml", folder / "dl").read_text()
    assert yaml.safe_load(spec_text)["train"]["episodes"] == 12


def test_evaluate_a_run_writes_csvs_and_metrics(trained):
    folder, out, run_id, _ = trained
    csv_dir = folder / "eval"
    result = runner.invoke(
        app,
        [
            "evaluate",
            run_id,
            "--episodes",
            "8",
            "--obstacles",
            "0,5",
            "--runs",
            str(out),
            "--out",
            str(csv_dir),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "Downloading artifacts" not in result.output  # MLflow's progress bars stay off
    summary = pd.read_csv(csv_dir / "summary.csv")
    for column in (
        "algo",
        "seed",
        "obstacles",
        "fault",
        "fault_prob",
        "sensor_noise",
        "episodes",
        "success_rate",
        "success_low",
        "success_high",
        "mean_time_s",
    ):
        assert column in summary.columns
    assert len(summary) == 4 and set(summary["obstacles"]) == {0, 5}
    episodes = pd.read_csv(csv_dir / "episodes.csv")
    assert len(episodes) == 4 * 8
    # the summary is the episodes' numbers
    for (seed, obstacles), group in episodes.groupby(["seed", "obstacles"]):
        row = summary[(summary["seed"] == seed) & (summary["obstacles"] == obstacles)].iloc[0]
        assert row["success_rate"] == pytest.approx(group["success"].mean())
    assert (summary["success_low"] <= summary["success_rate"]).all()
    tracker = _tracker(out)
    parent = tracker.get_run(run_id)
    for child in tracker.children(run_id, parent.info.experiment_id):
        metrics = child.data.metrics
        assert "eval/obstacles_5/none_0/noise_0/success_rate" in metrics
    logged = tracker.client.list_artifacts(run_id, "evaluation")
    assert logged  # the CSVs are in the training run too


def test_latest_and_a_run_name_resolve_to_the_newest_finished_training_run(trained):
    _, out, run_id, _ = trained
    for target in ("latest", "latest:td3-train"):
        assert targets.resolve_target(target, None, out).parent_run_id == run_id
    # a typo in the name is told the nearest one (a walk had to ask MLflow for it)
    with pytest.raises(TrackingError) as caught:
        targets.resolve_target("latest:td3-trian", None, out)
    assert str(caught.value).endswith("named 'td3-trian' in the store yet; did you mean td3-train?")


def test_evaluate_a_policy_file_with_faults(trained, tmp_path):
    _folder, out, run_id, _ = trained
    policy = out / "checkpoints" / run_id / "policies" / "td3_seed1.pt"
    result = runner.invoke(
        app,
        [
            "evaluate",
            str(policy),
            "--episodes",
            "5",
            "--obstacles",
            "10",
            "--fault",
            "runaway",
            "--fault-prob",
            "0,0.5",
            "--out",
            str(tmp_path),
        ],
    )
    assert result.exit_code == 0, result.output
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert summary["fault_prob"].tolist() == [0.0, 0.5] and (summary["seed"] == 1).all()
    # a file belongs to no run: said, not silent (a walk looked for the results in MLflow)
    assert "not logged to MLflow: a policy or checkpoint file belongs to no run" in result.output
    assert "--out FOLDER keeps" not in result.output  # it was given
    bare = runner.invoke(app, ["evaluate", str(policy), "--episodes", "1", "--obstacles", "0"])
    assert bare.exit_code == 0 and "; --out FOLDER keeps the CSVs" in bare.output


def _policy_weights(out, run_id, seed):
    path = out / "checkpoints" / run_id / "policies" / f"td3_seed{seed}.pt"
    return torch.load(path, weights_only=True)["weights"]


def _histories(tracker, parent_id, key="episode_return"):
    experiment_id = tracker.get_run(parent_id).info.experiment_id
    return {
        c.data.tags["seed"]: sorted(
            (m.step, m.value) for m in tracker.client.get_metric_history(c.info.run_id, key)
        )
        for c in tracker.children(parent_id, experiment_id)
    }


def _training_run(tracker, status):
    """A training run with no checkpoint, spec or seed runs, started now, ended with
    ``status``."""
    from navbench.tracking import KIND_TAG

    run = tracker.start_run(tracker.experiment_id("tests"), "td3-train", {KIND_TAG: "train"}, {})
    tracker.set_status(run, status)
    return run


@pytest.mark.parametrize("how", ["ctrl-c", "crash", "crash before the first checkpoint"])
def test_resume_after_an_interruption_equals_an_uninterrupted_run(trained, tmp_path, how):
    """Seen: a run killed before its first checkpoint could not be resumed ("no checkpoint
    yet"); it now trains again from the start under the same run, to the same numbers."""
    _, straight_out, straight_id, _ = trained
    out = tmp_path / "runs"
    spec = load_spec(_spec_file(tmp_path), [f"tracking.out={out}"])
    calls = {"n": 0}
    early = how == "crash before the first checkpoint"

    def interrupt():
        calls["n"] += 1
        if calls["n"] <= (20 if early else 90):
            return False
        if how != "ctrl-c":  # dies mid-run: only the periodic checkpoint (step 50) survives
            raise RuntimeError("simulated crash")
        return True  # Ctrl-C: stops cleanly and saves a checkpoint first

    if how != "ctrl-c":
        with pytest.raises(RuntimeError, match="simulated crash"):
            training_run.train(spec, should_stop=interrupt)
        (parent,) = _tracker(out).search_runs(
            [e.experiment_id for e in _tracker(out).experiments()], "tags.`navbench.kind` = 'train'"
        )
        parent_id = parent.info.run_id
        assert early != (out / "checkpoints" / parent_id / "trainer.pt").exists()
    else:
        first = training_run.train(spec, should_stop=interrupt)
        assert not first.finished and first.checkpoint.exists()
        parent_id = first.parent_run_id
    tracker = _tracker(out)
    assert tracker.get_run(parent_id).info.status == "KILLED"
    # a checkpoint in the store marks the run: it is never trained again from the start
    assert ("navbench.checkpointed" in tracker.get_run(parent_id).data.tags) != early
    # newer runs `--resume latest` must pass over: finished, and stopped while it was being
    # created (no spec, no seed runs); a run stopped before its first checkpoint is resumable
    _training_run(tracker, "FINISHED")
    _training_run(tracker, "KILLED")
    target = parent_id if how == "crash" else "latest"
    resume = ["train", "--resume", target, "--out", str(out)]
    refused = runner.invoke(app, [*resume, "--device", "gpu"])
    assert refused.exit_code == 2 and "--device: must be cpu or cuda" in refused.output
    # a checkpoint continues on any device; naming one on resume is allowed and recorded
    result = runner.invoke(app, [*resume, "--device", "cpu"] if how == "ctrl-c" else resume)
    assert result.exit_code == 0, result.output
    if early:
        assert "stopped before its first checkpoint: training it again" in result.output
    else:
        assert "resuming" in result.output
    assert tracker.get_run(parent_id).data.tags["navbench.device"] == "cpu"
    for seed in (0, 1):
        for a, b in zip(
            _policy_weights(out, parent_id, seed),
            _policy_weights(straight_out, straight_id, seed),
            strict=True,
        ):
            assert torch.equal(a, b)
    # every episode logged exactly once, with the uninterrupted run's values
    straight = _tracker(straight_out)
    for key in ("episode_return", "val_success_rate"):
        assert _histories(tracker, parent_id, key) == _histories(straight, straight_id, key)
    assert tracker.get_run(parent_id).info.status == "FINISHED"


# ------------------------------------------------------------------------------ bad input
def _assert_refused(result, out: Path, *needles):
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in result.output, result.output
    assert not out.exists(), "bad input must not create a run folder"


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--algo", "ppo"], ["algo.name", "unknown algorithm 'ppo'", "dl-ddpg"]),
        (["--set", "env.name=Maze-v9"], ["env.name", "unknown environment"]),
        (["--episodes", "0"], ["train.episodes", "greater than or equal to 1"]),
        (["--set", "algo.actor_lr=-0.1"], ["algo.actor_lr", "greater than 0"]),
        (["--set", "env.n_obstacles=900"], ["env.n_obstacles", "at most 400"]),
        (["--set", "train.epsiodes=5"], ["train.epsiodes", "unknown key"]),
        (["--set", "episodes"], ["--set", "section.field=value"]),
        (["--obstacles", "many"], ["--obstacles"]),
        (["--seeds", "0,x"], ["--seeds"]),
        (["--algo", "reactive"], ["algo.name", "baseline", "navbench evaluate --algo reactive"]),
        # with hyperparameters (a spec file's, --noise-std) too, for every baseline
        (
            [str(EXAMPLES / "quick.yaml"), "--algo", "reactive"],
            ["algo", "baseline", "navbench evaluate --algo reactive"],
        ),
        (["--algo", "oracle", "--noise-std", "0.1"], ["navbench evaluate --algo oracle"]),
        (["--tracking-uri", "http://127.0.0.1:9"], ["tracking_uri", "cannot reach"]),
        (["--resume", "0123456789abcdef"], ["no MLflow store", "give --runs FOLDER"]),
        (["--device", "gpu"], ["train.device", "must be cpu or cuda"]),
        pytest.param(
            ["--device", "cuda"],
            ["train.device", "cuda is not available here", "use cpu"],
            marks=pytest.mark.skipif(torch.cuda.is_available(), reason="a GPU is present"),
        ),
    ],
)
def test_bad_train_input_is_refused(tmp_path, args, needles):
    out = tmp_path / "runs"
    result = runner.invoke(app, ["train", *args, "--out", str(out)])
    _assert_refused(result, out, *needles)


def test_bad_spec_files_are_refused(tmp_path):
    out = tmp_path / "runs"
    typo = tmp_path / "typo.yaml"
    typo.write_text("trian:\n  episodes: 5\n")
    _assert_refused(
        runner.invoke(app, ["train", str(typo), "--out", str(out)]), out, "trian", "unknown key"
    )
    _assert_refused(
        runner.invoke(app, ["train", str(tmp_path / "nope.yaml"), "--out", str(out)]),
        out,
        "spec file",
        "does not exist",
    )
    folder = tmp_path / "a_folder.yaml"
    folder.mkdir()
    _assert_refused(
        runner.invoke(app, ["train", str(folder), "--out", str(out)]),
        out,
        "spec file",
        "cannot read",
    )
    broken = tmp_path / "broken.yaml"
    broken.write_text("env: [unclosed\n")
    _assert_refused(runner.invoke(app, ["train", str(broken), "--out", str(out)]), out, "not valid")


def test_resume_of_an_unknown_run_in_an_existing_store(trained):
    _, out, _, _ = trained
    result = runner.invoke(app, ["train", "--resume", "0" * 32, "--out", str(out)])
    assert result.exit_code == 2 and "no run" in result.output and "Traceback" not in result.output


def test_resume_refuses_a_run_that_may_be_training_and_one_whose_checkpoint_is_out_of_reach(
    tmp_path,
):
    """Review: ``latest`` took a RUNNING run (it may be training in another terminal), and a run
    whose checkpoint lives on another machine would have been trained again from the start."""
    out = tmp_path / "runs"
    spec = load_spec(_spec_file(tmp_path), [f"tracking.out={out}"])
    calls = {"n": 0}

    def crash():
        calls["n"] += 1
        if calls["n"] > 5:  # before the first checkpoint
            raise RuntimeError("simulated crash")
        return False

    with pytest.raises(RuntimeError, match="simulated crash"):
        training_run.train(spec, should_stop=crash)
    tracker = _tracker(out)
    (run,) = tracker.search_runs(
        [e.experiment_id for e in tracker.experiments()], "tags.`navbench.kind` = 'train'"
    )
    run_id = run.info.run_id
    tracker.set_status(run_id, "RUNNING")  # as kill -9 leaves it, or a training going on
    latest = runner.invoke(app, ["train", "--resume", "latest", "--out", str(out)])
    assert latest.exit_code == 2 and f"run {run_id} is marked RUNNING" in latest.output
    assert "resume it by its id" in latest.output
    tracker.set_tag(run_id, "navbench.checkpointed", "1")  # its checkpoint went elsewhere
    named = runner.invoke(app, ["train", "--resume", run_id, "--out", str(out)])
    assert named.exit_code == 2, named.output
    assert "checkpoint is neither under" in named.output and "Traceback" not in named.output


def test_resume_latest_with_nothing_to_resume(trained):
    _, out, _, _ = trained  # its only training run finished
    result = runner.invoke(app, ["train", "--resume", "latest", "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "--resume: no stopped training run that can be resumed" in result.output
    assert "navbench train starts one" in result.output
    assert len(result.output.strip().splitlines()) == 1
    named = runner.invoke(app, ["train", "--resume", "latest:nosuch", "--out", str(out)])
    assert named.exit_code == 2 and "named 'nosuch'" in named.output


def test_bad_evaluate_input_is_refused(trained, tmp_path):
    _, out, run_id, _ = trained
    cases = [
        (["evaluate", "missing/policy.pt"], "no file"),
        (["evaluate", run_id, "--runs", str(out), "--fault", "stuck"], "--fault"),
        (
            ["evaluate", run_id, "--runs", str(out), "--fault", "delay", "--fault-probs", "2"],
            "--fault-probs:",
        ),
        (["evaluate", run_id, "--runs", str(out), "--obstacles", "999"], "n_obstacles"),
        (["evaluate", "f" * 32, "--runs", str(out)], "no run"),
        (["evaluate", "latest:nosuch", "--runs", str(out)], "named 'nosuch'"),
        (["evaluate", "latest:it's", "--runs", str(out)], "with a quote"),
    ]
    for args, needle in cases:
        result = runner.invoke(app, args)
        assert result.exit_code == 2, (args, result.output)
        assert needle in result.output and "Traceback" not in result.output


# ------------------------------------------------------------------------------ specs
def test_spec_show_validate_schema(tmp_path):
    spec_file = _spec_file(tmp_path)
    shown = runner.invoke(app, ["spec", "show", str(spec_file), "--set", "train.episodes=7"])
    assert shown.exit_code == 0
    data = yaml.safe_load(shown.output)
    assert data["train"]["episodes"] == 7 and data["algo"]["name"] == "td3"
    assert runner.invoke(app, ["spec", "validate", str(spec_file)]).exit_code == 0
    schema_file = tmp_path / "schema.json"
    assert runner.invoke(app, ["spec", "schema", "--out", str(schema_file)]).exit_code == 0
    schema = json.loads(schema_file.read_text())
    assert {"env", "algo", "train", "eval", "tracking"} <= set(schema["properties"])


def test_toml_specs_load(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text('[algo]\nname = "ddpg"\n[train]\nepisodes = 3\nseeds = [4]\n')
    spec = load_spec(path)
    assert spec.algo.name == "ddpg" and spec.train.seeds == [4]


@pytest.mark.parametrize(
    "name",
    ["paper.yaml", "quick.yaml", "paper/dl-ddpg.yaml", "paper/ddpg.yaml", "paper/td3.yaml"],
)
def test_example_specs_are_valid(name):
    path = EXAMPLES / name
    result = runner.invoke(app, ["spec", "validate", str(path)])
    assert result.exit_code == 0, result.output


def test_paper_spec_is_the_papers_setup():
    spec = load_spec(Path(__file__).resolve().parents[2] / "examples" / "paper.yaml")
    config = spec.algo.agent_config()
    assert spec.train.episodes == 10_000 and spec.env.n_obstacles == (100, 200)
    assert (config.actor_lr, config.critic_lr, config.gamma, config.batch_size) == (
        1e-4,
        2e-4,
        0.99,
        32,
    )
    assert config.buffer_size == config.learning_starts == 100_000
    assert config.hidden == (128, 128)


def test_progress_lines_when_not_on_a_terminal(trained):
    output = trained[3]
    assert "training td3 on navbench/IndoorNav-v0: 2 seed(s) x 12 episodes" in output
    assert "seed 0: 12/12 episodes" in output and "validation success" in output
    assert "mlflow" not in output.lower().replace("mlflow run", "")  # no MLflow chatter


def test_ui_serves_the_same_store_on_localhost(monkeypatch, tmp_path):
    # the command only (tests/cli/test_ui.py starts the real UI and stops it)
    from navbench.cli import demo

    seen = {}

    def fake_run(command, env, ready):
        seen["command"] = command
        return 0

    monkeypatch.setattr(demo, "run_until_stopped", fake_run)
    monkeypatch.setattr(demo, "port_in_use", lambda port: False)
    result = runner.invoke(app, ["ui", "--out", str(tmp_path / "runs"), "--port", "5055"])
    assert result.exit_code == 0, result.output
    command = seen["command"]
    assert command[command.index("--host") + 1] == "127.0.0.1"
    assert command[command.index("--port") + 1] == "5055"
    store = command[command.index("--backend-store-uri") + 1]
    assert store == f"sqlite:///{(tmp_path / 'runs' / 'mlflow.db').resolve()}"


def test_evaluate_a_baseline_records_its_own_run(tmp_path):
    out = tmp_path / "runs"
    result = runner.invoke(
        app,
        [
            "evaluate",
            "--algo",
            "reactive",
            "--episodes",
            "6",
            "--obstacles",
            "50",
            "--runs",
            str(out),
            "--experiment",
            "b",
        ],
    )
    assert result.exit_code == 0, result.output
    tracker = _tracker(out)
    experiment = tracker.client.get_experiment_by_name("b")
    (run,) = tracker.client.search_runs([experiment.experiment_id])
    assert run.data.tags["navbench.kind"] == "baseline" and run.data.tags["algo"] == "reactive"
    assert "eval/obstacles_50/none_0/noise_0/success_rate" in run.data.metrics
    assert run.info.status == "FINISHED"
    refused = runner.invoke(app, ["evaluate", "--algo", "td3", "--runs", str(tmp_path / "x")])
    assert refused.exit_code == 2 and "learns" in refused.output
    assert not (tmp_path / "x").exists()


def test_spec_show_says_the_values_used_and_where_they_come_from(tmp_path):
    # it printed null for every preset value; validate listed a sweep file's keys as unknown
    spec_file = tmp_path / "s.yaml"
    spec_file.write_text("algo:\n  name: ddpg\n  batch_size: 64\ntrain:\n  seeds: [3]\n")
    shown = runner.invoke(app, ["spec", "show", str(spec_file), "--set", "algo.tau=0.01"])
    assert shown.exit_code == 0, shown.output
    lines = {line.strip().split(":")[0]: line for line in shown.output.splitlines()}
    assert lines["actor_lr"].endswith("0.0001  # preset")
    assert lines["batch_size"].endswith("64  # file") and lines["tau"].endswith("0.01  # flag")
    assert lines["n_critics"].endswith("1  # preset") and lines["episodes"].endswith("# default")
    data = yaml.safe_load(shown.output)
    assert data["algo"]["actor_lr"] == 1e-4 and data["algo"]["noise_std"] == 0.0
    sweep = Path(__file__).resolve().parents[2] / "examples" / "sweep.yaml"
    refused = runner.invoke(app, ["spec", "validate", str(sweep)])
    assert refused.exit_code == 2 and "is a sweep file" in refused.output
    assert len(refused.output.strip().splitlines()) == 1
    valid = runner.invoke(app, ["spec", "validate", str(spec_file)])
    assert "x 1 seed)" in valid.output


def test_train_profile_says_where_the_time_went(tmp_path):
    data = tiny_spec(episodes=3, validate_every=0, validation_episodes=2, experiment="profile")
    out = tmp_path / "runs"
    result = runner.invoke(
        app, ["train", str(_spec_file(tmp_path, data)), "--out", str(out), "-q", "--profile"]
    )
    assert result.exit_code == 0, result.output
    table = result.output[result.output.index("where ") :]
    for phase in ("env", "acting", "replay insert", "validation", "checkpoint", "other"):
        assert phase in table, phase


def test_a_run_whose_budget_ends_before_learning_starts_says_so(tmp_path):
    """Its policies are the untrained networks; the run said nothing (a helper's walk trained
    200 episodes of a spec with learning_starts 4 000 and evaluated the untrained SAC). The
    warning is one ``warning:`` line on the command line (navbench's warnings' hook)."""
    import warnings

    from navbench.spec import load_spec
    from navbench.training import run as training_run

    sets = ["algo.name=td3", "train.episodes=2", "train.seeds=[0]", "env.n_obstacles=0"]
    sets += ["algo.hidden=[8]", f"tracking.out={tmp_path / 'runs'}"]
    with pytest.warns(UserWarning, match=r"learning never started: each agent stored \d+ "
                      r"transitions, fewer than algo.learning_starts \(100,000\)"):  # fmt: skip
        training_run.train(load_spec(None, [*sets, "algo.learning_starts=100000"]))
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message="learning never started")  # it started
        training_run.train(load_spec(None, [*sets, "algo.learning_starts=10"]))
