"""Cross-condition summaries: condition leads, top-two placements and Holm-corrected
pairwise wins per method (docs/benchmark.md, "Statistics").

A method *leads* a condition when its mean outcome over the complete blocks is the best
(ties share the lead); it is *top-two* when its rank is 1 or 2. A *corrected win* is a
pairwise Wilcoxon test of its family with Holm-adjusted ``p < alpha`` whose
rank-biserial correlation favours the method.
"""

from __future__ import annotations

import pandas as pd

from .config import get_outcome


def pairwise_wins(tests: pd.DataFrame, alpha: float = 0.05) -> pd.DataFrame:
    """Corrected wins and losses per (view, outcome, condition, method)."""
    pairs = tests[(tests["analysis"] == "wilcoxon") & (tests["p_holm"] < alpha)]
    rows = []
    for row in pairs.itertuples(index=False):
        lower = get_outcome(row.outcome).lower_is_better
        a_better = (row.effect_size < 0) == lower
        if row.effect_size == 0:
            continue
        winner, loser = (row.method_a, row.method_b) if a_better else (row.method_b, row.method_a)
        base = dict(view=row.view, outcome=row.outcome, condition=row.condition)
        rows += [dict(base, method=winner, wins=1, losses=0), dict(base, method=loser, wins=0, losses=1)]
    if not rows:
        return pd.DataFrame(columns=["view", "outcome", "condition", "method", "wins", "losses"])
    return pd.DataFrame(rows).groupby(["view", "outcome", "condition", "method"], as_index=False).sum()


def method_summary(summary: pd.DataFrame, tests: pd.DataFrame, view: str, outcome: str,
                   conditions=None, extra_outcomes=("m_step",), alpha: float = 0.05) -> pd.DataFrame:
    """Per method over the selected conditions: mean of condition means, leads, top-two, wins.

    Args:
        summary, tests: frames of :class:`trials.TrialAnalysis`.
        conditions: condition keys to include (default: every non-ideal condition).
        extra_outcomes: outcomes whose mean of condition means is added as a column.
    """
    sel = summary[(summary["view"] == view)]
    if conditions is None:
        conditions = sorted(sel.loc[sel["comm_model"] != "ideal", "condition"].unique())
    sel = sel[sel["condition"].isin(list(conditions))]
    main = sel[sel["outcome"] == outcome]
    if main.empty:
        return pd.DataFrame(columns=["method", "conditions", f"mean_{outcome}", "leads", "top_two", "wins"])
    out = main.groupby("method").agg(conditions=("condition", "nunique"), mean=("mean", "mean"),
                                     leads=("rank", lambda r: int((r == 1).sum())),
                                     top_two=("rank", lambda r: int((r <= 2).sum())))
    out = out.rename(columns={"mean": f"mean_{outcome}"})
    wins = pairwise_wins(tests, alpha)
    wins = wins[(wins["view"] == view) & (wins["outcome"] == outcome) & wins["condition"].isin(list(conditions))]
    out["wins"] = wins.groupby("method")["wins"].sum().reindex(out.index).fillna(0).astype(int)
    for extra in extra_outcomes:
        values = sel[sel["outcome"] == extra].groupby("method")["mean"].mean()
        out[f"mean_{extra}"] = values.reindex(out.index)
    ascending = get_outcome(outcome).lower_is_better
    return out.reset_index().sort_values([f"mean_{outcome}"], ascending=ascending, ignore_index=True)
