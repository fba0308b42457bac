"""Exact models of tabular options executed as :class:`~smile_sb3.OptionsWrapper` executes them.

:func:`option_models`: from a known (or estimated) transition tensor ``P[s, a, s']``, the
distribution of where each option stops, its expected duration and the probability that
``max_option_steps`` cuts it, per start state. Used by :class:`~smile_sb3.SMILe`'s
``initiation_rule="reaching"`` (on the babbling model) and by the experiments' exact analysis
(:mod:`smile_sb3.experiments.analysis`, which re-exports these names).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from smile_sb3.options import OptionSet

__all__ = ["OptionModel", "SparseDynamics", "check_P", "one_option_model", "option_models"]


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


def check_P(P: np.ndarray, options: OptionSet) -> np.ndarray:
    """``P`` as a float array, checked against ``options`` (shape, row sums, policy tables)."""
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
    P = check_P(P, options)
    n, n_prim, _ = P.shape
    opts = list(options)
    models: list[OptionModel] = []
    for j, top in enumerate(opts):
        starts = np.asarray(top.initiation[:n], dtype=bool).copy()
        models.append(one_option_model(P, opts, j, starts, n_prim, max_option_steps, tol))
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


class SparseDynamics:
    """A transition tensor stored as its nonzero rows: ``rows[(s, a)] = (ids, probs)`` (a pair
    missing from ``rows`` stays in ``s``); :func:`one_option_model` takes it in place of a dense
    ``P`` (memory proportional to the transitions, not to ``n_states ** 2``)."""

    def __init__(
        self, n_states: int, n_actions: int, rows: dict[tuple[int, int], tuple[Any, Any]]
    ) -> None:
        self.shape = (int(n_states), int(n_actions), int(n_states))
        self.rows = {
            k: (np.asarray(ids, dtype=np.int64), np.asarray(p, dtype=np.float64))
            for k, (ids, p) in rows.items()
        }

    def row(self, s: int, a: int) -> tuple[np.ndarray, np.ndarray]:
        """The successors of ``(s, a)`` and their probabilities."""
        got = self.rows.get((s, a))
        return got if got is not None else (np.array([s]), np.array([1.0]))


def _row(P: Any, s: int, a: int) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(P, SparseDynamics):
        return P.row(s, a)
    ids = np.flatnonzero(P[s, a] > 0)
    return ids, P[s, a, ids]


def one_option_model(
    P: np.ndarray | SparseDynamics,
    opts: Sequence[Any],
    j: int,
    starts: np.ndarray,
    n_prim: int,
    cap: int | None,
    tol: float,
) -> OptionModel:
    """The model of option ``opts[j]`` (over the earlier ``opts``) started in each state of
    ``starts``; ``cap`` and ``tol`` as in :func:`option_models` (``P`` already checked)."""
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
        ids, probs = _row(P, s, a)
        for s2, p in zip(ids.tolist(), probs.tolist(), strict=True):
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
