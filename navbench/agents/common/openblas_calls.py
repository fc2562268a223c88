"""OpenBLAS's AVX-512 ``sgemm``, loaded for navbench and called from compiled code (or, where it
is not loaded, torch's own MKL behind the same calls: :func:`library`).

navbench loads its own copy of OpenBLAS, the ``scipy-openblas32`` package's library (numpy and
scipy bundle theirs under other names, and none of navbench's dependencies imports this
package), with its SkylakeX kernels named as it loads (``OPENBLAS_CORETYPE``, which OpenBLAS
reads once, then; the variable is put back as it was, so an environment that pins numpy's
OpenBLAS keeps that) and one thread of its own: OpenBLAS's threads beside torch's, on two
cores, gave other numbers and ran 80 times slower in one trial. Where the process imported
``scipy_openblas32`` first, the library is already loaded with the kernels of OpenBLAS's own
detection, and it is used only if those are AVX-512 ones. Calls go through a compiled loop
(:func:`stacked_sgemm`), which costs about a microsecond where ``ctypes`` cost three, and which
spreads a stack's members over numba's threads (torch's OpenMP pool under numba's OpenMP
layer), each run of members one single-threaded ``cblas_sgemm_batch_strided``.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import re
import warnings
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import torch

from navbench.compiled import AVAILABLE, _jit, floats_at, prange, spread
from navbench.cpu import cpu_info

try:
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic
except ImportError:  # pragma: no cover - numba is a dependency; torch's products are the fallback
    intrinsic = None

#: The values of ``NAVBENCH_BLAS`` (see :func:`library`).
SETTINGS = ("auto", "openblas", "mkl", "torch")
#: OpenBLAS's kernel sets with AVX-512 sgemm kernels, as ``openblas_get_corename`` names them.
AVX512_CORES = ("SkylakeX", "Cooperlake", "SapphireRapids")
_ROW_MAJOR = 101


@dataclass(frozen=True)
class Library:
    """The BLAS the compiled calls use: the addresses of its ``cblas_sgemm_batch_strided``
    (or of a function with its arguments: :mod:`~navbench.agents.common.mkl_calls`) and of its
    thread count's getter and setter, what it is, its handle (held, so the library stays
    loaded while the addresses are in use) and whatever else those addresses need alive."""

    sgemm: int
    get_threads: int
    set_threads: int
    description: str
    handle: ctypes.CDLL
    keep: tuple[Any, ...] = ()


def wanted(vendor: str, capability: str, setting: str) -> bool:
    """Whether to try OpenBLAS for a CPU of ``vendor`` whose torch runs ``capability`` vector
    kernels, under ``NAVBENCH_BLAS=setting`` (one of :data:`SETTINGS`): on AVX-512 CPUs
    other than Intel's (MKL runs AVX-512 code on Intel's only), unless the setting says
    otherwise (``torch``, ``mkl``: never; ``openblas``: Intel's too)."""
    if setting in ("torch", "mkl") or capability != "AVX512":
        return False
    return setting == "openblas" or vendor != "GenuineIntel"


def _library_path() -> Path | None:
    spec = importlib.util.find_spec("scipy_openblas32")  # found, not imported: its import
    if spec is None or not spec.submodule_search_locations:  # loads the library as detected
        return None
    lib = Path(next(iter(spec.submodule_search_locations))) / "lib" / "libscipy_openblas.so"
    return lib if lib.exists() else None


@cache
def library() -> Library | None:
    """The BLAS the compiled calls use, once per process, under ``NAVBENCH_BLAS``: OpenBLAS's
    AVX-512 kernels where they are wanted (:func:`wanted`) and load, else torch's own MKL
    (:mod:`~navbench.agents.common.mkl_calls`; ``mkl``: that one only); None (every product
    torch's) under ``torch``, where nothing compiles, or where neither is there."""
    setting = os.environ.get("NAVBENCH_BLAS", "auto").lower()
    if setting not in SETTINGS:
        warnings.warn(
            f"NAVBENCH_BLAS={setting!r} is not one of {', '.join(SETTINGS)}: taken as auto",
            UserWarning,
            stacklevel=2,
        )
        setting = "auto"
    if intrinsic is None or not AVAILABLE or setting == "torch":
        return None
    if setting != "mkl":
        found = openblas(setting)
        if found is not None or setting == "openblas":
            return found
    from navbench.agents.common import mkl_calls  # (it builds on this module's Library)

    return mkl_calls.library()


@cache
def openblas(setting: str = "auto") -> Library | None:
    """OpenBLAS with its SkylakeX kernels on one thread, once per process; None where it is
    not wanted (:func:`wanted`, under ``NAVBENCH_BLAS=setting``), not installed, or did not
    take those kernels (the process had loaded it already)."""
    capability = torch.backends.cpu.get_cpu_capability()
    if intrinsic is None or not AVAILABLE:  # no compiled calls (AVAILABLE: see compiled.py)
        return None
    if not wanted(cpu_info()["vendor"], capability, setting):
        return None
    path = _library_path()
    if path is None:
        return None
    chosen = {"OPENBLAS_CORETYPE": "SkylakeX", "OPENBLAS_NUM_THREADS": "1"}
    saved = {name: os.environ.get(name) for name in chosen}
    os.environ.update(chosen)
    try:
        lib = ctypes.CDLL(str(path))
    except OSError:
        return None
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    lib.scipy_openblas_get_corename.restype = ctypes.c_char_p
    lib.scipy_openblas_get_config.restype = ctypes.c_char_p
    core = lib.scipy_openblas_get_corename().decode()
    if core not in AVX512_CORES or not hasattr(lib, "scipy_cblas_sgemm_batch_strided"):
        return None
    lib.scipy_openblas_set_num_threads(1)
    named = re.search(r"OpenBLAS ([\w.]+)", lib.scipy_openblas_get_config().decode())
    version = named.group(1) if named else "(version unknown)"
    names = ("cblas_sgemm_batch_strided", "openblas_get_num_threads", "openblas_set_num_threads")
    addresses = [ctypes.cast(getattr(lib, f"scipy_{n}"), ctypes.c_void_p).value for n in names]
    if None in addresses:  # pragma: no cover - a symbol ctypes found has an address
        return None
    return Library(*addresses, f"OpenBLAS {version} {core} (scipy-openblas32)", lib)  # type: ignore[arg-type]


if intrinsic is not None:

    @intrinsic
    def _sgemm(typingctx, address, ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, count):  # type: ignore[no-untyped-def]
        """``cblas_sgemm_batch_strided`` at ``address``: row-major, alpha 1, ``count``
        members of ``c = beta c + op(a) op(b)`` with ``c`` packed; integers and addresses as
        int64, ``beta`` a float."""
        sig = types.void(address, ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, count)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            i32, f32, ptr = ir.IntType(32), ir.FloatType(), ir.IntType(8).as_pointer()
            arg_types = [i32] * 6 + [f32, ptr, i32, i32, ptr, i32, i32, f32, ptr, i32, i32, i32]
            function = ir.FunctionType(ir.VoidType(), arg_types)
            address, ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, count = args

            def i(v):  # type: ignore[no-untyped-def]
                return builder.trunc(v, i32)

            def p(v):  # type: ignore[no-untyped-def]
                return builder.inttoptr(v, ptr)

            call = [ir.Constant(i32, _ROW_MAJOR), i(ta), i(tb), i(m), i(n), i(k)]
            call += [ir.Constant(f32, 1.0), p(a), i(lda), i(sa), p(b), i(ldb), i(sb)]
            call += [builder.fptrunc(beta, f32), p(c), i(n), i(builder.mul(m, n)), i(count)]
            builder.call(builder.inttoptr(address, function.as_pointer()), call)
            return context.get_dummy_value()

        return sig, codegen

    @intrinsic
    def _keep_one_thread(typingctx, get_address, set_address):  # type: ignore[no-untyped-def]
        """Set OpenBLAS's thread count back to 1 if something raised it (threadpoolctl's
        limits reach every OpenBLAS in a process): the probes ran on one thread, and on more
        OpenBLAS takes other kernels."""
        sig = types.void(get_address, set_address)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            i32 = ir.IntType(32)
            get = builder.inttoptr(args[0], ir.FunctionType(i32, []).as_pointer())
            put = builder.inttoptr(args[1], ir.FunctionType(ir.VoidType(), [i32]).as_pointer())
            one = ir.Constant(i32, 1)
            with builder.if_then(builder.icmp_signed("!=", builder.call(get, []), one)):
                builder.call(put, [one])
            return context.get_dummy_value()

        return sig, codegen

    @intrinsic
    def _copy_floats(typingctx, destination, source, count):  # type: ignore[no-untyped-def]
        """``memcpy`` of ``count`` floats between two addresses (int64)."""
        sig = types.void(destination, source, count)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            ptr = ir.IntType(8).as_pointer()
            destination, source, count = args
            d, s = builder.inttoptr(destination, ptr), builder.inttoptr(source, ptr)
            cgutils.raw_memcpy(builder, d, s, count, 4)
            return context.get_dummy_value()

        return sig, codegen


#: What :func:`_stacked` does to each product after it: nothing, torch's ``relu_`` (``0`` where
#: ``0 > x``: -0.0 and NaN stay), or ReLU's backward (torch's ``threshold_backward`` at 0:
#: ``0`` where the gate is ``<= 0``; a NaN gate keeps the value).
AS_IS, RELU, GATED = 0, 1, 2


def _after(c, gate, count, after):  # type: ignore[no-untyped-def]
    """Apply ``after`` (:data:`AS_IS`, :data:`RELU`, :data:`GATED`) to ``count`` floats at
    ``c`` (the gate's at ``gate``), in place."""
    out, zero = floats_at(c), np.float32(0.0)
    if after == RELU:
        for i in range(count):
            x = out[i]
            out[i] = zero if x < zero else x
    elif after == GATED:
        gates = floats_at(gate)
        for i in range(count):
            out[i] = zero if gates[i] <= zero else out[i]


def member_run(members, parts, part):  # type: ignore[no-untyped-def]
    """``(first, count)``: the consecutive members that part ``part`` of ``parts`` takes of
    ``members`` (runs of the same length but the last; a count of 0 or less: none)."""
    per = (members + parts - 1) // parts
    first = part * per
    return first, min(members, first + per) - first


def _stacked(  # type: ignore[no-untyped-def]
    address, getter, setter, ta, tb, m, n, k, a, lda, sa, b, ldb, sb, bias, s_bias, c, members,
    after, gate, parts,
):  # fmt: skip
    """``c[s] = bias[s] + op(a[s]) op(b[s])`` (no bias where ``bias`` is 0) for ``members``
    members, then ``after`` (:data:`AS_IS`, :data:`RELU`, :data:`GATED` by the packed floats
    at ``gate``), in ``parts`` runs of consecutive members, each one OpenBLAS call on one of
    its threads (``getter``, ``setter``: the addresses of its thread count's getter and
    setter)."""
    _keep_one_thread(getter, setter)
    for part in prange(parts):
        first, count = member_run(members, parts, part)
        if count <= 0:
            continue
        c_first = c + 4 * first * m * n
        if bias != 0:
            for s in range(count):
                for row in range(m):
                    at = c_first + 4 * (s * m + row) * n
                    _copy_floats(at, bias + 4 * (first + s) * s_bias, n)
        _sgemm(
            address, ta, tb, m, n, k, a + 4 * first * sa, lda, sa, b + 4 * first * sb, ldb, sb,
            1.0 if bias != 0 else 0.0, c_first, count,
        )  # fmt: skip
        if after != AS_IS:
            _after(c_first, gate + 4 * first * m * n, count * m * n, after)


if AVAILABLE and intrinsic is not None:
    _after, member_run = _jit(_after), _jit(member_run)


def run_after(values: torch.Tensor, gate: torch.Tensor | None, after: int) -> None:
    """:func:`_after` on a packed float32 CPU tensor (its probe's entry: the products call it
    compiled)."""
    _after(values.data_ptr(), 0 if gate is None else gate.data_ptr(), values.numel(), after)


#: :func:`_stacked` on one thread and spread over numba's threads (each member's product is
#: the same one-thread call either way).
_CALLS: tuple[Any, Any] = (
    (_jit(_stacked), spread(_stacked)) if AVAILABLE and intrinsic is not None else (None, None)
)


def stacked_sgemm(lib: Library, *args: int, spread_over: int = 1) -> None:
    """Run :func:`_stacked` with ``lib``'s addresses (the other arguments as there, all
    integers: addresses, sizes, strides in floats, transpose flags, members) on one thread,
    or spread over ``spread_over`` of numba's threads (already set to that count)."""
    if spread_over > 1:
        _CALLS[1](lib.sgemm, lib.get_threads, lib.set_threads, *args, spread_over)
    else:
        _CALLS[0](lib.sgemm, lib.get_threads, lib.set_threads, *args, 1)
