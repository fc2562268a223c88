"""The ``navbench`` command line: parse, call the library, print with rich.

Heavy libraries (torch, mlflow, gymnasium, matplotlib) are imported inside the commands, so
``navbench --help`` starts fast.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

app = typer.Typer(
    name="navbench",
    help="Train, evaluate, tune and compare deep-RL agents for indoor robot navigation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
list_app = typer.Typer(help="List what is registered.", no_args_is_help=True)
bench_app = typer.Typer(help="Measure throughput (medians of repeated runs).", no_args_is_help=True)
app.add_typer(list_app, name="list")
app.add_typer(bench_app, name="bench")

console = Console(soft_wrap=True)
errors = Console(stderr=True, soft_wrap=True)


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print one error line to stderr and return the Exit to raise (exit code 2 = bad input)."""
    errors.print(f"[bold red]error:[/] {message}", highlight=False)
    return typer.Exit(code)


def parse_counts(text: str, option: str) -> list[int]:
    """``"1,64,1024"`` -> ``[1, 64, 1024]``; a bad list exits with one error line."""
    try:
        counts = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        counts = []
    if not counts or min(counts) < 1:
        raise fail(f"{option}: expected comma-separated integers >= 1, got {text!r}")
    return counts


@app.callback()
def main(
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.")] = False,
) -> None:
    """navbench: DDPG, DL-DDPG and TD3 for indoor robot navigation, tracked in MLflow."""
    if version:
        from navbench import __version__

        console.print(f"navbench {__version__}")
        raise typer.Exit()


@list_app.command("envs")
def list_envs() -> None:
    """Environments registered with navbench (including plugins)."""
    from navbench.envs import ENVS

    table = Table("name", "description", title="environments")
    for entry in ENVS:
        table.add_row(entry.name, entry.description)
    console.print(table)


@app.command()
def demo(
    obstacles: Annotated[
        int, typer.Option(help="Number of cylinders (0 to the lattice's 400 sites).")
    ] = 150,
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    out: Annotated[Path, typer.Option(help="Where to write the PNG.")] = Path("runs/demo.png"),
) -> None:
    """Drive one episode with the reactive controller and draw it (map + speed profile)."""
    from navbench.demo import run_demo

    try:
        result = run_demo(obstacles=obstacles, seed=seed, out=out)
    except ValueError as error:
        raise fail(str(error)) from None
    console.print(
        f"{result.outcome} after {result.steps} steps ({result.time_s:g} s, "
        f"{result.path_length_m:.1f} m driven); picture: [bold]{result.picture}[/]"
    )


@bench_app.command("env")
def bench_env_command(
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 200,
    repeats: Annotated[int, typer.Option(min=1, help="Timed repeats (median reported).")] = 5,
    sizes: Annotated[
        str, typer.Option(help="Comma-separated robot counts N of the vector env.")
    ] = "1,64,1024",
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
) -> None:
    """Robot-steps per second of the native vector env (N = 1, 64, 1024) and the single env."""
    from navbench.bench import bench_env

    counts = parse_counts(sizes, "--sizes")
    if not as_json:
        console.print(f"[dim]timing IndoorNav at {obstacles} obstacles, {repeats} repeats...[/]")
    try:
        result = bench_env(sizes=counts, obstacles=obstacles, repeats=repeats)
    except ValueError as error:
        raise fail(str(error)) from None
    if as_json:
        print(json.dumps(result))
        return
    table = Table("env", "robots", "robot-steps/s", title=f"IndoorNav-v0, {obstacles} obstacles")
    for n, sps in result["vector"].items():  # type: ignore[union-attr]
        table.add_row("vector (native)", n, f"{sps:,.0f}")
    table.add_row("single (gymnasium.make)", "1", f"{result['single']:,.0f}")
    console.print(table)


