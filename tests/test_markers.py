"""The suite's marked groups: ``make test-fast`` leaves out exactly the learning tests and the
tests that start real servers."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _collected(marks: str) -> list[str]:
    command = [sys.executable, "-m", "pytest", "-q", "--collect-only", "-m", marks, "tests"]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return [line for line in result.stdout.splitlines() if "::" in line]


def test_test_fast_starts_no_server_and_trains_no_learning_test():
    """Seen: ``make test-fast`` ran the many-machine tests (minutes with PostgreSQL present)."""
    makefile = (ROOT / "Makefile").read_text()
    marks = re.search(r'test-fast: install\n\t.*-m "([^"]+)"', makefile)[1]
    fast = _collected(marks)
    assert fast and not [t for t in fast if "many_machines/" in t or "test_learning" in t]
    assert not [t for t in fast if "test_ui.py::test_the_ui_says_its_url" in t]
    servers = _collected("servers")
    assert {t.split("::")[0] for t in servers} >= {
        "tests/many_machines/test_servers.py",
        "tests/many_machines/test_storage_faults.py",
    }
