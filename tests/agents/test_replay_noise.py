"""What replay noise perturbs (all components, the rays, listed indices) and its clipping."""

import pytest
import torch

from navbench.agents.common.config import OffPolicyConfig
from navbench.agents.common.replay import PopulationReplay
from navbench.agents.common.replay_noise import ReplayNoise, perturbed_indices
from navbench.agents.registry import noise_kind, variant_label
from navbench.agents.td3.config import TD3Config

OBS, ACT, M = 16, 2, 4000


def _stored(target="all", clip=False, std=0.3, seed=5):
    """What one agent's replay stores for fixed transitions, and the transitions."""
    config = OffPolicyConfig(
        replay_noise_std=std, replay_noise_target=target, replay_noise_clipped=clip
    )
    g = torch.Generator().manual_seed(1)
    obs, nxt = torch.rand(1, M, OBS, generator=g), torch.rand(1, M, OBS, generator=g)
    obs[..., 13:15] = 2 * obs[..., 13:15] - 1  # the bearing's sine and cosine: [-1, 1]
    replay = PopulationReplay(
        1, M, OBS, ACT, [torch.Generator().manual_seed(seed)], [std], None,
        [ReplayNoise.of(config, OBS)],
    )  # fmt: skip
    replay.add(obs, torch.zeros(1, M, ACT), torch.zeros(1, M), nxt, torch.zeros(1, M))
    return replay, obs[0], nxt[0]


def test_every_component_unclipped_stores_what_the_paper_s_reading_always_stored():
    replay, obs, nxt = _stored("all", std=0.3, seed=5)
    g = torch.Generator().manual_seed(5)  # the agent's stream: s's noise, then s''s
    assert torch.equal(replay.obs[0], obs + 0.3 * torch.randn(M, OBS, generator=g))
    assert torch.equal(replay.next_obs[0], nxt + 0.3 * torch.randn(M, OBS, generator=g))
    default = PopulationReplay(1, M, OBS, ACT, [torch.Generator().manual_seed(5)], [0.3])
    default.add(obs[None], torch.zeros(1, M, ACT), torch.zeros(1, M), nxt[None], torch.zeros(1, M))
    assert torch.equal(default.obs, replay.obs)


def test_ray_only_noise_leaves_goal_bearing_and_speed_untouched():
    replay, obs, _ = _stored("rays")
    g = torch.Generator().manual_seed(5)
    noise = 0.3 * torch.randn(M, OBS, generator=g)  # the same draw; the rays keep theirs
    assert torch.equal(replay.obs[0, :, 12:], obs[:, 12:])
    assert torch.equal(replay.obs[0, :, :12], obs[:, :12] + noise[:, :12])


def test_clipping_keeps_perturbed_rays_in_their_range_and_changes_only_those_beyond():
    clipped, obs, _ = _stored("rays", clip=True)
    free, _, _ = _stored("rays", clip=False)
    rays = clipped.obs[0, :, :12]
    assert rays.min() >= 0.0 and rays.max() <= 1.0
    outside = (free.obs[0, :, :12] < 0) | (free.obs[0, :, :12] > 1)
    assert 0.05 < outside.float().mean() < 0.5  # std 0.3 pushes many readings out of [0, 1]
    inside = ~outside
    assert torch.equal(rays[inside], free.obs[0, :, :12][inside])
    assert torch.equal(rays[outside], free.obs[0, :, :12][outside].clamp(0, 1))
    assert torch.equal(clipped.obs[0, :, 12:], obs[:, 12:])


def test_clipping_every_component_uses_each_component_s_own_range():
    replay, _, _ = _stored("all", clip=True, std=1.0)
    stored = replay.obs[0]
    assert stored[:, 13:15].min() == -1.0 and stored[:, 13:15].max() == 1.0  # sine, cosine
    for i in (*range(12), 12, 15):  # rays, goal range, speed
        assert stored[:, i].min() == 0.0 and stored[:, i].max() == 1.0


def test_listed_indices_perturb_just_those():
    replay, obs, _ = _stored((12, 3))
    changed = (replay.obs[0] != obs).any(dim=0)
    assert changed.nonzero().flatten().tolist() == [3, 12]


@pytest.mark.parametrize(
    ("target", "obs_dim", "needle"),
    [
        ((3, 16), 16, "index 16 is outside the observation (16 values: 0-15)"),
        ("rays", 4, "rays needs navbench's observation"),
    ],
)
def test_a_target_that_does_not_fit_the_observation_names_the_field(target, obs_dim, needle):
    with pytest.raises(ValueError, match="replay_noise_target") as error:
        perturbed_indices(target, obs_dim)
    assert needle in str(error.value)


@pytest.mark.parametrize(
    ("target", "needle"),
    [("ray", "must be all, rays or a list"), ([], "non-empty"), ([2, 2], "distinct")],
)
def test_a_bad_target_is_refused_by_the_config(target, needle):
    with pytest.raises(ValueError, match=needle):
        OffPolicyConfig(replay_noise_target=target)


def test_run_names_tell_the_noise_s_target_and_clipping_apart():
    def named(**noise):
        return variant_label("td3", TD3Config(**noise))

    assert named(replay_noise_std=0.05) == "dl-td3"
    assert named(replay_noise_std=0.05, replay_noise_target="rays") == "dl-td3-rays"
    rays = {"replay_noise_target": "rays", "replay_noise_clipped": True}
    assert named(replay_noise_std=0.02, **rays) == "dl-td3-noise0.02-rays-clipped"
    assert named(replay_noise_std=0.1, replay_noise_target=[0, 1]) == "dl-td3-noise0.1-obs0+1"
    assert named(replay_noise_std=0.0, **rays) == "td3"  # no noise: nothing to tell apart
    assert noise_kind(TD3Config(replay_noise_clipped=True)) == "all-clipped"
