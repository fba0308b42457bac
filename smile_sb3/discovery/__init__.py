"""Subgoal rules: SMILe's interest and the other subgoal-discovery rules of the field.

A rule looks at what babbling estimated (the decision-level transition model ``P`` over the
state ids, the visit counts, the per-action counts) and returns the next subgoal, exactly where
SMILe's motivating phase (Eq. 1-2) chooses one. Every rule's options are then learned by the same
skill acquisition and used by the same task learners, so the subgoal choice is the only
difference between them::

    agent = SMILe(env, seed=0, subgoal_rule="betweenness")

Built-in rules (:data:`SUBGOAL_RULES`):

- ``"smile"``: Eq. 1 (local interest) propagated by Eq. 2 (Bonarini, Lazaric & Restelli 2006).
- ``"smile_betweenness"``: SMILe's Eq. 1-2 interest times betweenness centrality (both scaled
  to [0, 1] over the eligible states): a mechanism beyond the paper (issue 21).
- ``"betweenness"``: the state of highest betweenness centrality on the transition graph
  (Simsek & Barto 2008), computed by networkx.
- ``"eigenoptions"``: the extremes of the eigenvectors of the normalized graph Laplacian of the
  primitive transitions seen, smallest non-trivial eigenvalue first; each eigenvector gives two
  subgoals, its maximum and its minimum (Machado, Bellemare & Bowling 2017).
- ``"covering"``: the extremes of the Fiedler vector of the decision-level graph, recomputed
  every iteration (so the edges the options already added are in it; Jinnai, Park, Abel &
  Konidaris 2019).
- ``"random"``: a uniformly random candidate state (the paper's control).
- ``"hallways"``: the doorway cells of a Four-Room map. An *oracle* (it reads the map, not the
  model), for Four-Room only.

A rule sees the model on the states seen while babbling only (``ctx.states``, sorted state ids;
everything in the context is indexed by position in that array, so costs grow with what the
agent visited, not with the state space). Graphs have an edge ``i -> j`` wherever
``P[i, j] > 0`` and ``i != j`` (spectral rules use the undirected version, restricted to its
largest connected component). A rule may only choose a *candidate* (a state left at least
``min_visits`` times) that is not already a subgoal, and returns its *position*.

Example:
    >>> import numpy as np, scipy.sparse as sp
    >>> P = sp.csr_matrix(np.array([[0, 1, 0], [0.5, 0, 0.5], [0, 1, 0]], dtype=float))
    >>> ctx = DiscoveryContext(P=P, counts=np.array([9, 9, 9]), candidates=np.ones(3, bool))
    >>> get_subgoal_rule("betweenness")(ctx).subgoal
    1
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from smile_sb3.interest import SubgoalChoice, choose_subgoal, get_local_interest, global_interest

__all__ = [
    "SUBGOAL_RULES",
    "DiscoveryContext",
    "RuleResult",
    "SubgoalRule",
    "betweenness_rule",
    "betweenness_scores",
    "covering_rule",
    "eigenoptions_rule",
    "fiedler_vector",
    "four_room_hallways",
    "get_subgoal_rule",
    "hallways_rule",
    "laplacian_eigenvectors",
    "random_rule",
    "register_subgoal_rule",
    "smile_betweenness_rule",
    "smile_rule",
]

_DENSE_EIG_MAX = 400
"""Graphs up to this many states are decomposed densely (exact); larger ones by ARPACK."""
_SPECTRAL_TIE = 1e-8
"""Eigenvalues closer than this form one eigenspace, and entries of a unit-scaled eigenvector
closer than this tie (the lowest state id wins). The LAPACK kernel the CPU selects changes the
last digits (about 1e-13); symmetric states and degenerate eigenvalues would otherwise make the
spectral rules' subgoals depend on the machine."""
_EXACT_BETWEENNESS_MAX = 3000
"""Betweenness is exact up to this many states; sampled (``k`` pivots) above."""


