"""Degradation summaries over a severity trajectory: PRDS and PRDA.

Definitions: docs/benchmark.md, "Statistics".

For an outcome ``Y`` of method ``a`` in trial (scenario) ``t`` at severity ``q``,
``Z = log(Y + c_m)``.

* **PRDS** (per-severity relative degradation slope): OLS fit ``Z = alpha + beta q``
  per method and trial, ``PRDS = 100 (exp(beta) - 1)``, the % change of ``Y`` per
  severity point. The method-level value is the mean over trials with a two-sided
  Student-t interval.
* **PRDA** (relative degradation area): ``D(q) = [Z_a(q) - Zbar(q)] - [Z_a(0) - Zbar(0)]``
  with ``Zbar`` the mean over methods in the same trial and severity, and
  ``PRDA = 100 / (q_max - q_0) * trapz_q D`` (``100/70`` on the severity grid). Negative
  PRDA: the method's position relative to the field improves as the channel degrades.
  The method-level value is the trial mean with a paired-trial percentile bootstrap CI.

Both need complete trajectories: every severity, every method, completed trials.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from .bootstrap import percentile_interval, resample_counts, resampled_means
from .config import SEVERITIES


@dataclass(frozen=True)
class Trajectories:
    """Outcome values ``Y[trial, method, severity]`` of complete trajectories only.

    Attributes:
        values: array ``(n_trials, n_methods, n_severities)``.
        scenarios: the trials' ``scenario_id`` (axis 0).
        methods: axis 1.
        severities: axis 2 (ascending, first is 0 = ideal).
        dropped: ``scenario_id, reason, detail`` of trials left out.
    """

    values: np.ndarray
    scenarios: np.ndarray
    methods: tuple[str, ...]
    severities: np.ndarray
    dropped: pd.DataFrame

    @property
    def n_trials(self) -> int:
        return int(self.values.shape[0])


def log_outcome(values: np.ndarray, offset: float) -> np.ndarray:
    """``log(Y + c_m)``; raises ValueError where ``Y + c_m <= 0`` (the log is undefined)."""
    shifted = np.asarray(values, dtype=float) + offset
    if np.any(shifted <= 0):
        raise ValueError(f"log(Y + {offset:g}) undefined: outcome values <= {-offset:g} present; "
                         "use a positive offset c_m for outcomes that may be 0")
    return np.log(shifted)


def prds_per_trial(z: np.ndarray, severities) -> np.ndarray:
    """PRDS of every ``(trial, method)`` from ``z[..., severity]`` (OLS slope on severity)."""
    q = np.asarray(severities, dtype=float)
    qc = q - q.mean()
    beta = (z - z.mean(axis=-1, keepdims=True)) @ qc / (qc @ qc)
    return 100.0 * (np.exp(beta) - 1.0)


def prda_per_trial(z: np.ndarray, severities) -> np.ndarray:
    """PRDA of every ``(trial, method)`` from ``z[trial, method, severity]``."""
    q = np.asarray(severities, dtype=float)
    rel = z - z.mean(axis=1, keepdims=True)
    d = rel - rel[..., :1]
    return 100.0 / (q[-1] - q[0]) * np.trapezoid(d, q, axis=-1)


def t_interval(samples: np.ndarray, confidence: float = 0.95):
    """Mean, two-sided Student-t interval and one-sample t-test p (H0: mean 0) per column."""
    x = np.asarray(samples, dtype=float)
    n = x.shape[0]
    mean = x.mean(axis=0)
    if n < 2:
        nan = np.full(mean.shape, np.nan)
        return mean, nan, nan, nan
    se = x.std(axis=0, ddof=1) / np.sqrt(n)
    half = stats.t.ppf(0.5 + confidence / 2.0, n - 1) * se
    with np.errstate(divide="ignore", invalid="ignore"):
        p = stats.ttest_1samp(x, 0.0, axis=0).pvalue
    return mean, mean - half, mean + half, np.asarray(p, dtype=float)


def trajectories(df: pd.DataFrame, outcome: str, family: str, methods=None,
                 severities=SEVERITIES) -> Trajectories:
    """Complete severity trajectories of one channel family (ideal records give ``q = 0``).

    Args:
        df: prepared records of one objective view and one scale (grid, N, M), holding the
            ideal records and those of ``family``.
        outcome: outcome column.
        family: ``bernoulli``, ``gilbert_elliott`` or ``rayleigh``.
        methods: methods a trajectory must contain (default: all in ``df``).
        severities: the grid ``Q`` (must start at 0).
    """
    q_grid = np.asarray(sorted(float(s) for s in severities))
    if q_grid.size < 2 or q_grid[0] != 0.0:
        raise ValueError(f"a severity grid needs 0 (ideal) and at least one degraded level, got {list(q_grid)}")
    sub = df[(df["comm_model"] == family) | (df["comm_model"] == "ideal")].copy()
    sub["q"] = np.where(sub["comm_model"] == "ideal", 0.0, sub["severity"].astype(float))
    methods = tuple(sorted(sub["method"].unique())) if methods is None else tuple(methods)
    sub = sub[sub["method"].isin(methods) & sub["q"].isin(q_grid)]
    scenarios = np.sort(df["scenario_id"].unique())
    cols = pd.MultiIndex.from_product([methods, q_grid])
    if sub.duplicated(["scenario_id", "method", "q"]).any():
        raise ValueError(f"several {family} records share (scenario, method, severity): "
                         "filter the records to one setting per method")
    usable = sub.pivot(index="scenario_id", columns=["method", "q"], values="usable").reindex(index=scenarios,
                                                                                         columns=cols)
    vals = sub.pivot(index="scenario_id", columns=["method", "q"], values=outcome).reindex(index=scenarios,
                                                                                      columns=cols)
    vals = vals.apply(pd.to_numeric, errors="coerce").astype(float)
    missing = usable.isna().any(axis=1)
    incomplete = ~missing & usable.eq(False).any(axis=1)
    nan_value = ~missing & ~incomplete & vals.isna().any(axis=1)
    rows = []
    for reason, mask in (("missing severity or algorithm", missing), ("incomplete trial", incomplete),
                         ("missing outcome", nan_value)):
        rows += [(s, reason) for s in scenarios[mask.to_numpy()]]
    dropped = pd.DataFrame(rows, columns=["scenario_id", "reason"])
    keep = ~np.isin(scenarios, dropped["scenario_id"].to_numpy())
    values = vals.loc[scenarios[keep]].to_numpy().reshape(int(keep.sum()), len(methods), q_grid.size)
    return Trajectories(values, scenarios[keep], methods, q_grid, dropped)


def degradation_summary(traj: Trajectories, log_offset: float, rng: np.random.Generator,
                        n_boot: int = 10_000, confidence: float = 0.95) -> pd.DataFrame:
    """Method-level PRDS (t interval) and PRDA (paired-trial bootstrap) of one family.

    Returns one row per method: ``method, n_trials, prds, prds_low, prds_high, prds_p,
    prda, prda_low, prda_high``; NaN statistics when no trajectory is complete.
    """
    k = len(traj.methods)
    out = pd.DataFrame({"method": list(traj.methods), "n_trials": traj.n_trials})
    names = ("prds", "prds_low", "prds_high", "prds_p", "prda", "prda_low", "prda_high")
    if traj.n_trials == 0:
        for name in names:
            out[name] = np.nan
        return out
    z = log_outcome(traj.values, log_offset)
    prds = prds_per_trial(z, traj.severities)
    out["prds"], out["prds_low"], out["prds_high"], out["prds_p"] = t_interval(prds, confidence)
    prda = prda_per_trial(z, traj.severities)
    boot = resampled_means(prda, resample_counts(rng, traj.n_trials, n_boot))
    low, high = percentile_interval(boot, confidence)
    out["prda"], out["prda_low"], out["prda_high"] = prda.mean(axis=0), low, high
    if k < 2:
        out[["prda", "prda_low", "prda_high"]] = np.nan
    return out
