"""Numba fast path of DGA's GA operators: the same computation as :mod:`.ops` on arrays.

A population is three arrays: ``routes[n, R, C]`` (candidate indices, padded with -1),
``lens[n, R]`` and ``keys[n]`` (the fitness key, ``float64``; exact integers unless the
problem is timed). A problem is ``(start, dist, speed, allowed, timed, objective)``
(:class:`.ops.GaProblem`): in a timed problem slot ``r``'s route of ``L`` steps costs
``L / speed[r]``; ``allowed[r, c]`` says whether slot ``r`` may serve candidate ``c``. Raw (unrepaired) plans use
``raw[n, R, W]`` with ``raw_lens[n, R]``. Every kernel mirrors a reference function
line for line (same loops, same tie-breaks, same draws), so for the same inputs and the
same uniform draws the results are identical; the equivalence tests check it. The
whole generational loop runs in one compiled call with preallocated buffers (no copies
of Python objects in the inner loop). Compiled functions are cached on disk
(``cache=True``), so only the very first import on a machine pays compilation.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .ops import KEY_SCALE, MINMAX, MUTATION_DRAWS

_MOVE, _SWAP, _REINSERT, _REVERSE, _DROP_INVALID = 0, 1, 2, 3, 4


@njit(cache=True, inline="always")
def _pick(u, n):
    k = int(u * n)
    return n - 1 if k >= n else k


@njit(cache=True, inline="always")
def _combine(j_max, j_sum, objective):
    if objective == MINMAX:
        return KEY_SCALE * j_max + j_sum
    return KEY_SCALE * j_sum + j_max


@njit(cache=True, inline="always")
def _route_length(route, n, start_row, dist):
    if n == 0:
        return 0
    total = start_row[route[0]]
    for k in range(n - 1):
        total += dist[route[k], route[k + 1]]
    return total


@njit(cache=True, inline="always")
def _int_totals(lengths):
    """``(J_max, J_sum)`` of integer route lengths (the homogeneous :func:`.ops.totals`)."""
    j_max, j_sum = 0, 0
    for r in range(lengths.shape[0]):
        j_sum += lengths[r]
        if lengths[r] > j_max:
            j_max = lengths[r]
    return j_max, j_sum


@njit(cache=True, inline="always")
def _time_totals(lengths, speed):
    """``(J_max, J_sum)`` of route times ``lengths[r] / speed[r]`` (the timed :func:`.ops.totals`)."""
    t_max, t_sum = 0.0, 0.0
    for r in range(lengths.shape[0]):
        t = lengths[r] / speed[r]
        t_sum += t
        if t > t_max:
            t_max = t
    return t_max, t_sum


@njit(cache=True, inline="always")
def _append_key(length, d, v, j_max, j_sum, t_max, t_sum, timed, objective):
    """:func:`.ops.append_key`: ``(key, append cost)`` of a cell ``d`` steps past a route of ``length``."""
    if timed:
        new_time = (length + d) / v
        return _combine(t_max if t_max > new_time else new_time, t_sum - length / v + new_time, objective), d / v
    new_len = length + d
    return float(_combine(j_max if j_max > new_len else new_len, j_sum + d, objective)), float(d)


@njit(cache=True)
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


@njit(cache=True, inline="always")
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _pad(routes, lens, row):
    """Set the unused tail of each route of plan ``row`` to -1."""
    for r in range(routes.shape[1]):
        for k in range(lens[row, r], routes.shape[2]):
            routes[row, r, k] = -1


@njit(cache=True)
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


@njit(cache=True)
def _nn_order(route, n, keep, start_row, dist):
    """:func:`.ops.nearest_neighbour_order` in place (selection of the nearest, ties lower index)."""
    for k in range(keep, n):
        best_m, best_c, best_d = -1, -1, 0
        for m in range(k, n):
            c = route[m]
            d = start_row[c] if k == 0 else dist[route[k - 1], c]
            if best_m < 0 or d < best_d or (d == best_d and c < best_c):
                best_m, best_c, best_d = m, c, d
        route[best_m] = route[k]
        route[k] = best_c


@njit(cache=True)
def greedy_seed(start, dist, speed, allowed, timed, objective, own_slot, forced):
    """:func:`.ops.greedy_seed`; returns ``(routes[1], lens[1], keys[1])``."""
    n_slots, n_cand = start.shape[0], dist.shape[0]
    routes = np.full((1, n_slots, n_cand), -1, np.int64)
    lens = np.zeros((1, n_slots), np.int64)
    taken = np.zeros(n_cand, np.bool_)
    own = routes[0, own_slot]
    for c in forced:
        if 0 <= c < n_cand and not taken[c] and allowed[own_slot, c]:
            taken[c] = True
            own[lens[0, own_slot]] = c
            lens[0, own_slot] += 1
    kept = lens[0, own_slot]
    lengths = np.zeros(n_slots, np.int64)
    for r in range(n_slots):
        lengths[r] = _route_length(routes[0, r], lens[0, r], start[r], dist)
    j_max, j_sum = _int_totals(lengths)
    t_max, t_sum = 0.0, 0.0
    if timed:
        t_max, t_sum = _time_totals(lengths, speed)
    for _ in range(n_cand - kept):
        best_key, best_cost, best_d, best_c, best_r = 0.0, 0.0, 0, -1, -1
        for c in range(n_cand):
            if taken[c]:
                continue
            for r in range(n_slots):
                if not allowed[r, c]:
                    continue
                n = lens[0, r]
                d = start[r, c] if n == 0 else dist[routes[0, r, n - 1], c]
                key, cost = _append_key(lengths[r], d, speed[r], j_max, j_sum, t_max, t_sum, timed, objective)
                if best_c < 0 or key < best_key or (key == best_key and cost < best_cost):
                    best_key, best_cost, best_d, best_c, best_r = key, cost, d, c, r
        taken[best_c] = True
        routes[0, best_r, lens[0, best_r]] = best_c
        lens[0, best_r] += 1
        lengths[best_r] += best_d
        j_sum += best_d
        if lengths[best_r] > j_max:
            j_max = lengths[best_r]
        if timed:
            t_max, t_sum = _time_totals(lengths, speed)
    for r in range(n_slots):
        _nn_order(routes[0, r], lens[0, r], kept if r == own_slot else 0, start[r], dist)
    keys = np.empty(1, np.float64)
    keys[0] = _plan_key(routes[0], lens[0], start, dist, speed, timed, objective)
    return routes, lens, keys


@njit(cache=True, inline="always")
def _nearest_untaken(end, r, start, dist, allowed, taken):
    """Slot ``r``'s cheapest append among the untaken candidates it may serve, ``(c, d)``:
    ``d`` steps from its route's last cell ``end`` (-1: an empty route, from its start),
    the lowest index on equal steps; ``(-1, 0)`` when there is none."""
    best_c, best_d = -1, 0
    for c in range(dist.shape[0]):
        if taken[c] or not allowed[r, c]:
            continue
        d = start[r, c] if end < 0 else dist[end, c]
        if best_c < 0 or d < best_d:
            best_c, best_d = c, d
    return best_c, best_d


@njit(cache=True)
def greedy_seed_by_slot(start, dist, speed, allowed, timed, objective, own_slot, forced):
    """:func:`greedy_seed`, pricing each slot's nearest candidate per step instead of every
    (candidate, slot) pair.

    In step units a pair's key and cost grow strictly with its append distance ``d`` for a
    fixed slot (the key is ``KEY_SCALE * max(J_max, L_r + d) + J_sum + d`` or the MinSum
    form, both increasing in ``d``), so each slot's best pair is its nearest untaken
    candidate (lowest index on equal ``d``) and the greedy step's pick, the least ``(key,
    cost, candidate, slot)`` over all pairs, is the least over the slots' nearest pairs.
    A step changes only the chosen slot's route end and takes one candidate, so only that
    slot and the slots whose nearest it was are searched again. At 16 slots and 100
    candidates the seed took ~0.8 ms, two per update. Timed problems keep
    :func:`greedy_seed` (their keys are floats, where the strict growth is not guaranteed).
    """
    if timed:
        return greedy_seed(start, dist, speed, allowed, timed, objective, own_slot, forced)
    n_slots, n_cand = start.shape[0], dist.shape[0]
    routes = np.full((1, n_slots, n_cand), -1, np.int64)
    lens = np.zeros((1, n_slots), np.int64)
    taken = np.zeros(n_cand, np.bool_)
    own = routes[0, own_slot]
    for c in forced:
        if 0 <= c < n_cand and not taken[c] and allowed[own_slot, c]:
            taken[c] = True
            own[lens[0, own_slot]] = c
            lens[0, own_slot] += 1
    kept = lens[0, own_slot]
    lengths = np.zeros(n_slots, np.int64)
    for r in range(n_slots):
        lengths[r] = _route_length(routes[0, r], lens[0, r], start[r], dist)
    j_max, j_sum = _int_totals(lengths)
    near_c = np.empty(n_slots, np.int64)
    near_d = np.empty(n_slots, np.int64)
    for r in range(n_slots):
        end = routes[0, r, lens[0, r] - 1] if lens[0, r] else -1
        near_c[r], near_d[r] = _nearest_untaken(end, r, start, dist, allowed, taken)
    for _ in range(n_cand - kept):
        best_r, best_key, best_d, best_c = -1, 0, 0, -1
        for r in range(n_slots):
            c = near_c[r]
            if c < 0:
                continue
            d = near_d[r]
            new_len = lengths[r] + d
            key = _combine(j_max if j_max > new_len else new_len, j_sum + d, objective)
            if best_r < 0 or key < best_key or (key == best_key and (d < best_d or (d == best_d and c < best_c))):
                best_r, best_key, best_d, best_c = r, key, d, c
        taken[best_c] = True
        routes[0, best_r, lens[0, best_r]] = best_c
        lens[0, best_r] += 1
        lengths[best_r] += best_d
        j_sum += best_d
        if lengths[best_r] > j_max:
            j_max = lengths[best_r]
        for r in range(n_slots):
            if r == best_r or near_c[r] == best_c:
                end = routes[0, r, lens[0, r] - 1] if lens[0, r] else -1
                near_c[r], near_d[r] = _nearest_untaken(end, r, start, dist, allowed, taken)
    for r in range(n_slots):
        _nn_order(routes[0, r], lens[0, r], kept if r == own_slot else 0, start[r], dist)
    keys = np.empty(1, np.float64)
    keys[0] = _plan_key(routes[0], lens[0], start, dist, speed, timed, objective)
    return routes, lens, keys


@njit(cache=True)
def _plan_key(routes, lens, start, dist, speed, timed, objective):
    lengths = np.empty(routes.shape[0], np.int64)
    for r in range(routes.shape[0]):
        lengths[r] = _route_length(routes[r], lens[r], start[r], dist)
    if timed:
        t_max, t_sum = _time_totals(lengths, speed)
        return _combine(t_max, t_sum, objective)
    j_max, j_sum = _int_totals(lengths)
    return float(_combine(j_max, j_sum, objective))


@njit(cache=True)
def random_seeds(start, dist, speed, allowed, timed, objective, n_seeds, draws):
    """``n_seeds`` × :func:`.ops.random_repaired_seed`, seed ``i`` using ``draws[i*C:]``.

    The balanced cut is repaired like every plan entering the population; without
    capability tags that changes nothing (a permutation has no duplicate or invalid cell).
    """
    n_slots, n_cand = start.shape[0], dist.shape[0]
    routes = np.full((n_seeds, n_slots, n_cand), -1, np.int64)
    lens = np.zeros((n_seeds, n_slots), np.int64)
    keys = np.empty(n_seeds, np.float64)
    perm = np.empty(n_cand, np.int64)
    raw = np.empty((n_slots, max(1, n_cand)), np.int64)
    raw_len = np.empty(n_slots, np.int64)
    seen = np.zeros(n_cand, np.bool_)
    lengths = np.zeros(n_slots, np.int64)
    base, extra = n_cand // n_slots, n_cand % n_slots
    for s in range(n_seeds):
        for c in range(n_cand):
            perm[c] = c
        offset = s * n_cand
        step = 0
        for i in range(n_cand - 1, 0, -1):
            j = _pick(draws[offset + step], i + 1)
            perm[i], perm[j] = perm[j], perm[i]
            step += 1
        pos = 0
        for r in range(n_slots):
            size = base + (1 if r < extra else 0)
            for k in range(size):
                raw[r, k] = perm[pos + k]
            raw_len[r] = size
            pos += size
        keys[s] = _repair_into(raw, raw_len, start, dist, speed, allowed, timed, objective, seen, lengths,
                               routes, lens, s)
    return routes, lens, keys


@njit(cache=True)
def _signature_less(routes_a, lens_a, i, routes_b, lens_b, j):
    """Plan ``i`` of ``routes_a`` has a lower signature than plan ``j`` of ``routes_b``
    (:func:`.ops.signature`: route lengths first, then the cells in slot order). Plans
    are addressed by index, so no array view is made per comparison. Not inlined: called in
    :func:`rank_order`'s loop condition, an inlined copy kept reference-count updates
    there (see :func:`_repair_into`)."""
    n_slots = lens_a.shape[1]
    for r in range(n_slots):
        if lens_a[i, r] != lens_b[j, r]:
            return lens_a[i, r] < lens_b[j, r]
    for r in range(n_slots):
        for k in range(lens_a[i, r]):
            if routes_a[i, r, k] != routes_b[j, r, k]:
                return routes_a[i, r, k] < routes_b[j, r, k]
    return False


@njit(cache=True, inline="always")
def _precedes(routes_a, lens_a, i, key_a, routes_b, lens_b, j, key_b):
    """Plan ``i`` of ``routes_a`` ranks before plan ``j`` of ``routes_b``: lower key, then lower signature."""
    return key_a < key_b or (key_a == key_b and _signature_less(routes_a, lens_a, i, routes_b, lens_b, j))


@njit(cache=True)
def rank_order(routes, lens, keys):
    """Stable insertion sort of the plan indices by ``(key, signature)``.

    Ranks seeds (:func:`prepare`) and populations (the fast backend's ``rank``); the
    generation loop uses :func:`rank_order_packed`, the same order (tested). The order
    is :func:`_precedes`'s, written out here: the key first and the signature only on
    equal keys, by index into the population arrays (no per-comparison array views);
    this halved the time of a generation's ranking when the loop used it, and calling
    :func:`_precedes` itself measured twice as slow.
    """
    n = keys.shape[0]
    order = np.arange(n)
    for a in range(1, n):
        item = order[a]
        key = keys[item]
        b = a - 1
        while b >= 0 and (key < keys[order[b]] or (key == keys[order[b]] and
                                                  _signature_less(routes, lens, item, routes, lens, order[b]))):
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = item
    return order


@njit(cache=True)
def _bit_length(v):
    n = 0
    while v > 0:
        n += 1
        v >>= 1
    return n


@njit(cache=True)
def signature_layout(n_slots, n_cand):
    """``(length bits, cell bits, packed fields, complete)`` of :func:`pack_signature`.

    A complete plan's signature is ``n_slots`` route lengths (each ``0..n_cand``) then its
    ``n_cand`` cells in slot order (each ``0..n_cand-1``); the leading fields that fit in
    63 bits are packed, and ``complete`` says whether that is all of them (10 candidates
    and 4 slots take 56 bits).
    """
    b_len, b_cell = max(1, _bit_length(n_cand)), max(1, _bit_length(n_cand - 1))
    fields, bits = 0, 0
    for f in range(n_slots + n_cand):
        width = b_len if f < n_slots else b_cell
        if bits + width > 63:
            break
        bits += width
        fields += 1
    return b_len, b_cell, fields, fields == n_slots + n_cand


@njit(cache=True)
def pack_signature(routes, lens, i, b_len, b_cell, fields):
    """The first ``fields`` fields of plan ``i``'s signature (:func:`_signature_less`'s order:
    route lengths, then the cells in slot order) as an int64 whose numeric order is their
    lexicographic order. A plan with fewer cells is padded with zero fields so every
    plan's lengths sit at the same bits (plans with equal lengths have equally many cells)."""
    n_slots = lens.shape[1]
    v, f = 0, 0
    for r in range(n_slots):
        if f == fields:
            return v
        v = (v << b_len) | lens[i, r]
        f += 1
    for r in range(n_slots):
        for k in range(lens[i, r]):
            if f == fields:
                return v
            v = (v << b_cell) | routes[i, r, k]
            f += 1
    while f < fields:
        v <<= b_cell
        f += 1
    return v


