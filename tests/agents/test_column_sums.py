"""The bias gradient's compiled sums add a batch in torch's cascade order, and are used only
where that gives torch's numbers."""

import numpy as np
import pytest
import torch

from navbench.agents.common.column_sums import column_sums, matches_torch


def _cascade_by_hand(column):
    """torch's order for up to 256 rows: blocks of 16 summed from zero, each added to a
    running second level (float32 throughout), then the levels added."""
    f32 = np.float32
    level1 = f32(0.0)
    whole = len(column) // 16 * 16
    for start in range(0, whole, 16):
        block = f32(0.0)
        for value in column[start : start + 16]:
            block = f32(block + value)
        level1 = f32(level1 + block)
    rest = f32(0.0)
    for value in column[whole:]:
        rest = f32(rest + value)
    return f32(f32(rest + level1) + f32(0.0))


@pytest.mark.parametrize("rows", [7, 16, 32, 40, 128])
def test_the_sums_follow_torchs_cascade_not_the_rows_order(rows):
    g = np.random.default_rng(rows)
    d = g.standard_normal((2, rows, 32)) * 10.0 ** g.integers(-4, 5, (2, rows, 32))
    d = d.astype(np.float32)
    got = column_sums(torch.from_numpy(d)).numpy()
    for s in range(2):
        for j in range(32):
            assert got[s, 0, j] == _cascade_by_hand(d[s, :, j])
    in_order = np.zeros((2, 32), np.float32)
    for i in range(rows):
        in_order = in_order + d[:, i]
    assert rows <= 16 or not np.array_equal(got[:, 0], in_order)  # the order shows


@pytest.mark.parametrize("rows", [1, 32, 128, 1000])
@pytest.mark.parametrize("cols", [32, 128])
def test_where_the_probe_passes_the_sums_are_torchs_bit_for_bit(rows, cols):
    if not matches_torch(rows, cols):
        pytest.skip(f"this machine's torch sums {rows} x {cols} in another order")
    d = torch.randn(4, rows, cols, generator=torch.Generator().manual_seed(rows + cols))
    want = d.sum(1, keepdim=True)
    assert torch.equal(column_sums(d).view(torch.int32), want.view(torch.int32))


def test_a_width_torch_sums_otherwise_fails_the_probe(monkeypatch):
    """A loop one rounding away from torch's keeps torch's sum."""
    import navbench.agents.common.column_sums as sums

    exact = sums.column_sums
    monkeypatch.setattr(sums, "column_sums", lambda d: exact(d) * np.float32(1.0000001))
    sums.matches_torch.cache_clear()
    try:
        assert not sums.matches_torch(32, 128)
    finally:
        monkeypatch.undo()
        sums.matches_torch.cache_clear()
