"""TD3's hyperparameters, and the settings that make DDPG and DL-DDPG its special cases.

What the paper does not state takes the usual values of the TD3 paper and Stable-Baselines3:
Gaussian exploration std 0.1, target smoothing 0.2 clipped at 0.5, actor and target updates
every 2 critic updates. DDPG is TD3 with one critic, no smoothing and no delay; DL-DDPG is DDPG
with replay noise 0.05 (:data:`DL_DEFAULTS`).
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field

from navbench.agents.common.config import DEFAULT_REPLAY_NOISE_STD, OffPolicyConfig


class TD3Config(OffPolicyConfig):
    """One TD3-family agent's hyperparameters (see :class:`OffPolicyConfig` for the shared
    ones).

    Attributes:
        exploration_std: std of the Gaussian noise added to the actor's action while training.
        n_critics: 2 = TD3's twin critics with a min target, 1 = DDPG (*shared*).
        policy_noise, noise_clip: target-policy smoothing noise std and clip (0 = none).
        policy_delay: critic updates per actor and target update (*shared*).
    """

    shared_fields: ClassVar[tuple[str, ...]] = (
        *OffPolicyConfig.shared_fields,
        "n_critics",
        "policy_delay",
    )

    exploration_std: Annotated[
        float, Field(ge=0, description="Gaussian exploration std (action units)")
    ] = 0.1
    n_critics: Annotated[
        Literal[1, 2], Field(description="critics: 2 = TD3's twin critics, 1 = DDPG")
    ] = 2
    policy_noise: Annotated[float, Field(ge=0, description="target smoothing noise std")] = 0.2
    noise_clip: Annotated[float, Field(ge=0, description="target smoothing noise clip")] = 0.5
    policy_delay: Annotated[
        int, Field(ge=1, description="critic updates per actor and target update")
    ] = 2


#: The paper's stated hyperparameters with the usual values for the rest (TD3 defaults).
PAPER = TD3Config()

#: The settings that turn the TD3 update into DDPG's (fixed: a DDPG run cannot change them).
DDPG_SETTINGS: dict[str, Any] = {"n_critics": 1, "policy_noise": 0.0, "policy_delay": 1}

#: What makes a DL-* variant: replay noise 0.05 by default.
DL_DEFAULTS: dict[str, Any] = {"replay_noise_std": DEFAULT_REPLAY_NOISE_STD}
