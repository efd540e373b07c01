"""Statistics of the reports: confidence intervals, paired and unpaired tip comparisons, power.

Every interval and test is scipy.stats' own (percentile bootstrap, sign-flip and label permutation tests,
binomial intervals), seeded, so the same journal gives the same numbers. Episodes that start from the same
candidate grasp are *paired*: tip-vs-tip differences are then computed per candidate (``paired_diff``). The
unpaired form (``unpaired_diff``) is only for groups that share no candidate, and says so.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats as sps

LEVEL = 0.95
N_RESAMPLES = 4000
#: Below this many values a report shows n and the values, not a bootstrap interval.
MIN_N = 5
#: exact permutation distributions up to this many sign patterns / label splits, Monte Carlo beyond
EXACT_LIMIT = 1 << 16


def _finite(values) -> np.ndarray:
    v = np.asarray([x for x in values if x is not None], float)
    return v[np.isfinite(v)]


def mean_ci(
    values, level: float = LEVEL, n_resamples: int = N_RESAMPLES, seed: int = 0, min_n: int = MIN_N
) -> tuple[float, float]:
    """Percentile bootstrap CI (lo, hi) of the mean of ``values`` (None/NaN dropped); (nan, nan) below ``min_n``
    values (too few to resample meaningfully), and (x, x) where every value is x."""
    v = _finite(values)
    if len(v) < max(2, min_n):
        return (math.nan, math.nan)
    if np.all(v == v[0]):
        return (float(v[0]), float(v[0]))
    res = sps.bootstrap(
        (v,),
        np.mean,
        confidence_level=level,
        n_resamples=n_resamples,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def binom_ci(k: int, n: int, level: float = LEVEL, method: str = "wilson") -> tuple[float, float]:
    """Interval of a success rate k / n: Wilson score (default) or Clopper-Pearson ("exact"); (nan, nan) at n 0."""
    if n <= 0:
        return (math.nan, math.nan)
    ci = sps.binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method=method)
    return (float(ci.low), float(ci.high))


@dataclass(frozen=True)
class Comparison:
    """A difference of means a - b: ``paired`` (per candidate, n pairs) or not (n_a, n_b), its CI, a two-sided
    permutation p-value, the sample standard deviation of the paired differences (NaN unpaired) and the
    smallest difference this n could detect at power 0.8 (``mde``)."""

    paired: bool
    n: int
    n_a: int
    n_b: int
    diff: float
    lo: float
    hi: float
    p: float
    sd: float
    mde: float

    @property
    def separates(self) -> bool:
        """True where the CI excludes 0 (the only case a report calls a difference)."""
        return bool(self.lo > 0.0 or self.hi < 0.0)

    def to_dict(self) -> dict:
        return asdict(self)


def _nan_comparison(paired: bool, n: int, n_a: int, n_b: int) -> Comparison:
    nan = math.nan
    return Comparison(paired, n, n_a, n_b, nan, nan, nan, nan, nan, nan)


def paired_diff(a, b, level: float = LEVEL, n_resamples: int = N_RESAMPLES, seed: int = 0) -> Comparison:
    """a - b over pairs (a[i], b[i]: the same start grasp on two tips; pairs with a missing side dropped):
    mean difference, percentile bootstrap CI of it, sign-flip permutation p (exact up to 2^16 patterns)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    keep = np.isfinite(a) & np.isfinite(b)
    d = a[keep] - b[keep]
    n = len(d)
    if n < 2:
        return _nan_comparison(True, n, n, n)
    lo, hi = mean_ci(d, level, n_resamples, seed, min_n=2)
    if np.all(d == 0.0):
        p = 1.0
    else:
        p = float(
            sps.permutation_test(
                (d,),
                np.mean,
                permutation_type="samples",
                vectorized=True,
                n_resamples=n_resamples if 2**n > EXACT_LIMIT else np.inf,
                alternative="two-sided",
                rng=np.random.default_rng(seed),
            ).pvalue
        )
    sd = float(d.std(ddof=1))
    return Comparison(True, n, n, n, float(d.mean()), lo, hi, p, sd, detectable_difference(sd, n, level))


def unpaired_diff(a, b, level: float = LEVEL, n_resamples: int = N_RESAMPLES, seed: int = 0) -> Comparison:
    """mean(a) - mean(b) of two independent groups (no shared start grasp): percentile bootstrap CI resampling
    each group on its own, two-sided label-permutation p. Use it only where pairing is impossible."""
    a, b = _finite(a), _finite(b)
    if len(a) < 2 or len(b) < 2:
        return _nan_comparison(False, 0, len(a), len(b))
    rng = np.random.default_rng(seed)
    diff = float(a.mean() - b.mean())
    if np.all(np.concatenate([a, b]) == a[0]):
        lo = hi = diff
        p = 1.0
    else:
        res = sps.bootstrap(
            (a, b),
            lambda x, y, axis=-1: x.mean(axis=axis) - y.mean(axis=axis),
            confidence_level=level,
            n_resamples=n_resamples,
            method="percentile",
            vectorized=True,
            rng=rng,
        )
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
        exact = math.comb(len(a) + len(b), len(a)) <= EXACT_LIMIT
        p = float(
            sps.permutation_test(
                (a, b),
                lambda x, y, axis=-1: x.mean(axis=axis) - y.mean(axis=axis),
                permutation_type="independent",
                vectorized=True,
                n_resamples=np.inf if exact else n_resamples,
                alternative="two-sided",
                rng=rng,
            ).pvalue
        )
    return Comparison(False, 0, len(a), len(b), diff, lo, hi, p, math.nan, math.nan)


def detectable_difference(sd: float, n: int, level: float = LEVEL, power: float = 0.8) -> float:
    """Smallest true mean difference a paired two-sided t-test at ``level`` detects with ``power`` from n pairs
    whose differences have standard deviation ``sd``: (t_{1-alpha/2, n-1} + t_{power, n-1}) sd / sqrt(n)
    (the usual approximation that ignores the non-centrality's effect on the t quantiles)."""
    if n < 2 or not math.isfinite(sd):
        return math.nan
    alpha = 1.0 - level
    t = sps.t.ppf(1.0 - alpha / 2.0, n - 1) + sps.t.ppf(power, n - 1)
    return float(t * sd / math.sqrt(n))


def spread(values) -> dict:
    """Between-replicate spread of replicate means: n, mean, sample sd, min, max."""
    v = _finite(values)
    if len(v) == 0:
        return {"n": 0, "mean": math.nan, "sd": math.nan, "min": math.nan, "max": math.nan}
    return {
        "n": len(v),
        "mean": float(v.mean()),
        "sd": float(v.std(ddof=1)) if len(v) > 1 else math.nan,
        "min": float(v.min()),
        "max": float(v.max()),
    }
