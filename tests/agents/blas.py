"""What the tests of the OpenBLAS products and of the chained passes share."""

import pytest

from navbench.agents.common.openblas_products import library

needs_openblas = pytest.mark.skipif(
    library() is None,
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
