"""Fixtures of the learners' tests: torch's thread count for the stacked products' tests."""

import pytest
import torch

import navbench.agents.common.openblas_products as products
from navbench.compiled import launch_threads
from tests.agents.blas import LIBRARIES


def _threads(count):
    before = torch.get_num_threads()
    launch_threads()  # before torch's count is set (see navbench.compiled.launch_threads)
    torch.set_num_threads(count)
    return before


@pytest.fixture(params=[1, 2], ids=["1-thread", "2-threads"])
def torch_threads(request):
    """torch's threads, 1 then 2 (on two, big products and whole chains spread their members
    over both)."""
    before = _threads(request.param)
    yield request.param
    torch.set_num_threads(before)


@pytest.fixture
def one_thread():
    """torch on one thread."""
    before = _threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(params=list(LIBRARIES))
def blas(request, monkeypatch):
    """The stacked products and the chains on each library the compiled calls can use here
    (``tests.agents.blas.LIBRARIES``), with no layout probed yet (a process uses one);
    returns the library's name there."""
    library = LIBRARIES[request.param]
    monkeypatch.setattr(products, "library", lambda: library)
    monkeypatch.setattr(products, "_plans", {})
    return request.param
