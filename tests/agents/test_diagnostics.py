"""An update's diagnostics are computed when first read, once, with the eager numbers."""

import copy

import torch

from navbench.agents import ALGOS
from navbench.agents.common.diagnostics import Diagnostics
from navbench.agents.td3.population import TD3Population


def test_an_entry_is_made_once_when_first_read():
    calls = []

    def loss():
        calls.append(1)
        return torch.tensor([1.5, 2.5])

    stats = Diagnostics(critic_loss=loss, alpha=torch.tensor([0.1, 0.2]))
    assert calls == [] and set(stats) == {"critic_loss", "alpha"} and len(stats) == 2
    stats["actor_loss"] = torch.tensor([3.0, 4.0])
    assert torch.equal(stats["critic_loss"], torch.tensor([1.5, 2.5]))
    assert torch.equal(dict(stats)["critic_loss"], torch.tensor([1.5, 2.5]))
    assert calls == [1]  # read twice, made once
    assert "actor_loss" in stats and "nothing" not in stats


def test_a_td3_critic_loss_read_later_is_the_loss_read_at_once():
    """The loss is made from the update's own TD errors: reading it after more updates gives
    the bits that reading it at once gives (nothing it holds is overwritten)."""
    config = ALGOS.get("td3").make_config(hidden=(8, 8), batch_size=6)
    pop = TD3Population([config] * 2, [0, 1], 5, 2)
    twin = copy.deepcopy(pop)
    g = torch.Generator().manual_seed(0)
    batches = [
        (torch.rand(2, 6, 5, generator=g), torch.rand(2, 6, 2, generator=g) * 2 - 1,
         torch.randn(2, 6, generator=g), torch.rand(2, 6, 5, generator=g), torch.zeros(2, 6))
        for _ in range(3)
    ]  # fmt: skip
    at_once = pop.update(batches[0])["critic_loss"]
    later = twin.update(batches[0])
    for batch in batches[1:]:
        twin.update(batch)
    assert at_once.shape == (2,) and bool((at_once > 0).all())
    assert torch.equal(later["critic_loss"], at_once)
