"""Where a :class:`~smile_sb3.engine.TabularWorld` comes from, besides a self-description.

Two readers, each returning the world as a list of transitions (:class:`Entries`), which
:class:`~smile_sb3.engine.TabularWorld` turns into its arrays:

- :func:`toy_text_entries`: Gymnasium's toy-text convention, ``env.unwrapped.P[s][a] =
  [(prob, next_state, reward, terminated), ...]`` with the start distribution in
  ``initial_state_distrib`` (FrozenLake, Taxi, CliffWalking and user envs that follow it);
- :func:`enumerate_env`: a deterministic env enumerated breadth-first over the states reachable
  from its start, through the env's own state copy: :func:`copy.deepcopy`, or the
  :class:`StateHook` pair ``get_state()`` / ``set_state(state)`` that an env or a wrapper (an
  adapter such as a MiniGrid one) provides.

Both are exact: every transition of the world is one the env itself makes (the tests step the
envs and compare).
"""

from __future__ import annotations

import copy
from collections import deque
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from smile_sb3.spaces import StateIndexer

__all__ = [
    "PROBE_STEPS",
    "Entries",
    "StateHook",
    "TabulationError",
    "enumerate_env",
    "find_state_hook",
    "is_toy_text",
    "toy_text_entries",
]

_HOOK_DOUBT = " (or its get_state() / set_state() miss part of its state)"

PROBE_STEPS = 10_000
"""Longest walk :func:`enumerate_env` takes from a reset to find the env's own time limit."""


class TabulationError(ValueError):
    """An env cannot be enumerated into a world: stochastic, unbounded or too large (a
    ``ValueError``; the message says which and what to do).

    Example:
        >>> issubclass(TabulationError, ValueError)
        True
    """


@runtime_checkable
class StateHook(Protocol):
    """What an env (or a wrapper, e.g. an adapter) provides to be enumerated without
    :func:`copy.deepcopy`.

    ``get_state()`` returns the env's whole state now, as a hashable value (a tuple of ints is
    best; a NumPy array is read as the tuple of its entries, which ``set_state`` then gets back)
    that identifies it: two calls give equal values exactly when the env would behave
    identically from there. Leave out time counters (step counts): time limits are not part of
    the world (the engine applies the env's ``TimeLimit``, and measures the env's own limit).
    ``set_state(state)`` puts the env back into a state that ``get_state()`` returned, so that
    the next ``step`` behaves as it did from there; let it also put the time counters back where
    a reset leaves them (MiniGrid's ``step_count = 0``), so that a reward that decays with time
    (MiniGrid's ``1 - 0.9 t / max_steps``) is recorded as on a first step, the same from every
    state. With the pair, the world's states are the values of ``get_state()`` (so a
    state may hide something from the observation, as the Playworld's door does in the dark);
    without it, they are the observations, which must then be the whole state.

    Example:
        >>> class Counter(gym.Env):
        ...     observation_space = gym.spaces.Discrete(3)
        ...     action_space = gym.spaces.Discrete(1)
        ...     def reset(self, *, seed=None, options=None):
        ...         self.n = 0
        ...         return 0, {}
        ...     def step(self, action):
        ...         self.n = min(self.n + 1, 2)
        ...         return self.n, 0.0, self.n == 2, False, {}
        ...     def get_state(self):
        ...         return self.n
        ...     def set_state(self, state):
        ...         self.n = state
        >>> isinstance(Counter(), StateHook)
        True
    """

    def get_state(self) -> Hashable:
        """The env's state now (hashable)."""
        ...

    def set_state(self, state: Any) -> None:
        """Restore a state that :meth:`get_state` returned."""
        ...


@dataclass
class Entries:
    """A world as a list of transitions ``(s, a) -> s'`` (before merging equal ones).

    Per transition ``i``: ``rows[i] = s * n_actions + a``, ``cols[i] = s'``, its probability,
    reward, whether it terminates the episode, and ``event_counts[:, i]`` (how often each of
    ``event_names`` is reported on it). ``start`` is a distribution over states.
    """

    n_states: int
    n_actions: int
    rows: np.ndarray
    cols: np.ndarray
    prob: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    start: np.ndarray
    observation_ids: np.ndarray | None = None
    n_observations: int | None = None
    event_names: tuple[str, ...] = ()
    event_counts: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int64))
    step_cap: int | None = None
    source: str = ""


# --- toy-text P --------------------------------------------------------------------------------
def is_toy_text(base: Any) -> bool:
    """Whether ``base`` carries a toy-text ``P`` (a non-empty mapping or sequence)."""
    P = getattr(base, "P", None)
    return isinstance(P, (Mapping, Sequence)) and len(P) > 0


