"""Ctrl-C during training: a checkpoint is saved and the exit status says it did not finish;
during an evaluation: nothing logged, and said; while its results are logged: held until they
are whole."""

import signal

import pytest
import yaml

from tests.stopping import stop_once_started
from tests.tiny_specs import tiny_spec


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_saves_a_checkpoint_and_exits_130(tmp_path, stop):
    # it exited 0, so `navbench train ... && navbench evaluate latest` evaluated an older run;
    # a SIGTERM (a scheduler, `kill`) was answered with "Ctrl-C again to abort"
    spec = tmp_path / "long.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(100_000, 0, 3, "interrupt")))
    args = ["train", str(spec), "--out", str(tmp_path / "runs")]
    code, output = stop_once_started(args, tmp_path, "training td3", stop)
    assert code == 130, output
    assert list((tmp_path / "runs").glob("checkpoints/*/trainer.pt")), output
    assert "--resume" in output
    said = "terminated: stopping after this step" if stop == signal.SIGTERM else "Ctrl-C again"
    assert said in output and ("Ctrl-C" in output) == (stop == signal.SIGINT), output


def test_ctrl_c_during_an_evaluation_says_nothing_was_logged_and_leaves_no_run(tmp_path):
    """Seen in a walk: a stopped evaluation's last line was its progress, and a baseline's
    own run (made for its results) stayed RUNNING and empty in the store."""
    from navbench.tracking import Tracker

    args = ["evaluate", "--algo", "reactive", "--episodes", "100000", "--obstacles", "0"]
    code, output = stop_once_started([*args, "--runs", "runs"], tmp_path, "reactive: 0 obst.")
    assert code == 130, output
    assert "evaluate stopped (Ctrl-C): nothing logged to MLflow or written" in output
    tracker = Tracker.connect(None, tmp_path / "runs", create=False)
    runs = [r for e in tracker.experiments() for r in tracker.search_runs([e.experiment_id])]
    assert runs == []  # the baseline's run, empty, is gone


def test_ctrl_c_while_an_evaluation_is_logged_is_held_until_it_is_whole(tmp_path, monkeypatch):
    """A Ctrl-C between two seeds' metrics left some logged and said "nothing logged"."""
    import os

    from typer.testing import CliRunner

    from navbench.cli import app
    from navbench.evaluation.conditions import evaluation_metrics
    from navbench.tracking import Tracker

    real = Tracker.log_metrics
    calls = []

    def log_metrics(self, run_id, metrics):
        calls.append(run_id)
        if len(calls) == 1:  # the first condition's metrics: Ctrl-C before the next ones
            os.kill(os.getpid(), signal.SIGINT)
        return real(self, run_id, metrics)

    monkeypatch.setattr(Tracker, "log_metrics", log_metrics)
    args = ["evaluate", "--algo", "reactive", "--episodes", "2", "--obstacles", "0,6"]
    result = CliRunner().invoke(app, [*args, "--runs", str(tmp_path / "runs"), "-q"])
    assert result.exit_code == 130, result.output
    assert "finishing writing the results first" in result.output
    assert "evaluate stopped (Ctrl-C) once its results were logged" in result.output
    assert len(calls) == 2  # both conditions' metrics
    tracker = Tracker.connect(None, tmp_path / "runs", create=False)
    (run,) = [r for e in tracker.experiments() for r in tracker.search_runs([e.experiment_id])]
    assert run.info.status == "FINISHED" and len(evaluation_metrics(run.data.metrics)) == 2


def test_a_second_ctrl_c_while_the_results_are_logged_says_some_may_be(tmp_path, monkeypatch):
    """It raised in the middle of the logging and said "nothing logged"."""
    import os

    from typer.testing import CliRunner

    from navbench.cli import app
    from navbench.tracking import Tracker

    real = Tracker.log_metrics

    def log_metrics(self, run_id, metrics):
        os.kill(os.getpid(), signal.SIGINT)  # twice over the two conditions: stops at once
        return real(self, run_id, metrics)

    monkeypatch.setattr(Tracker, "log_metrics", log_metrics)
    args = ["evaluate", "--algo", "reactive", "--episodes", "2", "--obstacles", "0,6"]
    result = CliRunner().invoke(app, [*args, "--runs", str(tmp_path / "runs"), "-q"])
    assert result.exit_code == 130, result.output
    said = " ".join(result.output.split())
    assert "evaluate stopped (a second Ctrl-C) while its results were written" in said
    assert "its own run is deleted, nothing kept" in said  # a baseline's: discarded whole
    tracker = Tracker.connect(None, tmp_path / "runs", create=False)
    assert [r for e in tracker.experiments() for r in tracker.search_runs([e.experiment_id])] == []
