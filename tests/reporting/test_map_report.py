"""Real buildings through the whole pipeline: train on a map, evaluate on each of its maps and on
one never trained on, report one column and table per map and a pooled one."""

import re

import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.evaluation.conditions import POOLED, Condition, map_label, parse_metric
from navbench.reporting.outcomes import read_outcomes_csv, write_outcomes_csv
from navbench.reporting.pooling import uneven_pools
from navbench.reporting.rows import ReportRow, SeedResult, pooled_conditions, training_maps

runner = CliRunner()
EXPERIMENT = "maps-test"


def _spec(folder):
    spec = {
        "env": {"name": "navbench/IndoorNavMap-v0", "map": "depot", "max_steps": 400},
        "algo": {"name": "td3", "learning_starts": 5000, "batch_size": 16, "hidden": [16, 16]},
        "train": {"episodes": 2, "seeds": [0, 1], "validate_every": 0, "validation_episodes": 2},
        "tracking": {"experiment": EXPERIMENT},
    }
    path = folder / "maps.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """TD3 trained on the depot, evaluated there (3 episodes, clean and sensor noise 0.1) and
    on the Willow office it never saw; the oracle on both; the report."""
    folder = tmp_path_factory.mktemp("maps")
    out = folder / "runs"
    result = runner.invoke(app, ["train", str(_spec(folder)), "--runs", str(out), "-q"])
    assert result.exit_code == 0, result.output
    run = re.search(r"finished MLflow run (\w+)", result.output)[1]
    common = ["--episodes", "3", "--runs", str(out), "-q"]
    for args in (
        [run, "--sensor-noise", "0,0.1"],
        [run, "--maps", "willow"],
        ["--algo", "oracle", "--env-from", run, "--maps", "depot,willow"],
    ):
        result = runner.invoke(app, ["evaluate", *args, *common])
        assert result.exit_code == 0, result.output
    target = folder / "report"
    args = ["report", "--experiment", EXPERIMENT, "--runs", str(out), "--out", str(target)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return target


def _header(markdown, title_start):
    section = markdown.split(f"## {title_start}")[1].split("\n## ")[0]
    return next(ln for ln in section.splitlines() if ln.startswith("| run |"))


def test_table_2_has_a_column_per_map_and_the_pooled_one(report):
    markdown = (report / "report.md").read_text()
    header = _header(markdown, "Table 2")
    for place in ("depot", "willow", POOLED):
        assert f"| {place} (95 % CI" in header
    assert "obstacles" not in header  # a map world has no cylinder counts
    assert "paper" not in header  # nor a paper figure: no column of "-" beside each map's
    oracle = next(ln for ln in markdown.splitlines() if ln.startswith("| oracle-evaluate |"))
    assert "100.0" in oracle and "; 1, 6 |" in oracle  # pooled: the 3 + 3 episodes of its maps


def test_the_maps_a_row_never_trained_on_are_named(report):
    markdown = (report / "report.md").read_text()
    assert "## Maps never trained on" in markdown
    assert "- td3-train (trained on depot): willow" in markdown
    assert "trained on maps: depot" in markdown
    logged = {"env.map": "['depot', 'maps/office.yaml']"}  # a list, as MLflow logs it
    assert training_maps(logged) == ("depot", "office") and training_maps({}) == ()


def test_each_map_and_the_pooled_one_gets_its_own_noise_table(report):
    markdown = (report / "report.md").read_text()
    for place in ("depot", "willow", POOLED):
        assert f"## Robustness: success rate (%) at {place} versus sensor-noise std" in markdown
    noise = _header(markdown, "Robustness: success rate (%) at depot")
    assert "std 0.1" in noise
    assert "navbench evaluate RUN --maps depot --fault runaway" in markdown


def test_the_report_draws_each_map_it_can_with_the_path(report):
    for name in ("depot", "willow"):
        assert (report / f"trajectory_{name}.png").stat().st_size > 10_000


def test_a_map_conditions_key_reads_back_and_keeps_the_paper_repr():
    cond = Condition(0, "none", 0.0, 0.05, "willow")
    assert cond.key == "obstacles_0/none_0/noise_0.05/map_willow"
    assert parse_metric(cond.metric("success_rate")) == (cond, "success_rate")
    assert cond.label == "willow, noise 0.05"
    # the lattice's conditions keep the plain 4-tuple repr the published intervals are seeded from
    assert repr(Condition(150, "runaway", 0.1, 0.0)) == "(150, 'runaway', 0.1, 0.0)"
    # and are their plain 4-tuples as dictionary keys (navbench 0.2's, a user's)
    assert {(150, "none", 0.0, 0.0): 1}[Condition(150, "none", 0.0, 0.0)] == 1
    assert Condition(0, "none", 0.0, 0.05) != cond
    assert (
        map_label("some/dir/office.yaml") == "office" and map_label("tb3-sandbox") == "tb3-sandbox"
    )


def _seed(run, rate, episodes, time, seed="0"):
    stats = {"success_rate": rate, "episodes": episodes, "mean_time_s": time}
    return SeedResult(run, seed, stats)


def test_pooling_weights_each_maps_time_by_its_successes():
    depot, office = (
        Condition(0, "none", 0.0, 0.0, "depot"),
        Condition(0, "none", 0.0, 0.0, "office"),
    )
    pooled = pooled_conditions(
        {depot: [_seed("r", 1.0, 20, 20.0)], office: [_seed("r", 0.25, 20, 60.0)]}
    )
    (result,) = pooled[depot._replace(map=POOLED)]
    assert result.stats["episodes"] == 40
    assert result.stats["success_rate"] == pytest.approx((20 + 5) / 40)
    assert result.stats["mean_time_s"] == pytest.approx((20 * 20 + 5 * 60) / 25)
    alone = pooled_conditions({depot: [_seed("r", 1.0, 10, 20.0)]})
    assert alone == {}  # one map: nothing to pool
    row = ReportRow("x", "td3", "r", "train", conditions={depot: [_seed("r", 1.0, 10, 20.0)]})
    assert set(row.by_condition()) == {depot}


def test_a_seed_whose_maps_had_different_episode_counts_is_not_pooled_and_named():
    # a later 4-episode check of the depot beside the office's 20: its pool would weigh the
    # depot 4/24 where other rows weigh it 1/2, so "all maps" leaves that seed out and says so
    maps = ("depot", "office", "lab")
    depot, office, lab = (Condition(0, "none", 0.0, 0.0, m) for m in maps)
    counts = {"2": (4, 20, 20), "10": (20, 20, 8), "1": (20, 20, 20)}  # seed: per map
    conds = {
        cond: [_seed(f"run{s}", 1.0, n[i], 20.0, seed=s) for s, n in counts.items()]
        for i, cond in enumerate((depot, office, lab))
    }
    (result,) = pooled_conditions(conds)[depot._replace(map=POOLED)]
    assert (result.seed, result.stats["episodes"]) == ("1", 60)
    (line,) = uneven_pools(conds)
    assert line.startswith("all maps: not pooled where the maps were played with different")
    each = "(seed 2: depot 4, office 20, lab 20; seed 10: depot 20, office 20, lab 8:"
    assert each in line and "one --episodes" in line  # each seed's own counts, 2 before 10
    even = {c: [r for r in res if r.seed == "1"] for c, res in conds.items()}
    assert uneven_pools(even) == []


def test_a_baselines_maps_evaluated_in_runs_of_their_own_are_pooled():
    # a baseline's row keeps each condition's newest run: `--maps depot` and later
    # `--maps office` are two runs, which pooling by run id never joined (a review)
    depot, office = (Condition(0, "none", 0.0, 0.0, m) for m in ("depot", "office"))
    conds = {depot: [_seed("a", 1.0, 20, 20.0, "-")], office: [_seed("b", 0.5, 20, 60.0, "-")]}
    assert pooled_conditions(conds) == {}  # a training row's seeds: runs that played both
    (result,) = pooled_conditions(conds, "seed")[depot._replace(map=POOLED)]
    assert result.stats["episodes"] == 40 and result.stats["success_rate"] == 0.75
    row = ReportRow("oracle", "oracle", "a", "baseline", conditions=conds)
    assert depot._replace(map=POOLED) in row.by_condition()


def test_pooled_spl_weights_each_map_by_its_solvable_episodes():
    # SPL is a mean over the solvable episodes: 100 of 100 at 0.8 and 50 of 100 at 0.2 pool
    # to (100 x 0.8 + 50 x 0.2) / 150, not to the mean of 0.8 and 0.2
    depot, office = (Condition(0, "none", 0.0, 0.0, m) for m in ("depot", "office"))
    stats = [{"episodes": 100, "spl": spl, "solvable_rate": s} for spl, s in ((0.8, 1), (0.2, 0.5))]
    pooled = pooled_conditions(
        {depot: [SeedResult("r", "0", stats[0])], office: [SeedResult("r", "0", stats[1])]}
    )
    (result,) = pooled[depot._replace(map=POOLED)]
    assert result.stats["spl"] == pytest.approx(90 / 150)


def test_outcomes_with_maps_round_trip_and_files_without_the_column_still_load(report, tmp_path):
    from navbench.reporting.outcomes import RowOutcomes

    row = RowOutcomes("td3", "td3", "td3", 0.0, "")
    row.add(Condition(0, "none", 0.0, 0.0, "depot"), "0", "SCT", 1)
    row.add(Condition(0, "none", 0.0, 0.0, "willow"), "0", "SS", 1)
    path = write_outcomes_csv(tmp_path / "outcomes.csv", [row])
    (back,) = read_outcomes_csv(path)
    assert back.conditions == row.conditions
    lattice = RowOutcomes("td3", "td3", "td3", 0.0, "")
    lattice.add(Condition(150, "none", 0.0, 0.0), "0", "SC", 1)
    plain = write_outcomes_csv(tmp_path / "plain.csv", [lattice])
    assert "map" not in plain.read_text().splitlines()[0].split(",")
    assert read_outcomes_csv(plain)[0].conditions == lattice.conditions


def test_the_report_splits_each_maps_success_by_detour(report):
    markdown = (report / "report.md").read_text()
    header = _header(markdown, "Success (%) by detour")
    for place in ("depot", "willow"):
        assert f"| {place}, path/line < 1.1 (95 % CI" in header
    section = markdown.split("## Success (%) by detour")[1].split("\n## ")[0]
    oracle = next(ln for ln in section.splitlines() if ln.startswith("| oracle-evaluate |"))
    counts = [int(m) for m in re.findall(r"; 1, (\d+)", oracle)]
    assert sum(counts) == 6  # each map's 3 scenarios fall in one class or another


def _saved_map(folder, building):
    """The depot's map saved as ROS ``map_saver`` names it: ``<building>/map.yaml``."""
    from navbench.envs.mapworld.config import MAPS_DIR

    target = folder / building
    target.mkdir(parents=True)
    (target / "map.pgm").write_bytes((MAPS_DIR / "depot" / "depot.pgm").read_bytes())
    text = (MAPS_DIR / "depot" / "depot.yaml").read_text().replace("depot.pgm", "map.pgm")
    (target / "map.yaml").write_text(text)
    return target / "map.yaml"


