"""DGA's update glue: the shortcuts taken around the compiled kernels give what the plain
construction gives (the same snapshot, problem, seeds and plans)."""

import numpy as np
import pytest

from mrtabench.allocators import make_view, resolve_setting
from mrtabench.allocators.dga.ops import GaProblem, open_mask, uniform_speeds
from mrtabench.allocators.dga.plans import PlanningContext

G = 19
STARTS = {0: (0, 0), 1: (0, 6), 2: (0, 12), 3: (0, 18)}
TARGETS = tuple(sorted([(3, 3), (7, 1), (10, 10), (2, 15), (15, 17), (9, 4), (12, 12), (1, 8), (5, 5), (18, 0)]))


def view_of(robot_id, team_speeds=(), cells=None, targets=TARGETS):
    cells = cells or STARTS
    return make_view(robot_id=robot_id, n_robots=len(cells), grid_size=G, time_s=0.0, cell=cells[robot_id],
                     heading=1, start_cell=STARTS[robot_id], active_targets=targets, quarantined=(),
                     valid_targets=targets, peer_positions={r: c for r, c in cells.items() if r != robot_id},
                     team_speeds=team_speeds)


def assert_same_problem(a: GaProblem, b: GaProblem):
    for name in ("start_dist", "cell_dist", "speed", "allowed", "append_floors"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x, y), name
    assert (a.objective, a.own_slot, a.timed) == (b.objective, b.own_slot, b.timed)


@pytest.mark.parametrize("speeds, timed", [((1.0, 1.0, 1.0, 1.0), False), ((1.0, 1.0, 1.0, 1.5), True),
                                           ((), False)])
def test_the_snapshot_of_all_one_speeds_is_the_problem_priced_with_them(speeds, timed):
    """The allocator builds a snapshot without the speeds when all are 1; that is the
    problem the speeds themselves give (and a differing speed still prices in time)."""
    allocator = resolve_setting("dga", "minsum").build()
    allocator.setup(1, 4, "minsum", np.random.default_rng(0))
    view = view_of(1, speeds)
    ctx = allocator.context(view)
    team = tuple(sorted(STARTS.items()))
    plain = PlanningContext(TARGETS, team, 1, allocator.objective_code, G, view.oracle,
                            view.speed_of if speeds else None)
    assert_same_problem(ctx.problem, plain.problem)
    assert ctx.problem.timed is timed


def test_homogeneous_problems_share_their_all_one_arrays_and_never_write_them():
    start = np.arange(12, dtype=np.int64).reshape(3, 4)
    dist = np.zeros((4, 4), np.int64)
    a, b = GaProblem(start, dist, 0, 0), GaProblem(start + 1, dist, 1, 2)
    assert a.speed is b.speed is uniform_speeds(3) and a.allowed is b.allowed is open_mask(3, 4)
    assert a.speed.dtype == np.float64 and a.allowed.dtype == np.bool_
    assert np.array_equal(a.speed, np.ones(3)) and np.array_equal(a.allowed, np.ones((3, 4), np.bool_))
    assert a.timed is False


def test_an_update_on_all_one_speeds_plans_as_one_without_speeds():
    def run(speeds):
        allocator = resolve_setting("dga", "minmax").build()
        allocator.setup(2, 4, "minmax", np.random.default_rng(7))
        view = view_of(2, speeds)
        allocator.plan(view)
        return allocator.export_plan(), allocator.flush(view)
    assert run((1.0,) * 4) == run(())


