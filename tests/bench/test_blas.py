"""navbench bench blas: the compiled calls' library against torch's products in one process,
the two populations compared bit for bit."""

import json

import pytest
import torch
from typer.testing import CliRunner

import navbench.agents.common.openblas_products as products
from navbench.bench.blas import _same_weights, bench_blas
from navbench.cli import app
from tests.agents.blas import LIBRARIES


class _Held:
    """A population as far as the comparison reads it: its state."""

    def __init__(self, state):
        self.state = state

    def state_dict(self):
        return self.state


@pytest.mark.parametrize("name", list(LIBRARIES))
def test_each_library_trains_torchs_weights_and_is_timed(monkeypatch, name):
    library = LIBRARIES[name]
    monkeypatch.setattr(products, "library", lambda: library)
    monkeypatch.setattr(products, "_plans", {})
    result = bench_blas(sizes=(2,), blocks=2, obstacles=10)
    assert result["library"].startswith(library.description)
    row = result["rows"]["td3"]["2"]
    assert row["same_weights"] is True
    assert row["torch_ms"] > 0 and row["library_ms"] > 0 and row["speedup"] > 0
    assert any(plan is not None for plan in products._plans.values())  # the library ran


def test_weights_a_bit_apart_are_not_the_same():
    weights = torch.tensor([1.0, -0.0, float("nan")])
    state = {"actor": {"flat": weights}, "steps": torch.tensor([3]), "name": "td3"}
    assert _same_weights(_Held(state), _Held({**state, "actor": {"flat": weights.clone()}}))
    one_ulp = weights.clone()
    one_ulp[0] = torch.nextafter(one_ulp[0], torch.tensor(2.0))
    assert not _same_weights(_Held(state), _Held({**state, "actor": {"flat": one_ulp}}))
    signed = torch.tensor([1.0, 0.0, float("nan")])  # +0.0 where -0.0 was
    assert not _same_weights(_Held(state), _Held({**state, "actor": {"flat": signed}}))
    assert not _same_weights(_Held(state), _Held({"actor": {"flat": weights}}))  # one fewer
    assert not _same_weights(_Held({}), _Held({}))  # nothing to compare is no evidence


def test_where_every_product_is_torchs_the_command_says_so(monkeypatch):
    monkeypatch.setattr(products, "library", lambda: None)
    assert bench_blas(sizes=(1,), blocks=1)["rows"] == {}
    result = CliRunner().invoke(app, ["bench", "blas", "--sizes", "1", "--blocks", "1"])
    assert result.exit_code == 0, result.output
    assert "no compiled BLAS calls here: every product is torch's" in result.output


@pytest.mark.skipif(not LIBRARIES, reason="no compiled BLAS calls on this machine")
def test_bench_blas_prints_a_row_per_population_and_json():
    args = ["bench", "blas", "--sizes", "1", "--blocks", "1", "--obstacles", "10"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "compiled calls on" in result.output and "navbench td3" in result.output
    assert "yes" in result.output  # the same weights
    data = json.loads(CliRunner().invoke(app, [*args, "--json"]).output)
    assert set(data["rows"]["td3"]["1"]) == {"torch_ms", "library_ms", "speedup", "same_weights"}
    assert data["machine"]["cpu"]["cores"] >= 1
    bad = CliRunner().invoke(app, ["bench", "blas", "--algos", "ppo"])
    assert bad.exit_code != 0 and "--algos: 'ppo' is not a learning algorithm" in bad.output


def test_weights_that_differ_fail_the_command(monkeypatch):
    """A library that trains other numbers on some CPU must not pass a script's check."""
    import navbench.bench.blas as blas

    row = {"torch_ms": 1.0, "library_ms": 0.9, "speedup": 1.1, "same_weights": False}
    result = {"library": "MKL 2024.2 (torch's)", "rows": {"td3": {"8": row}}, "machine": {}}
    monkeypatch.setattr(blas, "bench_blas", lambda **_: result)
    out = CliRunner().invoke(app, ["bench", "blas", "--sizes", "8"])
    assert out.exit_code == 1
    assert "trained other weights than torch's products (td3 K = 8)" in out.output
    assert "NAVBENCH_BLAS=torch here and report it" in out.output
