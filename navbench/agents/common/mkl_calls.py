"""torch's own MKL ``sgemm``, called from compiled code, where navbench does not load OpenBLAS's
AVX-512 kernels: Intel's CPUs, where MKL runs AVX-512 code itself, and CPUs without AVX-512.

torch built with MKL links it into ``libtorch_cpu`` and runs a stack's products there through
``cblas_sgemm_batch`` (one group of same-sized members, given by arrays of pointers). The
compiled calls of the stacked products and of the chained passes take
``cblas_sgemm_batch_strided``'s arguments (:mod:`~navbench.agents.common.openblas_calls`), so
:func:`library` hands them a compiled C function of that signature (:func:`_strided`) which
makes the pointer arrays on its stack and calls MKL's ``cblas_sgemm_batch``, :data:`CHUNK`
members a call. Only the Python between the products goes, as on OpenBLAS; the kernels are
torch's own. Whether a layout's products give torch's numbers bit for bit is still each
layout's probe's to say (:mod:`~navbench.agents.common.openblas_products`): on an AMD EPYC
Zen 5, where MKL runs its AVX2 code as on CPUs without AVX-512, every layout of a TD3
population's step big enough for a call passed (12 of a lone agent's 17 layouts, 14 of eight
agents'; the rest, below ``MIN_MULTIPLY_ADDS``, stay torch's without a probe).

MKL's threads are its own business: inside a compiled call spread over numba's threads (an
OpenMP parallel region) MKL runs each call on the calling thread, and outside one it uses
torch's thread count, as torch's own calls do. The library's thread getter and setter (which
hold OpenBLAS at one thread) are therefore ones that do nothing (:func:`_one`, :func:`_keep`):
setting MKL's thread count would change torch's own products' too.
"""

from __future__ import annotations

import ctypes
import os
import re
from functools import cache
from pathlib import Path

import torch

from navbench.agents.common.openblas_calls import Library
from navbench.compiled import AVAILABLE

try:
    from llvmlite import binding, ir
    from numba import cfunc, types
    from numba.core import cgutils
    from numba.extending import intrinsic
except ImportError:  # pragma: no cover - numba is a dependency; torch's products are the fallback
    intrinsic = None

#: Members per ``cblas_sgemm_batch`` call (the pointer arrays' length on the stack).
CHUNK = 64
#: The name MKL's ``cblas_sgemm_batch`` is registered under for the compiled code (resolved
#: when the code is loaded, so numba's cache holds no address from another process).
SYMBOL = "navbench_mkl_cblas_sgemm_batch"


def _lp64() -> bool:
    """Whether MKL takes 32-bit integers, as the adapter passes them: not where a dynamically
    linked MKL is told to take 64-bit ones (``MKL_INTERFACE_LAYER=ILP64``; torch's wheels link
    MKL in, with 32-bit integers)."""
    return "ILP64" not in os.environ.get("MKL_INTERFACE_LAYER", "").upper()


def _libtorch() -> ctypes.CDLL | None:
    path = Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"
    try:
        return ctypes.CDLL(str(path)) if path.exists() else None
    except OSError:  # pragma: no cover - torch's own library, loaded already
        return None