@njit(cache=True)
def rank_order_packed(routes, lens, keys, sigs, complete):
    """:func:`rank_order` with each plan's packed signature (:func:`pack_signature`) in
    ``sigs``: equal keys compare the packed values, and only equal packed values of an
    incomplete packing compare the plans themselves. The same stable order: in a
    converged population a third of the plans share a key with another (9 distinct keys
    among 30 plans, on average, in captured nominal updates), so most insertion steps
    compared signatures, each a call walking both plans."""
    n = keys.shape[0]
    order = np.arange(n)
    for a in range(1, n):
        item = order[a]
        key, sig = keys[item], sigs[item]
        b = a - 1
        while b >= 0:
            other = order[b]
            if key < keys[other]:
                pass
            elif key > keys[other] or sig > sigs[other]:
                break
            elif sig == sigs[other] and (complete or not _signature_less(routes, lens, item, routes, lens, other)):
                break
            order[b + 1] = other
            b -= 1
        order[b + 1] = item
    return order


@njit(cache=True)
def _crossover(routes, lens, a, b, draws, base, p_cross, raw, raw_len, mark):
    """:func:`.ops.crossover` of plans ``a`` and ``b`` of ``routes``/``lens`` into ``raw``/``raw_len``."""
    for r in range(routes.shape[1]):
        la = lens[a, r]
        if draws[base + 3 * r] < p_cross:
            i, j = _pick(draws[base + 3 * r + 1], la + 1), _pick(draws[base + 3 * r + 2], la + 1)
            lo, hi = (i, j) if i <= j else (j, i)
            n = 0
            for k in range(lo, hi):
                c = routes[a, r, k]
                raw[r, n] = c
                mark[c] = True
                n += 1
            for k in range(lens[b, r]):
                c = routes[b, r, k]
                if not mark[c]:
                    raw[r, n] = c
                    n += 1
            for k in range(lo, hi):
                mark[routes[a, r, k]] = False
            raw_len[r] = n
        else:
            for k in range(la):
                raw[r, k] = routes[a, r, k]
            raw_len[r] = la


