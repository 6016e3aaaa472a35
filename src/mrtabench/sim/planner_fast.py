"""Numba-compiled A* with exactly the reference planner's semantics.

Same priority ``g + Manhattan``, the same ``(priority, push counter)`` heap order
(FIFO ties), the same neighbour order N, E, S, W and the same floating-point operation
order as :func:`mrtabench.sim.planner.astar`, so both return identical paths
(``tests/unit/test_planner.py`` checks this on random cases). Cells are flat indices
``x * g + y``; blocked, visited and active-target sets are ``uint8`` masks the shell
maintains incrementally.
"""

from __future__ import annotations

import numpy as np
from numba import njit


#: Rows of :attr:`GridMasks.cells`: per-cell ``uint8`` flags the search reads (and its closed set).
BLOCKED, VISITED, TARGETS, STATIC, CLOSED = 0, 1, 2, 3, 4


@njit(cache=True)
def path_offset(n_cells, fwork_size):
    """Where :func:`astar_masks` writes the path in ``iwork`` (after heading, parent, heap
    counters and heap nodes), for a grid of ``n_cells`` and an ``fwork`` of ``fwork_size``."""
    return 2 * n_cells + 2 * (fwork_size - n_cells)


@njit(cache=True)
def astar_masks(g, start, heading, goal, cells, costs, fwork, iwork):
    """Fill the path buffer with the path's flat indices (after ``start``); return its length or -1.

    Arguments are packed (one Numba dispatch type-checks each argument, and this is
    called at every planning event): ``cells`` is the ``uint8`` flag table (rows
    :data:`BLOCKED` .. :data:`CLOSED`), ``costs`` = (move, turn, revisit, floor),
    ``fwork`` = best cost (``g*g``) + heap priorities, ``iwork`` = heading, parent (``g*g``
    each), heap counters, heap nodes (heap capacity each) and the path buffer (``g*g``).

    The buffers are addressed by offset, and the binary heap (pop: move the last entry
    to the root and sift down; push: append and sift up; order ``(priority, counter)``)
    is written out in the loop. Taking them as slices and passing them to helper calls
    cost Numba reference-count updates (atomic, ~20 ns each here) inside the loop: this
    form has 4 increfs per call instead of 19, and the call went from ~13.5 to ~10.3 us
    (dispatch included) on 5,000 captured environment calls, interleaved in one process.
    """
    n = g * g
    cap = fwork.shape[0] - n
    move, turn, revisit, floor = costs[0], costs[1], costs[2], costs[3]
    # Offsets: fwork = best cost [0, n), heap priorities from P; iwork = heading [0, n),
    # parent [n, 2n), heap counters from C, heap nodes from N, path buffer from O.
    P, C, N, O = n, 2 * n, 2 * n + cap, path_offset(n, fwork.shape[0])
    if cells[BLOCKED, goal]:
        return -1
    if start == goal:
        return 0
    for i in range(n):
        fwork[i] = np.inf
        cells[CLOSED, i] = 0
    gx, gy = goal // g, goal % g
    fwork[start] = 0.0
    iwork[start] = heading
    sx, sy = start // g, start % g
    fwork[P] = float(abs(sx - gx) + abs(sy - gy))
    iwork[C] = 0
    iwork[N] = start
    size = 1
    counter = 0
    found = False
    while size > 0:
        idx = iwork[N]  # pop the root; the last entry moves to the root and sifts down
        size -= 1
        fwork[P], iwork[C], iwork[N] = fwork[P + size], iwork[C + size], iwork[N + size]
        i = 0
        while True:
            left = 2 * i + 1
            if left >= size:
                break
            b = left
            right = left + 1
            if right < size and (fwork[P + right] < fwork[P + left] or (
                    fwork[P + right] == fwork[P + left] and iwork[C + right] < iwork[C + left])):
                b = right
            if fwork[P + i] < fwork[P + b] or (fwork[P + i] == fwork[P + b] and iwork[C + i] < iwork[C + b]):
                break
            fwork[P + b], fwork[P + i] = fwork[P + i], fwork[P + b]
            iwork[C + b], iwork[C + i] = iwork[C + i], iwork[C + b]
            iwork[N + b], iwork[N + i] = iwork[N + i], iwork[N + b]
            i = b
        if cells[CLOSED, idx]:
            continue
        if idx == goal:
            found = True
            break
        cells[CLOSED, idx] = 1
        base = fwork[idx]
        h_here = iwork[idx]
        x, y = idx // g, idx % g
        for h_new in range(4):
            if h_new == 0:
                if y + 1 >= g:
                    continue
                nxt = idx + 1
            elif h_new == 1:
                if x + 1 >= g:
                    continue
                nxt = idx + g
            elif h_new == 2:
                if y - 1 < 0:
                    continue
                nxt = idx - 1
            else:
                if x - 1 < 0:
                    continue
                nxt = idx - g
            if cells[CLOSED, nxt] or cells[BLOCKED, nxt]:
                continue
            if cells[TARGETS, nxt]:
                step = floor
            else:
                d = (h_new - h_here) % 4
                turns = 2 if d == 2 else (1 if d != 0 else 0)
                step = move + turn * turns
                if cells[VISITED, nxt]:
                    step += revisit
            cand = base + step
            if cand < fwork[nxt]:
                fwork[nxt] = cand
                iwork[nxt] = h_new
                iwork[n + nxt] = idx
                counter += 1
                nx, ny = nxt // g, nxt % g
                p = cand + (abs(nx - gx) + abs(ny - gy))
                j = size  # push: append, then sift up
                fwork[P + j], iwork[C + j], iwork[N + j] = p, counter, nxt
                while j > 0:
                    parent = (j - 1) >> 1
                    if fwork[P + parent] < fwork[P + j] or (
                            fwork[P + parent] == fwork[P + j] and iwork[C + parent] < iwork[C + j]):
                        break
                    fwork[P + parent], fwork[P + j] = fwork[P + j], fwork[P + parent]
                    iwork[C + parent], iwork[C + j] = iwork[C + j], iwork[C + parent]
                    iwork[N + parent], iwork[N + j] = iwork[N + j], iwork[N + parent]
                    j = parent
                size += 1
    if not found:
        return -1
    length = 0
    idx = goal
    while idx != start:
        iwork[O + length] = idx
        length += 1
        idx = iwork[n + idx]
    lo, hi = 0, length - 1
    while lo < hi:  # reverse the path in place
        iwork[O + lo], iwork[O + hi] = iwork[O + hi], iwork[O + lo]
        lo += 1
        hi -= 1
    return length