def toy_text_entries(base: Any, n_actions: int) -> Entries:
    """The transitions of ``base.P[s][a] = [(prob, next_state, reward, terminated), ...]``.

    The start distribution is ``base.initial_state_distrib`` (what the toy-text envs' ``reset``
    samples from). States are ``0 .. len(P) - 1``, the observation of state ``s`` is ``s``.

    Raises:
        ValueError: a malformed ``P`` (the message names the entry), a missing start
            distribution, or an env whose ``step`` does not follow ``P`` (Taxi with
            ``fickle_passenger=True``).
    """
    name = type(base).__name__
    if getattr(base, "fickle_passenger", False):
        raise ValueError(
            f"{name}(fickle_passenger=True) changes the destination inside step(), which its P "
            "does not describe: make it with fickle_passenger=False for the engine, or use the "
            "Python path (engine='python')"
        )
    P = base.P
    n = len(P)
    isd = getattr(base, "initial_state_distrib", None)
    if isd is None:
        isd = getattr(base, "isd", None)
    if isd is None:
        raise ValueError(
            f"{name} has a toy-text P but no initial_state_distrib (the distribution its reset() "
            f"samples the start from, shape ({n},)): set env.unwrapped.initial_state_distrib"
        )
    start = np.asarray(isd, dtype=np.float64).ravel()
    if start.shape != (n,):
        raise ValueError(
            f"{name}.initial_state_distrib must have shape ({n},) (one entry per state of P), got "
            f"{start.shape}"
        )
    rows: list[int] = []
    cols: list[int] = []
    prob: list[float] = []
    rew: list[float] = []
    term: list[bool] = []
    for s in range(n):
        by_action = P[s]
        for a in range(n_actions):
            try:
                outcomes = by_action[a]
            except (KeyError, IndexError):
                raise ValueError(
                    f"{name}.P[{s}] has no entry for action {a} (the action space has "
                    f"{n_actions} actions)"
                ) from None
            if not outcomes:
                raise ValueError(f"{name}.P[{s}][{a}] is empty: list its outcomes")
            for out in outcomes:
                if len(out) != 4:
                    raise ValueError(
                        f"{name}.P[{s}][{a}] holds {out!r}; the toy-text convention is "
                        "(prob, next_state, reward, terminated)"
                    )
                p, s2, r, t = out
                s2 = int(s2)
                if not 0 <= s2 < n:
                    raise ValueError(f"{name}.P[{s}][{a}] goes to state {s2}, outside [0, {n})")
                rows.append(s * n_actions + a)
                cols.append(s2)
                prob.append(float(p))
                rew.append(float(r))
                term.append(bool(t))
    return Entries(
        n_states=n,
        n_actions=n_actions,
        rows=np.asarray(rows, dtype=np.int64),
        cols=np.asarray(cols, dtype=np.int64),
        prob=np.asarray(prob, dtype=np.float64),
        reward=np.asarray(rew, dtype=np.float64),
        terminated=np.asarray(term, dtype=bool),
        start=start,
        source="toy_text",
    )


# --- enumeration -------------------------------------------------------------------------------
def find_state_hook(env: gym.Env[Any, Any]) -> gym.Env[Any, Any] | None:
    """The outermost layer of ``env`` (a wrapper or the base env) with callable
    ``get_state`` and ``set_state`` (:class:`StateHook`), or ``None``.

    Example:
        >>> find_state_hook(gym.make("FrozenLake-v1")) is None
        True
    """
    layer: Any = env
    while True:
        if callable(getattr(type(layer), "get_state", None)) and callable(
            getattr(type(layer), "set_state", None)
        ):
            return layer  # type: ignore[no-any-return]
        if not isinstance(layer, gym.Wrapper):
            return None
        layer = layer.env


def _reseed(layer: Any, seed: Sequence[int]) -> np.random.Generator:
    """Give the env's ``np_random`` a fresh stream (so that two probes differ if it draws)."""
    base = layer.unwrapped
    rng = np.random.default_rng(list(seed))
    base.np_random = rng
    return rng


def _drew(rng: np.random.Generator, before: Any) -> bool:
    """Whether the step drew from ``rng`` (its state moved, or the env replaced it)."""
    return bool(rng.bit_generator.state != before)


