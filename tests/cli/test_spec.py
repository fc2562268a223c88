"""``navbench spec``: a bad spec told in full, a campaign file named, the fields as tables,
and ``spec show`` with train's shortcut flags."""

import json
from pathlib import Path

import yaml
from typer.testing import CliRunner

from navbench.cli import app

runner = CliRunner()
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_validate_tells_every_problem_one_line_each(tmp_path):
    spec = tmp_path / "bad.yaml"
    spec.write_text("algo:\n  gamma: 1.5\n  noise_std: -0.1\nenv:\n  n_obstacls: 3\n")
    result = runner.invoke(app, ["spec", "validate", str(spec)])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert [line.split(": ")[1] for line in lines] == [
        "env.n_obstacls",
        "algo.noise_std",
        "algo.gamma",
    ]
    assert all(line.startswith("error: ") for line in lines)
    assert "did you mean n_obstacles?" in lines[0] and "Traceback" not in result.output


def test_validate_of_a_campaign_file_says_what_it_is_and_how_to_run_it():
    # it listed base, study, evaluate, set and grid as five unknown keys
    path = EXAMPLES / "paper" / "campaign.yaml"
    result = runner.invoke(app, ["spec", "validate", str(path)])
    assert result.exit_code == 2
    (line,) = result.output.strip().splitlines()
    assert "is a campaign file (a grid of 9 training runs" in line
    assert line.endswith(f"run it with: navbench sweep {path}")


def test_schema_fields_prints_a_table_per_section():
    result = runner.invoke(app, ["spec", "schema", "--fields"])
    assert result.exit_code == 0, result.output
    text = result.output
    for title in ("env:", "algo: (dl-ddpg)", "train:", "eval:", "tracking:"):
        assert title in text, title
    rows = {line.split()[0]: line for line in text.splitlines() if line.strip()}
    assert "float > 0" in rows["max_speed"] and "top speed (m/s)" in rows["max_speed"]
    assert "[100, 200]" in rows["n_obstacles"] and "reward.collision" in rows
    assert "float in [0, 1]" in rows["gamma"] and "0.99" in rows["gamma"]
    assert "--fields --algo NAME" in text and "td3" in text
    sac = runner.invoke(app, ["spec", "schema", "--fields", "--algo", "sac"])
    assert sac.exit_code == 0 and "alpha_lr" in sac.output and "policy_delay" not in sac.output
    unknown = runner.invoke(app, ["spec", "schema", "--fields", "--algo", "ppo"])
    assert unknown.exit_code == 2 and "unknown algorithm 'ppo'" in unknown.output
    assert runner.invoke(app, ["spec", "schema", "--algo", "sac"]).exit_code == 2
    plain = runner.invoke(app, ["spec", "schema"])  # the JSON schema, as before
    assert plain.exit_code == 0 and "properties" in json.loads(plain.output)


def test_schema_fields_of_another_world_show_its_keys_and_its_defaults():
    """Seen in a walk: ``--fields`` listed the lattice room's keys only, so a map world's
    ``map``, ``stations`` and its delivery robot's defaults were found in the source."""
    args = ["spec", "schema", "--fields", "--env", "navbench/IndoorNavMap-v0"]
    result = runner.invoke(app, args, env={"COLUMNS": "160"})
    assert result.exit_code == 0, result.output
    text = result.output
    assert "env: (navbench/IndoorNavMap-v0)" in text
    rows = {line.split()[0]: line for line in text.splitlines() if line.strip()}
    assert "packaged map names" in rows["map"] and '"depot"' in rows["map"]
    assert "one map only" in rows["stations"] and "set from the map" in rows["arena_size"]
    assert " 1.0 " in rows["max_speed"] and " 0 " in rows["n_obstacles"]  # its own defaults
    assert " 0.3 " in rows["reward.proximity_distance"]  # the map world's, not the room's 1.0
    assert "int in [0, 100]" in rows["n_pedestrians"] and "walkers" in rows["n_pedestrians"]
    assert "algo: (dl-ddpg)" in text  # the other sections as before
    lattice = runner.invoke(app, ["spec", "schema", "--fields"], env={"COLUMNS": "160"})
    assert "map " not in lattice.output and "--fields --env NAME" in lattice.output
    named = ["spec", "schema", "--fields", "--env", "IndoorNav-v0"]
    assert (
        runner.invoke(app, named, env={"COLUMNS": "160"}).output.replace(
            "env: (IndoorNav-v0)", "env:"
        )
        == lattice.output
    )  # the spec's own section: training's [100, 200] obstacles
    for bad, said in (
        (["--fields", "--env", "Nowhere-v9"], "--env: "),
        (["--env", "navbench/IndoorNavMap-v0"], "--env: goes with --fields"),
    ):
        failed = runner.invoke(app, ["spec", "schema", *bad])
        assert failed.exit_code == 2 and said in failed.output, failed.output


def test_spec_show_takes_trains_shortcut_flags(tmp_path):
    flags = ["--algo", "td3", "--episodes", "7", "--seeds", "4,5", "--obstacles", "10-20"]
    flags += ["--noise-std", "0.1", "--experiment", "x", "--runs", str(tmp_path), "--device", "cpu"]
    result = runner.invoke(app, ["spec", "show", str(EXAMPLES / "quick.yaml"), *flags])
    assert result.exit_code == 0, result.output
    data = yaml.safe_load(result.output)
    assert data["algo"]["name"] == "td3" and data["algo"]["noise_std"] == 0.1
    assert data["train"]["episodes"] == 7 and data["train"]["seeds"] == [4, 5]
    assert data["env"]["n_obstacles"] == [10, 20] and data["tracking"]["out"] == str(tmp_path)
    assert "  episodes: 7  # flag" in result.output and "  seeds: [4, 5]  # flag" in result.output
    assert "  batch_size: 128  # file" in result.output
    bad = runner.invoke(app, ["spec", "show", "--seeds", "0,x"])
    assert bad.exit_code == 2 and "--seeds" in bad.output


def test_validate_takes_trains_shortcut_flags():
    """``spec validate`` checks what ``navbench train FILE --algo X`` would train."""
    quick = Path(__file__).resolve().parents[2] / "examples" / "quick.yaml"
    ok = runner.invoke(app, ["spec", "validate", str(quick), "--algo", "td3", "--episodes", "30"])
    assert ok.exit_code == 0 and "(td3, 30 episodes x 1 seed)" in ok.output
    baseline = runner.invoke(app, ["spec", "validate", str(quick), "--algo", "oracle"])
    assert baseline.exit_code == 2
    assert "evaluate it with: navbench evaluate --algo oracle" in baseline.output


def test_schema_out_to_a_folder_or_under_a_file_is_one_line_and_writes_nothing(tmp_path):
    # both were tracebacks (the first after a scratch file in the folder's parent)
    (tmp_path / "afile").write_text("")
    for out, message in (
        (tmp_path, f"--out: {tmp_path} is a folder; give --out a file name"),
        (tmp_path / "afile" / "s.json", "--out: cannot write in"),
    ):
        result = runner.invoke(app, ["spec", "schema", "--out", str(out)])
        (line,) = result.output.strip().splitlines()
        assert result.exit_code == 2 and message in line, result.output
    assert [p.name for p in tmp_path.iterdir()] == ["afile"]