if intrinsic is not None:

    @intrinsic
    def _group(typingctx, ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, ldc, sc, first, count):  # type: ignore[no-untyped-def]
        """MKL's ``cblas_sgemm_batch``, row-major, alpha 1, one group: members ``first`` to
        ``first + count`` (at most :data:`CHUNK`) of ``c = beta c + op(a) op(b)``, member ``s``
        of each operand ``s`` strides (in floats) from its first."""
        sig = types.void(ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, ldc, sc, first, count)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            i32, i64, f32 = ir.IntType(32), ir.IntType(64), ir.FloatType()
            fp, ip = f32.as_pointer(), i32.as_pointer()
            ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, ldc, sc, first, count = args

            def cell(value, kind=i32):  # type: ignore[no-untyped-def]
                if kind is i32 and value.type != i32:
                    value = builder.trunc(value, i32)
                slot = cgutils.alloca_once(builder, kind)
                builder.store(value, slot)
                return slot

            def wide(value):  # type: ignore[no-untyped-def]
                return builder.sext(value, i64) if value.type != i64 else value

            sizes = [cell(v) for v in (ta, tb, m, n, k, lda, ldb, ldc, count)]
            alpha, beta = cell(ir.Constant(f32, 1.0), f32), cell(beta, f32)
            arrays = [cgutils.alloca_once(builder, fp, size=CHUNK) for _ in range(3)]
            bases = [builder.bitcast(p, fp) for p in (a, b, c)]
            with cgutils.for_range(builder, wide(count)) as loop:
                member = builder.add(loop.index, wide(first))
                for array, base, stride in zip(arrays, bases, (sa, sb, sc), strict=True):
                    at = builder.gep(base, [builder.mul(member, wide(stride))])
                    builder.store(at, builder.gep(array, [loop.index]))
            pp = fp.as_pointer()
            fnty = ir.FunctionType(
                ir.VoidType(), [i32, ip, ip, ip, ip, ip, fp, pp, ip, pp, ip, fp, pp, ip, i32, ip]
            )
            batch = cgutils.get_or_insert_function(builder.module, fnty, SYMBOL)
            ta, tb, m, n, k, lda, ldb, ldc, size = sizes
            row_major, one_group = ir.Constant(i32, 101), ir.Constant(i32, 1)
            call = [row_major, ta, tb, m, n, k, alpha, arrays[0], lda, arrays[1], ldb, beta]
            builder.call(batch, [*call, arrays[2], ldc, one_group, size])
            return context.get_dummy_value()

        return sig, codegen


def _strided(ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, ldc, sc, count):  # type: ignore[no-untyped-def]
    """``cblas_sgemm_batch_strided``'s products (row-major, alpha 1) by MKL's
    ``cblas_sgemm_batch``, :data:`CHUNK` members a call."""
    first = 0
    while first < count:
        size = min(CHUNK, count - first)
        _group(ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, ldc, sc, first, size)
        first += size


def _one():  # type: ignore[no-untyped-def]
    """The thread count the compiled calls see: always 1 (MKL's own is left alone)."""
    return 1


def _keep(threads):  # type: ignore[no-untyped-def]
    """Nothing: MKL's thread count is torch's, left alone (see the module's docstring)."""


@cache
def library() -> Library | None:
    """torch's MKL behind ``cblas_sgemm_batch_strided``'s signature, once per process; None
    where torch has no MKL (or no ``cblas_sgemm_batch`` to call) or nothing compiles here."""
    if intrinsic is None or not AVAILABLE or not torch.backends.mkl.is_available() or not _lp64():
        return None
    lib = _libtorch()
    if lib is None or not hasattr(lib, "cblas_sgemm_batch"):
        return None
    # the symbol first: the compiled adapter below (and _strided, which only it calls) is
    # loaded from numba's cache with a reference to it, resolved as it loads
    binding.add_symbol(SYMBOL, ctypes.cast(lib.cblas_sgemm_batch, ctypes.c_void_p).value)
    i32, f32, address = types.int32, types.float32, types.voidptr
    signature = types.void(
        i32, i32, i32, i32, i32, i32, f32, address, i32, i32, address, i32, i32, f32, address,
        i32, i32, i32,
    )  # fmt: skip
    strided = cfunc(signature, cache=True)(_with_layout_and_alpha)
    one, keep = cfunc(types.int32(), cache=True)(_one), cfunc(types.void(i32), cache=True)(_keep)
    described = f"MKL {_version(lib)} (torch's)"
    addresses = (strided.address, one.address, keep.address)
    return Library(*addresses, described, lib, keep=(strided, one, keep))


def _with_layout_and_alpha(  # type: ignore[no-untyped-def]
    layout, ta, tb, m, n, k, alpha, a, lda, sa, b, ldb, sb, beta, c, ldc, sc, count
):
    """:func:`_strided` under ``cblas_sgemm_batch_strided``'s full signature (the compiled
    calls always pass row-major and alpha 1)."""
    _strided(ta, tb, m, n, k, a, lda, sa, b, ldb, sb, beta, c, ldc, sc, count)


if AVAILABLE and intrinsic is not None:
    from navbench.compiled import _jit

    _strided = _jit(_strided)


def _version(lib: ctypes.CDLL) -> str:
    if not hasattr(lib, "MKL_Get_Version_String"):
        return "(version unknown)"
    text = ctypes.create_string_buffer(256)
    lib.MKL_Get_Version_String(text, len(text))
    named = re.search(r"Version ([\w.]+)", text.value.decode(errors="replace"))
    return named.group(1) if named else "(version unknown)"
