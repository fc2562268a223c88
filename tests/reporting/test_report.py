"""navbench report: the tables come from the evaluations, with intervals and the paper beside."""

import re

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.evaluation.stats import wilson_interval
from navbench.reporting.tables import SeedResult, success_cell

runner = CliRunner()

SPEC = {
    "env": {"max_steps": 25},
    "algo": {
        "name": "td3",
        "learning_starts": 50,
        "batch_size": 16,
        "buffer_size": 1000,
        "hidden": [16, 16],
    },
    "train": {"episodes": 8, "seeds": [0, 1], "validate_every": 0, "validation_episodes": 3},
    "tracking": {"experiment": "report-test"},
}


REPORT = ["report", "--experiment", "report-test", "--fault", "delay"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    out = folder / "runs"
    spec = folder / "spec.yaml"
    spec.write_text(yaml.safe_dump(SPEC))
    trained = runner.invoke(app, ["train", str(spec), "--out", str(out), "-q"])
    assert trained.exit_code == 0, trained.output
    run_id = next(
        line.split()[-1]
        for line in trained.output.splitlines()
        if line.startswith("finished MLflow run")
    )
    common = ["--episodes", "6", "--runs", str(out), "-q"]
    evaluations = [
        ["evaluate", run_id, "--obstacles", "100,150,200", "--out", str(folder / "e1")],
        ["evaluate", run_id, "--obstacles", "150", "--fault", "delay", "--fault-prob", "0.2"],
        ["evaluate", run_id, "--obstacles", "150", "--sensor-noise", "0.1"],
        [
            "evaluate",
            "--algo",
            "reactive",
            "--obstacles",
            "100,150,200",
            "--experiment",
            "report-test",
            "--out",
            str(folder / "e2"),
        ],
        # a second evaluation of the same baseline adds its condition to the same row
        [
            "evaluate",
            "--algo",
            "reactive",
            "--obstacles",
            "150",
            "--sensor-noise",
            "0.1",
            "--experiment",
            "report-test",
        ],
    ]
    for args in evaluations:
        result = runner.invoke(app, args + common)
        assert result.exit_code == 0, result.output
    report_dir = folder / "report"
    made = runner.invoke(
        app,  # Table 4 is runaway faults by default, the paper's: this store has delay ones
        [*REPORT, "--runs", str(out), "--out", str(report_dir)],
    )
    assert made.exit_code == 0, made.output
    return folder, out, run_id, report_dir


def test_tables_match_the_evaluation_csvs(store):
    folder, _, _, report_dir = store
    tables = pd.read_csv(report_dir / "tables.csv")
    summary = pd.read_csv(folder / "e1" / "summary.csv")
    baseline = pd.read_csv(folder / "e2" / "summary.csv")
    for n in (100, 150, 200):
        col = f"{n} obstacles"
        cell = tables[
            (tables["table"] == "table2_success")
            & (tables["run"] == "td3-train")
            & (tables["column"] == col)
        ].iloc[0]
        want = 100 * summary[summary["obstacles"] == n]["success_rate"].mean()
        assert cell["mean"] == pytest.approx(want, abs=1e-3)
        assert cell["seeds"] == 2 and cell["episodes"] == 12
        assert cell["low"] <= cell["mean"] <= cell["high"]
        paper = {100: 83.2, 150: 71.8, 200: 63.7}[n]  # the paper's TD3 row
        assert cell["paper"] == pytest.approx(paper)
        base = tables[
            (tables["table"] == "table2_success")
            & (tables["run"] == "reactive-evaluate")
            & (tables["column"] == col)
        ].iloc[0]
        assert base["mean"] == pytest.approx(
            100 * baseline[baseline["obstacles"] == n]["success_rate"].iloc[0], abs=1e-3
        )
        assert pd.isna(base["paper"])  # the paper has no baseline
    table4 = tables[tables["table"] == "table4_fault_success"]
    assert set(table4["column"]) == {"p = 0", "p = 0.2"}
    robust = tables[tables["table"] == "robustness_sensor_noise"]
    for run in ("td3-train", "reactive-evaluate"):
        assert set(robust[robust["run"] == run]["column"]) == {"std 0", "std 0.1"}
    assert (tables[tables["table"] == "table2_success"]["run"] == "reactive-evaluate").sum() == 3


def test_markdown_has_every_table_the_paper_and_the_run_ids(store):
    _, _, run_id, report_dir = store
    text = (report_dir / "report.md").read_text()
    for title in ("Table 2", "Table 3", "Table 4", "Robustness"):
        assert f"## {title}" in text
    assert "83.2" in text and run_id in text
    for png in (
        "training_reward",
        "training_success",
        "trajectory_100",
        "trajectory_150",
        "trajectory_200",
    ):
        data = (report_dir / f"{png}.png").read_bytes()
        assert data[:4] == b"\x89PNG" and f"({png}.png)" in text
    assert "Trajectories: row td3-train (seed 0), the only trained row." in text


def test_the_report_regenerates_the_same_tables(store):
    _, out, _, report_dir = store
    again = report_dir.parent / "again"
    result = runner.invoke(
        app,
        [
            *REPORT,
            "--runs",
            str(out),
            "--out",
            str(again),
            "--no-figures",
        ],
    )
    assert result.exit_code == 0, result.output
    assert (again / "tables.csv").read_text() == (report_dir / "tables.csv").read_text()


def test_bad_report_input(store, tmp_path):
    _, out, _, _ = store
    for args, needle in (
        (["--experiment", "nope"], "no experiment"),
        (["--experiment", "report-tset"], "; did you mean report-test?"),  # a typo
        (["--format", "pdf"], "--format"),
        (["--fault", "stuck"], "--fault"),
        # a baseline drives no policy: the error lists the trained rows to choose from
        (
            ["--experiment", "report-test", "--trajectory-row", "reactive-evaluate"],
            "choose one of: 'td3-train'",
        ),
    ):
        result = runner.invoke(
            app, ["report", "--runs", str(out), "--out", str(tmp_path / "r"), *args]
        )
        assert result.exit_code == 2 and needle in result.output, result.output
        assert result.output.count("\n") == 1, result.output  # one error line
    assert not (tmp_path / "r").exists()


def test_success_cells_bootstrap_across_seeds_and_wilson_for_one():
    import numpy as np

    one = [SeedResult("a", "0", {"success_rate": 0.8, "episodes": 10})]
    cell = success_cell(one, np.random.default_rng(0))
    low, high = wilson_interval(8, 10)
    assert (cell.mean, cell.low, cell.high) == pytest.approx((80.0, 100 * low, 100 * high))
    many = [
        SeedResult(str(i), str(i), {"success_rate": r, "episodes": 1000})
        for i, r in enumerate([0.70, 0.80, 0.90])
    ]
    cell = success_cell(many, np.random.default_rng(0))
    assert cell.mean == pytest.approx(80.0) and cell.seeds == 3 and cell.episodes == 3000
    # the seed-to-seed spread dominates: far wider than one seed's binomial noise
    assert 70.0 <= cell.low < 76.0 and 84.0 < cell.high <= 90.0


def test_the_same_results_get_the_same_interval_in_every_table():
    from navbench.reporting.tables import ReportRow, build_tables

    def seed(run: str, rate: float) -> SeedResult:
        return SeedResult(run, run[-1], {"success_rate": rate, "episodes": 1000.0})

    clean = [seed("s0", 0.81), seed("s1", 0.62), seed("s2", 0.74)]
    row = ReportRow("a-train", "dl-ddpg", "p", "train")
    row.conditions = {
        (100, "none", 0.0, 0.0): [seed("s0", 0.9), seed("s1", 0.85), seed("s2", 0.95)],
        (150, "none", 0.0, 0.0): clean,
        (150, "runaway", 0.1, 0.0): [seed("s0", 0.5), seed("s1", 0.4), seed("s2", 0.45)],
        (150, "none", 0.0, 0.1): [seed("s0", 0.6), seed("s1", 0.3), seed("s2", 0.5)],
    }
    t2, _, t4, robust, _ = build_tables([row], fault="runaway")
    cell = t2.cells["a-train"]["150 obstacles"]
    assert cell.low < cell.mean < cell.high  # a real bootstrap interval, not a point
    for other in (t4.cells["a-train"]["p = 0"], robust.cells["a-train"]["std 0"]):
        assert (other.mean, other.low, other.high) == (cell.mean, cell.low, cell.high)
    # and adding another row to the report does not move this row's intervals
    extra = ReportRow("b-train", "ddpg", "q", "train")
    extra.conditions = {(150, "none", 0.0, 0.0): [seed("t0", 0.5), seed("t1", 0.7)]}
    again = build_tables([extra, row], fault="runaway")[0].cells["a-train"]["150 obstacles"]
    assert (again.low, again.high) == (cell.low, cell.high)


def test_the_papers_table_4_stands_beside_runaway_faults_only():
    # the paper's Table 4 is runaway faults; `--fault delay` printed its numbers beside delay
    from navbench.reporting.tables import ReportRow, build_tables

    def seeds(rate):
        return [
            SeedResult(f"s{k}", str(k), {"success_rate": rate, "episodes": 100.0}) for k in (0, 1)
        ]

    row = ReportRow("dl-train", "dl-ddpg", "p", "train", "dl-ddpg")
    row.conditions = {
        (150, "none", 0.0, 0.0): seeds(0.9),
        (150, "delay", 0.1, 0.0): seeds(0.7),
        (150, "runaway", 0.1, 0.0): seeds(0.6),
    }
    delay = build_tables([row], fault="delay")[2].cells["dl-train"]
    runaway = build_tables([row], fault="runaway")[2].cells["dl-train"]
    assert delay["p = 0.1"].mean == 70.0 and runaway["p = 0.1"].mean == 60.0
    assert delay["p = 0.1"].paper is None and delay["p = 0"].paper is None
    assert runaway["p = 0"].paper == 81.2 and runaway["p = 0.1"].paper is not None
    # the Markdown's paper column stands where the paper has a number: not a column of "-"
    from navbench.reporting.report import to_markdown

    tables = {t.key: t for t in build_tables([row], fault="delay")}
    text = to_markdown([tables["table4_fault_success"], tables["robustness_sensor_noise"]], [row])
    assert "| paper" not in text and "| p = 0.1 (95 % CI; seeds, episodes) |" in text
    runaway_table = build_tables([row], fault="runaway")[2]
    assert runaway_table.shows_paper
    # without p = 0 nothing anchors the paper's columns (its first is its clean one): the
    # clean 81.2 stood beside p = 0.1 (a walk)
    del row.conditions[(150, "none", 0.0, 0.0)]
    row.conditions[(150, "runaway", 0.2, 0.0)] = seeds(0.5)
    shifted = build_tables([row], fault="runaway")[2].cells["dl-train"]
    assert [c.paper for c in shifted.values()] == [None, None]
    assert "| p = 0.1 (95 % CI; seeds, episodes) | paper |" in to_markdown([runaway_table], [row])


def test_no_run_vanishes_from_the_report(tmp_path):
    # runs share a name by default: the tables were keyed by it, so the later run overwrote
    import yaml

    from tests.conftest import invoke_ok
    from tests.tiny_specs import tiny_spec

    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(6, 3, 3, "names")))
    out = tmp_path / "runs"
    for seeds, episodes in (("0", 6), ("1", 6), ("0", 6), ("2", 7)):
        invoke_ok("train", spec, "--seeds", seeds, "--episodes", episodes, "--out", out, "-q")
        invoke_ok("evaluate", "latest", "--episodes", "3", "--obstacles", "0", "--runs", out, "-q")
    invoke_ok(
        "report", "--experiment", "names", "--runs", out, "--out", tmp_path / "r", "--no-figures"
    )
    text = (tmp_path / "r" / "report.md").read_text()
    table2 = text.split("## Table 3")[0]
    rows = [line for line in table2.splitlines() if line.startswith("| td3-train")]
    # seeds 0 and 1 of one configuration; seed 0 trained again; 7 episodes is another config
    assert len(rows) == 3 and len({r.split(" |")[0] for r in rows}) == 3
    seeds = sorted(int(r.split("; ")[1].split(",")[0]) for r in rows)
    assert seeds == [1, 1, 2]


