"""DGA route quality: one robot, 8 targets, one update vs the optimal open tour."""

import numpy as np
import pytest

from mrtabench.allocators import make_view, resolve_setting
from mrtabench.geometry import manhattan, open_route_length

G, N_TARGETS, N_INSTANCES = 19, 8, 120


def optimal_open_tour(start, cells):
    """Held-Karp dynamic programme over target subsets (exact open-route optimum)."""
    n = len(cells)
    inf = float("inf")
    best = [[inf] * n for _ in range(1 << n)]
    for i, cell in enumerate(cells):
        best[1 << i][i] = manhattan(start, cell)
    for mask in range(1 << n):
        for i in range(n):
            here = best[mask][i]
            if here == inf or not mask >> i & 1:
                continue
            for j in range(n):
                if not mask >> j & 1:
                    nxt = mask | 1 << j
                    cost = here + manhattan(cells[i], cells[j])
                    if cost < best[nxt][j]:
                        best[nxt][j] = cost
    return min(best[(1 << n) - 1])


@pytest.mark.parametrize("objective", ["minmax", "minsum"])
def test_single_robot_route_within_five_percent_of_optimal_on_ninety_percent(objective):
    within = 0
    for seed in range(N_INSTANCES):
        rng = np.random.default_rng([2024, seed])
        cells = [(int(c) % G, int(c) // G) for c in rng.choice(G * G, N_TARGETS + 1, replace=False)]
        start, targets = cells[0], tuple(sorted(cells[1:]))
        allocator = resolve_setting("dga", objective).build()
        allocator.setup(0, 1, objective, np.random.default_rng([7, seed]))
        view = make_view(robot_id=0, n_robots=1, grid_size=G, time_s=0.0, cell=start, heading=1,
                         start_cell=start, active_targets=targets, quarantined=(), valid_targets=targets,
                         peer_positions={})
        allocator.plan(view)  # one triggered update: 25 generations
        route = allocator.export_plan().route_of(0)
        assert sorted(route) == list(targets)
        length, optimum = open_route_length(start, route), optimal_open_tour(start, targets)
        assert length >= optimum
        within += length <= 1.05 * optimum
    assert within >= 0.9 * N_INSTANCES, f"{within}/{N_INSTANCES} routes within 5% of optimal"
