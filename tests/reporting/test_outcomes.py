"""Per-episode outcomes: the compact CSV round trip, its errors, and noise curves by setup."""

import pytest

from navbench.reporting import comparison_figures
from navbench.reporting.comparison_figures import noise_curves, write_comparison_figures
from navbench.reporting.outcomes import RowOutcomes, read_outcomes_csv, write_outcomes_csv

CLEAN_200 = (200, "none", 0.0, 0.0)


def _row(label, algo, noise, setup="shared"):
    row = RowOutcomes(label, algo, algo, noise, setup)
    for cond in (CLEAN_200, (150, "runaway", 0.1, 0.0)):
        row.conditions[cond] = {"0": "SSCT", "1": "STSS", "10": "CCCS"}
        row.first[cond] = 1_000_000_000
    return row


def test_outcomes_survive_the_csv_round_trip(tmp_path):
    rows = [_row("ddpg-train", "ddpg", 0.0), _row("dl-td3-train", "dl-td3", 0.05)]
    back = read_outcomes_csv(write_outcomes_csv(tmp_path / "outcomes.csv", rows))
    assert [(r.label, r.algo, r.replay_noise, r.setup) for r in back] == [
        ("ddpg-train", "ddpg", 0.0, "shared"),
        ("dl-td3-train", "dl-td3", 0.05, "shared"),
    ]
    assert back[1].conditions == rows[1].conditions and back[1].first == rows[1].first
    assert back[0].success(CLEAN_200).tolist() == [[1, 1, 0, 0], [1, 0, 1, 1], [0, 0, 0, 1]]


def test_what_replay_noise_perturbs_survives_the_round_trip_and_old_files_lack_it(tmp_path):
    rays = _row("dl-td3-rays-clipped-train", "dl-td3", 0.05)
    rays.replay_noise_kind = "rays-clipped"
    plain = [_row("ddpg-train", "ddpg", 0.0), _row("dl-td3-train", "dl-td3", 0.05)]
    old = write_outcomes_csv(tmp_path / "old.csv", plain)
    assert "replay_noise_kind" not in old.read_text().splitlines()[0]  # as navbench 0.4 wrote
    assert [r.replay_noise_kind for r in read_outcomes_csv(old)] == ["", ""]
    back = read_outcomes_csv(write_outcomes_csv(tmp_path / "new.csv", [*plain, rays]))
    assert [r.replay_noise_kind for r in back] == ["", "", "rays-clipped"]


def test_a_malformed_outcomes_line_is_named(tmp_path):
    path = write_outcomes_csv(tmp_path / "outcomes.csv", [_row("a", "td3", 0.0)])
    lines = path.read_text().splitlines()
    lines[2] = lines[2].replace("STSS", "STXS")
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"outcomes.csv:3: outcomes do not match episodes"):
        read_outcomes_csv(path)


def test_noise_curves_need_three_levels_of_one_algorithm_and_setup(tmp_path, monkeypatch):
    rows = [
        _row("ddpg", "ddpg", 0.0),
        _row("dl-ddpg", "dl-ddpg", 0.05),
        _row("dl-ddpg-0.2", "dl-ddpg", 0.2),
        _row("td3", "td3", 0.0),
        _row("dl-td3", "dl-td3", 0.05),  # two levels: a pair, not a curve
        _row("ddpg-preset", "ddpg", 0.0, setup="preset"),
    ]
    curves = noise_curves(rows)
    assert {k: [r.replay_noise for r in v] for k, v in curves.items()} == {"ddpg": [0.0, 0.05, 0.2]}
    files = write_comparison_figures(rows, tmp_path)
    assert [f.name for f in files] == ["replay_noise.png", "performance_profile_200.png"]
    rows[2].variant = "dl-ddpg-noise0.2"  # the curve's other levels stay out of the profile
    drawn = []
    real = comparison_figures.profile_figure
    monkeypatch.setattr(
        comparison_figures, "profile_figure", lambda rs, c: drawn.extend(rs) or real(rs, c)
    )
    write_comparison_figures(rows, tmp_path)
    drawn = [row.label for row in drawn]
    assert "dl-ddpg-0.2" not in drawn and "dl-ddpg" in drawn


def test_a_small_rooms_profile_is_drawn_at_its_largest_clean_count(tmp_path):
    """Seen in a walk: the docs promise performance_profile_200.png, and a small room's report
    (0, 6 and 12 obstacles) drew no profile and said nothing."""
    rows = [_row("td3", "td3", 0.0), _row("ddpg", "ddpg", 0.0)]
    for row in rows:
        codes = row.conditions.pop(CLEAN_200)
        for n in (0, 6, 12):
            row.conditions[(n, "none", 0.0, 0.0)] = codes
    files = write_comparison_figures(rows, tmp_path)
    assert [f.name for f in files] == ["performance_profile_12.png"]
    assert files[0].stat().st_size > 10_000


