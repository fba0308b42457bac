"""Map discrete Gymnasium observations to integer state ids and back."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = ["PerState", "StateIndexer", "shared_indexer"]

_SUPPORTED = (
    "Discrete, MultiDiscrete, Tuple or Dict of Discrete, or an integer-dtype Box. "
    "Discretise other observations first (e.g. with a gymnasium.ObservationWrapper that "
    "bins a continuous Box into a MultiDiscrete)"
)


class PerState(dict):  # type: ignore[type-arg]
    """Rows of a per-state table made on first use: ``rows[s]`` is ``make(s)``, cached.

    A ``dict`` (C-speed lookups once made), so that a table costs memory and time in the
    states visited, not in the size of the state space.

    Example:
        >>> rows = PerState(lambda s: [0.0] * 2)
        >>> rows[10 ** 9][1], len(rows)
        (0.0, 1)
    """

    def __init__(self, make: Any) -> None:
        super().__init__()
        self.make = make

    def __missing__(self, s: int) -> Any:
        row = self.make(s)
        self[s] = row
        return row

    @classmethod
    def lookup(cls, array: np.ndarray, convert: Any) -> PerState:
        """``rows[s] = convert(array[s])``, cached; picklable (unlike a lambda).

        Example:
            >>> import pickle, numpy as np
            >>> rows = pickle.loads(pickle.dumps(PerState.lookup(np.array([3, 4]), int)))
            >>> rows[1], type(rows[1]).__name__
            (4, 'int')
        """
        return cls(_Lookup(array, convert))


class _Lookup:
    def __init__(self, array: np.ndarray, convert: Any) -> None:
        self.array = array
        self.convert = convert

    def __call__(self, s: int) -> Any:
        return self.convert(self.array[s])


class StateIndexer:
    """Bijection between the observations of a discrete space and state ids ``0..n_states-1``.

    Supported spaces:

    - ``Discrete(n, start)``: id = obs - start.
    - ``MultiDiscrete(nvec)``: mixed-radix id, first component most significant
      (``np.ravel_multi_index``).
    - ``Tuple`` / ``Dict`` of ``Discrete``: like MultiDiscrete over the components (Dict keys
      in the space's order).
    - integer ``Box``: a growing table; ids are handed out in order of first sight, so
      ``n_states`` grows as new observations are indexed (``max_states`` bounds it).

    Args:
        space: the observation space.
        max_states: bound on the table of an integer Box (ignored for other spaces).
        warn_states: an integer Box table that grows past this many states gives one
            warning: each distinct array is a state (an image-like observation, e.g. a 7x7
            egocentric view, gives thousands that babbling cannot visit often enough).

    Raises:
        TypeError: for any other space; the message names it and says what to do.

    Example:
        >>> from gymnasium import spaces
        >>> ix = StateIndexer(spaces.MultiDiscrete([3, 4]))
        >>> ix.n_states, ix.index(np.array([2, 1])), ix.observation(9).tolist()
        (12, 9, [2, 1])
    """

    def __init__(
        self, space: spaces.Space[Any], max_states: int = 1_000_000, warn_states: int = 10_000
    ) -> None:
        if not isinstance(space, spaces.Space):
            raise TypeError(
                f"space must be a gymnasium.spaces.Space, got {type(space).__name__}: {space!r}"
            )
        self.space = space
        self.max_states = int(max_states)
        self.warn_states = int(warn_states)
        self._kind: str
        self._table: dict[bytes, int] = {}
        self._rows: list[np.ndarray] = []
        if isinstance(space, spaces.Discrete):
            self._kind = "discrete"
            self._start = int(space.start)
            self._n = int(space.n)
        elif isinstance(space, spaces.MultiDiscrete):
            if space.nvec.ndim != 1:
                raise TypeError(
                    f"MultiDiscrete observation spaces must be one-dimensional, got nvec of shape "
                    f"{space.nvec.shape}; flatten it with a wrapper first"
                )
            self._kind = "multidiscrete"
            self._nvec = tuple(int(v) for v in space.nvec)
            self._starts = tuple(int(v) for v in np.broadcast_to(space.start, space.nvec.shape))
            self._n = int(np.prod(self._nvec))
        elif isinstance(space, (spaces.Tuple, spaces.Dict)):
            subs = list(space.spaces.values()) if isinstance(space, spaces.Dict) else list(space)
            if not subs or not all(isinstance(s, spaces.Discrete) for s in subs):
                raise TypeError(
                    f"observation space {space} is not supported: a Tuple or Dict space must "
                    f"contain only Discrete subspaces. Supported: {_SUPPORTED}"
                )
            self._kind = "dict" if isinstance(space, spaces.Dict) else "tuple"
            self._keys = list(space.spaces.keys()) if isinstance(space, spaces.Dict) else []
            self._nvec = tuple(int(s.n) for s in subs)  # type: ignore[union-attr,attr-defined]
            self._starts = tuple(int(s.start) for s in subs)  # type: ignore[union-attr,attr-defined]
            self._n = int(np.prod(self._nvec))
        elif isinstance(space, spaces.Box) and np.issubdtype(space.dtype, np.integer):
            self._kind = "box"
            self._n = 0
        else:
            raise TypeError(f"observation space {space} is not supported. Supported: {_SUPPORTED}")

    @property
    def n_states(self) -> int:
        """Number of states (for an integer Box: the number of distinct observations seen)."""
        return len(self._rows) if self._kind == "box" else self._n

    @property
    def growing(self) -> bool:
        """Whether ``n_states`` grows as observations are indexed (integer Box)."""
        return self._kind == "box"

    def index(self, obs: Any) -> int:
        """Return the state id of ``obs``."""
        kind = self._kind
        if kind == "discrete":
            return int(obs) - self._start
        if kind == "multidiscrete":
            idx = 0
            for v, n, s in zip(np.asarray(obs).ravel().tolist(), self._nvec, self._starts):
                idx = idx * n + (int(v) - s)
            return idx
        if kind in ("tuple", "dict"):
            vals = [obs[k] for k in self._keys] if kind == "dict" else list(obs)
            idx = 0
            for v, n, s in zip(vals, self._nvec, self._starts):
                idx = idx * n + (int(v) - s)
            return idx
        arr = np.asarray(obs, dtype=self.space.dtype)
        key = arr.tobytes()
        sid = self._table.get(key)
        if sid is None:
            if len(self._rows) >= self.max_states:
                raise ValueError(
                    f"StateIndexer table is full (max_states={self.max_states}); raise max_states "
                    "or discretise the observations more coarsely"
                )
            sid = len(self._rows)
            self._table[key] = sid
            self._rows.append(arr.copy())
            if sid == self.warn_states:
                self._warn_many_states()
        return sid

    def _warn_many_states(self) -> None:
        import warnings

        shape = tuple(self.space.shape or ())
        image = (
            f"; observations of shape {shape} look like an image (e.g. MiniGrid's egocentric "
            "view): give SMILe a compact state instead (smile_sb3.wrappers.MiniGridState for "
            "MiniGrid, or a gymnasium.ObservationWrapper)"
            if len(shape) >= 2
            else ": discretise the observations more coarsely"
        )
        warnings.warn(
            f"StateIndexer: the integer Box observations {self.space} have given more than "
            f"{self.warn_states:,} distinct states, each array a state of its own; a tabular "
            f"model needs each visited often, which small budgets cannot do{image} (or raise "
            "warn_states)",
            UserWarning,
            stacklevel=3,
        )

    def observation(self, state: int) -> Any:
        """Return the observation of state id ``state`` (inverse of :meth:`index`)."""
        state = int(state)
        if not 0 <= state < self.n_states:
            raise ValueError(f"state must be in [0, {self.n_states}), got {state}")
        kind = self._kind
        if kind == "discrete":
            return np.int64(state + self._start)
        if kind == "box":
            return self._rows[state].copy()
        digits = np.unravel_index(state, self._nvec)
        vals = [int(d) + s for d, s in zip(digits, self._starts)]
        if kind == "multidiscrete":
            return np.asarray(vals, dtype=self.space.dtype)
        if kind == "tuple":
            return tuple(np.int64(v) for v in vals)
        return {k: np.int64(v) for k, v in zip(self._keys, vals)}

    def signature(self) -> dict[str, Any]:
        """A JSON-able description used to check saved options against an env."""
        sig: dict[str, Any] = {"kind": self._kind, "space": str(self.space)}
        if self._kind == "box":
            sig["table"] = [r.tolist() for r in self._rows]
        else:
            sig["n_states"] = self._n
        return sig

    def load_table(self, rows: list[Any]) -> None:
        """Restore the growing table of an integer Box indexer (from :meth:`signature`)."""
        if self._kind != "box":
            return
        self._table.clear()
        self._rows.clear()
        for r in rows:
            self.index(np.asarray(r, dtype=self.space.dtype))

    def compatible(self, sig: Mapping[str, Any]) -> str | None:
        """Return ``None`` if ``sig`` matches this indexer, else a reason string."""
        if sig.get("kind") != self._kind or sig.get("space") != str(self.space):
            return (
                f"observation space differs: saved {sig.get('space')} ({sig.get('kind')}), "
                f"env has {self.space} ({self._kind})"
            )
        if self._kind != "box" and sig.get("n_states") != self._n:
            return f"number of states differs: saved {sig.get('n_states')}, env has {self._n}"
        if self._kind == "box":
            mine = [r.tolist() for r in self._rows]
            theirs = sig.get("table", [])
            if mine[: len(theirs)] != theirs[: len(mine)]:
                return "the integer-Box state tables of the saved options and the env disagree"
        return None


def shared_indexer(env: Any) -> StateIndexer:
    """The :class:`StateIndexer` of the wrappers below ``env`` if one has it, else a new one.

    Sharing matters for growing (integer-Box) tables: every layer must give an observation the
    same state id.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3 import OptionsWrapper
        >>> w = OptionsWrapper(gym.make("FrozenLake-v1"))
        >>> shared_indexer(w) is w.indexer
        True
    """
    try:
        ix = env.get_wrapper_attr("indexer")
    except AttributeError:
        ix = None
    if isinstance(ix, StateIndexer) and str(ix.space) == str(env.observation_space):
        return ix
    return StateIndexer(env.observation_space)
