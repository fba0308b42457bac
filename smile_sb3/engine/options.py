"""Options as arrays: policy, initiation and termination per state, for the compiled engine."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from smile_sb3.options import Option, OptionSet

__all__ = ["OptionArrays"]


def _plain(opt: Option) -> bool:
    """Whether ``opt`` behaves as the base :class:`Option` (act / terminates / can_start)."""
    cls = type(opt)
    return all(getattr(cls, m) is getattr(Option, m) for m in ("act", "terminates", "can_start"))


class OptionArrays:
    """An :class:`~smile_sb3.OptionSet` laid out as arrays over the learner's state ids.

    For option ``j`` and state ``s`` (a :class:`~smile_sb3.spaces.StateIndexer` id):

    - ``policy[j, s]``: the action the option takes (a primitive, or ``n_primitive + j'`` for an
      earlier option ``j' < j``, which the engine calls on an explicit stack);
    - ``initiation[j, s]``: :meth:`Option.can_start` (``False`` beyond the option's table);
    - ``termination[j, s]``: :meth:`Option.terminates` (the subgoal, the extra ``beta = 1``
      states of ``Option.termination``, and the states beyond the option's table);
    - ``resolved[j, s]``: the primitive the option's policy reaches at ``s`` through its
      nested calls (``-1`` if a call goes to an option that cannot start at ``s``), for
      intra-option learning;
    - ``availability[s, a]``: the actions available in ``s`` (primitives always; options in
      their initiation sets), as ``OptionsWrapper.availability``.

    A :class:`~smile_sb3.skills.NetworkOption` is tabulated: its :meth:`act` is asked once
    per state with that state's observation (it remembers its answer per state, so the
    wrapper gets the same answers). Other :class:`Option` subclasses that override ``act``,
    ``terminates`` or ``can_start`` are refused.

    Args:
        options: the option set (``None``: primitives only).
        n_states: number of learner state ids (``TabularWorld.n_observations``).
        n_primitive: number of primitive actions (needed when ``options`` is ``None``).
        observation: ``state id -> observation`` (``StateIndexer.observation``), needed to
            tabulate network options.

    Raises:
        TypeError: an option kind the engine cannot tabulate.
        ValueError: the option set does not fit ``n_states`` / ``n_primitive``.

    Example:
        >>> import numpy as np
        >>> from smile_sb3 import Option, OptionSet
        >>> opts = OptionSet(2, 3, options=[Option(np.array([1, 1, 0]), subgoal=2, n_actions=2)])
        >>> oa = OptionArrays(opts, n_states=3)
        >>> oa.policy.tolist(), oa.termination.tolist(), oa.availability[2].tolist()
        ([[1, 1, 0]], [[False, False, True]], [True, True, False])
    """

    def __init__(
        self,
        options: OptionSet | None,
        n_states: int,
        n_primitive: int | None = None,
        observation: Callable[[int], Any] | None = None,
    ) -> None:
        if options is not None and not isinstance(options, OptionSet):
            raise TypeError(f"options must be an OptionSet or None, got {type(options).__name__}")
        if options is None:
            if n_primitive is None:
                raise ValueError("n_primitive is needed when options is None")
            n_prim = int(n_primitive)
            opts: list[Option] = []
        else:
            n_prim = options.n_primitive
            if n_primitive is not None and int(n_primitive) != n_prim:
                raise ValueError(
                    f"the options were made for {n_prim} primitive actions, the world has "
                    f"{n_primitive}"
                )
            opts = list(options)
        n = int(n_states)
        m = len(opts)
        self.n_primitive = n_prim
        self.n_options = m
        self.n_states = n
        self.n_actions = n_prim + m
        policy = np.zeros((m, n), dtype=np.int64)
        init = np.zeros((m, n), dtype=bool)
        term = np.ones((m, n), dtype=bool)
        for j, o in enumerate(opts):
            size = min(o.n_states, n)
            if _plain(o):
                policy[j, :size] = o.policy[:size]
            elif type(o).__name__ == "NetworkOption":
                policy[j, :size] = _tabulate(o, size, observation, j)
            else:
                raise TypeError(
                    f"option {j} ({o.name!r}) is a {type(o).__name__}, which overrides act(), "
                    "terminates() or can_start(): the compiled engine runs only tabular options "
                    "(and NetworkOption, tabulated per state); use the Python path "
                    "(OptionsWrapper + OptionQLearning, --engine python) for it"
                )
            init[j, :size] = o.initiation[:size]
            term[j, :size] = False if o.termination is None else o.termination[:size]
            if 0 <= o.subgoal < n:
                term[j, o.subgoal] = True
            if policy[j].size and policy[j].max() >= n_prim + j:
                raise ValueError(
                    f"option {j} ({o.name!r}) calls action {int(policy[j].max())}, not an "
                    f"earlier option (its policy ranges over {n_prim + j} actions)"
                )
        avail = np.ones((n, n_prim + m), dtype=bool)
        avail[:, n_prim:] = init.T
        self.policy = policy
        self.initiation = init
        self.termination = term
        self.availability = np.ascontiguousarray(avail)
        self.resolved = self._resolve()

    def _resolve(self) -> np.ndarray:
        """``resolved[j, s]``: the primitive option ``j``'s policy leads to at ``s``, or -1."""
        n_prim = self.n_primitive
        out = np.empty((self.n_options, self.n_states), dtype=np.int64)
        for j in range(self.n_options):
            a = self.policy[j].copy()
            ok = np.ones(self.n_states, dtype=bool)
            cols = np.arange(self.n_states)
            # an option's policy calls only earlier options: at most j nested calls
            for _ in range(j + 1):
                call = ok & (a >= n_prim)
                if not call.any():
                    break
                sub = a[call] - n_prim
                can = self.initiation[sub, cols[call]]
                idx = cols[call]
                ok[idx[~can]] = False
                a[idx[can]] = self.policy[sub[can], idx[can]]
            out[j] = np.where(ok, a, -1)
        return out

    def __repr__(self) -> str:
        return (
            f"OptionArrays(n_primitive={self.n_primitive}, n_options={self.n_options}, "
            f"n_states={self.n_states})"
        )


def _tabulate(
    opt: Option, size: int, observation: Callable[[int], Any] | None, j: int
) -> np.ndarray:
    """A network option's action in each state, as its ``act(state, obs)`` answers."""
    if observation is None:
        raise ValueError(
            f"option {j} ({opt.name!r}) is a network option: give observation= (the "
            "StateIndexer's observation function) so that it can be tabulated"
        )
    return np.array([opt.act(s, observation(s)) for s in range(size)], dtype=np.int64)
