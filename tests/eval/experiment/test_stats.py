"""Known answers for every interval and test a report publishes (hand-checked small cases, closed forms)."""

from __future__ import annotations

import math
from itertools import product

import numpy as np
import pytest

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
