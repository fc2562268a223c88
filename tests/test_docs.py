"""The documentation is real: every page's ``navbench`` commands exist with their options, every
page's Python blocks run (with small budgets), the tutorial runs from its first command to its
report (with small budgets), and the built site renders in a real browser."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from navbench.cli import app

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GROUPS = {"spec", "bench", "list"}
#: Every page a reader is sent to: the README, the site's pages, the examples' READMEs.
PAGES = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
PAGES += sorted(ROOT.glob("examples/*/README.md"))
#: What the Python blocks' budgets become when the tests run them (``episodes=10_000``: 3).
SMALL_BUDGETS = [(re.compile(r"\bepisodes=[\d_]+"), "episodes=3")]


def blocks(text: str, language: str) -> list[str]:
    """The fenced code blocks of ``language`` in a Markdown text, in order."""
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def command_lines(text: str) -> list[str]:
    """Every ``navbench ...`` command of a text's bash blocks (comments and pipes cut off;
    lines with a ``<placeholder>`` left out)."""
    lines = []
    for block in blocks(text, "bash"):
        for line in block.splitlines():
            for part in line.split("|"):
                part = part.split("#")[0].strip()
                if part.startswith("navbench ") and "<" not in part:
                    lines.append(part)
    return lines


def test_every_navbench_command_of_every_page_exists_with_its_options():
    commands = [c for page in PAGES for c in command_lines(page.read_text())]
    assert len(commands) > 40
    runner = CliRunner()
    for command in commands:
        words = shlex.split(command)[1:]
        path = (
            words[:2]
            if words[0] in GROUPS and len(words) > 1 and not words[1].startswith("-")
            else words[:1]
        )
        result = runner.invoke(app, [*path, "--help"])
        assert result.exit_code == 0, f"{command}: no such command"
        help_text = re.sub(r"[\s│]+", " ", result.output)
        for flag in (w.split("=")[0] for w in words if w.startswith("--")):
            assert f"{flag} " in help_text or f"{flag}," in help_text, f"{command}: no {flag}"


PYTHON_PAGES = [page for page in PAGES if blocks(page.read_text(), "python")]


@pytest.mark.parametrize("page", PYTHON_PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_python_block_of_a_page_runs(page, tmp_path):
    """A page's Python blocks run one after the other as one script, in a fresh interpreter,
    from a folder where the repository's paths resolve (budgets made small)."""
    script = "\n".join(blocks(page.read_text(), "python"))
    for pattern, small in SMALL_BUDGETS:
        script = pattern.sub(small, script)
    for name in ("navbench", "examples"):
        (tmp_path / name).symlink_to(ROOT / name)
    (tmp_path / "runs").mkdir()
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, f"{page.name}:\n{done.stderr[-3000:]}"


def test_the_pages_have_python_blocks_to_run():
    names = {page.name for page in PYTHON_PAGES}
    assert {"own-algorithm.md", "own-world.md", "environment.md"} <= names


def _small(words: list[str], runs: Path) -> list[str]:
    """A tutorial command with small budgets and the test's store."""
    command = words[0]
    if command == "train":
        sets = [
            "train.robots_per_agent=2",
            "train.validate_every=0",
            "train.validation_episodes=2",
            "algo.learning_starts=32",
            "algo.batch_size=16",
        ]
        small = ["--episodes", "3", *(x for s in sets for x in ("--set", s))]
        return [*words, *small, "--runs", str(runs), "-q"]
    if command == "evaluate":
        return [*words, "--episodes", "3", "--runs", str(runs), "-q"]
    if command == "report":
        at = words.index("--out")
        return [*words[:at], *words[at + 2 :], "--out", str(runs / "report"), "--runs", str(runs)]
    return words


def test_the_tutorial_runs_from_its_first_command_to_its_report(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # its paths are the repository's
    runs = tmp_path / "runs"
    lines = [c for c in command_lines((DOCS / "tutorial.md").read_text()) if "path/to" not in c]
    assert [shlex.split(c)[1] for c in lines][:3] == ["list", "train", "train"]
    runner = CliRunner()
    for line in lines:
        words = _small(shlex.split(line)[1:], runs)
        result = runner.invoke(app, words)
        assert result.exit_code == 0, f"{line}:\n{result.output[-2000:]}"
    report = (runs / "report" / "report.md").read_text()
    assert "| sac-train |" in report and "| td3-train |" in report
    assert "| sac-train | td3-train | clean |" in (runs / "report" / "comparisons.md").read_text()


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built strictly from this checkout, served on 127.0.0.1: its base URL."""
    import functools
    import http.server
    import threading

    out = tmp_path_factory.mktemp("site")
    build = [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(out)]
    quiet = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}  # Material's end-of-life banner
    done = subprocess.run(build, cwd=ROOT, capture_output=True, text=True, timeout=300, env=quiet)
    assert done.returncode == 0, done.stderr[-3000:]
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(out))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


def _browser():
    """Debian's Chromium through Playwright (no browser download); skipped without them, a
    failure in CI."""
    import shutil

    from tests.servers import unavailable

    chromium = shutil.which("chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        unavailable("playwright is not installed (make install)")
    if chromium is None:
        unavailable("no chromium (make services installs Debian's)")
    return sync_playwright, chromium


def test_the_site_s_navigation_and_search_render_without_console_errors(site):
    sync_playwright, chromium = _browser()
    shots = ROOT / "runs" / "site-check"
    shots.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"{site}/", wait_until="networkidle")
        nav = page.locator("nav.md-nav--primary")
        assert nav.count() == 1 and "Tutorial" in nav.inner_text()
        page.screenshot(path=str(shots / "start.png"))
        page.goto(f"{site}/reference/cli/", wait_until="networkidle")
        assert page.locator("h2", has_text="navbench train").count() == 1
        page.keyboard.press("/")  # Material's shortcut to the search box
        page.locator(".md-search__input").type("replay noise", delay=20)
        page.wait_for_selector(".md-search-result__item", timeout=15_000)
        assert page.locator(".md-search-result__item").count() > 3
        page.screenshot(path=str(shots / "reference-search.png"))
        browser.close()
    assert errors == []
    assert (shots / "start.png").stat().st_size > 10_000
