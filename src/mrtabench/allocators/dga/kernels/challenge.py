"""The receiver's challenge: does a received plan, repaired here, beat the local best?

A received plan is encoded, repaired to the receiver's snapshot and compared with the
repaired local best; a better one triggers an update
(docs/allocators_matching_evolutionary.md, "Triggers"). Almost every received plan loses, so
the bounded forms give up once it must, and :func:`challenge_packed` takes its tables in one
array (:mod:`..packed`) to make the call itself cheap.
"""

from __future__ import annotations

import numpy as np

from ....jit import kernel
from .encoding import encode_genes
from .keys import _combine, _int_totals
from .ranking import _precedes
from .repair import _append_missing_steps_bounded, _keep_first_valid, _key_floor, _missing_floors, _pad, _repair_into


@kernel
def challenge_into(genes, slot_lookup, cell_lookup, grid_size, start, dist, speed, allowed, timed, objective,
                   best_routes, best_lens, best_keys, routes, lens, keys):
    """Encode and repair one received plan into ``routes[0]``/``lens[0]``/``keys[0]`` and
    say whether it ranks before the repaired local best.

    ``genes`` is the plan's gene table (:func:`encode_genes`), ``best_*`` the local best
    repaired to the same snapshot (zero rows: no local best). The output rows are the
    caller's reusable buffers and only a bool is returned: a receiver challenges ~90,000
    plans per 16-robot, 100-target mission and loses almost all of them, and boxing the
    three result arrays of each call cost more here than encoding and repairing the plan.
    """
    counts = np.full(1, genes.shape[0], np.int64)
    raw, raw_lens = encode_genes(genes, counts, slot_lookup, cell_lookup, grid_size, start.shape[0])
    seen = np.zeros(dist.shape[0], np.bool_)
    lengths = np.zeros(start.shape[0], np.int64)
    keys[0] = _repair_into(raw[0], raw_lens[0], start, dist, speed, allowed, timed, objective, seen, lengths,
                           routes, lens, 0)
    if best_keys.shape[0] == 0:
        return True
    return _precedes(routes, lens, 0, keys[0], best_routes, best_lens, 0, best_keys[0])


@kernel
def challenge_bounded_into(genes, slot_lookup, cell_lookup, grid_size, start, dist, speed, allowed, timed,
                           objective, floors, best_routes, best_lens, best_keys, routes, lens, keys):
    """:func:`challenge_into`, giving up on a plan as soon as it must lose.

    A received plan wins only if its key is at most the local best's (equal keys go to
    the signature), and repair's key only grows as it appends: once a lower bound on the
    final key (:func:`_key_floor`, from ``floors``, :attr:`.ops.GaProblem.append_floors`) exceeds the
    best's, the plan loses whatever the remaining appends do, and the rows, which only a
    winner's caller reads, are left as they are. About 99 % of received plans lose; the
    bound stops most of them part-way through the appends. Timed problems (docs/dynamic_hetero.md)
    and challenges without a local best repair in full, as :func:`challenge_into`.
    """
    if timed or best_keys.shape[0] == 0:
        return challenge_into(genes, slot_lookup, cell_lookup, grid_size, start, dist, speed, allowed, timed,
                              objective, best_routes, best_lens, best_keys, routes, lens, keys)
    counts = np.full(1, genes.shape[0], np.int64)
    raw, raw_lens = encode_genes(genes, counts, slot_lookup, cell_lookup, grid_size, start.shape[0])
    seen = np.zeros(dist.shape[0], np.bool_)
    lengths = np.zeros(start.shape[0], np.int64)
    n_kept = _keep_first_valid(raw[0], raw_lens[0], start, dist, allowed, seen, lengths, routes, lens, 0)
    if n_kept == dist.shape[0]:
        j_max, j_sum = _int_totals(lengths)
        keys[0] = float(_combine(j_max, j_sum, objective))
    else:
        keys[0], complete = _append_missing_steps_bounded(start, dist, allowed, objective, seen, lengths, routes,
                                                          lens, 0, floors, best_keys[0])
        if not complete:
            return False
    _pad(routes, lens, 0)
    return _precedes(routes, lens, 0, keys[0], best_routes, best_lens, 0, best_keys[0])


#: Header fields of a packed challenge table (:mod:`.packed`): slots, candidates, grid side,
#: objective, team-lookup length, scratch width, whether every slot may serve every candidate.
PACK_HEADER = 7


@kernel(_nrt=False)
def _keep_first_valid_ext(raw, raw_len, ext, allowed, all_allowed, n_cand, seen, lengths, ends, out_routes,
                          out_lens):
    """:func:`_keep_first_valid` into plan 0, pricing with ``ext`` (:mod:`.packed`:
    ``ext[c, a]`` is the distance to candidate ``c`` from candidate ``a``, or from slot
    ``r``'s start at ``a = n_cand + r``), so a route's first cell needs no branch; also
    leaves each route's end (as a column of ``ext``) in ``ends``."""
    n_slots = raw.shape[0]
    for c in range(n_cand):
        seen[c] = False
    n_kept = 0
    for r in range(n_slots):
        n, length, last = 0, 0, n_cand + r
        for k in range(raw_len[r]):
            c = raw[r, k]
            if 0 <= c < n_cand and not seen[c] and (all_allowed or allowed[r, c]):
                seen[c] = True
                out_routes[0, r, n] = c
                length += ext[c, last]
                last = c
                n += 1
        out_lens[0, r] = n
        lengths[r] = length
        ends[r] = last
        n_kept += n
    return n_kept