class _Copies:
    """The deepcopy path: a state is an observation id, kept as a copy of the env in it."""

    def __init__(self, env: gym.Env[Any, Any], index: Any) -> None:
        self.env = env
        self.index = index

    def start(self, seed: int) -> tuple[Hashable, Any, Any]:
        obs, _ = self.env.reset(seed=seed)
        return self.index(obs), obs, copy.deepcopy(self.env)

    def step(
        self, snap: Any, a: int, probe: Sequence[int]
    ) -> tuple[Hashable, Any, Any, tuple[Any, ...], bool]:
        env = copy.deepcopy(snap)
        rng = _reseed(env, probe)
        before = rng.bit_generator.state
        obs, r, term, _trunc, info = env.step(a)
        drew = _drew(rng, before) or env.unwrapped.np_random is not rng
        return self.index(obs), obs, env, (float(r), bool(term), _events(info)), drew


class _Hook:
    """The hook path: a state is what ``get_state()`` returns, restored with ``set_state``."""

    def __init__(self, env: Any) -> None:
        self.env = env

    def _key(self) -> Hashable:
        key = self.env.get_state()
        if isinstance(key, np.ndarray):  # an observation-like state: its entries are the key
            key = tuple(key.tolist())
        try:
            hash(key)
        except TypeError:
            raise TypeError(
                f"{type(self.env).__name__}.get_state() must return a hashable value or an "
                f"array (e.g. a tuple of ints), got {type(key).__name__}"
            ) from None
        return key  # type: ignore[no-any-return]

    def start(self, seed: int) -> tuple[Hashable, Any, Any]:
        obs, _ = self.env.reset(seed=seed)
        key = self._key()
        return key, obs, key

    def step(
        self, snap: Any, a: int, probe: Sequence[int]
    ) -> tuple[Hashable, Any, Any, tuple[Any, ...], bool]:
        self.env.set_state(snap)
        rng = _reseed(self.env, probe)
        before = rng.bit_generator.state
        obs, r, term, _trunc, info = self.env.step(a)
        drew = _drew(rng, before) or self.env.unwrapped.np_random is not rng
        key = self._key()
        return key, obs, key, (float(r), bool(term), _events(info)), drew


def _events(info: Any) -> tuple[str, ...]:
    ev = info.get("events", ()) if isinstance(info, Mapping) else ()
    return tuple(str(e) for e in (ev or ()))


