"""Optimality gaps and bandwidth per method and condition.

See docs/reference_and_bandwidth.md.

Descriptive tables over records that carry the reference columns of
:mod:`mrtabench.reference` (``opt_ratio_max = S_max / J_max*``, ``opt_ratio_sum =
S_sum / J_sum*``; pre-allocation ``j / J*``) and the bus byte counts (``bytes_per_step``
beside ``m_step``). Records without those columns simply yield narrower tables, so
stores written before the columns existed still report.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .config import CONDITION_COLUMNS
from .frames import channel_label, objective_view
from .prealloc import prealloc_view

_RATIOS = {"minmax": ("opt_ratio_max", "S_max/J_max*"), "minsum": ("opt_ratio_sum", "S_sum/J_sum*")}
_ROUTE_RATIOS = {"minmax": ("opt_route_ratio_max", "j_max/J_max*"), "minsum": ("opt_route_ratio_sum", "j_sum/J_sum*")}


def _mean(series: pd.Series) -> float:
    values = pd.to_numeric(series, errors="coerce").dropna()
    return float(values.mean()) if len(values) else np.nan


def _median(series: pd.Series) -> float:
    values = pd.to_numeric(series, errors="coerce").dropna()
    return float(values.median()) if len(values) else np.nan


def optimality_table(trials: pd.DataFrame, view: str) -> pd.DataFrame:
    """Per method and condition of one objective view: ratio to the optimum and bandwidth.

    Columns: condition, method, trials (usable), ``ref`` (usable trials with a
    reference; ``exact`` of them exact), mean/median of the view's ratio, the share of
    trials that reached the optimum exactly, mean ``m_step``, mean ``bytes_per_step``
    and bytes per allocator publication.
    """
    if trials.empty:
        return pd.DataFrame()
    df = objective_view(trials, view)
    if "usable" in df.columns:
        df = df[df["usable"]]
    ratio, label = _RATIOS[view]
    has_ratio = ratio in df.columns and df[ratio].notna().any()
    has_bytes = "bytes_per_step" in df.columns and df["bytes_per_step"].notna().any()
    if df.empty or not (has_ratio or has_bytes):
        return pd.DataFrame()
    method = "method" if "method" in df.columns else "algorithm"
    rows = []
    for key, sub in df.groupby(list(CONDITION_COLUMNS) + [method], sort=True, dropna=False):
        cond = dict(zip(CONDITION_COLUMNS, key))
        row = {"channel": channel_label(cond["comm_model"], cond["comm_level"]),
               "g": int(cond["grid_size"]), "N": int(cond["n_robots"]), "M": int(cond["n_targets"]),
               "method": key[-1], "trials": len(sub)}
        if has_ratio:
            values = pd.to_numeric(sub[ratio], errors="coerce")
            row["ref"] = int(values.notna().sum())
            row["exact"] = int((sub.get("opt_method") == "exact").sum()) if "opt_method" in sub else 0
            row[f"mean {label}"] = _mean(values)
            row[f"median {label}"] = _median(values)
            row["at optimum"] = float((values.dropna() <= 1.0 + 1e-12).mean()) if values.notna().any() else np.nan
        row["mean M_step"] = _mean(sub["m_step"]) if "m_step" in sub else np.nan
        if has_bytes:
            row["mean B_step"] = _mean(sub["bytes_per_step"])
            alloc = pd.to_numeric(sub.get("m_alloc"), errors="coerce").sum() if "m_alloc" in sub else 0
            row["B per alloc msg"] = (float(pd.to_numeric(sub["bytes_alloc"], errors="coerce").sum()) / alloc
                                      if alloc else np.nan)
        rows.append(row)
    return pd.DataFrame(rows)


def route_gap_table(prealloc: pd.DataFrame, view: str) -> pd.DataFrame:
    """Pre-allocation route-cost gap of the converged allocations (viable records) per method."""
    ratio, label = _ROUTE_RATIOS[view]
    if prealloc.empty or ratio not in prealloc.columns:
        return pd.DataFrame()
    df = prealloc_view(prealloc, view)
    if df.empty or not df[ratio].notna().any():
        return pd.DataFrame()
    method = "method" if "method" in df.columns else "algorithm"
    rows = []
    for (treatment, m, name), sub in df.groupby(["treatment", "n_targets", method], sort=True):
        values = pd.to_numeric(sub[ratio], errors="coerce")
        rows.append({"treatment": treatment, "M": int(m), "method": name, "trials": len(sub),
                     "viable": int(sub["viable"].fillna(False).astype(bool).sum()),
                     f"mean {label}": _mean(values), f"median {label}": _median(values),
                     "at optimum": float((values.dropna() <= 1.0 + 1e-12).mean()) if values.notna().any() else np.nan})
    return pd.DataFrame(rows)


def optimality_section(page, analysis) -> None:
    """The report section: optimality gaps and bandwidth (``page`` is the report's page)."""
    trials, prealloc = analysis.trials, analysis.prealloc
    tables = {view: optimality_table(trials, view) for view in _RATIOS}
    routes = {view: route_gap_table(prealloc, view) for view in _ROUTE_RATIOS}
    if all(t.empty for t in tables.values()) and all(t.empty for t in routes.values()):
        page.missing.append("optimality gaps and bandwidth: records carry neither references "
                            "(references.parquet) nor byte counts")
        return
    page.h(2, "Optimality gap and bandwidth")
    page.p("Realized travel over the centralized optimum of the same layout (exact dynamic programming; "
           "heuristic value where noted in 'exact'), completed trials only; bandwidth as wire bytes per "
           "team step beside publications per step.")
    for view, table in tables.items():
        if table.empty:
            continue
        if not any(c.startswith("mean S_") for c in table.columns):
            page.missing.append(f"optimality gap ({view} view): no references stored for these scenarios")
        page.table(table, f"optimality_{view}", f"{'MinMax' if view == 'minmax' else 'MinSum'} view: "
                                                 f"optimality ratio and bandwidth")
    for view, table in routes.items():
        page.table(table, f"prealloc_route_gap_{view}", f"Pre-allocation route-cost gap ({view} view)")
