"""Gymnasium wrapper that adds learned options to a discrete env as macro-actions."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from smile_sb3._validation import check_gamma
from smile_sb3.options import OptionSet
from smile_sb3.spaces import StateIndexer

__all__ = ["OptionActionSpace", "OptionsWrapper", "UnavailableOptionError", "check_gamma"]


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
      ``max_option_steps``, or an interrupt state),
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

    Args:
        env: env with a ``Discrete`` primitive action space and a discrete observation space.
        options: the options; ``None`` or an empty set means primitives only.
        gamma: discount used to sum rewards inside an option, in ``[0, 1)``.
        max_option_steps: cap on the primitive steps of one top-level option execution (an option
            that loops is interrupted there); ``None`` means no cap.

    Example:
        >>> import gymnasium as gym
        >>> env = OptionsWrapper(gym.make("FrozenLake-v1", is_slippery=False), None, gamma=0.9)
        >>> obs, info = env.reset(seed=0)
        >>> _, r, term, trunc, info = env.step(2)
        >>> info["option_steps"], info["option_discount"]
        (1, 0.9)
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        options: OptionSet | None = None,
        gamma: float = 0.95,
        max_option_steps: int | None = 1000,
        indexer: StateIndexer | None = None,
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
            self, gamma=gamma, max_option_steps=max_option_steps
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
        self._info: dict[str, Any] = {}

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

    def mask_table(self) -> np.ndarray | None:
        """Availability of every action in every state, shape ``(n_states, n_actions)``.

        ``None`` for a growing (integer-Box) state table; use :meth:`action_masks` then.
        """
        return None if self._mask_table is None else self._mask_table.copy()

    def set_interrupt_states(self, states: Iterable[int] | None) -> None:
        """Interrupt any running option on arrival in one of ``states`` (e.g. a subgoal)."""
        self._interrupt = frozenset(int(s) for s in (states or ()))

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
            obs, r, term, trunc, info = self._inner_step(a)
            self._obs = obs
            self._state = None
            info["option_steps"] = 1
            info["option_discount"] = self.gamma
            info["option"] = -1
            info["option_interrupted"] = False
            if term or trunc or "action_mask" in info:
                self._own_mask(info)
            return obs, float(r), bool(term), bool(trunc), info
        if not 0 <= a < self.options.n_actions:
            raise ValueError(f"action must be in [0, {self.options.n_actions}), got {action!r}")
        s = self.state
        if not self._opts[a - n_prim].can_start(s):
            raise UnavailableOptionError(
                f"option {a - n_prim} (action {a}, {self._opts[a - n_prim].name!r}) is not "
                f"available in state {s}; choose among actions where action_masks() is True"
            )
        self._k = 0
        self._ret = 0.0
        self._disc = 1.0
        self._term = self._trunc = self._stop = False
        self._info = {}
        reached = self._run_option(a - n_prim)
        info = self._info
        info["option_steps"] = self._k
        info["option_discount"] = self._disc
        info["option"] = a - n_prim
        info["option_interrupted"] = not reached
        if self._term or self._trunc or "action_mask" in info:
            self._own_mask(info)
        return self._obs, self._ret, self._term, self._trunc, info

    # --- the one routine that executes options -------------------------------------------
    def _primitive(self, a: int) -> None:
        obs, r, term, trunc, info = self.env.step(a)
        self._ret += self._disc * float(r)
        self._disc *= self.gamma
        self._k += 1
        self._obs = obs
        self._state = self.indexer.index(obs)
        self._term = bool(term)
        self._trunc = bool(trunc)
        self._info = info
        if self._term or self._trunc or self._state in self._interrupt:
            self._stop = True
        elif self.max_option_steps is not None and self._k >= self.max_option_steps:
            self._stop = True

    def _run_option(self, j: int) -> bool:
        """Run option ``j`` until it terminates; return whether it reached its own subgoal."""
        opt = self._opts[j]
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
