"""Per-agent draws: agent k's numbers are what its own generator gives torch's samplers, alone or
in a population."""

import torch

from navbench.agents.common.acting import random_indices, standard_normal


def _generators(count, base=7):
    return [torch.Generator().manual_seed(base + k) for k in range(count)]


def test_each_agents_normal_draws_are_randns_from_its_own_generator():
    for shape in ((1, 2), (32, 2), (5, 3, 4)):  # under and over randn's 16-float fill
        draws = standard_normal(_generators(3), shape)
        assert draws.shape == (3, *shape)
        for k, g in enumerate(_generators(3)):
            assert torch.equal(draws[k], torch.randn(shape, generator=g))
    for shape in ((1, 2), (32, 2), (5, 3, 4)):  # a lone agent fills its tensor at once
        lone = standard_normal(_generators(1, base=9), shape)
        assert torch.equal(lone[0], standard_normal(_generators(3, base=7), shape)[2])


def test_each_agents_indices_are_randints_from_its_own_generator():
    draws = random_indices(_generators(4), 1000, 64)
    assert draws.dtype == torch.int64 and draws.shape == (4, 64)
    for k, g in enumerate(_generators(4)):
        assert torch.equal(draws[k], torch.randint(1000, (64,), generator=g))
    assert int(draws.min()) >= 0 and int(draws.max()) < 1000
    lone = random_indices(_generators(1, base=10), 1000, 64)
    assert torch.equal(lone[0], draws[3])
