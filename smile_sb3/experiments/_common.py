"""Helpers shared by the experiment scripts of :mod:`smile_sb3.experiments`.

- :func:`task_seed`: a deterministic 32-bit seed from a tuple of integer keys
  (``np.random.SeedSequence``), so that every task of an experiment is seeded by *what* it is,
  never by the worker or the order it ran in.
- :func:`run_tasks`: map a picklable function over tasks, in a process pool or in-process, with
  a tqdm progress bar; results come back in task order, whatever ``jobs`` is.
- :func:`bootstrap_ci`: percentile bootstrap confidence interval of a statistic.
- :func:`option_models` / :func:`decision_model` / :func:`diffusion_time`: exact multi-step
  models of tabular options from a known transition tensor ``P[s, a, s']``, and the diffusion
  time of Machado, Bellemare & Bowling (2017) under the uniform random policy over the
  available primitives and options.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from smile_sb3.options import OptionSet

__all__ = [
    "DecisionModel",
    "OptionModel",
    "add_dataclass_args",
    "bootstrap_ci",
    "check_jobs",
    "dataclass_field_docs",
    "dataclass_from_args",
    "decision_model",
    "diffusion_time",
    "diffusion_times",
    "mean_first_passage_times",
    "option_models",
    "run_tasks",
    "task_learner_kwargs",
    "task_seed",
]

T = TypeVar("T")
R = TypeVar("R")


# --- seeding -------------------------------------------------------------------------------------
def task_seed(*keys: int) -> int:
    """A seed in ``[0, 2**32)`` determined by ``keys`` alone.

    Args:
        *keys: non-negative integers naming the task, e.g. ``(base_seed, dev_seed, goal, method)``.

    Returns:
        ``SeedSequence(keys).generate_state(1)[0]`` as a Python int.

    Raises:
        ValueError: no key, or a negative key.

    Example:
        >>> task_seed(0, 1, 2) == task_seed(0, 1, 2) != task_seed(0, 2, 1)
        True
    """
    if not keys:
        raise ValueError("task_seed needs at least one key")
    ks = [int(k) for k in keys]
    if min(ks) < 0:
        raise ValueError(f"task_seed keys must be >= 0, got {ks}")
    return int(np.random.SeedSequence(ks).generate_state(1)[0])


# --- process pool --------------------------------------------------------------------------------
def check_jobs(jobs: int) -> int:
    """Validate a ``--jobs`` value: ``>= 1``, or ``0`` / negative for "all CPUs".

    Returns:
        the number of worker processes to use.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)):
        raise TypeError(f"jobs must be an int, got {jobs!r}")
    if jobs <= 0:
        return max(1, os.cpu_count() or 1)
    return int(jobs)


def task_learner_kwargs(cfg: Any) -> dict[str, Any]:
    """``OptionQLearning`` keyword arguments of an experiment's task learners.

    Reads the config's ``interrupt``, ``intra_option``, ``tie_break`` and ``paper_literal``
    fields (``paper_literal=True`` gives the paper's SMDP Q-learning with random ties, whatever
    the other three say) and raises ``ValueError`` naming a bad one.

    Example:
        >>> from types import SimpleNamespace as NS
        >>> task_learner_kwargs(NS(interrupt=True, intra_option=True, tie_break="primitives",
        ...                        paper_literal=True))
        {'interrupt': False, 'intra_option': False, 'tie_break': 'random'}
    """
    from smile_sb3.tabular import PAPER_LITERAL, TIE_BREAKS

    for name in ("interrupt", "intra_option", "paper_literal"):
        v = getattr(cfg, name)
        if not isinstance(v, bool):
            raise ValueError(f"{name} must be True or False, got {v!r}")
    if cfg.tie_break not in TIE_BREAKS:
        raise ValueError(f"tie_break must be one of {', '.join(TIE_BREAKS)}, got {cfg.tie_break!r}")
    if cfg.paper_literal:
        return dict(PAPER_LITERAL)
    return {
        "interrupt": cfg.interrupt,
        "intra_option": cfg.intra_option,
        "tie_break": cfg.tie_break,
    }


