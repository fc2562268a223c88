"""The speed block of docs/background/speed.md: rendered from results, swapped in between its
markers."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from navbench.bench.markdown import END, START, readme_block, replace_block, train_table
from navbench.cli import app

TRAIN = {
    "navbench": {"1": 600.0, "8": 2400.0},
    "sac": {"1": 400.0, "8": 1600.0},
    "floor": {"td3": {"1": 4000.0, "8": 9600.0}, "sac": {"1": 3200.0, "8": 6400.0}},
    "threads": {"td3": {"1": 1, "8": 2}, "sac": {"1": 1, "8": 2}},
    "sb3_td3": 300.0,
}
ENV = {"vector": {"1": 3500.0, "64": 80000.0}, "single": 3000.0, "map": {"1024": 9000.0}}


def test_the_training_table_says_fractions_of_the_floor_and_of_sb3():
    table = train_table(TRAIN)
    assert "| navbench td3 | 8 | 2 | 2,400 | 9,600 | 25% | 8.00x |" in table
    assert "| navbench sac | 1 | 1 | 400 | 3,200 | 12% | 1.33x |" in table
    assert "| Stable-Baselines3 TD3 | 1 | 1 | 300 |" in table


def test_the_block_replaces_only_what_is_between_the_markers():
    text = f"# title\nbefore\n{START}\nold numbers\n{END}\nafter\n"
    block = readme_block(ENV, TRAIN, "0123456789abcdef")
    new = replace_block(text, block)
    assert new.startswith("# title\nbefore\n") and new.endswith("\nafter\n")
    assert "old numbers" not in new and "| native vector env | 64 | 80,000 |" in new
    assert "at commit 0123456" in new
    assert "| map world, Willow office (native vector env) | 1024 | 9,000 |" in new
    assert replace_block(new, block) == new  # regenerating is idempotent
    with pytest.raises(ValueError, match="needs one"):
        replace_block("no markers here", block)


def test_writing_into_a_file_without_markers_fails_before_timing(tmp_path):
    target = tmp_path / "README.md"
    target.write_text("# no speed block\n")
    result = CliRunner().invoke(app, ["bench", "readme", "--write", str(target)])
    assert result.exit_code == 2 and "--write" in result.output and "needs one" in result.output
    assert target.read_text() == "# no speed block\n"


def test_the_speed_page_has_the_speed_block():
    page = (Path(__file__).parents[2] / "docs" / "background" / "speed.md").read_text()
    replace_block(page, "")  # raises if the markers are missing


def test_a_long_block_says_how_its_training_rows_were_timed():
    block = readme_block(ENV, TRAIN, "0123456789abcdef", long_steps=20_000)
    assert "`navbench bench readme --long --write docs/background/speed.md`" in block
    assert "each row 20,000 timed steps in one run" in block
    assert "--long" not in readme_block(ENV, TRAIN, "0123456789abcdef")


def test_bench_readme_long_times_training_deep_and_writes_the_block(monkeypatch, tmp_path):
    import navbench.bench as bench
    from navbench.cli.bench import LONG_STEPS

    asked = {}

    def timed(**kwargs):  # the runs themselves take minutes: what they are asked is the point
        asked.update(kwargs)
        return TRAIN

    monkeypatch.setattr(bench, "bench_train", timed)
    monkeypatch.setattr(bench, "bench_env", lambda: ENV)
    target = tmp_path / "speed.md"
    target.write_text(f"# Speed\n{START}\nold\n{END}\n")
    result = CliRunner().invoke(app, ["bench", "readme", "--long", "--write", str(target)])
    assert result.exit_code == 0, result.output
    assert (asked["steps"], asked["repeats"]) == (LONG_STEPS, 1)
    written = target.read_text()
    assert f"each row {LONG_STEPS:,} timed steps" in written and "old" not in written
