"""Encoding: team plans and planning snapshots as the index arrays the other stages take.

Gene tables ``(owner, x, y)`` become raw plans over slot and candidate indices; a snapshot's
lookups and obstacle-free distance tables are built here, raw batches are stacked, and a
population of an earlier snapshot is re-encoded for a new one
(docs/allocators_matching_evolutionary.md, "Speed (issue 4)").
"""

from __future__ import annotations

import numpy as np

from ....jit import kernel


@kernel
def encode_genes(genes, counts, slot_lookup, cell_lookup, grid_size, n_slots):
    """Index-encode team plans given as gene tables (see :meth:`.plans.TeamPlan.genes`).

    ``genes`` stacks the ``(owner, x, y)`` rows of all plans, ``counts[i]`` rows for plan
    ``i``, each owner's route contiguous and in order. Owners outside the team
    (``slot_lookup`` -1) are dropped; cells that are not candidates become -1.
    Returns ``(raw[n, R, W], raw_lens[n, R])``.
    """
    n_plans = counts.shape[0]
    width = 1
    for i in range(n_plans):
        width = max(width, counts[i])
    raw = np.full((n_plans, n_slots, width), -1, np.int64)
    lens = np.zeros((n_plans, n_slots), np.int64)
    row = 0
    for i in range(n_plans):
        for _ in range(counts[i]):
            owner = genes[row, 0]
            slot = slot_lookup[owner] if 0 <= owner < slot_lookup.shape[0] else -1
            if slot >= 0:
                x, y = genes[row, 1], genes[row, 2]
                cell = cell_lookup[x * grid_size + y] if 0 <= x < grid_size and 0 <= y < grid_size else -1
                raw[i, slot, lens[i, slot]] = cell
                lens[i, slot] += 1
            row += 1
    return raw, lens


@kernel
def candidate_tables(candidates, grid_size, manhattan):
    """A candidate set's lookup and, on an obstacle-free grid, its distance matrix.

    Returns ``(cell_lookup, dist)``: ``cell_lookup[x * g + y]`` is the cell's candidate
    index (-1: not a candidate); with ``manhattan`` ``dist[c, c']`` is the Manhattan
    distance (``EmptyGridOracle.matrix``), else it is empty and the caller asks the
    trial's oracle. They depend on the candidates alone, so snapshots share them
    (:class:`.plans.CandidateTable`); :func:`team_tables` gives the rest of a snapshot.
    """
    n_cand = candidates.shape[0]
    cell_lookup = np.full(grid_size * grid_size, -1, np.int64)
    for c in range(n_cand):
        cell_lookup[candidates[c, 0] * grid_size + candidates[c, 1]] = c
    if not manhattan:
        return cell_lookup, np.empty((0, 0), np.int64)
    dist = np.empty((n_cand, n_cand), np.int64)
    for a in range(n_cand):
        for c in range(n_cand):
            dist[a, c] = abs(candidates[a, 0] - candidates[c, 0]) + abs(candidates[a, 1] - candidates[c, 1])
    return cell_lookup, dist


@kernel
def team_tables(team_ids, positions, candidates, manhattan):
    """A planning snapshot's team lookup and, on an obstacle-free grid, its start distances.

    Returns ``(slot_lookup, start)``: ``slot_lookup[robot id]`` is the robot's team slot
    (-1: not in the team); with ``manhattan`` ``start[r, c]`` is the Manhattan distance
    from slot ``r``'s position to candidate ``c``, else it is empty and the caller asks
    the trial's oracle. One call instead of some twenty small NumPy operations (~190 us
    per snapshot here at 24 robots, with :func:`candidate_tables`).
    """
    n_slots, n_cand = positions.shape[0], candidates.shape[0]
    top = 0
    for r in range(n_slots):
        top = max(top, team_ids[r])
    slot_lookup = np.full(top + 1, -1, np.int64)
    for r in range(n_slots):
        slot_lookup[team_ids[r]] = r
    if not manhattan:
        return slot_lookup, np.empty((0, 0), np.int64)
    start = np.empty((n_slots, n_cand), np.int64)
    for r in range(n_slots):
        for c in range(n_cand):
            start[r, c] = abs(positions[r, 0] - candidates[c, 0]) + abs(positions[r, 1] - candidates[c, 1])
    return slot_lookup, start


@kernel(inline="always")
def _copy_rows(out, out_lens, row, raw, raw_lens):
    for i in range(raw.shape[0]):
        for r in range(raw.shape[1]):
            out_lens[row + i, r] = raw_lens[i, r]
            for k in range(raw.shape[2]):
                out[row + i, r, k] = raw[i, r, k]
    return row + raw.shape[0]


@kernel
def stack_three(raw_a, lens_a, raw_b, lens_b, raw_c, lens_c):
    """Stack three raw plan batches of different widths, padding with -1 (the seeds of an
    update: the received pool, the local best, the previous population)."""
    n_slots = lens_a.shape[1]
    width = max(raw_a.shape[2], max(raw_b.shape[2], raw_c.shape[2]))
    out = np.full((raw_a.shape[0] + raw_b.shape[0] + raw_c.shape[0], n_slots, width), -1, np.int64)
    out_lens = np.empty((out.shape[0], n_slots), np.int64)
    row = _copy_rows(out, out_lens, 0, raw_a, lens_a)
    row = _copy_rows(out, out_lens, row, raw_b, lens_b)
    _copy_rows(out, out_lens, row, raw_c, lens_c)
    return out, out_lens


@kernel
def remap_population(routes, lens, cell_map, slot_map, raw, raw_lens):
    """Re-encode a population of another snapshot into ``raw``/``raw_lens`` (rows 0..n-1).

    ``cell_map[c]`` is the new index of old candidate ``c`` (-1: gone) and
    ``slot_map[s]`` the new slot of old slot ``s`` (-1: left the team).
    """
    for i in range(routes.shape[0]):
        for s in range(routes.shape[1]):
            t = slot_map[s]
            if t < 0:
                continue
            for k in range(lens[i, s]):
                raw[i, t, k] = cell_map[routes[i, s, k]]
            raw_lens[i, t] = lens[i, s]


@kernel
def reencode_population(routes, lens, old_cells, cell_lookup, old_ids, slot_lookup, n_slots):
    """A population of an old snapshot, index-encoded for a new one: ``(raw, raw_lens)``.

    ``old_cells[c]`` is old candidate ``c`` as ``x * g + y`` and ``cell_lookup`` the new
    snapshot's cell index (-1: not a candidate); ``old_ids[s]`` is old slot ``s``'s robot
    and ``slot_lookup`` the new snapshot's slot of a robot (-1, or beyond its end: not in
    the team). The rows are :func:`remap_population`'s, ``raw`` as wide as the old
    routes (at least 1). One call instead of the two allocations, the two maps built in
    Python and the remap (~8 us here at 4 robots x 10 targets). It lives beside
    :func:`remap_population` because Numba's disk cache of a function is not invalidated
    when a function it calls in another file changes.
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
    remap_population(routes, lens, cell_map, slot_map, raw, raw_lens)
    return raw, raw_lens
