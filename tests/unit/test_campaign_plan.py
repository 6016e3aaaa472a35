"""Plans: paired design, stable unique trial ids, limit, shared/objective-specific split."""

import pickle

import pytest

from mrtabench.allocators import ALLOCATORS
from mrtabench.campaigns import build_plan, load_config, parse_config
from mrtabench.scenarios import generate_scenarios

DATA = {
    "campaign": {"name": "p", "shard_size": 4},
    "scenarios": [{"grid": 19, "robots": 4, "targets": 10, "trials": 10}],
    "algorithms": [{"name": "cbaa"}],
    "conditions": [{"model": "ideal"}, {"model": "bernoulli", "severity": [25]},
                   {"model": "rayleigh", "severity": [40], "level": [-46.04]}],
}


def plan_of(data=DATA, **kw):
    return build_plan(parse_config(data, "p.toml"), **kw)


def all_trials(plan):
    return [t for shard in plan.shards for t in plan.task(shard).trials]


def test_same_scenario_id_same_layout_and_seed_everywhere():
    reference = generate_scenarios(19, 4, 10, 10, 20260630)
    by_id = {}
    for trial in all_trials(plan_of()):
        s = trial.payload.scenario
        by_id.setdefault(s.scenario_id, set()).add((s.targets, s.seed, s.starts))
        assert s == reference.by_id(s.scenario_id)
    assert len(by_id) == 10 and all(len(v) == 1 for v in by_id.values())


def test_trial_ids_unique_stable_and_structured():
    ids = [t.trial_id for t in all_trials(plan_of())]
    assert len(ids) == len(set(ids)) == 30
    assert ids == [t.trial_id for t in all_trials(plan_of())]
    assert "g19_n4_m10/cbaa/shared/bernoulli:0.25/3" in ids


def test_plan_is_deterministic_and_sensitive():
    assert plan_of().plan_hash == plan_of().plan_hash
    assert plan_of().plan_hash != plan_of(limit=3).plan_hash


def test_limit_keeps_first_k_ids_of_every_cell():
    plan = plan_of(limit=3)
    assert plan.n_trials == 9
    assert all(cell.scenario_ids == (0, 1, 2) for cell in plan.cells)


def test_shards_cover_cells_in_order_and_respect_size():
    plan = plan_of()
    assert [len(s.scenario_ids) for s in plan.shards[:3]] == [4, 4, 2]
    for cell in plan.cells:
        ids = [i for s in plan.shards if s.cell is cell for i in s.scenario_ids]
        assert tuple(ids) == cell.scenario_ids


def test_tasks_pickle():
    plan = plan_of()
    task = plan.task(plan.shards[0])
    assert repr(pickle.loads(pickle.dumps(task))) == repr(task)  # repr: the extras hold a NaN


def test_expensive_cells_cost_more():
    data = dict(DATA, scenarios=[{"grid": 19, "robots": 4, "targets": 10, "trials": 4},
                                 {"grid": 34, "robots": 16, "targets": 50, "trials": 4}])
    plan = plan_of(data)
    small = [s.cost_s for s in plan.shards if s.cell.scenario_set.grid_size == 19]
    large = [s.cost_s for s in plan.shards if s.cell.scenario_set.grid_size == 34]
    assert min(large) > 10 * max(small)


def test_shared_methods_run_once_objective_specific_twice():
    plan = build_plan(load_config("core"))
    settings = {c.setting.key: c.setting for c in plan.cells}
    assert settings["cbaa/shared"].views == ("minmax", "minsum")
    assert settings["dga/minmax"].views == ("minmax",)
    views = plan.views()
    assert len(views["minmax"]) == len(views["minsum"]) == 6


def test_target_team_dga_serves_both_views():
    plan = build_plan(load_config("target_team"))
    dga = [c.setting for c in plan.cells if c.setting.name == "dga"]
    assert {s.key for s in dga} == {"dga/minmax"} and dga[0].views == ("minmax", "minsum")
    assert len(plan.views()["minsum"]) == 6


@pytest.mark.skipif("acbba" not in ALLOCATORS, reason="acbba not registered")
def test_shared_method_with_objective_dependent_params_records_run_objective():
    data = dict(DATA, algorithms=[{"name": "acbba"}], overrides={"acbba": {"minsum": {"depth": 3}}})
    keys = sorted(c.setting.key for c in plan_of(data).cells)
    assert "acbba/minsum/depth=3" in keys and "acbba/minmax" in keys


@pytest.mark.skipif("acbba" not in ALLOCATORS, reason="acbba not registered")
def test_depth_sweep_of_shared_method_runs_once_per_value():
    data = dict(DATA, algorithms=[{"name": "acbba", "sweep": {"depth": [2, 5]}}])
    keys = sorted({c.setting.key for c in plan_of(data).cells})
    assert keys == ["acbba/shared/depth=2", "acbba/shared/depth=5"]


def test_star_expands_to_registered_allocators():
    data = dict(DATA, algorithms=[{"name": "*"}])
    names = {c.setting.name for c in plan_of(data).cells}
    assert names == set(ALLOCATORS.names())


def test_only_filters_and_duplicate_settings_are_refused():
    from mrtabench.campaigns import ConfigError
    data = dict(DATA, algorithms=[{"name": "cbaa"}, {"name": "cbaa"}])
    with pytest.raises(ConfigError, match="listed twice"):
        plan_of(data)
    with pytest.raises(ConfigError, match="--only"):
        plan_of(only=["dga_nope"])


def test_parts_prefix_trial_ids_and_carry_timing():
    config = load_config("smoke")
    plan = build_plan(config, only=["cbaa"])
    parts = {c.part for c in plan.cells}
    assert parts == {"core", "scale", "load", "team"}
    assert all(c.key.startswith(c.part + "/") for c in plan.cells)
    assert {c.part for c in plan.cells if c.timing} == {"load"}
    extras = dict(plan.task(plan.shards[0]).trials[0].extras)
    assert extras["part"] == "core" and extras["views"] == "minmax,minsum"
