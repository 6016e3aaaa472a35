"""The compiled loop's two heaps (robot wakes, copies in flight) and its random draws.

Heaps pop by unique ``(time, sequence)`` keys, so any correct heap pops the order the Python
shell's ``heapq`` pops. Every stream the loop draws from (the shell's, the bus delays', the
loss model's, each robot's quarantine stream) is a buffer of the values the Python objects
would hand out next, in order; :mod:`.driver` tops the buffers up between events.

Kernels here and in the loop are compiled with Numba's ``_nrt=False``: they allocate
nothing, and with reference counting every call paid increfs and decrefs for the arrays of
the table tuple (10.8 -> 7.3 ms per nominal episode without them).
"""

from __future__ import annotations

from ...jit import kernel


@kernel(_nrt=False, inline="always")
def _heap_less(times, ints, a, b):
    return times[a] < times[b] or (times[a] == times[b] and ints[a, 0] < ints[b, 0])


@kernel(_nrt=False, inline="always")
def _heap_swap(times, ints, a, b):
    times[a], times[b] = times[b], times[a]
    for c in range(ints.shape[1]):
        ints[a, c], ints[b, c] = ints[b, c], ints[a, c]


@kernel(_nrt=False)
def heap_up(times, ints, j):
    while j > 0:
        up = (j - 1) >> 1
        if _heap_less(times, ints, up, j):
            break
        _heap_swap(times, ints, up, j)
        j = up


@kernel(_nrt=False)
def heap_pop_root(times, ints, size):
    """Move the last entry to the root and sift it down; ``size`` is the new size."""
    times[0] = times[size]
    for c in range(ints.shape[1]):
        ints[0, c] = ints[size, c]
    i = 0
    while True:
        first = 2 * i + 1
        if first >= size:
            break
        if first + 1 < size and _heap_less(times, ints, first + 1, first):
            first += 1
        if _heap_less(times, ints, i, first):
            break
        _heap_swap(times, ints, i, first)
        i = first


@kernel
def draws_per_event(n):
    """What each shared random buffer must hold before an event of an ``n``-robot trial:
    an event makes at most two publications, each drawing per receiver from the loss
    model's and the bus's streams."""
    return 4 * n + 8


@kernel(_nrt=False, inline="always")
def draw(rand, rpos, stream):
    i = rpos[stream]
    rpos[stream] = i + 1
    return rand[stream, i]
