"""The allocator clock: the loop times allocator work around the calls the Python shell
times (``alloc_time_s``, ``alloc_entry_time_s``), with the monotonic clock
``time.perf_counter`` reads, so a compiled trial's allocator time measures the compiled code.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ...jit import kernel
from .layout import AT_ALL, AT_ENTRY, I_TIMED, K_ATIME, K_CLK, K_ICFG


CLOCK_MONOTONIC = 1  # Linux's id; time.perf_counter reads this clock too


@intrinsic
def _clock_gettime(typingctx, clock_id, buf):
    """``clock_gettime(clock_id, buf)`` of the C library into an int64 pair ``(s, ns)``.

    Declared by symbol (not through ``ctypes``) so that the functions calling it stay in
    Numba's disk cache: a ctypes function pointer is a run-time address, which a cached
    function may not hold. ~40 ns a call here (vDSO), as ``time.perf_counter``.
    """
    sig = types.int32(types.int64, buf)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(32), [ir.IntType(32), ir.IntType(8).as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        array = context.make_array(signature.args[1])(context, builder, args[1])
        return builder.call(fn, [builder.trunc(args[0], ir.IntType(32)),
                                 builder.bitcast(array.data, ir.IntType(8).as_pointer())])
    return sig, codegen


@kernel(_nrt=False, inline="always")
def clock_ns(tb):
    """Nanoseconds of the monotonic clock in a timed trial (0 in an untimed one, which reads no clock)."""
    if tb[K_ICFG][I_TIMED] == 0:
        return 0
    buf = tb[K_CLK]
    _clock_gettime(CLOCK_MONOTONIC, buf)
    return buf[0] * 1_000_000_000 + buf[1]


@kernel(_nrt=False, inline="always")
def book(tb, r, started_ns, entry):
    """Book the allocator work since ``started_ns`` to robot ``r`` (``entry``: the entry point)."""
    if tb[K_ICFG][I_TIMED] == 0:
        return
    elapsed = (clock_ns(tb) - started_ns) * 1e-9
    atime = tb[K_ATIME]
    atime[r, AT_ALL] += elapsed
    if entry:
        atime[r, AT_ENTRY] += elapsed
