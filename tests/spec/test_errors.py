"""A bad spec is told in full: every problem at once, one line each, a misspelt key with the
nearest known one; a sweep or campaign file given as a spec is named and its command given."""

from pathlib import Path

import pytest

from navbench.spec import SpecError, build_spec
from navbench.spec.explain import refuse_sweep_file
from navbench.spec.keys import unknown_key

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _lines(data: dict) -> list[str]:
    with pytest.raises(SpecError) as caught:
        build_spec(data)
    assert str(caught.value) == "\n".join(caught.value.lines)
    return caught.value.lines


def test_every_problem_of_a_spec_is_told_at_once_across_sections():
    # it told algo.noise_std only: the algorithm's own checks ran once the section's fields
    # were valid, and the world's contract likewise
    lines = _lines(
        {
            "env": {"n_obstacls": 3, "robot_radius": -1},
            "algo": {"gamma": 1.5, "noise_std": -0.1, "tau": 5},
            "train": {"episodes": 0},
            "trian": {},
        }
    )
    fields = [line.split(": ")[0] for line in lines]
    assert fields == [
        "env.robot_radius",
        "env.n_obstacls",
        "algo.noise_std",
        "algo.gamma",
        "algo.tau",
        "train.episodes",
        "trian",
    ], lines
    assert "did you mean n_obstacles?" in lines[1] and "did you mean train?" in lines[-1]
    assert "(dl-ddpg)" in lines[3]


def test_a_bad_name_is_told_alone_not_with_the_keys_it_would_take():
    lines = _lines({"algo": {"name": "ppo", "clip_range": 0.2}, "env": {"name": "Maze-v9"}})
    assert [line.split(": ")[0] for line in lines] == ["env.name", "algo.name"], lines


def test_one_problem_is_one_line_as_before():
    assert len(_lines({"algo": {"name": "reactive", "noise_std": 0.1}})) == 1
    assert len(_lines({"env": {"n_obstacles": 900}})) == 1


@pytest.mark.parametrize(
    ("data", "field", "meant", "listed"),
    [
        ({"env": {"max_sped": 1.0}}, "env.max_sped", "max_speed", "navbench/IndoorNav-v0"),
        ({"env": {"reward": {"progres": 1.0}}}, "env.reward.progres", "progress", "collision"),
        ({"train": {"epsiodes": 5}}, "train.epsiodes", "episodes", "validate_every"),
        ({"tracking": {"experimnet": "x"}}, "tracking.experimnet", "experiment", "out"),
        ({"algo": {"name": "sac", "alpha_rl": 0.1}}, "algo.alpha_rl", "alpha_lr", "sac"),
        ({"trian": {"episodes": 5}}, "trian", "train", "tracking"),
    ],
)
def test_a_misspelt_key_of_any_section_gets_the_nearest_key_and_the_list(
    data, field, meant, listed
):
    (line,) = _lines(data)
    assert line.startswith(f"{field}: unknown key for "), line
    assert f"did you mean {meant}?" in line and "its keys: " in line and listed in line, line


def test_unknown_key_names_the_nearest_key_only_when_one_is_near():
    assert unknown_key("gama", ["gamma", "tau"], "td3") == (
        "unknown key for td3; did you mean gamma? (its keys: gamma, tau; "
        "see navbench spec schema --fields)"
    )
    assert "did you mean" not in unknown_key("zzz", ["gamma", "tau"], "td3", see=None)
    assert unknown_key("zzz", ["gamma"], "td3", see=None).endswith("(its keys: gamma)")


def test_a_campaign_file_is_named_with_its_runs_and_its_command():
    path = EXAMPLES / "paper" / "campaign.yaml"
    with pytest.raises(ValueError, match="campaign") as caught:
        refuse_sweep_file(path)
    message = str(caught.value)
    assert "\n" not in message and f"run it with: navbench sweep {path}" in message
    assert "9 training runs" in message and "algo.name, train.seeds" in message
    with pytest.raises(ValueError, match="is a sweep file"):
        refuse_sweep_file(EXAMPLES / "sweep.yaml")
    refuse_sweep_file(EXAMPLES / "quick.yaml")  # a run spec passes


def test_a_field_set_aside_is_not_blamed_again_for_its_default():
    """Seen: ``learning_starts: 5000`` over a buffer of 2000 also gave a second line blaming
    ``learning_starts: 100000`` -- the default that stood in once the bad value was set aside."""
    from navbench.spec import SpecError, build_spec

    with pytest.raises(SpecError) as refused:
        build_spec({"algo": {"name": "td3", "learning_starts": 5000, "buffer_size": 2000}})
    assert refused.value.lines == [
        "algo.learning_starts: 5000 exceeds buffer_size 2000; learning could never start (td3)"
    ]


@pytest.mark.parametrize(
    ("evaluation", "line"),
    [
        ({"fault_probs": [2.0]}, "eval.fault_probs: probabilities must be in [0, 1], got 2"),
        ({"fault_probs": [0.3]}, "eval.fault_probs: set eval.fault to delay or runaway with it"),
        ({"sensor_noise": [-1.0]}, "eval.sensor_noise: must be >= 0, got -1"),
        ({"obstacles": [10, -5]}, "eval.obstacles.1: Input should be greater than or equal to 0"),
    ],
)
def test_an_eval_section_navbench_evaluate_could_not_run_is_refused_before_training(
    evaluation, line
):
    """It was accepted, trained on, and refused only by the evaluate after the training. The
    check is train's and spec validate's (check_learns), not the spec's own: a run stored
    with such a section still resumes."""
    from navbench.training.run import check_learns

    if "obstacles" in evaluation:  # a count below 0 is the field's own bound
        assert _lines({"eval": evaluation}) == [line]
        return
    stored = build_spec({"eval": evaluation})
    with pytest.raises(SpecError) as caught:
        check_learns(stored)
    assert caught.value.lines == [line]


def test_a_tracking_uri_mlflow_cannot_take_is_one_line_and_a_database_driver_is_fine():
    (line,) = _lines({"tracking": {"tracking_uri": "foo://bob:secret@x"}})
    assert line.startswith("tracking.tracking_uri: foo://bob:***@x is not a tracking URI")
    spec = build_spec({"tracking": {"tracking_uri": "postgresql+psycopg://u:p@h/db"}})
    assert spec.tracking.tracking_uri == "postgresql+psycopg://u:p@h/db"
