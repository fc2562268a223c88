"""An installed distribution for registry tests: a module and a dist-info folder declaring its
entry points, on ``sys.path`` (importlib.metadata finds it as it finds any installed package)."""

import sys
from pathlib import Path


def install_fake_plugin(
    folder: Path, monkeypatch, module: str, source: str, group: str, entries: dict[str, str]
) -> None:
    """Write ``module.py`` holding ``source`` and a ``<module>-1.0.dist-info`` whose entry
    points in ``group`` are ``entries`` (name -> ``module:attr``), and put ``folder`` first on
    ``sys.path``; the module is forgotten again when the test ends."""
    (folder / f"{module}.py").write_text(source)
    dist = folder / f"{module}-1.0.dist-info"
    dist.mkdir()
    name = module.replace("_", "-")
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    lines = "".join(f"{key} = {value}\n" for key, value in entries.items())
    (dist / "entry_points.txt").write_text(f"[{group}]\n{lines}")
    monkeypatch.syspath_prepend(str(folder))
    monkeypatch.delitem(sys.modules, module, raising=False)