def test_a_map_yaml_is_named_by_its_folder_and_old_names_still_find_it():
    from navbench.evaluation.conditions import legacy_map_label, legacy_renames, map_entry

    assert map_label("buildings/office/map.yaml") == "office"
    assert map_label("buildings/office/office.yaml") == "office"
    # the entry as written names it, wherever the command runs (a bare map.yaml: map)
    assert map_label("map.yaml") == map_label("../map.yaml") == "map"
    assert map_label("../site/map.yaml") == "site"
    # evaluations logged before were keyed 'map': the same file is still found by that name
    assert legacy_map_label("a/office/map.yaml") == "map"
    assert map_entry(["a/office/map.yaml", "depot"], "map") == "a/office/map.yaml"
    with pytest.raises(ValueError, match="not one of"):  # two such files: which one is unknown
        map_entry(["a/office/map.yaml", "b/depot/map.yaml"], "map")
    assert legacy_renames(["a/office/map.yaml", "depot"]) == {"map": "office"}
    assert legacy_renames(["a/office/map.yaml", "b/depot/map.yaml"]) == {}


def test_a_rows_results_under_the_old_name_join_todays():
    """A run evaluated as 'map' before and as 'office' since had both columns, and pooled the
    one map twice in "all maps"."""
    from navbench.reporting.rows import _join_renamed

    row = ReportRow("r", "td3", "id", "train", trained_on=("office", "depot"))
    row.renamed_maps = {"map": "office"}
    row.conditions = {
        Condition(0, "none", 0.0, 0.0, "map"): [_seed("a", 1.0, 5, 9.0), _seed("b", 0.0, 5, 0.0)],
        Condition(0, "none", 0.0, 0.0, "office"): [_seed("a", 0.2, 5, 9.0)],
        Condition(0, "none", 0.0, 0.0, "depot"): [_seed("a", 0.0, 5, 0.0)],
    }
    _join_renamed(row)
    office = row.conditions[Condition(0, "none", 0.0, 0.0, "office")]
    assert [(r.run_id, r.stats["success_rate"]) for r in office] == [("a", 0.2), ("b", 0.0)]
    assert row.maps() == ["depot", "office"] and row.unseen_maps() == []
    assert row.notes == [
        "results logged as map `map` before 2026-12-25 are read as office's, the map.yaml it"
        " trained on (an evaluation then on another map.yaml was `map` too: evaluate again to"
        " be sure)"
    ]


