"""A completed campaign stores its optimal references; the analysis joins them."""

import numpy as np
import pandas as pd
import pytest

from mrtabench.analysis.load import load_campaigns
from mrtabench.analysis.optimality import optimality_table, route_gap_table
from mrtabench.analysis.frames import prepare_trials
from mrtabench.campaigns import load_config
from mrtabench.campaigns.runner import run_campaign
from mrtabench.cli import main
from mrtabench.reference import REFERENCES_FILE, load_references, optimal_references
from mrtabench.reference.columns import add_route_gap_columns
from mrtabench.scenarios import generate_scenarios

from .campaign_helpers import InProcessExecutor

CONFIG = """[campaign]
name = "refs"
shard_size = 3
[[scenarios]]
grid = 19
robots = 4
targets = [6, 16]
trials = 3
[[algorithms]]
name = "cbaa"
[[algorithms]]
name = "dmchba"
[[conditions]]
model = "ideal"
[[conditions]]
model = "bernoulli"
severity = [25]
"""


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    root = tmp_path_factory.mktemp("refs")
    path = root / "refs.toml"
    path.write_text(CONFIG)
    out = root / "out"
    summary = run_campaign(load_config(path), out, executor=InProcessExecutor(), progress=False)
    return path, out, summary


def test_complete_campaign_writes_exact_references_only(campaign):
    _, out, summary = campaign
    assert summary.complete and out / REFERENCES_FILE in summary.outputs
    table = load_references(out)
    assert set(table["n_targets"]) == {6}  # 16 targets exceed the exact limit: left to --heuristic
    assert len(table) == 3 and (table["opt_method"] == "exact").all()
    for row in table.itertuples():
        ref = optimal_references(generate_scenarios(19, 4, 6, 3)[row.scenario_id])
        assert (row.opt_j_max, row.opt_j_sum) == (ref.j_max, ref.j_sum)


def test_loader_joins_references_and_ratios(campaign):
    _, out, _ = campaign
    trials = load_campaigns([out]).trials
    small, large = trials[trials.n_targets == 6], trials[trials.n_targets == 16]
    assert small["opt_j_max"].notna().all() and large["opt_j_max"].isna().all()
    done = small[small.completed]
    assert np.allclose(done["opt_ratio_max"], done["s_max"] / done["opt_j_max"])
    assert (done["opt_ratio_max"] >= 1).all() and (done["opt_ratio_sum"] >= 1).all()
    table = optimality_table(prepare_trials(trials), "minmax")
    assert set(table["method"]) == {"cbaa", "dmchba"}
    six = table[table["M"] == 6]
    assert (six["ref"] == six["trials"]).all() and (six["mean S_max/J_max*"] >= 1).all()
    assert table["mean B_step"].notna().all()
    assert table[table["M"] == 16]["mean S_max/J_max*"].isna().all()


def test_references_command_adds_heuristic_rows_then_is_idempotent(campaign, capsys):
    path, out, _ = campaign
    assert main(["references", str(path), "--out", str(out), "--heuristic", "--iterations", "5"]) == 0
    assert "3 heuristic" in capsys.readouterr().out
    table = load_references(out)
    large = table[table["n_targets"] == 16]
    assert len(large) == 3 and (large["opt_method"] == "heuristic").all()
    assert (large["opt_j_max_lb"] <= large["opt_j_max"]).all()
    assert main(["references", str(path), "--out", str(out)]) == 0
    assert "already covers" in capsys.readouterr().out
    assert main(["references", str(path), "--out", str(out / "missing")]) == 2


def test_route_gap_columns_for_preallocation_records():
    table = pd.DataFrame([dict(grid_size=19, n_robots=4, n_targets=6, scenario_id=0, opt_j_max=10, opt_j_sum=30,
                               opt_j_max_lb=10, opt_j_sum_lb=30, opt_method="exact")])
    records = pd.DataFrame([
        dict(algorithm="cbaa", objective="shared", treatment="ideal", n_targets=6, scenario_id=0,
             viable=True, stable=True, j_max=12, j_sum=33),
        dict(algorithm="pi", objective="minmax", treatment="ideal", n_targets=6, scenario_id=0,
             viable=False, stable=False, j_max=0, j_sum=0),
    ])
    out = add_route_gap_columns(records, table)
    assert out.loc[0, "opt_route_ratio_max"] == pytest.approx(1.2)
    assert out.loc[0, "opt_route_ratio_sum"] == pytest.approx(1.1)
    assert np.isnan(out.loc[1, "opt_route_ratio_max"])
    gaps = route_gap_table(out.assign(method=out["algorithm"]), "minmax")
    assert gaps.set_index("method").loc["cbaa", "mean j_max/J_max*"] == pytest.approx(1.2)


def test_report_shows_optimality_and_bandwidth(campaign, tmp_path):
    from mrtabench.analysis.config import AnalysisConfig
    from mrtabench.analysis.report import build_report
    from mrtabench.analysis.run import analyse
    _, out, _ = campaign
    data = load_campaigns([out])
    analysis = analyse(data.trials, data.prealloc, AnalysisConfig(n_boot=200))
    build_report(analysis, tmp_path / "report.html", data.manifests)
    text = (tmp_path / "report.html").read_text()
    assert "Optimality gap and bandwidth" in text and "S_max/J_max*" in text and "B_step" in text
    exported = pd.read_csv(tmp_path / "report_files" / "tables" / "optimality_minmax.csv")
    assert exported["mean S_max/J_max*"].dropna().ge(1).all()