@njit(cache=True)
def _crossover_keep(routes, lens, a, b, draws, base, p_cross, start, dist, allowed, seen, lengths, out_routes,
                    out_lens, row):
    """:func:`_crossover` then :func:`_keep_first_valid` in one pass, for a child that is not
    mutated (seven in ten): the crossover's cells go straight into plan ``row`` of
    ``out_routes`` when they pass repair's first half; returns how many cells were kept.

    The same plan and lengths as the two steps, because both parents are valid plans (each
    cell a candidate its slot may serve, no cell twice): a cell of parent B inside A's
    slice was either kept from the slice or kept in an earlier slot, so ``seen`` alone
    skips it where the crossover's slice mark did. Not writing and re-reading the raw
    child: ~5 % of the kernel at 4 x 10 and at 16 x 100 (captured calls, in one process).
    Tested through the kernel's equality with the reference operators and the captured calls.
    """
    n_slots, n_cand = routes.shape[1], dist.shape[0]
    for c in range(n_cand):
        seen[c] = False
    n_kept = 0
    for r in range(n_slots):
        n, length, last = 0, 0, -1
        la = lens[a, r]
        lo, hi, from_b = 0, la, False
        if draws[base + 3 * r] < p_cross:
            i, j = _pick(draws[base + 3 * r + 1], la + 1), _pick(draws[base + 3 * r + 2], la + 1)
            lo, hi = (i, j) if i <= j else (j, i)
            from_b = True
        for k in range(lo, hi):
            c = routes[a, r, k]
            if not seen[c] and allowed[r, c]:
                seen[c] = True
                out_routes[row, r, n] = c
                length += start[r, c] if n == 0 else dist[last, c]
                last = c
                n += 1
        if from_b:
            for k in range(lens[b, r]):
                c = routes[b, r, k]
                if not seen[c] and allowed[r, c]:
                    seen[c] = True
                    out_routes[row, r, n] = c
                    length += start[r, c] if n == 0 else dist[last, c]
                    last = c
                    n += 1
        out_lens[row, r] = n
        lengths[r] = length
        n_kept += n
    return n_kept


