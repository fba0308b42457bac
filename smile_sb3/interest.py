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
    "DIRECT_MAX_STATES",
    "LOCAL_INTEREST",
    "SubgoalChoice",
    "choose_subgoal",
    "controllability_local_interest",
    "entropy_local_interest",
    "get_local_interest",
    "global_interest",
    "register_local_interest",
    "select_solver",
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


DIRECT_MAX_STATES = 5_000
"""Largest ``n_states`` that ``method="auto"`` solves directly (sparse LU / dense solve).

Chosen by measurement (``benchmarks/bench_scale.py``, interest-solve table, open-grid random
walks): both solvers take a few milliseconds up to about 2,000 states, the iterative one is 2x
faster at 2,000 and 5x at 5,000 states but the direct solve still takes under 0.1 s there and
needs no tolerance (the paper's worlds, Playworld's 2,640 states included, keep their exact
answers); beyond, LU time and fill-in memory grow super-linearly (18.8 s and 1.8 GB at 1e6
states against about 1 s for the iterative solve)."""

Solver = Literal["direct", "iterative"]


def select_solver(P: Matrix, method: str = "auto") -> Solver:
    """The solver :func:`global_interest` uses for ``P`` with ``method``.

    ``"auto"`` is ``"direct"`` up to :data:`DIRECT_MAX_STATES` states, ``"iterative"`` above.

    Example:
        >>> import scipy.sparse as sp
        >>> select_solver(sp.identity(10)), select_solver(sp.identity(10**6))
        ('direct', 'iterative')
        >>> select_solver(sp.identity(10), "iterative")
        'iterative'
    """
    if method == "auto":
        return "direct" if int(P.shape[0]) <= DIRECT_MAX_STATES else "iterative"
    if method in ("direct", "iterative"):
        return method  # type: ignore[return-value]
    raise ValueError(f"method must be 'auto', 'direct' or 'iterative', got {method!r}")


