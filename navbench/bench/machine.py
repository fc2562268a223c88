"""What a benchmark ran on: the CPU and the numeric libraries that decide its speed.

Speed figures mean something only beside the machine that made them (Intel and AMD CPUs rank
torch's kernels differently, and shared machines change speed by the hour), so every
``navbench bench`` result carries this record and the speed page prints it beside its tables.
"""

from __future__ import annotations

import re
from typing import Any

from navbench.cpu import FLAGS, cpu_info

__all__ = ["FLAGS", "cpu_info", "machine_info", "machine_line", "torch_blas"]


def torch_blas(config: str | None = None) -> str:
    """The BLAS torch's CPU build uses, with its version where the build says it (from
    ``torch.__config__.show()``; ``config``: its text, for tests)."""
    if config is None:
        import torch

        config = torch.__config__.show()
    named = re.search(r"BLAS_INFO=(\w+)", config)
    version = re.search(r"Math Kernel Library Version ([\d.]+)", config)
    blas = named.group(1) if named else "unknown"
    return f"{blas} {version.group(1)}" if blas == "mkl" and version else blas


def machine_info() -> dict[str, Any]:
    """This machine as a benchmark result records it: the CPU (:func:`cpu_info`), torch's
    version, CPU capability (the vector kernels it dispatches to) and BLAS, numpy's BLAS,
    torch's intra- and inter-op threads, numba's version and threads."""
    import numpy as np
    import torch

    from navbench.agents.common.openblas_products import kernels

    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        numpy_blas = f"{blas.get('name', '?')} {blas.get('version', '')}".strip()
    except Exception:  # an older numpy without the dicts mode
        numpy_blas = "unknown"
    info: dict[str, Any] = {
        "cpu": cpu_info(),
        "torch": torch.__version__,
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_blas": torch_blas(),
        "products": kernels(),
        "numpy_blas": numpy_blas,
        "torch_threads": torch.get_num_threads(),
        "torch_interop_threads": torch.get_num_interop_threads(),
    }
    try:
        import numba

        info |= {"numba": numba.__version__, "numba_threads": numba.config.NUMBA_NUM_THREADS}
    except ImportError:
        pass
    return info


def machine_line(info: dict[str, Any]) -> str:
    """One line naming the machine of a result, for the speed page: CPU, cores, flags, torch's
    capability and BLAS, threads, and the stacked products' kernels (records from before
    navbench chose them have none)."""
    cpu = info["cpu"]
    flags = ", ".join(f.upper() for f in cpu["flags"] if f.startswith(("avx", "amx"))) or "none"
    numba = f", numba {info['numba_threads']} threads" if "numba_threads" in info else ""
    products = f"; stacked products: {info['products']}" if "products" in info else ""
    return (
        f"{cpu['model']} ({cpu['vendor']} family {cpu['family']} model {cpu['model_number']}), "
        f"{cpu['cores']} cores, {flags}; torch {info['torch']} ({info['torch_cpu_capability']}, "
        f"{info['torch_blas']}, {info['torch_threads']} threads){numba}{products}"
    )