def test_intervals_stay_honest_at_the_edges_and_empty_tables_say_what_to_run(tmp_path):
    import yaml

    from navbench.reporting.tables import ReportRow, build_tables, success_cell
    from tests.conftest import invoke_ok
    from tests.tiny_specs import tiny_spec

    # 0 successes in 150 episodes over 3 seeds printed 0.0 [0.0, 0.0]
    zero = [SeedResult(f"s{k}", str(k), {"success_rate": 0.0, "episodes": 50.0}) for k in range(3)]
    cell = success_cell(zero, np.random.default_rng(0))
    low, high = wilson_interval(0, 150)
    assert (cell.low, cell.high) == pytest.approx((100 * low, 100 * high)) and cell.high > 1.0
    row = ReportRow("a", "td3", "r", "train")
    row.conditions = {(100, "none", 0.0, 0.0): zero}
    t4 = build_tables([row], fault="runaway")[2]
    assert t4.empty and "--fault runaway --fault-prob" in t4.empty_hint
    # one seed: the completion-time interval is the evaluation's own, not a point
    spec = tmp_path / "room.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(6, 3, 3, "edges")))
    out = tmp_path / "runs"
    common = ["--obstacles", "0", "--episodes", "30", "--runs", out, "--experiment", "edges"]
    invoke_ok("evaluate", "--algo", "reactive", "--env-from", spec, *common)
    invoke_ok(
        "report", "--experiment", "edges", "--runs", out, "--out", tmp_path / "r", "--no-figures"
    )
    text = (tmp_path / "r" / "report.md").read_text()
    table3 = text.split("## Table 3")[1].split("##")[0]
    mean, low, high = (float(x) for x in re.findall(r"\| (\S+) \[(\S+), (\S+)\]", table3)[0])
    assert low < mean < high
    # the room's own count (0 here), not the paper's 150 that this 24 m room cannot hold
    assert "Nothing evaluated for this table yet: `navbench evaluate RUN --obstacles 0 " in text


