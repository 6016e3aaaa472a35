"""Seeded, vectorized paired scenario bootstrap (docs/benchmark.md, "Statistics").

A resample draws ``n`` blocks (scenarios) with replacement and keeps every method's
value of a drawn block together, so differences between methods keep their pairing.
Resamples are represented as a count matrix ``C`` (resamples x blocks); the resampled
means of every method are then one matrix product ``C @ X / n``. Intervals are
percentile intervals.

Each analysis gets its own generator from ``SeedSequence([seed, *sha256(key)])``: a CI
depends only on the root seed, the analysis key and the data, never on the order in
which analyses run or on Python's salted ``hash``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

_CHUNK = 2_000


def stream(seed: int, *key) -> np.random.Generator:
    """Independent generator for the analysis named by ``key`` under root ``seed``."""
    digest = hashlib.sha256("|".join(map(str, key)).encode()).digest()
    words = np.frombuffer(digest[:16], dtype=np.uint32).tolist()
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), *words])))


def resample_counts(rng: np.random.Generator, n: int, n_boot: int) -> np.ndarray:
    """``n_boot x n`` matrix: how often each block is drawn in each resample (rows sum to n)."""
    if n < 1:
        raise ValueError("bootstrap needs at least one block")
    counts = np.empty((n_boot, n), dtype=np.float64)
    for start in range(0, n_boot, _CHUNK):
        m = min(_CHUNK, n_boot - start)
        draws = rng.integers(0, n, size=(m, n))
        flat = (np.arange(m)[:, None] * n + draws).ravel()
        counts[start:start + m] = np.bincount(flat, minlength=m * n).reshape(m, n)
    return counts


def resampled_means(values: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Means of every column of ``values`` (blocks x columns) under each resample."""
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    return counts @ values / values.shape[0]


def percentile_interval(samples: np.ndarray, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Two-sided percentile interval along axis 0."""
    tail = (1.0 - confidence) / 2.0
    low, high = np.quantile(samples, [tail, 1.0 - tail], axis=0)
    return low, high


@dataclass(frozen=True)
class PairedBootstrap:
    """Means of each method and of each paired difference, with percentile CIs.

    Attributes:
        mean, low, high: per method (length k).
        diff_low, diff_high: ``k x k``; entry ``[i, j]`` bounds ``mean_i - mean_j``.
    """

    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    diff_low: np.ndarray
    diff_high: np.ndarray


def paired_bootstrap(values: np.ndarray, counts: np.ndarray, confidence: float = 0.95) -> PairedBootstrap:
    """Percentile CIs of method means and all paired mean differences from one resample set."""
    values = np.asarray(values, dtype=float)
    boot = resampled_means(values, counts)
    low, high = percentile_interval(boot, confidence)
    diffs = boot[:, :, None] - boot[:, None, :]
    diff_low, diff_high = percentile_interval(diffs, confidence)
    return PairedBootstrap(values.mean(axis=0), low, high, diff_low, diff_high)


def mean_ci(values, rng: np.random.Generator, n_boot: int = 10_000,
            confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean of a sample of paired units and its percentile bootstrap CI."""
    values = np.asarray(values, dtype=float)
    counts = resample_counts(rng, values.shape[0], n_boot)
    low, high = percentile_interval(resampled_means(values, counts)[:, 0], confidence)
    return float(values.mean()), float(low), float(high)