@njit(cache=True, inline="always")
def _pop_at(raw, raw_len, r, pos):
    cell = raw[r, pos]
    for k in range(pos, raw_len[r] - 1):
        raw[r, k] = raw[r, k + 1]
    raw_len[r] -= 1
    return cell


@njit(cache=True, inline="always")
def _insert_at(raw, raw_len, r, pos, cell):
    for k in range(raw_len[r], pos, -1):
        raw[r, k] = raw[r, k - 1]
    raw[r, pos] = cell
    raw_len[r] += 1


@njit(cache=True, inline="always")
def _nth_slot(raw_len, nth, min_len, skip):
    """The ``nth`` slot (0-based) with at least ``min_len`` cells, skipping slot ``skip``."""
    seen = 0
    for r in range(raw_len.shape[0]):
        if r != skip and raw_len[r] >= min_len:
            if seen == nth:
                return r
            seen += 1
    return -1


@njit(cache=True, inline="always")
def _count_slots(raw_len, min_len):
    n = 0
    for r in range(raw_len.shape[0]):
        if raw_len[r] >= min_len:
            n += 1
    return n


@njit(cache=True)
def _mutate(raw, raw_len, draws, base, p_mut, n_cand):
    """:func:`.ops.mutate` on ``raw``/``raw_len`` (draws ``base .. base+5``).

    Not inlined, and :func:`evolve` tests the mutation draw before calling it: its
    branches pass arrays on, so each call pays reference-count updates (see
    :func:`_repair_into`), and seven children in ten do not mutate."""
    if draws[base] >= p_mut:
        return
    n_slots = raw_len.shape[0]
    n_nonempty = _count_slots(raw_len, 1)
    n_long = _count_slots(raw_len, 2)
    has_invalid = False
    for r in range(n_slots):
        for k in range(raw_len[r]):
            if not 0 <= raw[r, k] < n_cand:
                has_invalid = True
    can_move, can_swap, can_long = n_slots >= 2 and n_nonempty > 0, n_nonempty >= 2, n_long > 0
    n_ops = int(can_move) + int(can_swap) + 2 * int(can_long) + int(has_invalid)
    if n_ops == 0:
        return
    k = _pick(draws[base + 1], n_ops)  # the k-th applicable operator, in operator order
    op = _DROP_INVALID
    if can_move:
        if k == 0:
            op = _MOVE
        k -= 1
    if op == _DROP_INVALID and can_swap:
        if k == 0:
            op = _SWAP
        k -= 1
    if op == _DROP_INVALID and can_long:
        if k == 0:
            op = _REINSERT
        elif k == 1:
            op = _REVERSE
    u2, u3, u4, u5 = draws[base + 2], draws[base + 3], draws[base + 4], draws[base + 5]
    if op == _MOVE:
        src = _nth_slot(raw_len, _pick(u2, n_nonempty), 1, -1)
        cell = _pop_at(raw, raw_len, src, _pick(u3, raw_len[src]))
        k = _pick(u4, n_slots - 1)
        dst = k if k < src else k + 1
        _insert_at(raw, raw_len, dst, _pick(u5, raw_len[dst] + 1), cell)
    elif op == _SWAP:
        a = _nth_slot(raw_len, _pick(u2, n_nonempty), 1, -1)
        b = _nth_slot(raw_len, _pick(u4, n_nonempty - 1), 1, a)
        pa, pb = _pick(u3, raw_len[a]), _pick(u5, raw_len[b])
        raw[a, pa], raw[b, pb] = raw[b, pb], raw[a, pa]
    elif op == _REINSERT or op == _REVERSE:
        r = _nth_slot(raw_len, _pick(u2, n_long), 2, -1)
        n = raw_len[r]
        i, j = _pick(u3, n), _pick(u4, n - 1)
        if j >= i:
            j += 1
        if op == _REINSERT:
            cell = _pop_at(raw, raw_len, r, i)
            _insert_at(raw, raw_len, r, j, cell)
        else:
            lo, hi = (i, j) if i <= j else (j, i)
            while lo < hi:
                raw[r, lo], raw[r, hi] = raw[r, hi], raw[r, lo]
                lo += 1
                hi -= 1
    else:
        for r in range(n_slots):
            n = 0
            for k in range(raw_len[r]):
                c = raw[r, k]
                if 0 <= c < n_cand:
                    raw[r, n] = c
                    n += 1
            raw_len[r] = n


