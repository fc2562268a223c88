"""SAC's hyperparameters: the off-policy ones (the paper's network sizes and rates by default)
plus the entropy temperature's.

The temperature alpha is learned (Haarnoja et al., 2018b) toward a target entropy of
``-act_dim`` unless ``target_entropy`` says otherwise; it starts at ``initial_alpha`` (1.0, as
Stable-Baselines3's ``ent_coef="auto"``) and has its own Adam learning rate (3e-4, SB3's
default rate).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from navbench.agents.common.config import OffPolicyConfig


class SACConfig(OffPolicyConfig):
    """One SAC agent's hyperparameters (see :class:`OffPolicyConfig` for the shared ones).

    Attributes:
        alpha_lr: Adam learning rate of log(alpha).
        initial_alpha: the temperature before any update.
        target_entropy: the entropy (nats) the temperature steers toward; None = -act_dim.
    """

    alpha_lr: Annotated[
        float, Field(gt=0, le=1, description="entropy temperature Adam learning rate")
    ] = 3e-4
    initial_alpha: Annotated[
        float, Field(gt=0, description="entropy temperature before the first update")
    ] = 1.0
    target_entropy: Annotated[
        float | None, Field(description="target policy entropy in nats (null: -act_dim)")
    ] = None
