"""What the tests of the compiled products and of the chained passes share: the BLAS libraries
the compiled calls can use here (OpenBLAS's AVX-512 kernels, torch's own MKL), each test of
them run on every one (:func:`tests.agents.conftest.blas`)."""

import pytest

from navbench.agents.common import mkl_calls
from navbench.agents.common.openblas_calls import openblas

#: The libraries the compiled calls can use on this machine, by name.
LIBRARIES = {
    name: lib
    for name, lib in (("openblas", openblas()), ("mkl", mkl_calls.library()))
    if lib is not None
}

#: Run the test once on each library (:data:`LIBRARIES`; skipped where there are none).
on_each_blas = pytest.mark.usefixtures("blas")

needs_openblas = pytest.mark.skipif(
    "openblas" not in LIBRARIES,
    reason="OpenBLAS's AVX-512 kernels are not used on this CPU (no AVX-512, or an Intel CPU: "
    "torch's MKL runs AVX-512 there)",
)

#: Stacks the chained passes are tested on: members, batch, layer widths, tanh output.
STACKS = [
    (2, 32, (18, 128, 128, 1), False),  # a TD3 agent's twin critics
    (1, 128, (16, 128, 128, 2), True),  # an actor at the paper run's batch
    (16, 32, (18, 128, 128, 1), False),  # eight agents' critics
    (5, 64, (18, 128, 128, 1), False),  # spread over two threads in uneven runs (3 and 2)
    (3, 64, (10, 64, 96, 64, 2), False),  # three hidden layers
]
