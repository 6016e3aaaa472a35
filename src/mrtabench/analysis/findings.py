"""Short findings, in words, for the top of the report.

A reader opening a report first wants to know who did best and how sure that is. These
sentences are computed from the same tables the report shows further down (the
impaired-condition summary, the per-condition means, the pre-allocation summary), so
they never say more than those tables; each names the table it comes from.
"""

from __future__ import annotations

import pandas as pd

from . import tables as tb
from .config import PRIMARY_OUTCOME
from .frames import at_primary_cell

_VIEW_NAME = {"minmax": "MinMax", "minsum": "MinSum"}


def _ranked(table: pd.DataFrame, column: str, n: int = 3) -> str:
    top = table.sort_values(column, ascending=False, kind="stable").head(n)
    return ", ".join(f"{row.method} {int(getattr(row, column))}" for row in top.itertuples(index=False)
                     if getattr(row, column) > 0) or "none"


def impaired_findings(analysis, view: str) -> list[str]:
    """Leader, leads, top-two and corrected wins of one objective view over the degraded conditions."""
    table = tb.impaired_summary(analysis, view)
    if table.empty:
        return []
    outcome = PRIMARY_OUTCOME[view]
    mean_col, n = f"mean {outcome}", int(table["impaired conditions"].max())
    best = table.iloc[0]
    runner = f"; next {table.iloc[1]['method']} ({table.iloc[1][mean_col]:.2f})" if len(table) > 1 else ""
    renamed = table.rename(columns={"top-two": "top_two", "corrected wins": "wins"})
    return [
        f"{_VIEW_NAME[view]} ({outcome}, lower is better), over {n} degraded conditions: lowest mean "
        f"{best['method']} ({best[mean_col]:.2f}){runner}.",
        f"{_VIEW_NAME[view]} condition leads: {_ranked(renamed, 'leads')}; top-two places: "
        f"{_ranked(renamed, 'top_two')}.",
        f"{_VIEW_NAME[view]} significant pairwise wins (Wilcoxon, Holm-corrected p < {analysis.config.alpha:g}): "
        f"{_ranked(renamed, 'wins')}.",
    ]


def ideal_findings(analysis, view: str) -> list[str]:
    """Best method under ideal communication at the main scale, with its mean and CI."""
    if analysis.trial is None or analysis.trial.summary.empty:
        return []
    outcome = PRIMARY_OUTCOME[view]
    s = analysis.trial.summary
    s = s[at_primary_cell(s) & (s["view"] == view) & (s["outcome"] == outcome) & (s["comm_model"] == "ideal")]
    if s.empty:
        return []
    best = s.sort_values(["mean", "method"], kind="stable").iloc[0]
    return [f"{_VIEW_NAME[view]} under ideal communication: lowest mean {outcome} {best['method']} "
            f"({best['mean']:.2f}, 95% CI {best['ci_low']:.2f}-{best['ci_high']:.2f})."]


def prealloc_findings(analysis) -> list[str]:
    """Most often stable method per pre-allocation treatment at the main target count."""
    rel = analysis.reliability
    if rel is None or rel.empty:
        return []
    counts = sorted(rel["n_targets"].unique())
    main = 10 if 10 in counts else counts[0]
    out = []
    for treatment, rows in rel[rel["n_targets"] == main].groupby("treatment", sort=False):
        share = rows["stable"] / rows["trials"].where(rows["trials"] > 0)
        best = rows.loc[share.idxmax()] if share.notna().any() else None
        if best is not None:
            out.append(f"Pre-allocation, {treatment} ({main} targets): most often stable {best['method']} "
                       f"({int(best['stable'])}/{int(best['trials'])}).")
    return out


def findings(analysis) -> list[str]:
    """Every finding the records support, in reading order."""
    out: list[str] = []
    for view in PRIMARY_OUTCOME:
        out += impaired_findings(analysis, view)
    for view in PRIMARY_OUTCOME:
        out += ideal_findings(analysis, view)
    out += prealloc_findings(analysis)
    return out
