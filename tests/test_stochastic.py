"""The checks of tests/stochastic.py: each accepts a right sample, rejects a clearly wrong one."""

from __future__ import annotations

import numpy as np
import pytest
from stochastic import (
    ALPHA,
    check_categorical,
    check_same_distribution,
    check_share,
    check_uniform,
    merge_rare,
)


def test_check_share_accepts_a_binomial_sample_and_rejects_a_wrong_rate() -> None:
    rng = np.random.default_rng(1)
    n = 5000
    check_share(int((rng.random(n) < 0.2).sum()), n, 0.2)
    with pytest.raises(AssertionError, match="does not fit p = 0.2"):
        check_share(int((rng.random(n) < 0.25).sum()), n, 0.2)  # 1250 against 1000 +- 28
    with pytest.raises(AssertionError):
        check_share(0, n, 0.2)  # a learner that never explores
    # the acceptance interval is the binomial's at alpha: its edges pass, one beyond fails
    from scipy import stats

    lo = int(stats.binom.ppf(ALPHA / 2, n, 0.2))
    hi = int(stats.binom.isf(ALPHA / 2, n, 0.2))
    check_share(lo + 1, n, 0.2)
    check_share(hi - 1, n, 0.2)
    with pytest.raises(AssertionError):
        check_share(lo - 2, n, 0.2)
    with pytest.raises(AssertionError):
        check_share(hi + 2, n, 0.2)
    check_share(0, 10, 0.0)
    with pytest.raises(AssertionError):
        check_share(1, 10, 0.0)


def test_check_uniform_rejects_the_issue_example_that_passed_the_old_bound() -> None:
    rng = np.random.default_rng(2)
    check_uniform(np.bincount(rng.integers(3, size=600), minlength=3))
    # 0.21 / 0.21 / 0.58 of 600 draws: "each above 120" passed it
    with pytest.raises(AssertionError, match="do not fit"):
        check_uniform([126, 126, 348])
    # and a milder bias, with enough draws
    biased = np.bincount(rng.choice(3, size=6000, p=[0.3, 0.3, 0.4]), minlength=3)
    with pytest.raises(AssertionError):
        check_uniform(biased)


def test_check_categorical_is_exact_on_probability_zero_and_chi_square_elsewhere() -> None:
    rng = np.random.default_rng(3)
    p = np.array([0.5, 0.0, 0.3, 0.2])
    check_categorical(np.bincount(rng.choice(4, size=2000, p=p), minlength=4), p)
    with pytest.raises(AssertionError, match="probability 0"):
        check_categorical([1000, 1, 600, 399], p)  # one draw of an unavailable action
    with pytest.raises(AssertionError, match="do not fit"):
        check_categorical([800, 0, 800, 400], p)  # 0.4 / 0.4 / 0.2
    with pytest.raises(ValueError, match="below"):
        check_categorical([3, 0, 1, 1], p)  # expected counts too small to test
    with pytest.raises(ValueError, match="probs"):
        check_categorical([1, 2], [0.5, 0.6])


def test_check_same_distribution_compares_two_samples() -> None:
    rng = np.random.default_rng(4)
    p = np.array([0.1, 0.2, 0.3, 0.4])
    a = np.bincount(rng.choice(4, size=3000, p=p), minlength=4)
    b = np.bincount(rng.choice(4, size=2000, p=p), minlength=4)
    check_same_distribution(a, b)
    c = np.bincount(rng.choice(4, size=2000, p=[0.15, 0.2, 0.3, 0.35]), minlength=4)
    with pytest.raises(AssertionError, match="differ in distribution"):
        check_same_distribution(a, c)
    # rare categories merge into one, so the table can be tested
    a2, b2 = merge_rare(np.array([500, 3, 2, 400]), np.array([480, 1, 4, 420]))
    assert a2.tolist() == [500, 400, 5] and b2.tolist() == [480, 420, 5]
    check_same_distribution(a2, b2)
