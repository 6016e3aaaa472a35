"""Repair: any raw plan turned into a valid one, in full or abandoned once it must lose.

A raw plan keeps the first valid copy of each candidate (on a slot that may serve it), then
each missing candidate is appended where it raises the key least (Patel et al. 2020;
docs/allocators_matching_evolutionary.md, "One update (25 generations)", Repair). Every
plan that enters a population is repaired, so this is the GA's inner loop. The bounded
form stops as soon as a lower bound on the final key (from :func:`append_floors`) exceeds
a given key: the receiver's challenge and the seed preparation use it to drop plans that
cannot be kept.
"""

from __future__ import annotations

import numpy as np

from ....jit import kernel
from .keys import _append_key, _combine, _int_totals, _time_totals


@kernel
def _keep_first_valid(raw, raw_len, start, dist, allowed, seen, lengths, out_routes, out_lens, row):
    """Repair's first half: keep the first valid copy of each cell of ``raw`` in plan ``row``
    of ``out_routes``/``out_lens``, with each route's length in ``lengths`` and which cells
    are kept in ``seen``; returns how many cells were kept."""
    n_slots, n_cand = raw.shape[0], dist.shape[0]
    for c in range(n_cand):
        seen[c] = False
    n_kept = 0
    for r in range(n_slots):  # keep the first valid copy of each cell; sum the route length on the way
        n, length, last = 0, 0, -1
        for k in range(raw_len[r]):
            c = raw[r, k]
            if 0 <= c < n_cand and not seen[c] and allowed[r, c]:
                seen[c] = True
                out_routes[row, r, n] = c
                length += start[r, c] if n == 0 else dist[last, c]
                last = c
                n += 1
        out_lens[row, r] = n
        lengths[r] = length
        n_kept += n
    return n_kept


@kernel(inline="always")
def _repair_into(raw, raw_len, start, dist, speed, allowed, timed, objective, seen, lengths, out_routes, out_lens,
                 row, pad=True):
    """:func:`.ops.repair` of one raw plan into plan ``row`` of ``out_routes``/``out_lens``; returns the key.

    With ``pad`` the unused tail of each route row is set to -1 (the search loop skips it
    and pads its final population once). The appends run in integers unless ``timed``
    (two loops rather than one with a branch per pair: this is the GA's inner loop).

    Reference counts: where inlined code passes arrays to calls inside branches (as this
    glue does), Numba leaves atomic reference-count updates that its pruning pass cannot
    remove, and so does a compiled function that passes its arrays on. Sampled with
    ``perf``, they were about a quarter of the GA kernel's samples. So the loops are small compiled
    functions that call nothing (:func:`_keep_first_valid`, the appends, :func:`_pad`),
    and :func:`evolve` writes this glue out in its own loop. The other callers repair a
    few plans per call and use it as it is.
    """
    n_kept = _keep_first_valid(raw, raw_len, start, dist, allowed, seen, lengths, out_routes, out_lens, row)
    if n_kept == dist.shape[0] and not timed:  # nothing to append (most GA children): the key as it is
        j_max, j_sum = _int_totals(lengths)
        key = float(_combine(j_max, j_sum, objective))
    elif timed:
        key = _append_missing_timed(start, dist, speed, allowed, objective, seen, lengths, out_routes, out_lens, row)
    else:
        key = float(_append_missing_steps(start, dist, allowed, objective, seen, lengths, out_routes, out_lens, row))
    if pad:
        _pad(out_routes, out_lens, row)
    return key


@kernel
def _append_missing_steps(start, dist, allowed, objective, seen, lengths, out_routes, out_lens, row):
    """Repair's appends in integer steps (homogeneous); returns the integer key."""
    n_slots, n_cand = out_lens.shape[1], dist.shape[0]
    j_max, j_sum = _int_totals(lengths)
    for c in range(n_cand):
        if seen[c]:
            continue
        best_r, best_key, best_d = -1, 0, 0
        for r in range(n_slots):
            if not allowed[r, c]:
                continue
            n = out_lens[row, r]
            d = start[r, c] if n == 0 else dist[out_routes[row, r, n - 1], c]
            new_len = lengths[r] + d
            key = _combine(j_max if j_max > new_len else new_len, j_sum + d, objective)
            if best_r < 0 or key < best_key or (key == best_key and d < best_d):
                best_r, best_key, best_d = r, key, d
        out_routes[row, best_r, out_lens[row, best_r]] = c
        out_lens[row, best_r] += 1
        lengths[best_r] += best_d
        j_sum += best_d
        if lengths[best_r] > j_max:
            j_max = lengths[best_r]
    return _combine(j_max, j_sum, objective)


@kernel
def _append_missing_timed(start, dist, speed, allowed, objective, seen, lengths, out_routes, out_lens, row):
    """Repair's appends priced in time (:func:`.ops.append_key`); returns the key."""
    n_slots, n_cand = out_lens.shape[1], dist.shape[0]
    t_max, t_sum = _time_totals(lengths, speed)
    for c in range(n_cand):
        if seen[c]:
            continue
        best_r, best_key, best_cost, best_d = -1, 0.0, 0.0, 0
        for r in range(n_slots):
            if not allowed[r, c]:
                continue
            n = out_lens[row, r]
            d = start[r, c] if n == 0 else dist[out_routes[row, r, n - 1], c]
            key, cost = _append_key(lengths[r], d, speed[r], 0, 0, t_max, t_sum, True, objective)
            if best_r < 0 or key < best_key or (key == best_key and cost < best_cost):
                best_r, best_key, best_cost, best_d = r, key, cost, d
        out_routes[row, best_r, out_lens[row, best_r]] = c
        out_lens[row, best_r] += 1
        lengths[best_r] += best_d
        t_max, t_sum = _time_totals(lengths, speed)
    return _combine(t_max, t_sum, objective)


