"""Tolerances for the stochastic tests, from the binomial and chi-square distributions.

Every check here is an exact (binomial) or asymptotic (chi-square) test of a null hypothesis
that holds for a correct implementation, run at a stated false-alarm rate ``alpha``
(:data:`ALPHA` = 1e-4 per check by default): a correct learner fails one check with probability
at most ``alpha``. The tests that use these checks are seeded, so a run is deterministic: a
check either always passes or always fails for a given code, and a change of seed (or of the
order of the draws) is a fresh draw with the same false-alarm rate. If a check fails after a
change that should not alter the distribution (a new draw order, another seed), it is a
one-in-``1/alpha`` event only if the same check passes for several other seeds; report it
with the seeds tried rather than widening the tolerance.

What a developer should know:

- The tolerance follows from ``alpha`` and the sample size; do not hand-tune it. To detect a
  smaller deviation, draw more (the power of each check grows with ``n``), and keep the sample
  small enough for the suite's time budget.
- Each test that uses a check should have power against the wrong implementations it names:
  the tests of this module show each check rejecting a clearly wrong sample, and the tests that
  pin a learner's epsilon or compare the engine with the Python path state (in their
  docstrings) which wrong learner they reject; ``tests/test_kernel_mutants.py`` runs the
  engine checks against mutated kernels.
- The chi-square checks need expected counts of at least 5 per cell (:data:`MIN_EXPECTED`);
  they refuse smaller ones with a ``ValueError`` (a test design error, not a failure).
- A probability-0 cell that receives a count fails at once: "never" is exact, not asymptotic
  (e.g. an unavailable action drawn by exploration).

Example:
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> round(check_share(int((rng.random(10_000) < 0.2).sum()), 10_000, 0.2), 3)  # p-value
    0.221
    >>> round(check_uniform([210, 190, 200]), 3)
    0.607
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = [
    "ALPHA",
    "MIN_EXPECTED",
    "check_categorical",
    "check_same_distribution",
    "check_share",
    "check_uniform",
    "merge_rare",
]

ALPHA = 1e-4
"""Default false-alarm rate of one check (probability that a correct sample fails it)."""

MIN_EXPECTED = 5.0
"""Smallest expected count per cell the chi-square checks accept."""


def _counts(counts: Sequence[int] | np.ndarray, name: str = "counts") -> np.ndarray:
    c = np.asarray(counts)
    if c.ndim != 1 or c.size < 2 or not np.issubdtype(c.dtype, np.integer) or (c < 0).any():
        raise ValueError(f"{name} must be a 1-d array of >= 2 counts >= 0, got {counts!r}")
    return c.astype(np.int64)


def check_share(count: int, n: int, p: float, alpha: float = ALPHA) -> float:
    """Assert that ``count`` successes in ``n`` trials fit a success probability ``p``.

    Exact two-sided binomial test (``scipy.stats.binomtest``) at level ``alpha``: rejects with
    probability at most ``alpha`` when the trials are independent with probability ``p``.

    Returns:
        The p-value (>= ``alpha``).

    Raises:
        AssertionError: the p-value is below ``alpha``; the message gives the count, the
            expected count and the acceptance interval.
    """
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"p must lie in [0, 1], got {p!r}")
    count, n = int(count), int(n)
    if p in (0.0, 1.0):
        ok = count == (0 if p == 0.0 else n)
        assert ok, f"{count} of {n} where p = {p} allows only {int(p * n)}"
        return 1.0
    pval = float(stats.binomtest(count, n, p).pvalue)
    lo, hi = stats.binom.ppf(alpha / 2, n, p), stats.binom.isf(alpha / 2, n, p)
    assert pval >= alpha, (
        f"{count} of {n} (share {count / n:.4f}) does not fit p = {p} (expected {n * p:.1f}, "
        f"about [{lo:.0f}, {hi:.0f}] at alpha = {alpha:g}; p-value {pval:.3g})"
    )
    return pval


def check_categorical(
    counts: Sequence[int] | np.ndarray, probs: Sequence[float] | np.ndarray, alpha: float = ALPHA
) -> float:
    """Assert that ``counts`` (one per category) fit the probabilities ``probs``.

    A category of probability 0 must have count 0 (exact). Over the others: Pearson's
    chi-square goodness-of-fit test at level ``alpha`` (``scipy.stats.chisquare``; with a
    single category of positive probability the counts are then fixed and nothing is tested).

    Returns:
        The p-value (>= ``alpha``).

    Raises:
        AssertionError: a count in a probability-0 category, or a p-value below ``alpha``.
        ValueError: bad counts or probabilities, or an expected count below
            :data:`MIN_EXPECTED` (draw more or merge categories).
    """
    c = _counts(counts)
    p = np.asarray(probs, dtype=np.float64)
    if p.shape != c.shape or (p < 0).any() or not np.isclose(p.sum(), 1.0):
        raise ValueError(f"probs must be {c.size} probabilities summing to 1, got {probs!r}")
    zero = p == 0
    assert not c[zero].any(), (
        f"counts {c.tolist()} put {int(c[zero].sum())} draws in categories of probability 0 "
        f"(indices {np.flatnonzero(zero & (c > 0)).tolist()})"
    )
    c, p = c[~zero], p[~zero]
    n = int(c.sum())
    if c.size < 2:
        return 1.0
    expected = n * p / p.sum()
    if expected.min() < MIN_EXPECTED:
        raise ValueError(
            f"expected counts {np.round(expected, 1).tolist()} include some below "
            f"{MIN_EXPECTED}: the chi-square approximation does not hold; draw more"
        )
    pval = float(stats.chisquare(c, expected).pvalue)
    assert pval >= alpha, (
        f"counts {c.tolist()} do not fit probabilities {np.round(p, 4).tolist()} (expected "
        f"{np.round(expected, 1).tolist()}; chi-square p-value {pval:.3g} < alpha = {alpha:g})"
    )
    return pval


def check_uniform(counts: Sequence[int] | np.ndarray, alpha: float = ALPHA) -> float:
    """Assert that ``counts`` fit the uniform distribution over their categories.

    :func:`check_categorical` with equal probabilities (pass the counts of the allowed
    categories only; check separately that the others got none).
    """
    c = _counts(counts)
    return check_categorical(c, np.full(c.size, 1.0 / c.size), alpha)


def check_same_distribution(
    counts_a: Sequence[int] | np.ndarray,
    counts_b: Sequence[int] | np.ndarray,
    alpha: float = ALPHA,
) -> float:
    """Assert that two samples' category counts come from the same distribution.

    Chi-square test of homogeneity on the ``2 x k`` table (``scipy.stats.chi2_contingency``,
    no continuity correction), over the categories either sample reached. Categories whose
    expected count is below :data:`MIN_EXPECTED` should be merged by the caller (see
    :func:`merge_rare`).

    Returns:
        The p-value (>= ``alpha``).
    """
    a, b = _counts(counts_a, "counts_a"), _counts(counts_b, "counts_b")
    if a.shape != b.shape:
        raise ValueError(f"the samples have {a.size} and {b.size} categories")
    keep = (a + b) > 0
    table = np.stack([a[keep], b[keep]])
    if table.shape[1] < 2:
        return 1.0
    res = stats.chi2_contingency(table, correction=False)
    if np.min(res.expected_freq) < MIN_EXPECTED:
        raise ValueError(
            f"expected counts down to {np.min(res.expected_freq):.1f} < {MIN_EXPECTED}: merge "
            "rare categories (merge_rare) or draw more"
        )
    pval = float(res.pvalue)
    assert pval >= alpha, (
        f"the samples differ in distribution: {a[keep].tolist()} against {b[keep].tolist()} "
        f"(chi-square p-value {pval:.3g} < alpha = {alpha:g})"
    )
    return pval


def merge_rare(
    counts_a: Sequence[int] | np.ndarray,
    counts_b: Sequence[int] | np.ndarray,
    min_expected: float = MIN_EXPECTED,
) -> tuple[np.ndarray, np.ndarray]:
    """Merge the categories too rare for :func:`check_same_distribution` into one.

    A category is rare where its expected count in the smaller sample, ``(a + b) * min(n_a,
    n_b) / (n_a + n_b)``, is below ``min_expected``; the rare ones become one last category,
    itself folded into the least frequent other category if it is still rare. Which categories
    merge depends on the samples only through their sum, so the test keeps its level (up to the
    usual approximation).

    Example:
        >>> a, b = merge_rare([500, 3, 2, 400], [480, 1, 4, 420])
        >>> a.tolist(), b.tolist()
        ([500, 400, 5], [480, 420, 5])
    """
    a, b = np.asarray(counts_a, np.int64), np.asarray(counts_b, np.int64)
    total = a + b
    frac = min(a.sum(), b.sum()) / max(total.sum(), 1)
    rare = total * frac < min_expected
    if not rare.any():
        return a, b
    a2, b2 = np.append(a[~rare], a[rare].sum()), np.append(b[~rare], b[rare].sum())
    if (a2[-1] + b2[-1]) * frac < min_expected and a2.size > 2:
        j = int(np.argmin((a2 + b2)[:-1]))
        a2[j] += a2[-1]
        b2[j] += b2[-1]
        a2, b2 = a2[:-1], b2[:-1]
    return a2, b2
