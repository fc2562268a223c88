"""The README is the front door: short, its `make` targets exist, and it leads into every part
of the manual (the commands of every page are checked in tests/test_docs.py)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_every_make_target_the_pages_name_exists():
    makefile = (ROOT / "Makefile").read_text()
    targets = set(re.findall(r"^([a-z-]+):", makefile, flags=re.M))
    pages = [README, *(p.read_text() for p in sorted((ROOT / "docs").rglob("*.md")))]
    named = {t for text in pages for t in re.findall(r"`make ([a-z-]+)`", text)}
    named |= {t for text in pages for t in re.findall(r"^make ([a-z-]+)", text, flags=re.M)}
    assert {"run", "test", "docs"} <= named <= targets, named - targets


def test_the_readme_is_short_and_links_every_part_of_the_manual():
    assert len(README.splitlines()) <= 160
    linked = set(re.findall(r"\]\((docs/[^)#]+)", README))
    for path in linked:
        assert (ROOT / path).is_file(), path
    sections = {"getting-started.md", "tutorial.md", "how-to", "background", "environment.md"}
    assert all(any(s in link for link in linked) for s in sections)
