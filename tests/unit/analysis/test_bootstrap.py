"""Paired bootstrap: coverage of a known mean, pairing, seeding."""

import numpy as np
import pytest

from mrtabench.analysis.bootstrap import (mean_ci, paired_bootstrap, percentile_interval, resample_counts,
                                          resampled_means, stream)


def test_ci_covers_a_known_mean_at_about_the_nominal_rate():
    data_rng = np.random.Generator(np.random.PCG64(11))
    true_mean, hits, reps = 10.0, 0, 300
    for rep in range(reps):
        sample = data_rng.exponential(true_mean, size=60)  # skewed, mean 10
        _, low, high = mean_ci(sample, stream(1, "coverage", rep), n_boot=1000)
        hits += low <= true_mean <= high
    assert 0.88 <= hits / reps <= 0.99


def test_counts_are_resamples_with_replacement():
    counts = resample_counts(stream(0, "x"), 37, 2500)
    assert counts.shape == (2500, 37)
    assert np.all(counts.sum(axis=1) == 37)
    # each block is drawn Binomial(37, 1/37) times: mean 1, variance 36/37
    assert counts.mean() == pytest.approx(1.0)
    assert counts.var() == pytest.approx(36 / 37, rel=0.05)
    values = np.arange(37.0)
    np.testing.assert_allclose(resampled_means(values, counts)[:, 0], counts @ values / 37)


def test_streams_are_keyed_and_reproducible():
    a = stream(5, "trials", "minmax", "ideal").integers(0, 1 << 30, 4)
    b = stream(5, "trials", "minmax", "ideal").integers(0, 1 << 30, 4)
    c = stream(5, "trials", "minsum", "ideal").integers(0, 1 << 30, 4)
    d = stream(6, "trials", "minmax", "ideal").integers(0, 1 << 30, 4)
    assert np.array_equal(a, b) and not np.array_equal(a, c) and not np.array_equal(a, d)


def test_paired_difference_ci_uses_the_pairing():
    rng = np.random.Generator(np.random.PCG64(3))
    level = rng.normal(100.0, 20.0, size=80)  # large scenario effect shared by both methods
    x = np.column_stack([level, level + 1.0 + rng.normal(0, 0.2, size=80)])
    boot = paired_bootstrap(x, resample_counts(stream(0, "p"), 80, 4000))
    assert boot.diff_low[1, 0] <= 1.0 <= boot.diff_high[1, 0]
    assert boot.diff_high[1, 0] - boot.diff_low[1, 0] < 0.2  # paired: narrow despite sd 20 levels
    assert boot.high[0] - boot.low[0] > 5.0  # a mean alone carries the scenario spread
    np.testing.assert_allclose(boot.diff_low, -boot.diff_high.T)
    low, high = percentile_interval(np.arange(1001.0)[:, None], 0.9)
    assert (low[0], high[0]) == (pytest.approx(50.0), pytest.approx(950.0))
