import os
import subprocess
import sys
import threading

import numba
import pytest

from navbench.compiled import PARALLEL_MIN_ROBOTS, use_threads

pytestmark = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one CPU")


def test_kernel_calls_get_one_thread_for_few_robots_and_all_for_many():
    use_threads(PARALLEL_MIN_ROBOTS)
    assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS
    use_threads(3)
    assert numba.get_num_threads() == 1
    use_threads(3)  # remembered, not asked again: still right
    assert numba.get_num_threads() == 1


def test_each_python_thread_gets_its_own_setting():
    """numba's thread count is per Python thread: a thread whose kernels were never set up
    starts from all threads, whatever another thread set."""
    use_threads(3)
    seen = []

    def worker() -> None:
        seen.append(numba.get_num_threads())
        use_threads(3)
        seen.append(numba.get_num_threads())

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert seen == [numba.config.NUMBA_NUM_THREADS, 1]


def test_an_env_runs_in_a_forked_child_of_a_process_that_imported_navbench():
    """gymnasium's async vector env forks: importing navbench (in a fresh process, as a user's
    script does) must not start numba's OpenMP pool, which makes GNU OpenMP kill a forked
    child at its first parallel kernel."""
    script = (
        "import gymnasium as gym\n"
        "import navbench\n"
        "envs = gym.make_vec('navbench/IndoorNav-v0', num_envs=2, vectorization_mode='async')\n"
        "obs, _ = envs.reset(seed=0)\n"
        "envs.close()\n"
        "print(obs.shape)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.split("\n")[-2] == "(2, 16)", done.stderr


def test_training_runs_with_numbas_jit_disabled():
    """``NUMBA_DISABLE_JIT=1`` (numba's debugging switch) leaves kernels as Python, which cannot
    call their intrinsics (Adam's fused multiply-add, a tensor's address): every caller then
    takes its numpy or torch code, and a TD3 and a SAC population train (this crashed in Adam's
    probe before)."""
    script = (
        "from navbench.compiled import AVAILABLE\n"
        "from navbench.bench.train import _trainer\n"
        "for algo in ('td3', 'sac'):\n"
        "    trainer = _trainer(algo, 2, 150, 0)\n"
        "    for _ in range(3):\n"
        "        trainer.step()\n"
        "print(AVAILABLE, trainer.population.updates > 0)\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split("\n")[-2] == "False True"


KERNELS = """
from navbench.compiled import _jit, _loop, prange, spread

def add_one(a):
    for i in prange(a.size):
        a[i] += 1.0

one_thread, spread_copy, same_name = _jit(add_one), spread(add_one), _loop(add_one)
"""

SPREAD_AFTER_ONE_THREAD = """
import sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import kernels
a = np.zeros(1000)
for kernel in (kernels.one_thread, kernels.spread_copy, kernels.same_name):
    kernel(a)
for kernel in (kernels.spread_copy, kernels.same_name):
    metadata = next(iter(kernel.overloads.values())).metadata or {}
    print(kernel.stats.cache_hits.total(), bool(metadata.get("parfors")))
"""


def test_a_spread_build_is_cached_apart_from_the_one_thread_build(tmp_path):
    """numba names a cache entry by the function's qualified name and line, not its options: a
    ``_loop`` build of a function already compiled for one thread loads that one-thread code,
    while :func:`~navbench.compiled.spread` compiles its own parallel loop (a fresh cache)."""
    (tmp_path / "kernels.py").write_text(KERNELS)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    out = subprocess.run(
        [sys.executable, "-c", SPREAD_AFTER_ONE_THREAD, str(tmp_path)],
        capture_output=True, text=True, env=env, check=True,
    ).stdout.split("\n")  # fmt: skip
    assert out[0] == "0 True"  # spread: compiled here, with its parallel loop
    assert out[1] == "1 False"  # the same name: the one-thread build's entry, loaded
