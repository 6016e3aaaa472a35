"""Compiled helpers of DGA's planning snapshots (:class:`.plans.PlanningContext`): the
append floors of a snapshot from its candidates' part, and re-encoding a population for
a new snapshot.

Each keeps a readable form beside it (:func:`snapshot_floors` is :func:`.fast.append_floors`
split in two; :func:`reencode_population_reference`, on :func:`.fast.remap_population`);
the tests check them equal. The kernels call nothing in :mod:`.fast`: Numba's disk cache
of a function is not invalidated when a function it calls in another file changes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .fast import remap_population


@njit(cache=True)
def snapshot_floors(start, cell_floors):
    """:func:`.fast.append_floors` of ``(start, dist)`` given ``cell_floors``, that of
    ``dist`` alone (no slots): per candidate, the least of its floor and its start distances.

    The least distance from another candidate depends on the candidates only, so the
    candidate table computes it once (:class:`.plans.CandidateTable`) and a snapshot adds
    its start rows: at 16 x 100 the full floors were ~15 us of a ~22 us snapshot here.
    """
    floors = cell_floors.copy()
    for r in range(start.shape[0]):
        for c in range(start.shape[1]):
            floors[c] = min(floors[c], start[r, c])
    return floors


@njit(cache=True)
def reencode_population(routes, lens, old_cells, cell_lookup, old_ids, slot_lookup, n_slots):
    """A population of an old snapshot, index-encoded for a new one: ``(raw, raw_lens)``.

    ``old_cells[c]`` is old candidate ``c`` as ``x * g + y`` and ``cell_lookup`` the new
    snapshot's cell index (-1: not a candidate); ``old_ids[s]`` is old slot ``s``'s robot
    and ``slot_lookup`` the new snapshot's slot of a robot (-1, or beyond its end: not in
    the team). The rows are :func:`.fast.remap_population`'s, ``raw`` as wide as the old
    routes (at least 1). One call instead of the two allocations, the two maps built in
    Python and the remap (~8 us here at 4 robots x 10 targets).
    """
    n_pop = routes.shape[0]
    raw = np.full((n_pop, n_slots, max(1, routes.shape[2])), -1, np.int64)
    raw_lens = np.zeros((n_pop, n_slots), np.int64)
    cell_map = np.empty(old_cells.shape[0], np.int64)
    for c in range(old_cells.shape[0]):
        cell_map[c] = cell_lookup[old_cells[c]]
    slot_map = np.empty(old_ids.shape[0], np.int64)
    for s in range(old_ids.shape[0]):
        rid = old_ids[s]
        slot_map[s] = slot_lookup[rid] if 0 <= rid < slot_lookup.shape[0] else -1
    for i in range(n_pop):  # fast.remap_population's loop
        for s in range(routes.shape[1]):
            t = slot_map[s]
            if t < 0:
                continue
            for k in range(lens[i, s]):
                raw[i, t, k] = cell_map[routes[i, s, k]]
            raw_lens[i, t] = lens[i, s]
    return raw, raw_lens


def reencode_population_reference(routes, lens, old_candidates, old_team, grid_size, cell_lookup, slot,
                                  n_slots) -> tuple[np.ndarray, np.ndarray]:
    """:func:`reencode_population` in NumPy and Python (the maps from the cells and a slot dict)."""
    raw = np.full((routes.shape[0], n_slots, max(1, routes.shape[2])), -1, np.int64)
    raw_lens = np.zeros((routes.shape[0], n_slots), np.int64)
    cell_map = cell_lookup[np.asarray([x * grid_size + y for x, y in old_candidates], np.int64)]
    slot_map = np.asarray([slot.get(rid, -1) for rid in old_team], np.int64)
    remap_population(routes, lens, cell_map, slot_map, raw, raw_lens)
    return raw, raw_lens