@dataclass(frozen=True)
class DiscoveryContext:
    """What a subgoal rule may look at (built by ``SMILe.motivate`` from one babbling phase).

    Example:
        >>> import numpy as np, scipy.sparse as sp
        >>> ctx = DiscoveryContext(P=sp.eye(2, format="csr"), counts=np.array([3, 1]),
        ...                        candidates=np.array([True, False]))
        >>> ctx.n_states
        2
    """

    P: Any
    """Decision-level model over the visited states, ``scipy.sparse`` ``(m, m)``."""
    counts: np.ndarray
    """How often each visited state was left while babbling, shape ``(m,)``."""
    candidates: np.ndarray
    """Bool mask ``(m,)`` of the states a rule may choose (left >= ``min_visits``)."""
    states: np.ndarray | None = None
    """The state id of each position (``None``: position = state id, ``arange(m)``)."""
    known_subgoals: tuple[int, ...] = ()
    """Positions of the subgoals of the options already learned (never chosen again)."""
    gamma: float = 0.9
    """The interest discount (Eq. 2) of the SMILe rule."""
    min_prominence: float = 0.0
    """The SMILe rule's flatness threshold."""
    local_interest: Any = "smile"
    """The SMILe rule's local interest measure (a name or callable)."""
    interest_context: dict[str, Any] = field(default_factory=dict)
    """Extra keyword arguments of the local interest measure (``action_matrices``...)."""
    solver: str = "auto"
    """The SMILe rule's Eq. 2 solver (see :func:`smile_sb3.interest.global_interest`)."""
    primitive_P: Any = None
    """Transitions of the primitive actions alone (``None``: use ``P``)."""
    rng: np.random.Generator | None = None
    """Seeded generator for rules that draw (``random``, sampled betweenness)."""
    env: Any = None
    """The development env (for oracle rules such as ``hallways``)."""

    @property
    def n_states(self) -> int:
        """Number of positions (visited states)."""
        return int(self.P.shape[0])

    def state_ids(self) -> np.ndarray:
        """The state id of every position."""
        if self.states is None:
            return np.arange(self.n_states)
        return np.asarray(self.states, dtype=np.int64)


@dataclass(frozen=True)
class RuleResult:
    """A rule's answer: the choice and, per state, the score it ranked states by.

    Example:
        >>> RuleResult(SubgoalChoice(1, 0.5, "argmax")).choice.subgoal
        1
    """

    choice: SubgoalChoice
    """The subgoal's position in ``ctx.states`` (``None``: nothing to choose; babble again),
    with prominence and reason."""
    scores: np.ndarray | None = None
    """The rule's score at every position ``(m,)`` (``nan`` where it gives none)."""
    local_interest: np.ndarray | None = None
    """The SMILe rule's ``rho`` (other rules: ``None``)."""

    @property
    def subgoal(self) -> int | None:
        return self.choice.subgoal


SubgoalRule = Callable[[DiscoveryContext], RuleResult]
"""A subgoal rule: ``rule(ctx) -> RuleResult``."""


# --- helpers ---------------------------------------------------------------------------------
def _eligible(ctx: DiscoveryContext) -> np.ndarray:
    mask = np.asarray(ctx.candidates, dtype=bool).copy()
    for s in ctx.known_subgoals:
        if 0 <= int(s) < mask.size:
            mask[int(s)] = False
    return mask


def _pick_ranked(ranked: Sequence[int], ctx: DiscoveryContext, scores: np.ndarray) -> RuleResult:
    """The first eligible state of ``ranked``; ``None`` (reason ``no-candidates``) if none."""
    ok = _eligible(ctx)
    for s in ranked:
        if 0 <= int(s) < ok.size and ok[int(s)]:
            return RuleResult(SubgoalChoice(int(s), 1.0, "argmax"), scores)
    return RuleResult(SubgoalChoice(None, 0.0, "no-candidates"), scores)