@bench_app.command("train")
def bench_train_command(
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 150,
    steps: Annotated[int, typer.Option(min=10, help="Timed env steps per repeat.")] = 300,
    repeats: Annotated[int, typer.Option(min=1, help="Timed repeats (median reported).")] = 3,
    sizes: Annotated[str, typer.Option(help="Comma-separated population sizes K.")] = "1,4,8,16",
    sb3: Annotated[bool, typer.Option(help="Also time Stable-Baselines3's TD3.")] = True,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
) -> None:
    """Agent-steps per second of TD3 training for populations of K agents, against SB3.

    One update per step; Stable-Baselines3's TD3 runs on the same env in the same run.
    """
    from navbench.bench import bench_train

    counts = parse_counts(sizes, "--sizes")
    if not as_json:
        console.print(f"[dim]timing TD3 training at {obstacles} obstacles, {repeats} repeats...[/]")
    result = bench_train(
        sizes=counts, obstacles=obstacles, steps=steps, repeats=repeats, include_sb3=sb3
    )
    if as_json:
        print(json.dumps(result))
        return
    sb3_sps = result.get("sb3_td3")
    table = Table(
        "trainer",
        "agents",
        "agent-steps/s",
        "per agent",
        "vs SB3 TD3",
        title=f"TD3 training, {obstacles} obstacles",
    )
    for k, sps in result["navbench"].items():  # type: ignore[union-attr]
        ratio = f"{sps / sb3_sps:.2f}x" if sb3_sps else "-"
        table.add_row("navbench population", k, f"{sps:,.0f}", f"{sps / int(k):,.0f}", ratio)
    if sb3_sps:
        table.add_row("stable-baselines3 TD3", "1", f"{sb3_sps:,.0f}", f"{sb3_sps:,.0f}", "1.00x")
    console.print(table)


@list_app.command("algos")
def list_algos() -> None:
    """Algorithms registered with navbench (learning ones and baselines, including plugins)."""
    from navbench.algos import ALGOS

    table = Table("name", "kind", "description", title="algorithms")
    for entry in ALGOS:
        table.add_row(
            entry.name, "learning" if entry.value.learning else "baseline", entry.description
        )
    console.print(table)


# ---------------------------------------------------------------------------- specs, train
spec_app = typer.Typer(help="Show, check or describe run specs.", no_args_is_help=True)
app.add_typer(spec_app, name="spec")

SpecFile = Annotated[
    Path | None, typer.Argument(help="YAML or TOML spec file (default: built-in defaults).")
]
SetOption = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override a field: section.field=value (repeatable)."),
]


@contextlib.contextmanager
def bad_input() -> Iterator[None]:
    """Turn spec, tracking and parameter errors into a few lines on stderr and exit code 2."""
    from navbench.spec import SpecError
    from navbench.tracking import TrackingError

    try:
        yield
    except SpecError as error:
        for line in error.lines:
            errors.print(f"[bold red]error:[/] {line}", highlight=False)
        raise typer.Exit(2) from None
    except (TrackingError, ValueError, KeyError) as error:
        message = error.args[0] if isinstance(error, KeyError) and error.args else error
        raise fail(str(message)) from None


def _shortcuts(
    algo: str | None,
    noise_std: float | None,
    episodes: int | None,
    seeds: str | None,
    obstacles: str | None,
    experiment: str | None,
    tracking_uri: str | None,
    out: Path | None,
) -> dict[str, object]:
    from navbench.spec import parse_int_list, parse_obstacles

    return {
        "algo.name": algo,
        "algo.noise_std": noise_std,
        "train.episodes": episodes,
        "train.seeds": parse_int_list(seeds, "--seeds") if seeds is not None else None,
        "env.n_obstacles": parse_obstacles(obstacles) if obstacles is not None else None,
        "tracking.experiment": experiment,
        "tracking.tracking_uri": tracking_uri,
        "tracking.out": str(out) if out is not None else None,
    }


@spec_app.command("show")
def spec_show(spec_file: SpecFile = None, set_: SetOption = None) -> None:
    """Print the resolved spec (file + overrides + defaults) as YAML."""
    from navbench.spec import load_spec

    with bad_input():
        spec = load_spec(spec_file, set_ or [])
    print(spec.to_yaml(), end="")


