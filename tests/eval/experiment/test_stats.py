"""Known answers for every interval and test a report publishes (hand-checked small cases, closed forms)."""

from __future__ import annotations

import math
from itertools import combinations, product

import numpy as np
import pytest
from scipy import stats as sps

from eval.experiment.stats import binom_ci, detectable_difference, mean_ci, paired_diff, spread, unpaired_diff


def test_sign_flip_p_is_exact_on_a_hand_checked_case():
    """d = (1, 2, 3): of the 8 sign patterns only +++ and --- reach |mean| >= 2, so p = 2/8."""
    c = paired_diff([1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    assert c.paired and c.n == 3 and c.diff == 2.0 and c.sd == 1.0
    assert c.p == pytest.approx(0.25, abs=1e-12)
    # brute force over the patterns for a less regular case
    d = np.array([0.3, -0.1, 0.7, 0.2, 0.9])
    obs = abs(d.mean())
    hits = sum(abs((np.array(s) * d).mean()) >= obs - 1e-12 for s in product((1, -1), repeat=len(d)))
    assert paired_diff(d, np.zeros(5)).p == pytest.approx(hits / 2 ** len(d), abs=1e-12)


def test_label_permutation_p_is_exact_on_a_hand_checked_case():
    """a = (1, 2, 3, 4), b = (0, 1, 0, 1): of the C(8, 4) = 70 splits, 6 reach |diff| >= 2 (both tails)."""
    c = unpaired_diff([1, 2, 3, 4], [0, 1, 0, 1])
    assert not c.paired and (c.n_a, c.n_b) == (4, 4) and c.diff == 2.0
    assert c.p == pytest.approx(6 / 70, abs=1e-12)


def test_pairs_with_a_missing_side_are_dropped():
    c = paired_diff([1.0, np.nan, 3.0, 5.0], [0.0, 1.0, np.nan, 4.0])
    assert c.n == 2 and c.diff == 1.0


def test_bootstrap_interval_is_the_central_95_percent_of_resampled_means():
    """Values (0, 1): resampled means are 0, 1/2, 1 with probability 1/4, 1/2, 1/4, so the 2.5 % and 97.5 %
    quantiles are 0 and 1 (a min/max or a 90 % interval would differ on the next case)."""
    assert mean_ci([0.0, 1.0], min_n=2) == (0.0, 1.0)
    assert all(math.isnan(x) for x in mean_ci([0.0, 1.0, 1.0, 0.0]))  # below MIN_N = 5: no interval
    rng = np.random.default_rng(5)
    v = rng.normal(0.0, 1.0, 40)
    lo, hi = mean_ci(v, n_resamples=20000)
    se = v.std(ddof=1) / math.sqrt(len(v))  # the normal approximation's 95 % half-width is 1.96 se
    assert hi - lo == pytest.approx(2 * 1.96 * se, rel=0.08)
    lo90, hi90 = mean_ci(v, level=0.90, n_resamples=20000)
    assert hi90 - lo90 == pytest.approx(2 * 1.645 * se, rel=0.08) and lo < lo90 < hi90 < hi
    assert mean_ci(v) == mean_ci(v)  # seeded
    assert all(math.isnan(x) for x in mean_ci([1.0])) and mean_ci([2.0] * 5) == (2.0, 2.0)


def test_binomial_intervals_have_their_closed_forms():
    lo, hi = binom_ci(0, 10, method="exact")  # Clopper-Pearson: upper = 1 - (alpha / 2)^(1 / n) at k = 0
    assert lo == 0.0 and hi == pytest.approx(1.0 - 0.025**0.1, rel=1e-9)
    k, n, z = 5, 10, 1.959963984540054  # Wilson: (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)
    p = k / n
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    centre = p + z * z / (2 * n)
    assert binom_ci(k, n) == pytest.approx(
        ((centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)), rel=1e-9
    )
    assert binom_ci(10, 10)[1] == 1.0 and binom_ci(10, 10)[0] < 0.75  # never "[1, 1]" at n = 10
    assert all(math.isnan(x) for x in binom_ci(0, 0))


def test_detectable_difference_matches_the_t_approximation():
    # n = 10, sd 1: (t_0.975,9 + t_0.8,9) / sqrt(10), t quantiles from a t table
    assert detectable_difference(1.0, 10) == pytest.approx((2.262157 + 0.883404) / math.sqrt(10), rel=1e-5)
    assert detectable_difference(2.0, 10) == pytest.approx(2 * detectable_difference(1.0, 10))
    assert math.isnan(detectable_difference(1.0, 1))


def test_separates_only_when_the_interval_excludes_zero():
    assert paired_diff([1.0, 1.2, 0.9, 1.1, 1.05], [0.0] * 5).separates
    assert not paired_diff([1.0, -1.0, 0.5, -0.5], [0.0] * 4).separates


def test_spread():
    s = spread([1.0, 2.0, 3.0])
    assert s == {"n": 3, "mean": 2.0, "sd": 1.0, "min": 1.0, "max": 3.0}


# --- the documented settings pinned against scipy itself (LEVEL 0.95, N_RESAMPLES 4000, percentile, seed 0) ---


def _mean_diff(x, y, axis=-1):
    return x.mean(axis=axis) - y.mean(axis=axis)


def _ref_bootstrap(samples, statistic, level=0.95, n_resamples=4000, seed=0):
    res = sps.bootstrap(
        samples, statistic, confidence_level=level, n_resamples=n_resamples, method="percentile",
        vectorized=True, rng=np.random.default_rng(seed),
    )  # fmt: skip
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def test_mean_ci_is_scipys_percentile_bootstrap_at_the_documented_settings():
    v = np.random.default_rng(1).normal(0.0, 1.0, 12)
    assert mean_ci(v) == _ref_bootstrap((v,), np.mean)  # defaults: 95 %, 4000 resamples, seed 0
    assert mean_ci(v, seed=3) == _ref_bootstrap((v,), np.mean, seed=3) != mean_ci(v)
    assert mean_ci(list(v) + [None, math.nan, math.inf]) == mean_ci(v)  # None / NaN / inf dropped


def test_paired_interval_and_p_are_scipys_at_the_documented_settings():
    rng = np.random.default_rng(2)
    a, b = rng.normal(0.3, 1.0, 20), rng.normal(0.0, 1.0, 20)
    d = a - b
    c = paired_diff(a, b)
    assert (c.lo, c.hi) == _ref_bootstrap((d,), np.mean)
    # 2^20 sign patterns > 2^16: Monte Carlo with N_RESAMPLES, seeded (reproducible, and seed-dependent)
    ref = sps.permutation_test(
        (d,), np.mean, permutation_type="samples", vectorized=True, n_resamples=4000, rng=np.random.default_rng(0)
    ).pvalue
    assert c.p == ref and paired_diff(a, b) == c and paired_diff(a, b, seed=4).p != c.p
    assert (c.lo, c.hi) != (paired_diff(a, b, seed=4).lo, paired_diff(a, b, seed=4).hi)
    assert paired_diff(a, b, seed=4).lo == _ref_bootstrap((d,), np.mean, seed=4)[0]
    c90 = paired_diff(a, b, level=0.90)
    assert (c90.lo, c90.hi) == _ref_bootstrap((d,), np.mean, level=0.90)
    assert c90.mde == pytest.approx(detectable_difference(c.sd, 20, 0.90), rel=1e-12) and c90.mde < c.mde
    assert (c.n, c.n_a, c.n_b) == (20, 20, 20) and c.paired


def test_sign_flip_p_is_exact_up_to_two_to_the_sixteen_patterns():
    """n = 16 pairs: 65,536 patterns, still enumerated (a Monte Carlo p would be a multiple of 1/4001)."""
    d = np.random.default_rng(3).normal(0.35, 1.0, 16)
    signs = 1 - 2 * ((np.arange(2**16)[:, None] >> np.arange(16)) & 1)
    means = np.abs((signs * d).mean(axis=1))
    exact = np.count_nonzero(means >= abs(d.mean()) * (1 - 1e-12)) / 2**16
    assert paired_diff(d, np.zeros(16)).p == pytest.approx(exact, abs=1e-12)


def test_paired_edge_cases():
    c = paired_diff([1.0], [0.0])  # one pair: nothing to compare, but the counts are said
    assert (
        c.paired
        and (c.n, c.n_a, c.n_b) == (1, 1, 1)
        and all(math.isnan(x) for x in (c.diff, c.lo, c.hi, c.p, c.sd, c.mde))
    )
    two = paired_diff([1.0, 2.0], [0.0, 0.0])  # two pairs already get an interval: means 1, 1.5, 2
    assert (two.lo, two.hi) == (1.0, 2.0)
    assert paired_diff([0.5] * 4, [0.5] * 4).p == 1.0  # no difference at all
    assert paired_diff([1.0] * 3, [0.0] * 3).p == 0.25  # all +1: only +++ and --- reach |mean| 1
    c = paired_diff([1.0, None, 3.0, 4.0], [0.0, 0.0, 1.0, None])  # None is a missing side too
    assert c.n == 2 and c.diff == 1.5


def test_unpaired_interval_and_p_are_scipys_at_the_documented_settings():
    rng = np.random.default_rng(4)
    a, b = rng.normal(0.5, 1.0, 10), rng.normal(0.0, 1.0, 10)
    c = unpaired_diff(a, b)
    # one generator, seed 0, drawn first by the bootstrap and then by the permutation test
    g = np.random.default_rng(0)
    boot = sps.bootstrap(
        (a, b), _mean_diff, confidence_level=0.95, n_resamples=4000, method="percentile", vectorized=True, rng=g
    )
    # C(20, 10) = 184,756 splits > 2^16: Monte Carlo with N_RESAMPLES
    perm = sps.permutation_test(
        (a, b), _mean_diff, permutation_type="independent", vectorized=True, n_resamples=4000, rng=g
    )
    assert (c.lo, c.hi) == (boot.confidence_interval.low, boot.confidence_interval.high)
    assert c.p == perm.pvalue and unpaired_diff(a, b) == c and unpaired_diff(a, b, seed=1).p != c.p
    assert c.diff == pytest.approx(a.mean() - b.mean(), abs=1e-15)
    assert (c.paired, c.n, c.n_a, c.n_b) == (False, 0, 10, 10) and math.isnan(c.sd) and math.isnan(c.mde)
    c90 = unpaired_diff(a, b, level=0.90)
    assert c.lo < c90.lo < c90.hi < c.hi


def test_label_permutation_p_is_exact_up_to_two_to_the_sixteen_splits():
    """8 + 8 values: C(16, 8) = 12,870 splits, enumerated."""
    rng = np.random.default_rng(6)
    a, b = rng.normal(0.8, 1.0, 8), rng.normal(0.0, 1.0, 8)
    pooled, obs = np.concatenate([a, b]), abs(a.mean() - b.mean())
    hits = 0
    for idx in combinations(range(16), 8):
        mask = np.zeros(16, bool)
        mask[list(idx)] = True
        hits += abs(pooled[mask].mean() - pooled[~mask].mean()) >= obs * (1 - 1e-12)
    assert unpaired_diff(a, b).p == pytest.approx(hits / math.comb(16, 8), abs=1e-12)


def test_unpaired_edge_cases():
    c = unpaired_diff([1.0], [1.0, 2.0, 3.0])  # one side too small
    assert (c.paired, c.n, c.n_a, c.n_b) == (False, 0, 1, 3)
    assert all(math.isnan(x) for x in (c.diff, c.lo, c.hi, c.p, c.sd, c.mde))
    assert math.isnan(unpaired_diff([1.0, 2.0, 3.0], [1.0]).p)
    two = unpaired_diff([1.0, 2.0], [0.0, 1.0])  # two values a side are enough: C(4, 2) = 6 splits, 4 reach abs 1
    assert two.diff == 1.0 and two.p == pytest.approx(4 / 6, abs=1e-12) and two.lo <= 1.0 <= two.hi
    same = unpaired_diff([2.0, 2.0, 2.0], [2.0, 2.0])
    assert (same.diff, same.lo, same.hi, same.p) == (0.0, 0.0, 0.0, 1.0)


def test_binomial_interval_edges_and_level():
    lo, hi = binom_ci(1, 1)  # one trial is already an interval: Wilson at k = n = 1
    z = 1.959963984540054
    assert hi == 1.0 and lo == pytest.approx(1.0 / (1.0 + z * z), rel=1e-9)
    lo90, hi90 = binom_ci(0, 10, level=0.90, method="exact")
    assert lo90 == 0.0 and hi90 == pytest.approx(1.0 - 0.05**0.1, rel=1e-9)


def test_detectable_difference_from_two_pairs():
    # n = 2: t_0.975,1 = 12.706205, t_0.8,1 = 1.376382
    assert detectable_difference(1.0, 2) == pytest.approx((12.706205 + 1.376382) / math.sqrt(2), rel=1e-6)
    assert math.isnan(detectable_difference(math.nan, 10))


def test_spread_of_none_one_and_two_values():
    empty = spread([None, math.nan])
    assert empty["n"] == 0 and all(math.isnan(empty[k]) for k in ("mean", "sd", "min", "max"))
    one = spread([4.0])
    assert (one["n"], one["mean"], one["min"], one["max"]) == (1, 4.0, 4.0, 4.0) and math.isnan(one["sd"])
    assert spread([1.0, 3.0])["sd"] == pytest.approx(math.sqrt(2.0), rel=1e-15)