def _run(run_id, name, params, tags, kind="train", metrics=None):
    from types import SimpleNamespace

    info = SimpleNamespace(run_id=run_id, run_name=name)
    tags = {"navbench.kind": kind, **tags}
    data = SimpleNamespace(params=params, tags=tags, metrics=metrics or {})
    return SimpleNamespace(info=info, data=data)


def _seed(run_id, parent, seed, evaluated=True):
    tags = {"mlflow.parentRunId": parent, "seed": seed}
    metrics = {"eval/obstacles_100/none_0/noise_0/success_rate": 0.9} if evaluated else {}
    return _run(run_id, f"s{seed}", {}, tags, "seed", metrics)


def test_a_report_group_merges_runs_whatever_their_names_and_devices():
    from navbench.reporting.tables import training_row_keys

    cpu = {"algo.name": "td3", "train.device": "cpu", "train.seeds": "[0]"}
    gpu = {**cpu, "train.device": "cuda", "train.seeds": "[1]"}
    other_lr = {**cpu, "algo.actor_lr": "0.001", "train.seeds": "[2]"}
    group = {"navbench.group": "paper/td3"}
    runs = [
        _run("a", "td3-train", cpu, {}),  # seed 0 on a CPU machine
        _run("b", "td3-train", gpu, {}),  # seed 1 on a GPU: the same configuration
        _run("c", "td3-lr", other_lr, {}),  # another name and spec: a row of its own
        _run("d", "td3-x", cpu, group),
        _run("e", "td3-y", other_lr, group),  # grouped with d despite name and spec
        _run("f", "td3-z", cpu, group),  # seed 0 again in the group: reported, not averaged
        *[_seed(f"{p}s", p, s) for p, s in zip("abcdef", "012020", strict=True)],
    ]
    keys = training_row_keys(runs)
    assert keys["a"] == keys["b"] and keys["c"] != keys["a"]
    assert keys["d"] == keys["e"] != keys["f"] and keys["d"] != keys["a"]
    # a killed worker's run of seed 1, never evaluated, takes no seed's place
    killed = [_run("k", "td3-train", gpu, {}), _seed("ks", "k", "1", evaluated=False)]
    keys = training_row_keys([*killed, *runs])
    assert keys["k"] == keys["a"] == keys["b"]


