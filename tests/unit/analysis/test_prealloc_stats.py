"""Pre-allocation statistics: McNemar on a hand table, Holm families, route quality, C_term."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from mrtabench.analysis.config import AnalysisConfig
from mrtabench.analysis.paired import holm
from mrtabench.analysis.prealloc import (c_term_tests, mcnemar_tests, prealloc_view, prepare_prealloc,
                                         reliability_table, route_quality_tests)
from mrtabench.analysis.synthetic import PREALLOC_COLUMNS, synthetic_prealloc

CONFIG = AnalysisConfig(n_boot=500)


def hand_records(stable_a, stable_b, stable_c=None):
    rows = []
    for method, stable in (("acbba", stable_a), ("pi", stable_b), ("hipc", stable_c)):
        if stable is None:
            continue
        for sid, s in enumerate(stable):
            rows.append(dict(campaign="t", trial_id=f"{method}/{sid}", algorithm=method, objective="shared",
                             treatment="ideal", comm_model="ideal", comm_level=0.0, n_targets=10, scenario_id=sid,
                             viable=bool(s), stable=bool(s), first_viable_round=1, stable_round=14, rounds=14,
                             c_term_s=0.01, messages_sent=1, messages_delivered=1, messages_dropped=0,
                             j_max=20.0 + sid + (0.5 if method == "pi" else 0.0), j_sum=60.0 + sid))
    return prepare_prealloc(pd.DataFrame(rows, columns=list(PREALLOC_COLUMNS)))


def test_mcnemar_on_a_hand_table():
    # both stable 10, only a 8, only b 2, neither 5: exact p = 2 P(X <= 2 | 10, 1/2) = 2 * 56 / 1024
    a = [1] * 10 + [1] * 8 + [0] * 2 + [0] * 5
    b = [1] * 10 + [0] * 8 + [1] * 2 + [0] * 5
    (row,) = mcnemar_tests(hand_records(a, b), CONFIG)
    assert row["p"] == pytest.approx(2 * 56 / 1024)
    assert row["p"] == pytest.approx(stats.binomtest(2, 10, 0.5).pvalue)
    assert row["statistic"] == 2.0 and row["n_blocks"] == 25
    assert row["estimate"] == pytest.approx((18 - 12) / 25)
    assert row["ci_low"] < row["estimate"] < row["ci_high"]
    assert "discordant 8/2" in row["note"]


def test_mcnemar_holm_within_condition_and_no_discordance():
    rng = np.random.default_rng(1)
    a, b, c = (rng.random(40) < p for p in (0.9, 0.5, 0.9))
    rows = mcnemar_tests(hand_records(a, b, c), CONFIG)
    assert len(rows) == 3
    np.testing.assert_allclose([r["p_holm"] for r in rows], holm([r["p"] for r in rows]))
    same = mcnemar_tests(hand_records(a, a), CONFIG)[0]
    assert (same["p"], same["note"]) == (1.0, "no discordant pairs; discordant 0/0")


def test_route_quality_uses_common_and_pairwise_stable_subsets():
    a = [1, 1, 1, 0, 1, 1, 1, 1, 1, 1]
    b = [1, 1, 0, 1, 1, 1, 1, 1, 1, 1]
    c = [1, 0, 1, 1, 1, 1, 1, 1, 1, 1]
    rows = route_quality_tests(hand_records(a, b, c), "minmax", CONFIG)
    omni = rows[0]
    assert omni["analysis"] == "route_friedman" and omni["n_blocks"] == 7 and omni["n_dropped"] == 3
    pairs = {(r["method_a"], r["method_b"]): r for r in rows[1:]}
    assert pairs[("acbba", "pi")]["n_blocks"] == 8  # stable for both: all but scenarios 2 and 3
    assert pairs[("acbba", "pi")]["estimate"] == pytest.approx(-0.5)  # pi's routes are 0.5 longer
    assert pairs[("acbba", "pi")]["effect_size"] == -1.0


def test_c_term_ratio_and_holm_across_treatments():
    df = prepare_prealloc(synthetic_prealloc(("acbba", "pi"), n_scenarios=30, seed=4))
    rows = c_term_tests(df, CONFIG)
    assert len(rows) == 8  # two methods x four degraded treatments
    for row in rows:  # loss doubles C_term in the synthetic model
        assert row["ci_low"] < 2.0 < row["ci_high"] and row["p"] < 1e-6
    acbba = [r for r in rows if r["method_a"] == "acbba"]
    np.testing.assert_allclose([r["p_holm"] for r in acbba], holm([r["p"] for r in acbba]))


def test_views_and_reliability_counts():
    df = prepare_prealloc(synthetic_prealloc(n_scenarios=12, seed=5))
    mm, ms = prealloc_view(df, "minmax"), prealloc_view(df, "minsum")
    assert set(mm.loc[mm.algorithm == "dga", "objective"]) == {"minmax"}
    assert set(ms.loc[ms.algorithm == "dga", "objective"]) == {"minsum"}
    assert set(ms.loc[ms.algorithm == "pi", "objective"]) == {"shared"}
    rel = reliability_table(df)
    assert len(rel) == 5 * 5
    first = rel.iloc[0]
    sub = mm[(mm.treatment == first.treatment) & (mm.method == first.method)]
    assert first.stable == sub.stable.sum() and first.viable == sub.viable.sum() and first.trials == 12
    assert rel.treatment.iloc[0] == "ideal"
