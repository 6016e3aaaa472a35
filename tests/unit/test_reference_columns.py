"""Optimality columns on trial records and the ``optimal`` command."""

import json

import numpy as np
import pandas as pd
import pytest

from mrtabench.allocators import resolve_setting
from mrtabench.cli import main
from mrtabench.reference import add_optimal_columns, optimal_references, reference_table
from mrtabench.scenarios import generate_scenarios, nominal_scenarios
from mrtabench.sim.engine import TrialSpec, run_trial


@pytest.fixture(scope="module")
def records():
    scenarios = nominal_scenarios(4)
    rows = [run_trial(TrialSpec(s, resolve_setting("cbaa"), "bernoulli:0.2")).record for s in scenarios.scenarios]
    return pd.DataFrame(rows)


def test_columns_join_per_scenario_and_ratios_are_at_least_one(records):
    scenarios = nominal_scenarios(4)
    out = add_optimal_columns(records, scenarios)
    assert len(out) == len(records) and list(out.columns[:len(records.columns)]) == list(records.columns)
    for _, row in out.iterrows():
        ref = optimal_references(scenarios[int(row.scenario_id)])
        assert row.opt_j_max == ref.j_max and row.opt_j_sum == ref.j_sum
        assert row.opt_method == "exact"
        assert row.opt_ratio_max == pytest.approx(row.s_max / ref.j_max)
        if row.completed:
            assert row.opt_ratio_max >= 1.0 and row.opt_ratio_sum >= 1.0


def test_unmatched_and_incomplete_records_get_nan(records):
    frame = records.copy()
    frame.loc[0, "completed"] = False
    frame.loc[1, "n_targets"] = 11  # no such scenario in the set
    out = add_optimal_columns(frame, nominal_scenarios(4))
    assert np.isnan(out.loc[0, "opt_ratio_max"]) and not np.isnan(out.loc[0, "opt_j_max"])
    assert np.isnan(out.loc[1, "opt_j_max"]) and np.isnan(out.loc[1, "opt_ratio_sum"])


def test_precomputed_table_gives_the_same_columns(records):
    table = reference_table(nominal_scenarios(4))
    assert (table.opt_j_max >= table.opt_j_max_lb).all()
    direct = add_optimal_columns(records, nominal_scenarios(4))
    via_table = add_optimal_columns(records, table)
    pd.testing.assert_frame_equal(direct, via_table)


def test_missing_columns_raise(records):
    with pytest.raises(ValueError, match="s_max"):
        add_optimal_columns(records.drop(columns=["s_max"]), nominal_scenarios(4))


def test_optimal_command_json_and_text(capsys):
    assert main(["optimal", "--scenario-id", "2", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    ref = optimal_references(nominal_scenarios(3)[2])
    assert payload["solutions"]["minmax"]["value"] == ref.j_max
    assert payload["solutions"]["minsum"]["value"] == ref.j_sum
    assert [[tuple(c) for c in r] for r in payload["solutions"]["minsum"]["routes"]] == \
        [list(r) for r in ref.routes["minsum"]]
    assert main(["optimal", "--scenario-id", "2", "--objective", "minsum"]) == 0
    text = capsys.readouterr().out
    assert f"J_sum* = {ref.j_sum} [exact]" in text and "minmax" not in text


def test_optimal_command_heuristic_and_errors(capsys, tmp_path):
    assert main(["optimal", "--scenario-id", "0", "--targets", "16", "--exact-limit", "10",
                 "--iterations", "3", "--objective", "minmax", "--json"]) == 0
    sol = json.loads(capsys.readouterr().out)["solutions"]["minmax"]
    assert sol["method"] == "heuristic" and sol["lower_bound"] <= sol["value"]
    assert main(["optimal", "--scenario-id", "0", "--exact-limit", "30"]) == 2
    assert main(["optimal", "--scenarios", str(tmp_path / "missing.csv"), "--row", "0"]) == 2
    assert "error" in capsys.readouterr().err


def test_scale_conditions_are_kept_apart():
    small, large = generate_scenarios(19, 4, 6, 2), generate_scenarios(19, 4, 8, 2)
    frame = pd.DataFrame([
        dict(grid_size=19, n_robots=4, n_targets=n, scenario_id=1, s_max=40, s_sum=90, completed=True)
        for n in (6, 8)])
    out = add_optimal_columns(frame, list(small.scenarios) + list(large.scenarios))
    assert out.opt_j_sum.tolist() == [optimal_references(small[1]).j_sum, optimal_references(large[1]).j_sum]