class GridMasks:
    """Per-robot planner masks kept in step with the shell's sets.

    ``visited``, ``targets`` and ``blocked`` are rows of one flag table (the shell writes
    into them); the A* work arrays are two packed buffers, so a search is one Numba
    dispatch over eight arguments.
    """

    __slots__ = ("g", "cells", "visited", "targets", "blocked", "static", "out", "fwork", "iwork", "_costs")

    def __init__(self, g: int, visited, targets, static_blocked=None):
        """``static_blocked``: flat ``x*g + y`` mask of the map's blocked cells (never entered)."""
        self.g = g
        n, cap = g * g, 4 * g * g + 8
        self.cells = np.zeros((5, n), np.uint8)
        self.blocked, self.visited, self.targets, self.static = (self.cells[BLOCKED], self.cells[VISITED],
                                                                 self.cells[TARGETS], self.cells[STATIC])
        if static_blocked is not None:
            self.static[:] = np.asarray(static_blocked, np.uint8).reshape(-1)
            self.blocked[:] = self.static
        self.fwork = np.empty(n + cap)
        self.iwork = np.zeros(3 * n + 2 * cap, np.int64)
        self.out = self.iwork[path_offset(n, self.fwork.shape[0]):]
        self._costs = (None, None)
        for x, y in visited:
            self.visited[x * g + y] = 1
        for x, y in targets:
            self.targets[x * g + y] = 1

    def _search(self, start, heading, goal, blocked, costs) -> int:
        g = self.g
        mask = self.blocked
        for x, y in blocked:
            mask[x * g + y] = 1
        key, packed = self._costs
        if key is not costs:
            packed = np.array([costs.move, costs.turn, costs.revisit, costs.target_floor], np.float64)
            self._costs = (costs, packed)
        n = astar_masks(g, start[0] * g + start[1], heading, goal[0] * g + goal[1], self.cells, packed,
                        self.fwork, self.iwork)
        static = self.static
        for x, y in blocked:
            mask[x * g + y] = static[x * g + y]
        return n

    def plan(self, start, heading, goal, blocked, costs):
        """The path after ``start`` (list of cells), ``[]`` when ``start == goal``, ``None`` if none."""
        n = self._search(start, heading, goal, blocked, costs)
        if n < 0:
            return None
        g = self.g
        return [divmod(int(i), g) for i in self.out[:n]]

    def first_step(self, start, heading, goal, blocked, costs):
        """``plan(...)[0]``, or ``None`` when :meth:`plan` gives ``None`` or ``[]`` (the shell's use)."""
        n = self._search(start, heading, goal, blocked, costs)
        if n <= 0:
            return None
        return divmod(int(self.out[0]), self.g)
