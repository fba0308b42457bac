"""A tabular world: the exact dynamics, rewards, terminal states and start of a discrete env.

A world comes from an env in one of three ways (:meth:`TabularWorld.from_env` tries them in
this order): the env describes itself (``transition_matrix()`` + ``tabular_description()``),
it follows Gymnasium's toy-text convention (``env.unwrapped.P[s][a] = [(prob, next, reward,
terminated), ...]``: FrozenLake, Taxi, CliffWalking), or it is deterministic and offers the
state hook ``get_state()`` / ``set_state()`` (:class:`~smile_sb3.engine.sources.StateHook`), so
that :func:`tabulate` can enumerate it; :func:`tabulate` also enumerates a deterministic env
without the hook, through :func:`copy.deepcopy`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
import scipy.sparse as sp

from smile_sb3.engine.sources import (
    Entries,
    StateHook,
    TabulationError,
    enumerate_env,
    find_state_hook,
    is_toy_text,
    toy_text_entries,
)
from smile_sb3.spaces import StateIndexer

__all__ = ["StateHook", "TabularWorld", "TabulationError", "WorldDescriptionError", "tabulate"]

_DESCRIPTION_KEYS = ("reward", "terminal", "start")
_OPTIONAL_KEYS = ("observation_ids", "n_observations", "step_cap")
_HOW = (
    "implement transition_matrix() -> P[s, a, s'] (a dense (n_states, n_actions, n_states) "
    "array, or a scipy.sparse CSR matrix of shape (n_states * n_actions, n_states), row "
    "s * n_actions + a) and tabular_description() -> {'reward': per arrival state (n_states,) or "
    "R[s, a, s'], 'terminal': bool (n_states,) or state ids, 'start': a state id or a "
    "distribution (n_states,), optionally 'observation_ids' (n_states,) and 'n_observations'}; "
    "or learn this env with the Python learners (OptionQLearning on an OptionsWrapper)"
)
_WAYS = (
    "To use the compiled engine, either (1) {how}; or (2) give the toy-text P: "
    "env.unwrapped.P[s][a] = [(prob, next_state, reward, terminated), ...] and "
    "env.unwrapped.initial_state_distrib; or (3) if it is deterministic, give it (or a wrapper) "
    "get_state() -> a hashable state and set_state(state) (smile_sb3.engine.StateHook), or pass "
    "smile_sb3.engine.tabulate(env) (it enumerates the env through copy.deepcopy)"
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
    reward of that transition; the episode terminates on arrival in a terminal state, or on a
    terminating transition (``terminal`` given per transition; never at the start: as a
    Gymnasium env, only a step terminates). Episodes start in ``start`` (a state or a
    distribution). The learner sees ``observation_ids[s]`` (default ``s``): the state id that
    :class:`~smile_sb3.spaces.StateIndexer` gives the env's observation, so that Q tables and
    options are indexed as in the Python path even when the observation hides part of the state
    (e.g. the Playworld's door in the dark).

    Transitions are stored in CSR form (row ``s * n_actions + a``), so large sparse worlds fit.
    A world read from a toy-text ``P`` or enumerated by :func:`tabulate` may hold two
    transitions ``(s, a) -> s'`` that differ in reward or termination (CliffWalking's slippery
    start: a slip off the cliff and a bump into the wall both land on the start); they stay
    two entries.

    Args:
        P: dense array ``(n_states, n_actions, n_states)`` or a scipy sparse matrix
            ``(n_states * n_actions, n_states)``; rows must be probability distributions.
        reward: ``(n_states,)``, the reward of arriving in each state; or ``R[s, a, s']``
            (dense 3-D, or sparse like ``P``).
        terminal: bool ``(n_states,)`` or a sequence of terminal state ids (arrival there
            terminates); or per transition, a bool ``(n_states, n_actions, n_states)`` array or a
            sparse matrix like ``P`` (nonzero: the transition terminates).
        start: a start state id, or a distribution over states ``(n_states,)``.
        observation_ids: the learner's state id of each true state (default: the identity).
        n_observations: the number of learner state ids (default ``max(observation_ids) + 1``).
        events: the salient events the env reports in ``info["events"]`` on each transition:
            ``{name: counts}``, ``counts`` dense ``(n_states, n_actions, n_states)`` or sparse
            like ``P`` (how often ``name`` is reported on the transition; usually 0 or 1).
            SMILe's babbling counts them (``IterationRecord.events``).
        step_cap: the env's own time limit (episodes truncate after this many primitive steps
            since the reset, as MiniGrid's ``max_steps``), or ``None``. A ``TimeLimit`` wrapper
            is not part of the world: the learner takes it as ``step_cap``.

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
        *,
        events: Mapping[str, Any] | None = None,
        step_cap: int | None = None,
    ) -> None:
        csr, n, n_act = _as_csr(P)
        rows = _rows_of(csr.indptr)
        cols = csr.indices.astype(np.int64)
        if events is not None and not isinstance(events, Mapping):
            raise TypeError(f"events must be a dict {{name: counts}}, got {type(events).__name__}")
        names = tuple(sorted(str(k) for k in (events or {})))
        counts = np.zeros((len(names), cols.size), dtype=np.int64)
        for k, name in enumerate(names):
            c = _per_entry((events or {})[name], rows, cols, n, n_act, f"events[{name!r}]")
            if c is None or not np.all(c >= 0) or not np.all(c == np.round(c)):
                raise ValueError(
                    f"events[{name!r}] must be non-negative integer counts per transition, of "
                    f"shape {(n, n_act, n)} or sparse {(n * n_act, n)}"
                )
            counts[k] = c
        self._setup(
            n,
            n_act,
            csr.indptr,
            cols,
            csr.data,
            _entry_rewards(reward, rows, cols, n, n_act),
            *_entry_terminals(terminal, rows, cols, n, n_act),
            start,
            observation_ids,
            n_observations,
            names,
            counts,
            step_cap,
        )
        self.source = "arrays"

    @classmethod
    def _from_entries(cls, e: Entries) -> TabularWorld:
        """A world from a list of transitions (merging those equal in everything but
        probability; those that differ in reward, termination or events stay apart)."""
        n, n_act = e.n_states, e.n_actions
        prob = np.asarray(e.prob, dtype=np.float64)
        if prob.size and (prob.min() < 0 or not np.all(np.isfinite(prob))):
            raise ValueError("transition probabilities must be finite and non-negative")
        keep = prob > 0
        ev = e.event_counts if e.event_counts.size else np.zeros((0, e.rows.size), np.int64)
        table = np.column_stack(
            [e.rows, e.cols, e.reward, e.terminated.astype(np.float64), *ev.astype(np.float64)]
        )[keep]
        uniq, inv = np.unique(table, axis=0, return_inverse=True)
        p = np.bincount(inv.ravel(), weights=prob[keep], minlength=len(uniq))
        rows = uniq[:, 0].astype(np.int64)
        counts_per_row = np.bincount(rows, minlength=n * n_act)
        empty = np.flatnonzero(counts_per_row == 0)
        if empty.size:
            s, a = divmod(int(empty[0]), n_act)
            raise ValueError(f"no transition from state {s} with action {a} ({e.source})")
        _check_row_sums(np.bincount(rows, weights=p, minlength=n * n_act), n_act, e.source)
        indptr = np.concatenate([[0], np.cumsum(counts_per_row)]).astype(np.int64)
        cols = uniq[:, 1].astype(np.int64)
        entry_terminal = uniq[:, 3] != 0
        terminal = np.zeros(n, dtype=bool)
        terminal[cols[entry_terminal]] = True
        world = object.__new__(cls)
        world._setup(
            n,
            n_act,
            indptr,
            cols,
            p,
            np.ascontiguousarray(uniq[:, 2]),
            entry_terminal,
            terminal,
            e.start,
            e.observation_ids,
            e.n_observations,
            tuple(e.event_names),
            np.ascontiguousarray(uniq[:, 4:].T.astype(np.int64)),
            e.step_cap,
        )
        world.source = e.source
        return world

    def _setup(
        self,
        n: int,
        n_act: int,
        indptr: np.ndarray,
        cols: np.ndarray,
        prob: np.ndarray,
        reward: np.ndarray,
        entry_terminal: np.ndarray,
        terminal: np.ndarray,
        start: Any,
        observation_ids: Any,
        n_observations: int | None,
        event_names: tuple[str, ...],
        event_counts: np.ndarray,
        step_cap: int | None,
    ) -> None:
        self.n_states = n
        self.n_actions = n_act
        self.indptr = np.ascontiguousarray(indptr, dtype=np.int64)
        self.next_state = np.ascontiguousarray(cols, dtype=np.int64)
        self.prob = np.ascontiguousarray(prob, dtype=np.float64)
        self.reward = reward
        self.entry_terminal = np.ascontiguousarray(entry_terminal, dtype=bool)
        self.terminal = terminal
        self.start = _start_distribution(start, n)
        self.event_names = event_names
        self.event_counts = event_counts
        if step_cap is not None and (
            isinstance(step_cap, bool)
            or not isinstance(step_cap, (int, np.integer))
            or step_cap < 1
        ):
            raise ValueError(f"step_cap must be an int >= 1 or None, got {step_cap!r}")
        self.step_cap = None if step_cap is None else int(step_cap)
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
        self.cum = _row_cumsums(self.prob, self.indptr)
        self.start_states = np.flatnonzero(self.start > 0).astype(np.int64)
        sc = np.cumsum(self.start[self.start_states])
        sc[-1] = 1.0
        self.start_cum = sc

    # --- construction from an env --------------------------------------------------------
    @classmethod
    def from_env(cls, env: gym.Env[Any, Any], max_states: int = 100_000) -> TabularWorld:
        """The world of ``env``, from the first of these it offers:

        1. ``transition_matrix()`` and ``tabular_description()`` of the unwrapped env
           (``FourRoomEnv``, ``PlayworldEnv``), with the optional ``transition_events()``
           (``{name: counts}``, see ``events``) and the optional description key
           ``"step_cap"``;
        2. the toy-text ``env.unwrapped.P`` with ``initial_state_distrib`` (FrozenLake, Taxi,
           CliffWalking: ``is_slippery`` and Taxi's ``is_rainy`` are in ``P``);
        3. the state hook ``get_state()`` / ``set_state()`` on the env or one of its wrappers:
           the world is enumerated by :func:`tabulate` (at most ``max_states`` states).

        Wrappers are ignored (except the one that offers the hook, and those inside it): give
        the step cap (``TimeLimit``) and the options to the learner (``SMILe`` reads them).
        A ``transition_matrix`` that takes ``sparse=True`` is asked for CSR.

        Raises:
            WorldDescriptionError: the env offers none of the three, lacks one of the two
                methods, or the description lacks a key; the message says what to implement.
            TypeError: the action space is not ``Discrete``.
            ValueError: the description does not fit the env's spaces, or a malformed ``P``.
            TabulationError: the hooked env turned out stochastic, unbounded or larger than
                ``max_states`` (a ``ValueError``).

        Example:
            >>> from smile_sb3.envs import FourRoomEnv
            >>> w = TabularWorld.from_env(FourRoomEnv(goal=103))
            >>> w.n_states, w.n_observations, int(np.flatnonzero(w.terminal)[0])
            (104, 104, 103)
            >>> lake = TabularWorld.from_env(gym.make("FrozenLake-v1", map_name="8x8"))
            >>> lake.source, lake.n_states, lake.successors(0, 1)   # slippery: 3 outcomes
            ('toy_text', 64, {0: 0.333..., 1: 0.333..., 8: 0.333...})
        """
        return describe(env, max_states)[0]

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
        rows = _rows_of(self.indptr)
        cols = self.next_state
        new.reward = _entry_rewards(reward, rows, cols, self.n_states, self.n_actions)
        new.entry_terminal, new.terminal = _entry_terminals(
            terminal, rows, cols, self.n_states, self.n_actions
        )
        return new

    def with_start(self, start: Any) -> TabularWorld:
        """The same dynamics, rewards and observations with another start (a state id or a
        distribution over the ``n_states`` states), e.g. a uniformly random start.

        Raises:
            ValueError: ``start`` is not a state id or a distribution of shape ``(n_states,)``.

        Example:
            >>> import numpy as np
            >>> w = TabularWorld(np.ones((3, 1, 3)) / 3, [0.0, 0.0, 1.0], [2], 0)
            >>> w.with_start(np.full(3, 1 / 3)).start_states.tolist(), w.start_states.tolist()
            ([0, 1, 2], [0])
        """
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.start = _start_distribution(start, self.n_states)
        new.start_states = np.flatnonzero(new.start > 0).astype(np.int64)
        sc = np.cumsum(new.start[new.start_states])
        sc[-1] = 1.0
        new.start_cum = sc
        return new

    def with_env_task(self, env: gym.Env[Any, Any]) -> TabularWorld:
        """:meth:`with_task` with the reward and terminal states of ``env``'s description
        (e.g. after ``PlayworldEnv.set_task``); the dynamics are not recomputed."""
        desc = env.unwrapped.tabular_description()  # type: ignore[attr-defined]
        return self.with_task(desc["reward"], desc["terminal"])

    # --- inspection ----------------------------------------------------------------------
    def csr(self) -> sp.csr_array:
        """The transition matrix as CSR, shape ``(n_states * n_actions, n_states)`` (entries
        that differ in reward or termination are summed)."""
        m = sp.csr_array(
            (self.prob, self.next_state, self.indptr),
            shape=(self.n_states * self.n_actions, self.n_states),
        )
        m.sum_duplicates()
        return m

    def successors(self, state: int, action: int) -> dict[int, float]:
        """``{s': P[state, action, s']}`` over the successors with positive probability."""
        r = int(state) * self.n_actions + int(action)
        lo, hi = self.indptr[r], self.indptr[r + 1]
        out: dict[int, float] = {}
        for s, p in zip(self.next_state[lo:hi].tolist(), self.prob[lo:hi].tolist()):
            out[s] = out.get(s, 0.0) + p
        return out

    def transitions(self, state: int, action: int) -> list[tuple[float, int, float, bool]]:
        """The stored transitions of ``(state, action)``: ``(prob, next, reward, terminates)``,
        in the toy-text convention.

        Example:
            >>> cliff = TabularWorld.from_env(gym.make("CliffWalking-v1"))
            >>> cliff.transitions(25, 2)   # down from (2, 1): off the cliff, back to the start
            [(1.0, 36, -100.0, False)]
        """
        r = int(state) * self.n_actions + int(action)
        lo, hi = int(self.indptr[r]), int(self.indptr[r + 1])
        return [
            (
                float(self.prob[i]),
                int(self.next_state[i]),
                float(self.reward[i]),
                bool(self.entry_terminal[i]),
            )
            for i in range(lo, hi)
        ]

    def __repr__(self) -> str:
        return (
            f"TabularWorld(n_states={self.n_states}, n_actions={self.n_actions}, "
            f"n_observations={self.n_observations}, transitions={self.prob.size}, "
            f"terminal={int(self.terminal.sum())})"
        )


def tabulate(
    env: gym.Env[Any, Any],
    max_states: int = 100_000,
    *,
    seed: int = 0,
    probes: int = 2,
    step_cap: int | str | None = "probe",
) -> TabularWorld:
    """Enumerate a deterministic env into a :class:`TabularWorld`, breadth-first from its start.

    Every state reachable from ``env.reset(seed=seed)`` is visited once per action, through the
    env's own state copy: the :class:`~smile_sb3.engine.StateHook` pair ``get_state()`` /
    ``set_state()`` if the env or one of its wrappers has it (then the states are what
    ``get_state()`` returns, and the outermost layer with the hook is the one stepped), otherwise
    :func:`copy.deepcopy` of the env (the states are then the observations: they must be the
    whole state). Each step is taken with a freshly seeded ``np_random`` and, if it drew from
    it, ``probes - 1`` more times with other seeds; outcomes that differ (state, reward,
    termination, ``info["events"]``) mean the env is stochastic and are refused (randomness from
    anything but the env's ``np_random`` is not seen). States reached only by terminating steps
    are never stepped from (they hold self-loops). The env's ``truncated`` is ignored while
    enumerating: the time limit is not part of the state. With ``step_cap="probe"`` the env's
    own time limit is measured instead: the first ``truncated`` on a walk of up to
    :data:`~smile_sb3.engine.sources.PROBE_STEPS` steps from a reset that repeats one action
    (MiniGrid's ``max_steps``; a ``TimeLimit`` inside ``env`` too). The env is reset in the
    process.

    Args:
        env: a Gymnasium env with a ``Discrete`` action space and a fixed discrete observation
            space (not an integer ``Box``).
        max_states: refuse worlds with more reachable states than this.
        seed: the reset seed of the start (resets with ``seed + 1`` and ``seed + 2`` must give
            the same start: one start state).
        probes: steps per state and action (1: trust the env to be deterministic).
        step_cap: ``"probe"`` (measure the env's own time limit), an int, or ``None``.

    Returns:
        the world; ``world.source`` says ``"tabulated"`` (deepcopy) or which hook was used.

    Raises:
        TabulationError: the env is stochastic (in its start or a step), has more than
            ``max_states`` states (or is unbounded), or ``get_state()`` is inconsistent.
        TypeError: the spaces are not discrete, or ``get_state()`` is not hashable.

    Example:
        >>> lake = gym.make("FrozenLake-v1", is_slippery=False)
        >>> w = tabulate(lake)
        >>> w.n_states, w.source, w.step_cap   # gym.make's TimeLimit(100) is found by the probe
        (16, 'tabulated', 100)
        >>> tabulate(gym.make("FrozenLake-v1"))   # slippery
        Traceback (most recent call last):
        ...
        smile_sb3.engine.sources.TabulationError: the env is stochastic: ...
    """
    return TabularWorld._from_entries(
        enumerate_env(env, max_states, seed=seed, probes=probes, step_cap=step_cap)
    )


def describe(env: gym.Env[Any, Any], max_states: int = 100_000) -> tuple[TabularWorld, Any]:
    """The world of ``env`` (see :meth:`TabularWorld.from_env`) and the layer it describes:
    the unwrapped env, or the wrapper that offered the state hook."""
    if not isinstance(env, gym.Env):
        raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
    if not isinstance(env.action_space, gym.spaces.Discrete):
        raise TypeError(f"the engine needs a Discrete action space, got {env.action_space}")
    base: Any = env.unwrapped
    name = type(base).__name__
    has = [hasattr(base, m) for m in ("transition_matrix", "tabular_description")]
    if any(has):
        return _from_description(env, base), base
    if is_toy_text(base):
        world = TabularWorld._from_entries(toy_text_entries(base, int(env.action_space.n)))
        ix = StateIndexer(env.observation_space)
        if ix.growing or ix.n_states != world.n_states:
            raise ValueError(
                f"{name}.P has {world.n_states} states but its observation space is "
                f"{env.observation_space}: the toy-text convention needs Discrete({world.n_states})"
            )
        return world, base
    hook = find_state_hook(env)
    if hook is not None:
        return tabulate(hook, max_states), hook
    raise WorldDescriptionError(
        f"{name} cannot describe itself as a tabular world: it lacks transition_matrix() and "
        "tabular_description(), a toy-text P, and get_state() / set_state(). "
        + _WAYS.format(how=_HOW.split("; or learn")[0])
        + "; or learn it with the Python path (OptionQLearning on an OptionsWrapper, "
        "SMILe(engine='python'))"
    )


def _from_description(env: gym.Env[Any, Any], base: Any) -> TabularWorld:
    name = type(base).__name__
    missing = [
        f"{m}()" for m in ("transition_matrix", "tabular_description") if not hasattr(base, m)
    ]
    if missing:
        raise WorldDescriptionError(
            f"{name} cannot describe itself as a tabular world: it lacks "
            f"{' and '.join(missing)}. To use the compiled engine, {_HOW}"
        )
    desc = base.tabular_description()
    if not isinstance(desc, dict):
        raise WorldDescriptionError(
            f"{name}.tabular_description() must return a dict, got {type(desc).__name__}"
        )
    lacking = [k for k in _DESCRIPTION_KEYS if k not in desc]
    if lacking:
        raise WorldDescriptionError(f"{name}.tabular_description() lacks {lacking}; {_HOW}")
    unknown = set(desc) - {*_DESCRIPTION_KEYS, *_OPTIONAL_KEYS}
    if unknown:
        raise ValueError(f"{name}.tabular_description() has unknown keys {sorted(unknown)}")
    events = (
        base.transition_events() if callable(getattr(base, "transition_events", None)) else None
    )
    world = TabularWorld(
        _transition_matrix(base),
        desc["reward"],
        desc["terminal"],
        desc["start"],
        desc.get("observation_ids"),
        desc.get("n_observations"),
        events=events,
        step_cap=desc.get("step_cap"),
    )
    world.source = "description"
    if world.n_actions != int(env.action_space.n):  # type: ignore[attr-defined]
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
    _check_row_sums(np.asarray(m.sum(axis=1)).ravel(), n_act)
    return m, n, n_act


def _check_row_sums(sums: np.ndarray, n_act: int, source: str = "") -> None:
    """Every row ``s * n_actions + a`` a probability distribution (sums 1 within 1e-9)."""
    bad = np.flatnonzero(np.abs(sums - 1.0) > 1e-9)
    if bad.size:
        s, a = divmod(int(bad[0]), n_act)
        raise ValueError(
            f"P must be row-stochastic: P[{s}, {a}, :] sums to {sums[bad[0]]!r} (and "
            f"{bad.size - 1} more rows){f'; {source}' if source else ''}"
        )


def _row_cumsums(prob: np.ndarray, indptr: np.ndarray) -> np.ndarray:
    """The sampling table: per row, the cumulative probabilities, the last entry set to 1.

    The sums run left to right within each row, one position at a time over all rows at once,
    so every value is the one ``np.cumsum`` of the row gives.
    """
    lo = indptr[:-1]
    length = np.diff(indptr)
    cum = prob.copy()
    for j in range(1, int(length.max(initial=0))):
        rows = np.flatnonzero(length > j)
        cum[lo[rows] + j] = cum[lo[rows] + j - 1] + prob[lo[rows] + j]
    cum[indptr[1:][length > 0] - 1] = 1.0
    return cum


def _rows_of(indptr: np.ndarray) -> np.ndarray:
    """The row (``s * n_actions + a``) of every stored transition."""
    return np.repeat(np.arange(indptr.size - 1, dtype=np.int64), np.diff(indptr))


def _per_entry(
    value: Any, rows: np.ndarray, cols: np.ndarray, n: int, n_act: int, name: str
) -> np.ndarray | None:
    """``value[s, a, s']`` at every stored transition, for a dense ``(n, n_act, n)`` array or
    a sparse ``(n * n_act, n)`` matrix; ``None`` for any other shape."""
    if sp.issparse(value):
        m = sp.csr_array(value, dtype=np.float64)
        if m.shape != (n * n_act, n):
            raise ValueError(f"a sparse {name} must have shape {(n * n_act, n)}, got {m.shape}")
        m.sum_duplicates()
        return np.asarray(m[rows, cols]).ravel().astype(np.float64)
    arr = np.asarray(value)
    if arr.shape == (n, n_act, n):
        return arr.reshape(n * n_act, n)[rows, cols].astype(np.float64)
    return None


def _entry_rewards(
    reward: Any, rows: np.ndarray, cols: np.ndarray, n: int, n_act: int
) -> np.ndarray:
    """The reward of every stored transition (aligned with the transition arrays)."""
    out = None if sp.issparse(reward) else np.asarray(reward, dtype=np.float64)
    if out is not None and out.shape == (n,):
        out = out[cols]
    else:
        out = _per_entry(reward, rows, cols, n, n_act, "reward")
        if out is None:
            raise ValueError(
                f"reward must have shape ({n},) (per arrival state) or {(n, n_act, n)} "
                f"(R[s, a, s']), got {np.shape(reward)}"
            )
    if not np.all(np.isfinite(out)):
        raise ValueError("reward must be finite")
    return np.ascontiguousarray(out, dtype=np.float64)


def _entry_terminals(
    terminal: Any, rows: np.ndarray, cols: np.ndarray, n: int, n_act: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(per transition, per state)`` termination: per state from a mask or ids (arrival
    terminates), or per transition from a ``(n, n_act, n)`` array / sparse matrix (then a state
    is "terminal" if some transition into it terminates)."""
    per_entry = _per_entry(terminal, rows, cols, n, n_act, "terminal")
    if per_entry is not None:
        entry = per_entry != 0
        mask = np.zeros(n, dtype=bool)
        mask[cols[entry]] = True
        return entry, mask
    mask = _terminal_mask(terminal, n)
    return np.ascontiguousarray(mask[cols]), mask


def _terminal_mask(terminal: Any, n: int) -> np.ndarray:
    arr = np.asarray(terminal)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise ValueError(
                f"a boolean terminal mask must have shape ({n},) (per state) or "
                f"({n}, n_actions, {n}) (per transition), got {arr.shape}"
            )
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
