"""Brute-force enumeration: the readable reference the DP solvers are tested against.

Enumerates every assignment of targets to robots (``N^M``) and, per robot and target
subset, every visit order (``|S|!``). Independent of :mod:`.exact` by construction
(no subset DP, no partition DP), and only usable for tiny instances (``M <= 7``).
"""

from __future__ import annotations

import itertools

import numpy as np

#: Beyond this the enumeration takes seconds to minutes.
MAX_BRUTE_TARGETS = 8


def best_order(start_row, target_dist, subset: tuple[int, ...]) -> tuple[int, tuple[int, ...]]:
    """Shortest open path from a start over ``subset`` by trying every permutation."""
    if not subset:
        return 0, ()
    best = None
    for order in itertools.permutations(subset):
        length = int(start_row[order[0]]) + sum(int(target_dist[a, b]) for a, b in zip(order, order[1:]))
        if best is None or length < best[0]:
            best = (length, order)
    return best


def brute_force(start_dist, target_dist) -> dict[str, tuple[int, tuple[tuple[int, ...], ...]]]:
    """Optimal ``J_max`` and ``J_sum`` with one optimal allocation each.

    Returns:
        ``{"minmax": (J_max*, routes), "minsum": (J_sum*, routes)}`` with routes as
        target index orders per robot.

    Raises:
        ValueError: more than :data:`MAX_BRUTE_TARGETS` targets.
    """
    start_dist = np.asarray(start_dist)
    target_dist = np.asarray(target_dist)
    n, m = start_dist.shape
    if m > MAX_BRUTE_TARGETS:
        raise ValueError(f"brute force is limited to {MAX_BRUTE_TARGETS} targets, got {m}")
    memo: dict[tuple[int, tuple[int, ...]], tuple[int, tuple[int, ...]]] = {}
    best_max = best_sum = None
    for owners in itertools.product(range(n), repeat=m):
        lengths, routes = [], []
        for r in range(n):
            subset = tuple(t for t in range(m) if owners[t] == r)
            key = (r, subset)
            if key not in memo:
                memo[key] = best_order(start_dist[r], target_dist, subset)
            length, order = memo[key]
            lengths.append(length)
            routes.append(order)
        j_max, j_sum = max(lengths), sum(lengths)
        if best_max is None or j_max < best_max[0]:
            best_max = (j_max, tuple(routes))
        if best_sum is None or j_sum < best_sum[0]:
            best_sum = (j_sum, tuple(routes))
    return {"minmax": best_max, "minsum": best_sum}
