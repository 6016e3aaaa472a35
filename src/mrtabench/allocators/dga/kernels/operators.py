"""Variation operators: per-slot slice crossover and the five mutations, on raw plans.

Per slot, crossover takes a slice of parent A's route followed by parent B's route without
the sliced cells (or A's route as it is); mutation applies one operator drawn among those
that can change the child: move, swap, reinsert, reverse, drop invalid cells (Patel et al.
2020; docs/allocators_matching_evolutionary.md, "One update (25 generations)", Generation
and Mutation). Each reads a fixed block of the child's draws, whatever fires.
:func:`_crossover_keep` fuses the crossover with repair's first half for a child that is
not mutated.
"""

from __future__ import annotations

from ....jit import kernel
from .draws import _pick


_MOVE, _SWAP, _REINSERT, _REVERSE, _DROP_INVALID = 0, 1, 2, 3, 4


@kernel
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


@kernel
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


@kernel(inline="always")
def _pop_at(raw, raw_len, r, pos):
    cell = raw[r, pos]
    for k in range(pos, raw_len[r] - 1):
        raw[r, k] = raw[r, k + 1]
    raw_len[r] -= 1
    return cell


@kernel(inline="always")
def _insert_at(raw, raw_len, r, pos, cell):
    for k in range(raw_len[r], pos, -1):
        raw[r, k] = raw[r, k - 1]
    raw[r, pos] = cell
    raw_len[r] += 1


@kernel(inline="always")
def _nth_slot(raw_len, nth, min_len, skip):
    """The ``nth`` slot (0-based) with at least ``min_len`` cells, skipping slot ``skip``."""
    seen = 0
    for r in range(raw_len.shape[0]):
        if r != skip and raw_len[r] >= min_len:
            if seen == nth:
                return r
            seen += 1
    return -1


@kernel(inline="always")
def _count_slots(raw_len, min_len):
    n = 0
    for r in range(raw_len.shape[0]):
        if raw_len[r] >= min_len:
            n += 1
    return n


@kernel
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
