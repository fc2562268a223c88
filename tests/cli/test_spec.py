"""``navbench spec``: a bad spec told in full, a campaign file named."""

from pathlib import Path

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