def test_a_row_lists_only_the_training_runs_that_gave_it_seeds():
    """A row's run list leaves out a run of its configuration that was stopped before any
    evaluation (seen: a campaign's retrained-then-stopped run listed beside the one that
    gave every seed)."""
    from types import SimpleNamespace

    from navbench.reporting.tables import collect

    params = {"algo.name": "td3", "train.seeds": "[0]"}
    runs = [
        _run("stopped", "td3-train", params, {"algo": "td3"}),
        _seed("stopped-s0", "stopped", "0", evaluated=False),
        _run("done", "td3-train", params, {"algo": "td3"}),
        _seed("done-s0", "done", "0"),
    ]
    tracker = SimpleNamespace(
        experiment_by_name=lambda name: SimpleNamespace(experiment_id="1"),
        search_runs=lambda ids, order_by=None: runs,
    )
    (row,) = collect(tracker, "x")
    assert row.run_ids == ["done"] and row.run_id == "done"
    # in a report group the runs may have other names: the row takes the kept run's
    group = {"algo": "td3", "navbench.group": "g"}
    runs[0] = _run("stopped", "td3-old", params, group)
    runs[2] = _run("done", "td3-new", params, {**group, "navbench.variant": "td3"})
    (row,) = collect(tracker, "x")
    assert (row.run_ids, row.label) == (["done"], "td3-new")


