"""The numba kernels of the compiled engine (compiled once, cached on disk: ``cache=True``).

One kernel, :func:`run_episodes`, runs tabular SMDP Q-learning over primitives and options for
a number of episodes, in place on a Q table and a random-number state; the Python side
(:mod:`smile_sb3.engine.learner`) prepares the arrays. Random numbers come from SplitMix64
(Steele, Lea & Flood 2014): a 64-bit state, one multiply-xorshift output per draw, seeded by
the task; the stream does not depend on the thread or process that runs the task.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["TIE_BREAK_CODES", "run_episodes", "sample_steps", "seed_state"]

TIE_BREAK_CODES = {"random": 0, "primitives": 1, "first": 2}
"""The ``tie_break`` names and the integer codes the kernel takes."""

ERR_NONE = 0
ERR_UNAVAILABLE_CALL = 1

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0


def seed_state(seed: int) -> np.ndarray:
    """The random-number state of a task: a ``uint64`` array of shape ``(1,)``.

    Example:
        >>> seed_state(7).tolist()
        [7]
    """
    return np.array([int(seed) % (1 << 64)], dtype=np.uint64)


@njit(cache=True, inline="always")
def _uniform(st: np.uint64) -> tuple[float, np.uint64]:
    """One SplitMix64 draw in [0, 1) and the next state (kept in a register by the caller)."""
    st = st + _GOLDEN
    z = st
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return float(z >> _S11) * _INV53, st


@njit(cache=True, inline="always")
def _step(
    s: int,
    a: int,
    n_prim: int,
    indptr: np.ndarray,
    nxt: np.ndarray,
    cum: np.ndarray,
    st: np.uint64,
) -> tuple[int, np.uint64]:
    """Index of the sampled transition of ``(s, a)`` in the CSR arrays, and the RNG state."""
    r = s * n_prim + a
    k = indptr[r]
    hi = indptr[r + 1] - 1
    if k < hi:
        u, st = _uniform(st)
        while k < hi and u >= cum[k]:
            k += 1
    return k, st


@njit(cache=True, inline="always")
def _max_avail(q: np.ndarray, avail: np.ndarray, o: int) -> float:
    best = -np.inf
    for b in range(q.shape[1]):
        if avail[o, b] and q[o, b] > best:
            best = q[o, b]
    return best


@njit(cache=True)
def _choose(
    q: np.ndarray, avail: np.ndarray, o: int, explore: bool, tie: int, n_prim: int, y: float
) -> int:
    """A uniform draw (``explore``) or the greedy choice with the tie-break rule ``tie`` over
    the available actions of ``o``; ``y``, the decision's second uniform number, picks."""
    n_act = q.shape[1]
    if explore:
        n = 0
        for b in range(n_act):
            if avail[o, b]:
                n += 1
        idx = int(y * n)
        for b in range(n_act):
            if avail[o, b]:
                if idx == 0:
                    return b
                idx -= 1
        return -1
    best = -np.inf
    first = -1
    n_tied = 0
    n_tied_prim = 0
    for b in range(n_act):
        if avail[o, b]:
            v = q[o, b]
            if v > best:
                best = v
                first = b
                n_tied = 1
                n_tied_prim = 1 if b < n_prim else 0
            elif v == best:
                n_tied += 1
                if b < n_prim:
                    n_tied_prim += 1
    if n_tied == 1 or tie == 2:
        return first
    lo = 0
    hi = n_act
    n = n_tied
    if tie == 1:
        if n_tied_prim > 0:
            hi = n_prim
            n = n_tied_prim
        else:
            lo = n_prim
            n = n_tied
    idx = int(y * n)
    for b in range(lo, hi):
        if avail[o, b] and q[o, b] == best:
            if idx == 0:
                return b
            idx -= 1
    return -1


@njit(cache=True, inline="always")
def _start(start_states: np.ndarray, start_cum: np.ndarray, st: np.uint64) -> tuple[int, np.uint64]:
    """A start state drawn from the start distribution (no draw for a single start)."""
    k0 = 0
    n_start = start_states.shape[0]
    if n_start > 1:
        u, st = _uniform(st)
        while k0 < n_start - 1 and u >= start_cum[k0]:
            k0 += 1
    return start_states[k0], st