def run_tasks(
    fn: Callable[[T], R],
    tasks: Sequence[T],
    jobs: int = 1,
    *,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
    desc: str | None = None,
    progress: bool = True,
    chunksize: int | None = None,
) -> list[R]:
    """``[fn(t) for t in tasks]``, in a process pool when ``jobs > 1``.

    The result list is in task order whatever ``jobs`` is; as long as ``fn`` seeds itself from
    the task (see :func:`task_seed`), results are identical for every ``jobs``.

    Args:
        fn: a picklable (module-level) function of one task.
        tasks: the tasks (picklable).
        jobs: worker processes; ``1`` runs in this process (``initializer`` is called here).
        initializer: called once per worker with ``initargs`` (e.g. to install shared, read-only
            data in module globals, so that it is not pickled with every task).
        initargs: arguments of ``initializer``.
        desc: progress bar label.
        progress: show a tqdm progress bar (on stderr).
        chunksize: tasks sent to a worker at once (default: about ``len(tasks) / (8 jobs)``).

    Returns:
        the results, in the order of ``tasks``.
    """
    from tqdm.auto import tqdm

    jobs = check_jobs(jobs)
    n = len(tasks)
    bar = tqdm(total=n, desc=desc, disable=not progress, smoothing=0.05, dynamic_ncols=True)
    out: list[R] = []
    try:
        if jobs == 1 or n <= 1:
            if initializer is not None:
                initializer(*initargs)
            for t in tasks:
                out.append(fn(t))
                bar.update(1)
            return out
        cs = chunksize or max(1, min(64, n // (8 * jobs)))
        with ProcessPoolExecutor(
            max_workers=min(jobs, n), initializer=initializer, initargs=initargs
        ) as ex:
            for r in ex.map(fn, tasks, chunksize=cs):
                out.append(r)
                bar.update(1)
        return out
    finally:
        bar.close()


# --- statistics ----------------------------------------------------------------------------------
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


# --- exact option models -------------------------------------------------------------------------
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
    P: np.ndarray, options: OptionSet | None = None, max_option_steps: int | None = 1000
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

    Returns:
        ``{"primitive": time in primitive steps, "decisions": time in decisions}``.

    Example:
        >>> import numpy as np
        >>> P = np.array([[[0.0, 1.0]], [[1.0, 0.0]]])  # 2 states, 1 action: swap
        >>> diffusion_times(P)
        {'primitive': 1.0, 'decisions': 1.0}
    """
    dm = decision_model(P, options, max_option_steps)
    n = dm.transition.shape[0]
    if n < 2:
        return {"primitive": 0.0, "decisions": 0.0}
    off = ~np.eye(n, dtype=bool)
    out = {}
    for unit, d in (("primitive", dm.duration), ("decisions", np.ones(n))):
        m = mean_first_passage_times(dm.transition, d)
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


# --- config dataclasses as command lines (cleanRL style) -----------------------------------------
def dataclass_field_docs(cls: type) -> dict[str, str]:
    """The one-line docstrings written under the fields of a dataclass (cleanRL style).

    Example:
        >>> from dataclasses import dataclass
        >>> @dataclass
        ... class C:
        ...     x: int = 1
        ...     '''the x'''
        >>> dataclass_field_docs(C)  # doctest: +SKIP
        {'x': 'the x'}
    """
    import ast
    import inspect
    import textwrap

    try:
        src = textwrap.dedent(inspect.getsource(cls))
    except (OSError, TypeError):
        return {}
    tree = ast.parse(src)
    docs: dict[str, str] = {}
    body = next((n.body for n in tree.body if isinstance(n, ast.ClassDef)), [])
    for a, b in itertools.pairwise(body):
        if (
            isinstance(a, ast.AnnAssign)
            and isinstance(a.target, ast.Name)
            and isinstance(b, ast.Expr)
            and isinstance(b.value, ast.Constant)
            and isinstance(b.value.value, str)
        ):
            docs[a.target.id] = " ".join(b.value.value.split())
    return docs


def add_dataclass_args(
    parser: Any,
    cls: type,
    skip: Iterable[str] = (),
    *,
    only: Iterable[str] | None = None,
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
) -> None:
    """Add one ``--field-name`` option per field of the dataclass ``cls`` to ``parser``.

    The type comes from the default value (``int``, ``float``, ``str``; ``bool`` becomes a
    ``--name`` / ``--no-name`` pair; ``dict`` is parsed as JSON), the help from the field's
    docstring (:func:`dataclass_field_docs`), and the default from the dataclass.

    Args:
        parser: the ``argparse`` parser to add the options to.
        cls: the dataclass (its fields must all have defaults).
        skip: fields that get no option.
        only: the fields that get an option, in this order (default: every field, in the
            order of the dataclass).
        overrides: per field, ``add_argument`` keyword arguments that replace the generated
            ones (e.g. ``type``, ``help``, ``metavar``, ``choices``).
    """
    import argparse
    import dataclasses
    import json

    docs = dataclass_field_docs(cls)
    skipped = set(skip)
    inst = cls()
    names = [f.name for f in dataclasses.fields(cls)] if only is None else list(only)
    for name in names:
        if name in skipped:
            continue
        default = getattr(inst, name)
        text = docs.get(name, "")
        kwargs: dict[str, Any]
        if isinstance(default, bool):
            kwargs = {
                "action": argparse.BooleanOptionalAction,
                "default": default,
                "help": f"{text} (default: {default})",
            }
        elif isinstance(default, dict):
            kwargs = {
                "type": json.loads,
                "default": dict(default),
                "metavar": "JSON",
                "help": f"{text} (a JSON object; default: {json.dumps(default)})",
            }
        else:
            kwargs = {
                "type": type(default),
                "default": default,
                "help": f"{text} (default: {default})",
            }
        kwargs.update((overrides or {}).get(name, {}))
        parser.add_argument("--" + name.replace("_", "-"), **kwargs)


def dataclass_from_args(cls: type[T], args: Any, **extra: Any) -> T:
    """Build the dataclass ``cls`` from an ``argparse.Namespace`` made by
    :func:`add_dataclass_args` (fields not on ``args`` keep their defaults)."""
    import dataclasses

    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    kwargs = {k: getattr(args, k) for k in names if hasattr(args, k)}
    kwargs.update(extra)
    return cls(**kwargs)
