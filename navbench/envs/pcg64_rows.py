"""Rows of uniforms from many of numpy's PCG64 generators in one compiled call, with numpy's
numbers.

Each robot draws its scenario from its own ``numpy.random.Generator`` (PCG64) as one row of
uniforms (the streams' contract: :mod:`~navbench.envs.scenario`), so a step in which 90 of
1 024 robots restart makes 90 ``rng.random(n)`` calls. Each call costs ~1.7 us before the
first number and numpy's PCG64 ~4.5-6.5 ns a number on the machine this was written on (an
AMD EPYC, Zen 2): ~1 ms of a ~3.8 ms step. :func:`uniform_rows` fills every row in one
compiled loop at ~2.2 ns a number with the same numbers, and leaves each generator exactly
where ``rng.random(n)`` would have.

How: PCG64 steps a 128-bit LCG, ``state <- state * MULTIPLIER + inc (mod 2^128)``, and makes
each new state a 64-bit word (XSL-RR: the two halves xor-ed, rotated right by the state's top
six bits); ``random()`` is that word's top 53 bits times ``2^-53``. The kernel does this on
each generator's live state, read and written in place: ``bit_generator.capsule`` points at
numpy's documented ``bitgen_t``, whose first member points at the PCG64 state, whose first
member points at the 128-bit state and increment (``pcg64_random_t``, two little-endian
``__uint128_t``). That last layout is numpy's, not its API: each process checks once, on a
probe generator and reading before it writes, that the words read are the ones
``bit_generator.state`` reports and that the kernel's numbers and the generator's next numbers
are numpy's; anywhere else (another numpy, another bit generator, no numba) the rows come
from ``rng.random`` as before. The kernel takes no generator's lock: a generator being drawn
from by another thread at the same time is not supported (navbench's envs are single-threaded).
"""

from __future__ import annotations

import ctypes
import functools
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from navbench.compiled import AVAILABLE, PARALLEL_MIN_ROBOTS, _jit, _loop, prange, use_threads

#: PCG64's 128-bit LCG multiplier (numpy's PCG_DEFAULT_MULTIPLIER_128).
MULTIPLIER = 0x2360ED051FC65DA44385DF649FCCF645
_WORD = (1 << 64) - 1
# unsigned constants: numba makes a uint64 mixed with a (signed) int a float64
_U8, _U11, _U58, _U63, _U64 = (np.uint64(k) for k in (8, 11, 58, 63, 64))

if AVAILABLE:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _load(typingctx, address):  # type: ignore[no-untyped-def]
        """The 64-bit word at ``address``."""

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            pointer = builder.inttoptr(args[0], ir.IntType(64).as_pointer())
            return builder.load(pointer)

        return types.uint64(types.uint64), codegen

    @intrinsic
    def _store(typingctx, address, value):  # type: ignore[no-untyped-def]
        """Write the 64-bit ``value`` at ``address``."""

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            pointer = builder.inttoptr(args[0], ir.IntType(64).as_pointer())
            builder.store(args[1], pointer)
            return context.get_dummy_value()

        return types.void(types.uint64, types.uint64), codegen

    @intrinsic
    def _lcg(typingctx, hi, lo, inc_hi, inc_lo):  # type: ignore[no-untyped-def]
        """``(hi, lo)`` of ``(hi:lo) * MULTIPLIER + (inc_hi:inc_lo) mod 2^128``."""

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            wide, word = ir.IntType(128), ir.IntType(64)

            def join(high, low):  # type: ignore[no-untyped-def]
                high = builder.shl(builder.zext(high, wide), ir.Constant(wide, 64))
                return builder.or_(high, builder.zext(low, wide))

            state = join(args[0], args[1])
            stepped = builder.add(
                builder.mul(state, ir.Constant(wide, MULTIPLIER)), join(args[2], args[3])
            )
            high = builder.trunc(builder.lshr(stepped, ir.Constant(wide, 64)), word)
            halves = (high, builder.trunc(stepped, word))
            return context.make_tuple(builder, signature.return_type, halves)

        u64 = types.uint64
        return types.UniTuple(u64, 2)(u64, u64, u64, u64), codegen


@_jit
def _fill(bitgen, row):  # type: ignore[no-untyped-def]
    """``row`` from the PCG64 generator whose ``bitgen_t`` is at ``bitgen``; its state moved on."""
    words = _load(_load(bitgen))  # bitgen_t.state -> pcg64_state.pcg_state
    lo, hi = _load(words), _load(words + _U8)
    inc_lo, inc_hi = _load(words + _U8 + _U8), _load(words + _U8 + _U8 + _U8)
    for j in range(row.size):
        hi, lo = _lcg(hi, lo, inc_hi, inc_lo)
        x = hi ^ lo
        turn = hi >> _U58
        word = (x >> turn) | (x << ((_U64 - turn) & _U63))
        row[j] = (word >> _U11) * (1.0 / 9007199254740992.0)
    _store(words, lo)
    _store(words + _U8, hi)


