"""Throughput benchmarks (``navbench bench ...``): medians of repeated, timed runs.

Speed is measured here, never asserted in tests. Each measurement runs one untimed warm-up
repeat, then ``repeats`` timed ones, and reports the median.
"""

from navbench.bench.env import bench_env
from navbench.bench.sb3 import SB3_MISSING, sb3_installed
from navbench.bench.train import bench_train

__all__ = ["SB3_MISSING", "bench_env", "bench_train", "sb3_installed"]
