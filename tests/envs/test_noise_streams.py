"""The robots' random streams: block draws give each robot its own generator's numbers in
order, whatever the other robots do, and restored generators continue the same numbers."""

import numpy as np

from navbench.envs.noise_streams import (
    DRAW_BLOCK,
    BlockDraws,
    generators_from_states,
    make_generators,
)


def test_block_draws_are_each_robots_own_numbers_in_order():
    rngs = [make_generators(seed)[1] for seed in (3, 4)]
    twins = [make_generators(seed)[1] for seed in (3, 4)]
    draws = BlockDraws(2, 3, normal=False)
    taken = {0: [], 1: []}
    for step in range(DRAW_BLOCK + 5):
        robots = np.array([0, 1]) if step % 2 == 0 else np.array([1])  # robot 0 skips steps
        for robot, row in zip(robots.tolist(), draws.take(robots, rngs), strict=True):
            taken[robot].append(row)
    for robot, rows in taken.items():
        expected = twins[robot].random((2, DRAW_BLOCK, 3)).reshape(-1, 3)[: len(rows)]
        np.testing.assert_array_equal(np.array(rows), expected)


def test_a_restart_discards_the_rest_of_the_block():
    rng, twin = make_generators(7)[1], make_generators(7)[1]
    draws = BlockDraws(1, 2, normal=True)
    first = draws.take(np.array([0]), [rng])
    draws.restart(np.array([0]))
    second = draws.take(np.array([0]), [rng])
    blocks = twin.standard_normal((2, DRAW_BLOCK, 2))
    np.testing.assert_array_equal(first[0], blocks[0, 0])
    np.testing.assert_array_equal(second[0], blocks[1, 0])


def test_restored_generators_continue_the_same_numbers():
    scenario, noise, seed = make_generators(None)
    assert seed >= 0
    states = [g.bit_generator.state for g in (scenario, noise)]
    restored = generators_from_states(states)
    np.testing.assert_array_equal(restored[0].random(4), scenario.random(4))
    np.testing.assert_array_equal(restored[1].random(4), noise.random(4))
