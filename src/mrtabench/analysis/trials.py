"""Per-condition statistics of asynchronous trial records (docs/benchmark.md, "Statistics").

For every objective view, condition and outcome: complete blocks, method means with
paired-bootstrap CIs, the Friedman omnibus with Kendall's W, and all pairwise
Wilcoxon tests with Holm correction inside that outcome-condition family (with the
rank-biserial correlation and a bootstrap CI of the mean paired difference). Then the
degradation summaries (PRDS, PRDA) per channel family wherever complete severity
trajectories exist. Everything is returned as flat frames (:class:`TrialAnalysis`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .blocks import condition_blocks
from .bootstrap import paired_bootstrap, resample_counts, stream
from .config import CHANNEL_FAMILIES, SEVERITIES, VIEWS, AnalysisConfig, get_outcome
from .degradation import degradation_summary, trajectories
from .frames import condition_key, condition_sort_key, iter_conditions, objective_view
from .paired import friedman, holm, pairwise_wilcoxon

SCALE_COLUMNS = ("grid_size", "n_robots", "n_targets")
TEST_COLUMNS: tuple[str, ...] = (
    "analysis", "outcome", "view", "family", "condition", "part", "comm_model", "comm_level", "severity",
    "grid_size", "n_robots", "n_targets", "treatment", "method_a", "method_b", "n_blocks", "n_dropped",
    "dropped_detail", "statistic", "p", "p_holm", "effect_size", "effect_name", "estimate", "ci_low",
    "ci_high", "ci_of", "note",
)


@dataclass(frozen=True)
class TrialAnalysis:
    """Results of :func:`analyse_trials`.

    Attributes:
        summary: one row per (view, condition, outcome, method): mean with CI, median,
            rank among methods, blocks used and dropped.
        tests: one row per test in :data:`TEST_COLUMNS` layout.
        drops: one row per (view, condition, outcome): designed, complete, dropped blocks
            per reason.
        degradation: one row per (view, scale, family, outcome, method) with PRDS/PRDA.
        coverage: one row per (view, scale, family): severities present and missing.
        problems: conditions that could not be analysed, with the reason.
    """

    summary: pd.DataFrame
    tests: pd.DataFrame
    drops: pd.DataFrame
    degradation: pd.DataFrame
    coverage: pd.DataFrame
    problems: tuple[str, ...] = ()


def _severity_of(records: pd.DataFrame) -> float:
    values = records["severity"].dropna().unique()
    return float(values[0]) if len(values) == 1 else float("nan")


def analyse_condition(records: pd.DataFrame, condition: dict, view: str, methods, config: AnalysisConfig):
    """Summary rows, test rows and drop rows of one condition of one view."""
    key = condition_key(condition)
    base = dict(view=view, condition=key, **condition)
    if "cells_per_robot" in records.columns and records["cells_per_robot"].notna().any():
        base["cells_per_robot"] = float(records["cells_per_robot"].dropna().iloc[0])
    severity = 0.0 if condition["comm_model"] == "ideal" else _severity_of(records)
    summary, tests, drops = [], [], []
    counts_cache: dict[int, np.ndarray] = {}
    all_blocks = condition_blocks(records, config.outcomes, methods)
    for outcome in config.outcomes:
        blocks = all_blocks[outcome]
        designed = int(records["scenario_id"].nunique())
        drops.append(dict(base, outcome=outcome, designed_blocks=designed, complete_blocks=blocks.n_blocks,
                          dropped_blocks=blocks.n_dropped, **blocks.drop_counts()))
        if blocks.n_blocks == 0:
            continue
        x = blocks.matrix()
        n = blocks.n_blocks
        if n not in counts_cache:
            counts_cache[n] = resample_counts(stream(config.seed, "trials", view, key, n), n, config.n_boot)
        boot = paired_bootstrap(x, counts_cache[n], config.confidence)
        means = x.mean(axis=0)
        sign = 1.0 if get_outcome(outcome).lower_is_better else -1.0
        ranks = pd.Series(sign * means).rank(method="min").to_numpy()
        for i, method in enumerate(blocks.methods):
            summary.append(dict(base, severity=severity, outcome=outcome, method=method, n_blocks=n,
                                n_dropped=blocks.n_dropped, mean=means[i], ci_low=boot.low[i],
                                ci_high=boot.high[i], median=float(np.median(x[:, i])), rank=int(ranks[i])))
        common = dict(base, severity=severity, outcome=outcome, n_dropped=blocks.n_dropped,
                      dropped_detail=blocks.drop_text())
        family = f"{outcome}|{view}|{key}"
        omni = friedman(x)
        tests.append(dict(common, analysis="friedman", family=family, method_a="all", method_b="",
                          n_blocks=n, statistic=omni.statistic, p=omni.p, p_holm=omni.p,
                          effect_size=omni.kendall_w, effect_name="kendall_w", note=omni.note))
        pairs = pairwise_wilcoxon(x, blocks.methods)
        adjusted = holm([pr.p for pr in pairs])
        index = {m: i for i, m in enumerate(blocks.methods)}
        for pr, p_adj in zip(pairs, adjusted):
            i, j = index[pr.method_a], index[pr.method_b]
            tests.append(dict(common, analysis="wilcoxon", family=family, method_a=pr.method_a,
                              method_b=pr.method_b, n_blocks=pr.n_blocks, statistic=pr.statistic, p=pr.p,
                              p_holm=p_adj, effect_size=pr.rank_biserial, effect_name="rank_biserial(a-b)",
                              estimate=pr.mean_difference, ci_low=boot.diff_low[i, j],
                              ci_high=boot.diff_high[i, j], ci_of="mean difference a-b", note=pr.note))
    return summary, tests, drops


def analyse_degradation(view_records: pd.DataFrame, view: str, methods, config: AnalysisConfig,
                        severities=SEVERITIES):
    """PRDS/PRDA rows, their test rows and coverage rows of one view."""
    rows, tests, coverage = [], [], []
    part = str(view_records["part"].iloc[0]) if "part" in view_records.columns and len(view_records) else ""
    for scale, records in iter_conditions(view_records, SCALE_COLUMNS):
        scale_key = (f"{part}/" if part else "") + "|".join(f"{p}{int(scale[c])}" for p, c in zip("gNM", SCALE_COLUMNS))
        scale = dict(scale, part=part)
        for family in CHANNEL_FAMILIES:
            fam = records[records["comm_model"] == family]
            if fam.empty:
                continue
            present = sorted({0.0} | set(fam["severity"].dropna().astype(float))) \
                if (records["comm_model"] == "ideal").any() else sorted(set(fam["severity"].dropna().astype(float)))
            missing = [q for q in severities if q not in present]
            coverage.append(dict(view=view, scale=scale_key, family=family, **scale,
                                 severities_present=" ".join(f"{q:g}" for q in present),
                                 severities_missing=" ".join(f"{q:g}" for q in missing)))
            if missing:
                continue
            for outcome in config.outcomes:
                spec = get_outcome(outcome)
                traj = trajectories(records, outcome, family, methods, severities)
                rng = stream(config.seed, "prda", view, scale_key, family, outcome)
                summary = degradation_summary(traj, spec.log_offset, rng, config.n_boot, config.confidence)
                prds_holm = holm(summary["prds_p"].to_numpy())
                fam_key = f"{outcome}|{view}|{family}|{scale_key}"
                detail = ", ".join(f"{n} {r}" for r, n in traj.dropped["reason"].value_counts().items())
                for (_, row), p_adj in zip(summary.iterrows(), prds_holm):
                    rows.append(dict(view=view, scale=scale_key, **scale, family=family, outcome=outcome,
                                     n_dropped=len(traj.dropped), **row.to_dict()))
                    common = dict(outcome=outcome, view=view, condition=f"{family}|{scale_key}", comm_model=family,
                                  method_a=row["method"], method_b="", n_blocks=int(row["n_trials"]),
                                  n_dropped=len(traj.dropped), dropped_detail=detail, **scale)
                    tests.append(dict(common, analysis="prds", family=f"prds|{fam_key}", statistic=row["prds"],
                                      p=row["prds_p"], p_holm=p_adj, effect_size=row["prds"],
                                      effect_name="prds_%_per_point", estimate=row["prds"],
                                      ci_low=row["prds_low"], ci_high=row["prds_high"],
                                      ci_of="Student-t mean PRDS"))
                    tests.append(dict(common, analysis="prda", family=f"prda|{fam_key}", statistic=row["prda"],
                                      effect_size=row["prda"], effect_name="prda", estimate=row["prda"],
                                      ci_low=row["prda_low"], ci_high=row["prda_high"],
                                      ci_of="percentile bootstrap mean PRDA"))
    return rows, tests, coverage


def analyse_trials(trials: pd.DataFrame, config: AnalysisConfig = AnalysisConfig(),
                   severities=SEVERITIES) -> TrialAnalysis:
    """All per-condition statistics and degradation summaries of prepared trial records."""
    summary, tests, drops, degradation, coverage, problems = [], [], [], [], [], []
    parts = list(dict.fromkeys(trials["part"])) if "part" in trials.columns else [""]
    for part, view in ((p, v) for p in parts for v in VIEWS):
        in_part = trials[trials["part"] == part] if "part" in trials.columns else trials
        view_records = objective_view(in_part, view)
        if view_records.empty:
            continue
        methods = tuple(sorted(view_records["method"].unique()))
        groups = sorted(((dict(c, part=part), r) for c, r in iter_conditions(view_records)),
                        key=lambda item: condition_sort_key(item[0]))
        for condition, records in groups:
            try:
                s, t, d = analyse_condition(records, condition, view, methods, config)
            except ValueError as exc:  # e.g. two campaigns' records of one condition
                problems.append(f"{view} view, {condition_key(condition)}: {exc}")
                continue
            summary += s
            tests += t
            drops += d
        try:
            rows, dtests, cov = analyse_degradation(view_records, view, methods, config, severities)
        except ValueError as exc:
            problems.append(f"{view} view, degradation summaries: {exc}")
            rows, dtests, cov = [], [], []
        degradation += rows
        tests += dtests
        coverage += cov
    tests_df = pd.DataFrame(tests).reindex(columns=list(TEST_COLUMNS))
    return TrialAnalysis(pd.DataFrame(summary), tests_df, pd.DataFrame(drops), pd.DataFrame(degradation),
                         pd.DataFrame(coverage), tuple(problems))