@njit(cache=True)
def run_episodes(
    indptr: np.ndarray,
    nxt: np.ndarray,
    cum: np.ndarray,
    rew: np.ndarray,
    tterm: np.ndarray,
    start_states: np.ndarray,
    start_cum: np.ndarray,
    obs_of: np.ndarray,
    avail: np.ndarray,
    policy: np.ndarray,
    opt_term: np.ndarray,
    resolved: np.ndarray,
    interrupt_at: np.ndarray,
    n_prim: int,
    q: np.ndarray,
    rng: np.ndarray,
    episodes: int,
    alpha: float,
    eps: float,
    gamma: float,
    max_opt: int,
    step_cap: int,
    interrupt: bool,
    intra: bool,
    tie: int,
    learn: bool,
    decision_cap: int,
    subgoal: int,
    intrinsic: float,
    walk_max: int,
    visits: np.ndarray,
    log: np.ndarray,
    taken: np.ndarray,
    lengths: np.ndarray,
    decisions: np.ndarray,
    terminated: np.ndarray,
    err: np.ndarray,
    totals: np.ndarray,
) -> None:
    """Run ``episodes`` episodes of SMDP Q-learning; update ``q`` and ``rng`` in place.

    The semantics are those of ``OptionsWrapper`` + ``OptionQLearning`` (see
    :mod:`smile_sb3.engine`): after every primitive step of an option, the options on the
    call stack that terminate in the new state return (innermost first); the decision ends
    when the stack is empty, the episode terminated (``tterm`` of the transition taken) or was
    truncated (``step_cap`` primitive steps since the reset), the top-level option ran
    ``max_opt`` steps, the new state is in ``interrupt_at``, or (with ``interrupt``, asked
    only where the top-level option itself does not terminate) the top-level option is
    unavailable there or valued below the best available action. Per episode: primitive steps,
    decisions and termination go to ``lengths``, ``decisions``, ``terminated``. ``err`` gets
    ``[1, caller, callee, state]`` if an option calls an option outside its initiation set (the
    wrapper raises then).

    The same loop runs SMILe's development phases (``smile_sb3.engine.development``):

    - babbling: ``eps = 1`` (uniform over the available actions), ``learn = False``, at most
      ``decision_cap`` decisions per episode, every decision ``(s, a, s', last transition)``
      written to ``log`` (``totals[2]`` counts them), and with a non-empty ``taken`` (one
      entry per transition) every primitive step of the decisions counted there, inside
      options too (what the events of a babbling phase are counted from);
    - skill acquisition (``subgoal >= 0``, ``SubgoalRewardWrapper`` over ``StartWalk`` over
      ``VisitCounter``): after each reset a walk of ``U{0..walk_max}`` uniform primitive steps
      (a walk step that ends the episode or reaches the subgoal resets; ``totals[0]`` counts
      the walk's steps), the reward of a decision is ``intrinsic * gamma^(k-1)`` on arrival at
      the subgoal (which terminates the episode; ``totals[1]`` counts those episodes) and 0
      otherwise, the env's reward is ignored, at most ``decision_cap`` decisions per episode
      (truncation), and ``visits`` counts the decision states (after each reset and each step
      that did not end the env's episode, walk steps included).
    """
    n_act = avail.shape[1]
    n_opt = n_act - n_prim
    stack = np.empty(n_opt + 1, dtype=np.int64)
    buf = np.empty((256, 4), dtype=np.int64)  # (o, primitive, o', transition) inside options
    count = visits.shape[0] > 0
    n_log = log.shape[0]
    tally = taken.shape[0] > 0
    acquiring = subgoal >= 0
    st = rng[0]
    for ep in range(episodes):
        # ----- reset (and the start walk)
        s, st = _start(start_states, start_cum, st)
        since = 0  # primitive steps since the env's reset (its TimeLimit)
        o = obs_of[s]
        if count:
            visits[o] += 1
        if walk_max > 0:
            u, st = _uniform(st)
            for _w in range(int(u * (walk_max + 1))):
                u, st = _uniform(st)
                t, st = _step(s, int(u * n_prim), n_prim, indptr, nxt, cum, st)
                s = nxt[t]
                since += 1
                totals[0] += 1
                o = obs_of[s]
                ended = tterm[t] or (step_cap > 0 and since >= step_cap)
                if count and not ended:
                    visits[o] += 1
                if ended or o == subgoal:
                    s, st = _start(start_states, start_cum, st)
                    since = 0
                    o = obs_of[s]
                    if count:
                        visits[o] += 1
        ep_len = 0
        ep_dec = 0
        term = False
        hit = False
        while True:
            x, st = _uniform(st)
            y, st = _uniform(st)
            a = _choose(q, avail, o, x < eps, tie, n_prim, y)
            o0 = o
            nb = 0
            t = 0
            env_term = False
            trunc = False
            if a < n_prim:
                t, st = _step(s, a, n_prim, indptr, nxt, cum, st)
                if tally:
                    taken[t] += 1
                s = nxt[t]
                ret = rew[t]
                disc = gamma
                k = 1
                since += 1
                env_term = tterm[t]
                trunc = step_cap > 0 and since >= step_cap
                o = obs_of[s]
            else:
                j = a - n_prim
                depth = 1
                stack[0] = j
                ret = 0.0
                disc = 1.0
                k = 0
                while True:
                    cur = stack[depth - 1]
                    b = policy[cur, o]
                    while b >= n_prim:
                        if not avail[o, b]:
                            err[0] = ERR_UNAVAILABLE_CALL
                            err[1] = cur
                            err[2] = b - n_prim
                            err[3] = o
                            rng[0] = st
                            return
                        cur = b - n_prim
                        stack[depth] = cur
                        depth += 1
                        b = policy[cur, o]
                    t, st = _step(s, b, n_prim, indptr, nxt, cum, st)
                    if tally:
                        taken[t] += 1
                    s = nxt[t]
                    ret += disc * rew[t]
                    disc *= gamma
                    k += 1
                    since += 1
                    env_term = tterm[t]
                    trunc = step_cap > 0 and since >= step_cap
                    o2 = obs_of[s]
                    if intra and learn:
                        if nb == buf.shape[0]:
                            buf = _grow_rows(buf)
                        buf[nb, 0] = o
                        buf[nb, 1] = b
                        buf[nb, 2] = o2
                        buf[nb, 3] = t
                        nb += 1
                    o = o2
                    while depth > 0 and opt_term[stack[depth - 1], o]:
                        depth -= 1
                    if depth == 0 or env_term or trunc:
                        break
                    if max_opt > 0 and k >= max_opt:
                        break
                    if interrupt_at[o]:
                        break
                    if interrupt and not opt_term[j, o]:  # not asked where the top ends
                        if not avail[o, a]:
                            break
                        if q[o, a] < _max_avail(q, avail, o):
                            break
            ep_len += k
            ep_dec += 1
            term = env_term
            if count and not (env_term or trunc):
                visits[o] += 1
            if acquiring:
                hit = o == subgoal
                ret = intrinsic * math.pow(gamma, k - 1) if hit else 0.0
                term = term or hit
            if n_log > 0 and totals[2] < n_log:
                i = totals[2]
                log[i, 0] = o0
                log[i, 1] = a
                log[i, 2] = o
                log[i, 3] = t
                totals[2] += 1
            if learn:
                for i in range(nb):
                    if acquiring:
                        r = intrinsic if buf[i, 2] == subgoal else 0.0
                    else:
                        r = rew[buf[i, 3]]
                    _intra_update(
                        q,
                        avail,
                        opt_term,
                        resolved,
                        n_prim,
                        buf[i, 0],
                        buf[i, 1],
                        r,
                        buf[i, 2],
                        env_term and i == nb - 1,
                        alpha,
                        gamma,
                    )
                # ----- SMDP update (Eq. 3)
                if term:
                    target = ret
                else:
                    target = ret + disc * _max_avail(q, avail, o)
                q[o0, a] += alpha * (target - q[o0, a])
            if term or trunc or (decision_cap > 0 and ep_dec >= decision_cap):
                break
        lengths[ep] = ep_len
        decisions[ep] = ep_dec
        terminated[ep] = term
        if hit:
            totals[1] += 1
    rng[0] = st


