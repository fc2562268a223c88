"""``navbench render``: videos of an agent's held-out episodes (MP4 or GIF)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from navbench.cli.app import app, bad_input, console
from navbench.cli.evaluate import Baseline, EnvFrom, Runs, Target, TrackingUri

#: ``--map`` (``--maps``, evaluate's spelling, taken too): the one map a video films.
FilmedMap = Annotated[
    str | None,
    typer.Option("--map", "--maps", help="A map world's map to film (YAML or packaged name; one)."),
]


@app.command()
def render(
    target: Target = None,
    algo: Baseline = None,
    env_from: EnvFrom = None,
    episodes: Annotated[int, typer.Option(min=1, help="Held-out scenarios to film.")] = 1,
    scenarios: Annotated[
        str | None,
        typer.Option(
            help="Scenario seeds to film, comma-separated (default: the first --episodes of "
            "navbench evaluate's, from 1000000000)."
        ),
    ] = None,
    obstacles: Annotated[
        int | None,
        typer.Option(help="Cylinders in the room (default: the first of the run's eval: counts)."),
    ] = None,
    map_: FilmedMap = None,
    sensor_noise: Annotated[float | None, typer.Option(help="Sensor noise std.")] = None,
    seed: Annotated[
        int | None, typer.Option(help="Which seed of a run or checkpoint (default: its first).")
    ] = None,
    out: Annotated[Path, typer.Option(help="The video: .mp4 or .gif.")] = Path(
        "runs/videos/episode.mp4"
    ),
    fps: Annotated[
        float, typer.Option(min=0, help="Frames per second (0: one step per dt, real time).")
    ] = 0,
    tracking_uri: TrackingUri = None,
    runs: Runs = Path("runs"),
) -> None:
    """Film any agent navbench evaluates (policy, run, SB3 model, module:function, oracle,
    reactive) on held-out scenarios of its world: floor plan or room, people, the robot with
    its rays, the goal, the path so far, a caption."""
    from navbench.atomic import check_writable_file
    from navbench.envs.seeds import evaluation_seeds, seen_in_training
    from navbench.evaluation.targets import resolve_agents
    from navbench.evaluation.videos import VIDEO_SUFFIXES, render_agent

    with bad_input():
        check_writable_file(out, "--out")  # a folder first: it has no suffix to name
        if out.suffix.lower() not in VIDEO_SUFFIXES:
            raise ValueError(f"--out: a video is .mp4 or .gif, got {out.name}")
        if map_ is not None and len([m for m in map_.split(",") if m.strip()]) > 1:
            raise ValueError(f"--map: a video films one map; give one of {map_}")
        resolved, _ = resolve_agents(target, algo, env_from, tracking_uri, runs, map_, "render")
        agents = resolved.agents
        agent = agents[0] if seed is None else next((a for a in agents if a.seed == seed), None)
        if agent is None:
            raise ValueError(f"--seed: the target has seeds {[a.seed for a in agents]}")
        seeds = evaluation_seeds(episodes) if scenarios is None else _seeds(scenarios)
        params = _filmed_world(resolved, obstacles, sensor_noise)
        with console.status(f"filming {len(seeds)} episode(s)"):
            path, films = render_agent(agent, resolved.env_name, params, seeds, out, fps)
    for film in films:
        seen = seen_in_training(film.seed)
        note = f" [yellow](among the {seen} scenarios' seeds: not held out)[/]" if seen else ""
        console.print(f"scenario {film.seed}: {film.trace.outcome} after {film.steps} steps{note}")
    console.print(f"video: [bold]{path}[/]")


def _filmed_world(resolved, obstacles: int | None, sensor_noise: float | None) -> dict:
    """The world's parameters in the first of evaluate's conditions, faults off, the obstacle
    count and noise as asked: the world its table counts."""
    from navbench.evaluation.targets import check_conditions, evaluation_plan

    conds, _ = evaluation_plan(
        resolved,
        obstacles=None if obstacles is None else str(obstacles),
        fault="none",
        fault_probs="0",
        sensor_noise=str(sensor_noise or 0.0),
    )
    check_conditions(resolved.env_name, resolved.env_params, conds[:1], "render")
    return conds[0].env_params(resolved.env_params, resolved.env_name)


def _seeds(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"--scenarios: expected comma-separated seeds, got {text!r}") from None
    if not seeds:
        raise ValueError("--scenarios: expected at least one seed")
    return seeds
