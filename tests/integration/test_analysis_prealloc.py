"""``mrtabench stats``/``report`` on a real pre-allocation results directory (slow: ~20 s)."""

import pandas as pd
import pytest

from mrtabench.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def prealloc_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("prealloc") / "results"
    assert main(["run", "prealloc", "--limit", "2", "--only", "acbba,dmchba,pi", "--no-progress",
                 "--out", str(out)]) == 0
    return out


def test_prealloc_stats_families(prealloc_dir, tmp_path):
    out = tmp_path / "stats.csv"
    assert main(["stats", str(prealloc_dir), "--out", str(out), "--n-boot", "300"]) == 0
    stats = pd.read_csv(out)
    counts = stats.groupby("analysis").size().to_dict()
    # 11 (treatment, target count) conditions: 5 at M10, 2 each at M5, M25, M50
    assert counts["mcnemar"] == 11 * 3
    assert counts["route_friedman"] == 11 * 2  # j_max and j_sum
    assert counts["c_term_wilcoxon"] == 3 * (4 + 1 + 1 + 1)
    for _, family in stats[stats.analysis == "c_term_wilcoxon"].groupby("family"):
        assert family.p_holm.ge(family.p - 1e-12).all()


def test_prealloc_report(prealloc_dir, tmp_path):
    html = tmp_path / "REPORT.html"
    assert main(["report", str(prealloc_dir), "--out", str(html), "--n-boot", "300"]) == 0
    text = html.read_text()
    assert "Pre-allocation summary" in text and "McNemar" in text and "prealloc_reliability" in text
    assert "asynchronous trial statistics: no trial records" in text
