"""Writes that cannot be half-done (navbench.atomic), and the check that a folder can be
written before work whose results it will hold."""

import re

import pytest

from navbench.atomic import atomic_write_text, check_writable_file, check_writable_folder


def test_an_atomic_write_leaves_only_the_target(tmp_path):
    target = atomic_write_text(tmp_path / "deep" / "file.txt", "one")
    atomic_write_text(target, "two")
    assert target.read_text() == "two" and [p.name for p in target.parent.iterdir()] == ["file.txt"]


def test_a_folder_that_can_be_made_passes_and_nothing_is_left(tmp_path):
    check_writable_folder(tmp_path, "--out")
    check_writable_folder(tmp_path / "a" / "b", "--out")  # made later, by the writes
    assert list(tmp_path.iterdir()) == []


def test_a_file_in_the_way_is_one_line_naming_the_field(tmp_path):
    (tmp_path / "afile").write_text("")
    for path in (tmp_path / "afile", tmp_path / "afile" / "runs"):
        with pytest.raises(ValueError) as caught:
            check_writable_folder(path, "--runs")
        (line,) = str(caught.value).splitlines()
        assert line.startswith(f"--runs: cannot write in {path} (Not a directory")


def test_a_dangling_link_in_the_way_is_refused_not_walked_past(tmp_path):
    """A link whose target is gone does not "exist", but mkdir cannot make a folder there."""
    (tmp_path / "gone").symlink_to(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="Not a directory"):
        check_writable_folder(tmp_path / "gone" / "runs", "--out")


def test_a_file_path_that_is_a_folder_or_under_a_file_is_one_line(tmp_path):
    check_writable_file(tmp_path / "new" / "out.json", "--out")  # its folder made by the write
    with pytest.raises(
        ValueError, match=f"^--out: {re.escape(str(tmp_path))} is a folder; give --out"
    ):
        check_writable_file(tmp_path, "--out")
    (tmp_path / "afile").write_text("")
    with pytest.raises(ValueError, match=r"^--out: cannot write in .*afile \(Not a directory"):
        check_writable_file(tmp_path / "afile" / "out.json", "--out")
