"""Computation studies: descriptive, plus one rank-agreement test.

The campaigns are in docs/benchmark.md, "Campaigns"; the tests in "Statistics".

* Execution-integrated computation of complete ideal missions: per method and target
  load, the median team allocator time ``C_mission`` (``alloc_time_s``: all allocator
  work, entry point, message handling, flush and hooks), its entry-point share
  (``alloc_entry_time_s``, where the records carry it) and calls ``N_C``
  (``alloc_calls``); only timed records (``alloc_time_s`` not NaN) count.
* Static vs asynchronous computation: at each target count both campaigns share, the
  Spearman rank correlation between the methods' median pre-allocation ``C_term``
  (ideal treatment) and their median ``C_mission``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from .frames import objective_view
from .prealloc import prealloc_view
from .trials import TEST_COLUMNS


def mission_computation(trials: pd.DataFrame, view: str = "minmax") -> pd.DataFrame:
    """Median ``C_mission`` and ``N_C`` per method and target count over timed ideal missions."""
    recs = objective_view(trials, view)
    recs = recs[(recs["comm_model"] == "ideal") & recs["usable"] & recs["alloc_time_s"].notna()]
    if recs.empty:
        return pd.DataFrame(columns=["method", "n_targets", "n_robots", "grid_size", "missions",
                                     "median_c_mission_s", "median_calls", "median_time_per_call_s"])
    grouped = recs.groupby(["method", "n_targets", "n_robots", "grid_size"], sort=True)
    out = grouped.agg(missions=("alloc_time_s", "size"), median_c_mission_s=("alloc_time_s", "median"),
                      median_calls=("alloc_calls", "median")).reset_index()
    per_call = recs["alloc_time_s"] / recs["alloc_calls"].where(recs["alloc_calls"] > 0)
    keys = [recs[c] for c in ("method", "n_targets", "n_robots", "grid_size")]
    out["median_time_per_call_s"] = per_call.groupby(keys).median().to_numpy()
    if "alloc_entry_time_s" in recs:
        out["median_c_entry_s"] = recs["alloc_entry_time_s"].groupby(keys).median().to_numpy()
    return out


def static_async_agreement(prealloc: pd.DataFrame, trials: pd.DataFrame) -> pd.DataFrame:
    """Spearman agreement of method rankings by static ``C_term`` and asynchronous ``C_mission``."""
    mission = mission_computation(trials, "minmax")
    static = prealloc_view(prealloc, "minmax")
    static = static[static["comm_model"] == "ideal"].groupby(["method", "n_targets"])["c_term_s"].median()
    rows = []
    if mission.empty or static.empty:
        return pd.DataFrame(columns=list(TEST_COLUMNS))
    asynchronous = mission.groupby(["method", "n_targets"])["median_c_mission_s"].median()
    for m in sorted(set(static.index.get_level_values(1)) & set(asynchronous.index.get_level_values(1))):
        s, a = static.xs(m, level=1), asynchronous.xs(m, level=1)
        common = sorted(set(s.index) & set(a.index))
        if len(common) >= 3:
            res = stats.spearmanr(s[common].to_numpy(), a[common].to_numpy())
            rho, p, note = float(res.statistic), float(res.pvalue), ""
        else:
            rho, p, note = np.nan, np.nan, "needs at least three common methods"
        rows.append(dict(analysis="spearman_static_async", outcome="c_term_s~alloc_time_s", view="minmax",
                         family="spearman_static_async", condition=f"ideal|M{int(m)}", comm_model="ideal",
                         n_targets=int(m), method_a=",".join(common), method_b="", n_blocks=len(common),
                         n_dropped=0, statistic=rho, p=p, effect_size=rho, effect_name="spearman_rho",
                         note=note))
    out = pd.DataFrame(rows).reindex(columns=list(TEST_COLUMNS))
    return out
