"""A tabular world: the exact dynamics, rewards, terminal states and start of a discrete env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import scipy.sparse as sp

from smile_sb3.spaces import StateIndexer

__all__ = ["TabularWorld", "WorldDescriptionError"]

_DESCRIPTION_KEYS = ("reward", "terminal", "start")
_HOW = (
    "implement transition_matrix() -> P[s, a, s'] (a dense (n_states, n_actions, n_states) "
    "array, or a scipy.sparse CSR matrix of shape (n_states * n_actions, n_states), row "
    "s * n_actions + a) and tabular_description() -> {'reward': per arrival state (n_states,) or "
    "R[s, a, s'], 'terminal': bool (n_states,) or state ids, 'start': a state id or a "
    "distribution (n_states,), optionally 'observation_ids' (n_states,) and 'n_observations'}; "
    "or learn this env with the Python learners (OptionQLearning on an OptionsWrapper)"
)


class WorldDescriptionError(TypeError):
    """An env cannot describe itself as a :class:`TabularWorld` (a ``TypeError``).

    The message names what is missing and how to provide it.

    Example:
        >>> import gymnasium as gym
        >>> try:
        ...     TabularWorld.from_env(gym.make("CartPole-v1"))
        ... except WorldDescriptionError as exc:
        ...     print("transition_matrix()" in str(exc))
        True
    """


class TabularWorld:
    """Exact description of a finite env, for the compiled engine (:mod:`smile_sb3.engine`).

    The world has ``n_states`` *true* states and ``n_actions`` primitive actions. One step from
    ``s`` with action ``a`` moves to ``s'`` with probability ``P[s, a, s']`` and pays the
    reward of that transition; the episode terminates on arrival in a terminal state (never at
    the start: as a Gymnasium env, only a step terminates). Episodes start in ``start`` (a
    state or a distribution). The learner sees ``observation_ids[s]`` (default ``s``): the state
    id that :class:`~smile_sb3.spaces.StateIndexer` gives the env's observation, so that Q
    tables and options are indexed as in the Python path even when the observation hides part
    of the state (e.g. the Playworld's door in the dark).

    Transitions are stored in CSR form (row ``s * n_actions + a``), so large sparse worlds fit.

    Args:
        P: dense array ``(n_states, n_actions, n_states)`` or a scipy sparse matrix
            ``(n_states * n_actions, n_states)``; rows must be probability distributions.
        reward: ``(n_states,)``, the reward of arriving in each state; or ``R[s, a, s']``
            (dense 3-D, or sparse like ``P``).
        terminal: bool ``(n_states,)``, or a sequence of terminal state ids.
        start: a start state id, or a distribution over states ``(n_states,)``.
        observation_ids: the learner's state id of each true state (default: the identity).
        n_observations: the number of learner state ids (default ``max(observation_ids) + 1``).

    Raises:
        ValueError: a shape, probability or id is invalid (the message names the argument).

    Example:
        >>> import numpy as np
        >>> P = np.zeros((3, 1, 3)); P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 2] = 1.0
        >>> w = TabularWorld(P, reward=[0.0, 0.0, 1.0], terminal=[2], start=0)
        >>> w.n_states, w.n_actions, w.terminal.tolist(), w.successors(1, 0)
        (3, 1, [False, False, True], {2: 1.0})
    """

    def __init__(
        self,
        P: Any,
        reward: Any,
        terminal: Any,
        start: Any,
        observation_ids: Any = None,
        n_observations: int | None = None,
    ) -> None:
        csr, n, n_act = _as_csr(P)
        self.n_states = n
        self.n_actions = n_act
        self.indptr = csr.indptr.astype(np.int64)
        self.next_state = csr.indices.astype(np.int64)
        self.prob = csr.data.astype(np.float64)
        self.reward = _entry_rewards(reward, csr, n, n_act)
        self.terminal = _terminal_mask(terminal, n)
        self.start = _start_distribution(start, n)
        if observation_ids is None:
            obs = np.arange(n, dtype=np.int64)
        else:
            obs = np.asarray(observation_ids)
            if obs.shape != (n,) or not np.issubdtype(obs.dtype, np.integer):
                raise ValueError(
                    f"observation_ids must be {n} ints (one per state), got dtype {obs.dtype} "
                    f"and shape {obs.shape}"
                )
            obs = obs.astype(np.int64)
            if obs.size and obs.min() < 0:
                raise ValueError(f"observation_ids must be >= 0, got min {obs.min()}")
        n_obs = int(obs.max()) + 1 if n_observations is None else int(n_observations)
        if obs.size and obs.max() >= n_obs:
            raise ValueError(
                f"observation_ids must lie in [0, n_observations={n_obs}), got max {obs.max()}"
            )
        self.observation_ids = obs
        self.n_observations = n_obs
        # sampling tables: per-row cumulative probabilities (the last entry of a row is 1)
        cum = np.empty_like(self.prob)
        for r in range(n * n_act):
            lo, hi = self.indptr[r], self.indptr[r + 1]
            cum[lo:hi] = np.cumsum(self.prob[lo:hi])
            cum[hi - 1] = 1.0
        self.cum = cum
        self.start_states = np.flatnonzero(self.start > 0).astype(np.int64)
        sc = np.cumsum(self.start[self.start_states])
        sc[-1] = 1.0
        self.start_cum = sc

    # --- construction from an env --------------------------------------------------------
    @classmethod
    def from_env(cls, env: gym.Env[Any, Any]) -> TabularWorld:
        """The world of ``env`` (unwrapped) from its ``transition_matrix()`` and
        ``tabular_description()``.

        Wrappers are ignored: give the step cap (``TimeLimit``) and the options to the learner.
        A ``transition_matrix`` that takes ``sparse=True`` is asked for CSR.

        Raises:
            WorldDescriptionError: the env lacks one of the two methods, or the description
                lacks a key; the message names it and says what to implement.
            TypeError: the action space is not ``Discrete``.
            ValueError: the description does not fit the env's spaces.

        Example:
            >>> from smile_sb3.envs import FourRoomEnv
            >>> w = TabularWorld.from_env(FourRoomEnv(goal=103))
            >>> w.n_states, w.n_observations, int(np.flatnonzero(w.terminal)[0])
            (104, 104, 103)
        """
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
        base: Any = env.unwrapped
        name = type(base).__name__
        missing = [
            f"{m}()" for m in ("transition_matrix", "tabular_description") if not hasattr(base, m)
        ]
        if missing:
            raise WorldDescriptionError(
                f"{name} cannot describe itself as a tabular world: it lacks "
                f"{' and '.join(missing)}. To use the compiled engine, {_HOW}"
            )
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise TypeError(f"the engine needs a Discrete action space, got {env.action_space}")
        desc = base.tabular_description()
        if not isinstance(desc, dict):
            raise WorldDescriptionError(
                f"{name}.tabular_description() must return a dict, got {type(desc).__name__}"
            )
        lacking = [k for k in _DESCRIPTION_KEYS if k not in desc]
        if lacking:
            raise WorldDescriptionError(f"{name}.tabular_description() lacks {lacking}; {_HOW}")
        unknown = set(desc) - {*_DESCRIPTION_KEYS, "observation_ids", "n_observations"}
        if unknown:
            raise ValueError(f"{name}.tabular_description() has unknown keys {sorted(unknown)}")
        world = cls(
            _transition_matrix(base),
            desc["reward"],
            desc["terminal"],
            desc["start"],
            desc.get("observation_ids"),
            desc.get("n_observations"),
        )
        if world.n_actions != int(env.action_space.n):
            raise ValueError(
                f"{name}.transition_matrix() has {world.n_actions} actions, the action space "
                f"{env.action_space}"
            )
        ix = StateIndexer(env.observation_space)
        if not ix.growing and ix.n_states != world.n_observations:
            raise ValueError(
                f"{name}'s description has {world.n_observations} observation ids but its "
                f"observation space has {ix.n_states} states; give 'observation_ids' (the "
                "StateIndexer id of each state's observation) and 'n_observations'"
            )
        return world

    def with_task(self, reward: Any, terminal: Any) -> TabularWorld:
        """The same dynamics, start and observations with another reward and terminal set.

        Example:
            >>> import numpy as np
            >>> P = np.ones((2, 1, 2)) / 2
            >>> w = TabularWorld(P, [0.0, 1.0], [1], 0).with_task([1.0, 0.0], [0])
            >>> w.terminal.tolist(), w.reward.tolist()
            ([True, False], [1.0, 0.0, 1.0, 0.0])
        """
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        csr = self.csr()
        new.reward = _entry_rewards(reward, csr, self.n_states, self.n_actions)
        new.terminal = _terminal_mask(terminal, self.n_states)
        return new

    def with_env_task(self, env: gym.Env[Any, Any]) -> TabularWorld:
        """:meth:`with_task` with the reward and terminal states of ``env``'s description
        (e.g. after ``PlayworldEnv.set_task``); the dynamics are not recomputed."""
        desc = env.unwrapped.tabular_description()  # type: ignore[attr-defined]
        return self.with_task(desc["reward"], desc["terminal"])

    # --- inspection ----------------------------------------------------------------------
    def csr(self) -> sp.csr_array:
        """The transition matrix as CSR, shape ``(n_states * n_actions, n_states)``."""
        return sp.csr_array(
            (self.prob, self.next_state, self.indptr),
            shape=(self.n_states * self.n_actions, self.n_states),
        )

    def successors(self, state: int, action: int) -> dict[int, float]:
        """``{s': P[state, action, s']}`` over the successors with positive probability."""
        r = int(state) * self.n_actions + int(action)
        lo, hi = self.indptr[r], self.indptr[r + 1]
        return {int(s): float(p) for s, p in zip(self.next_state[lo:hi], self.prob[lo:hi])}

    def __repr__(self) -> str:
        return (
            f"TabularWorld(n_states={self.n_states}, n_actions={self.n_actions}, "
            f"n_observations={self.n_observations}, transitions={self.prob.size}, "
            f"terminal={int(self.terminal.sum())})"
        )


# --- validation helpers --------------------------------------------------------------------------
def _transition_matrix(env: Any) -> Any:
    """``env.transition_matrix()``, as CSR when it takes ``sparse=True`` (e.g. Playworld)."""
    import inspect

    try:
        takes_sparse = "sparse" in inspect.signature(env.transition_matrix).parameters
    except (TypeError, ValueError):
        takes_sparse = False
    return env.transition_matrix(sparse=True) if takes_sparse else env.transition_matrix()


def _as_csr(P: Any) -> tuple[sp.csr_array, int, int]:
    if sp.issparse(P):
        m = sp.csr_array(P, dtype=np.float64)
        rows, n = m.shape
        if n == 0 or rows % n != 0:
            raise ValueError(
                f"a sparse P must have shape (n_states * n_actions, n_states), got {m.shape}"
            )
        n_act = rows // n
    else:
        arr = np.asarray(P, dtype=np.float64)
        if arr.ndim != 3 or arr.shape[0] != arr.shape[2] or arr.shape[0] == 0:
            raise ValueError(
                f"P must have shape (n_states, n_actions, n_states) or be a sparse "
                f"(n_states * n_actions, n_states) matrix, got shape {arr.shape}"
            )
        n, n_act = arr.shape[0], arr.shape[1]
        m = sp.csr_array(arr.reshape(n * n_act, n))
    if n_act < 1:
        raise ValueError("P must have at least one action")
    m.eliminate_zeros()
    m.sum_duplicates()
    m.sort_indices()
    if m.data.size and (m.data.min() < 0 or not np.all(np.isfinite(m.data))):
        raise ValueError("P must hold finite, non-negative probabilities")
    sums = np.asarray(m.sum(axis=1)).ravel()
    bad = np.flatnonzero(np.abs(sums - 1.0) > 1e-9)
    if bad.size:
        s, a = divmod(int(bad[0]), n_act)
        raise ValueError(
            f"P must be row-stochastic: P[{s}, {a}, :] sums to {sums[bad[0]]!r} (and "
            f"{bad.size - 1} more rows)"
        )
    return m, n, n_act


def _entry_rewards(reward: Any, csr: sp.csr_array, n: int, n_act: int) -> np.ndarray:
    """The reward of every stored transition (aligned with ``csr.data``)."""
    cols = csr.indices
    if sp.issparse(reward):
        R = sp.csr_array(reward, dtype=np.float64)
        if R.shape != (n * n_act, n):
            raise ValueError(f"a sparse reward must have shape {(n * n_act, n)}, got {R.shape}")
        rows = np.repeat(np.arange(n * n_act), np.diff(csr.indptr))
        out = np.asarray(R[rows, cols]).ravel().astype(np.float64)
    else:
        arr = np.asarray(reward, dtype=np.float64)
        if arr.shape == (n,):
            out = arr[cols]
        elif arr.shape == (n, n_act, n):
            rows = np.repeat(np.arange(n * n_act), np.diff(csr.indptr))
            out = arr.reshape(n * n_act, n)[rows, cols]
        else:
            raise ValueError(
                f"reward must have shape ({n},) (per arrival state) or {(n, n_act, n)} "
                f"(R[s, a, s']), got {arr.shape}"
            )
    if not np.all(np.isfinite(out)):
        raise ValueError("reward must be finite")
    return np.ascontiguousarray(out, dtype=np.float64)


def _terminal_mask(terminal: Any, n: int) -> np.ndarray:
    arr = np.asarray(terminal)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise ValueError(f"a boolean terminal mask must have shape ({n},), got {arr.shape}")
        return arr.copy()
    if arr.size == 0:
        return np.zeros(n, dtype=bool)
    if not np.issubdtype(arr.dtype, np.integer) or arr.ndim != 1:
        raise ValueError(
            f"terminal must be a bool mask of shape ({n},) or a sequence of state ids, got "
            f"dtype {arr.dtype} and shape {arr.shape}"
        )
    if arr.min() < 0 or arr.max() >= n:
        raise ValueError(f"terminal state ids must lie in [0, {n}), got {arr.tolist()[:10]}")
    out = np.zeros(n, dtype=bool)
    out[arr] = True
    return out


def _start_distribution(start: Any, n: int) -> np.ndarray:
    if isinstance(start, (int, np.integer)) and not isinstance(start, (bool, np.bool_)):
        if not 0 <= int(start) < n:
            raise ValueError(f"start must be a state id in [0, {n}), got {start}")
        out = np.zeros(n)
        out[int(start)] = 1.0
        return out
    arr = np.asarray(start, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(
            f"start must be a state id or a distribution of shape ({n},), got {start!r:.80}"
        )
    if arr.min() < 0 or abs(arr.sum() - 1.0) > 1e-9:
        raise ValueError(f"start must be a probability distribution (sum {arr.sum()!r})")
    return arr.copy()
