"""A spec as it will be used: every value, the algorithm's hyperparameters resolved, and where
each one came from (the spec file, a flag or ``--set``, the algorithm's preset, or navbench's
default)."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from navbench.agents.registry import spec_key
from navbench.spec.loading import load_spec, parse_set, read_spec_file
from navbench.spec.run_spec import RunSpec

#: Keys of a sweep file that a run spec does not have.
SWEEP_KEYS = ("space", "grid", "base", "set", "direction", "sampler_seed", "study", "pruner")


def refuse_sweep_file(path: str | Path) -> None:
    """Raise ``ValueError`` (one line) when ``path`` holds a sweep file (``space:``) or a
    campaign file (``grid:``), not a run spec, saying what it is and the command that runs it."""
    data = read_spec_file(path)
    found = [key for key in SWEEP_KEYS if key in data]
    grid = data.get("grid")
    if isinstance(grid, Mapping) and grid:
        sizes = [len(v) if isinstance(v, list) else 1 for v in grid.values()]
        what = (
            f"a campaign file (a grid of {math.prod(sizes)} training runs over "
            f"{', '.join(map(str, grid))})"
        )
    elif "space" in found:
        what = f"a sweep file (it has {', '.join(found)})"
    else:
        return
    raise ValueError(
        f"spec file: {path} is {what}, not a run spec; run it with: navbench sweep {path}"
    )


def explained(
    path: str | Path | None = None,
    sets: Iterable[str] = (),
    shortcuts: Mapping[str, Any] | None = None,
) -> str:
    """The resolved spec as YAML with a comment per value saying where it came from."""
    spec = load_spec(path, sets, shortcuts)
    from_file = _flatten(read_spec_file(path)) if path is not None else {}
    flagged = {".".join(p) for p, _ in (parse_set(s) for s in sets)}
    flagged |= {k for k, v in (shortcuts or {}).items() if v is not None}
    algo = _algorithm_values(spec)
    lines = []
    for section, values in spec.model_dump(mode="json").items():
        lines.append(f"{section}:")
        if section == "algo":  # the spec calls replay noise noise_std (and so on)
            named = {spec_key(k): v for k, v in algo.items()}
            values = {"name": values["name"], "preset": values["preset"], **named}
        for key, value in values.items():
            dotted = f"{section}.{key}"
            from_algorithm = section == "algo" and key not in ("name", "preset")
            source = _source(dotted, flagged, from_file, from_algorithm)
            lines.append(f"  {key}: {json.dumps(value)}  # {source}")
    return "\n".join(lines) + "\n"


def _algorithm_values(spec: RunSpec) -> dict[str, Any]:
    """The algorithm's resolved hyperparameters (a baseline has none)."""
    from navbench.agents import ALGOS

    if not ALGOS.get(spec.algo.name).learning:
        return {}
    return spec.algo.agent_config().model_dump(mode="json")


def _source(key: str, flagged: set[str], from_file: dict[str, Any], preset: bool) -> str:
    if key in flagged:
        return "flag"
    if key in from_file or any(k.startswith(key + ".") for k in from_file):
        return "file"
    return "preset" if preset else "default"


def _flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and prefix.count(".") < 1 and name != "env.reward":
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out
