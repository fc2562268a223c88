"""The README's commands are real: every `navbench ...` line it shows names a command that
exists and only options that command has; every `make` target it names exists."""

import re
import shlex
from pathlib import Path

from typer.testing import CliRunner

from navbench.cli import app

ROOT = Path(__file__).resolve().parents[1]
GROUPS = {"spec", "bench", "list"}


def _command_lines(text: str) -> list[str]:
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            for part in line.split("|"):
                part = part.split("#")[0].strip()
                if part.startswith("navbench ") and "<" not in part:
                    lines.append(part)
    return lines


def test_every_navbench_command_in_the_docs_exists_with_its_options():
    texts = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    texts += [ROOT / "examples" / "plugin" / "README.md"]
    commands = [c for path in texts for c in _command_lines(path.read_text())]
    assert len(commands) > 20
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


def test_every_make_target_the_readme_names_exists():
    makefile = (ROOT / "Makefile").read_text()
    targets = set(re.findall(r"^([a-z-]+):", makefile, flags=re.M))
    named = set(re.findall(r"`make ([a-z-]+)`", (ROOT / "README.md").read_text()))
    named |= set(re.findall(r"^make ([a-z-]+)", (ROOT / "README.md").read_text(), flags=re.M))
    assert named and named <= targets, named - targets
