"""The shortcut flags of a run spec (``--algo``, ``--episodes``, ``--seeds`` ...), which
``navbench train``, ``navbench spec show`` and ``navbench spec validate`` all take, and the
spec fields they set."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from navbench.cli.app import OLD_OUT as OLD

Algo = Annotated[str | None, typer.Option(help="Algorithm (navbench list algos).")]
NoiseStd = Annotated[
    float | None,
    typer.Option(
        help="Replay noise std of any off-policy learner (algo.noise_std; td3 -> dl-td3)."
    ),
]
Episodes = Annotated[int | None, typer.Option(help="Training episodes per seed.")]
Seeds = Annotated[str | None, typer.Option(help="Seeds, e.g. 0,1,2 (one agent each).")]
Obstacles = Annotated[str | None, typer.Option(help="Obstacle count (150) or range (100-200).")]
MapOption = Annotated[
    str | None,
    typer.Option(
        "--map",
        help="Train on floor plans: a ROS map YAML, a packaged map (depot, willow, "
        "tb3-sandbox) or several, comma-separated (env.name navbench/IndoorNavMap-v0, env.map).",
    ),
]
Experiment = Annotated[str | None, typer.Option(help="MLflow experiment.")]
TrackingUri = Annotated[
    str | None, typer.Option(help="MLflow tracking URI (default: sqlite under --out).")
]
Out = Annotated[
    Path | None,
    typer.Option("--runs", "--out", help=f"Folder of the local store (default: runs){OLD}."),
]
Device = Annotated[
    str | None,
    typer.Option(help="Where the agents learn: cpu (default) or cuda; with --resume too."),
]


def shortcuts(
    *,
    algo: str | None,
    noise_std: float | None,
    episodes: int | None,
    seeds: str | None,
    obstacles: str | None,
    map_: str | None,
    experiment: str | None,
    tracking_uri: str | None,
    out: Path | None,
    device: str | None,
) -> dict[str, object]:
    """The spec fields the shortcut flags set (``{"algo.name": "td3", ...}``; None: a flag
    not given), for :func:`navbench.spec.load_spec`; a bad list or range raises
    :class:`~navbench.spec.SpecError`."""
    from navbench.spec import parse_int_list, parse_obstacles

    return {
        "algo.name": algo,
        "algo.noise_std": noise_std,
        "train.episodes": episodes,
        "train.seeds": parse_int_list(seeds, "--seeds") if seeds is not None else None,
        "env.n_obstacles": parse_obstacles(obstacles) if obstacles is not None else None,
        **map_fields(map_),
        "tracking.experiment": experiment,
        "tracking.tracking_uri": tracking_uri,
        "tracking.out": str(out) if out is not None else None,
        "train.device": device,
    }


#: The parameter names of the shortcut flags, as the commands that take them name them.
NAMES = (
    "algo",
    "noise_std",
    "episodes",
    "seeds",
    "obstacles",
    "map_",
    "experiment",
    "tracking_uri",
    "out",
    "device",
)


def map_fields(maps: str | None) -> dict[str, object]:
    """The spec fields ``--map`` sets: the map world and its map(s) (a list when several are
    given, comma-separated); none without it."""
    if maps is None:
        return {}
    names = [m.strip() for m in maps.split(",") if m.strip()]
    return {
        "env.name": "navbench/IndoorNavMap-v0",
        "env.map": names[0] if len(names) == 1 else names,
    }


def shortcuts_in(params: dict[str, object]) -> dict[str, object]:
    """:func:`shortcuts` of a command's parameters (its ``locals()``: the other ones are
    ignored)."""
    return shortcuts(**{name: params[name] for name in NAMES})  # type: ignore[arg-type]


def check_runs_folder(spec: Any, flags: dict[str, object]) -> None:
    """``ValueError`` (one line naming ``--runs`` when that flag gave it, else the spec's
    ``tracking.out``) unless a training of ``spec`` can write its checkpoints and artifacts
    in ``spec.tracking.out`` (nothing is made)."""
    from navbench.atomic import check_writable_folder

    given = "--runs" if flags.get("tracking.out") is not None else "tracking.out"
    check_writable_folder(spec.tracking.out, given)
