"""Exact analysis of tabular option sets: option models, decision models, diffusion times.

:func:`option_models` / :func:`decision_model` / :func:`diffusion_time`: exact multi-step
models of tabular options from a known transition tensor ``P[s, a, s']``, and the diffusion
time of Machado, Bellemare & Bowling (2017) under the uniform random policy over the
available primitives and options; :func:`mean_first_passage_times` of a (semi-)Markov chain,
on :func:`exact_solve` (the same bits on every CPU).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smile_sb3.option_models import OptionModel, check_P, option_models
from smile_sb3.options import OptionSet

__all__ = [
    "DecisionModel",
    "OptionModel",
    "decision_model",
    "diffusion_time",
    "diffusion_times",
    "exact_solve",
    "mean_first_passage_times",
    "option_models",
]


@dataclass
class DecisionModel:
    """The decision-level (SMDP) chain of the uniform random policy over available actions.

    Attributes:
        transition: shape ``(n_states, n_states)``, row-stochastic: the next decision state.
        duration: shape ``(n_states,)``: expected primitive steps of one decision.
        n_available: shape ``(n_states,)``: available actions per state.
    """

    transition: np.ndarray
    duration: np.ndarray
    n_available: np.ndarray


def decision_model(
    P: np.ndarray,
    options: OptionSet | None = None,
    max_option_steps: int | None = 1000,
) -> DecisionModel:
    """The chain of decision states when each decision is uniform over the available actions.

    Primitives are always available; option ``j`` is available in its initiation set. Each
    option contributes its exact model (:func:`option_models`).

    Args:
        P: primitive dynamics, shape ``(n_states, n_primitive, n_states)``.
        options: the options (``None``: primitives only).
        max_option_steps: the wrapper's cap on one option execution.

    Returns:
        the :class:`DecisionModel`.
    """
    P = np.asarray(P, dtype=np.float64)
    if options is None:
        options = OptionSet(P.shape[1], P.shape[0])
    P = check_P(P, options)
    n, n_prim, _ = P.shape
    M = P.sum(axis=1)
    d = np.full(n, float(n_prim))
    k = np.full(n, n_prim, dtype=np.int64)
    for om in option_models(P, options, max_option_steps):
        M[om.starts] += om.termination[om.starts]
        d[om.starts] += om.duration[om.starts]
        k[om.starts] += 1
    return DecisionModel(M / k[:, None], d / k, k)


def exact_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``X`` with ``A X = B``: Gaussian elimination with partial pivoting, the same bits anywhere.

    LAPACK's answer (``np.linalg.solve`` / ``inv``) depends in its last digits on the kernel
    OpenBLAS selects for the CPU and on its threads, and an ill-conditioned chain (an option
    that almost never lets go) magnifies them to the 10th digit, so a results file would differ
    between machines. Here every step is one elementwise IEEE operation on whole rows (no dot
    products, no fused multiply-add): the same input gives the same output on every machine.
    ``O(n^2 (n + k))`` for ``B`` of shape ``(n, k)``.

    Args:
        A: square matrix of shape ``(n, n)``.
        B: right-hand sides of shape ``(n, k)``.

    Raises:
        ValueError: the shapes do not fit.
        numpy.linalg.LinAlgError: ``A`` is singular (a pivot is exactly 0).

    Example:
        >>> import numpy as np
        >>> exact_solve(np.array([[0.0, 2.0], [4.0, 1.0]]), np.array([[2.0], [9.0]])).tolist()
        [[2.0], [1.0]]
    """
    A, B = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    n = A.shape[0] if A.ndim == 2 else -1
    if A.shape != (n, n) or B.ndim != 2 or B.shape[0] != n:
        raise ValueError(
            f"exact_solve needs A of shape (n, n) and B of shape (n, k), got A {A.shape} and "
            f"B {B.shape}; pass a vector right-hand side as b[:, None]"
        )
    T = np.hstack([A, B])
    for k in range(n):
        p = k + int(np.argmax(np.abs(T[k:, k])))
        if T[p, k] == 0.0:
            raise np.linalg.LinAlgError("singular matrix")
        if p != k:
            T[[k, p]] = T[[p, k]]
        T[k + 1 :, k:] -= (T[k + 1 :, k] / T[k, k])[:, None] * T[k, k:]
    X = T[:, n:]
    for k in range(n - 1, -1, -1):
        X[k] /= T[k, k]
        X[:k] -= T[:k, k, None] * X[k]
    return X


