"""SAC: a tanh-squashed Gaussian actor, twin critics and a learned entropy temperature
(:class:`navbench.agents.sac.population.SACPopulation`), with its hyperparameters
(:mod:`navbench.agents.sac.config`). Importing this package does not import torch."""

from navbench.agents.sac.config import SACConfig

__all__ = ["SACConfig"]