def global_interest(
    P: Matrix,
    rho: np.ndarray | Sequence[float],
    gamma: float = 0.9,
    method: Literal["auto", "direct", "iterative"] = "auto",
    tol: float = 1e-12,
    max_iter: int = 100_000,
) -> np.ndarray:
    """Global interest, Eq. 2: the solution of ``I = rho + gamma P I``.

    ``"direct"`` solves ``(Id - gamma P) I = rho`` (sparse LU for sparse ``P``). ``"iterative"``
    starts from a BiCGSTAB solve of the same system and finishes with iterative policy
    evaluation, Eq. 2 as the update rule, stopped when the update is below
    ``tol * (1 - gamma)`` (or when it is at rounding level); as ``P`` is (sub-)stochastic this
    bounds the error of ``I`` by ``tol`` in max-norm whatever the Krylov step returned.
    ``"auto"`` (default) picks by size (:func:`select_solver`): direct up to
    :data:`DIRECT_MAX_STATES` states, iterative above (a 1e6-state random walk in about a
    second, without LU fill-in).

    Args:
        P: transition matrix of shape ``(n_states, n_states)``.
        rho: local interest of shape ``(n_states,)``.
        gamma: discount in ``[0, 1)``.
        method: ``"auto"``, ``"direct"`` or ``"iterative"``.
        tol: max-norm accuracy of the iterative method.
        max_iter: iteration cap of each stage of the iterative method.

    Returns:
        ``I`` of shape ``(n_states,)``.

    Raises:
        RuntimeError: the iterative method did not reach ``tol`` in ``max_iter`` iterations.

    Example:
        >>> import numpy as np
        >>> P = np.array([[0.0, 1.0], [1.0, 0.0]])
        >>> global_interest(P, [1.0, 0.0], gamma=0.5).round(4).tolist()
        [1.3333, 0.6667]
        >>> global_interest(P, [1.0, 0.0], gamma=0.5, method="iterative").round(4).tolist()
        [1.3333, 0.6667]
    """
    gamma = check_gamma(gamma)
    P = _check_P(P)
    r = np.asarray(rho, dtype=np.float64).ravel()
    n = P.shape[0]
    if r.shape != (n,):
        raise ValueError(f"rho must have shape ({n},) to match P, got {np.shape(rho)}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or not tol > 0:
        raise ValueError(f"tol must be a positive number, got {tol!r}")
    solver = select_solver(P, method)
    if solver == "direct":
        if sp.issparse(P):
            A = (sp.identity(n, format="csc") - gamma * sp.csc_matrix(P)).tocsc()
            return np.asarray(spla.spsolve(A, r), dtype=np.float64).reshape(n)
        return np.linalg.solve(np.eye(n) - gamma * np.asarray(P, dtype=np.float64), r)
    return _iterative_interest(P, r, gamma, float(tol), int(max_iter))


def _iterative_interest(
    P: Matrix, r: np.ndarray, gamma: float, tol: float, max_iter: int
) -> np.ndarray:
    """BiCGSTAB on ``(Id - gamma P) I = rho``, then Eq. 2 sweeps to a change < ``tol (1-gamma)``."""
    M = sp.csr_matrix(P) if sp.issparse(P) else np.asarray(P, dtype=np.float64)  # no copy
    n = r.size
    stop = tol * (1.0 - gamma)
    x = r.copy()
    if gamma > 0 and n > 1:
        y = _bicgstab(M, gamma, r, x, 0.1 * stop, min(max_iter, 1000))
        if y is not None:
            x = y
    for _ in range(max_iter):
        nxt = M @ x
        nxt *= gamma
        nxt += r
        x -= nxt
        gap = _max_abs(x, x)
        x = nxt
        # a change at rounding level ends it too (tol * (1 - gamma) may lie below it)
        if gap <= stop or gap <= 8 * _EPS * float(np.max(np.abs(x), initial=0.0)):
            return np.asarray(x, dtype=np.float64).reshape(n)
    raise RuntimeError(f"global_interest did not converge in max_iter={max_iter} iterations")


_EPS = float(np.finfo(np.float64).eps)


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    # not BLAS: a threaded ddot is slow on a busy machine and its sum order depends on threads
    return float(np.einsum("i,i->", a, b))


def _max_abs(a: np.ndarray, scratch: np.ndarray) -> float:
    np.abs(a, out=scratch)
    return float(scratch.max(initial=0.0))


def _bicgstab(
    M: Matrix, gamma: float, b: np.ndarray, x0: np.ndarray, atol: float, maxiter: int
) -> np.ndarray | None:
    """BiCGSTAB (van der Vorst 1992) for ``(Id - gamma M) x = b``, to max-norm residual ``atol``.

    In-place vector updates with one scratch vector (memory: 7 vectors and no copy of ``M``).
    Returns ``None`` on a breakdown or a non-finite iterate (the caller falls back to sweeps).
    """

    def apply(v: np.ndarray) -> np.ndarray:  # (Id - gamma M) v, in a new vector
        w = np.asarray(M @ v, dtype=np.float64)
        w *= -gamma
        w += v
        return w

    x = x0.copy()
    r = b - apply(x)
    r_hat = r.copy()
    p = np.zeros_like(r)
    v = np.zeros_like(r)
    tmp = np.empty_like(r)
    rho_old = alpha = omega = 1.0
    for _ in range(maxiter):
        if _max_abs(r, tmp) <= atol:
            break
        rho = _dot(r_hat, r)
        if rho == 0.0 or omega == 0.0:
            break
        beta = (rho / rho_old) * (alpha / omega)
        np.multiply(v, omega, out=tmp)
        p -= tmp
        p *= beta
        p += r
        v = apply(p)
        denom = _dot(r_hat, v)
        if denom == 0.0:
            break
        alpha = rho / denom
        np.multiply(v, alpha, out=tmp)
        r -= tmp  # r is now s
        np.multiply(p, alpha, out=tmp)
        x += tmp
        if _max_abs(r, tmp) <= atol:
            break
        t = apply(r)
        tt = _dot(t, t)
        omega = _dot(t, r) / tt if tt > 0 else 0.0
        np.multiply(r, omega, out=tmp)
        x += tmp
        t *= omega
        r -= t
        rho_old = rho
    return x if bool(np.all(np.isfinite(x))) else None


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