@kernel
def _pad(routes, lens, row):
    """Set the unused tail of each route of plan ``row`` to -1."""
    for r in range(routes.shape[1]):
        for k in range(lens[row, r], routes.shape[2]):
            routes[row, r, k] = -1


@kernel
def repair_batch(raw, raw_lens, start, dist, speed, allowed, timed, objective):
    """Repair ``n`` raw plans; return ``(routes, lens, keys)``."""
    n_plans, n_slots, n_cand = raw.shape[0], raw.shape[1], dist.shape[0]
    routes = np.empty((n_plans, n_slots, n_cand), np.int64)
    lens = np.empty((n_plans, n_slots), np.int64)
    keys = np.empty(n_plans, np.float64)
    seen = np.zeros(n_cand, np.bool_)
    lengths = np.zeros(n_slots, np.int64)
    for i in range(n_plans):
        keys[i] = _repair_into(raw[i], raw_lens[i], start, dist, speed, allowed, timed, objective, seen, lengths,
                               routes, lens, i)
    return routes, lens, keys


@kernel
def append_floors(start, dist):
    """:func:`.ops.append_floors`: per candidate, the least start distance and the least
    distance from another candidate (:attr:`.ops.GaProblem.append_floors`)."""
    n_slots, n_cand = start.shape[0], dist.shape[0]
    floors = np.full(n_cand, np.iinfo(np.int64).max, np.int64)
    for r in range(n_slots):
        for c in range(n_cand):
            floors[c] = min(floors[c], start[r, c])
    for a in range(n_cand):
        for c in range(n_cand):
            if a != c:
                floors[c] = min(floors[c], dist[a, c])
    return floors


@kernel(inline="always")
def _key_floor(j_max, j_sum, rest, n_slots, objective):
    """A lower bound on the key repair ends with, from its running ``(J_max, J_sum)`` and
    ``rest``, the summed append floors of the cells still missing.

    The final ``J_sum`` is at least ``j_sum + rest`` (each append costs at least its floor);
    the final ``J_max`` at least the running one (it never decreases) and at least the
    final mean route length, so at least ``ceil((j_sum + rest) / n_slots)``. The key grows
    with both.
    """
    total = j_sum + rest
    mean_up = -((-total) // n_slots)
    return _combine(j_max if j_max > mean_up else mean_up, total, objective)


@kernel(inline="always")
def _missing_floors(seen, floors, n_cand):
    """The summed append floors of the candidates not in ``seen`` (what the bounded repairs
    must still pay at least)."""
    rest = 0
    for c in range(n_cand):
        if not seen[c]:
            rest += floors[c]
    return rest


@kernel
def _append_missing_steps_bounded(start, dist, allowed, objective, seen, lengths, out_routes, out_lens, row,
                                  floors, bound):
    """:func:`_append_missing_steps`, abandoned as soon as the key must exceed ``bound``.

    Returns ``(key, complete)``: the key and True when every missing cell was appended
    (the plan in ``row`` is then exactly :func:`_append_missing_steps`'s), else
    ``(a lower bound above bound, False)`` with the row left half-repaired.
    """
    n_slots, n_cand = out_lens.shape[1], dist.shape[0]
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
            if not allowed[r, c]:
                continue
            n = out_lens[row, r]
            d = start[r, c] if n == 0 else dist[out_routes[row, r, n - 1], c]
            new_len = lengths[r] + d
            key = _combine(j_max if j_max > new_len else new_len, j_sum + d, objective)
            if best_r < 0 or key < best_key or (key == best_key and d < best_d):
                best_r, best_key, best_d = r, key, d
        out_routes[row, best_r, out_lens[row, best_r]] = c
        out_lens[row, best_r] += 1
        lengths[best_r] += best_d
        j_sum += best_d
        if lengths[best_r] > j_max:
            j_max = lengths[best_r]
        rest -= floors[c]
        floor_key = _key_floor(j_max, j_sum, rest, n_slots, objective)
        if floor_key > bound:
            return float(floor_key), False
    return float(_combine(j_max, j_sum, objective)), True


@kernel
def _repair_bounded_into(raw, raw_len, start, dist, allowed, objective, seen, lengths, out_routes, out_lens, row,
                         floors, bound):
    """:func:`_repair_into` of a step-priced plan, abandoned once its key must exceed ``bound``
    (:func:`_append_missing_steps_bounded`); returns ``(key, complete)``, the row padded
    when complete."""
    n_kept = _keep_first_valid(raw, raw_len, start, dist, allowed, seen, lengths, out_routes, out_lens, row)
    if n_kept == dist.shape[0]:
        j_max, j_sum = _int_totals(lengths)
        key, complete = float(_combine(j_max, j_sum, objective)), True
    else:
        key, complete = _append_missing_steps_bounded(start, dist, allowed, objective, seen, lengths, out_routes,
                                                      out_lens, row, floors, bound)
    if complete:
        _pad(out_routes, out_lens, row)
    return key, complete
