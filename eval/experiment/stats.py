"""Seeded resampling statistics for reports: bootstrap confidence intervals and permutation tests.

Episodes of two fingertips start from different grasp caches (each tip's own), so they are not paired:
differences use the unpaired bootstrap of the difference of means and a two-sided permutation test.
"""

from __future__ import annotations

import math

import numpy as np


def _clean(values) -> np.ndarray:
    return np.asarray([x for x in values if x is not None and not (isinstance(x, float) and math.isnan(x))], float)


def bootstrap_ci(values, stat=np.mean, n_boot: int = 1000, seed: int = 0, level: float = 0.95):
    """Percentile bootstrap CI (lo, hi) of ``stat`` over ``values``; (nan, nan) for empty input. Seeded."""
    v = _clean(values)
    if len(v) == 0:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(v), size=(n_boot, len(v)))
    # the mean in one call over the resample axis (the same numbers as one call per resample)
    stats = v[idx].mean(axis=1) if stat is np.mean else np.array([stat(v[i]) for i in idx])
    a = (1.0 - level) / 2.0
    return (float(np.quantile(stats, a)), float(np.quantile(stats, 1.0 - a)))


def diff_ci(a, b, n_boot: int = 2000, seed: int = 0, level: float = 0.95):
    """Difference of means mean(a) - mean(b) and its percentile bootstrap CI (resampling each group on its own):
    (diff, lo, hi); NaNs when either group is empty."""
    a, b = _clean(a), _clean(b)
    if len(a) == 0 or len(b) == 0:
        return (math.nan, math.nan, math.nan)
    rng = np.random.default_rng(seed)
    da = a[rng.integers(0, len(a), size=(n_boot, len(a)))].mean(axis=1)
    db = b[rng.integers(0, len(b), size=(n_boot, len(b)))].mean(axis=1)
    d = da - db
    q = (1.0 - level) / 2.0
    return (float(a.mean() - b.mean()), float(np.quantile(d, q)), float(np.quantile(d, 1.0 - q)))


def permutation_p(a, b, n_perm: int = 2000, seed: int = 0) -> float:
    """Two-sided permutation p-value of the difference of means of ``a`` and ``b`` (group labels shuffled
    ``n_perm`` times, seeded; the observed split counts as one permutation). NaN when a group is empty."""
    a, b = _clean(a), _clean(b)
    if len(a) == 0 or len(b) == 0:
        return math.nan
    pooled = np.concatenate([a, b])
    obs = abs(a.mean() - b.mean())
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(n_perm):
        p = rng.permutation(pooled)
        hits += abs(p[: len(a)].mean() - p[len(a) :].mean()) >= obs - 1e-12
    return float((hits + 1) / (n_perm + 1))