def _argmax_pick(scores: np.ndarray, ctx: DiscoveryContext) -> RuleResult:
    """The eligible state of highest score (ties: lowest id)."""
    s = np.where(np.isnan(scores), -np.inf, scores)
    order = np.lexsort((np.arange(s.size), -s))  # score descending, then id ascending
    ranked = [int(i) for i in order if np.isfinite(s[i])]
    return _pick_ranked(ranked, ctx, scores)


def _undirected(P: Any) -> sp.csr_matrix:
    """0/1 symmetric adjacency of ``P`` without self-loops."""
    A = sp.csr_matrix(P, dtype=np.float64, copy=True)
    A.setdiag(0.0)
    A.eliminate_zeros()
    A.data[:] = 1.0
    A = ((A + A.T) > 0).astype(np.float64)
    return sp.csr_matrix(A)


def _largest_component(A: sp.csr_matrix) -> np.ndarray:
    from scipy.sparse.csgraph import connected_components

    n_comp, labels = connected_components(A, directed=False)
    if n_comp <= 1:
        return np.arange(A.shape[0])
    sizes = np.bincount(labels)
    return np.flatnonzero(labels == int(np.argmax(sizes)))


def laplacian_eigenvectors(P: Any, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``k`` smallest non-trivial eigenpairs of the normalized graph Laplacian of ``P``.

    ``L = I - D^{-1/2} A D^{-1/2}`` with ``A`` the undirected 0/1 adjacency of ``P``'s
    transition graph (self-loops dropped), restricted to its largest connected component (on
    which the smallest eigenvalue, 0, is trivial and skipped). Small graphs are decomposed
    densely; larger ones by ``scipy.sparse.linalg.eigsh``. Each eigenvector is scaled back by
    ``D^{-1/2}`` (the random-walk Laplacian's eigenvector), divided by its largest magnitude and
    signed so that its first entry of largest magnitude is positive. Results do not depend on
    the CPU's linear-algebra kernel: eigenspaces of equal eigenvalues get a canonical basis and
    entries within :data:`_SPECTRAL_TIE` count as equal.

    Args:
        P: transition matrix of shape ``(n, n)`` (dense or sparse).
        k: number of eigenpairs wanted.

    Returns:
        ``(values, vectors, states)``: eigenvalues ``(m,)`` ascending (``m <= k``), vectors
        ``(len(states), m)``, and the state ids of the component the vectors are indexed by.

    Example:
        >>> import numpy as np
        >>> line = np.diag(np.ones(3), 1) + np.diag(np.ones(3), -1)   # 4 states in a line
        >>> vals, vecs, states = laplacian_eigenvectors(line, 1)
        >>> bool(np.all(np.diff(vecs[:, 0]) < 0) or np.all(np.diff(vecs[:, 0]) > 0))
        True
    """
    A = _undirected(P)
    comp = _largest_component(A)
    A = sp.csr_matrix(A[comp][:, comp])
    n = A.shape[0]
    if n < 2:
        return np.zeros(0), np.zeros((n, 0)), comp
    d = np.asarray(A.sum(axis=1)).ravel()
    dm = 1.0 / np.sqrt(d)
    S = sp.diags(dm) @ A @ sp.diags(dm)  # L = I - S
    m = int(min(k, n - 1))
    if n <= _DENSE_EIG_MAX:
        w, v = np.linalg.eigh(np.eye(n) - S.toarray())
    else:
        import scipy.sparse.linalg as spla

        # shift-invert around a point just below 0: the eigenvalues of L nearest to it are
        # the smallest (L is positive semi-definite); a fixed generic start vector keeps it
        # deterministic (a symmetric one would miss the antisymmetric eigenvectors); a few more
        # than wanted, so that an eigenspace cut at the m-th is whole for _canonical_basis
        L = (sp.identity(n, format="csc") - S).tocsc()
        v0 = np.random.default_rng(0).standard_normal(n)
        extra = max(0, min(4, n - 2 - m))
        w, v = spla.eigsh(L, k=m + 1 + extra, sigma=-1e-3, which="LM", v0=v0, tol=1e-12)
        order = np.argsort(w)
        w, v = w[order], v[:, order]
    vals, vecs = w[1 : m + 1], _canonical_basis(w[1:], v[:, 1:], m) * dm[:, None]
    for j in range(vecs.shape[1]):
        col = vecs[:, j] / (np.max(np.abs(vecs[:, j])) or 1.0)
        i = int(np.argmax(np.abs(col) >= 1.0 - _SPECTRAL_TIE))  # the first extreme entry
        vecs[:, j] = -col if col[i] < 0 else col
    return np.asarray(vals), vecs, comp


def _canonical_basis(vals: np.ndarray, vecs: np.ndarray, m: int) -> np.ndarray:
    """The first ``m`` columns of ``vecs``, each eigenspace in a basis fixed by the space alone.

    Within a cluster of eigenvalues closer than :data:`_SPECTRAL_TIE` any orthonormal basis is
    an eigenbasis, and which one LAPACK returns depends on the CPU. The canonical one:
    Gram-Schmidt on the columns of the space's projector ``V V^T``, in state order, skipping
    those already spanned. The space the ``m``-th column belongs to is taken whole, then cut.

    Example:
        >>> import numpy as np
        >>> c, s = np.cos(0.3), np.sin(0.3)   # a rotated basis of the plane x, y in R^3
        >>> V = np.array([[c, -s], [s, c], [0.0, 0.0]])
        >>> np.round(_canonical_basis(np.array([1.0, 1.0]), V, 2), 6) + 0.0
        array([[1., 0.],
               [0., 1.],
               [0., 0.]])
    """
    out = vecs[:, :m].copy()
    start = 0
    while start < m:
        stop = start + 1
        while stop < vals.size and vals[stop] - vals[stop - 1] < _SPECTRAL_TIE:
            stop += 1
        if stop - start > 1:
            V = vecs[:, start:stop]
            basis: list[np.ndarray] = []
            for i in range(V.shape[0]):
                u = V @ V[i]  # column i of the projector V V^T
                for b in basis:
                    u -= (b @ u) * b
                norm = float(np.linalg.norm(u))
                if norm > 1e-6:
                    basis.append(u / norm)
                    if len(basis) == stop - start:
                        break
            out[:, start : min(stop, m)] = np.stack(basis[: m - start], axis=1)
        start = stop
    return out


def fiedler_vector(P: Any) -> tuple[np.ndarray, np.ndarray]:
    """The Fiedler vector of ``P``'s graph (second eigenvector of the normalized Laplacian).

    Returns:
        ``(vector, states)``: the vector over the states of the largest connected component,
        signed so that its largest-magnitude entry is positive.

    Example:
        >>> import numpy as np
        >>> line = np.diag(np.ones(4), 1) + np.diag(np.ones(4), -1)   # 5 states in a line
        >>> f, states = fiedler_vector(line)
        >>> int(states[np.argmax(f)]) in (0, 4), int(states[np.argmin(f)]) in (0, 4)
        (True, True)
    """
    _, vecs, comp = laplacian_eigenvectors(P, 1)
    if vecs.shape[1] == 0:
        return np.zeros(comp.size), comp
    return vecs[:, 0], comp


def betweenness_scores(
    P: Any, rng: np.random.Generator | None = None, max_exact: int = _EXACT_BETWEENNESS_MAX
) -> np.ndarray:
    """Betweenness centrality of every state on ``P``'s directed transition graph (networkx).

    Shortest paths count edges (``P[s, s'] > 0``, ``s != s'``), as in Simsek & Barto (2008).
    Graphs larger than ``max_exact`` states use ``max_exact`` sampled pivots (seeded by ``rng``).

    Example:
        >>> import numpy as np
        >>> line = np.diag(np.ones(2), 1) + np.diag(np.ones(2), -1)   # 0 - 1 - 2
        >>> betweenness_scores(line).tolist()
        [0.0, 1.0, 0.0]
    """
    import networkx as nx

    A = sp.csr_matrix(P, dtype=np.float64, copy=True)
    A.setdiag(0.0)
    A.eliminate_zeros()
    G = nx.from_scipy_sparse_array(A, create_using=nx.DiGraph)
    n = A.shape[0]
    kwargs: dict[str, Any] = {}
    if n > max_exact:
        seed = int((rng or np.random.default_rng(0)).integers(2**31))
        kwargs = {"k": int(max_exact), "seed": seed}
    bc = nx.betweenness_centrality(G, normalized=True, **kwargs)
    return np.array([bc.get(i, 0.0) for i in range(n)], dtype=np.float64)


def four_room_hallways(env: Any) -> list[int]:
    """The doorway states of a Four-Room map: free cells whose only free 4-neighbours are two
    opposite ones *and* which lie in a wall line (a wall on both other sides).

    Example:
        >>> from smile_sb3.envs import FourRoomEnv
        >>> len(four_room_hallways(FourRoomEnv()))
        4
    """
    base = getattr(env, "unwrapped", env)
    walls = getattr(base, "walls", None)
    if walls is None or not hasattr(base, "state"):
        raise TypeError(
            "the 'hallways' rule is an oracle for FourRoomEnv only (it reads the map's walls); "
            f"got {type(base).__name__}: use another subgoal_rule"
        )
    H, W = walls.shape

    def free(r: int, c: int) -> bool:
        return 0 <= r < H and 0 <= c < W and not walls[r, c]

    out = []
    for s in range(int(base.n_states)):
        r, c = base.cell(s)
        ns, ew = free(r - 1, c) and free(r + 1, c), free(r, c - 1) and free(r, c + 1)
        if ns and not free(r, c - 1) and not free(r, c + 1):
            out.append(s)
        elif ew and not free(r - 1, c) and not free(r + 1, c):
            out.append(s)
    return out


# --- the rules -------------------------------------------------------------------------------
def smile_rule(ctx: DiscoveryContext) -> RuleResult:
    """SMILe's interest: ``rho`` (Eq. 1 or the configured local measure), ``I`` by Eq. 2 on the
    states seen, ``argmax I`` over the candidates; ``None`` when ``I`` is flat
    (see :func:`smile_sb3.interest.choose_subgoal`)."""
    sub_ctx = dict(ctx.interest_context)
    sub_ctx["counts"] = np.asarray(ctx.counts)
    measure = get_local_interest(ctx.local_interest)
    rho = np.asarray(measure(ctx.P, **sub_ctx), dtype=np.float64)
    interest = global_interest(ctx.P, rho, ctx.gamma, method=ctx.solver)  # type: ignore[arg-type]
    cand = np.asarray(ctx.candidates, dtype=bool)
    choice = choose_subgoal(interest, cand, ctx.gamma, ctx.min_prominence, list(ctx.known_subgoals))
    return RuleResult(choice, interest, rho)


def smile_betweenness_rule(ctx: DiscoveryContext) -> RuleResult:
    """SMILe's interest weighted by betweenness (an option beyond the paper, issue 21).

    Eq. 1-2 as in :func:`smile_rule`, and the same flatness test (a flat ``I`` still means
    "babble again"); but the subgoal is the eligible state of highest
    ``score = (I - min I) / (max I - min I) * b / max b``, the min and max taken over the
    eligible states and ``b`` the betweenness centrality of :func:`betweenness_scores`: a state
    must be both interesting and on many shortest paths of the decision-level graph. Where every
    eligible state has the same ``I`` (or ``b`` is zero on all of them) the missing factor is 1.
    Ties go to the lowest position.

    Example:
        >>> import numpy as np, scipy.sparse as sp
        >>> line = np.diag(np.ones(4), 1) + np.diag(np.ones(4), -1)   # 0 - 1 - 2 - 3 - 4
        >>> P = sp.csr_matrix(line / line.sum(axis=1, keepdims=True))
        >>> rho = lambda P, **kw: np.array([1.0, 0.8, 0.1, 0.0, 0.0])  # gamma = 0: I = rho
        >>> ctx = DiscoveryContext(P=P, counts=np.full(5, 9), candidates=np.ones(5, bool),
        ...                        gamma=0.0, local_interest=rho)
        >>> r = get_subgoal_rule("smile_betweenness")(ctx)   # b / max b = [0, .75, 1, .75, 0]
        >>> r.subgoal, r.scores.round(2).tolist()
        (1, [0.0, 0.6, 0.1, 0.0, 0.0])
    """
    base = smile_rule(ctx)
    if base.subgoal is None:
        return base
    ok = _eligible(ctx)
    interest = np.asarray(base.scores, dtype=np.float64)
    between = betweenness_scores(ctx.P, ctx.rng)
    score = _unit(interest, ok, shift=True) * _unit(between, ok, shift=False)
    score = np.where(ok, score, np.nan)
    best = int(np.argmax(np.where(ok, score, -np.inf)))  # ties: the lowest position
    return RuleResult(
        SubgoalChoice(best, base.choice.prominence, "argmax"), score, base.local_interest
    )


def _unit(values: np.ndarray, ok: np.ndarray, shift: bool) -> np.ndarray:
    """``values`` scaled to [0, 1] over the positions ``ok`` (min-max, or by the max when
    ``shift`` is false); ones where it is constant (or zero) there."""
    v = values[ok]
    lo = float(v.min()) if shift else 0.0
    span = float(v.max()) - lo
    if span <= 0.0:
        return np.ones_like(values)
    return (values - lo) / span


def betweenness_rule(ctx: DiscoveryContext) -> RuleResult:
    """The eligible state of highest betweenness centrality (Simsek & Barto 2008)."""
    scores = betweenness_scores(ctx.P, ctx.rng)
    return _argmax_pick(scores, ctx)


def _first_max(values: np.ndarray) -> int:
    """The first position within :data:`_SPECTRAL_TIE` of ``values``' maximum.

    Example:
        >>> _first_max(np.array([0.2, 1.0 - 1e-13, 1.0, 0.5]))
        1
    """
    return int(np.argmax(values >= np.max(values) - _SPECTRAL_TIE))


def _spectral_scores(vecs: np.ndarray, comp: np.ndarray, n: int, col: int) -> np.ndarray:
    scores = np.full(n, np.nan)
    if vecs.shape[1] > col:
        scores[comp] = vecs[:, col]
    return scores


def eigenoptions_rule(ctx: DiscoveryContext) -> RuleResult:
    """Eigenoptions' subgoals (Machado, Bellemare & Bowling 2017) on the primitive graph.

    Eigenvector ``e_1, e_2, ...`` (smallest non-trivial eigenvalue first) each give two
    subgoals: ``argmax e_i`` (the eigenpurpose ``e_i``'s terminal state) then ``argmin e_i``
    (that of ``-e_i``). The rule returns the first of this list that is eligible.
    """
    P = ctx.P if ctx.primitive_P is None else ctx.primitive_P
    n = P.shape[0]
    want = len(ctx.known_subgoals) + 8
    _, vecs, comp = laplacian_eigenvectors(P, want)
    ranked: list[int] = []
    for j in range(vecs.shape[1]):
        ranked += [int(comp[_first_max(vecs[:, j])]), int(comp[_first_max(-vecs[:, j])])]
    return _pick_ranked(ranked, ctx, _spectral_scores(vecs, comp, n, 0))


def covering_rule(ctx: DiscoveryContext) -> RuleResult:
    """Covering options' subgoal (Jinnai, Park, Abel & Konidaris 2019).

    The Fiedler vector of the decision-level graph of this iteration's model (the earlier
    options' jumps are edges of it, which is how the paper's "add the option's edge, recompute"
    happens here); its two extremes, the larger magnitude first. If neither is eligible, the
    states follow by decreasing ``|f|``.
    """
    n = ctx.P.shape[0]
    f, comp = fiedler_vector(ctx.P)
    scores = np.full(n, np.nan)
    scores[comp] = f
    if f.size == 0:
        return RuleResult(SubgoalChoice(None, 0.0, "no-candidates"), scores)
    hi, lo = _first_max(f), _first_max(-f)
    ends = [hi, lo] if abs(f[hi]) >= abs(f[lo]) - _SPECTRAL_TIE else [lo, hi]
    rest = np.lexsort((comp, -np.round(np.abs(f) / _SPECTRAL_TIE)))
    ranked = [int(comp[i]) for i in ends] + [int(comp[i]) for i in rest]
    return _pick_ranked(ranked, ctx, scores)


def random_rule(ctx: DiscoveryContext) -> RuleResult:
    """A uniformly random eligible state (the paper's *Random* control)."""
    ok = np.flatnonzero(_eligible(ctx))
    if ok.size == 0:
        return RuleResult(SubgoalChoice(None, 0.0, "no-candidates"))
    rng = ctx.rng if ctx.rng is not None else np.random.default_rng(0)
    return RuleResult(SubgoalChoice(int(ok[int(rng.integers(ok.size))]), 1.0, "random"))


def hallways_rule(ctx: DiscoveryContext) -> RuleResult:
    """Oracle for Four-Room: the next doorway cell (in state-id order) not yet a subgoal.

    Reads the map (``ctx.env``), not the model: a labelled upper reference, not a discovery
    rule. A doorway must have been seen while babbling, but need not have been left
    ``min_visits`` times.
    """
    pos = {int(s): i for i, s in enumerate(ctx.state_ids())}
    doors = [pos[s] for s in four_room_hallways(ctx.env) if s in pos]  # the doorways seen
    known = {int(s) for s in ctx.known_subgoals}
    scores = np.zeros(ctx.n_states)
    scores[doors] = 1.0
    for i in doors:
        if i not in known:
            return RuleResult(SubgoalChoice(int(i), 1.0, "oracle"), scores)
    return RuleResult(SubgoalChoice(None, 0.0, "no-candidates"), scores)


SUBGOAL_RULES: dict[str, SubgoalRule] = {
    "smile": smile_rule,
    "smile_betweenness": smile_betweenness_rule,
    "betweenness": betweenness_rule,
    "eigenoptions": eigenoptions_rule,
    "covering": covering_rule,
    "random": random_rule,
    "hallways": hallways_rule,
}
"""Subgoal rules by name (``SMILe(subgoal_rule=...)``, ``--subgoal-rule``)."""


def register_subgoal_rule(name: str, rule: Callable[[DiscoveryContext], RuleResult]) -> None:
    """Make a subgoal rule available by name (``rule(ctx: DiscoveryContext) -> RuleResult``).

    Example:
        >>> import numpy as np
        >>> from smile_sb3.interest import SubgoalChoice
        >>> register_subgoal_rule("first", lambda ctx: RuleResult(SubgoalChoice(0, 1.0, "x")))
        >>> "first" in SUBGOAL_RULES
        True
        >>> del SUBGOAL_RULES["first"]
    """
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a non-empty str, got {name!r}")
    if not callable(rule):
        raise TypeError(f"rule must be callable, got {type(rule).__name__}")
    SUBGOAL_RULES[name] = rule


def get_subgoal_rule(rule: str | Callable[[DiscoveryContext], RuleResult]) -> SubgoalRule:
    """Look a subgoal rule up by name (or pass a callable through).

    Example:
        >>> get_subgoal_rule("covering") is covering_rule
        True
    """
    if callable(rule):
        return rule
    try:
        return SUBGOAL_RULES[rule]
    except (KeyError, TypeError):
        raise ValueError(
            f"subgoal_rule must be one of {sorted(SUBGOAL_RULES)} or a callable, got {rule!r}"
        ) from None
