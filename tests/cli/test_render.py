"""`navbench render` films any agent; `navbench evaluate --videos N` logs N episode videos per
condition to the run's MLflow artifacts."""

from pathlib import Path

import imageio.v3 as iio
from typer.testing import CliRunner

from navbench.cli import app

runner = CliRunner()
POLICY = Path(__file__).resolve().parents[2] / "examples" / "paper" / "policies" / "td3_seed0.pt"


def test_render_films_chosen_scenarios_of_a_policy(tmp_path):
    out = tmp_path / "td3.gif"
    args = ["render", str(POLICY), "--obstacles", "150", "--scenarios", "1000000003,1000000000"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "scenario 1000000003: collision after 23 steps" in result.output
    assert "scenario 1000000000: success after 47 steps" in result.output
    assert len(iio.imread(out, index=None)) == (1 + 23) + (1 + 47)  # each start, then its steps


def test_render_says_when_a_scenario_is_a_validation_one(tmp_path):
    """A validation scenario (2000000000 on) may be where the kept policy was chosen: a video
    of it is not a held-out episode, and said nothing."""
    args = ["render", "--algo", "reactive", "--obstacles", "0", "--scenarios", "2000000000,5"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "v.gif")])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    seen = next(ln for ln in lines if "2000000000" in ln)
    assert "(among the validation scenarios' seeds: not held out)" in seen
    assert "held out" not in next(ln for ln in lines if ln.startswith("scenario 5:"))


def test_evaluate_logs_videos_per_condition(tmp_path):
    runs = tmp_path / "runs"
    args = ["evaluate", "--algo", "reactive", "--episodes", "2", "--obstacles", "0,150"]
    result = runner.invoke(app, [*args, "--videos", "1", "--runs", str(runs), "-q"])
    assert result.exit_code == 0, result.output
    assert "logged 2 videos under videos/" in result.output
    found = sorted(p.relative_to(runs) for p in runs.rglob("*.mp4"))
    assert [p.parent.name for p in found] == ["noise_0", "noise_0"]
    assert {p.parts[-4] for p in found} == {"obstacles_0", "obstacles_150"}
    assert all(p.name == "reactive_scenario1000000000.mp4" for p in found)


def test_evaluate_videos_of_a_policy_file_are_refused_in_one_line(tmp_path):
    args = ["evaluate", str(POLICY), "--episodes", "1", "--videos", "1", "--runs", str(tmp_path)]
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert result.output.startswith("error: --videos: videos go to an MLflow run")


SAC_MAP = POLICY.parents[2] / "maps" / "results" / "policies" / "sac-depot-train" / "sac_seed0.pt"


def _one_line(result, start):
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert result.exit_code == 2 and len(lines) == 1, result.output
    assert lines[0].startswith(start), lines[0]


def test_render_names_its_own_options_and_refuses_what_the_world_does_not_take(tmp_path):
    out = tmp_path / "x.gif"
    # a map world has no cylinder counts: --obstacles 100 was ignored, the depot filmed as is
    result = runner.invoke(app, ["render", str(SAC_MAP), "--obstacles", "100", "--out", str(out)])
    _one_line(result, "error: --obstacles: navbench/IndoorNavMap-v0 does not take n_obstacles")
    assert "render it with no --obstacles" in result.output
    args = ["render", "--algo", "reactive", "--map", "depot,willow", "--out", str(out)]
    _one_line(runner.invoke(app, args), "error: --map: a video films one map; give one of")
    args[3] = "--maps"  # evaluate's spelling is taken too
    _one_line(runner.invoke(app, args), "error: --map: a video films one map; give one of")
    result = runner.invoke(app, ["render", str(POLICY), "--map", "depot", "--out", str(out)])
    _one_line(result, "error: --map: IndoorNav-v0 has no maps")  # was --maps, evaluate's
    assert "--env-from" in result.output
    result = runner.invoke(app, ["render", str(tmp_path / "nope.pt"), "--out", str(out)])
    _one_line(result, f"error: TARGET: no file {tmp_path / 'nope.pt'}")
    result = runner.invoke(app, ["render", "--out", str(out)])
    _one_line(result, "error: render: give a training run / policy file, or --algo BASELINE")
    assert not out.exists()


def test_an_obstacle_count_the_room_cannot_hold_names_the_option(tmp_path):
    """Seen in a walk: ``--obstacles 500`` was told as ``n_obstacles: ...``, a spec field the
    user never wrote; evaluate and render name the option (and the field it sets)."""
    from typer.testing import CliRunner

    from navbench.cli import app

    want = "error: --obstacles (n_obstacles): 500 exceeds the 400 lattice sites of a 60x60 m"
    film = str(tmp_path / "e.gif")
    render = ["render", "--algo", "reactive", "--obstacles", "500", "--out", film]
    evaluate = ["evaluate", "--algo", "reactive", "--obstacles", "500", "--episodes", "2"]
    for args in (render, [*evaluate, "--runs", str(tmp_path / "runs")]):
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 2 and result.output.startswith(want), result.output
    assert not (tmp_path / "e.gif").exists() and not (tmp_path / "runs").exists()
