"""The targets of ``navbench evaluate`` that are training runs: a run's policies on the
run's environment (its ``spec.yaml``), the results going to the seeds' runs.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from navbench.envs.mapworld.launch_folder import LAUNCH_DIR_TAG, search_also
from navbench.evaluation.targets import EvaluationTarget
from navbench.tracking import KIND_TAG, Tracker, TrackingError


def run_target(tracker: Tracker, run_id: str) -> EvaluationTarget:
    """The policies of a training run (parent: every seed; a seed's run: that seed), on the
    run's environment; results go to the seeds' runs."""
    from navbench.evaluation.conditions import Agent
    from navbench.training.checkpoints import load_policy
    from navbench.training.tracked_loop import policy_file_name

    run = tracker.get_run(run_id)
    kind = run.data.tags.get(KIND_TAG)
    if kind == "seed":
        parent_id, runs = run.data.tags["mlflow.parentRunId"], [run]
    elif kind == "train":
        parent_id = run_id
        runs = sorted(
            tracker.children(run_id, run.info.experiment_id),
            key=lambda r: int(r.data.tags["agent"]),
        )
    else:
        raise TrackingError(f"TARGET: run {run_id} is not a navbench training run")
    with tempfile.TemporaryDirectory() as tmp:
        algo, env, eval_defaults = run_algo_and_env(tracker, parent_id, Path(tmp))
        agents = []
        for child in runs:
            seed = int(child.data.tags["seed"])
            name = f"policy/{policy_file_name(algo, seed)}"
            try:
                file = tracker.download(child.info.run_id, name, Path(tmp) / child.info.run_id)
            except Exception:
                raise TrackingError(
                    f"TARGET: run {child.info.run_id} has no trained policy yet "
                    "(unfinished? resume it with navbench train --resume)"
                ) from None
            agents.append(Agent(algo, seed, load_policy(file), child.info.run_id))
    target = EvaluationTarget(agents, env.params(), env.name, parent_id, tracker)
    target.eval_defaults = eval_defaults
    target.experiment = tracker.experiment_name(run.info.experiment_id)
    return target


def run_algo_and_env(tracker: Tracker, run_id: str, folder: Path) -> tuple[str, Any, Any]:
    """A training run's algorithm name and its validated ``env`` and ``eval`` sections, read
    from the run's ``spec.yaml`` (downloaded into ``folder``; a relative map entry that the
    working folder lacks is read from the folder the run was launched in). The algorithm is
    not validated: a run of an algorithm no longer installed still evaluates (policy files
    need no code)."""
    import yaml
    from pydantic import ValidationError

    from navbench.spec import EnvSection, EvalSection, SpecError, format_validation_error

    raw = yaml.safe_load(tracker.download(run_id, "spec.yaml", folder).read_text()) or {}
    search_also(tracker.get_run(run_id).data.tags.get(LAUNCH_DIR_TAG))
    sections = {}
    for name, section in (("env", EnvSection), ("eval", EvalSection)):
        try:
            sections[name] = section.model_validate(raw.get(name) or {})
        except ValidationError as error:
            lines = format_validation_error(error)
            raise SpecError([f"{name}.{line}" for line in lines]) from None
    algo = str((raw.get("algo") or {}).get("name", "dl-ddpg"))
    return algo, sections["env"], sections["eval"]
