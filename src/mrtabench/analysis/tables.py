"""The report's tables as DataFrames, plus CSV and LaTeX export.

The list of tables: docs/benchmark.md, "Outputs".

Each builder returns a display-ready frame (readable column names, one row per method
or condition). :func:`to_latex` writes a ``booktabs`` tabular itself (no jinja2
dependency) with LaTeX special characters escaped.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .config import CHANNEL_FAMILIES, PRIMARY_OUTCOME, get_outcome
from .frames import at_primary_cell, channel_label, objective_view
from .leads import method_summary

_LATEX_ESCAPES = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                  "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
                  "Σ": r"$\Sigma$", "−": "-"}


def impaired_summary(analysis, view: str = "minmax") -> pd.DataFrame:
    """Impaired-condition summary of one view: mean primary outcome, leads, top-two, wins, ``M_step``.

    Over the degraded conditions at the main part and team scale (:func:`frames.primary_cell`), so
    that scale-sweep conditions of the same campaign do not mix into the table.
    """
    if analysis.trial is None:
        return pd.DataFrame()
    outcome = PRIMARY_OUTCOME[view]
    s = analysis.trial.summary
    if s.empty:
        return pd.DataFrame()
    at_scale = at_primary_cell(s)
    conditions = sorted(s.loc[at_scale & (s["comm_model"] != "ideal") & (s["view"] == view), "condition"].unique())
    table = method_summary(s, analysis.trial.tests, view, outcome, conditions=conditions,
                           extra_outcomes=("m_step",), alpha=analysis.config.alpha)
    return table.rename(columns={"method": "method", "conditions": "impaired conditions",
                                 f"mean_{outcome}": f"mean {outcome}", "top_two": "top-two",
                                 "wins": "corrected wins", "mean_m_step": "mean m_step"})


def condition_means(analysis, outcome: str, view: str) -> pd.DataFrame:
    """Per-condition means with paired-bootstrap CIs, long form (one row per condition x method)."""
    if analysis.trial is None or analysis.trial.summary.empty:
        return pd.DataFrame()
    s = analysis.trial.summary
    s = s[(s["view"] == view) & (s["outcome"] == outcome)]
    cols = ["condition", "method", "n_blocks", "n_dropped", "mean", "ci_low", "ci_high", "median", "rank"]
    return s[cols].reset_index(drop=True)


def condition_means_wide(analysis, outcome: str, view: str, digits: int = 2) -> pd.DataFrame:
    """Conditions x methods, cells ``mean [low, high]`` (the report's per-condition table)."""
    long = condition_means(analysis, outcome, view)
    if long.empty:
        return long
    cell = long.apply(lambda r: f"{r['mean']:.{digits}f} [{r['ci_low']:.{digits}f}, {r['ci_high']:.{digits}f}]",
                      axis=1)
    wide = long.assign(cell=cell).pivot(index="condition", columns="method", values="cell")
    blocks = long.groupby("condition")[["n_blocks", "n_dropped"]].first()
    wide.columns.name = None
    order = list(dict.fromkeys(long["condition"]))
    return blocks.join(wide).reindex(order).reset_index()


def pairwise_table(analysis, outcome: str, view: str, condition: str) -> pd.DataFrame:
    """Pairwise Wilcoxon rows of one family: statistic, p, Holm p, rank-biserial, mean diff CI."""
    if analysis.trial is None:
        return pd.DataFrame()
    t = analysis.trial.tests
    t = t[(t["analysis"] == "wilcoxon") & (t["outcome"] == outcome) & (t["view"] == view)
          & (t["condition"] == condition)]
    return t[["method_a", "method_b", "n_blocks", "statistic", "p", "p_holm", "effect_size", "estimate",
              "ci_low", "ci_high"]].rename(columns={"effect_size": "rank_biserial", "estimate": "mean diff a-b"})


def prealloc_summary(analysis) -> pd.DataFrame:
    """Pre-allocation summary: viable, stable (of trials), median ``C_term`` and route costs."""
    rel = analysis.reliability
    if rel is None or rel.empty:
        return pd.DataFrame()
    out = rel.assign(viable=rel["viable"].astype(str) + "/" + rel["trials"].astype(str),
                     stable=rel["stable"].astype(str) + "/" + rel["trials"].astype(str))
    return out[["treatment", "n_targets", "method", "viable", "stable", "median_c_term_s", "median_j_max",
                "median_j_sum"]].rename(columns={"median_c_term_s": "median C_term (s)",
                                                 "median_j_max": "median J_max", "median_j_sum": "median J_sum"})


def duplicates_gini(analysis) -> pd.DataFrame:
    """Mean duplicate visits and completion Gini per view, method and channel family (completed trials)."""
    tr = analysis.trials
    if tr is None or tr.empty:
        return pd.DataFrame()
    rows = []
    for view in ("minmax", "minsum"):
        recs = objective_view(tr, view)
        recs = recs[recs["usable"]]
        for (method, model), sub in recs.groupby(["method", "comm_model"], sort=True):
            rows.append(dict(view=view, method=method, channel=channel_label(model, 1.0).split(" ")[0],
                             trials=len(sub), mean_duplicate_visits=float(sub["duplicate_visits"].mean()),
                             mean_completion_gini=float(sub["completion_gini"].mean())))
    out = pd.DataFrame(rows)
    order = {m: i for i, m in enumerate(("ideal",) + CHANNEL_FAMILIES)}
    return out.sort_values(["view", "method"], key=lambda c: c.map(order) if c.name == "channel" else c,
                           ignore_index=True) if not out.empty else out


def drop_table(analysis) -> pd.DataFrame:
    """Designed, complete and dropped blocks per view, condition and outcome (nonzero drops first)."""
    if analysis.trial is None or analysis.trial.drops.empty:
        return pd.DataFrame()
    d = analysis.trial.drops
    cols = ["view", "condition", "outcome", "designed_blocks", "complete_blocks", "dropped_blocks",
            "missing algorithm", "incomplete trial", "missing outcome"]
    return d[cols].sort_values(["dropped_blocks", "view", "condition"], ascending=[False, True, True],
                               ignore_index=True)


def degradation_table(analysis, view: str, outcome: str) -> pd.DataFrame:
    """PRDS and PRDA with intervals per method and channel family."""
    if analysis.trial is None or analysis.trial.degradation.empty:
        return pd.DataFrame()
    d = analysis.trial.degradation
    d = d[(d["view"] == view) & (d["outcome"] == outcome)]
    return d[["scale", "family", "method", "n_trials", "prds", "prds_low", "prds_high", "prda", "prda_low",
              "prda_high"]].reset_index(drop=True)


def _latex_cell(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "--"
    if isinstance(value, (float, np.floating)):
        text = f"{value:.3g}" if abs(value) < 1e-3 and value != 0 else f"{value:.3f}".rstrip("0").rstrip(".")
    else:
        text = str(value)
    return "".join(_LATEX_ESCAPES.get(ch, ch) for ch in text)


def to_latex(df: pd.DataFrame, caption: str = "", label: str = "") -> str:
    """A ``table`` environment with a ``booktabs`` tabular of ``df`` (escaped, NaN as ``--``)."""
    spec = "".join("r" if pd.api.types.is_numeric_dtype(df[c]) else "l" for c in df.columns)
    lines = [r"\begin{table}[ht]", r"\centering"]
    if caption:
        lines.append(rf"\caption{{{_latex_cell(caption)}}}")
    if label:
        lines.append(rf"\label{{{label}}}")
    lines += [rf"\begin{{tabular}}{{{spec}}}", r"\toprule",
              " & ".join(_latex_cell(str(c)) for c in df.columns) + r" \\", r"\midrule"]
    for row in df.itertuples(index=False):
        lines.append(" & ".join(_latex_cell(v) for v in row) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)


def export_table(df: pd.DataFrame, directory: Path, name: str, caption: str = "") -> tuple[Path, Path]:
    """Write ``name.csv`` and ``name.tex`` into ``directory``; return both paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    csv_path, tex_path = directory / f"{name}.csv", directory / f"{name}.tex"
    df.to_csv(csv_path, index=False)
    tex_path.write_text(to_latex(df, caption, f"tab:{name}"), encoding="utf-8")
    return csv_path, tex_path


def outcome_label(name: str) -> str:
    return get_outcome(name).label
