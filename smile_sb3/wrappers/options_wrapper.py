"""Gymnasium wrapper that adds learned options to a discrete env as macro-actions."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, NamedTuple, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from smile_sb3._validation import check_gamma
from smile_sb3.options import OptionSet
from smile_sb3.spaces import StateIndexer

__all__ = [
    "OptionActionSpace",
    "OptionsWrapper",
    "PrimitiveTransition",
    "UnavailableOptionError",
    "check_gamma",
]

#: Why a decision ended: the values of ``info["option_stop"]``.
OPTION_STOPS = ("primitive", "termination", "interrupt", "episode_end", "cap")

InterruptFn = Callable[[Any, int, int], bool]


class PrimitiveTransition(NamedTuple):
    """One primitive step of a decision, as listed in ``info["primitive_transitions"]``.

    Attributes:
        state: state id before the step.
        action: the primitive action taken.
        reward: the env's reward for the step (undiscounted).
        next_state: state id after the step.
        terminated: whether the step terminated the episode.
        options: ids of the options running at that step, outermost (the decision's top-level
            option) first; ``()`` for a primitive decision.

    Example:
        >>> t = PrimitiveTransition(0, 1, 0.5, 1, False, (2, 0))
        >>> t.next_state, t.options[0]
        (1, 2)
    """

    state: int
    action: int
    reward: float
    next_state: int
    terminated: bool
    options: tuple[int, ...]


_new_transition = tuple.__new__  # builds a PrimitiveTransition without a Python-level call


def _check_interrupt(fn: Any) -> InterruptFn | None:
    if fn is not None and not callable(fn):
        raise TypeError(
            f"interrupt must be a callable (obs, option_id, steps_so_far) -> bool or None, got "
            f"{type(fn).__name__}"
        )
    return fn  # type: ignore[no-any-return]


def _bind_interrupt(fn: Any, wrapper: Any) -> None:
    bind = getattr(fn, "bind_wrapper", None)
    if callable(bind):
        bind(wrapper)


def _check_flag(flag: Any, name: str) -> bool:
    if not isinstance(flag, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {flag!r}")
    return bool(flag)


class UnavailableOptionError(ValueError):
    """An option was chosen in a state outside its initiation set (a ``ValueError``).

    Example:
        >>> issubclass(UnavailableOptionError, ValueError)
        True
    """


class OptionActionSpace(spaces.Discrete):
    """``Discrete(n_primitive + n_options)`` whose ``sample()`` draws an *available* action.

    With no explicit ``mask``, :meth:`sample` uses the wrapper's current :meth:`action_masks`,
    so random agents (and Gymnasium's / SB3's env checkers) never choose an option outside its
    initiation set. Pickled copies (e.g. sent by ``SubprocVecEnv``) sample like ``Discrete``.

    Example:
        >>> import numpy as np
        >>> space = OptionActionSpace(3, lambda: np.array([True, False, False]), seed=0)
        >>> {int(space.sample()) for _ in range(20)}
        {0}
    """

    def __init__(self, n: int, mask_fn: Any = None, seed: int | None = None) -> None:
        super().__init__(n, seed=seed)
        self._mask_fn = mask_fn

    def sample(self, mask: Any = None, probability: Any = None) -> np.int64:
        if mask is None and probability is None and self._mask_fn is not None:
            m = self._mask_fn()
            if m is not None:
                mask = m.astype(np.int8)
        return super().sample(mask=mask, probability=probability)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_mask_fn"] = None
        return state


class OptionsWrapper(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Primitives plus learned options as one ``Discrete(n_primitive + n_options)`` action space.

    Action ``a < n_primitive`` is a primitive; action ``n_primitive + j`` runs option ``j`` to
    termination, recursively through the options its policy calls. One :meth:`step` returns the
    SMDP transition: the discounted reward ``sum_i gamma^i r_i`` over the ``k`` primitive steps
    taken, and in ``info``:

    - ``option_steps``: ``k`` (1 for a primitive),
    - ``option_discount``: ``gamma ** k`` (what a learner must bootstrap with),
    - ``option``: the option index ``j``, or ``-1`` for a primitive,
    - ``option_interrupted``: ``True`` if the option stopped before its subgoal (episode end,
      ``max_option_steps``, an interrupt state or the ``interrupt`` hook),
    - ``option_stop``: why the decision ended: ``"primitive"`` (a primitive action),
      ``"termination"`` (the option's ``beta`` is 1 in the state reached), ``"episode_end"``
      (terminated or truncated), ``"cap"`` (``max_option_steps``) or ``"interrupt"`` (an
      interrupt state or the ``interrupt`` hook), in this order of precedence when several hold,
    - ``option_reward_sum``: the undiscounted sum of the primitive rewards of the decision (the
      episode return SB3's ``Monitor`` counts),
    - ``option_events`` (only where the wrapped env reports ``info["events"]``, as the
      Playworld and :class:`~smile_sb3.wrappers.MiniGridState` do): the events of every
      primitive step of the decision, in the order they happened (one list, the steps' lists
      joined; for a primitive, a copy of the step's own), so that an event reached in the
      middle of an option is not lost. ``info["events"]`` itself, like every key of the env,
      is the last primitive step's,
    - ``primitive_transitions`` (only with ``record_primitives=True``): the primitive steps of
      the decision, a list of :class:`PrimitiveTransition`,
    - ``action_mask``: on the step that ends an episode, the
      availability of each action in the final state, read-only — a ``VecEnv`` resets the env
      before a learner could call :meth:`action_masks` there (Gymnasium's key, as in Taxi).
      Where the wrapped env reports its own ``info["action_mask"]`` (Taxi does, on every
      ``reset`` and ``step``), that key is replaced by this wrapper's mask, shape
      ``(n_actions,)``, and the env's primitive mask moves to ``info["primitive_action_mask"]``.

    An option stops at once when the episode terminates or truncates (put ``TimeLimit`` inside
    this wrapper so it counts primitive steps). :meth:`action_masks` gives the available actions
    (sb3-contrib's convention); choosing an unavailable option raises
    :class:`UnavailableOptionError`, and ``action_space.sample()`` draws only available actions
    (:class:`OptionActionSpace`).

    Execution is call-and-return: the option's policy picks a primitive or an earlier option;
    a called option runs until it terminates, then its caller picks again in the state reached
    (the caller's ``beta`` is checked only when control is back with it). After every primitive
    step the whole execution stops when the episode ends, when the top-level option has run
    ``max_option_steps`` steps, on arrival in a state of :meth:`set_interrupt_states`, or when
    the ``interrupt`` hook says so. The hook is asked after every primitive step of a running
    top-level option (its own or those of the options it calls), never before the first step,
    and only when the step did not already end the episode, reach the cap, or reach a state
    where the top-level option terminates. Stopped early, the step returns the partial SMDP
    transition (reward and ``option_steps`` so far).

    Args:
        env: env with a ``Discrete`` primitive action space and a discrete observation space.
        options: the options; ``None`` or an empty set means primitives only.
        gamma: discount used to sum rewards inside an option, in ``[0, 1)``.
        max_option_steps: cap on the primitive steps of one top-level option execution (an option
            that loops is interrupted there); ``None`` means no cap.
        indexer: the state indexer to share (default: one for the observation space).
        interrupt: ``None`` or a callable ``(obs, option_id, steps_so_far) -> bool``: ``True``
            stops the running top-level option ``option_id`` in the state of ``obs`` reached
            after ``steps_so_far`` primitive steps (e.g. when a learner values another action
            more there; see :meth:`set_interrupt`).
        record_primitives: list the primitive steps of every decision in
            ``info["primitive_transitions"]`` (what intra-option learning needs).

    Example:
        >>> import gymnasium as gym
        >>> env = OptionsWrapper(gym.make("FrozenLake-v1", is_slippery=False), None, gamma=0.9)
        >>> obs, info = env.reset(seed=0)
        >>> _, r, term, trunc, info = env.step(2)
        >>> info["option_steps"], info["option_discount"], info["option_stop"]
        (1, 0.9, 'primitive')
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        options: OptionSet | None = None,
        gamma: float = 0.95,
        max_option_steps: int | None = 1000,
        indexer: StateIndexer | None = None,
        interrupt: InterruptFn | None = None,
        record_primitives: bool = False,
    ) -> None:
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
        if not isinstance(env.action_space, spaces.Discrete):
            raise TypeError(
                f"OptionsWrapper needs a Discrete primitive action space, got {env.action_space}"
            )
        gamma = check_gamma(gamma)
        if max_option_steps is not None and (
            isinstance(max_option_steps, bool)
            or not isinstance(max_option_steps, (int, np.integer))
            or max_option_steps < 1
        ):
            raise ValueError(
                f"max_option_steps must be an int >= 1 or None, got {max_option_steps!r}"
            )
        if indexer is not None and not isinstance(indexer, StateIndexer):
            raise TypeError(f"indexer must be a StateIndexer or None, got {type(indexer).__name__}")
        if options is not None and not isinstance(options, OptionSet):
            raise TypeError(f"options must be an OptionSet or None, got {type(options).__name__}")
        interrupt = _check_interrupt(interrupt)
        record_primitives = _check_flag(record_primitives, "record_primitives")
        n_prim = int(env.action_space.n)
        if options is None:
            options = OptionSet(n_prim, StateIndexer(env.observation_space).n_states)
        elif options.n_primitive != n_prim:
            raise ValueError(
                f"options were made for {options.n_primitive} primitive actions but env has "
                f"{n_prim}: load options with the env they were developed on"
            )
        else:
            options.check_env(env, source="options")  # OptionsFileError (a ValueError)
        gym.utils.RecordConstructorArgs.__init__(
            self,
            gamma=gamma,
            max_option_steps=max_option_steps,
            record_primitives=record_primitives,
        )
        gym.Wrapper.__init__(self, env)
        self.options = options
        self.gamma = gamma
        self.max_option_steps = None if max_option_steps is None else int(max_option_steps)
        self.n_primitive = n_prim
        self.indexer = indexer if indexer is not None else StateIndexer(env.observation_space)
        if self.indexer.growing and options.indexer and "table" in options.indexer:
            self.indexer.load_table(options.indexer["table"])
        self.action_space = OptionActionSpace(options.n_actions, self._sample_mask)
        self._opts = list(options)
        self._inner_step = env.step
        self._interrupt: frozenset[int] = frozenset()
        self.interrupt: InterruptFn | None = interrupt
        _bind_interrupt(interrupt, self)
        self.record_primitives = record_primitives
        self._obs: Any = None
        self._state: int | None = None
        self._mask_table: np.ndarray | None = None
        if not self.indexer.growing:
            table = self.availability(self.indexer.n_states)
            table.flags.writeable = False
            self._mask_table = table
        # execution state of one step
        self._k = 0
        self._ret = 0.0
        self._disc = 1.0
        self._term = False
        self._trunc = False
        self._stop = False
        self._rsum = 0.0
        self._info: dict[str, Any] = {}
        self._top: Any = None
        self._top_id = -1
        self._stack: tuple[int, ...] = ()
        self._record: list[PrimitiveTransition] | None = None
        self._events: list[Any] | None = None

    # --- public helpers ------------------------------------------------------------------
    @property
    def state(self) -> int:
        """State id of the current observation."""
        if self._state is None:
            if self._obs is None:
                raise RuntimeError("call reset() before asking for the state")
            self._state = self.indexer.index(self._obs)
        return self._state

    def action_masks(self) -> np.ndarray:
        """Bool array of shape ``(n_actions,)``: which actions are available now."""
        s = self.state
        if self._mask_table is not None:
            return self._mask_table[s].copy()
        mask = np.ones(self.options.n_actions, dtype=bool)
        for j, o in enumerate(self._opts):
            mask[self.n_primitive + j] = o.can_start(s)
        return mask

    def availability(self, n_states: int) -> np.ndarray:
        """Availability of every action in states ``0..n_states-1``, ``(n_states, n_actions)``.

        Example:
            >>> import gymnasium as gym
            >>> OptionsWrapper(gym.make("FrozenLake-v1")).availability(2).tolist()
            [[True, True, True, True], [True, True, True, True]]
        """
        table = np.ones((int(n_states), self.options.n_actions), dtype=bool)
        for j, o in enumerate(self._opts):
            init = o.initiation[: int(n_states)]
            table[:, self.n_primitive + j] = False
            table[: init.size, self.n_primitive + j] = init
        return table

    def _sample_mask(self) -> np.ndarray | None:
        return None if self._obs is None else self.action_masks()

    def _current_mask(self) -> np.ndarray:
        if self._mask_table is not None:
            return self._mask_table[self.state]  # a read-only view
        return self.action_masks()

    def mask_table(self, copy: bool = True) -> np.ndarray | None:
        """Availability of every action in every state, shape ``(n_states, n_actions)``.

        ``None`` for a growing (integer-Box) state table; use :meth:`action_masks` then.
        ``copy=False`` returns the wrapper's own read-only table (no ``O(n_states)`` copy).
        """
        if self._mask_table is None:
            return None
        return self._mask_table.copy() if copy else self._mask_table

    def set_interrupt_states(self, states: Iterable[int] | None) -> None:
        """Interrupt any running option on arrival in one of ``states`` (e.g. a subgoal)."""
        self._interrupt = frozenset(int(s) for s in (states or ()))

    def set_interrupt(self, fn: InterruptFn | None) -> None:
        """Install (or with ``None`` remove) the ``interrupt`` hook.

        Works through SB3's ``VecEnv.env_method("set_interrupt", fn)`` (``fn`` must pickle for
        a ``SubprocVecEnv``). If ``fn`` has a ``bind_wrapper`` method, it is called with this
        wrapper (so that a hook unpickled in a worker can read :meth:`action_masks`, as
        :class:`~smile_sb3.smdp_dqn.interruption.QNetworkInterrupt` does).

        Example:
            >>> import gymnasium as gym
            >>> w = OptionsWrapper(gym.make("FrozenLake-v1"))
            >>> w.set_interrupt(lambda obs, option_id, steps: steps >= 2)
            >>> w.interrupt(0, 0, 2)
            True
        """
        self.interrupt = _check_interrupt(fn)
        _bind_interrupt(fn, self)

    def set_record_primitives(self, flag: bool) -> None:
        """Switch ``info["primitive_transitions"]`` on or off (also via ``env_method``)."""
        self.record_primitives = _check_flag(flag, "record_primitives")

    # --- gym API -------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = obs
        self._state = None
        if "action_mask" in info:
            self._own_mask(info)
        return obs, info

    def _own_mask(self, info: dict[str, Any]) -> None:
        """Put this wrapper's mask in ``info["action_mask"]`` (the env's one moves aside)."""
        if "action_mask" in info and "primitive_action_mask" not in info:
            info["primitive_action_mask"] = info["action_mask"]
        info["action_mask"] = self._current_mask()

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        a = action if type(action) is int else int(action)
        if a != action:
            raise ValueError(f"action must be an integer action id, got {action!r}")
        n_prim = self.n_primitive
        if 0 <= a < n_prim:  # the hot path: one primitive step
            if self.record_primitives:
                return self._recorded_primitive(a)
            obs, r, term, trunc, info = self._inner_step(a)
            self._obs = obs
            self._state = None
            r = float(r)
            info["option_steps"] = 1
            info["option_discount"] = self.gamma
            info["option"] = -1
            info["option_interrupted"] = False
            info["option_stop"] = "primitive"
            info["option_reward_sum"] = r
            ev = info.get("events")
            if ev is not None:
                info["option_events"] = list(ev)
            if term or trunc or "action_mask" in info:
                self._own_mask(info)
            return obs, r, bool(term), bool(trunc), info
        if not 0 <= a < self.options.n_actions:
            raise ValueError(f"action must be in [0, {self.options.n_actions}), got {action!r}")
        s = self.state
        if not self._opts[a - n_prim].can_start(s):
            raise UnavailableOptionError(
                f"option {a - n_prim} (action {a}, {self._opts[a - n_prim].name!r}) is not "
                f"available in state {s}; choose among actions where action_masks() is True"
            )
        j = a - n_prim
        self._k = 0
        self._ret = 0.0
        self._rsum = 0.0
        self._disc = 1.0
        self._term = self._trunc = self._stop = False
        self._info = {}
        self._top = self._opts[j]
        self._top_id = j
        self._record = [] if self.record_primitives else None
        self._events = None
        self._stack = ()
        reached = self._run_option(j)
        info = self._info
        info["option_steps"] = self._k
        info["option_discount"] = self._disc
        info["option"] = j
        info["option_interrupted"] = not reached
        info["option_stop"] = self._stop_reason()
        info["option_reward_sum"] = self._rsum
        if self._record is not None:
            info["primitive_transitions"] = self._record
            self._record = None
        if self._events is not None:
            info["option_events"] = self._events
            self._events = None
        if self._term or self._trunc or "action_mask" in info:
            self._own_mask(info)
        return self._obs, self._ret, self._term, self._trunc, info

    def _recorded_primitive(self, a: int) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        s = self._state if self._state is not None else self.state
        obs, r, term, trunc, info = self._inner_step(a)
        self._obs = obs
        s2 = self._state = self.indexer.index(obs)
        r = float(r)
        info["option_steps"] = 1
        info["option_discount"] = self.gamma
        info["option"] = -1
        info["option_interrupted"] = False
        info["option_stop"] = "primitive"
        info["option_reward_sum"] = r
        term = bool(term)
        info["primitive_transitions"] = [
            _new_transition(PrimitiveTransition, (s, a, r, s2, term, ()))
        ]
        ev = info.get("events")
        if ev is not None:
            info["option_events"] = list(ev)
        if term or trunc or "action_mask" in info:
            self._own_mask(info)
        return obs, r, term, bool(trunc), info

    def _stop_reason(self) -> str:
        """Why the option execution that just ended stopped (the precedence of the docs)."""
        if self._term or self._trunc:
            return "episode_end"
        if self._top.terminates(self._state):
            return "termination"
        if self.max_option_steps is not None and self._k >= self.max_option_steps:
            return "cap"
        return "interrupt"

    # --- the one routine that executes options -------------------------------------------
    def _primitive(self, a: int) -> None:
        s0 = self._state
        obs, r, term, trunc, info = self.env.step(a)
        r = float(r)
        disc = self._disc
        self._ret += disc * r
        self._rsum += r
        self._disc = disc * self.gamma
        k = self._k = self._k + 1
        self._obs = obs
        s = self._state = self.indexer.index(obs)
        term = self._term = bool(term)
        trunc = self._trunc = bool(trunc)
        self._info = info
        ev = info.get("events")
        if ev is not None:
            if self._events is None:
                self._events = list(ev)
            else:
                self._events.extend(ev)
        if self._record is not None:
            self._record.append(
                _new_transition(PrimitiveTransition, (s0, a, r, s, term, self._stack))
            )
        if term or trunc or s in self._interrupt:
            self._stop = True
        elif self.max_option_steps is not None and k >= self.max_option_steps:
            self._stop = True
        elif (
            self.interrupt is not None
            and not self._top.terminates(s)
            and self.interrupt(obs, self._top_id, k)
        ):
            self._stop = True

    def _run_option(self, j: int) -> bool:
        """Run option ``j`` until it terminates; return whether it reached its own subgoal."""
        opt = self._opts[j]
        outer = self._stack
        self._stack = (*outer, j)
        try:
            return self._run_loop(opt)
        finally:
            self._stack = outer

    def _run_loop(self, opt: Any) -> bool:
        n_prim = self.n_primitive
        while True:
            s = self._state
            assert s is not None
            a = opt.act(s, self._obs)
            if a < n_prim:
                self._primitive(a)
            else:
                if not self._opts[a - n_prim].can_start(s):
                    raise UnavailableOptionError(
                        f"option {opt.name!r} called option {a - n_prim} in state {s}, outside "
                        "its initiation set: the option's policy does not respect the masks"
                    )
                self._run_option(a - n_prim)
            if opt.terminates(self._state):  # type: ignore[arg-type]
                return self._state == opt.subgoal
            if self._stop:
                return False
