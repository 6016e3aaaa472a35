"""Ranking: the total order of plans, by key and then by signature.

Plans are ranked by ``(key, signature)``, the signature being the route lengths then the
cells in slot order, so no two different plans tie and every machine ranks alike
(docs/allocators_matching_evolutionary.md, "Encoding and fitness"). Here are the plain
comparison, the stable insertion sorts (all rows or some) and the packed signatures the
generation loop compares as integers.
"""

from __future__ import annotations

import numpy as np

from ....jit import kernel


@kernel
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


@kernel(inline="always")
def _precedes(routes_a, lens_a, i, key_a, routes_b, lens_b, j, key_b):
    """Plan ``i`` of ``routes_a`` ranks before plan ``j`` of ``routes_b``: lower key, then lower signature."""
    return key_a < key_b or (key_a == key_b and _signature_less(routes_a, lens_a, i, routes_b, lens_b, j))


@kernel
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


@kernel
def _bit_length(v):
    n = 0
    while v > 0:
        n += 1
        v >>= 1
    return n


@kernel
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


@kernel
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


@kernel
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


@kernel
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
