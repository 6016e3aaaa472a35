"""Lower bounds on ``J_sum*`` and ``J_max*`` for instances too large for the exact DP.

Every bound here is a relaxation of the open-route problem (docs/benchmark.md, "Problem"),
valid for any
metric distances (shortest-path steps on a map, Manhattan on the empty grid, satisfy the triangle inequality):

* **Spanning forest** (MST with all starts contracted into one root): the union of the
  robots' open paths is a forest in which every tree holds one start, so
  ``J_sum >= MST``.
* **Assignment** (each target gets exactly one predecessor, a start or another target;
  each node precedes at most one target): drops the no-subtour constraint, solved by
  :func:`scipy.optimize.linear_sum_assignment`.
* **Subset**: by the triangle inequality, short-cutting targets never lengthens a
  route, so the exact optimum on any subset of targets bounds both objectives; the
  subset is chosen by farthest-point traversal from the starts.
* **MinMax only**: ``J_max >= ceil(J_sum bound / N)`` and
  ``J_max >= max_t min_r d(p_r^0, t)`` (some robot has to reach every target).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from .exact import OpenPathTable


def spanning_forest_bound(start_dist: np.ndarray, target_dist: np.ndarray) -> int:
    """MST weight over the targets plus one root standing for all starts (Prim, ``O(M^2)``)."""
    m = target_dist.shape[1]
    if m == 0:
        return 0
    reach = start_dist.min(axis=0).astype(np.int64)
    in_tree = np.zeros(m, dtype=bool)
    total = 0
    for _ in range(m):
        candidates = np.where(in_tree, np.iinfo(np.int64).max, reach)
        t = int(np.argmin(candidates))
        total += int(reach[t])
        in_tree[t] = True
        reach = np.minimum(reach, target_dist[t])
    return total


def assignment_bound(start_dist: np.ndarray, target_dist: np.ndarray) -> int:
    """Min-cost choice of a distinct predecessor (start or other target) for every target."""
    n, m = start_dist.shape
    if m == 0:
        return 0
    big = int(target_dist.max() + start_dist.max() + 1) * (m + 1)
    cost = np.empty((m, n + m), dtype=np.int64)
    cost[:, :n] = start_dist.T
    cost[:, n:] = target_dist.T
    cost[np.arange(m), n + np.arange(m)] = big
    rows, cols = linear_sum_assignment(cost)
    return int(cost[rows, cols].sum())


def farthest_subset(start_dist: np.ndarray, target_dist: np.ndarray, size: int) -> list[int]:
    """Farthest-point traversal: repeatedly add the target farthest from starts and picks."""
    m = target_dist.shape[1]
    size = min(size, m)
    reach = start_dist.min(axis=0).astype(np.int64)
    chosen: list[int] = []
    for _ in range(size):
        masked = reach.copy()
        masked[chosen] = -1
        t = int(np.argmax(masked))
        chosen.append(t)
        reach = np.minimum(reach, target_dist[t])
    return sorted(chosen)


def lower_bounds(start_dist: np.ndarray, target_dist: np.ndarray, subset_size: int = 12) -> dict[str, int]:
    """The strongest of the bounds above for each objective: ``{"minmax": .., "minsum": ..}``."""
    start_dist = np.asarray(start_dist, dtype=np.int64)
    target_dist = np.asarray(target_dist, dtype=np.int64)
    n, m = start_dist.shape
    if m == 0:
        return {"minmax": 0, "minsum": 0}
    sum_bound = max(spanning_forest_bound(start_dist, target_dist),
                    assignment_bound(start_dist, target_dist))
    max_bound = max(-(-sum_bound // n), int(start_dist.min(axis=0).max()))
    if subset_size > 0:
        subset = farthest_subset(start_dist, target_dist, subset_size)
        table = OpenPathTable(start_dist[:, subset], target_dist[np.ix_(subset, subset)])
        sum_bound = max(sum_bound, table.solve("minsum").j_sum)
        max_bound = max(max_bound, table.solve("minmax").j_max)
    return {"minmax": int(max_bound), "minsum": int(sum_bound)}
