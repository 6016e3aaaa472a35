"""Tables (CSV/LaTeX export) and figure functions (take and return an Axes)."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes

from mrtabench.analysis import figures as fg
from mrtabench.analysis import tables as tb
from mrtabench.analysis.config import AnalysisConfig
from mrtabench.analysis.run import analyse
from mrtabench.analysis.synthetic import synthetic_prealloc, synthetic_trials


@pytest.fixture(scope="module")
def analysis():
    settings = (("cbaa", "shared"), ("acbba", "shared"), ("dga", "minmax"), ("dga", "minsum"))
    trials = pd.concat([
        synthetic_trials(settings, n_scenarios=5, families=("bernoulli", "rayleigh"), slopes={"dga": 0.01}),
        synthetic_trials(settings, n_scenarios=5, families=("bernoulli",), severities=(0, 25), grid_size=14,
                         n_robots=3, seed=2),
        synthetic_trials(settings, n_scenarios=5, families=(), severities=(0,), n_targets=25, seed=3)])
    config = AnalysisConfig(n_boot=200, outcomes=("s_max", "s_sum", "m_step"))
    return analyse(trials, synthetic_prealloc(n_scenarios=8, target_counts=(5, 10)), config)


def test_to_latex_escapes_and_formats():
    df = pd.DataFrame({"method": ["a_b", "x&y"], "mean s_max": [1.23456, np.nan], "n": [3, 4]})
    tex = tb.to_latex(df, "S_max 50% table", "tab:x")
    assert r"\begin{tabular}{lrr}" in tex and r"\toprule" in tex and r"\bottomrule" in tex
    assert r"a\_b & 1.235 & 3 \\" in tex and r"x\&y & -- & 4 \\" in tex
    assert r"\caption{S\_max 50\% table}" in tex and r"\label{tab:x}" in tex


def test_export_writes_csv_and_tex(tmp_path, analysis):
    table = tb.impaired_summary(analysis, "minmax")
    csv, tex = tb.export_table(table, tmp_path, "impaired")
    pd.testing.assert_frame_equal(pd.read_csv(csv), table, check_dtype=False)
    assert tex.read_text().count(r"\\") == len(table) + 1


def test_impaired_summary_uses_the_main_scale(analysis):
    table = tb.impaired_summary(analysis, "minmax")
    assert set(table["method"]) == {"cbaa", "acbba", "dga"}
    assert set(table["impaired conditions"]) == {16}  # 8 Bernoulli + 8 Rayleigh at g19|N4|M10
    assert table["mean s_max"].is_monotonic_increasing


def test_summary_tables_have_their_rows(analysis):
    wide = tb.condition_means_wide(analysis, "s_max", "minmax")
    assert wide["condition"].iloc[0].startswith("ideal") and "[" in wide["cbaa"].iloc[0]
    pre = tb.prealloc_summary(analysis)
    assert len(pre) == 2 * 5 * 5 and pre["stable"].str.endswith("/8").all()
    dup = tb.duplicates_gini(analysis)
    assert set(dup["channel"]) == {"ideal", "Bernoulli", "Rayleigh"}
    assert not tb.degradation_table(analysis, "minmax", "s_max").empty


def _figure_axes(n=1):
    fig, axes = fg.new_figure(n)
    return fig, axes


def test_every_figure_function_draws_on_and_returns_its_axes(analysis):
    s, rel, comp = analysis.trial.summary, analysis.reliability, analysis.computation
    calls = [
        (fg.plot_severity, (s, "minmax", "s_max", "bernoulli")),
        (fg.plot_tradeoff, (s, "minmax")),
        (fg.plot_degradation_heatmap, (analysis.trial.degradation, "minmax", "s_max", "prda")),
        (fg.plot_prealloc_bars, (rel, 10)),
        (fg.plot_c_term, (rel, "treatment", 10)),
        (fg.plot_c_term, (rel, "n_targets")),
        (fg.plot_computation, (comp, "median_calls")),
        (fg.plot_scale_heatmap, (s, "minmax", "cbaa")),
    ]
    for function, args in calls:
        fig, (ax,) = _figure_axes()
        assert function(ax, *args) is ax
        assert isinstance(ax, Axes)
        drawn = len(ax.lines) + len(ax.collections) + len(ax.patches) + len(ax.images)
        assert drawn > 0, function.__name__
    fig, (ax,) = _figure_axes()
    fg.plot_severity(ax, s, "minmax", "s_max", "rayleigh")
    assert len(ax.lines) == 3 and list(ax.lines[0].get_xdata()) == [0, 5, 10, 20, 30, 40, 50, 60, 70]
    fig, (ax,) = _figure_axes()
    fg.plot_c_term(ax, rel, "n_targets")
    assert ax.get_yscale() == "log"
    with pytest.raises(ValueError):
        fg.plot_c_term(ax, rel, "colour")


def test_no_pyplot_state_is_touched():
    import sys
    import matplotlib
    fig, (ax,) = _figure_axes()
    assert "matplotlib.pyplot" not in sys.modules or not matplotlib.pyplot.get_fignums()