@njit(cache=True)
def evolve(routes, lens, keys, start, dist, speed, allowed, timed, objective, generations, elites, tournament,
           p_cross, p_mut, draws):
    """:func:`.ops.evolve` on arrays; returns the final ranked ``(routes, lens, keys)``.

    Two population buffers alternate; each generation is ranked by an index order, so
    plans are never copied except the elites.
    """
    n_pop, n_slots, n_cand = routes.shape[0], routes.shape[1], routes.shape[2]
    n_elite = min(elites, n_pop)
    cur_r, cur_l, cur_k = routes.copy(), lens.copy(), keys.copy()
    b_len, b_cell, fields, complete = signature_layout(n_slots, dist.shape[0])
    cur_s = np.empty(n_pop, np.int64)
    for i in range(n_pop):
        cur_s[i] = pack_signature(cur_r, cur_l, i, b_len, b_cell, fields)
    order = rank_order_packed(cur_r, cur_l, cur_k, cur_s, complete)
    nxt_r, nxt_l, nxt_k = np.empty_like(cur_r), np.empty_like(cur_l), np.empty_like(cur_k)
    nxt_s = np.empty_like(cur_s)
    raw = np.empty((n_slots, 2 * n_cand + 1), np.int64)
    raw_len = np.empty(n_slots, np.int64)
    mark = np.zeros(n_cand, np.bool_)
    seen = np.zeros(n_cand, np.bool_)
    lengths = np.zeros(n_slots, np.int64)
    stride = 2 * tournament + 3 * n_slots + MUTATION_DRAWS
    pos = 0
    for _ in range(generations):
        for e in range(n_elite):
            k = order[e]
            for r in range(n_slots):
                nxt_l[e, r] = cur_l[k, r]
                for m in range(cur_l[k, r]):
                    nxt_r[e, r, m] = cur_r[k, r, m]
            nxt_k[e] = cur_k[k]
            nxt_s[e] = cur_s[k]
        for child in range(n_elite, n_pop):
            a, b = n_pop, n_pop
            for k in range(tournament):
                a = min(a, _pick(draws[pos + k], n_pop))
                b = min(b, _pick(draws[pos + tournament + k], n_pop))
            a, b = order[a], order[b]
            base = pos + 2 * tournament
            if draws[base + 3 * n_slots] < p_mut:
                _crossover(cur_r, cur_l, a, b, draws, base, p_cross, raw, raw_len, mark)
                _mutate(raw, raw_len, draws, base + 3 * n_slots, p_mut, n_cand)
                n_kept = _keep_first_valid(raw, raw_len, start, dist, allowed, seen, lengths, nxt_r, nxt_l, child)
            else:
                n_kept = _crossover_keep(cur_r, cur_l, a, b, draws, base, p_cross, start, dist, allowed, seen,
                                         lengths, nxt_r, nxt_l, child)
            if n_kept == dist.shape[0] and not timed:  # as in _repair_into (the route width may be larger)
                j_max, j_sum = _int_totals(lengths)
                nxt_k[child] = float(_combine(j_max, j_sum, objective))
            elif timed:
                nxt_k[child] = _append_missing_timed(start, dist, speed, allowed, objective, seen, lengths, nxt_r,
                                                     nxt_l, child)
            else:
                nxt_k[child] = float(_append_missing_steps(start, dist, allowed, objective, seen, lengths, nxt_r,
                                                           nxt_l, child))
            nxt_s[child] = pack_signature(nxt_r, nxt_l, child, b_len, b_cell, fields)
            pos += stride
        order = rank_order_packed(nxt_r, nxt_l, nxt_k, nxt_s, complete)
        cur_r, nxt_r = nxt_r, cur_r
        cur_l, nxt_l = nxt_l, cur_l
        cur_k, nxt_k = nxt_k, cur_k
        cur_s, nxt_s = nxt_s, cur_s
    out_r, out_l, out_k = cur_r[order], cur_l[order], cur_k[order]
    for i in range(n_pop):
        _pad(out_r, out_l, i)
    return out_r, out_l, out_k


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True, inline="always")
def _copy_rows(out, out_lens, row, raw, raw_lens):
    for i in range(raw.shape[0]):
        for r in range(raw.shape[1]):
            out_lens[row + i, r] = raw_lens[i, r]
            for k in range(raw.shape[2]):
                out[row + i, r, k] = raw[i, r, k]
    return row + raw.shape[0]


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _same_plan(i, j, routes, lens, keys):
    if keys[i] != keys[j]:
        return False
    for r in range(lens.shape[1]):
        if lens[i, r] != lens[j, r]:
            return False
        for k in range(lens[i, r]):
            if routes[i, r, k] != routes[j, r, k]:
                return False
    return True