def contexts_and_population(seed):
    """Two snapshots (the second: some cells gone, one added, a robot gone, one joined, moves)
    and a random population of plans of the first."""
    from mrtabench.maps.oracle import MANHATTAN
    rng = np.random.default_rng(seed)
    cells = sorted({(int(x), int(y)) for x, y in rng.integers(0, G, (12, 2))})
    old_cells = tuple(cells[:-1])
    new_cells = tuple(sorted(set(cells[1:]) - {cells[len(cells) // 2]}))
    old_team = tuple((rid, (int(rng.integers(G)), int(rng.integers(G)))) for rid in (0, 1, 3, 5))
    new_team = tuple((rid, (int(rng.integers(G)), int(rng.integers(G)))) for rid in (0, 2, 3, 5, 9))
    old = PlanningContext(old_cells, old_team, 0, 1, G, MANHATTAN)
    new = PlanningContext(new_cells, new_team, 0, 1, G, MANHATTAN)
    n_pop, n_slots, n_cand = 7, len(old_team), len(old_cells)
    routes = np.full((n_pop, n_slots, n_cand), -1, np.int64)
    lens = np.zeros((n_pop, n_slots), np.int64)
    for i in range(n_pop):
        cut = np.sort(rng.integers(0, n_cand + 1, n_slots - 1))
        for s, part in enumerate(np.split(rng.permutation(n_cand), cut)):
            routes[i, s, :len(part)] = part
            lens[i, s] = len(part)
    from mrtabench.allocators.dga.search import Population
    return old, new, Population(routes, lens, np.zeros(n_pop))


def trimmed(raw, lens):
    return [[raw[i, s, :lens[i, s]].tolist() for s in range(lens.shape[1])] for i in range(lens.shape[0])]


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_population_re_encoding_is_the_plain_one(seed):
    old, new, population = contexts_and_population(seed)
    raw, lens = new.encode_population(population, old)
    ref_raw, ref_lens = new.encode_population_reference(population, old)
    assert raw.dtype == lens.dtype == np.int64
    assert np.array_equal(raw, ref_raw) and np.array_equal(lens, ref_lens)
    assert (raw == -1).any() and lens.sum() < population.lens.sum()  # cells and a robot did go
    assert new.encode_population(population, new) == (population.routes, population.lens)


@pytest.mark.parametrize("seed", range(6))
def test_a_re_encoded_first_plan_is_the_encoding_of_its_team_plan(seed):
    """What DGA._best_seed relies on: row 0 of the previous population re-encoded for the
    new snapshot holds the plan that encoding the best (its team plan) gives."""
    old, new, population = contexts_and_population(seed)
    raw, lens = new.encode_population(population, old)
    best = old.team_plan(population, 0, 0, 0)
    best_raw, best_lens = new.encode_plans([best])
    assert trimmed(raw[:1], lens[:1]) == trimmed(best_raw, best_lens)


def test_an_update_after_a_move_seeds_the_best_from_the_previous_population():
    """The shortcut is taken (the population's best) and gives the encoding's seed."""
    allocator = resolve_setting("dga", "minsum").build()
    allocator.setup(1, 4, "minsum", np.random.default_rng(3))
    allocator.plan(view_of(1))
    moved = view_of(1, cells={**STARTS, 1: (1, 6), 2: (2, 12)}, targets=TARGETS[1:])
    ctx = allocator.context(moved)
    previous = ctx.encode_population(allocator.population, allocator.population_context)
    assert allocator.best is allocator._population_best
    seed = allocator._best_seed(ctx, previous)
    assert trimmed(*seed) == trimmed(*ctx.encode_plans([allocator.best]))
    allocator.best = allocator.best.without(TARGETS[2])  # no longer the population's best: encoded
    raw, lens = allocator._best_seed(ctx, previous)
    assert trimmed(raw, lens) == trimmed(*ctx.encode_plans([allocator.best]))


@pytest.mark.parametrize("floors", [None, np.array([1, 2, 3, 4], np.int64)])
def test_the_homogeneous_problem_is_the_generic_one_field_by_field(floors):
    start = np.array([[3, 1, 4, 1], [5, 9, 2, 6], [5, 3, 5, 8]], np.int64)
    dist = np.abs(np.subtract.outer(np.arange(4), np.arange(4))).astype(np.int64)
    fast, plain = GaProblem.homogeneous(start, dist, 1, 2, floors), GaProblem(start, dist, 1, 2, floors=floors)
    plain.kernel_args  # noqa: B018  (the cached properties the fast form sets up front)
    if floors is not None:
        plain.append_floors  # noqa: B018
        assert fast.__dict__["append_floors"] is floors
    assert type(fast) is GaProblem and fast.__dict__.keys() == plain.__dict__.keys()
    for name, value in plain.__dict__.items():
        other = fast.__dict__[name]
        if name == "kernel_args":
            assert len(other) == len(value)
            for x, y in zip(other, value):
                assert type(x) is type(y) and (np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y)
        elif isinstance(value, np.ndarray):
            assert other.dtype == value.dtype and np.array_equal(other, value), name
        else:
            assert type(other) is type(value) and other == value, name
    assert_same_problem(fast, plain)
    assert fast == fast and fast != plain  # eq=False: identity, as the generic one


def test_snapshots_that_only_moved_encode_alike_and_skip_the_re_encoding():
    """A move keeps the encodings (what the pool cache and encode_population rely on); a
    changed team or candidate set does not."""
    from mrtabench.allocators.dga.plans import CandidateTable, TeamPlan
    from mrtabench.maps.oracle import MANHATTAN
    old, new, population = contexts_and_population(0)
    moved_team = tuple((rid, (cell[1], cell[0])) for rid, cell in zip(old.team, [(1, 2), (3, 4), (5, 6), (7, 8)]))
    moved = PlanningContext(old.candidates, moved_team, 0, 1, G, MANHATTAN, table=old.table)
    assert old.encodes_as(moved) and moved.encodes_as(old) and old.encodes_as(old)
    assert not new.encodes_as(old) and not old.encodes_as(new)
    own_table = PlanningContext(old.candidates, moved_team, 0, 1, G, MANHATTAN)  # equal cells, another table
    assert not own_table.encodes_as(old)
    fewer = PlanningContext(old.candidates, moved_team[:3], 0, 1, G, MANHATTAN, table=old.table)
    assert not fewer.encodes_as(old)
    raw, lens = moved.encode_population(population, old)
    assert raw is population.routes and lens is population.lens
    ref_raw, ref_lens = moved.encode_population_reference(population, old)
    assert np.array_equal(raw, ref_raw) and np.array_equal(lens, ref_lens)
    plans = [old.team_plan(population, i, 0, 0) for i in range(3)]
    plans.append(TeamPlan(((5, (old.candidates[0], (0, 0))), (9, (old.candidates[1],)))))  # stale cell, stranger
    for a, b in zip(old.encode_plans(plans), moved.encode_plans(plans)):
        assert np.array_equal(a, b)
    assert isinstance(old.table, CandidateTable)


def test_the_pool_encoding_is_reused_after_a_move_and_redone_when_the_pool_changes():
    allocator = resolve_setting("dga", "minsum").build()
    allocator.setup(1, 4, "minsum", np.random.default_rng(3))
    view = view_of(1)
    allocator.plan(view)
    allocator._pool_add(0, 1, np.array([[0, 3, 3], [0, 7, 1], [2, 9, 4]], np.int64))
    first = allocator._encoded_pool(allocator.context(view))
    moved = allocator.context(view_of(1, cells={**STARTS, 2: (2, 12)}))
    assert allocator._encoded_pool(moved) is first
    assert all(np.array_equal(a, b) for a, b in zip(first, moved.encode_tables(list(allocator.pool.values()))))
    allocator._pool_add(2, 1, np.array([[2, 5, 5]], np.int64))
    again = allocator._encoded_pool(moved)
    assert again is not first and again[0].shape[0] == 2


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("shuffled", [False, True])
def test_an_excluded_peers_nearest_candidate_is_the_plain_one(seed, shuffled):
    """The NumPy nearest candidate (no tags, Manhattan) is the view's, ties to the lowest
    cell included (a cell is often equidistant from several); tags take the plain path."""
    from mrtabench.allocators.dga.allocator import _nearest_candidate, _nearest_candidate_reference
    from mrtabench.maps.oracle import MANHATTAN
    rng = np.random.default_rng(seed)
    cells = sorted({(int(x), int(y)) for x, y in rng.integers(0, G, (30, 2))})
    if shuffled:
        cells = [cells[i] for i in rng.permutation(len(cells))]
    cells = tuple(cells)
    ctx = PlanningContext(cells, ((0, (0, 0)),), 0, 1, G, MANHATTAN)
    tags = {cells[i]: "a" for i in range(0, len(cells), 3)}
    ties = 0
    for x in range(G):
        for y in range(0, G, 2):
            view = view_of(0, targets=tuple(sorted(cells)))
            got, want = _nearest_candidate(view, ctx, 1, (x, y)), _nearest_candidate_reference(view, ctx, 1, (x, y))
            assert got == want, (x, y)
            d = [abs(x - a) + abs(y - b) for a, b in cells]
            ties += d.count(min(d)) > 1
            tagged = make_view(**{**view.__dict__, "peer_positions": dict(view.peer_positions), "target_tags": tags,
                                  "team_tags": (frozenset(), frozenset("a"))})
            assert _nearest_candidate(tagged, ctx, 0, (x, y)) == _nearest_candidate_reference(tagged, ctx, 0, (x, y))
            assert _nearest_candidate(tagged, ctx, 0, (x, y)) not in tags
    assert ties
    assert len(ctx.table.nearest) == G * len(range(0, G, 2))  # the untagged answers, kept per cell
    view = view_of(0, targets=tuple(sorted(cells)))
    for cell, nearest in ctx.table.nearest.items():  # a second asking answers from the memo, the same
        assert _nearest_candidate(view, ctx, 2, cell) == nearest == _nearest_candidate_reference(view, ctx, 2, cell)


@pytest.mark.parametrize("n_slots, n_cand", [(1, 1), (3, 1), (4, 10), (16, 100), (2, 7)])
def test_a_snapshots_floors_from_its_tables_part_are_the_full_append_floors(n_slots, n_cand):
    from mrtabench.allocators.dga.fast import append_floors
    from mrtabench.allocators.dga.ops import append_floors as numpy_floors
    from mrtabench.allocators.dga.snapshot import snapshot_floors
    rng = np.random.default_rng(n_slots * 100 + n_cand)
    for _ in range(5):
        start = rng.integers(0, 40, (n_slots, n_cand)).astype(np.int64)
        dist = rng.integers(0, 40, (n_cand, n_cand)).astype(np.int64)  # no metric assumed
        np.fill_diagonal(dist, 0)
        cell_floors = append_floors(np.empty((0, n_cand), np.int64), dist)
        got = snapshot_floors(start, cell_floors)
        assert got.dtype == np.int64 and np.array_equal(got, append_floors(start, dist))
        assert np.array_equal(got, numpy_floors(start, dist))
        assert np.array_equal(cell_floors, append_floors(np.empty((0, n_cand), np.int64), dist))  # not written


def test_the_snapshots_problem_carries_the_full_append_floors():
    from mrtabench.allocators.dga.ops import append_floors as numpy_floors
    old, new, _ = contexts_and_population(1)
    for ctx in (old, new):
        assert np.array_equal(ctx.problem.append_floors, numpy_floors(ctx.problem.start_dist, ctx.problem.cell_dist))


@pytest.mark.parametrize("seed", range(8))
def test_the_tight_gene_encoding_is_fast_encode_genes_without_the_extra_padding(seed):
    """Owners outside the team dropped, cells off the grid or not candidates -1, the same
    rows; only the width differs (the longest encoded route)."""
    from mrtabench.allocators.dga.fast import encode_genes
    from mrtabench.allocators.dga.snapshot import encode_genes_tight
    old, new, population = contexts_and_population(seed)
    rng = np.random.default_rng(seed)
    tables = [old.team_plan(population, i, 0, 0).genes for i in range(len(population))]
    tables.append(np.array([[9, 1, 1], [9, 2, 2], [2, -1, 3], [2, 3, G], [-4, 0, 0], [40, 1, 1]], np.int64))
    tables.append(np.zeros((0, 3), np.int64))
    tables.append(rng.integers(-2, G + 2, (25, 3)).astype(np.int64))
    genes = np.concatenate(tables)
    counts = np.array([len(t) for t in tables], np.int64)
    for ctx in (old, new):
        args = (genes, counts, ctx.slot_lookup, ctx.cell_lookup, ctx.grid_size, len(ctx.team))
        raw, lens = encode_genes_tight(*args)
        ref_raw, ref_lens = encode_genes(*args)
        assert np.array_equal(lens, ref_lens) and raw.dtype == np.int64
        assert raw.shape[2] == max(1, lens.max()) <= ref_raw.shape[2]
        assert np.array_equal(raw, ref_raw[:, :, :raw.shape[2]]) and (ref_raw[:, :, raw.shape[2]:] == -1).all()
        got = ctx.encode_tables(tables)
        assert np.array_equal(got[0], raw) and np.array_equal(got[1], lens)
    empty = encode_genes_tight(np.zeros((0, 3), np.int64), np.zeros(0, np.int64), new.slot_lookup, new.cell_lookup,
                               G, len(new.team))
    assert empty[0].shape == (0, len(new.team), 1) and empty[1].shape == (0, len(new.team))
