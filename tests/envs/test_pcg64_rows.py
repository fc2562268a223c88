import numpy as np
import pytest

from navbench.envs import pcg64_rows
from navbench.envs.noise_streams import generators_from_states
from navbench.envs.pcg64_rows import fill_rows, kernel_matches_numpy, uniform_rows


def _pairs(count: int, seed: int = 0) -> tuple[list, list]:
    """``count`` generators at assorted points of their streams, and twins of them."""
    seeds = np.random.default_rng(seed).integers(0, 2**63, count)
    first = [np.random.default_rng(int(s)) for s in seeds]
    for k, g in enumerate(first):
        g.random(k % 7)  # somewhere along the stream
    twins = generators_from_states([g.bit_generator.state for g in first])
    return first, twins


def test_the_compiled_kernel_is_checked_and_used_here():
    """numpy 2 with numba (the project's pins): the probe passes, so rows are compiled."""
    assert kernel_matches_numpy()


@pytest.mark.parametrize("world", [0, 1024])  # 1024: a big world's rows, over numba's threads
@pytest.mark.parametrize("width", [0, 1, 2, 53, 1426])
def test_rows_are_numpy_s_numbers_and_each_generator_goes_on_as_numpy_s(width, world):
    rngs, twins = _pairs(300, seed=width)
    rows = uniform_rows(rngs, width, world)
    assert rows.shape == (300, width)
    assert np.array_equal(rows, np.stack([t.random(width) for t in twins]))
    # the state written back: the next numbers, of every kind, are numpy's
    for g, t in zip(rngs, twins, strict=True):
        assert g.random() == t.random() and g.integers(0, 10**9) == t.integers(0, 10**9)
    assert [g.bit_generator.state for g in rngs] == [t.bit_generator.state for t in twins]


def test_a_generator_named_twice_continues_where_its_first_row_ended():
    (rng,), (twin,) = _pairs(1)
    rows = np.empty((2, 10))
    fill_rows(np.array([pcg64_rows._bitgen(rng)] * 2, dtype=np.uint64), rows)
    assert np.array_equal(rows.ravel(), twin.random(20))


def test_a_big_world_s_rows_take_the_threaded_kernel_unless_a_generator_is_named_twice(
    monkeypatch,
):
    calls = []

    def spy(bitgens, out):
        calls.append(len(bitgens))
        return kernel(bitgens, out)

    kernel = pcg64_rows.fill_rows_apart
    monkeypatch.setattr(pcg64_rows, "fill_rows_apart", spy)
    rngs, twins = _pairs(40)
    assert np.array_equal(uniform_rows(rngs, 8, world=1024), np.stack([t.random(8) for t in twins]))
    assert calls == [40]
    (rng,), (twin,) = _pairs(1, seed=3)
    assert np.array_equal(uniform_rows([rng, rng], 6, world=1024).ravel(), twin.random(12))
    assert calls == [40]  # the same generator twice: one thread, in order
    uniform_rows(rngs, 8, world=1023)
    assert calls == [40]  # a smaller world: one thread


def test_generators_of_another_kind_take_numpy_s_calls():
    rngs = [np.random.Generator(np.random.Philox(k)) for k in range(3)]
    twins = [np.random.Generator(np.random.Philox(k)) for k in range(3)]
    assert np.array_equal(uniform_rows(rngs, 5), np.stack([t.random(5) for t in twins]))


def test_generators_seen_before_are_looked_up_and_the_memory_stays_bounded(monkeypatch):
    """Rows from the same generators again continue their streams; a new generator that
    happens to get a dropped one's id is asked afresh (its own state, not the old one's)."""
    from collections import OrderedDict

    monkeypatch.setattr(pcg64_rows, "_KEPT", 4)
    monkeypatch.setattr(pcg64_rows, "_ADDRESSES", OrderedDict())
    rngs, twins = _pairs(6)
    for _ in range(3):  # more generators than are kept: every row still numpy's
        np.testing.assert_array_equal(uniform_rows(rngs, 9), np.stack([t.random(9) for t in twins]))
    assert len(pcg64_rows._ADDRESSES) <= 4
    for _ in range(50):  # short-lived generators: ids are reused
        fresh, twin = np.random.default_rng(7), np.random.default_rng(7)
        assert np.array_equal(uniform_rows([fresh], 5)[0], twin.random(5))