@njit(cache=True)
def prepare(raw, raw_lens, start, dist, speed, allowed, timed, objective, own_slot, forced, size):
    """:func:`.search.prepare_seeds`: repair seeds, add greedy plans, rank, dedupe, truncate."""
    n_raw, n_slots, n_cand = raw.shape[0], start.shape[0], dist.shape[0]
    n_all = n_raw + (2 if forced.shape[0] else 1)
    routes = np.empty((n_all, n_slots, n_cand), np.int64)
    lens = np.empty((n_all, n_slots), np.int64)
    keys = np.empty(n_all, np.float64)
    g_r, g_l, g_k = greedy_seed_by_slot(start, dist, speed, allowed, timed, objective, own_slot, forced[:0])
    routes[0], lens[0], keys[0] = g_r[0], g_l[0], g_k[0]
    first = 1
    if forced.shape[0]:
        g_r, g_l, g_k = greedy_seed_by_slot(start, dist, speed, allowed, timed, objective, own_slot, forced)
        routes[1], lens[1], keys[1] = g_r[0], g_l[0], g_k[0]
        first = 2
    seen = np.zeros(n_cand, np.bool_)
    lengths = np.zeros(n_slots, np.int64)
    for i in range(n_raw):
        keys[first + i] = _repair_into(raw[i], raw_lens[i], start, dist, speed, allowed, timed, objective, seen,
                                       lengths, routes, lens, first + i)
    order = rank_order(routes, lens, keys)
    keep = np.empty(n_all, np.int64)
    n_keep = 0
    for i in range(n_all):
        if n_keep == size:
            break
        if n_keep and _same_plan(order[i], keep[n_keep - 1], routes, lens, keys):
            continue
        keep[n_keep] = order[i]
        n_keep += 1
    keep = keep[:n_keep]
    return routes[keep], lens[keep], keys[keep]


