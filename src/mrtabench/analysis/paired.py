"""Rank tests on complete paired blocks (docs/benchmark.md, "Statistics").

Friedman across methods with Kendall's ``W = chi2 / (n (k - 1))``; pairwise Wilcoxon
signed-rank tests with Holm's step-down correction inside one outcome-condition family;
the matched-pairs rank-biserial correlation for direction and size (Kerby 2014:
``r = (T+ - T-) / (T+ + T-)`` over the nonzero differences, the same pairs the
Wilcoxon test with ``zero_method="wilcox"`` uses). The tests themselves are SciPy's; this module only feeds them blocks and handles degenerate inputs
(fewer than three methods, identical values) with an explicit note instead of NaN
surprises.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class FriedmanResult:
    statistic: float
    p: float
    kendall_w: float
    n_blocks: int
    n_methods: int
    note: str = ""


@dataclass(frozen=True)
class PairResult:
    method_a: str
    method_b: str
    n_blocks: int
    n_nonzero: int
    statistic: float
    p: float
    rank_biserial: float
    mean_difference: float
    note: str = ""


def kendall_w(chi2: float, n_blocks: int, n_methods: int) -> float:
    """Kendall's coefficient of concordance from the Friedman statistic."""
    if n_blocks < 1 or n_methods < 2:
        return float("nan")
    return float(chi2) / (n_blocks * (n_methods - 1))


def friedman(matrix: np.ndarray) -> FriedmanResult:
    """Friedman test over the columns of ``matrix`` (blocks x methods) and Kendall's W.

    SciPy's statistic includes the tie correction, so W is the tie-corrected
    concordance. All-tied blocks give ``chi2 = 0, p = 1, W = 0``.
    """
    x = np.asarray(matrix, dtype=float)
    n, k = x.shape if x.ndim == 2 else (0, 0)
    if k < 3:
        return FriedmanResult(float("nan"), float("nan"), float("nan"), n, k,
                              "Friedman needs at least three methods")
    if n < 2:
        return FriedmanResult(float("nan"), float("nan"), float("nan"), n, k,
                              "Friedman needs at least two complete blocks")
    if np.all(x == x[:, :1]):
        return FriedmanResult(0.0, 1.0, 0.0, n, k, "all methods tied in every block")
    chi2, p = stats.friedmanchisquare(*x.T)
    return FriedmanResult(float(chi2), float(p), kendall_w(chi2, n, k), n, k)


def rank_biserial(a, b) -> float:
    """Matched-pairs rank-biserial correlation of ``a - b`` (positive: ``a`` larger).

    Zero differences are dropped; ranks of ``|d|`` use average ties. 0 if all pairs tie.
    """
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d = d[d != 0]
    if d.size == 0:
        return 0.0
    ranks = stats.rankdata(np.abs(d))
    t_plus, t_minus = ranks[d > 0].sum(), ranks[d < 0].sum()
    return float((t_plus - t_minus) / (t_plus + t_minus))


def wilcoxon_pair(a, b, method_a: str = "a", method_b: str = "b") -> PairResult:
    """Two-sided paired Wilcoxon signed-rank test of ``a`` vs ``b`` (SciPy, ``zero_method="wilcox"``)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.shape} vs {b.shape}")
    d = a - b
    nonzero = int(np.count_nonzero(d))
    mean_diff = float(d.mean()) if d.size else float("nan")
    if d.size == 0:
        return PairResult(method_a, method_b, 0, 0, float("nan"), float("nan"), float("nan"), mean_diff,
                          "no complete blocks")
    if nonzero == 0:
        return PairResult(method_a, method_b, d.size, 0, 0.0, 1.0, 0.0, mean_diff, "all pairs tied")
    res = stats.wilcoxon(a, b, zero_method="wilcox", alternative="two-sided")
    return PairResult(method_a, method_b, d.size, nonzero, float(res.statistic), float(res.pvalue),
                      rank_biserial(a, b), mean_diff)


def holm(p_values) -> np.ndarray:
    """Holm step-down adjusted p-values; NaN entries stay NaN and are not counted.

    ``p_adj(i) = max_{j <= i} min(1, (m - j + 1) p_(j))`` over the sorted p-values. This is
    statsmodels' ``multipletests(method="holm")`` (the tests check they agree), computed
    here because statsmodels runs ``gc.collect()`` on every Holm call, which costs tens
    of milliseconds each with campaign-sized frames in memory and thousands of families.
    """
    p = np.asarray(p_values, dtype=float)
    out = np.full(p.shape, np.nan)
    ok = np.flatnonzero(~np.isnan(p))
    if ok.size:
        order = ok[np.argsort(p[ok], kind="stable")]
        scaled = p[order] * np.arange(ok.size, 0, -1)
        out[order] = np.minimum(1.0, np.maximum.accumulate(scaled))
    return out


def _zeros_or_ties(d: np.ndarray) -> bool:
    """Whether differences hold a zero or tied absolute values (SciPy then leaves the exact test)."""
    magnitudes = np.abs(d)
    return bool(np.any(magnitudes == 0) or np.unique(magnitudes).size < magnitudes.size)


def pairwise_wilcoxon(matrix: np.ndarray, methods) -> list[PairResult]:
    """All ``k (k - 1) / 2`` method pairs of one family, in column order.

    Vectorized SciPy calls over the difference columns, giving exactly the per-pair
    answer of :func:`wilcoxon_pair`. SciPy's ``method="auto"`` picks the exact null
    distribution, a permutation test or the normal approximation from whether the
    sample has zeros or tied ranks, and a vectorized call decides that once for all
    columns: one tied pair would switch every other pair to the approximation. So the
    columns are called in two groups, with and without zeros/ties, each deciding as
    its pairs would alone (the tests check this on data with ties in only some pairs).
    """
    x = np.asarray(matrix, dtype=float)
    methods = list(methods)
    pairs = list(itertools.combinations(range(len(methods)), 2))
    if not pairs:
        return []
    if x.shape[0] == 0:
        return [wilcoxon_pair(x[:, i], x[:, j], methods[i], methods[j]) for i, j in pairs]
    d = np.column_stack([x[:, i] - x[:, j] for i, j in pairs])
    nonzero = np.count_nonzero(d, axis=0)
    stat = np.zeros(len(pairs))
    p = np.ones(len(pairs))
    live = nonzero > 0
    irregular = np.array([_zeros_or_ties(d[:, c]) for c in range(len(pairs))], dtype=bool)
    for group in (live & ~irregular, live & irregular):
        if group.any():
            res = stats.wilcoxon(d[:, group], axis=0, zero_method="wilcox", alternative="two-sided")
            stat[group], p[group] = res.statistic, res.pvalue
    out = []
    for c, (i, j) in enumerate(pairs):
        note = "" if live[c] else "all pairs tied"
        r = rank_biserial(x[:, i], x[:, j]) if live[c] else 0.0
        out.append(PairResult(methods[i], methods[j], x.shape[0], int(nonzero[c]), float(stat[c]), float(p[c]),
                              r, float(d[:, c].mean()), note))
    return out
