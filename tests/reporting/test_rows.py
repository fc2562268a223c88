"""The report's rows: one value per agent and condition, labels that say what differs."""

import re

import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from tests.tiny_specs import tiny_spec

runner = CliRunner()
EXPERIMENT = "rows-test"


def _train(folder, out, episodes):
    spec = tiny_spec(episodes, 0, 2, EXPERIMENT)
    spec["train"]["seeds"] = [0]
    path = folder / f"spec{episodes}.yaml"
    path.write_text(yaml.safe_dump(spec))
    result = runner.invoke(app, ["train", str(path), "--runs", str(out), "-q"])
    assert result.exit_code == 0, result.output
    return re.search(r"finished MLflow run (\w+)", result.output)[1]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """Two trainings of one name (8 and 9 episodes): the first evaluated clean at 2 obstacles
    (4 episodes), then again with runaway faults at p = 0 and 0.5 (6 episodes); the second
    clean (4 episodes), then again with 2, then at runaway p = 0 (the clean condition) with 1;
    the reactive baseline with 4, 2, then 3; a report (``.markdown``) and the warnings the
    evaluations gave (``.warned``)."""
    import warnings
    from types import SimpleNamespace

    folder = tmp_path_factory.mktemp("rows")
    out = folder / "runs"
    first, second = _train(folder, out, 8), _train(folder, out, 9)
    common = ["--obstacles", "2", "--runs", str(out), "-q"]
    reactive = ["--algo", "reactive", "--experiment", EXPERIMENT]
    with warnings.catch_warnings(record=True) as warned:
        warnings.simplefilter("always")
        for args in (
            [first, "--episodes", "4"],
            [first, "--episodes", "6", "--fault", "runaway", "--fault-probs", "0,0.5"],
            [second, "--episodes", "4"],
            [second, "--episodes", "2"],
            [second, "--episodes", "1", "--fault", "runaway", "--fault-probs", "0"],
            [*reactive, "--episodes", "4"],
            [*reactive, "--episodes", "2"],
            [*reactive, "--episodes", "3"],
        ):
            result = runner.invoke(app, ["evaluate", *args, *common])
            assert result.exit_code == 0, result.output
    target = folder / "report"
    args = ["report", "--experiment", EXPERIMENT, "--runs", str(out), "--out", str(target)]
    result = runner.invoke(app, [*args, "--no-figures"])
    assert result.exit_code == 0, result.output
    messages = [str(w.message) for w in warned if "in reports" in str(w.message)]
    return SimpleNamespace(markdown=(target / "report.md").read_text(), warned=messages)


def _cells(markdown, title_start, label):
    """The cells of row ``label`` in the table whose title starts with ``title_start``."""
    section = markdown.split(f"## {title_start}")[1].split("\n## ")[0]
    line = next(ln for ln in section.splitlines() if ln.startswith(f"| {label} |"))
    return [c.strip() for c in line.strip("|").split("|")][1:]


def test_a_condition_evaluated_twice_has_one_value_in_every_table(report):
    """Seen: Table 2 showed the 4-episode clean evaluation and Table 4's p = 0 column the
    6-episode one of the same agent and condition; both now show the newer one, and the
    report says which evaluation it used."""
    report = report.markdown
    label = "td3-train (episodes 8)"
    clean = _cells(report, "Table 2", label)[0]
    at_zero = _cells(report, "Table 4", label)[0]
    assert clean.endswith("; 1, 6") and clean == at_zero
    assert "`obstacles_2/none_0/noise_0` (4 episodes a seed)" in report
    later = "later as `obstacles_2/runaway_0/noise_0` (6 episodes a seed); every table uses"
    assert later in report


def test_rows_of_one_name_are_told_apart_by_what_differs(report):
    """Seen: ``td3-train [183a5a93]`` and ``td3-train [0f2c11de]``, told apart by run id."""
    report = report.markdown
    assert "| td3-train (episodes 9) |" in report
    assert not re.search(r"td3-train[^|\n]*\[[0-9a-f]{8}\]", report)


