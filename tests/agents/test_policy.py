"""A trained policy's actions: the same for an observation whatever batch it comes in."""

from pathlib import Path

import numpy as np
import pytest

from navbench import load_policy

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize(
    "file",
    ["paper/policies/td3_seed0.pt", "maps/results/policies/sac-depot-train/sac_seed2.pt"],
)
def test_an_observations_action_does_not_depend_on_its_batch(file):
    """Seen in a walk: scenario 1000000002 took 44 steps with ``evaluate --episodes 3`` and
    43 with 4 or more (and in drive.py); ``render`` filmed 44. BLAS summed a few rows' products
    in another order than many rows', and the 3e-7 difference turned a near-tie."""
    policy = load_policy(EXAMPLES / file)
    obs = np.random.default_rng(1).random((1000, policy.obs_dim), dtype=np.float32)
    full = policy(obs)
    assert full.shape == (1000, 2) and full.dtype == np.float32
    for rows in [*range(1, 80), 100, 129, 513]:
        assert np.array_equal(policy(obs[:rows]), full[:rows]), rows
    assert np.array_equal(policy(obs[7:8]), full[7:8])  # a row alone, as render and drive give
    assert policy(obs[:0]).shape == (0, 2)
