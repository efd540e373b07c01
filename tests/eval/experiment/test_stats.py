"""Bootstrap CIs, difference CIs and permutation tests (eval.experiment.stats): seeded, with known answers."""

import numpy as np

from eval.experiment.stats import bootstrap_ci, diff_ci, permutation_p


def test_bootstrap():
    lo, hi = bootstrap_ci([1.0, 2.0, 3.0, 4.0])
    assert lo < 2.5 < hi and bootstrap_ci([1.0, 2.0, 3.0, 4.0]) == (lo, hi)  # seeded
    assert bootstrap_ci([5.0, 5.0]) == (5.0, 5.0)


def test_difference_ci_and_permutation_p():
    a, b = [1.0, 1.2, 0.9, 1.1, 1.0, 1.05], [0.2, 0.1, 0.3, 0.15, 0.25, 0.2]
    d, lo, hi = diff_ci(a, b)
    assert lo < d < hi and lo > 0.5  # clearly positive
    assert permutation_p(a, b) < 0.01
    assert permutation_p(a, a) > 0.5  # no difference
    assert diff_ci(a, b) == (d, lo, hi)  # seeded
    assert np.isnan(permutation_p([], b))
