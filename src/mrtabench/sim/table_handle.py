"""One handle on the compiled loop's table tuple, unboxed by Numba once per call.

The compiled shell loop (:mod:`mrtabench.sim.core`) keeps a trial's state in a tuple of
52 arrays and returns to Python at every decision of a team it does not run whole
(DMCHBA, a learned policy: ~59 returns per nominal DMCHBA trial). Passing the tuple to a
compiled function costs Numba a type check and an unboxing per array: ~10 us per call
on this tuple, measured, against ~1 us for a structure reference (Numba's ``structref``)
that holds the tuple, whose call unboxes one pointer. :func:`new_handle` builds that
reference once per trial; the arrays in it are the Python tuple's own (no copy), so
either side sees the other's writes.

The handle's Numba type depends on the tuple's (the arrays' dtypes, dimensions and
layouts); it is built once per tuple layout (:func:`handle_type`), as ``numba.typeof`` of
the tuple costs ~0.5 ms.
"""

from __future__ import annotations

import numba
from numba import njit, types
from numba.experimental import structref


@structref.register
class TableHandleType(types.StructRef):
    """The Numba type of a :class:`TableHandle`: one field, ``tables``."""


class TableHandle(structref.StructRefProxy):
    """A compiled reference to a table tuple (pass it to compiled code in place of the tuple)."""


structref.define_boxing(TableHandleType, TableHandle)

_TYPES: dict[tuple, TableHandleType] = {}


def _layout(tables: tuple) -> tuple:
    """What the tuple's Numba type is made of, per array (cheap to compute)."""
    return tuple((a.dtype.str, a.ndim, a.flags.c_contiguous, a.flags.f_contiguous, a.flags.writeable)
                 for a in tables)


def handle_type(tables: tuple) -> TableHandleType:
    """The handle type for ``tables``' layout (computed once per layout)."""
    key = _layout(tables)
    found = _TYPES.get(key)
    if found is None:
        found = _TYPES[key] = TableHandleType([("tables", numba.typeof(tables))])
    return found


@njit(cache=True)
def _new_handle(handle_type, tables):
    handle = structref.new(handle_type)
    handle.tables = tables
    return handle


def new_handle(tables: tuple) -> TableHandle:
    """A handle on ``tables`` (the same arrays, not copies)."""
    return _new_handle(handle_type(tables), tables)
