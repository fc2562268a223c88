"""The command line as a user runs it (typer's CliRunner)."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from navbench.cli import app

runner = CliRunner()


def test_list_envs_shows_indoornav():
    result = runner.invoke(app, ["list", "envs"])
    assert result.exit_code == 0
    assert "IndoorNav-v0" in result.output


def test_demo_writes_a_png(tmp_path):
    out = tmp_path / "pics" / "demo.png"
    result = runner.invoke(app, ["demo", "--obstacles", "100", "--seed", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert any(word in result.output for word in ("success", "collision", "timeout"))


def test_demo_out_to_a_folder_is_one_line(tmp_path):
    result = runner.invoke(app, ["demo", "--out", str(tmp_path)])  # was a traceback
    (line,) = result.output.strip().splitlines()
    assert result.exit_code == 2 and f"--out: {tmp_path} is a folder; give --out" in line
    assert list(tmp_path.iterdir()) == []


def test_demo_rejects_too_many_obstacles(tmp_path):
    out = tmp_path / "demo.png"
    result = runner.invoke(app, ["demo", "--obstacles", "999", "--out", str(out)])
    assert result.exit_code == 2
    assert "n_obstacles" in result.output and "at most 400" in result.output
    assert not out.exists()


def test_bench_env_json_shape():
    args = ["bench", "env", "--json", "--repeats", "1", "--sizes", "1,4", "--map-sizes", "2"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data) == {"vector", "single", "map", "machine"} and set(data["map"]) == {"2"}
    assert set(data["vector"]) == {"1", "4"}
    assert all(v > 0 for v in data["vector"].values()) and data["single"] > 0


def test_bench_env_rejects_bad_sizes():
    result = runner.invoke(app, ["bench", "env", "--sizes", "1,x"])
    assert result.exit_code == 2 and "--sizes" in result.output


def test_help_lists_the_commands_in_workflow_order():
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0, result.output
    listed = result.output.split("Commands")[1].splitlines()
    names = [m.group(1) for line in listed if (m := re.match(r"\W*([a-z]+)  ", line))]
    expected = ["train", "evaluate", "render", "report", "export", "sweep", "spec", "list"]
    expected += ["ui", "bench", "demo"]
    assert names == expected, result.output


def test_help_does_not_import_heavy_libraries():
    code = (
        "import sys; from typer.testing import CliRunner; from navbench.cli import app; "
        "r = CliRunner().invoke(app, ['--help']); assert r.exit_code == 0; "
        "heavy = [m for m in ('torch', 'mlflow', 'gymnasium', 'matplotlib', 'optuna') "
        "if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_bench_train_json_shape():
    result = runner.invoke(
        app, ["bench", "train", "--json", "--sizes", "1,2", "--steps", "10", "--repeats", "1"]
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    # the keys of navbench 0.1 keep their meaning (TD3, SB3); the rest were added beside them
    assert {"navbench", "sb3_td3"} <= set(data)
    assert set(data["navbench"]) == {"1", "2"} and data["sb3_td3"] > 0
    keys = {"navbench", "sac", "sb3_td3", "floor", "matmul_gflops", "threads", "thread_trial"}
    keys |= {"machine"}
    assert set(data) == keys
    assert set(data["floor"]) == {"td3", "sac"} and set(data["floor"]["sac"]) == {"1", "2"}


def test_list_algos():
    result = runner.invoke(app, ["list", "algos"])
    assert result.exit_code == 0
    for name in ("ddpg", "dl-ddpg", "td3", "reactive"):
        assert name in result.output


def test_version_alone_and_a_bare_list_work():
    import tomllib

    from navbench import __version__

    result = runner.invoke(app, ["--version"])
    formats = "files: navbench-policy/2, navbench-trainer/2"
    assert result.exit_code == 0 and result.output.strip() == f"navbench {__version__} ({formats})"
    # seen: 0.1.0 while the docs named the old file format "navbench 0.1"; the version moves
    # with the formats (docs/algorithms.md, "Files") and is the package's
    pyproject = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    assert pyproject["project"]["version"] == __version__
    docs = (Path(__file__).parents[2] / "docs" / "algorithms.md").read_text()
    release = ".".join(__version__.split(".")[:2])
    assert f"| {release} | `navbench-policy/2` | `navbench-trainer/2` |" in docs
    listed = runner.invoke(app, ["list"])
    assert listed.exit_code == 0
    assert "environments" in listed.output and "algorithms" in listed.output
    assert "navbench/IndoorNav-v0" in listed.output and "dl-ddpg" in listed.output


def test_one_flag_name_per_meaning_old_spellings_still_work(tmp_path):
    # --out was the store on train and ui but the output folder on evaluate and report
    import pandas as pd
    import yaml

    from tests.conftest import invoke_ok
    from tests.tiny_specs import tiny_spec

    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(4, 2, 2, "flags")))
    store = tmp_path / "store"
    invoke_ok("train", spec, "--runs", store, "-q")
    assert (store / "mlflow.db").exists()
    for spelling in ("--fault-probs", "--fault-prob"):  # the spec's name, and the old one
        folder = tmp_path / spelling.strip("-")
        invoke_ok(
            "evaluate",
            "latest",
            "--runs",
            store,
            "--out",
            folder,
            "--obstacles",
            "0",
            "--episodes",
            "2",
            "--fault",
            "runaway",
            spelling,
            "0,0.5",
            "-q",
        )
        assert set(pd.read_csv(folder / "summary.csv")["fault_prob"]) == {0.0, 0.5}
    for command in ("train", "ui", "sweep"):
        import re

        help_text = re.sub(r"[\s│]+", " ", runner.invoke(app, [command, "--help"]).output)
        assert "--runs" in help_text and "old spelling" in help_text


def test_the_evaluation_table_fits_100_columns(tmp_path):
    args = ["evaluate", "--algo", "reactive", "--episodes", "3", "--obstacles", "100"]
    args += ["--fault", "runaway", "--fault-probs", "0,0.1", "--sensor-noise", "0,0.05"]
    result = runner.invoke(app, [*args, "--runs", str(tmp_path / "runs")])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert max(len(line) for line in lines) <= 100 and "…" not in result.output
    # conditions named as people write them (the MLflow key was obstacles_100/runaway_0.1/...),
    # in the progress lines and the table (where the longest wraps rather than being cut)
    progress = [line for line in lines if line.startswith("reactive: 100 obst.")]
    assert progress[0] == "reactive: 100 obst. (1 of 4)"  # nothing finished: no time left yet
    assert re.fullmatch(
        r"reactive: 100 obst\., runaway 0\.1, noise 0\.05 \(4 of 4; about \d+ s left\)", progress[3]
    )
    assert any(line.startswith("reactive") and "100 obst., noise 0.05 " in line for line in lines)
    assert "obstacles_100" not in result.output


def test_a_usage_mistake_is_one_line_and_exit_2():
    # typer printed its usage, a hint and a three-line box
    navbench = Path(sys.executable).with_name("navbench")
    for args in (["evaluate", "--episode", "3"], ["list", "foo"], ["train", "--episodes", "x"]):
        result = subprocess.run([str(navbench), *args], capture_output=True, text=True)
        assert result.returncode == 2, (args, result.stderr)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: navbench "), (args, lines)
        assert "╭" not in result.stderr and result.stdout == ""


def test_click_errors_are_known_by_name_from_click_or_typers_vendored_copy():
    import click

    from navbench.cli import click_error_kind

    assert click_error_kind(click.UsageError("no such option")) == "UsageError"
    assert click_error_kind(click.BadParameter("x")) == "UsageError"  # a UsageError
    assert click_error_kind(click.ClickException("x")) == "ClickException"
    assert click_error_kind(ValueError("x")) is None

    class UsageError(Exception):  # as typer >= 0.16 vendors it: another class, the same name
        pass

    assert click_error_kind(UsageError()) == "UsageError"


def test_the_tables_clearance_is_the_mean_of_each_episodes_smallest(tmp_path):
    """It showed the minimum over all episodes: 0.00 as soon as one episode collided."""
    import pandas as pd

    args = ["evaluate", "--algo", "reactive", "--episodes", "40", "--obstacles", "150"]
    result = runner.invoke(app, [*args, "--runs", str(tmp_path / "r"), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    summary = pd.read_csv(tmp_path / "summary.csv").iloc[0]
    assert summary["min_clearance_m"] == 0.0 and summary["mean_min_clearance_m"] > 0.05
    header, row = next(
        (lines[i], lines[i + 1])
        for lines in [result.output.splitlines()]
        for i, line in enumerate(lines)
        if "clear m" in line
    )
    assert header.split()[-2:] == ["clear", "m"]
    assert row.split()[-1] == f"{summary['mean_min_clearance_m']:.2f}"


def test_spec_validate_refuses_what_train_refuses(tmp_path):
    spec = tmp_path / "oracle.yaml"
    spec.write_text("algo:\n  name: oracle\n")
    result = runner.invoke(app, ["spec", "validate", str(spec)])
    assert result.exit_code == 2
    assert "oracle is a baseline and does not train" in result.output


def test_a_null_arena_size_is_one_line_naming_the_field_not_a_traceback():
    """The schema allows null (the map world's size is its map's); IndoorNav-v0 refuses it."""
    result = runner.invoke(
        app, ["spec", "validate", "examples/quick.yaml", "--set", "env.arena_size=null"]
    )
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith("error: env.arena_size: must be two numbers > 0")


@pytest.mark.parametrize(
    "command",
    [
        ["report", "--experiment", "x"],
        ["evaluate", "--algo", "reactive", "--env-from", "examples/quick.yaml"],
        ["train", "examples/quick.yaml"],
    ],
)
def test_a_tracking_uri_mlflow_cannot_take_is_one_line_not_mlflows_traceback(command, tmp_path):
    result = runner.invoke(app, [*command, "--tracking-uri", "foo://x", "--runs", str(tmp_path)])
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith("error: tracking.tracking_uri: foo://x is not a tracking URI")


def test_a_commands_help_paragraphs_are_reflowed_not_broken_at_the_docstrings_lines():
    """typer's rich help kept a docstring's line breaks after the first paragraph: at 200
    columns the evaluate help broke after "when given"."""
    result = CliRunner().invoke(app, ["evaluate", "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    line = "results go to the training run when given one (or to a run of their own for a"
    assert line in result.output
    result = CliRunner().invoke(app, ["bench", "train", "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    assert "(the step's matrix products alone, timed on this machine)" in result.output


def test_reflowing_keeps_lists_indented_lines_and_click_verbatim_blocks():
    import click

    from navbench.cli.app import reflow_help

    help_text = (
        "First line.\n\nprose that\ngoes on.\n\n- an item\n- another\n\n1. one\n2. two"
        "\n\nsee:\n    code line\n\n\b\nkept\nas is"
    )
    command = click.Group(commands=[click.Command("sub", help="a\nb")], help=help_text)
    reflow_help(command)
    assert command.help == (
        "First line.\n\nprose that goes on.\n\n- an item\n- another\n\n1. one\n2. two"
        "\n\nsee:\n    code line\n\n\b\nkept\nas is"
    )
    assert command.commands["sub"].help == "a b"


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["train", "examples/quick.yaml", "--episodes", "2", "--runs", "{file}/runs"], "--runs"),
        (["sweep", "examples/sweep.yaml", "--trials", "1", "--runs", "{file}/runs"], "--runs"),
        (
            [
                "evaluate",
                "--algo",
                "reactive",
                "--episodes",
                "2",
                "--obstacles",
                "0",
                "--runs",
                "{tmp}/runs",
                "--out",
                "{file}/evaluation",
            ],
            "--out",
        ),
        (["report", "--runs", "{tmp}/runs", "--out", "{file}/report"], "--out"),
        (["demo", "--out", "{file}/demo.png"], "--out"),
        (["render", "--algo", "reactive", "--out", "{file}/film.gif"], "--out"),
        # the MLflow store elsewhere: --runs still holds the checkpoints and artifacts
        (
            [
                "train",
                "examples/quick.yaml",
                "--episodes",
                "2",
                "--runs",
                "{file}/runs",
                "--tracking-uri",
                "sqlite:///{tmp}/store/mlflow.db",
            ],
            "--runs",
        ),
        (["train", "{tmp}/spec.yaml", "--episodes", "2"], "tracking.out"),  # the spec's own
        (["spec", "validate", "{tmp}/spec.yaml"], "tracking.out"),  # as train would refuse it
        (
            [
                "sweep",
                "examples/sweep.yaml",
                "--trials",
                "1",
                "--runs",
                "{tmp}/sweep",
                "--tracking-uri",
                "sqlite:///{file}/store/mlflow.db",
            ],
            "tracking.tracking_uri",
        ),
        (["export", "examples/paper/policies/ddpg_seed0.pt", "--runs", "{file}"], "--runs"),
    ],
    ids=[
        "train",
        "sweep",
        "evaluate",
        "report",
        "demo",
        "render",
        "train-store-elsewhere",
        "train-spec-out",
        "validate-spec-out",
        "sweep-store",
        "export-default-out",
    ],
)
def test_a_folder_that_cannot_be_written_is_one_line_before_any_work(
    args, field, tmp_path, monkeypatch
):
    """A --runs or --out under a file (or on a read-only disk) was a traceback: after the
    evaluation's episodes for evaluate --out, losing them and leaving its run RUNNING; after
    the runs were started for a train whose MLflow store is elsewhere. The line names the
    option or spec field the path came from."""
    root = Path(__file__).resolve().parents[2]
    (tmp_path / "afile").write_text("")
    (tmp_path / "spec.yaml").write_text(f"tracking:\n  out: {tmp_path / 'afile' / 'runs'}\n")
    monkeypatch.chdir(tmp_path)  # a default path (runs/...) made by mistake would show too
    given = [a.format(file=tmp_path / "afile", tmp=tmp_path) for a in args]
    given = [str(root / a) if a.startswith("examples/") else a for a in given]
    result = runner.invoke(app, given)
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith(f"error: {field}: ") and "Not a directory" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "spec.yaml"]  # no store


def test_a_policy_file_named_latest_something_is_a_file(tmp_path, monkeypatch):
    """`evaluate latest_td3.pt` was taken for `latest` and crashed naming its run."""
    import shutil

    root = Path(__file__).resolve().parents[2]
    monkeypatch.chdir(tmp_path)
    shutil.copy(root / "examples" / "paper" / "policies" / "td3_seed0.pt", "latest_td3.pt")
    args = ["evaluate", "latest_td3.pt", "--episodes", "1", "--obstacles", "0", "--no-spl"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "latest_td3.pt: run" not in result.output
