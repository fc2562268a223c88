"""SAC: a tanh-squashed Gaussian actor, twin critics and a learned entropy temperature
(:mod:`.population`), with its hyperparameters (:mod:`.config`)."""

from navbench.agents.sac.config import SACConfig
from navbench.agents.sac.population import SACPopulation

__all__ = ["SACConfig", "SACPopulation"]