def mean_first_passage_times(M: np.ndarray, d: np.ndarray | None = None) -> np.ndarray:
    """Expected time to first reach each state of an irreducible (semi-)Markov chain.

    ``m[s, t]`` (``s != t``) solves ``m[s, t] = d[s] + sum_{k != t} M[s, k] m[k, t]``; the
    diagonal holds the mean return times. Computed at once from the fundamental matrix
    ``Z = (I - M + 1 pi^T)^{-1}`` (``pi``: stationary distribution):
    ``m[s, t] = (Z d)[s] - (Z d)[t] + (Z[t, t] - Z[s, t]) (pi . d) / pi[t]`` (for ``d = 1``,
    Kemeny & Snell's ``(Z[t, t] - Z[s, t]) / pi[t]``).

    Args:
        M: row-stochastic, irreducible transition matrix of shape ``(n, n)``.
        d: expected holding time of each state, shape ``(n,)`` (default 1: a Markov chain).

    Returns:
        ``m`` of shape ``(n, n)``.

    Raises:
        ValueError: ``M`` is not square and row-stochastic, or not irreducible.

    Example:
        >>> import numpy as np
        >>> M = np.array([[0.0, 1.0, 0.0], [0.5, 0.0, 0.5], [0.0, 1.0, 0.0]])
        >>> mean_first_passage_times(M).round(6).tolist()[1]
        [3.0, 2.0, 3.0]
    """
    M = np.asarray(M, dtype=np.float64)
    n = M.shape[0]
    if M.ndim != 2 or M.shape[1] != n or not np.allclose(M.sum(axis=1), 1.0):
        raise ValueError(f"M must be a square row-stochastic matrix, got shape {M.shape}")
    dd = np.ones(n) if d is None else np.asarray(d, dtype=np.float64).ravel()
    if dd.shape != (n,):
        raise ValueError(f"d must have shape ({n},), got {dd.shape}")
    # stationary distribution: pi (I - M) = 0 with its last equation replaced by sum(pi) = 1
    # (redundant in an irreducible chain); then the full system is checked
    A = (np.eye(n) - M).T
    A_pi = A.copy()
    A_pi[-1] = 1.0
    b = np.zeros((n, 1))
    b[-1] = 1.0
    irreducible = "M is not irreducible: some state cannot be reached from another"
    try:
        pi = exact_solve(A_pi, b)[:, 0]
    except np.linalg.LinAlgError:
        raise ValueError(irreducible) from None
    if not np.allclose((A * pi).sum(axis=1), 0.0, atol=1e-8) or pi.min() <= 1e-300:
        raise ValueError(irreducible)
    Z = exact_solve(np.eye(n) - M + pi[None, :], np.eye(n))
    zd = (Z * dd).sum(axis=1)
    c = float((pi * dd).sum())
    m = zd[:, None] - zd[None, :] + (np.diag(Z)[None, :] - Z) * (c / pi)[None, :]
    m[np.diag_indices(n)] = c / pi
    return m


def diffusion_times(
    P: np.ndarray,
    options: OptionSet | None = None,
    max_option_steps: int | None = 1000,
    states: Sequence[int] | np.ndarray | None = None,
) -> dict[str, float]:
    """Diffusion time (Machado, Bellemare & Bowling 2017) with options, in two units.

    The mean, over ordered pairs ``(s, t)`` of distinct states drawn uniformly, of the expected
    time to first reach ``t`` from ``s`` under the uniform random policy over the available
    primitives and options. ``t`` counts as reached when a decision is taken there (passing
    through ``t`` inside an option does not count). Exact: the :func:`decision_model`
    ``(M, d)`` and :func:`mean_first_passage_times`.

    Args:
        P: primitive dynamics, shape ``(n_states, n_primitive, n_states)``.
        options: the options (``None``: primitives only).
        max_option_steps: the wrapper's cap on one option execution.
        states: the states the pairs are drawn from (default: all), a set the decision chain
            never leaves (e.g. the states reachable in a world whose state ids also number
            cells the agent never occupies, such as MiniGrid's walls); the chain is restricted
            to them.

    Returns:
        ``{"primitive": time in primitive steps, "decisions": time in decisions}``.

    Raises:
        ValueError: the chain leaves ``states``.

    Example:
        >>> import numpy as np
        >>> P = np.array([[[0.0, 1.0]], [[1.0, 0.0]]])  # 2 states, 1 action: swap
        >>> diffusion_times(P)
        {'primitive': 1.0, 'decisions': 1.0}
        >>> P3 = np.zeros((3, 1, 3)); P3[0, 0, 1] = P3[1, 0, 0] = P3[2, 0, 2] = 1.0
        >>> diffusion_times(P3, states=[0, 1])  # state 2 is never reached: left out
        {'primitive': 1.0, 'decisions': 1.0}
    """
    dm = decision_model(P, options, max_option_steps)
    chain, duration = dm.transition, dm.duration
    if states is not None:
        idx = np.asarray(states, dtype=np.int64)
        chain = chain[np.ix_(idx, idx)]
        if not np.allclose(chain.sum(axis=1), 1.0):
            raise ValueError(
                "states must be closed under the decision chain (no decision leaves them); "
                f"it leaves the {len(idx)} given states"
            )
        duration = duration[idx]
    n = chain.shape[0]
    if n < 2:
        return {"primitive": 0.0, "decisions": 0.0}
    off = ~np.eye(n, dtype=bool)
    out = {}
    for unit, d in (("primitive", duration), ("decisions", np.ones(n))):
        m = mean_first_passage_times(chain, d)
        out[unit] = float(m[off].mean())
    return out


def diffusion_time(
    P: np.ndarray,
    options: OptionSet | None = None,
    max_option_steps: int | None = 1000,
    unit: str = "primitive",
) -> float:
    """One entry of :func:`diffusion_times`: ``unit`` is ``"primitive"`` or ``"decisions"``.

    Example:
        >>> import numpy as np
        >>> P = np.array([[[0.0, 1.0, 0.0]], [[0.5, 0.0, 0.5]], [[0.0, 1.0, 0.0]]])
        >>> round(diffusion_time(P), 6)  # 3-state path: (1 + 1 + 3 + 3 + 4 + 4) / 6
        2.666667
    """
    if unit not in ("primitive", "decisions"):
        raise ValueError(f"unit must be 'primitive' or 'decisions', got {unit!r}")
    return diffusion_times(P, options, max_option_steps)[unit]
