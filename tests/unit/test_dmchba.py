"""DMCHBA: clone matrix, determinism, capacity, optimality, re-solve triggers.

See docs/allocators_matching_evolutionary.md, "DMCHBA".
"""

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from hypothesis import given, settings
from hypothesis import strategies as st

from mrtabench.allocators import make_view, resolve_setting
from mrtabench.maps.oracle import MANHATTAN
from mrtabench.allocators.dmchba import (
    COMMIT_DEPTH, clone_assignment, clone_cost_matrix, nearest_neighbour_route,
)
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial

G = 19


def view_for(robot_id, positions, targets, valid=None):
    """A view of robot ``robot_id`` that knows every position in ``positions`` (id -> cell)."""
    active = tuple(sorted(targets))
    return make_view(robot_id=robot_id, n_robots=len(positions), grid_size=G, time_s=0.0,
                     cell=positions[robot_id], heading=1, start_cell=positions[robot_id],
                     active_targets=active, quarantined=(),
                     valid_targets=tuple(sorted(valid)) if valid is not None else active,
                     peer_positions={r: c for r, c in positions.items() if r != robot_id})


def robot(robot_id, n_robots=4):
    allocator = resolve_setting("dmchba").build()
    allocator.setup(robot_id, n_robots, "minmax", np.random.default_rng(robot_id))
    return allocator


def brute_force(cost):
    """Minimum-cost permutation of a square matrix by enumeration."""
    size = cost.shape[0]
    best, best_perm = math.inf, None
    for perm in itertools.permutations(range(size)):
        total = cost[np.arange(size), perm].sum()
        if total < best - 1e-12:
            best, best_perm = total, perm
    return best, best_perm