@njit(cache=True)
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


@njit(cache=True)
def finish(routes, lens, keys, start, dist, speed, allowed, timed, objective, n_random, generations, elites,
           tournament, p_cross, p_mut, draws):
    """:func:`.search.finish_search`: fill with random balanced plans, then evolve."""
    n_cand = dist.shape[0]
    if n_random:
        s_r, s_l, s_k = random_seeds(start, dist, speed, allowed, timed, objective, n_random,
                                     draws[:n_random * n_cand])
        routes = np.concatenate((routes, s_r))
        lens = np.concatenate((lens, s_l))
        keys = np.concatenate((keys, s_k))
    return evolve(routes, lens, keys, start, dist, speed, allowed, timed, objective, generations, elites,
                  tournament, p_cross, p_mut, draws[n_random * n_cand:])


@njit(cache=True)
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


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def _missing_floors(seen, floors, n_cand):
    """The summed append floors of the candidates not in ``seen`` (what the bounded repairs
    must still pay at least)."""
    rest = 0
    for c in range(n_cand):
        if not seen[c]:
            rest += floors[c]
    return rest


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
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


@njit(cache=True, _nrt=False)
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


@njit(cache=True)
def rank_rows(routes, lens, keys, rows):
    """:func:`rank_order` of the plans in ``rows`` only (ascending row indices): the same
    stable insertion sort, so their order is the one they have in the ranking of all rows."""
    order = rows.copy()
    for a in range(1, order.shape[0]):
        item = order[a]
        key = keys[item]
        b = a - 1
        while b >= 0 and (key < keys[order[b]] or (key == keys[order[b]] and
                                                  _signature_less(routes, lens, item, routes, lens, order[b]))):
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = item
    return order