@kernel(_nrt=False)
def _append_bounded_ext(ext, allowed, all_allowed, n_cand, objective, seen, lengths, ends, out_routes, out_lens,
                        floors, bound):
    """:func:`_append_missing_steps_bounded` of plan 0 with the ``ext`` table and the route
    ends of :func:`_keep_first_valid_ext`: the same appends, ties and bound, and the same
    ``(key, complete)``. For one missing cell every slot's append cost is read from one
    row of ``ext``, instead of a branch and three dependent loads per slot."""
    n_slots = ends.shape[0]
    j_max, j_sum = _int_totals(lengths)
    rest = _missing_floors(seen, floors, n_cand)
    floor_key = _key_floor(j_max, j_sum, rest, n_slots, objective)
    if floor_key > bound:
        return float(floor_key), False
    for c in range(n_cand):
        if seen[c]:
            continue
        best_r, best_key, best_d = -1, 0, 0
        for r in range(n_slots):
            if not all_allowed and not allowed[r, c]:
                continue
            d = ext[c, ends[r]]
            new_len = lengths[r] + d
            key = _combine(j_max if j_max > new_len else new_len, j_sum + d, objective)
            if best_r < 0 or key < best_key or (key == best_key and d < best_d):
                best_r, best_key, best_d = r, key, d
        out_routes[0, best_r, out_lens[0, best_r]] = c
        out_lens[0, best_r] += 1
        ends[best_r] = c
        lengths[best_r] += best_d
        j_sum += best_d
        if lengths[best_r] > j_max:
            j_max = lengths[best_r]
        rest -= floors[c]
        floor_key = _key_floor(j_max, j_sum, rest, n_slots, objective)
        if floor_key > bound:
            return float(floor_key), False
    return float(_combine(j_max, j_sum, objective)), True


@kernel(_nrt=False)
def challenge_packed(genes, tables, best_routes, best_lens, best_keys, routes, lens, keys):
    """:func:`challenge_bounded_into` of a step-priced problem with a local best, its inputs
    and scratch rows packed in one int64 array (:func:`.packed.challenge_tables`).

    Why: a receiver makes ~150,000 of these calls per 16-robot, 100-target mission, and
    most of each was the call and the appends. Numba's call pays per argument (its type,
    and a runtime wrapper per array): ~2.6 us for the 17 of :func:`challenge_bounded_into`,
    ~1.6 us for these 8 (no-op functions, measured). It allocates nothing (the slices
    below are views), so it is compiled without reference counting. The appends read
    each slot's cost from one row of the packed distance table (see
    :func:`_append_bounded_ext`). The same decisions and rows as
    :func:`challenge_bounded_into` (tested).
    """
    n_slots, n_cand, grid_size, objective, n_lookup, width, all_allowed = (
        tables[0], tables[1], tables[2], tables[3], tables[4], tables[5], tables[6] != 0)
    n_from = n_cand + n_slots
    o = PACK_HEADER
    ext = tables[o:o + n_cand * n_from].reshape((n_cand, n_from))
    o += n_cand * n_from
    allowed = tables[o:o + n_slots * n_cand].reshape((n_slots, n_cand))
    o += n_slots * n_cand
    floors = tables[o:o + n_cand]
    o += n_cand
    slot_lookup = tables[o:o + n_lookup]
    o += n_lookup
    cell_lookup = tables[o:o + grid_size * grid_size]
    o += grid_size * grid_size
    raw = tables[o:o + n_slots * width].reshape((n_slots, width))
    o += n_slots * width
    raw_lens = tables[o:o + n_slots]
    o += n_slots
    seen = tables[o:o + n_cand]
    o += n_cand
    lengths = tables[o:o + n_slots]
    o += n_slots
    ends = tables[o:o + n_slots]
    for r in range(n_slots):
        raw_lens[r] = 0
    for row in range(genes.shape[0]):  # encode_genes of one plan
        owner = genes[row, 0]
        slot = slot_lookup[owner] if 0 <= owner < n_lookup else -1
        if slot >= 0:
            x, y = genes[row, 1], genes[row, 2]
            cell = cell_lookup[x * grid_size + y] if 0 <= x < grid_size and 0 <= y < grid_size else -1
            raw[slot, raw_lens[slot]] = cell
            raw_lens[slot] += 1
    n_kept = _keep_first_valid_ext(raw, raw_lens, ext, allowed, all_allowed, n_cand, seen, lengths, ends, routes,
                                   lens)
    if n_kept == n_cand:
        j_max, j_sum = _int_totals(lengths)
        keys[0] = float(_combine(j_max, j_sum, objective))
    else:
        keys[0], complete = _append_bounded_ext(ext, allowed, all_allowed, n_cand, objective, seen, lengths, ends,
                                                routes, lens, floors, best_keys[0])
        if not complete:
            return False
    _pad(routes, lens, 0)
    return _precedes(routes, lens, 0, keys[0], best_routes, best_lens, 0, best_keys[0])