def real_part(perm, n_targets, k):
    """The (agent, target) pairs of a row->column assignment, pseudo-tasks dropped."""
    return sorted((row // k, col) for row, col in enumerate(perm) if col < n_targets)


HAND_MADE = [
    # (agent positions, targets): ties between agents, clustered targets, uneven loads
    ([(0, 0), (0, 6)], [(3, 3), (1, 1), (1, 5)]),
    ([(0, 0), (0, 4)], [(2, 2), (2, 0), (2, 4), (0, 2)]),          # symmetric ties
    ([(0, 0), (0, 18), (9, 9)], [(1, 0), (2, 0), (3, 0), (9, 8), (0, 17)]),
    ([(5, 5)], [(0, 0), (9, 9), (5, 6)]),                           # one agent takes all
    ([(0, 0), (0, 12), (0, 6), (0, 18)], [(4, 4), (4, 8), (3, 14), (1, 1), (2, 2), (6, 6)]),
    ([(0, 9), (18, 9)], [(9, 9), (9, 8), (9, 10), (8, 9), (10, 9), (9, 0), (9, 18)]),
]


@pytest.mark.parametrize("positions,targets", HAND_MADE)
def test_hungarian_equals_brute_force_optimum_of_the_clone_matrix(positions, targets):
    targets = sorted(targets)
    cost, k = clone_cost_matrix(positions, targets, MANHATTAN)
    assert cost.shape == (len(positions) * k, len(positions) * k)
    assert k == math.ceil(len(targets) / len(positions))
    best, perm = brute_force(cost)
    held = clone_assignment(positions, targets, MANHATTAN)
    pairs = sorted((agent, col) for agent, cols in enumerate(held) for col in cols)
    assert pairs == real_part(perm, len(targets), k)
    # the tie-break terms make the real part of the optimum unique
    size = cost.shape[0]
    for other in itertools.permutations(range(size)):
        if real_part(other, len(targets), k) != pairs:
            assert cost[np.arange(size), other].sum() > best + 1e-12


def test_tie_break_prefers_lower_robot_and_never_overrides_distance():
    # two robots at equal distance from a single target: the lower id takes it
    held = clone_assignment([(0, 0), (0, 4)], [(0, 2)], MANHATTAN)
    assert held == [[0], []]
    # a one-cell distance advantage always beats the tie-break terms
    held = clone_assignment([(0, 0), (0, 5)], [(0, 3)], MANHATTAN)
    assert held == [[], [0]]
    # symmetric tie (every robot-target distance is 2): lower robot with the smaller cell
    positions, targets = [(0, 1), (2, 1)], [(1, 0), (1, 2)]
    assert clone_assignment(positions, targets, MANHATTAN) == [[0], [1]]
    cost, _ = clone_cost_matrix(positions, targets, MANHATTAN)
    assert 0 < cost[0, 0] - (2 - 5) < 0.4


def test_two_robots_with_identical_inputs_compute_identical_assignments():
    positions = {0: (0, 0), 1: (0, 6), 2: (0, 12), 3: (0, 18)}
    targets = [(3, 3), (7, 1), (10, 10), (2, 15), (15, 17), (9, 4), (12, 12), (1, 8), (5, 5), (18, 0)]
    assignments = []
    for rid in (0, 1, 2, 3):
        allocator = robot(rid)
        assignments.append(allocator.team_assignment(view_for(rid, positions, targets)))
    assert all(a == assignments[0] for a in assignments)
    held = [cell for cells in assignments[0].values() for cell in cells]
    assert sorted(held) == sorted(targets)  # complete and conflict-free


def test_own_routes_of_robots_with_identical_inputs_partition_the_targets():
    positions = {0: (0, 0), 1: (0, 6), 2: (0, 12), 3: (0, 18)}
    targets = [(3, 3), (7, 1), (10, 10), (2, 15), (15, 17), (9, 4), (12, 12)]
    own = []
    for rid in positions:
        allocator = robot(rid)
        allocator.plan(view_for(rid, positions, targets))
        own.append(allocator.assigned_route())
    assert sorted(c for route in own for c in route) == sorted(targets)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.integers(1, 25), st.integers(0, 2**32 - 1))
def test_each_robot_holds_at_most_ceil_targets_over_agents(n_agents, n_targets, seed):
    rng = np.random.default_rng(seed)
    cells = rng.choice(G * G, n_agents + n_targets, replace=False)
    cells = [(int(c) % G, int(c) // G) for c in cells]
    positions, targets = cells[:n_agents], sorted(cells[n_agents:])
    held = clone_assignment(positions, targets, MANHATTAN)
    assert max(len(h) for h in held) <= math.ceil(n_targets / n_agents)
    assert sorted(c for h in held for c in h) == list(range(n_targets))


def test_nearest_neighbour_route_and_commitment_of_three():
    assert nearest_neighbour_route((0, 0), [(5, 0), (1, 0), (1, 1), (0, 3)], MANHATTAN) == [(1, 0), (1, 1), (0, 3), (5, 0)]
    allocator = robot(0, 1)
    targets = [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]
    goal = allocator.plan(view_for(0, {0: (0, 0)}, targets))
    assert goal == (1, 0)
    assert allocator.current_route() == ((1, 0), (2, 0), (3, 0))
    assert len(allocator.current_route()) == COMMIT_DEPTH
    assert allocator.assigned_route() == tuple(targets)


def test_own_completion_pops_without_resolving_and_peer_completion_resolves():
    positions = {0: (0, 0), 1: (18, 18)}
    far = [(17, 18), (16, 18), (15, 18)]
    targets = [(1, 0), (2, 0), (3, 0)] + far
    a = robot(0, 2)
    a.plan(view_for(0, positions, targets))
    assert a.current_route() == ((1, 0), (2, 0), (3, 0)) and a.solves == 1
    left = [(2, 0), (3, 0)] + far
    a.on_target_removed((1, 0), True, view_for(0, positions, left))
    assert a.plan(view_for(0, {0: (1, 0), 1: (18, 18)}, left)) == (2, 0)
    assert a.solves == 1  # an own completion just pops (suffix kept)
    left = [(3, 0)] + far
    a.on_target_removed((2, 0), False, view_for(0, positions, left))  # a peer completed an own target
    a.plan(view_for(0, {0: (1, 0), 1: (18, 18)}, left))
    assert a.solves == 2


def test_collision_event_clears_goal_and_resolves():
    positions = {0: (0, 0), 1: (18, 18)}
    targets = [(1, 0), (17, 18)]
    a = robot(0, 2)
    a.plan(view_for(0, positions, targets))
    assert a.on_collision_event(view_for(0, positions, targets)) is True
    a.plan(view_for(0, positions, targets))
    assert a.solves == 2


def test_empty_route_resolves_only_when_inputs_change():
    positions = {0: (0, 0), 1: (0, 2)}
    targets = [(0, 3)]  # robot 1 is closer: robot 0 gets nothing
    a = robot(0, 2)
    assert a.plan(view_for(0, positions, targets)) is None
    assert a.plan(view_for(0, positions, targets)) is None
    assert a.solves == 1  # same candidates and team positions: no new solve
    assert a.plan(view_for(0, {0: (0, 0), 1: (9, 9)}, targets)) == (0, 3)
    assert a.solves == 2


def test_stall_recovery_switches_to_self_only_planning():
    positions = {0: (0, 0), 1: (0, 2)}
    targets = [(0, 3), (1, 2)]  # one clone each; robot 1 is nearer to both
    a = robot(0, 2)
    assert a.plan(view_for(0, positions, targets)) == (0, 3)
    a.on_target_removed((0, 3), True, view_for(0, positions, targets[1:]))
    targets = targets[1:]
    assert a.plan(view_for(0, positions, targets)) is None
    a.recover(view_for(0, positions, targets))
    assert a.plan(view_for(0, positions, targets)) is not None
    assert sorted(a.assigned_route()) == sorted(targets)
    assert a.plan(view_for(0, positions, targets)) is not None  # for the rest of the trial


def test_only_valid_targets_are_returned():
    positions = {0: (0, 0)}
    targets = [(1, 0), (2, 0)]
    a = robot(0, 1)
    goal = a.plan(view_for(0, positions, targets, valid=[(2, 0)]))  # (1, 0) is quarantined
    assert goal == (2, 0)


def test_nominal_trial_sends_no_allocator_messages_and_records_shared():
    scenario = nominal_scenarios(3).by_id(1)
    record = run_trial(TrialSpec(scenario, resolve_setting("dmchba", "minsum"), "bernoulli:0.25")).record
    assert record["completed"] and record["m_alloc"] == 0
    assert record["objective"] == "shared" and record["algorithm"] == "dmchba"


def test_the_compiled_manhattan_clone_matrix_is_the_numpy_one_bit_for_bit():
    """On an obstacle-free grid a homogeneous team's clone matrix is computed in one
    compiled pass (:func:`dmchba.manhattan_clone_costs`); every entry equals the NumPy
    expression's (the generic path, forced here by an oracle that is not closed-form), so
    the assignment is the same. Random teams of 1-16 robots, 0-100 targets, repeated cells."""
    import numpy as np

    from mrtabench.allocators import dmchba
    from mrtabench.maps.oracle import EmptyGridOracle

    class Generic(EmptyGridOracle):
        closed_form = False

    fast, generic = EmptyGridOracle(19), Generic(19)
    rng = np.random.default_rng(3)
    for _ in range(400):
        n_agents, n_targets = int(rng.integers(1, 17)), int(rng.integers(0, 101))
        positions = [tuple(int(v) for v in rng.integers(0, 19, 2)) for _ in range(n_agents)]
        targets = tuple(tuple(int(v) for v in rng.integers(0, 19, 2)) for _ in range(n_targets))
        a, k_a = dmchba.clone_cost_matrix(positions, targets, fast)
        b, k_b = dmchba.clone_cost_matrix(positions, targets, generic)
        assert k_a == k_b and a.dtype == b.dtype == np.float64 and a.shape == b.shape
        assert np.array_equal(a.view(np.int64), b.view(np.int64))


def _compiled_lsap(cost: np.ndarray) -> np.ndarray:
    """The compiled loop's assignment of the square ``cost`` (col4row)."""
    from mrtabench.sim.compiled.teams.dmchba import lsap

    n = cost.shape[0]
    work = [np.zeros(n) for _ in range(3)] + [np.zeros(n, np.int64) for _ in range(6)]
    lsap(np.ascontiguousarray(cost, np.float64).ravel(), n, *work)
    return work[4]


def test_the_compiled_loops_assignment_is_scipys_ties_included():
    """The loop solves DMCHBA's clone matrix with its own shortest augmenting path solver
    (:func:`mrtabench.sim.compiled.teams.dmchba.lsap`); it must return SciPy's assignment, not just an optimal
    one, also where several are optimal: small-integer and constant matrices tie a lot."""
    rng = np.random.default_rng(7)
    tied = 0
    for trial in range(3000):
        n = int(rng.integers(1, 13))
        cost = (rng.random((n, n)), rng.integers(0, 3, (n, n)) + 0.0, np.full((n, n), float(rng.integers(-3, 3))),
                rng.integers(-6, 6, (n, n)) - 0.5)[trial % 4]
        expected = linear_sum_assignment(cost)[1]
        assert np.array_equal(_compiled_lsap(cost), expected), cost
        tied += trial % 4 in (1, 2) and n > 2
    for positions, targets in (([(0, 0), (5, 5), (18, 3)], [(1, 1), (2, 2), (9, 9), (17, 0), (3, 3)]),
                               ([(4, 4)] * 4, [(4, 5), (5, 4), (3, 4), (4, 3), (0, 0)])):
        cost, _ = clone_cost_matrix(positions, targets, MANHATTAN)
        assert np.array_equal(_compiled_lsap(cost), linear_sum_assignment(cost)[1])
    assert tied > 1000