@spec_app.command("validate")
def spec_validate(
    spec_file: Annotated[Path, typer.Argument(help="Spec file to check.")], set_: SetOption = None
) -> None:
    """Check a spec; exit 0 if valid, 2 with one line per problem otherwise."""
    from navbench.spec import load_spec

    with bad_input():
        spec = load_spec(spec_file, set_ or [])
    console.print(
        f"[green]valid[/]: {spec_file} ({spec.algo.name}, {spec.train.episodes} episodes "
        f"x {len(spec.train.seeds)} seeds)"
    )


@spec_app.command("schema")
def spec_schema(
    out: Annotated[Path | None, typer.Option(help="Write the JSON schema here.")] = None,
) -> None:
    """The RunSpec JSON schema (for editors and validators)."""
    from navbench.atomic import atomic_write_text
    from navbench.spec import RunSpec

    text = json.dumps(RunSpec.model_json_schema(), indent=2)
    if out is None:
        print(text)
    else:
        atomic_write_text(out, text + "\n")
        console.print(f"schema written to {out}")


@app.command()
def train(
    spec_file: SpecFile = None,
    algo: Annotated[str | None, typer.Option(help="Algorithm (navbench list algos).")] = None,
    noise_std: Annotated[
        float | None, typer.Option(help="DL-DDPG replay noise std (algo.noise_std).")
    ] = None,
    episodes: Annotated[int | None, typer.Option(help="Training episodes per seed.")] = None,
    seeds: Annotated[str | None, typer.Option(help="Seeds, e.g. 0,1,2 (one agent each).")] = None,
    obstacles: Annotated[
        str | None, typer.Option(help="Obstacle count (150) or range (100-200).")
    ] = None,
    experiment: Annotated[str | None, typer.Option(help="MLflow experiment.")] = None,
    tracking_uri: Annotated[
        str | None, typer.Option(help="MLflow tracking URI (default: sqlite under --out).")
    ] = None,
    out: Annotated[Path | None, typer.Option(help="Folder for runs (default: runs).")] = None,
    set_: SetOption = None,
    resume: Annotated[
        str | None, typer.Option(help="Continue the training run with this MLflow run id.")
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Train a population (one agent per seed) and track it in MLflow."""
    from navbench import experiment as exp
    from navbench.display import TrainDisplay, stop_on_interrupt
    from navbench.spec import DEFAULT_RUNS_DIR, load_spec

    display = TrainDisplay(console, quiet=quiet)
    with bad_input():  # everything that can be wrong with the input is checked here
        if resume is not None:
            if (
                spec_file is not None
                or set_
                or any(
                    v is not None for v in (algo, noise_std, episodes, seeds, obstacles, experiment)
                )
            ):
                raise ValueError(
                    "--resume: continues a run as it was specified; drop the other options"
                )
            stopped = exp.open_resume(resume, tracking_uri, out or DEFAULT_RUNS_DIR)
        else:
            shortcuts = _shortcuts(
                algo, noise_std, episodes, seeds, obstacles, experiment, tracking_uri, out
            )
            spec = load_spec(spec_file, set_ or [], shortcuts)
            exp.check_trainable(spec)
            from navbench.tracking import Tracker

            tracker = Tracker.connect(spec.tracking.tracking_uri, spec.tracking.out)
    with stop_on_interrupt(display) as stop, display:
        if resume is not None:
            outcome = exp.resume(stopped, observer=display, should_stop=stop)
        else:
            outcome = exp.train(spec, observer=display, should_stop=stop, tracker=tracker)
    display.summary(outcome)


@app.command()
def ui(
    port: Annotated[int, typer.Option(help="Port on localhost.")] = 5000,
    tracking_uri: Annotated[str | None, typer.Option(help="Store to browse.")] = None,
    out: Annotated[Path, typer.Option(help="Folder of the local store.")] = Path("runs"),
) -> None:
    """Start the MLflow UI on the same store, bound to 127.0.0.1."""
    import os
    import subprocess
    import sys

    from navbench.tracking import default_tracking_uri

    uri = tracking_uri or default_tracking_uri(out)
    console.print(f"MLflow UI for {uri} at http://127.0.0.1:{port} (Ctrl-C to stop)")
    command = [
        sys.executable,
        "-m",
        "mlflow",
        "ui",
        "--backend-store-uri",
        uri,
        "--host",
        "127.0.0.1",
        "--port",
        str(port),
    ]
    if uri.startswith("sqlite:///"):
        command += ["--default-artifact-root", (out / "mlartifacts").resolve().as_uri()]
    with contextlib.suppress(KeyboardInterrupt):
        raise typer.Exit(subprocess.call(command, env=os.environ.copy()))


@app.command()
def evaluate(
    target: Annotated[
        str | None,
        typer.Argument(
            help="Training run id, 'latest', 'latest:<run name>', a trainer checkpoint or a "
            "policy file."
        ),
    ] = None,
    algo: Annotated[
        str | None, typer.Option(help="Evaluate a baseline instead (e.g. reactive).")
    ] = None,
    experiment: Annotated[
        str, typer.Option(help="MLflow experiment of a baseline's evaluation run.")
    ] = "navbench",
    episodes: Annotated[int, typer.Option(min=1, help="Episodes per scenario.")] = 1000,
    obstacles: Annotated[
        str, typer.Option(help="Obstacle counts, e.g. 100,150,200.")
    ] = "100,150,200",
    fault: Annotated[str, typer.Option(help="Fault mode: none, delay or runaway.")] = "none",
    fault_prob: Annotated[str, typer.Option(help="Fault probabilities, e.g. 0,0.1,0.2.")] = "0",
    sensor_noise: Annotated[str, typer.Option(help="Sensor noise stds, e.g. 0,0.05,0.1.")] = "0",
    out: Annotated[
        Path | None, typer.Option(help="Write episodes.csv and summary.csv here.")
    ] = None,
    tracking_uri: Annotated[str | None, typer.Option(help="MLflow tracking URI.")] = None,
    runs: Annotated[Path, typer.Option(help="Folder of the local store.")] = Path("runs"),
    spl: Annotated[
        bool, typer.Option(help="Plan every scenario with the oracle for SPL (slower).")
    ] = True,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Only the table.")] = False,
) -> None:
    """Evaluate policies or a baseline on held-out scenarios, with 95 % intervals.

    The scenarios are the same for every algorithm; results go to the training run when given
    one (or to a run of their own for a baseline).
    """
    from navbench import experiment as exp
    from navbench.evaluate import conditions, evaluate_agents
    from navbench.spec import parse_float_list, parse_int_list

    with bad_input():
        if fault not in ("none", "delay", "runaway"):
            raise ValueError(f"--fault: must be none, delay or runaway, got {fault!r}")
        counts = parse_int_list(obstacles, "--obstacles")
        probs = parse_float_list(fault_prob, "--fault-prob")
        noises = parse_float_list(sensor_noise, "--sensor-noise")
        if any(not 0 <= p <= 1 for p in probs):
            raise ValueError(f"--fault-prob: probabilities must be in [0, 1], got {fault_prob}")
        if any(p > 0 for p in probs) and fault == "none":
            raise ValueError("--fault-prob: give --fault delay or --fault runaway with it")
        if any(s < 0 for s in noises):
            raise ValueError(f"--sensor-noise: must be >= 0, got {sensor_noise}")
        conds = conditions(counts, fault, probs, noises)
        from navbench.envs import IndoorNavConfig

        if (target is None) == (algo is None):
            raise ValueError("evaluate: give a training run / policy file, or --algo BASELINE")
        if algo is not None:
            resolved = exp.baseline_target(algo)
        else:
            resolved = exp.resolve_target(target, tracking_uri, runs)
        for cond in conds:  # every condition must be a valid env before anything runs
            IndoorNavConfig(**cond.env_params(resolved.env_params))
        if algo is not None:
            exp.attach_baseline_run(resolved, tracking_uri, runs, experiment, conds, episodes)

    def note(agent, cond) -> None:
        if not quiet:
            console.print(f"[dim]{agent.algo} seed {agent.seed}: {cond.key}[/]")

    episode_rows, summary_rows = evaluate_agents(
        resolved.agents, conds, episodes, resolved.env_params, resolved.env_name, note, spl=spl
    )
    from navbench.display import evaluation_table
    from navbench.evaluate import write_csvs

    table = evaluation_table(summary_rows)
    (console if console.is_terminal else Console(width=160)).print(table)
    files = write_csvs(out, episode_rows, summary_rows) if out is not None else []
    if resolved.tracker is not None:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            logged = files or write_csvs(Path(tmp), episode_rows, summary_rows)
            exp.log_evaluation(resolved, summary_rows, logged)
        if algo is not None:
            resolved.tracker.set_status(resolved.parent_run_id, "FINISHED")
        console.print(f"logged to MLflow run {resolved.parent_run_id}")
    for file in files:
        console.print(f"wrote {file}")


@app.command()
def sweep(
    sweep_file: Annotated[Path, typer.Argument(help="Sweep file (base spec, space, budget).")],
    trials: Annotated[int, typer.Option(min=1, help="Finished trials the study should hold.")] = 20,
    workers: Annotated[int, typer.Option(min=1, help="Worker processes on this machine.")] = 1,
    storage: Annotated[
        str | None, typer.Option(help="optuna storage URL (default: sqlite under --out).")
    ] = None,
    study: Annotated[str | None, typer.Option(help="Study name (overrides the file's).")] = None,
    episodes: Annotated[
        int | None, typer.Option(min=1, help="Training episodes per trial.")
    ] = None,
    experiment: Annotated[str | None, typer.Option(help="MLflow experiment.")] = None,
    tracking_uri: Annotated[str | None, typer.Option(help="MLflow tracking URI.")] = None,
    out: Annotated[Path, typer.Option(help="Folder for stores and results.")] = Path("runs"),
) -> None:
    """Tune a run spec with optuna (TPE, median pruning); re-run the same command to resume."""
    from navbench.sweep import load_sweep, run_sweep
    from navbench.tracking import check_reachable

    with bad_input():
        load_sweep(sweep_file, study, episodes)
        check_reachable(tracking_uri or "")
    result = run_sweep(
        sweep_file, trials, workers, storage, out, tracking_uri, experiment, study, episodes
    )
    from navbench.sweep import finished_trials

    name = result.study_name
    console.print(
        f"study {name}: {finished_trials(result)} finished trials ({len(result.trials)} in all)"
    )
    folder = out / "sweeps" / name
    for file in sorted(folder.glob("*")):
        console.print(f"wrote {file}")
    from navbench.sweep import default_storage

    console.print(f"dashboard: optuna-dashboard {storage or default_storage(out)}")


@app.command()
def report(
    experiment: Annotated[str, typer.Option(help="MLflow experiment to report on.")] = "navbench",
    out: Annotated[Path, typer.Option(help="Folder for the tables and figures.")] = Path(
        "runs/report"
    ),
    format_: Annotated[str, typer.Option("--format", help="md, csv or md,csv.")] = "md,csv",
    fault: Annotated[str, typer.Option(help="Fault mode of Table 4: delay or runaway.")] = "delay",
    figures: Annotated[bool, typer.Option(help="Draw the figures too.")] = True,
    tracking_uri: Annotated[str | None, typer.Option(help="MLflow tracking URI.")] = None,
    runs: Annotated[Path, typer.Option(help="Folder of the local store.")] = Path("runs"),
) -> None:
    """The paper's Tables 2-4, a robustness table and the figures, from MLflow.

    Markdown and CSV with the paper's numbers beside, from the evaluations logged in MLflow.
    """
    from navbench.report import write_report
    from navbench.tracking import Tracker

    formats = [f.strip() for f in format_.split(",") if f.strip()]
    with bad_input():
        if not formats or set(formats) - {"md", "csv"}:
            raise ValueError(f"--format: expected md, csv or md,csv, got {format_!r}")
        if fault not in ("delay", "runaway"):
            raise ValueError(f"--fault: must be delay or runaway, got {fault!r}")
        tracker = Tracker.connect(tracking_uri, runs, create=False)
        from navbench.report import collect

        if not collect(tracker, experiment):
            raise ValueError(
                f"--experiment: no evaluated runs in {experiment!r}; run navbench evaluate first"
            )
    files = write_report(tracker, experiment, out, formats, fault=fault, figures=figures)
    for file in files:
        console.print(f"wrote {file}")


if __name__ == "__main__":
    app()
