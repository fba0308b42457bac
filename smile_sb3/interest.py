"""Interest functions of SMILe: local interest (Eq. 1 and alternatives), global interest (Eq. 2).

All functions take a transition matrix ``P`` of shape ``(n_states, n_states)``, row-stochastic
(rows of states never left may be all zero), as a dense ``ndarray`` or a ``scipy.sparse`` matrix.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from smile_sb3._validation import check_gamma

__all__ = [
    "LOCAL_INTEREST",
    "SubgoalChoice",
    "choose_subgoal",
    "controllability_local_interest",
    "entropy_local_interest",
    "get_local_interest",
    "global_interest",
    "register_local_interest",
    "smile_local_interest",
]

Matrix = Any
"""A dense ``ndarray`` or a ``scipy.sparse`` matrix / array."""


def _check_P(P: Any, name: str = "P") -> Matrix:
    if not (isinstance(P, np.ndarray) or sp.issparse(P)):
        try:
            P = np.asarray(P, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise TypeError(
                f"{name} must be an ndarray or scipy.sparse matrix, got {type(P).__name__}"
            ) from exc
    if P.ndim != 2 or P.shape[0] != P.shape[1]:
        raise ValueError(
            f"{name} must be a square (n_states, n_states) matrix, got shape {P.shape}"
        )
    return P


def _rowsum(P: Matrix) -> np.ndarray:
    return np.asarray(P.sum(axis=1)).ravel().astype(np.float64)


def _colsum(P: Matrix) -> np.ndarray:
    return np.asarray(P.sum(axis=0)).ravel().astype(np.float64)


def _diag(P: Matrix) -> np.ndarray:
    return np.asarray(P.diagonal()).ravel().astype(np.float64)


def smile_local_interest(P: Matrix) -> np.ndarray:
    """SMILe's local interest, Eq. 1: ``rho(s) = (1 - p_in(s)) - p_in(s) (1 - p_out(s))``.

    with ``p_in(s) = (1/|S|) sum_s' P(s', s)`` (the probability of entering ``s`` in one step
    from a uniformly random state) and ``p_out(s) = sum_{s' != s} P(s, s')`` (the probability of
    leaving ``s`` in one step), exactly as the paper writes them.

    Args:
        P: transition matrix of shape ``(n_states, n_states)``.

    Returns:
        ``rho`` of shape ``(n_states,)``.

    Example:
        >>> import numpy as np
        >>> P = np.array([[0.0, 1.0, 0.0], [0.5, 0.0, 0.5], [0.0, 1.0, 0.0]])
        >>> smile_local_interest(P).round(4).tolist()
        [0.8333, 0.3333, 0.8333]
    """
    P = _check_P(P)
    n = P.shape[0]
    if n == 0:
        return np.zeros(0)
    p_in = _colsum(P) / n
    p_out = _rowsum(P) - _diag(P)
    return (1.0 - p_in) - p_in * (1.0 - p_out)


def entropy_local_interest(P: Matrix) -> np.ndarray:
    """Transition entropy (Ratitch & Precup 2003): ``rho(s) = -sum_s' P(s, s') log P(s, s')``.

    High where the next state is least predictable under the babbling policy. Nats.

    Example:
        >>> import numpy as np
        >>> entropy_local_interest(np.array([[0.5, 0.5], [1.0, 0.0]])).round(4).tolist()
        [0.6931, 0.0]
    """
    P = _check_P(P)
    if sp.issparse(P):
        Q = sp.csr_matrix(P, dtype=np.float64, copy=True)
        Q.data = np.where(Q.data > 0, -Q.data * np.log(np.where(Q.data > 0, Q.data, 1.0)), 0.0)
        return _rowsum(Q)
    A = np.asarray(P, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(A > 0, -A * np.log(np.where(A > 0, A, 1.0)), 0.0)
    return terms.sum(axis=1)


def controllability_local_interest(
    P: Matrix, action_matrices: Sequence[Matrix] | None = None
) -> np.ndarray:
    """Controllability (after Ratitch & Precup 2003): how much the choice of action decides
    the next state.

    Formalised here as the mutual information between the (uniformly chosen) action and the next
    state, ``rho(s) = H(S' | s) - mean_a H(S' | s, a)``, in nats, averaged over the actions tried
    in ``s``. It needs the per-action matrices ``P_a`` (see
    :meth:`smile_sb3.model.TransitionModel.action_matrices`); without them it is 0 everywhere.

    Example:
        >>> import numpy as np
        >>> P = np.array([[0.5, 0.5], [0.5, 0.5]])
        >>> Pa = [np.array([[1.0, 0.0], [0.5, 0.5]]), np.array([[0.0, 1.0], [0.5, 0.5]])]
        >>> controllability_local_interest(P, Pa).round(4).tolist()
        [0.6931, 0.0]
    """
    P = _check_P(P)
    n = P.shape[0]
    if not action_matrices:
        return np.zeros(n)
    h = entropy_local_interest(P)
    cond = np.zeros(n)
    tried = np.zeros(n)
    for Pa in action_matrices:
        Pa = _check_P(Pa, "action_matrices[i]")
        if Pa.shape != P.shape:
            raise ValueError(f"action matrices must have P's shape {P.shape}, got {Pa.shape}")
        has = _rowsum(Pa) > 0
        cond += np.where(has, entropy_local_interest(Pa), 0.0)
        tried += has
    mean_cond = np.divide(cond, tried, out=np.zeros(n), where=tried > 0)
    return np.where(tried > 0, np.maximum(h - mean_cond, 0.0), 0.0)


class LocalInterest(Protocol):
    def __call__(self, P: Matrix, **context: Any) -> np.ndarray: ...


def _wrap(fn: Callable[..., np.ndarray], uses: tuple[str, ...] = ()) -> LocalInterest:
    def measure(P: Matrix, **context: Any) -> np.ndarray:
        return fn(P, *(context.get(k) for k in uses))

    measure.__doc__ = fn.__doc__
    measure.__name__ = fn.__name__
    return measure


LOCAL_INTEREST: dict[str, LocalInterest] = {
    "smile": _wrap(smile_local_interest),
    "entropy": _wrap(entropy_local_interest),
    "controllability": _wrap(controllability_local_interest, ("action_matrices",)),
}


def register_local_interest(name: str, fn: LocalInterest) -> None:
    """Make a local interest measure available by name (``fn(P, **context) -> rho``).

    ``context`` holds ``action_matrices`` (per-action ``P_a``) and ``counts`` (visits per state).

    Example:
        >>> import numpy as np
        >>> register_local_interest("visits", lambda P, **ctx: -np.asarray(ctx["counts"], float))
        >>> get_local_interest("visits")(np.eye(2), counts=[3, 1]).tolist()
        [-3.0, -1.0]
        >>> del LOCAL_INTEREST["visits"]
    """
    if not callable(fn):
        raise TypeError(f"fn must be callable, got {type(fn).__name__}")
    LOCAL_INTEREST[str(name)] = fn


def get_local_interest(name: str | LocalInterest) -> LocalInterest:
    """Look up a local interest measure by name (or pass a callable through).

    Example:
        >>> import numpy as np
        >>> get_local_interest("smile")(np.array([[0.0, 1.0], [1.0, 0.0]])).tolist()
        [0.5, 0.5]
    """
    if callable(name):
        return name
    try:
        return LOCAL_INTEREST[name]
    except KeyError:
        raise ValueError(
            f"local_interest must be one of {sorted(LOCAL_INTEREST)} or a callable, got {name!r}"
        ) from None


def global_interest(
    P: Matrix,
    rho: np.ndarray | Sequence[float],
    gamma: float = 0.9,
    method: Literal["direct", "iterative"] = "direct",
    tol: float = 1e-12,
    max_iter: int = 100_000,
) -> np.ndarray:
    """Global interest, Eq. 2: the solution of ``I = rho + gamma P I``.

    ``"direct"`` solves ``(Id - gamma P) I = rho`` (sparse LU for sparse ``P``); ``"iterative"``
    is iterative policy evaluation with Eq. 2 as the update rule, stopped when the update is
    below ``tol * (1 - gamma)`` (so the error is below ``tol``).

    Args:
        P: transition matrix of shape ``(n_states, n_states)``.
        rho: local interest of shape ``(n_states,)``.
        gamma: discount in ``[0, 1)``.
        method: ``"direct"`` or ``"iterative"``.
        tol: accuracy of the iterative method.
        max_iter: iteration cap of the iterative method.

    Returns:
        ``I`` of shape ``(n_states,)``.

    Example:
        >>> import numpy as np
        >>> P = np.array([[0.0, 1.0], [1.0, 0.0]])
        >>> global_interest(P, [1.0, 0.0], gamma=0.5).round(4).tolist()
        [1.3333, 0.6667]
    """
    gamma = check_gamma(gamma)
    P = _check_P(P)
    r = np.asarray(rho, dtype=np.float64).ravel()
    n = P.shape[0]
    if r.shape != (n,):
        raise ValueError(f"rho must have shape ({n},) to match P, got {np.shape(rho)}")
    if method == "direct":
        if sp.issparse(P):
            A = (sp.identity(n, format="csc") - gamma * sp.csc_matrix(P)).tocsc()
            return np.asarray(spla.spsolve(A, r), dtype=np.float64).reshape(n)
        return np.linalg.solve(np.eye(n) - gamma * np.asarray(P, dtype=np.float64), r)
    if method == "iterative":
        G = gamma * (sp.csr_matrix(P) if sp.issparse(P) else np.asarray(P, dtype=np.float64))
        x = r.copy()
        stop = tol * (1.0 - gamma) if gamma > 0 else np.inf
        for _ in range(int(max_iter)):
            nxt = r + G @ x
            if np.max(np.abs(nxt - x), initial=0.0) <= stop:
                return np.asarray(nxt)
            x = nxt
        raise RuntimeError(f"global_interest did not converge in max_iter={max_iter} iterations")
    raise ValueError(f"method must be 'direct' or 'iterative', got {method!r}")


@dataclass(frozen=True)
class SubgoalChoice:
    """Outcome of the motivating phase's subgoal choice.

    Example:
        >>> c = SubgoalChoice(subgoal=3, prominence=0.4, reason="argmax")
        >>> c.subgoal, c.reason
        (3, 'argmax')
    """

    subgoal: int | None
    """The chosen state, or ``None`` when nothing is interesting (babble again)."""
    prominence: float
    """``|S| (1 - gamma) (max I - median I)`` over the candidates (see :func:`choose_subgoal`)."""
    reason: str
    """Why this outcome: ``"argmax"``, ``"flat"`` or ``"no-candidates"``."""


def choose_subgoal(
    interest: np.ndarray,
    candidates: np.ndarray | None = None,
    gamma: float = 0.9,
    min_prominence: float = 0.0,
    exclude: Sequence[int] = (),
) -> SubgoalChoice:
    """Pick ``argmax_s I(s)`` among candidate states, or report that nothing is interesting.

    The rule for "no interesting state can be identified" (Algorithm 1, line 13): the interest
    is *flat* when its prominence ``|S| (1 - gamma) (max I - median I)`` over the candidates is
    below ``min_prominence``. Multiplying by ``1 - gamma`` puts it in the units of the local
    interest, and by ``|S|`` in units of one state's share of the in-flow (Eq. 1's ``p_in`` is
    ``1/|S|`` times a column sum), so the threshold does not depend on the size of the world.
    Ties in the argmax go to the lowest state id.

    Args:
        interest: ``I`` of shape ``(n_states,)``.
        candidates: bool mask of shape ``(n_states,)`` of eligible states (default: all).
        gamma: the discount used for ``I``.
        min_prominence: threshold of the flatness rule (``0`` never reports flat unless
            ``I`` is exactly constant).
        exclude: states that may not be chosen (e.g. existing subgoals).

    Example:
        >>> import numpy as np
        >>> choose_subgoal(np.array([1.0, 3.0, 2.0]), gamma=0.5).subgoal
        1
    """
    I_ = np.asarray(interest, dtype=np.float64).ravel()
    n = I_.size
    mask = np.ones(n, dtype=bool) if candidates is None else np.asarray(candidates, bool).copy()
    if mask.shape != (n,):
        raise ValueError(f"candidates must have shape ({n},), got {mask.shape}")
    for s in exclude:
        if 0 <= int(s) < n:
            mask[int(s)] = False
    if not mask.any():
        return SubgoalChoice(None, 0.0, "no-candidates")
    vals = I_[mask]
    prom = float(n * (1.0 - gamma) * (vals.max() - np.median(vals)))
    if prom <= min_prominence and (min_prominence > 0 or vals.max() == vals.min()):
        return SubgoalChoice(None, prom, "flat")
    idx = np.flatnonzero(mask)
    return SubgoalChoice(int(idx[int(np.argmax(vals))]), prom, "argmax")