def test_ray_only_noise_makes_its_own_curve_from_the_same_noiseless_row():
    rows = [_row("td3", "td3", 0.0)]
    for noise in (0.02, 0.05, 0.1):
        rows.append(_row(f"dl-td3-{noise}", "dl-td3", noise))
        rows.append(_row(f"dl-td3-{noise}-rays", "dl-td3", noise))
        rows[-1].replay_noise_kind = "rays-clipped"
    curves = noise_curves(rows)
    assert {k: [r.label for r in v] for k, v in curves.items()} == {
        "td3": ["td3", "dl-td3-0.02", "dl-td3-0.05", "dl-td3-0.1"],
        "td3 rays-clipped": ["td3", "dl-td3-0.02-rays", "dl-td3-0.05-rays", "dl-td3-0.1-rays"],
    }


def test_a_csv_that_is_not_an_outcomes_file_is_refused_in_one_line(tmp_path):
    path = tmp_path / "tables.csv"
    path.write_text("table,run,column\nt,r,c\n")
    with pytest.raises(ValueError, match=r"tables.csv: not an outcomes.csv \(no column row, "):
        read_outcomes_csv(path)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--compare", "a-b"], "--compare: expected A:B (two row labels), got 'a-b'"),
        (["--outcomes", "missing.csv"], "--outcomes: give the pairs to compare with --compare"),
        (["--outcomes", "missing.csv", "--compare", "a:b"], "--outcomes: no file missing.csv"),
    ],
)
def test_bad_comparison_options_get_one_line(tmp_path, monkeypatch, args, needle):
    from typer.testing import CliRunner

    from navbench.cli import app

    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["report", *args, "--out", "rep"])
    assert result.exit_code == 2, result.output
    assert needle in result.output and "Traceback" not in result.output
    assert not (tmp_path / "rep").exists()


def test_rows_of_several_outcomes_files_are_compared_together(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from navbench.cli import app

    monkeypatch.chdir(tmp_path)
    write_outcomes_csv(tmp_path / "old.csv", [_row("ddpg-train", "ddpg", 0.0)])
    rays = _row("dl-ddpg-rays-clipped-train", "dl-ddpg", 0.05)
    rays.replay_noise_kind = "rays-clipped"
    write_outcomes_csv(tmp_path / "new.csv", [rays])
    both = ["--outcomes", "old.csv", "--outcomes", "new.csv"]
    pair = ["--compare", "dl-ddpg-rays-clipped-train:ddpg-train", "--no-figures"]
    result = CliRunner().invoke(app, ["report", *both, *pair, "--out", "rep"])
    assert result.exit_code == 0, result.output
    assert (
        "| dl-ddpg-rays-clipped-train | ddpg-train | clean |"
        in (tmp_path / "rep" / "comparisons.md").read_text()
    )
    merged = read_outcomes_csv(tmp_path / "rep" / "outcomes.csv")  # one file behind them
    assert [(r.label, r.replay_noise_kind) for r in merged] == [
        ("ddpg-train", ""),
        ("dl-ddpg-rays-clipped-train", "rays-clipped"),
    ]
    again = ["--outcomes", "old.csv", "--outcomes", "old.csv", *pair]
    result = CliRunner().invoke(app, ["report", *again, "--out", "rep2"])
    assert result.exit_code == 2
    assert "--outcomes: row 'ddpg-train' is in old.csv and in old.csv" in result.output
    assert not (tmp_path / "rep2").exists()


def test_seeds_of_one_condition_must_share_their_scenarios_and_probability_0_is_clean():
    row = RowOutcomes("a", "td3", "td3", 0.0, "s")
    row.add((150, "runaway", 0.0, 0.0), "0", "SS", 7)
    assert list(row.conditions) == [(150, "none", 0.0, 0.0)]
    row.add((150, "none", 0.0, 0.0), "0", "ST", 9)  # a newer evaluation of the same seed
    assert row.first[(150, "none", 0.0, 0.0)] == 9
    with pytest.raises(
        ValueError, match=r"a: seed 1 played scenarios from 7 in .*other seeds from 9"
    ):
        row.add((150, "none", 0.0, 0.0), "1", "SS", 7)


def test_the_comparisons_name_the_rows_the_profile_leaves_out(tmp_path):
    """The profile drew the rows evaluated at its count and left the others out silently."""
    from navbench.reporting.report import write_comparisons

    rows = [_row("td3", "td3", 0.0), _row("ddpg", "ddpg", 0.0), _row("sac", "sac", 0.0)]
    del rows[2].conditions[CLEAN_200]  # sac: evaluated under the fault only
    files, text = write_comparisons(rows, [], tmp_path, formats=("md",))
    assert "performance_profile_200.png" in {f.name for f in files}
    assert "The performance profile at 200 obstacles leaves out sac: not evaluated there" in text
    _, text = write_comparisons(rows[:2], [], tmp_path, formats=("md",))
    assert "leaves out" not in text
