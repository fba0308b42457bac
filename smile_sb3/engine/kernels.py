"""The numba kernels of the compiled engine (compiled once, cached on disk: ``cache=True``).

One kernel, :func:`run_episodes`, runs tabular SMDP Q-learning over primitives and options for
a number of episodes, in place on a Q table and a random-number state; the Python side
(:mod:`smile_sb3.engine.learner`) prepares the arrays. Random numbers come from SplitMix64
(Steele, Lea & Flood 2014): a 64-bit state, one multiply-xorshift output per draw, seeded by
the task; the stream does not depend on the thread or process that runs the task.
"""

from __future__ import annotations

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


@njit(cache=True)
def run_episodes(
    indptr: np.ndarray,
    nxt: np.ndarray,
    cum: np.ndarray,
    rew: np.ndarray,
    terminal: np.ndarray,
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
    lengths: np.ndarray,
    decisions: np.ndarray,
    terminated: np.ndarray,
    err: np.ndarray,
) -> None:
    """Run ``episodes`` episodes of SMDP Q-learning; update ``q`` and ``rng`` in place.

    The semantics are those of ``OptionsWrapper`` + ``OptionQLearning`` (see
    :mod:`smile_sb3.engine`): after every primitive step of an option, the options on the
    call stack that terminate in the new state return (innermost first); the decision ends
    when the stack is empty, the episode terminated or was truncated (``step_cap``), the
    top-level option ran ``max_opt`` steps, the new state is in ``interrupt_at``, or (with
    ``interrupt``, asked only where the top-level option itself does not terminate) the
    top-level option is unavailable there or valued below the best available action. Per
    episode: primitive steps, decisions and termination go to ``lengths``, ``decisions``,
    ``terminated``. ``err`` gets ``[1, caller, callee, state]`` if
    an option calls an option outside its initiation set (the wrapper raises then).
    """
    n_act = avail.shape[1]
    n_opt = n_act - n_prim
    stack = np.empty(n_opt + 1, dtype=np.int64)
    cap_buf = 256
    b_o = np.empty(cap_buf, dtype=np.int64)
    b_a = np.empty(cap_buf, dtype=np.int64)
    b_r = np.empty(cap_buf, dtype=np.float64)
    b_o2 = np.empty(cap_buf, dtype=np.int64)
    n_start = start_states.shape[0]
    st = rng[0]
    for ep in range(episodes):
        # ----- reset
        k0 = 0
        if n_start > 1:
            u, st = _uniform(st)
            while k0 < n_start - 1 and u >= start_cum[k0]:
                k0 += 1
        s = start_states[k0]
        o = obs_of[s]
        ep_len = 0
        ep_dec = 0
        term = False
        while True:
            x, st = _uniform(st)
            y, st = _uniform(st)
            a = _choose(q, avail, o, x < eps, tie, n_prim, y)
            o0 = o
            trunc = False
            if a < n_prim:
                t, st = _step(s, a, n_prim, indptr, nxt, cum, st)
                s = nxt[t]
                ret = rew[t]
                disc = gamma
                ep_len += 1
                term = terminal[s]
                trunc = step_cap > 0 and ep_len >= step_cap
                o = obs_of[s]
            else:
                j = a - n_prim
                depth = 1
                stack[0] = j
                ret = 0.0
                disc = 1.0
                k = 0
                nb = 0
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
                    s = nxt[t]
                    r = rew[t]
                    ret += disc * r
                    disc *= gamma
                    k += 1
                    ep_len += 1
                    term = terminal[s]
                    trunc = step_cap > 0 and ep_len >= step_cap
                    o2 = obs_of[s]
                    if intra:
                        if nb == b_o.shape[0]:
                            b_o = _grow_i(b_o)
                            b_a = _grow_i(b_a)
                            b_r = _grow_f(b_r)
                            b_o2 = _grow_i(b_o2)
                        b_o[nb] = o
                        b_a[nb] = b
                        b_r[nb] = r
                        b_o2[nb] = o2
                        nb += 1
                    o = o2
                    while depth > 0 and opt_term[stack[depth - 1], o]:
                        depth -= 1
                    if depth == 0 or term or trunc:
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
                if intra:
                    for i in range(nb):
                        _intra_update(
                            q,
                            avail,
                            opt_term,
                            resolved,
                            n_prim,
                            b_o[i],
                            b_a[i],
                            b_r[i],
                            b_o2[i],
                            term and i == nb - 1,
                            alpha,
                            gamma,
                        )
            # ----- SMDP update (Eq. 3)
            if term:
                target = ret
            else:
                target = ret + disc * _max_avail(q, avail, o)
            q[o0, a] += alpha * (target - q[o0, a])
            ep_dec += 1
            if term or trunc:
                break
        lengths[ep] = ep_len
        decisions[ep] = ep_dec
        terminated[ep] = term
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
def _grow_i(x: np.ndarray) -> np.ndarray:
    y = np.empty(2 * x.shape[0], dtype=x.dtype)
    y[: x.shape[0]] = x
    return y


@njit(cache=True)
def _grow_f(x: np.ndarray) -> np.ndarray:
    y = np.empty(2 * x.shape[0], dtype=x.dtype)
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
