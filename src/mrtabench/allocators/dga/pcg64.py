"""A block of ``Generator.random()`` doubles from a PCG64 generator, compiled.

A DGA update draws one block of uniforms per update (16,869 at the nominal size,
:mod:`.search`). ``rng.random(out=block)`` calls NumPy's PCG64 step through a function
pointer per value; on the 2-core machine that took 140-190 us per nominal block, 10-15 %
of a DGA update. :func:`fill_random` computes the same values with the PCG64 step
inlined and then moves the generator's own state on with ``bit_generator.advance(n)``
(NumPy's jump-ahead, about 4 us), which leaves the generator exactly where
``rng.random(n)`` would: 65-111 us per block with the state handling, measured
interleaved in one process. This hand-writes a step NumPy maintains, which we do only
because of that measurement.

The generator is NumPy's PCG64 (O'Neill 2014, "PCG: A family of simple fast
space-efficient statistically good algorithms for random number generation";
NumPy's ``pcg64.h``): a 128-bit LCG ``s <- s * M + inc`` whose output is the XSL-RR
permutation ``rotr64(hi(s) ^ lo(s), hi(s) >> 58)`` of the *new* state, and
``random()`` is ``(next64 >> 11) * 2**-53``. Any other bit generator, and a PCG64
holding a buffered 32-bit half (``has_uint32``, which ``advance`` would discard),
takes NumPy's own fill. ``tests/unit/test_dga_pcg64.py`` checks values and states
against NumPy for many seeds, offsets and lengths.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

#: PCG64's 128-bit LCG multiplier (NumPy's ``PCG_DEFAULT_MULTIPLIER_128``).
MULTIPLIER = 0x2360ED051FC65DA44385DF649FCCF645
_MASK64 = (1 << 64) - 1
_M_HI, _M_LO = MULTIPLIER >> 64, MULTIPLIER & _MASK64


@intrinsic
def _lcg_step(typingctx, s_hi, s_lo, m_hi, m_lo, c_hi, c_lo):
    """``(s * m + c) mod 2**128`` on ``(hi, lo)`` uint64 halves, as one 128-bit LLVM multiply."""
    u64 = types.uint64
    signature = types.UniTuple(u64, 2)(u64, u64, u64, u64, u64, u64)

    def codegen(context, builder, sig, args):
        i128, i64 = ir.IntType(128), ir.IntType(64)
        shift = ir.Constant(i128, 64)

        def join(hi, lo):
            return builder.or_(builder.shl(builder.zext(hi, i128), shift), builder.zext(lo, i128))

        s, m, c = join(args[0], args[1]), join(args[2], args[3]), join(args[4], args[5])
        r = builder.add(builder.mul(s, m), c)
        hi, lo = builder.trunc(builder.lshr(r, shift), i64), builder.trunc(r, i64)
        return context.make_tuple(builder, sig.return_type, (hi, lo))

    return signature, codegen


@njit(cache=True)
def _fill(out, n, s_hi, s_lo, inc_hi, inc_lo):
    """``out[:n]`` = the next ``n`` PCG64 doubles from state ``(s_hi, s_lo)``, increment ``(inc_hi, inc_lo)``."""
    m_hi, m_lo = np.uint64(_M_HI), np.uint64(_M_LO)
    scale = 1.0 / 9007199254740992.0  # 2**-53
    for k in range(n):
        s_hi, s_lo = _lcg_step(s_hi, s_lo, m_hi, m_lo, inc_hi, inc_lo)
        x = s_hi ^ s_lo
        rot = s_hi >> np.uint64(58)
        value = (x >> rot) | (x << ((np.uint64(64) - rot) & np.uint64(63)))
        out[k] = (value >> np.uint64(11)) * scale


def fill_random(rng: np.random.Generator, out: np.ndarray) -> None:
    """Fill the float64 array ``out`` exactly as ``rng.random(out=out)`` does, state included."""
    bit_generator = rng.bit_generator
    if type(bit_generator) is not np.random.PCG64 or out.dtype != np.float64 or not out.flags.c_contiguous:
        rng.random(out=out)
        return
    state = bit_generator.state
    if state["has_uint32"]:  # advance() would drop the buffered half: let NumPy draw
        rng.random(out=out)
        return
    n = out.shape[0]
    if n == 0:
        return
    s, inc = state["state"]["state"], state["state"]["inc"]
    _fill(out, n, np.uint64(s >> 64), np.uint64(s & _MASK64), np.uint64(inc >> 64), np.uint64(inc & _MASK64))
    bit_generator.advance(n)