@njit(cache=True)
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


@njit(cache=True)
def prepare_batches(raw_a, lens_a, raw_b, lens_b, raw_c, lens_c, start, dist, speed, allowed, timed, objective,
                    floors, own_slot, forced, size):
    """:func:`prepare` of the three seed batches stacked (``a``, ``b``, ``c``, as
    :func:`stack_three` stacks them), without stacking them, and with the plans of batch
    ``a`` (the received pool) dropped once they cannot be kept.

    The greedy seeds and batches ``b`` and ``c`` (the local best, the previous population)
    are repaired first. When they hold ``size`` distinct plans, ``bound`` is the key of the
    ``size``-th in rank order, and a plan of batch ``a`` whose key must exceed it (the
    bound of :func:`challenge_bounded_into`, ``floors`` = :attr:`.ops.GaProblem.append_floors`)
    ranks after ``size`` distinct plans: the first ``size`` distinct plans of the ranking,
    all that is kept, are the same without it, so it is left out. Prefix plans repaired
    with ~80 appends on 16 slots were about half of this call at 16 x 100 (MinSum), and most
    lose. Timed problems repair every plan, as :func:`prepare`.
    """
    n_a, n_b, n_c = raw_a.shape[0], raw_b.shape[0], raw_c.shape[0]
    n_slots, n_cand = start.shape[0], dist.shape[0]
    first = 2 if forced.shape[0] else 1
    n_all = first + n_a + n_b + n_c
    routes = np.empty((n_all, n_slots, n_cand), np.int64)
    lens = np.empty((n_all, n_slots), np.int64)
    keys = np.empty(n_all, np.float64)
    g_r, g_l, g_k = greedy_seed_by_slot(start, dist, speed, allowed, timed, objective, own_slot, forced[:0])
    routes[0], lens[0], keys[0] = g_r[0], g_l[0], g_k[0]
    if forced.shape[0]:
        g_r, g_l, g_k = greedy_seed_by_slot(start, dist, speed, allowed, timed, objective, own_slot, forced)
        routes[1], lens[1], keys[1] = g_r[0], g_l[0], g_k[0]
    seen = np.zeros(n_cand, np.bool_)
    lengths = np.zeros(n_slots, np.int64)
    for j in range(n_b):
        row = first + n_a + j
        keys[row] = _repair_into(raw_b[j], lens_b[j], start, dist, speed, allowed, timed, objective, seen, lengths,
                                 routes, lens, row)
    for j in range(n_c):
        row = first + n_a + n_b + j
        keys[row] = _repair_into(raw_c[j], lens_c[j], start, dist, speed, allowed, timed, objective, seen, lengths,
                                 routes, lens, row)
    bounded, bound = False, 0.0
    if not timed and n_a:
        done = np.empty(n_all - n_a, np.int64)
        for i in range(first):
            done[i] = i
        for i in range(first, n_all - n_a):
            done[i] = i + n_a
        order = rank_rows(routes, lens, keys, done)
        n_distinct, last = 0, -1
        for i in range(order.shape[0]):
            if n_distinct and _same_plan(order[i], last, routes, lens, keys):
                continue
            last = order[i]
            n_distinct += 1
            if n_distinct == size:
                bounded, bound = True, keys[last]
                break
    included = np.ones(n_all, np.bool_)
    for j in range(n_a):
        row = first + j
        if bounded:
            key, complete = _repair_bounded_into(raw_a[j], lens_a[j], start, dist, allowed, objective, seen, lengths,
                                                 routes, lens, row, floors, bound)
            included[row] = complete
            keys[row] = key
        else:
            keys[row] = _repair_into(raw_a[j], lens_a[j], start, dist, speed, allowed, timed, objective, seen,
                                     lengths, routes, lens, row)
    n_included = 0
    for i in range(n_all):
        n_included += included[i]
    rows = np.empty(n_included, np.int64)
    k = 0
    for i in range(n_all):
        if included[i]:
            rows[k] = i
            k += 1
    order = rank_rows(routes, lens, keys, rows)
    keep = np.empty(n_included, np.int64)
    n_keep = 0
    for i in range(n_included):
        if n_keep == size:
            break
        if n_keep and _same_plan(order[i], keep[n_keep - 1], routes, lens, keys):
            continue
        keep[n_keep] = order[i]
        n_keep += 1
    keep = keep[:n_keep]
    return routes[keep], lens[keep], keys[keep]
