"""numba for navbench's compiled kernels (the worlds' geometry, Adam's passes, the learners'
fused steps): the decorators every kernel module uses, how many of numba's threads a call gets,
and :func:`floats_at`, for a kernel that takes a tensor by its address.

Kernels compile with ``cache=True`` and numpy's error model (``x / 0`` is ``inf``, no
exception) and without fast-math, so they do the numpy code's floating-point operations
exactly; ``_loop`` kernels spread their points over numba's threads. Without numba the
decorators leave the Python functions as they are and ``AVAILABLE`` is False: callers then
use their numpy code.
"""

from __future__ import annotations

import threading
import types
from typing import Any

try:
    import numba
    from numba import njit, prange
except ImportError:  # pragma: no cover - numba is a dependency; numpy's code is the fallback
    numba, njit, prange = None, None, range

#: Whether kernels compile: numba installed and not told to run them as Python
#: (``NUMBA_DISABLE_JIT=1``, a debugging switch: the kernels' intrinsics cannot run as Python,
#: so every caller then takes its numpy or torch code, as without numba).
AVAILABLE = njit is not None and not numba.config.DISABLE_JIT
_jit: Any = (lambda f: f) if njit is None else njit(cache=True, error_model="numpy")
# the per-point loops, spread over numba's threads (each point's numbers are the same whichever
# thread computes them)
_loop: Any = (lambda f: f) if njit is None else njit(cache=True, error_model="numpy", parallel=True)


def spread(kernel: Any) -> Any:
    """``kernel`` (a plain Python function) compiled as a ``_loop`` kernel under its own name,
    for a module that also compiles it for one thread: numba names a kernel's cache file by
    its qualified name and line, not by its options, so the two builds would share one cache
    entry and both run whichever was compiled first."""
    if njit is None:
        return kernel
    copy = types.FunctionType(
        kernel.__code__, kernel.__globals__, kernel.__name__, kernel.__defaults__,
        kernel.__closure__,
    )  # fmt: skip
    copy.__qualname__ = f"{kernel.__qualname__}_spread"
    return _loop(copy)


def launch_threads() -> None:
    """Start numba's thread pool now (once per process; a no-op after). With numba's OpenMP
    layer the start sets OpenMP's thread count, which torch shares: started after
    ``torch.set_num_threads``, it silently gave a one-thread run numba's thread count (two
    torch threads per worker, so two workers on two cores ran four). Call it before setting
    torch's threads, as :func:`navbench.training.threads.configure_torch_threads` does. Not
    at import: GNU OpenMP kills a ``fork``-ed child of a process whose pool has started as
    soon as the child runs a parallel kernel (gymnasium's async vector env forks)."""
    if numba is not None:
        numba.get_num_threads()  # launches the pool


#: Calls for fewer robots than this run on one thread: a training loop's few dozen robots gain
#: nothing from more (a 900-episode depot run took 1 min 57 s on one thread, 2 min 12 s on two),
#: while the benchmark's 1 024 robots step 1.3x as fast on two cores as on one.
PARALLEL_MIN_ROBOTS = 1024


#: The thread count this Python thread last gave numba (numba's setting is per thread).
_set = threading.local()


def use_threads(robots: int) -> None:
    """Let the next kernel call for ``robots`` robots (each with its rays) spread them over
    numba's threads: one thread below :data:`PARALLEL_MIN_ROBOTS`, all of them
    (``NUMBA_NUM_THREADS``, default the CPU count) from there. Resets pass their world's
    robots, not the few restarting: a big world's resets are a big call. Set only when it
    changes (a setting, and even asking numba for the current one, costs a few microseconds:
    as much as a small kernel call)."""
    if numba is not None:
        many = robots >= PARALLEL_MIN_ROBOTS
        set_threads(numba.config.NUMBA_NUM_THREADS if many else 1)


def set_threads(threads: int) -> None:
    """Let the next parallel kernel calls of this Python thread use ``threads`` of numba's
    threads (at most ``NUMBA_NUM_THREADS``); set only when it changes (see
    :func:`use_threads`)."""
    if numba is not None:
        threads = max(1, min(threads, numba.config.NUMBA_NUM_THREADS))
        if getattr(_set, "threads", None) != threads:
            numba.set_num_threads(threads)
            _set.threads = threads


@_jit
def np_min(a, b):  # type: ignore[no-untyped-def]
    """``np.minimum`` of two floats in a kernel: a NaN wins, and on a tie (``-0.0`` and
    ``0.0``) the second, as numpy's does (Python's ``min`` keeps the first and drops NaNs)."""
    return a if a < b or a != a else b


@_jit
def np_max(a, b):  # type: ignore[no-untyped-def]
    """``np.maximum`` of two floats in a kernel (see :func:`np_min`)."""
    return a if a > b or a != a else b


if numba is not None:
    from numba import types as _types
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def floats_at(typingctx, address):  # type: ignore[no-untyped-def]
        """In a kernel: the float32 pointer at ``address`` (an int64, a tensor's
        ``data_ptr()``), to index as an array: no numpy view to make per call (``.numpy()``
        costs about half a microsecond, as much as a small kernel)."""
        sig = _types.CPointer(_types.float32)(address)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

        return sig, codegen

else:  # pragma: no cover - numba is a dependency; without it no kernel runs
    floats_at = None