@njit(cache=True)
def _intra_update(
    q: np.ndarray,
    avail: np.ndarray,
    opt_term: np.ndarray,
    resolved: np.ndarray,
    n_prim: int,
    o: int,
    a: int,
    r: float,
    o2: int,
    term: bool,
    alpha: float,
    gamma: float,
) -> None:
    """Macro-Q for the primitive, then intra-option Q-learning for every matching option."""
    if term:
        target = r
    else:
        target = r + gamma * _max_avail(q, avail, o2)
    q[o, a] += alpha * (target - q[o, a])
    n_opt = resolved.shape[0]
    for j in range(n_opt):
        c = n_prim + j
        if not avail[o, c] or resolved[j, o] != a:
            continue
        if term:
            target = r
        else:
            if opt_term[j, o2] or not avail[o2, c]:
                u = _max_avail(q, avail, o2)
            else:
                u = q[o2, c]
            target = r + gamma * u
        q[o, c] += alpha * (target - q[o, c])


@njit(cache=True)
def _grow_rows(x: np.ndarray) -> np.ndarray:
    y = np.empty((2 * x.shape[0], x.shape[1]), dtype=x.dtype)
    y[: x.shape[0]] = x
    return y


@njit(cache=True)
def sample_steps(
    indptr: np.ndarray,
    nxt: np.ndarray,
    cum: np.ndarray,
    n_prim: int,
    s: int,
    a: int,
    n: int,
    rng: np.ndarray,
) -> np.ndarray:
    """``n`` successor states of ``(s, a)`` drawn as the kernel draws them (for tests)."""
    out = np.empty(n, dtype=np.int64)
    st = rng[0]
    for i in range(n):
        t, st = _step(s, a, n_prim, indptr, nxt, cum, st)
        out[i] = nxt[t]
    rng[0] = st
    return out
