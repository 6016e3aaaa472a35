"""Rankings per scenario set: does an allocator ranking survive obstacle maps?

A campaign whose scenario sets are different worlds (the ``maps`` campaign: the empty
19x19 grid, random obstacles, rooms, a warehouse) is summarised per set and channel:

* the **ranking**: mean outcome (``S_max`` in the MinMax view, ``S_sum`` in the MinSum
  view) over the complete blocks (scenarios every method completed), rank 1 = best;
* the **condition-best deviation**: ``100 * (mean / best mean - 1)`` in percent;
* the **optimality gap** ``S/J*`` when the records carry reference columns
  (``mrtabench references``: the exact solver on the same map);
* the **Spearman** rank correlation of each set's ranking with the reference set's
  ranking under the same channel: by default the empty map (the set with the smallest
  grid, which on the ``maps`` campaign is the nominal 19x19 layout set).

Sets are told apart by the records' ``scenario_set`` column; their grid sizes must
differ (conditions pair on ``grid_size``) or they must run in separate campaign parts.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from .frames import channel_label, objective_view

_OUTCOMES = {"minmax": ("s_max", "opt_ratio_max", "S_max/J_max*"),
             "minsum": ("s_sum", "opt_ratio_sum", "S_sum/J_sum*")}


def _usable(trials: pd.DataFrame) -> pd.DataFrame:
    df = trials
    if "usable" in df.columns:
        df = df[df["usable"]]
    else:
        df = df[df["completed"].astype(bool)]
    return df


def set_rankings(trials: pd.DataFrame, view: str) -> pd.DataFrame:
    """One row per (scenario set, channel, method): blocks, mean, rank, deviation, gap."""
    if trials.empty or "scenario_set" not in trials.columns:
        return pd.DataFrame()
    outcome, ratio, label = _OUTCOMES[view]
    df = _usable(objective_view(trials, view))
    method = "method" if "method" in df.columns else "algorithm"
    rows = []
    for (set_id, model, level), sub in df.groupby(["scenario_set", "comm_model", "comm_level"], sort=True):
        methods = sorted(sub[method].unique())
        per_scenario = sub.groupby("scenario_id")[method].nunique()
        blocks = per_scenario.index[per_scenario == len(methods)]
        sub = sub[sub["scenario_id"].isin(blocks)]
        if sub.empty:
            continue
        means = sub.groupby(method)[outcome].mean()
        best = float(means.min())
        ranks = means.rank(method="min")
        gaps = (sub.groupby(method)[ratio].mean() if ratio in sub.columns and sub[ratio].notna().any()
                else pd.Series(np.nan, index=means.index))
        for name in methods:
            rows.append({"set": set_id, "grid": int(sub["grid_size"].iloc[0]),
                         "channel": channel_label(model, level), "method": name, "blocks": len(blocks),
                         f"mean {outcome}": float(means[name]), "rank": int(ranks[name]),
                         "dev from best %": 100.0 * (float(means[name]) / best - 1.0) if best else np.nan,
                         f"mean {label}": float(gaps.get(name, np.nan))})
    return pd.DataFrame(rows)


def reference_set(rankings: pd.DataFrame) -> str | None:
    """The set others are compared with: the one with the smallest grid (ties: first name)."""
    if rankings.empty:
        return None
    sets = rankings.drop_duplicates("set").sort_values(["grid", "set"])
    return str(sets["set"].iloc[0])


def ranking_agreement(rankings: pd.DataFrame, reference: str | None = None) -> pd.DataFrame:
    """Spearman rho of each set's method means against the reference set's, per channel."""
    reference = reference or reference_set(rankings)
    if reference is None:
        return pd.DataFrame()
    mean_col = next(c for c in rankings.columns if c.startswith("mean s_"))
    rows = []
    for (set_id, channel), sub in rankings.groupby(["set", "channel"], sort=True):
        if set_id == reference:
            continue
        ref = rankings[(rankings["set"] == reference) & (rankings["channel"] == channel)]
        joined = sub.merge(ref, on="method", suffixes=("", "_ref"))
        if len(joined) < 3:
            continue
        rho, p = spearmanr(joined[mean_col], joined[f"{mean_col}_ref"])
        top = joined.sort_values("rank")["method"].iloc[0]
        top_ref = joined.sort_values("rank_ref")["method"].iloc[0]
        rows.append({"set": set_id, "channel": channel, "reference": reference, "methods": len(joined),
                     "spearman_rho": float(rho), "p": float(p), "best": top, "best on reference": top_ref})
    return pd.DataFrame(rows)


def wide_ranks(rankings: pd.DataFrame) -> pd.DataFrame:
    """Method x (set, channel) rank table for reading at a glance."""
    if rankings.empty:
        return pd.DataFrame()
    wide = rankings.pivot_table(index="method", columns=["set", "channel"], values="rank", aggfunc="first")
    wide.columns = [f"{s} | {c}" for s, c in wide.columns]
    return wide.reset_index()


def maps_section(page, analysis) -> None:
    """The report section, shown when the trial records hold two or more scenario sets."""
    trials = analysis.trials
    if trials.empty or "scenario_set" not in trials.columns or trials["scenario_set"].nunique() < 2:
        return
    page.h(2, "Rankings per scenario set (maps)")
    page.p("Per scenario set (world) and channel: mean outcome over the complete blocks, rank (1 = best), "
           "deviation from the condition's best method, and the optimality gap against the exact solver on "
           "the same map when references are stored. Spearman: each set's method means against the "
           "reference set's (the smallest grid, the empty nominal map in the maps campaign).")
    for view in _OUTCOMES:
        table = set_rankings(trials, view)
        if table.empty:
            continue
        title = "MinMax" if view == "minmax" else "MinSum"
        page.table(wide_ranks(table), f"map_ranks_{view}", f"{title} view: rank per set and channel")
        page.table(table, f"map_rankings_{view}", f"{title} view: means, condition-best deviation and S/J*")
        agreement = ranking_agreement(table)
        if not agreement.empty:
            page.table(agreement, f"map_agreement_{view}", f"{title} view: Spearman agreement with the "
                                                          f"{agreement['reference'].iloc[0]} ranking")
