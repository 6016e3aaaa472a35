"""The exact DP agrees with brute-force enumeration; bounds and heuristic bracket it."""

import itertools

import numpy as np
import pytest

from mrtabench.geometry import open_route_length
from mrtabench.reference import solve_references
from mrtabench.reference.bounds import assignment_bound, lower_bounds, spanning_forest_bound
from mrtabench.reference.brute import brute_force
from mrtabench.reference.exact import OpenPathTable
from mrtabench.reference.heuristic import solve_heuristic
from mrtabench.reference.optimal import distance_matrices


def random_instance(n_robots, n_targets, seed, grid=7):
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, n_robots, n_targets])))
    cells = [(int(c % grid), int(c // grid)) for c in rng.choice(grid * grid, n_robots + n_targets, replace=False)]
    return cells[:n_robots], cells[n_robots:]


SIZES = [(n, m, rep) for n in (1, 2, 3) for m in range(1, 8) for rep in range(3)]


@pytest.mark.parametrize("n,m,rep", SIZES)
def test_exact_matches_brute_force(n, m, rep):
    starts, targets = random_instance(n, m, rep)
    start_dist, target_dist = distance_matrices(starts, targets)
    truth = brute_force(start_dist, target_dist)
    result = solve_references(starts, targets)
    for objective in ("minmax", "minsum"):
        sol = result[objective]
        assert sol.exact and sol.lower_bound == sol.value
        assert sol.value == truth[objective][0]
        # the routes are a partition of the targets and realise the reported lengths
        visited = sorted(c for route in sol.routes for c in route)
        assert visited == sorted(targets)
        lengths = tuple(open_route_length(s, route) for s, route in zip(starts, sol.routes))
        assert lengths == sol.lengths
        assert sol.value == (max(lengths) if objective == "minmax" else sum(lengths))


def test_minmax_routes_have_least_sum_among_minmax_optima():
    for rep in range(6):
        starts, targets = random_instance(3, 6, 100 + rep)
        start_dist, target_dist = distance_matrices(starts, targets)
        sol = OpenPathTable(start_dist, target_dist).solve("minmax")
        n, m = start_dist.shape
        best = None
        for owners in itertools.product(range(n), repeat=m):
            lengths = []
            for r in range(n):
                subset = [t for t in range(m) if owners[t] == r]
                lengths.append(min((open_route_length(starts[r], [targets[t] for t in p])
                                    for p in itertools.permutations(subset)), default=0))
            if max(lengths) == sol.j_max:
                best = sum(lengths) if best is None else min(best, sum(lengths))
        assert sol.j_sum == best


def test_more_robots_never_worse_and_one_robot_is_a_path():
    starts, targets = random_instance(3, 7, 7)
    one = solve_references(starts[:1], targets)
    three = solve_references(starts, targets)
    assert three.j_max <= one.j_max and three.j_sum <= one.j_sum
    assert one.j_max == one.j_sum


@pytest.mark.parametrize("rep", range(8))
def test_bounds_and_heuristic_bracket_the_optimum(rep):
    starts, targets = random_instance(3, 9, 50 + rep, grid=10)
    start_dist, target_dist = distance_matrices(starts, targets)
    table = OpenPathTable(start_dist, target_dist)
    exact = {"minmax": table.solve("minmax").j_max, "minsum": table.solve("minsum").j_sum}
    bounds = lower_bounds(start_dist, target_dist, subset_size=6)
    assert spanning_forest_bound(start_dist, target_dist) <= exact["minsum"]
    assert assignment_bound(start_dist, target_dist) <= exact["minsum"]
    for objective in exact:
        assert bounds[objective] <= exact[objective]
        routes, lengths = solve_heuristic(start_dist, target_dist, objective, iterations=10, seed=rep)
        assert sorted(t for r in routes for t in r) == list(range(9))
        value = max(lengths) if objective == "minmax" else sum(lengths)
        assert value >= exact[objective]


def test_heuristic_path_reports_gap_and_is_deterministic():
    starts, targets = random_instance(4, 18, 3, grid=12)
    a = solve_references(starts, targets, iterations=5, seed=1)
    b = solve_references(starts, targets, iterations=5, seed=1)
    for objective in ("minmax", "minsum"):
        sol = a[objective]
        assert sol.method == "heuristic" and not sol.exact
        assert 0 < sol.lower_bound <= sol.value
        assert sol.gap == pytest.approx((sol.value - sol.lower_bound) / sol.lower_bound)
        assert sol.routes == b[objective].routes
        assert sorted(c for r in sol.routes for c in r) == sorted(targets)


def test_bad_arguments_raise_value_error():
    starts, targets = random_instance(2, 3, 0)
    with pytest.raises(ValueError):
        solve_references(starts, targets, objectives=("makespan",))
    with pytest.raises(ValueError):
        solve_references(starts, targets, exact_limit=99)
    with pytest.raises(ValueError):
        solve_references([], targets)


def test_constant_time_keyer_matches_recomputing_the_key():
    from mrtabench.reference.heuristic import _Keyer, _key
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(11)))
    for _ in range(300):
        n = int(rng.integers(1, 7))
        lengths = [int(v) for v in rng.integers(0, 30, n)]
        a, b = int(rng.integers(n)), int(rng.integers(n))
        la, lb = int(rng.integers(0, 40)), int(rng.integers(0, 40))
        changed = list(lengths)
        changed[a] = la
        if b != a:
            changed[b] = lb
        for minmax in (True, False):
            assert _Keyer(lengths, minmax)(a, la, b, lb if b != a else la) == _key(changed, minmax)
