"""One call from records to every statistic: :func:`analyse` -> :class:`Analysis`."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from .computation import mission_computation, static_async_agreement
from .config import SEVERITIES, AnalysisConfig
from .frames import prepare_trials
from .prealloc import prealloc_tests, prepare_prealloc, reliability_table
from .trials import TEST_COLUMNS, TrialAnalysis, analyse_trials


@dataclass(frozen=True)
class Analysis:
    """Everything the tables, figures and report draw on.

    Attributes:
        trials, prealloc: prepared records (empty frames when absent).
        trial: per-condition statistics of the trial records (None without trials).
        prealloc_tests: McNemar, route-quality and ``C_term`` test rows.
        reliability: rows of the pre-allocation summary table.
        computation: median ``C_mission`` / calls per method and target load.
        agreement: static-vs-asynchronous Spearman rows.
        config: the settings used.
    """

    trials: pd.DataFrame
    prealloc: pd.DataFrame
    trial: TrialAnalysis | None
    prealloc_tests: pd.DataFrame
    reliability: pd.DataFrame
    computation: pd.DataFrame
    agreement: pd.DataFrame
    config: AnalysisConfig

    def stats_table(self) -> pd.DataFrame:
        """All tests, one row each (the ``mrtabench stats`` CSV)."""
        parts = [p for p in (self.trial.tests if self.trial else None, self.prealloc_tests, self.agreement)
                 if p is not None and not p.empty]
        if not parts:
            return pd.DataFrame(columns=list(TEST_COLUMNS))
        return pd.concat(parts, ignore_index=True).reindex(columns=list(TEST_COLUMNS))


def analyse(trials: pd.DataFrame | None = None, prealloc: pd.DataFrame | None = None,
            config: AnalysisConfig = AnalysisConfig(), severities=SEVERITIES, progress=None) -> Analysis:
    """Run every analysis the given records support (either frame may be None or empty).

    ``progress`` is called with a short message before each long step.
    """
    step = progress or (lambda _message: None)
    has_trials = trials is not None and not trials.empty
    has_pre = prealloc is not None and not prealloc.empty
    tr = prepare_trials(trials) if has_trials else pd.DataFrame()
    pre = prepare_prealloc(prealloc) if has_pre else pd.DataFrame()
    if has_trials:
        step(f"trial statistics: summaries with {config.n_boot:,} bootstrap resamples per CI, paired Wilcoxon "
             f"tests with Holm correction, degradation slopes")
    trial = analyse_trials(tr, config, severities) if has_trials else None
    if has_pre:
        step("pre-allocation statistics")
    empty = pd.DataFrame(columns=list(TEST_COLUMNS))
    computation = mission_computation(tr) if has_trials else pd.DataFrame()
    agreement = static_async_agreement(pre, tr) if has_trials and has_pre else empty
    return Analysis(tr, pre, trial, prealloc_tests(pre, config) if has_pre else empty,
                    reliability_table(pre) if has_pre else pd.DataFrame(), computation, agreement, config)