def test_a_smaller_evaluation_replacing_a_larger_one_is_said_at_evaluate_and_in_the_report(
    report,
):
    """Seen in a walk: a 4-episode ``--videos`` check replaced a 20-episode evaluation without
    a word, and the report's cell showed the 4 beside other rows' 20. A fault at p = 0 is the
    clean condition, so its smaller evaluation replaces the clean one too (a review)."""
    tail = (
        " (a report uses each condition's newest evaluation; Ctrl-C keeps the earlier,"
        " --episodes 4 keeps rows comparable)"
    )
    assert report.warned == [
        f"2 obst.: 2 episodes a seed will replace the earlier 4 in reports{tail}",
        f"2 obst.: 1 episode a seed will replace the earlier 4 in reports{tail}",
    ]  # said before they play; a training run's seeds (a baseline's run is its own)
    assert _cells(report.markdown, "Table 2", "td3-train (episodes 9)")[0].endswith("; 1, 1")
    notes = report.markdown.split("## Which evaluation each number uses")[1]
    assert (
        "- td3-train (episodes 9): 2 obst.: seed 0 evaluated with 4 episodes, later with 1;"
        " every table uses the later (evaluate again with --episodes 4" in notes
    )
    assert "later with 2" not in notes  # neither the seed's nor the baseline's 2 stands now
    assert "- reactive-evaluate: 2 obst.: evaluated with 4 episodes, later with 3;" in notes
    assert "td3-train (episodes 8): 2 obst.: seed" not in notes  # 4 then 6: more, no note


def test_rows_of_one_configuration_keep_the_run_id():
    from navbench.reporting.rows import ReportRow, distinct_labels

    rows = [ReportRow("td3-train", "td3", rid, "train") for rid in ("aaaaaaaa11", "bbbbbbbb22")]
    rows.append(ReportRow("td3-train", "td3", "cccccccc33", "train"))
    same = {"train.episodes": "8", "algo.name": "td3"}
    settings = {"aaaaaaaa11": same, "bbbbbbbb22": same, "cccccccc33": {**same, "env.name": "X"}}
    labels = [r.label for r in distinct_labels(rows, settings)]
    assert labels == [
        "td3-train (world -) [aaaaaaaa]",
        "td3-train (world -) [bbbbbbbb]",
        "td3-train (world X)",
    ]


def test_a_statistic_a_newer_evaluation_left_undefined_is_not_the_older_ones(tmp_path):
    """Evaluated again, a seed with no success logs no completion time (NaN is not logged):
    the older evaluation's time must not stand beside the newer success rate (a real store)."""
    import time

    from navbench.evaluation.conditions import Condition
    from navbench.reporting.rows import ReportRow, seed_conditions
    from navbench.tracking import Tracker

    tracker = Tracker(f"sqlite:///{tmp_path / 'mlflow.db'}")
    run_id = tracker.start_run(tracker.experiment_id("stale"), "seed", {}, {})
    cond = Condition(150, "none", 0.0, 0.0)
    first = {"episodes": 10, "success_rate": 0.5, "mean_time_s": 31.0, "other_stat": 1.0}
    tracker.log_metrics(run_id, [(cond.metric(k), v, 0) for k, v in first.items()])
    time.sleep(0.01)  # the second evaluation's stamp is later
    second = {"episodes": 20, "success_rate": 0.0, "other_stat": 2.0}
    tracker.log_metrics(run_id, [(cond.metric(k), v, 0) for k, v in second.items()])
    tracker.log_metrics(run_id, [("episode_return", 5.0, 3)])  # a training metric, not an eval's
    run = tracker.get_run(run_id)
    stats = seed_conditions(tracker, run, ReportRow("x", "td3", run_id, "train"))
    assert stats == {cond: second}


def test_a_baseline_tagged_with_an_old_world_label_shares_the_row_of_todays(tmp_path):
    """Labels written up to 0.3.0 said ``arena_size=None`` for a map world; an evaluation made
    since (without it) is the same world, so the baseline stays one row, one world."""
    from navbench.evaluation.conditions import Condition
    from navbench.evaluation.world_label import EVAL_ENV_TAG
    from navbench.reporting.rows import collect
    from navbench.tracking import KIND_TAG, Tracker

    tracker = Tracker(f"sqlite:///{tmp_path / 'mlflow.db'}")
    experiment = tracker.experiment_id("worlds")
    world = "navbench/IndoorNavMap-v0 n_pedestrians=4"
    for label, map_ in ((world.replace(" n_", " arena_size=None n_"), "depot"), (world, "willow")):
        tags = {KIND_TAG: "baseline", "algo": "oracle", EVAL_ENV_TAG: label}
        run_id = tracker.start_run(experiment, "oracle-evaluate", tags, {})
        cond = Condition(0, "none", 0.0, 0.0, map_)
        stats = {"episodes": 3.0, "success_rate": 1.0}
        tracker.log_metrics(run_id, [(cond.metric(k), v, 0) for k, v in stats.items()])
    (row,) = collect(tracker, "worlds")
    assert row.worlds == {world} and row.maps() == ["depot", "willow"]
