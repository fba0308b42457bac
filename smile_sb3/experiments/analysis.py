"""Exact analysis of tabular option sets: option models, decision models, diffusion times.

:func:`option_models` / :func:`decision_model` / :func:`diffusion_time`: exact multi-step
models of tabular options from a known transition tensor ``P[s, a, s']``, and the diffusion
time of Machado, Bellemare & Bowling (2017) under the uniform random policy over the
available primitives and options; :func:`mean_first_passage_times` of a (semi-)Markov chain.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from smile_sb3.options import OptionSet

__all__ = [
    "DecisionModel",
    "OptionModel",
    "decision_model",
    "diffusion_time",
    "diffusion_times",
    "mean_first_passage_times",
    "option_models",
]


@dataclass
class OptionModel:
    """Exact multi-step model of one option started in each state.

    Attributes:
        termination: shape ``(n_states, n_states)``; row ``s`` is the distribution of the state
            in which the option, started in ``s``, stops (rows of states outside the
            initiation set are zero).
        duration: shape ``(n_states,)``; expected primitive steps of one execution from ``s``
            (0 outside the initiation set).
        interrupted: shape ``(n_states,)``; probability that the execution is cut by
            ``max_option_steps`` before reaching the subgoal.
        starts: bool array ``(n_states,)``; the states the model was computed for (the
            initiation set).
    """

    termination: np.ndarray
    duration: np.ndarray
    interrupted: np.ndarray
    starts: np.ndarray


def _check_P(P: np.ndarray, options: OptionSet) -> np.ndarray:
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 3 or P.shape[0] != P.shape[2]:
        raise ValueError(f"P must have shape (n_states, n_actions, n_states), got {P.shape}")
    if P.shape[1] != options.n_primitive:
        raise ValueError(
            f"P has {P.shape[1]} primitive actions but the options were made for "
            f"{options.n_primitive}"
        )
    if not np.allclose(P.sum(axis=2), 1.0):
        raise ValueError("P must be row-stochastic: P[s, a, :].sum() == 1 for every s, a")
    for j, o in enumerate(options):
        if o.n_states < P.shape[0]:
            raise ValueError(
                f"option {j} has a policy for {o.n_states} states; P has {P.shape[0]} states"
            )
    return P


def option_models(
    P: np.ndarray, options: OptionSet, max_option_steps: int | None = 1000, tol: float = 1e-13
) -> list[OptionModel]:
    """Exact models of every option of ``options``, executed as :class:`~smile_sb3.OptionsWrapper`
    executes them.

    One execution of option ``j`` from ``s`` is a Markov chain over *configurations* ``(state,
    call stack)``: the innermost running option picks its action in the current state (an
    earlier option is pushed and picks in turn, until a primitive is reached); after the
    primitive move to ``s'``, the options on the stack that terminate in ``s'``
    (:meth:`~smile_sb3.Option.terminates`: the subgoal, or extra termination states) return,
    innermost first, until one that goes on; the execution ends when the stack is empty. As in
    the wrapper, the top-level execution is cut after ``max_option_steps`` primitive steps
    (counted over all levels), and it then stops where it is. The chain is propagated exactly,
    step by step, until the cap or until the probability of still running is below ``tol`` (the
    tail beyond is then dropped: an error below ``tol`` times the remaining steps). With
    ``max_option_steps=None`` the absorbing chain is solved directly.

    Args:
        P: the primitive dynamics, shape ``(n_states, n_primitive, n_states)``, row-stochastic
            (e.g. ``FourRoomEnv.transition_matrix()``), with no absorbing goal.
        options: tabular options (deterministic policies over the earlier options).
        max_option_steps: the wrapper's cap on one top-level execution (``None``: no cap).
        tol: running-probability threshold that ends the step-by-step propagation.

    Returns:
        one :class:`OptionModel` per option, in order.

    Raises:
        ValueError: bad shapes, or with ``max_option_steps=None`` an option that can run
            forever (a cycle that never reaches its subgoal).
    """
    P = _check_P(P, options)
    n, n_prim, _ = P.shape
    opts = list(options)
    models: list[OptionModel] = []
    for j, top in enumerate(opts):
        starts = np.asarray(top.initiation[:n], dtype=bool).copy()
        models.append(_one_option_model(P, opts, j, starts, n_prim, max_option_steps, tol))
    return models


def _resolve(
    opts: Sequence[Any], stack: tuple[int, ...], s: int, n_prim: int
) -> tuple[tuple[int, ...], int]:
    """Push options until the innermost one picks a primitive; return (stack, primitive)."""
    while True:
        a = int(opts[stack[-1]].policy[s])
        if a < n_prim:
            return stack, a
        stack = (*stack, a - n_prim)


def _one_option_model(
    P: np.ndarray,
    opts: Sequence[Any],
    j: int,
    starts: np.ndarray,
    n_prim: int,
    cap: int | None,
    tol: float,
) -> OptionModel:
    n = P.shape[0]
    index: dict[tuple[int, tuple[int, ...]], int] = {}
    conf_state: list[int] = []
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    a_rows: list[int] = []
    a_cols: list[int] = []
    a_vals: list[float] = []

    def get(s: int, stack: tuple[int, ...]) -> int:
        key = (s, stack)
        if key not in index:
            index[key] = len(conf_state)
            conf_state.append(s)
            frontier.append(key)
        return index[key]

    frontier: list[tuple[int, tuple[int, ...]]] = []
    start_ids = {int(s): get(int(s), (j,)) for s in np.flatnonzero(starts)}
    while frontier:
        s, stack = frontier.pop()
        c = index[(s, stack)]
        full, a = _resolve(opts, stack, s, n_prim)
        for s2 in np.flatnonzero(P[s, a] > 0):
            p = float(P[s, a, s2])
            st = full
            while st and opts[st[-1]].terminates(int(s2)):
                st = st[:-1]
            if st:
                rows.append(c)
                cols.append(get(int(s2), st))
                vals.append(p)
            else:
                a_rows.append(c)
                a_cols.append(int(s2))
                a_vals.append(p)
    m = len(conf_state)
    Q = sp.csr_matrix((vals, (rows, cols)), shape=(m, m))
    A = sp.csr_matrix((a_vals, (a_rows, a_cols)), shape=(m, n))
    S = sp.csr_matrix((np.ones(m), (np.arange(m), conf_state)), shape=(m, n))
    term = np.zeros((n, n))
    dur = np.zeros(n)
    intr = np.zeros(n)
    if not start_ids:
        return OptionModel(term, dur, intr, starts)
    sid = np.array(list(start_ids.keys()))
    cid = np.array(list(start_ids.values()))
    if cap is None:
        # rows that can never be absorbed make (I - Q) singular: detect them explicitly
        can_end = np.asarray(A.sum(axis=1)).ravel() > 0
        reach = can_end.copy()
        QT = Q.T.tocsr()
        front = np.flatnonzero(reach)
        while front.size:
            prev = np.flatnonzero(np.asarray(QT[front].sum(axis=0)).ravel() > 0)
            new = prev[~reach[prev]]
            reach[new] = True
            front = new
        if not reach[cid].all():
            bad = sid[~reach[cid]]
            raise ValueError(
                f"option {j} can loop forever from states {bad.tolist()[:10]} (it never reaches "
                f"its subgoal {opts[j].subgoal}); give max_option_steps a value"
            )
        M = (sp.identity(m, format="csc") - Q.tocsc()).tocsc()
        rhs = np.hstack([np.ones((m, 1)), A.toarray()])
        X = spla.spsolve(M, rhs)
        X = np.asarray(X).reshape(m, n + 1)
        dur[sid] = X[cid, 0]
        term[sid] = X[cid, 1:]
        return OptionModel(term, dur, intr, starts)
    QT = Q.T.tocsr()
    AT = A.T.tocsr()
    X = np.zeros((m, sid.size))  # column k: distribution over configurations of start k
    X[cid, np.arange(sid.size)] = 1.0
    T_acc = np.zeros((n, sid.size))
    D_acc = np.zeros(sid.size)
    for _t in range(int(cap)):
        alive = X.sum(axis=0)
        if alive.max() < tol:
            X[:] = 0.0
            break
        D_acc += alive
        T_acc += AT @ X
        X = QT @ X
    rest = X.sum(axis=0)
    T_acc += S.T @ X
    term[sid] = T_acc.T
    dur[sid] = D_acc
    intr[sid] = rest
    return OptionModel(term, dur, intr, starts)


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
    P = _check_P(P, options)
    n, n_prim, _ = P.shape
    M = P.sum(axis=1)
    d = np.full(n, float(n_prim))
    k = np.full(n, n_prim, dtype=np.int64)
    for om in option_models(P, options, max_option_steps):
        M[om.starts] += om.termination[om.starts]
        d[om.starts] += om.duration[om.starts]
        k[om.starts] += 1
    return DecisionModel(M / k[:, None], d / k, k)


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
    # stationary distribution: solve pi (I - M) = 0, sum(pi) = 1
    A = np.vstack([(np.eye(n) - M).T, np.ones((1, n))])
    b = np.zeros(n + 1)
    b[-1] = 1.0
    pi, *_ = np.linalg.lstsq(A, b, rcond=None)
    if not np.allclose(A @ pi, b, atol=1e-8) or pi.min() <= 1e-300:
        raise ValueError("M is not irreducible: some state cannot be reached from another")
    Z = np.linalg.inv(np.eye(n) - M + np.outer(np.ones(n), pi))
    zd = Z @ dd
    c = float(pi @ dd)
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
