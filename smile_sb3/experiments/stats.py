"""The experiments' statistics: bootstrap CIs, per-seed ratios, win shares, curve summaries.

Every interval is a percentile bootstrap across development seeds (:func:`bootstrap_ci`),
seeded by what it summarises (:func:`~smile_sb3.experiments.runner.task_seed` of a base seed,
a key and the row), so that reports are byte-identical run after run.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from smile_sb3.experiments.runner import task_seed
from smile_sb3.experiments.settings import KEY_BOOT_RULES, Q

__all__ = ["bootstrap_ci", "ci", "curve_summary", "seed_stat", "summarise"]


def bootstrap_ci(
    values: Iterable[float] | np.ndarray,
    statistic: Callable[[np.ndarray], float] = np.mean,
    confidence: float = 0.95,
    n_resamples: int = 10_000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of ``statistic`` over ``values``.

    Resamples the values with replacement ``n_resamples`` times (seeded) and returns the
    ``(1 - confidence) / 2`` and ``(1 + confidence) / 2`` quantiles of the statistic. With one
    value (or all values equal) the interval is that value.

    Args:
        values: 1-D sample, e.g. one number per development seed.
        statistic: reduces a 1-D array to a float (default the mean).
        confidence: in ``(0, 1)``.
        n_resamples: number of bootstrap resamples (>= 1).
        seed: seed of the resampling.

    Returns:
        ``(low, high)``.

    Raises:
        ValueError: empty or non-finite sample, or a bad ``confidence`` / ``n_resamples``.

    Example:
        >>> bootstrap_ci([3.0, 3.0, 3.0])
        (3.0, 3.0)
    """
    x = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, float).ravel()
    if x.size == 0:
        raise ValueError("bootstrap_ci needs at least one value")
    if not np.all(np.isfinite(x)):
        raise ValueError("bootstrap_ci needs finite values")
    if not 0.0 < float(confidence) < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    if int(n_resamples) < 1:
        raise ValueError(f"n_resamples must be >= 1, got {n_resamples}")
    if x.size == 1 or np.all(x == x[0]):
        v = float(statistic(x))
        return v, v
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(int(n_resamples), x.size))
    stats = np.array([float(statistic(x[i])) for i in idx])
    a = (1.0 - float(confidence)) / 2.0
    lo, hi = np.quantile(stats, [a, 1.0 - a])
    return float(lo), float(hi)


def ci(values: Any, seed: int, statistic: Callable[[np.ndarray], float] = np.mean) -> list[float]:
    """:func:`bootstrap_ci` (95%) as a JSON-able ``[low, high]``."""
    lo, hi = bootstrap_ci(values, statistic, seed=seed)
    return [lo, hi]


def summarise(
    totals: Mapping[str, np.ndarray], seed: int, key: int = KEY_BOOT_RULES
) -> dict[str, Any]:
    """Per method: mean / max over goals (per seed, then mean and CI over seeds); per other
    method: the ratios to Q-learning (per seed, then the same) and the share of goals it wins
    (paired).

    The one summary of the Table 1 protocol's totals (Table 1, the rule comparison, the sweep).

    Args:
        totals: ``{method: array (seeds, goals)}`` with the key ``"q_learning"``; row ``k`` of
            the mapping's order draws its intervals from ``task_seed(seed, key, k, j)``.
        seed: base seed of the bootstrap.
        key: the experiment's bootstrap key.

    Example:
        >>> t = {"q_learning": np.array([[4.0, 6.0]]), "smile": np.array([[2.0, 9.0]])}
        >>> s = summarise(t, 0)["smile"]
        >>> s["mean"], s["ratio_mean"], s["ratio_max"], s["win_rate"]
        (5.5, 1.1, 1.5, 0.5)
    """
    q = totals[Q]
    qm, qx = q.mean(axis=1), q.max(axis=1)
    out: dict[str, Any] = {}
    for k, (m, t) in enumerate(totals.items()):  # Q-learning first, then the others in order
        means, maxes = t.mean(axis=1), t.max(axis=1)
        row: dict[str, Any] = {
            "mean": float(means.mean()),
            "mean_ci": ci(means, task_seed(seed, key, k, 0)),
            "max": float(maxes.mean()),
            "max_ci": ci(maxes, task_seed(seed, key, k, 1)),
            "per_seed_mean": means.tolist(),
            "per_seed_max": maxes.tolist(),
        }
        if m != Q:
            rm, rx = means / qm, maxes / qx
            row.update(
                ratio_mean=float(rm.mean()),
                ratio_mean_ci=ci(rm, task_seed(seed, key, k, 2)),
                ratio_max=float(rx.mean()),
                ratio_max_ci=ci(rx, task_seed(seed, key, k, 3)),
                win_rate=float(np.mean(t < q)),
            )
        out[m] = row
    return out


def seed_stat(values: Sequence[float], seed: int) -> dict[str, Any]:
    """Mean, 95% bootstrap CI, min, max and the values of one number per seed.

    Example:
        >>> seed_stat([1.0, 1.0], 0)
        {'mean': 1.0, 'ci95': [1.0, 1.0], 'min': 1.0, 'max': 1.0, 'per_seed': [1.0, 1.0]}
    """
    x = np.asarray(values, dtype=np.float64)
    return {
        "mean": float(x.mean()),
        "ci95": ci(x, seed),
        "min": float(x.min()),
        "max": float(x.max()),
        "per_seed": [float(v) for v in x],
    }


def curve_summary(parts: np.ndarray, episodes: int) -> dict[str, float]:
    """The per-episode curve summary of one method from its task tuples.

    Args:
        parts: int array ``(..., 4)`` of ``(steps, episode 1, sum of episodes 2-10, sum of the
            last 10 episodes)`` per task.
        episodes: episodes per task.

    Returns:
        ``{"episode_1", "episodes_2_10", "last_10"}``: mean primitive steps per episode over the
        tasks (``last_10``: episodes ``episodes - 9`` to ``episodes``; 91-100 at the default).

    Example:
        >>> curve_summary(np.array([[100, 40, 45, 10], [60, 20, 27, 20]]), 12)
        {'episode_1': 30.0, 'episodes_2_10': 4.0, 'last_10': 1.5}
    """
    p = np.asarray(parts, dtype=np.float64).reshape(-1, 4)
    n_mid = min(episodes, 10) - 1
    return {
        "episode_1": float(p[:, 1].mean()),
        "episodes_2_10": float(p[:, 2].mean() / n_mid) if n_mid > 0 else float("nan"),
        "last_10": float(p[:, 3].mean() / min(episodes, 10)),
    }
