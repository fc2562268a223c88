"""A bare ``navbench report`` covers what was just made and says so; it never replaces a report
of another experiment silently."""

from pathlib import Path

from tests.conftest import invoke_ok


def test_a_bare_report_covers_the_newest_runs_experiment_and_says_what_it_replaces(tmp_path):
    """Seen: a bare report read experiment ``navbench`` while ``make run``'s runs were in
    ``quick``, and overwrote ``runs/report/`` with another experiment's rows, silently."""
    out = tmp_path / "runs"
    common = ["--episodes", "2", "--obstacles", "0", "--runs", out, "-q"]
    report = ["report", "--runs", out, "--out", tmp_path / "report", "--no-figures"]
    invoke_ok("evaluate", "--algo", "reactive", "--experiment", "quick", *common)
    first = invoke_ok(*report)
    assert "report on experiment 'quick' (the newest evaluation's" in first
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Experiment: `quick`." in text and "| reactive-evaluate" in text
    invoke_ok("evaluate", "--algo", "oracle", "--experiment", "other", *common)
    second = invoke_ok(*report)
    assert "report on experiment 'other'" in second and "also here: quick" in second
    assert "replaced the report of experiment 'quick'" in second
    again = invoke_ok(*report, "--experiment", "other")
    assert "replaced" not in again and "the newest evaluation's" not in again
    # a newer training not evaluated yet has nothing to report: the newest evaluation counts
    quick = Path(__file__).resolve().parents[2] / "examples" / "quick.yaml"
    invoke_ok("train", quick, "--episodes", "2", "--experiment", "untried", "--runs", out, "-q")
    assert "report on experiment 'other'" in invoke_ok(*report)