def enumerate_env(
    env: gym.Env[Any, Any],
    max_states: int = 100_000,
    *,
    seed: int = 0,
    probes: int = 2,
    step_cap: int | str | None = "probe",
) -> Entries:
    """Enumerate a deterministic env breadth-first from its start (see :func:`tabulate
    <smile_sb3.engine.tabulate>`, which documents the arguments)."""
    if not isinstance(env, gym.Env):
        raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
    if isinstance(max_states, bool) or not isinstance(max_states, (int, np.integer)):
        raise TypeError(f"max_states must be an int >= 1, got {max_states!r}")
    if max_states < 1:
        raise ValueError(f"max_states must be an int >= 1, got {max_states!r}")
    if isinstance(probes, bool) or not isinstance(probes, (int, np.integer)) or probes < 1:
        raise ValueError(f"probes must be an int >= 1, got {probes!r}")
    if not (step_cap is None or step_cap == "probe" or _positive_int(step_cap)):
        raise ValueError(f"step_cap must be 'probe', None or an int >= 1, got {step_cap!r}")
    hook = find_state_hook(env)
    layer: Any = env if hook is None else hook
    if not isinstance(layer.action_space, gym.spaces.Discrete):
        raise TypeError(f"tabulate needs a Discrete action space, got {layer.action_space}")
    ix = StateIndexer(layer.observation_space)  # TypeError on unsupported spaces
    if ix.growing:
        raise TypeError(
            f"tabulate needs a fixed observation space (Discrete, MultiDiscrete, Tuple/Dict of "
            f"Discrete), got {layer.observation_space}: an integer Box has no fixed state ids"
        )
    n_act = int(layer.action_space.n)
    how: _Copies | _Hook = _Copies(layer, ix.index) if hook is None else _Hook(layer)
    what = "observation" if hook is None else f"{type(layer).__name__}.get_state()"
    key0, obs0, snap0 = how.start(int(seed))
    for other in (int(seed) + 1, int(seed) + 2):
        k, *_ = how.start(other)
        if k != key0:
            raise TabulationError(
                f"the start state depends on the reset seed (reset(seed={seed}) and "
                f"reset(seed={other}) give different {what}s): tabulate needs one start state; "
                "fix it (e.g. a wrapper that resets with one seed), or use the Python path"
            )
    key0, obs0, snap0 = how.start(int(seed))
    ids: dict[Hashable, int] = {key0: 0}
    snaps: list[Any] = [snap0]
    obs_ids: list[int] = [ix.index(obs0)]
    expanded = [False]
    queue: deque[int] = deque([0])
    rows: list[int] = []
    cols: list[int] = []
    rew: list[float] = []
    term: list[bool] = []
    events: list[tuple[str, ...]] = []
    while queue:
        i = queue.popleft()
        if expanded[i]:
            continue
        expanded[i] = True
        for a in range(n_act):
            outcome = None
            for p in range(int(probes)):
                key, obs, snap, res, drew = how.step(snaps[i], a, (int(seed), i, a, p))
                if outcome is None:
                    outcome = (key, res)
                    first = (obs, snap)
                    if not drew:  # no random number drawn: another seed changes nothing
                        break
                elif (key, res) != outcome:
                    raise TabulationError(
                        f"the env is stochastic{'' if hook is None else _HOOK_DOUBT}: from state "
                        f"{i} (observation {_show(obs_ids[i], ix)}) action {a} gave "
                        f"{_show_outcome(outcome, ix, hook)} and "
                        f"{_show_outcome((key, res), ix, hook)}; tabulate needs a deterministic "
                        "env (describe a stochastic one exactly: transition_matrix() + "
                        "tabular_description(), or a toy-text P), or use the Python path"
                    )
            assert outcome is not None
            key, (r, t, evs) = outcome
            j = ids.get(key)
            if j is None:
                j = ids[key] = len(snaps)
                if j >= max_states:
                    raise TabulationError(
                        f"more than max_states={max_states} states are reachable: raise "
                        "max_states, or the env is unbounded (e.g. a counter in its state; "
                        "leave time counters out of get_state())"
                    )
                snaps.append(first[1])
                obs_ids.append(ix.index(first[0]))
                expanded.append(False)
            elif hook is not None and ix.index(first[0]) != obs_ids[j]:
                raise TabulationError(
                    f"{what} returned the same state with two observations "
                    f"({_show(obs_ids[j], ix)} and {_show(ix.index(first[0]), ix)}): get_state() "
                    "must identify the state"
                )
            if not t and not expanded[j]:
                queue.append(j)  # states reached only by terminating steps are never left
            rows.append(i * n_act + a)
            cols.append(j)
            rew.append(r)
            term.append(t)
            events.append(evs)
    n = len(snaps)
    for j in range(n):  # never stepped from: a self-loop keeps the rows stochastic
        if not expanded[j]:
            for a in range(n_act):
                rows.append(j * n_act + a)
                cols.append(j)
                rew.append(0.0)
                term.append(False)
                events.append(())
    names = tuple(sorted({e for evs in events for e in evs}))
    counts = np.zeros((len(names), len(rows)), dtype=np.int64)
    pos = {e: k for k, e in enumerate(names)}
    for i, evs in enumerate(events):
        for e in evs:
            counts[pos[e], i] += 1
    start = np.zeros(n)
    start[0] = 1.0
    cap = _probe_step_cap(how, layer, n_act, int(seed)) if step_cap == "probe" else step_cap
    return Entries(
        n_states=n,
        n_actions=n_act,
        rows=np.asarray(rows, dtype=np.int64),
        cols=np.asarray(cols, dtype=np.int64),
        prob=np.ones(len(rows)),
        reward=np.asarray(rew, dtype=np.float64),
        terminated=np.asarray(term, dtype=bool),
        start=start,
        observation_ids=np.asarray(obs_ids, dtype=np.int64),
        n_observations=ix.n_states,
        event_names=names,
        event_counts=counts,
        step_cap=None if cap is None else int(cap),
        source="tabulated" if hook is None else f"tabulated ({type(layer).__name__}.get_state)",
    )


def _positive_int(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool) and bool(x >= 1)


def _probe_step_cap(how: _Copies | _Hook, layer: Any, n_act: int, seed: int) -> int | None:
    """The env's own time limit: the step of the first ``truncated`` on a walk from a reset
    repeating one action (the first action whose walk does not terminate), or ``None``."""
    for a in range(n_act):
        if isinstance(how, _Copies):
            _, _, env = how.start(seed)
        else:
            layer.reset(seed=seed)
            env = layer
        for t in range(1, PROBE_STEPS + 1):
            _, _, term, trunc, _ = env.step(a)
            if trunc:
                return t
            if term:
                break
        else:
            return None
    return None


def _show(obs_id: int, ix: StateIndexer) -> str:
    obs = ix.observation(obs_id)
    return str(obs.tolist() if isinstance(obs, np.ndarray) else obs)


def _show_outcome(outcome: tuple[Any, Any], ix: StateIndexer, hook: Any) -> str:
    key, (r, t, evs) = outcome
    where = _show(int(key), ix) if hook is None else repr(key)
    return f"(state {where}, reward {r}, terminated {t}{', events ' + str(evs) if evs else ''})"
