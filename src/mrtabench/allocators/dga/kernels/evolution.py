"""Evolution: the generational loop, and an update's random fill followed by it.

Each generation copies the elites and breeds every other child by tournament selection,
crossover, mutation and repair, then ranks the new population
(docs/allocators_matching_evolutionary.md, "One update (25 generations)"; Patel et al.
2020). The whole loop is one compiled call on preallocated, alternating buffers.
"""

from __future__ import annotations

import numpy as np

from ....jit import kernel
from ..ops import MUTATION_DRAWS
from .draws import _pick
from .keys import _combine, _int_totals
from .operators import _crossover, _crossover_keep, _mutate
from .ranking import pack_signature, rank_order_packed, signature_layout
from .repair import _append_missing_steps, _append_missing_timed, _keep_first_valid, _pad
from .seeding import random_seeds


@kernel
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


@kernel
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
