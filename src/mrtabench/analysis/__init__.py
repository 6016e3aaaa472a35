"""Analysis of campaign records: statistics (SPEC 10), tables, figures, the report (SPEC 11).

Every function takes plain DataFrames of trial or pre-allocation records, so the
analysis runs, and is tested, without the campaign store; the CLI (``mrtabench stats``,
``mrtabench report``) loads a results directory and calls :func:`run.analyse`.
Modules: ``frames`` (validation, views, conditions), ``blocks`` (complete paired
blocks), ``paired`` (Friedman, Kendall's W, Wilcoxon, Holm, rank-biserial),
``bootstrap`` (seeded vectorized paired bootstrap), ``degradation`` (PRDS, PRDA),
``prealloc`` (McNemar, route quality, C_term), ``computation`` (timing studies),
``trials`` (per-condition statistics), ``tables``, ``figures``, ``report``.
"""