def test_two_buildings_saved_as_map_yaml_are_two_columns(tmp_path):
    """ROS saves every building as map.yaml: they were one condition 'map' (refused together,
    and evaluated apart each replaced the other in the report)."""
    first, second = _saved_map(tmp_path, "east-wing"), _saved_map(tmp_path, "west-wing")
    out, experiment = tmp_path / "runs", "saved-maps"
    spec = tmp_path / "world.yaml"
    spec.write_text(yaml.safe_dump({"env": {"name": "navbench/IndoorNavMap-v0", "map": "depot"}}))
    common = ["--episodes", "2", "--runs", str(out), "--experiment", experiment, "-q"]
    for maps in (f"{first},{second}", str(second)):  # together, then one again on its own
        args = ["evaluate", "--algo", "oracle", "--env-from", str(spec)]
        result = runner.invoke(app, [*args, "--maps", maps, *common])
        assert result.exit_code == 0, result.output
    target = tmp_path / "report"
    args = ["report", "--experiment", experiment, "--runs", str(out), "--out", str(target)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    header = _header((target / "report.md").read_text(), "Table 2")
    assert "| east-wing (95 % CI" in header and "| west-wing (95 % CI" in header
    assert "| map (95 % CI" not in header


def _saved_willow(folder, building):
    """The Willow office saved as ``<building>/map.yaml``."""
    from navbench.envs.mapworld.config import MAPS_DIR

    target = folder / building
    target.mkdir(parents=True)
    source = MAPS_DIR / "willow"
    text = (source / "willow-full.yaml").read_text()
    image = yaml.safe_load(text)["image"]
    (target / "map.pgm").write_bytes((source / image).read_bytes())
    (target / "map.yaml").write_text(text.replace(image, "map.pgm"))
    return target / "map.yaml"


def _trained_on_east_wing(folder, monkeypatch, seeds="0"):
    """The id of a tiny TD3 run trained, from ``folder``, on the depot saved as
    ``east-wing/map.yaml``."""
    monkeypatch.chdir(folder)
    _saved_map(folder, "east-wing")
    spec = yaml.safe_load(_spec(folder).read_text())
    spec["env"]["map"] = "east-wing/map.yaml"
    (folder / "maps.yaml").write_text(yaml.safe_dump(spec))
    result = runner.invoke(app, ["train", "maps.yaml", "--seeds", seeds, "-q"])
    assert result.exit_code == 0, result.output
    return re.search(r"finished MLflow run (\w+)", result.output)[1]


def test_a_name_stands_for_one_map_of_a_run_and_names_its_own_map(tmp_path, monkeypatch):
    """Seen in a walk: evaluated on another building's east-wing/map.yaml, a run trained on
    its own east-wing scored 0 % there under its own map's name; and the report's hint
    `--maps east-wing` was refused as no such file."""
    run = _trained_on_east_wing(tmp_path, monkeypatch)
    from navbench.tracking import Tracker

    tags = Tracker.connect(None, tmp_path / "runs", create=False).get_run(run).data.tags
    own = tmp_path.resolve() / "east-wing" / "map.yaml"  # the file read, wherever typed
    assert re.fullmatch(rf"[0-9a-f]{{12}} {re.escape(str(own))}", tags["navbench.map/east-wing"])
    common = ["--episodes", "2", "--no-spl", "-q"]
    result = runner.invoke(app, ["evaluate", run, "--maps", "east-wing", *common])
    assert result.exit_code == 0, result.output  # the name its tables give its own map
    _saved_willow(tmp_path / "siteB", "east-wing")
    result = runner.invoke(app, ["evaluate", run, "--maps", "siteB/east-wing/map.yaml", *common])
    assert result.exit_code == 2, result.output
    assert (
        f"--maps: siteB/east-wing/map.yaml is named east-wing in tables, as {own}, another map"
        " this run trained or was evaluated on; rename its file (a map.yaml: its folder)"
        in " ".join(result.output.split())
    )
    # typed as its own entry, but read from another folder: another building, refused too
    monkeypatch.chdir(tmp_path / "siteB")
    args = ["evaluate", run, "--maps", "east-wing/map.yaml", "--runs", str(tmp_path / "runs")]
    result = runner.invoke(app, [*args, *common])
    assert result.exit_code == 2 and "another map this run" in result.output, result.output
    monkeypatch.chdir(tmp_path)
    _saved_willow(tmp_path, "office")
    result = runner.invoke(app, ["evaluate", run, "--maps", "office/map.yaml", *common])
    assert result.exit_code == 0, result.output
    _saved_map(tmp_path / "siteC", "office")  # another office: the depot's cells
    result = runner.invoke(app, ["evaluate", run, "--maps", "siteC/office/map.yaml", *common])
    office = tmp_path.resolve() / "office" / "map.yaml"
    assert result.exit_code == 2 and f"as {office}, another" in " ".join(result.output.split())
    # the same file edited (a wall drawn in): played, with a warning, and tagged anew
    yaml_text = (tmp_path / "office" / "map.yaml").read_text()
    (tmp_path / "office" / "map.yaml").write_text(
        yaml_text.replace("resolution: 0.1", "resolution: 0.11")
    )
    with pytest.warns(UserWarning, match=r"office/map.yaml changed since this run last played"):
        result = runner.invoke(app, ["evaluate", run, "--maps", "office/map.yaml", *common])
    assert result.exit_code == 0, result.output
    # its training map, as it was when trained (tagged then), not as the file is now
    _saved_willow(tmp_path / "moved", "east-wing")
    for name in ("map.yaml", "map.pgm"):
        (tmp_path / "east-wing" / name).write_bytes(
            (tmp_path / "moved/east-wing" / name).read_bytes()
        )
    with pytest.warns(UserWarning, match=r"east-wing/map.yaml changed since this run last played"):
        result = runner.invoke(app, ["evaluate", run, *common])
    assert result.exit_code == 0, result.output
    # too small for its episodes: the env.* fix named is the training's, and said so
    result = runner.invoke(app, ["evaluate", run, "--maps", "tb3-sandbox", *common])
    assert result.exit_code == 2 and "no two points" in result.output, result.output
    said = " ".join(result.output.split())
    assert "(a trained policy plays with its training's env settings: train one with" in said


def test_the_report_says_where_one_name_stood_for_different_maps(tmp_path):
    """Two oracle evaluations on different files named east-wing made one row of 3 episodes,
    the first map's results gone, without a word."""
    _saved_map(tmp_path, "east-wing")
    _saved_willow(tmp_path / "siteB", "east-wing")
    out, experiment = tmp_path / "runs", "clash"
    spec = tmp_path / "world.yaml"
    spec.write_text(yaml.safe_dump({"env": {"name": "navbench/IndoorNavMap-v0", "map": "depot"}}))
    common = ["--episodes", "2", "--runs", str(out), "--experiment", experiment, "--no-spl", "-q"]
    for maps in ("east-wing/map.yaml", "siteB/east-wing/map.yaml"):
        args = ["evaluate", "--algo", "oracle", "--env-from", str(spec), "--maps"]
        result = runner.invoke(app, [*args, str(tmp_path / maps), *common])
        assert result.exit_code == 0, result.output
    target = tmp_path / "report"
    args = ["report", "--experiment", experiment, "--runs", str(out), "--out", str(target)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    text = (target / "report.md").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("**east-wing names 2 different"))
    assert re.search(r"\(map \w{6}: oracle-evaluate; map \w{6}: oracle-evaluate\)", line), line


def test_the_report_says_when_rows_pool_different_maps(tmp_path):
    """Seen in a walk: one row's "all maps" pooled two maps, another's three, in one column."""
    extra = _saved_map(tmp_path, "east-wing")
    out, experiment = tmp_path / "runs", "pools"
    spec = tmp_path / "world.yaml"
    spec.write_text(yaml.safe_dump({"env": {"name": "navbench/IndoorNavMap-v0", "map": "depot"}}))
    common = ["--episodes", "2", "--runs", str(out), "--experiment", experiment, "--no-spl", "-q"]
    for algo, maps in (("oracle", "depot,willow"), ("reactive", f"depot,willow,{extra}")):
        args = ["evaluate", "--algo", algo, "--env-from", str(spec), "--maps", maps, *common]
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.output
    target = tmp_path / "report"
    args = ["report", "--experiment", experiment, "--runs", str(out), "--out", str(target)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    text = " ".join((target / "report.md").read_text().split())
    assert (
        '**The rows\' "all maps" cells pool different maps** (oracle-evaluate: depot, willow;'
        " reactive-evaluate: depot, east-wing, willow)" in text
    )


def test_a_runs_evaluation_logged_as_map_before_is_one_column_with_todays(tmp_path, monkeypatch):
    """Evaluations before 2026-12-25 named east-wing/map.yaml 'map': the report joins them to
    the folder's name (metrics and episodes alike), so one map is one column."""
    import time

    import pandas as pd

    from navbench.evaluation.recording import evaluation_folder
    from navbench.tracking import Tracker

    run = _trained_on_east_wing(tmp_path, monkeypatch, seeds="0,1")
    result = runner.invoke(app, ["evaluate", run, "--episodes", "2", "--no-spl", "-q"])
    assert result.exit_code == 0, result.output
    tracker = Tracker.connect(None, tmp_path / "runs", create=False)
    parent = tracker.get_run(run)
    (folder,) = [a.path for a in tracker.list_artifacts(run, "evaluation")]
    episodes = pd.read_csv(tracker.download(run, f"{folder}/episodes.csv", tmp_path / "dl"))
    # as navbench logged it before: the map as 'map', an hour earlier
    old = episodes.assign(map="map")
    (tmp_path / "old").mkdir()
    old.to_csv(tmp_path / "old" / "episodes.csv", index=False)
    stamp = time.time() - 3600
    tracker.log_artifact(run, tmp_path / "old" / "episodes.csv", evaluation_folder(stamp))
    for child in tracker.children(run, parent.info.experiment_id):
        new = Condition(0, "none", 0.0, 0.0, "east-wing")
        stats = {k.rsplit("/", 1)[1]: v for k, v in child.data.metrics.items() if new.key in k}
        legacy = new._replace(map="map")
        rows = [(legacy.metric(k), v, 0, int(stamp * 1000)) for k, v in stats.items()]
        tracker.log_stamped(child.info.run_id, rows)
    oracle = ["evaluate", "--algo", "oracle", "--env-from", run, "--episodes", "2", "--no-spl"]
    result = runner.invoke(app, [*oracle, "-q"])
    assert result.exit_code == 0, result.output
    target = tmp_path / "report"
    args = ["report", "--experiment", EXPERIMENT, "--out", str(target)]
    result = runner.invoke(app, [*args, "--compare", "td3-train:oracle-evaluate"])
    assert result.exit_code == 0, result.output
    header = _header((target / "report.md").read_text(), "Table 2")
    assert "| east-wing (95 % CI" in header and "| map (" not in header
    assert "all maps" not in header  # one map: nothing pooled (it pooled 'map' with itself)
    assert "Maps never trained on" not in (target / "report.md").read_text()
    outcomes = read_outcomes_csv(target / "outcomes.csv")
    assert {Condition(*c).map for row in outcomes for c in row.conditions} == {"east-wing"}