def test_an_empty_table_2_or_3_says_what_to_run_not_two_backticks():
    from navbench.reporting.report import to_markdown
    from navbench.reporting.tables import ReportRow, build_tables

    row = ReportRow("a", "td3", "r", "train")
    stressed = [SeedResult("s", "0", {"success_rate": 0.5, "episodes": 10.0})]
    row.conditions = {(150, "runaway", 0.1, 0.0): stressed}  # no clean condition at all
    text = to_markdown(build_tables([row]), [row])
    table3 = text.split("## Table 3")[1].split("##")[0]
    assert "Nothing evaluated for this table yet: `navbench evaluate RUN`." in table3
    assert "``" not in text


def test_many_training_curves_each_get_their_own_look_and_the_legend_covers_none():
    from navbench.reporting.plots import training_curves_figure

    episodes = np.arange(50.0)
    curves = {f"run-{k}": [(episodes, np.full(50, k / 12))] for k in range(12)}
    fig = training_curves_figure(curves, "success", "twelve runs", window=5)
    (ax,) = fig.axes
    looks = [(line.get_color(), line.get_linestyle()) for line in ax.get_lines()]
    assert len(looks) == 12 and len(set(looks)) == 12  # ddpg-preset and dl-td3 were both blue
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.get_window_extent().x1  # beside the axes, over no curve


def test_an_empty_fault_table_in_a_small_room_advises_a_count_that_fits_it():
    """The quick room (0 / 6 / 12 obstacles) was told to run --obstacles 150 (64 sites)."""
    from navbench.reporting.tables import ReportRow, build_tables

    row = ReportRow("quick-train", "dl-ddpg", "r", "train")
    one = [SeedResult("s", "0", {"success_rate": 0.9, "episodes": 200.0})]
    row.conditions = {(n, "none", 0.0, 0.0): one for n in (0, 6, 12)}
    _, _, faults, noise, *_ = build_tables([row])
    assert faults.empty and "--obstacles 12 --fault runaway" in faults.empty_hint
    assert "at 12 obstacles" in faults.title
    assert noise.empty and "--obstacles 12 --sensor-noise" in noise.empty_hint
    paper = ReportRow("paper-train", "td3", "p", "train")
    paper.conditions = {(n, "none", 0.0, 0.0): one for n in (100, 200)}
    assert "--obstacles 150" in build_tables([paper])[2].empty_hint  # the paper's room