@_jit
def fill_rows(bitgens, out):  # type: ignore[no-untyped-def]
    """Row ``i`` of ``out`` (B, n) from the generator whose ``bitgen_t`` is at ``bitgens[i]``,
    in order (a generator named twice continues where its first row left it)."""
    for i in range(bitgens.size):
        _fill(bitgens[i], out[i])


@_loop
def fill_rows_apart(bitgens, out):  # type: ignore[no-untyped-def]
    """:func:`fill_rows` for distinct generators (no address twice), spread over numba's
    threads: each row's numbers depend on its own generator only."""
    for i in prange(bitgens.size):
        _fill(bitgens[i], out[i])


_pointer = ctypes.pythonapi.PyCapsule_GetPointer
_pointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
_pointer.restype = ctypes.c_void_p


def _bitgen(rng: np.random.Generator) -> int:
    """The address of ``rng``'s ``bitgen_t`` (numpy's C API for bit generators)."""
    return int(_pointer(rng.bit_generator.capsule, b"BitGenerator"))


#: The last :data:`_KEPT` PCG64 generators seen and their ``bitgen_t`` addresses, by ``id``
#: (each held, so no other object can take its id while it is here): a robot's generator
#: lives for many episodes, and asking its capsule costs ~1.3 us a row.
_ADDRESSES: OrderedDict[int, tuple[np.random.Generator, int]] = OrderedDict()
_KEPT = 8192


def _pcg64_address(rng: np.random.Generator) -> int | None:
    """``rng``'s ``bitgen_t`` address if it is a PCG64 generator, else None."""
    known = _ADDRESSES.get(id(rng))
    if known is not None and known[0] is rng:
        return known[1]
    if type(rng.bit_generator) is not np.random.PCG64:
        return None
    address = _bitgen(rng)
    _ADDRESSES[id(rng)] = (rng, address)
    while len(_ADDRESSES) > _KEPT:
        _ADDRESSES.popitem(last=False)
    return address


@functools.cache
def kernel_matches_numpy() -> bool:
    """Whether :func:`fill_rows` gives numpy's numbers here and leaves a generator where numpy
    would (checked once per process, reading a probe generator's state before writing it)."""
    if not AVAILABLE or not np.__version__.startswith("2."):
        return False
    probe = np.random.Generator(np.random.PCG64(20261218))
    bitgen = _bitgen(probe)
    state = probe.bit_generator.state["state"]
    if ctypes.c_uint64.from_address(bitgen).value != probe.bit_generator.ctypes.state_address:
        return False
    words = ctypes.c_uint64.from_address(probe.bit_generator.ctypes.state_address).value
    read = [ctypes.c_uint64.from_address(words + 8 * k).value for k in range(4)]
    wanted = [state["state"] & _WORD, state["state"] >> 64]
    wanted += [state["inc"] & _WORD, state["inc"] >> 64]
    if read != wanted:
        return False
    reference = np.random.Generator(np.random.PCG64(20261218)).random(64)
    rows = np.empty((2, 24))
    fill_rows(np.array([bitgen, bitgen], dtype=np.uint64), rows)
    return bool(np.array_equal(rows.ravel(), reference[:48])) and bool(
        np.array_equal(probe.random(16), reference[48:])
    )


def uniform_rows(
    rngs: Sequence[np.random.Generator], width: int, world: int = 0
) -> NDArray[np.float64]:
    """``(len(rngs), width)`` uniforms in [0, 1): row ``i`` is ``rngs[i].random(width)``, and
    each generator is left as that call leaves it (compiled for PCG64 generators where
    :func:`kernel_matches_numpy`, else numpy's calls). ``world``: the robots of the world the
    rows serve; from :data:`~navbench.compiled.PARALLEL_MIN_ROBOTS` on, rows of distinct
    generators are spread over numba's threads (a big world's resets are a big call even
    when few of its robots restart)."""
    out = np.empty((len(rngs), width))
    if kernel_matches_numpy():
        addresses = [_pcg64_address(r) for r in rngs]
        if None not in addresses:
            bitgens = np.array(addresses, dtype=np.uint64)
            if world >= PARALLEL_MIN_ROBOTS and len(set(addresses)) == len(addresses):
                use_threads(world)
                fill_rows_apart(bitgens, out)
            else:
                fill_rows(bitgens, out)
            return out
    for rng, row in zip(rngs, out, strict=True):
        rng.random(out=row)
    return out
