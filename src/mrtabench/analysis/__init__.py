"""Analysis of campaign records: statistics, tables, figures, the report.

What is computed and shown: docs/benchmark.md, "Statistics" and "Outputs"; how:
docs/analysis.md.

Every function takes plain DataFrames of trial or pre-allocation records, so the
analysis runs, and is tested, without the campaign store; the CLI (``mrtabench stats``,
``mrtabench report``) loads a results directory and calls :func:`run.analyse`.
Modules: ``frames`` (validation, views, conditions), ``blocks`` (complete paired
blocks), ``paired`` (Friedman, Kendall's W, Wilcoxon, Holm, rank-biserial),
``bootstrap`` (seeded vectorized paired bootstrap), ``degradation`` (PRDS, PRDA),
``prealloc`` (McNemar, route quality, C_term), ``computation`` (timing studies),
``trials`` (per-condition statistics), ``tables``, ``figures``, ``report``.
"""
