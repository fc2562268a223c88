"""Trial pruning: a training observer that reports the seeds' mean validation success to
optuna at each validation point and stops the training when optuna prunes it."""

from __future__ import annotations

from pathlib import Path
from typing import Any


class TrialPruning:
    """Reports the seeds' mean validation success at each validation point to optuna (and to
    the trial's MLflow run as ``intermediate_value``); raises the stop flag when pruned."""

    def __init__(self, trial: Any, seeds: int, tracker: Any) -> None:
        self.trial = trial
        self.seeds = seeds
        self.tracker = tracker
        self.run_id = ""
        self.rates: dict[int, list[float]] = {}
        self.pruned = False

    def started(self, spec: Any, parent_id: str, episodes_done: list[int]) -> None:
        self.run_id = parent_id
        self.trial.set_user_attr("mlflow_run_id", parent_id)

    def progressed(self, agent: int, episodes: int, success: float, ret: float, sps: float) -> None:
        pass

    def checkpointed(self, path: Path) -> None:
        pass

    def validated(self, agent: int, episode: int, success_rate: float) -> None:
        rates = self.rates.setdefault(episode, [])
        rates.append(success_rate)
        if len(rates) == self.seeds:
            mean = sum(rates) / len(rates)
            self.trial.report(mean, step=episode)
            self.tracker.log_metrics(self.run_id, [("intermediate_value", mean, episode)])
            if self.trial.should_prune():
                self.pruned = True
