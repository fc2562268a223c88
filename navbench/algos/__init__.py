"""Navigation agents: learning algorithms and non-learning baselines."""
