"""The CPU a process runs on, as ``/proc/cpuinfo`` names it: what decides which kernels run.

Used by the benchmarks' machine record (:mod:`navbench.bench.machine`) and by the choice of
kernels for the stacked products (:mod:`navbench.agents.common.openblas_products`).
"""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

#: The CPU flags that select kernels for the stacked products and the elementwise passes.
FLAGS = ("sse4_2", "fma", "avx2", "avx512f", "avx512bw", "avx512_vnni", "avx512_bf16", "amx_tile")


def cpu_info(cpuinfo: str | None = None) -> dict[str, Any]:
    """The CPU's model, vendor, family/model numbers, logical cores and which of
    :data:`FLAGS` it has, from ``/proc/cpuinfo`` (``cpuinfo``: its text, for tests); the
    platform's processor name where there is no such file."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
    fields: dict[str, str] = {}
    for line in cpuinfo.splitlines():
        key, sep, value = line.partition(":")
        if sep and key.strip() not in fields:  # the first processor's
            fields[key.strip()] = value.strip()
    flags = set(fields.get("flags", "").split())
    return {
        "model": fields.get("model name") or platform.processor() or platform.machine(),
        "vendor": fields.get("vendor_id", ""),
        "family": fields.get("cpu family", ""),
        "model_number": fields.get("model", ""),
        "cores": os.cpu_count(),
        "flags": [f for f in FLAGS if f in flags],
    }
