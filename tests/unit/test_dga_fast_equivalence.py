"""The Numba fast path of DGA computes exactly what the reference operators compute."""

import numpy as np
import pytest

from mrtabench.allocators import resolve_setting, with_params
from mrtabench.allocators.dga import ops as dga_ops
from mrtabench.allocators.dga.ops import MINMAX, MINSUM, GaProblem, child_stride
from mrtabench.allocators.dga.search import BACKENDS, DgaConfig, Population, search
from mrtabench.scenarios import nominal_scenarios
from mrtabench.sim.engine import TrialSpec, build_simulation, run_trial

FAST, REF = BACKENDS["fast"], BACKENDS["reference"]


def random_problem(rng, n_slots=None, n_cand=None, objective=None):
    n_slots = n_slots or int(rng.integers(1, 6))
    n_cand = n_cand or int(rng.integers(1, 16))
    pos = rng.integers(0, 19, (n_slots, 2))
    cand = rng.integers(0, 19, (n_cand, 2))
    start = np.abs(pos[:, None, :] - cand[None]).sum(-1).astype(np.int64)
    dist = np.abs(cand[:, None, :] - cand[None]).sum(-1).astype(np.int64)
    objective = objective if objective is not None else int(rng.integers(2))
    return GaProblem(start, dist, objective, int(rng.integers(n_slots)))


def random_raw(rng, problem, n_plans):
    """Raw plans with duplicates, invalid cells (-1, >= C) and missing candidates."""
    width = 2 * problem.n_candidates + 2
    raw = rng.integers(-2, problem.n_candidates + 2, (n_plans, problem.n_slots, width)).astype(np.int64)
    lens = rng.integers(0, width + 1, (n_plans, problem.n_slots)).astype(np.int64)
    return raw, lens


def assert_same(a: Population, b: Population):
    assert np.array_equal(a.lens, b.lens)
    assert np.array_equal(a.keys, b.keys)
    for i in range(len(a)):
        assert a.plan_lists(i) == b.plan_lists(i)


def test_repair_matches_reference():
    for seed in range(40):
        rng = np.random.default_rng(seed)
        problem = random_problem(rng)
        raw, lens = random_raw(rng, problem, 6)
        assert_same(FAST.repair(problem, raw, lens), REF.repair(problem, raw, lens))


def test_greedy_and_current_path_seeds_match_reference():
    for seed in range(40):
        rng = np.random.default_rng(seed)
        problem = random_problem(rng)
        forced = rng.permutation(problem.n_candidates)[:int(rng.integers(0, 4))]
        for f in (np.empty(0, np.int64), forced.astype(np.int64)):
            fast, ref = FAST.greedy(problem, f), REF.greedy(problem, f)
            assert_same(fast, ref)
            own = fast.plan_lists(0)[problem.own_slot]
            assert own[:len(f)] == list(f)


def test_random_balanced_seeds_match_reference_and_are_balanced():
    for seed in range(20):
        rng = np.random.default_rng(seed)
        problem = random_problem(rng)
        draws = rng.random(5 * problem.n_candidates)
        fast = FAST.random_seeds(problem, 5, draws)
        assert_same(fast, REF.random_seeds(problem, 5, draws))
        assert (fast.lens.max(axis=1) - fast.lens.min(axis=1) <= 1).all()


@pytest.mark.parametrize("params", [
    dict(generations=1), dict(generations=6), dict(generations=4, crossover=0.0), dict(generations=4, crossover=1.0),
    dict(generations=4, mutation=0.0), dict(generations=4, mutation=1.0), dict(generations=3, tournament=1),
    dict(generations=3, tournament=6, elites=0), dict(generations=3, population=5, elites=4),
])
def test_evolve_matches_reference_from_the_same_draws(params):
    config = DgaConfig(**params)
    for seed in range(12):
        rng = np.random.default_rng(seed)
        problem = random_problem(rng)
        raw, lens = random_raw(rng, problem, config.population)
        population = FAST.repair(problem, raw, lens)
        children = config.population - config.elites
        draws = rng.random(config.generations * children * child_stride(config.tournament, problem.n_slots))
        assert_same(FAST.evolve(problem, population, config, draws), REF.evolve(problem, population, config, draws))


def test_mutation_operators_match_reference_on_raw_children():
    from mrtabench.allocators.dga import fast as dga_fast
    for seed in range(300):
        rng = np.random.default_rng(seed)
        n_slots, n_cand = int(rng.integers(1, 5)), int(rng.integers(1, 9))
        child = [list(rng.integers(-1, n_cand + 1, int(rng.integers(0, 6)))) for _ in range(n_slots)]
        child = [[int(c) for c in route] for route in child]
        u = rng.random(6)
        u[0] = 0.0  # always mutate
        raw = np.full((n_slots, 12), -7, np.int64)
        raw_len = np.array([len(r) for r in child], np.int64)
        for r, route in enumerate(child):
            raw[r, :len(route)] = route
        dga_fast._mutate(raw, raw_len, u, 0, 0.3, n_cand)
        dga_ops.mutate(child, u, 0.3, n_cand)
        assert [raw[r, :raw_len[r]].tolist() for r in range(n_slots)] == child


@pytest.mark.parametrize("objective", [MINMAX, MINSUM])
def test_whole_search_with_seeds_matches_reference(objective):
    for seed in range(10):
        rng = np.random.default_rng(seed)
        problem = random_problem(rng, objective=objective)
        raw = random_raw(rng, problem, int(rng.integers(0, 40)))
        forced = rng.permutation(problem.n_candidates)[:2]
        results = [search(problem, DgaConfig(backend=b, generations=5), np.random.default_rng(seed), forced, raw)
                   for b in ("fast", "reference")]
        assert_same(*results)


def test_search_draws_one_block_from_the_given_stream():
    rng = np.random.default_rng(3)
    problem = random_problem(rng, 3, 8)
    a, b = np.random.default_rng(9), np.random.default_rng(9)
    search(problem, DgaConfig(), a)
    config = DgaConfig()
    b.random(config.draws_needed(3, 8, config.population - 1))  # greedy + 29 random seeds
    assert a.random() == b.random()


def test_a_nominal_trial_is_identical_with_the_reference_backend():
    scenario = nominal_scenarios(3).by_id(2)
    fast = resolve_setting("dga", "minmax", generations=8)
    ref = with_params(fast, {"backend": "reference"})
    a = run_trial(TrialSpec(scenario, fast, "bernoulli:0.3")).record
    b = run_trial(TrialSpec(scenario, ref, "bernoulli:0.3")).record
    assert a["completed"] and b["completed"]
    differing = {k for k in a if a[k] != b[k] and a[k] == a[k]}
    assert differing == {"params"}
    sims = [build_simulation(TrialSpec(scenario, s, "bernoulli:0.3")) for s in (fast, ref)]
    for sim in sims:
        sim.run()
    assert [x.export_plan() for x in sims[0].allocators] == [x.export_plan() for x in sims[1].allocators]
