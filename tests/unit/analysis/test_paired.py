"""Known answers for the rank statistics: Kendall's W, Holm, rank-biserial, Wilcoxon."""

import numpy as np
import pytest
from scipy import stats
from statsmodels.stats.multitest import multipletests

from mrtabench.analysis.paired import friedman, holm, kendall_w, pairwise_wilcoxon, rank_biserial, wilcoxon_pair


def direct_kendall_w(x):
    """W = 12 S / (n^2 (k^3 - k)) with S the spread of the rank sums (no ties)."""
    n, k = x.shape
    ranks = np.apply_along_axis(stats.rankdata, 1, x)
    sums = ranks.sum(axis=0)
    s = ((sums - sums.mean()) ** 2).sum()
    return 12.0 * s / (n ** 2 * (k ** 3 - k))


@pytest.mark.parametrize("n, k, seed", [(12, 4, 0), (30, 6, 1), (5, 3, 2)])
def test_kendall_w_equals_direct_formula(n, k, seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, k)) + np.linspace(0, 1, k)
    res = friedman(x)
    assert res.kendall_w == pytest.approx(direct_kendall_w(x), rel=1e-12)
    chi2, p = stats.friedmanchisquare(*x.T)
    assert res.statistic == pytest.approx(chi2) and res.p == pytest.approx(p)
    assert res.kendall_w == pytest.approx(kendall_w(chi2, n, k))


def test_kendall_w_is_one_for_identical_rankings_and_zero_when_tied():
    x = np.tile([1.0, 2.0, 3.0, 4.0], (8, 1)) + np.arange(8)[:, None] * 10
    assert friedman(x).kendall_w == pytest.approx(1.0)
    tied = friedman(np.ones((6, 4)))
    assert (tied.statistic, tied.p, tied.kendall_w) == (0.0, 1.0, 0.0)


def test_friedman_needs_three_methods():
    res = friedman(np.random.default_rng(0).normal(size=(10, 2)))
    assert np.isnan(res.p) and "three" in res.note


def test_holm_matches_hand_computation():
    # sorted: 0.005*4=0.02, 0.01*3=0.03, 0.03*2=0.06, 0.04*1=0.04 -> running max 0.02 0.03 0.06 0.06
    adjusted = holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02])
    capped = holm([0.5, 0.4])
    np.testing.assert_allclose(capped, [0.8, 0.8])
    with_nan = holm([0.01, np.nan, 0.02])
    assert np.isnan(with_nan[1])
    np.testing.assert_allclose(with_nan[[0, 2]], [0.02, 0.02])


def test_holm_agrees_with_statsmodels():
    rng = np.random.default_rng(3)
    for size in range(1, 25, 4):  # statsmodels runs gc.collect() per call: keep it short
        p = rng.random(size) ** 3
        np.testing.assert_allclose(holm(p), multipletests(p, method="holm")[1])


def test_rank_biserial_hand_example():
    # d = 1, -2, 3, 0, 4: zero dropped, ranks 1..4, T+ = 1 + 3 + 4 = 8, T- = 2 -> (8 - 2) / 10
    a = np.array([2.0, 1.0, 5.0, 4.0, 9.0])
    b = np.array([1.0, 3.0, 2.0, 4.0, 5.0])
    assert rank_biserial(a, b) == pytest.approx(0.6)
    assert rank_biserial(b, a) == pytest.approx(-0.6)
    assert rank_biserial(a + 10, a) == 1.0
    assert rank_biserial(a, a) == 0.0


def test_wilcoxon_pair_is_scipys_and_handles_all_ties():
    rng = np.random.default_rng(4)
    a = rng.normal(size=25)
    b = a + rng.normal(0.5, 1.0, size=25)
    res = wilcoxon_pair(a, b, "a", "b")
    ref = stats.wilcoxon(a, b)
    assert res.p == pytest.approx(ref.pvalue) and res.statistic == pytest.approx(ref.statistic)
    assert res.mean_difference == pytest.approx(np.mean(a - b))
    assert res.rank_biserial < 0  # a is lower
    tied = wilcoxon_pair(a, a)
    assert (tied.p, tied.rank_biserial, tied.note) == (1.0, 0.0, "all pairs tied")
    with pytest.raises(ValueError):
        wilcoxon_pair(a, b[:-1])


def test_pairwise_covers_every_pair_in_order():
    x = np.random.default_rng(5).normal(size=(15, 4))
    pairs = pairwise_wilcoxon(x, ["w", "x", "y", "z"])
    assert [(p.method_a, p.method_b) for p in pairs] == [("w", "x"), ("w", "y"), ("w", "z"), ("x", "y"),
                                                         ("x", "z"), ("y", "z")]


def test_vectorized_pairs_equal_pair_by_pair_tests_with_ties_and_zeros():
    rng = np.random.default_rng(7)
    for n in (3, 9, 40, 70):  # n <= 13 with ties: SciPy runs an exact sign-flip permutation test
        x = np.round(rng.normal(size=(n, 5)) * 2)  # many ties and zero differences
        x[:, 4] = x[:, 3]  # one pair all tied
        for pr in pairwise_wilcoxon(x, list("abcde")):
            i, j = "abcde".index(pr.method_a), "abcde".index(pr.method_b)
            ref = wilcoxon_pair(x[:, i], x[:, j], pr.method_a, pr.method_b)
            assert pr.p == pytest.approx(ref.p) and pr.statistic == pytest.approx(ref.statistic)
            assert pr.rank_biserial == pytest.approx(ref.rank_biserial) and pr.note == ref.note


def test_pairs_with_ties_do_not_change_the_test_of_pairs_without():
    """Ties in some pairs only: every pair must still get its own exact/permutation/normal choice."""
    rng = np.random.default_rng(11)
    differing = 0
    for n in (6, 12, 20, 35, 50):
        x = rng.normal(size=(n, 4))
        x[:, 3] = np.round(x[:, 0] + rng.normal(size=n))  # pairs with column 3: ties (and maybe zeros)
        x[: n // 3, 3] = x[: n // 3, 0]  # zero differences in pair (a, d)
        pairs = pairwise_wilcoxon(x, list("abcd"))
        for pr in pairs:
            i, j = "abcd".index(pr.method_a), "abcd".index(pr.method_b)
            ref = wilcoxon_pair(x[:, i], x[:, j], pr.method_a, pr.method_b)
            assert pr.p == ref.p and pr.statistic == ref.statistic  # bit for bit
        pooled = stats.wilcoxon(np.column_stack([x[:, 0] - x[:, 1]] + [x[:, 0] - x[:, 3]]), axis=0,
                                zero_method="wilcox")
        differing += pooled.pvalue[0] != pairs[0].p  # what one pooled call would have reported
    assert differing >= 3  # the pooled call really disagrees, so the test above can fail
