"""Exact optimal open-route allocations by dynamic programming over target subsets.

Two stages, both exact for any metric given as integer distance matrices:

1. **Open-path Held-Karp** (Held & Karp 1962, here without the return leg): for every
   robot ``r`` and target subset ``S``, ``dp[r, S, j]`` is the length of the shortest
   open path that leaves ``p_r^0``, visits exactly ``S`` and ends at target ``j``;
   ``cost[r, S] = min_j dp[r, S, j]`` (``cost[r, {}] = 0``: a robot may stay idle).
2. **Partition DP**: robots are added one at a time; ``F_k[S] = min over T subset of S``
   of ``F_{k-1}[S \\ T] (+ or max) cost[k, T]``, enumerating submasks (``3^M`` per
   robot). With ``+`` this is ``J_sum*``, with ``max`` it is ``J_max*`` (min-max
   convolution is exact because ``max`` is monotone in each argument).

Among the min-max optima the solver returns one of least total length (a second
partition DP with ``+`` over the costs capped at ``J_max*``), so the reference routes
do not contain gratuitous detours. Cost for ``N`` robots and ``M`` targets:
``O(N 2^M M^2 + N 3^M)`` time, ``O(N 2^M M)`` memory; nominal size (4 robots, 10
targets) takes about a millisecond once the kernels are compiled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

#: Larger than any route length; sums of a few INF stay far from int64 overflow.
INF = np.int64(1) << np.int64(40)
#: Above this many targets the exact DP gets slow (``3^M``) and memory-hungry (``2^M M``).
MAX_EXACT_TARGETS = 16


@numba.njit(cache=True)
def _open_path_table(start_dist, target_dist):
    n, m = start_dist.shape
    full = 1 << m
    dp = np.full((n, full, m), INF, np.int64)
    cost = np.zeros((n, full), np.int64)
    for r in range(n):
        for j in range(m):
            dp[r, 1 << j, j] = start_dist[r, j]
        for mask in range(1, full):
            best_end = INF
            for j in range(m):
                if not (mask >> j) & 1:
                    continue
                prev = mask ^ (1 << j)
                if prev != 0:
                    best = INF
                    for i in range(m):
                        if (prev >> i) & 1:
                            value = dp[r, prev, i] + target_dist[i, j]
                            if value < best:
                                best = value
                    dp[r, mask, j] = best
                if dp[r, mask, j] < best_end:
                    best_end = dp[r, mask, j]
            cost[r, mask] = best_end
    return dp, cost


@numba.njit(cache=True)
def _partition(cost, use_max):
    """Partition DP over robots; returns the optimum and the subset chosen per (robot, state)."""
    n, full = cost.shape
    best = cost[0].copy()
    choice = np.zeros((n, full), np.int64)
    for s in range(full):
        choice[0, s] = s
    for k in range(1, n):
        last = k == n - 1
        new = np.full(full, INF, np.int64)
        first_state = full - 1 if last else 0
        for s in range(first_state, full):
            best_value = INF
            best_t = 0
            t = s
            while True:
                a = best[s ^ t]
                b = cost[k, t]
                value = (a if a > b else b) if use_max else a + b
                if value < best_value:
                    best_value = value
                    best_t = t
                if t == 0:
                    break
                t = (t - 1) & s
            new[s] = best_value
            choice[k, s] = best_t
        best = new
    return best[full - 1], choice


@dataclass(frozen=True)
class ExactSolution:
    """One optimal allocation: per-robot target index orders and their open lengths."""

    routes: tuple[tuple[int, ...], ...]
    lengths: tuple[int, ...]

    @property
    def j_max(self) -> int:
        return max(self.lengths)

    @property
    def j_sum(self) -> int:
        return sum(self.lengths)


class OpenPathTable:
    """Held-Karp table for one instance, shared by both objectives.

    Args:
        start_dist: ``(N, M)`` integer distances robot start -> target.
        target_dist: ``(M, M)`` integer, symmetric or not, distances target -> target.

    Raises:
        ValueError: shapes disagree, negative distances, or more than
            :data:`MAX_EXACT_TARGETS` targets.
    """

    def __init__(self, start_dist, target_dist):
        start_dist = np.ascontiguousarray(start_dist, dtype=np.int64)
        target_dist = np.ascontiguousarray(target_dist, dtype=np.int64)
        if start_dist.ndim != 2 or start_dist.shape[0] < 1:
            raise ValueError("start distances must be an (N, M) matrix with N >= 1")
        m = start_dist.shape[1]
        if target_dist.shape != (m, m):
            raise ValueError(f"target distances must be ({m}, {m}), got {target_dist.shape}")
        if m > MAX_EXACT_TARGETS:
            raise ValueError(f"exact DP supports at most {MAX_EXACT_TARGETS} targets, got {m}")
        if (start_dist < 0).any() or (target_dist < 0).any():
            raise ValueError("distances must be non-negative")
        self.start_dist = start_dist
        self.target_dist = target_dist
        self.n_robots, self.n_targets = start_dist.shape
        self.dp, self.cost = _open_path_table(start_dist, target_dist)

    def solve(self, objective: str) -> ExactSolution:
        """Exact optimum for ``objective`` (``"minmax"`` or ``"minsum"``)."""
        if objective == "minsum":
            _, choice = _partition(self.cost, False)
            return self._solution(choice)
        if objective != "minmax":
            raise ValueError(f"unknown objective {objective!r}; expected minmax or minsum")
        j_max, _ = _partition(self.cost, True)
        capped = np.where(self.cost <= j_max, self.cost, INF)
        _, choice = _partition(capped, False)
        return self._solution(choice)

    def _solution(self, choice) -> ExactSolution:
        state = (1 << self.n_targets) - 1
        subsets = [0] * self.n_robots
        for k in range(self.n_robots - 1, 0, -1):
            subsets[k] = int(choice[k, state])
            state ^= subsets[k]
        subsets[0] = state
        routes = tuple(self.route(r, subset) for r, subset in enumerate(subsets))
        lengths = tuple(int(self.cost[r, subset]) for r, subset in enumerate(subsets))
        return ExactSolution(routes, lengths)

    def route(self, robot: int, subset: int) -> tuple[int, ...]:
        """Walk the table back: the optimal visit order of ``subset`` for ``robot``."""
        if subset == 0:
            return ()
        dp, dist = self.dp[robot], self.target_dist
        members = [j for j in range(self.n_targets) if (subset >> j) & 1]
        end = min(members, key=lambda j: (dp[subset, j], j))
        order = [end]
        mask = subset
        while True:
            prev = mask ^ (1 << end)
            if prev == 0:
                break
            target = dp[mask, end]
            end = next(i for i in range(self.n_targets)
                       if (prev >> i) & 1 and dp[prev, i] + dist[i, end] == target)
            order.append(end)
            mask = prev
        return tuple(reversed(order))


def solve_exact(start_dist, target_dist, objective: str) -> ExactSolution:
    """Exact optimal open-route allocation for one objective (see :class:`OpenPathTable`)."""
    return OpenPathTable(start_dist, target_dist).solve(objective)
