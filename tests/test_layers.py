"""The import graph follows the stages a run passes through: a module imports only from its
own stage or the stages below it, never upward (docs/background/layout.md).

    common (files, registry, tracking, profiling) < envs < agents < spec < training
    < evaluation < reporting, deploy < tuning, bench < cli

Imports inside functions count too: a lazy import is still a dependency.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "navbench"
#: Each stage's rank; a module of rank r may import modules of rank <= r.
RANKS = {
    "common": 0,
    "envs": 1,
    "agents": 2,
    "spec": 3,
    "training": 4,
    "evaluation": 5,
    "reporting": 6,
    "deploy": 6,
    "tuning": 7,
    "bench": 7,
    "cli": 8,
}
#: The package facade (``navbench.load_policy``, the hook that registers the worlds when
#: gymnasium is imported) stands above every stage.
FACADE = {"navbench", "navbench.__main__", "navbench.gym_registration"}


def stage(module: str) -> str:
    """The stage of ``navbench.x.y``: its subpackage, or ``common`` for a top-level module."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in RANKS else "common"


def _module_name(path: Path, package: Path) -> str:
    relative = path.relative_to(package.parent).with_suffix("")
    parts = list(relative.parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path, module: str) -> list[tuple[int, str]]:
    """(line, module) of every navbench module that ``path`` (module ``module``) imports, at
    any depth."""
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the module's package
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                name = f"{base}.{node.module}" if node.module else base
            else:
                name = node.module or ""
            found.append((node.lineno, name))
    return sorted((line, name) for line, name in found if name.split(".")[0] == "navbench")


def upward_imports(package: Path = PACKAGE) -> list[str]:
    """Every import of a module from a later stage, as ``file:line: a -> b (module)``."""
    bad = []
    for path in sorted(package.rglob("*.py")):
        module = _module_name(path, package)
        if module in FACADE:
            continue
        mine = RANKS[stage(module)]
        for line, target in imports_of(path, module):
            if target not in FACADE and RANKS[stage(target)] > mine:
                where = path.relative_to(package.parent)
                bad.append(f"{where}:{line}: {stage(module)} -> {stage(target)} ({target})")
    return bad


def test_no_stage_imports_a_later_one():
    assert upward_imports() == []


def test_the_check_sees_an_upward_import(tmp_path):
    """The rule is not vacuous: an envs module drawing through reporting (as gym_env.py did) and
    a relative import into training are both caught."""
    fake = tmp_path / "navbench"
    (fake / "envs").mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    (fake / "envs" / "__init__.py").write_text("")
    (fake / "envs" / "bad.py").write_text(
        "def draw():\n    from navbench.reporting.plots import render_scene\n"
        "from ..training import trainer\n"
    )
    assert upward_imports(fake) == [
        "navbench/envs/bad.py:2: envs -> reporting (navbench.reporting.plots)",
        "navbench/envs/bad.py:3: envs -> training (navbench.training)",
    ]
