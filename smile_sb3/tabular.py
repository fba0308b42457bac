"""Tabular SMDP Q-learning over primitives and options (SMILe Eq. 3), shaped like an SB3 model."""

from __future__ import annotations

import io
import json
import os
import time
import warnings
import zipfile
from collections import deque
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from smile_sb3._validation import check_gamma
from smile_sb3._validation import check_rate as _check_rate
from smile_sb3.options import atomic_write_bytes, resolve_path
from smile_sb3.spaces import PerState, shared_indexer

if TYPE_CHECKING:  # SB3 (and so torch) is imported only where a logger or callback is used
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.vec_env import VecEnv

__all__ = ["DEFAULT_MECHANISMS", "PAPER_LITERAL", "TIE_BREAKS", "OptionQLearning"]


_RAND_BATCH = 8192
_LEARNER_STREAM = 0x51E4  # the key of the learner's random stream beside the env's

#: The values of ``OptionQLearning(tie_break=...)``.
TIE_BREAKS = ("random", "primitives", "first")

#: OptionQLearning's defaults for the three mechanisms, chosen by the measurements of
#: ``benchmarks/bench_learners.py`` (README, "Task learners").
DEFAULT_MECHANISMS: dict[str, Any] = {
    "interrupt": True,
    "intra_option": True,
    "tie_break": "primitives",
}

#: The paper's task learner: SMDP Q-learning (Eq. 3), options run to their end, random ties.
PAPER_LITERAL: dict[str, Any] = {"interrupt": False, "intra_option": False, "tie_break": "random"}


def _check_bool(x: Any, name: str) -> bool:
    if not isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {x!r}")
    return bool(x)


def _check_tie_break(x: Any) -> str:
    if not isinstance(x, str) or x not in TIE_BREAKS:
        raise ValueError(f"tie_break must be one of {', '.join(map(repr, TIE_BREAKS))}, got {x!r}")
    return x


class _Uniforms:
    """Uniform numbers from a seeded Generator, drawn in batches (fast, reproducible)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.buf: list[float] = []
        self.i = 0

    def refill(self) -> None:
        self.buf = self.rng.random(_RAND_BATCH).tolist()
        self.i = 0


class _OptionTables:
    """What interruption and intra-option learning read about the options, per state (cached).

    ``match(s)[a]``: the options that can start in ``s`` and whose policy, resolved from
    scratch at ``s`` through the options it calls, takes primitive ``a`` (index order);
    ``stops(s)[j]``: option ``j`` terminates in ``s`` or cannot start there (its value is not
    bootstrapped there); ``can_start(s)[j]``: ``s`` is in option ``j``'s initiation set.
    """

    def __init__(self, options: Any, n_primitive: int, n_states: int | None = None) -> None:
        self.opts = list(options)
        self.n_prim = int(n_primitive)
        self._match: dict[int, list[list[int]]] = {}
        self._stops: dict[int, list[bool]] = {}
        self._init: dict[int, list[bool]] = {}
        #: for a fixed state space, the tables indexed by state (the fast path; made lazily)
        self.match_list: PerState | None = None
        self.stops_list: PerState | None = None
        if n_states is not None:
            self.match_list = PerState(self.match)
            self.stops_list = PerState(self.stops)

    def resolve(self, j: int, s: int) -> int:
        """The primitive option ``j``'s policy takes in ``s``, or ``-1`` if a call cannot start."""
        n_prim = self.n_prim
        a = n_prim + j
        seen = 0
        while a >= n_prim:
            o = self.opts[a - n_prim]
            if not o.can_start(s) or seen > len(self.opts):
                return -1
            a = int(o.act(s))
            seen += 1
        return a

    def match(self, s: int) -> list[list[int]]:
        m = self._match.get(s)
        if m is None:
            m = [[] for _ in range(self.n_prim)]
            for j in range(len(self.opts)):
                a = self.resolve(j, s)
                if a >= 0:
                    m[a].append(j)
            self._match[s] = m
        return m

    def stops(self, s: int) -> list[bool]:
        v = self._stops.get(s)
        if v is None:
            v = [o.terminates(s) or not o.can_start(s) for o in self.opts]
            self._stops[s] = v
        return v

    def can_start(self, s: int) -> list[bool]:
        v = self._init.get(s)
        if v is None:
            v = [o.can_start(s) for o in self.opts]
            self._init[s] = v
        return v


class OptionQLearning:
    """Tabular SMDP Q-learning over primitives and options (Sutton, Precup & Singh 1999).

    The update is SMILe's Eq. 3 (Bonarini, Lazaric & Restelli 2006)::

        Q(s, o) <- (1 - alpha) Q(s, o) + alpha [r~ + gamma^k max_{o' available in s'} Q(s', o')]

    where ``r~ = sum_i gamma^i r_i`` and ``k`` come from the env (``info["option_steps"]`` and
    ``info["option_discount"]`` of an :class:`~smile_sb3.OptionsWrapper`; a plain env counts as
    ``k = 1``). Exploration is epsilon-greedy over the available actions (``action_masks()``).
    The rates' defaults are the paper's Playworld parameters.

    Three mechanisms from the options framework, in any combination. By default all three are
    on (``interrupt=True, intra_option=True, tie_break="primitives"``: on Four-Room they make
    options speed learning up instead of slowing it down; README, "Task learners"). With all
    three off, ``OptionQLearning(env, **PAPER_LITERAL)`` (``interrupt=False,
    intra_option=False, tie_break="random"``), this is the paper's learner: SMDP Q-learning,
    options run to their end, random ties.

    - ``interrupt`` (Sutton, Precup & Singh 1999, section 5): after every primitive step of a
      running option ``o`` that has not terminated, ``o`` stops in the state ``s`` reached if
      ``Q(s, o) < max_{a available at s} Q(s, a)`` (ties do not stop it), or if ``s`` lies outside
      ``o``'s initiation set (``Q(s, o)`` is read as ``-inf`` there). The partial execution is
      updated like any SMDP transition. The learner installs the hook with the
      ``OptionsWrapper``'s ``set_interrupt`` (replacing, with a warning, a hook set before).
    - ``intra_option`` (section 7; Macro-Q, McGovern & Sutton 1998): after an option's decision,
      every primitive step ``(s, a, r, s')`` it took updates, in order, the primitive ``a``
      (one-step Q-learning) and then every option that can start in ``s`` and whose policy,
      resolved at ``s`` through the options it calls, takes ``a`` there: target
      ``r + gamma U`` with ``U = Q(s', o)`` if ``o`` continues in ``s'`` and
      ``max_{a'} Q(s', a')`` if it terminates there or cannot start there; ``r`` alone at the
      episode's end. The SMDP update of the decision comes last. The learner switches the
      wrapper's ``record_primitives`` on; rewards are those of the env inside the wrapper
      (:class:`~smile_sb3.SubgoalRewardWrapper` rewrites them).
    - ``tie_break``: how the greedy choice picks among tied values: ``"random"`` (uniformly),
      ``"primitives"`` (uniformly among the tied primitives if there is one, otherwise among the
      tied options) or ``"first"`` (the lowest action id; deterministic, for tests).

    No option is ever started, valued or bootstrapped in a state outside its initiation set.

    Attributes:
        episode_lengths: primitive steps of each finished episode.
        episode_decisions: decisions (env steps) of each finished episode.
        episode_returns: undiscounted return of each finished episode, the sum of the primitive
            rewards (what SB3's ``Monitor`` counts and ``rollout/ep_rew_mean`` logs): the
            reward of one-step decisions and ``info["option_reward_sum"]`` of option decisions
            (the decision's reward where the env does not report it).
        episode_discounted_returns: ``sum_t gamma^t r_t`` over the primitive steps of each
            finished episode (logged as ``rollout/ep_disc_rew_mean``).

    Args:
        env: a Gymnasium env with a discrete observation space and a ``Discrete`` action space
            (typically an ``OptionsWrapper``).
        learning_rate: alpha in ``(0, 1]``.
        exploration_rate: epsilon in ``[0, 1]``.
        gamma: discount in ``[0, 1)``.
        initial_q: initial value of every ``Q(s, a)``.
        seed: seed of the learner's and the env's randomness.
        verbose: 0 silent, 1 logs to stdout.
        tensorboard_log: folder for TensorBoard logs (``None``: none).
        stats_window_size: number of episodes in the rolling means that are logged.
        interrupt: interrupt options whose value falls below the best available action's.
        intra_option: learn from the primitive steps inside options (Macro-Q and intra-option
            Q-learning).
        tie_break: ``"random"``, ``"primitives"`` or ``"first"`` (see above).

    Example:
        >>> import gymnasium as gym
        >>> model = OptionQLearning(gym.make("FrozenLake-v1", is_slippery=False), seed=0)
        >>> model = model.learn(total_timesteps=2_000)
        >>> model.q_table.shape
        (16, 4)
        >>> model.episode_returns[-1] in (0.0, 1.0)   # undiscounted: FrozenLake pays 1 or 0
        True
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        learning_rate: float = 0.6,
        exploration_rate: float = 0.2,
        gamma: float = 0.95,
        initial_q: float = 0.0,
        seed: int | None = None,
        verbose: int = 0,
        tensorboard_log: str | None = None,
        stats_window_size: int = 100,
        interrupt: bool = True,
        intra_option: bool = True,
        tie_break: str = "primitives",
    ) -> None:
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env (not a VecEnv), got {type(env).__name__}")
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise TypeError(
                f"OptionQLearning needs a Discrete action space, got {env.action_space}"
            )
        self.learning_rate = _check_rate(learning_rate, "learning_rate", lo_open=True)
        self.exploration_rate = _check_rate(exploration_rate, "exploration_rate", lo_open=False)
        self.gamma = check_gamma(gamma)
        self.initial_q = float(initial_q)
        self.seed = seed
        self.verbose = int(verbose)
        self.tensorboard_log = tensorboard_log
        self.stats_window_size = int(stats_window_size)
        self.interrupt = _check_bool(interrupt, "interrupt")
        self.intra_option = _check_bool(intra_option, "intra_option")
        self.tie_break = _check_tie_break(tie_break)
        self.env = env
        self.indexer = shared_indexer(env)
        try:
            env_gamma = env.get_wrapper_attr("gamma")
        except AttributeError:
            env_gamma = None
        if isinstance(env_gamma, float) and env_gamma != self.gamma:
            raise ValueError(
                f"gamma={self.gamma} differs from the OptionsWrapper's gamma={env_gamma}, which "
                "sums the rewards inside options and gives info['option_discount']: use the same"
            )
        self.n_actions = int(env.action_space.n)
        row0 = [self.initial_q] * self.n_actions
        # Q rows are made on first use: memory and time in the states visited
        self._q: PerState = PerState(lambda s: row0.copy())
        self._n_rows = 0 if self.indexer.growing else self.indexer.n_states
        # the learner's own stream: reset(seed=seed) seeds the env with the same number, and
        # default_rng(seed) would then draw the very numbers the env draws (coupled streams)
        self.rng = np.random.default_rng(
            None if seed is None else np.random.SeedSequence([int(seed), _LEARNER_STREAM])
        )
        self._u = _Uniforms(self.rng)
        self.num_timesteps = 0
        self.num_primitive_steps = 0
        self.num_episodes = 0
        self.episode_lengths: list[int] = []
        self.episode_returns: list[float] = []
        self.episode_discounted_returns: list[float] = []
        self.episode_decisions: list[int] = []
        self._obs: Any = None
        self._episode: tuple[int, int, float, float, float] = (0, 0, 0.0, 0.0, 1.0)
        self._seeded = False
        self._logger: Logger | None = None
        self._vec_env: VecEnv | None = None
        self._avail: PerState | None = None
        self._avail_mask: PerState | None = None
        self._mask_table: np.ndarray | None = None
        self._mask_fn: Any = None
        self._setup_masks()
        self._n_prim = self.n_actions
        self._tables: _OptionTables | None = None
        try:
            opts = env.get_wrapper_attr("options")
        except AttributeError:
            opts = None
        if opts is not None and len(opts) > 0:
            self._n_prim = int(opts.n_primitive)
            fixed = None if self.indexer.growing else self.indexer.n_states
            self._tables = _OptionTables(opts, self._n_prim, fixed)
        self._install_hooks()

    def _install_hooks(self) -> None:
        """Give the wrapper this learner's interrupt hook / switch record_primitives on."""
        if self._tables is None:
            return  # no options: nothing to interrupt or to learn from inside options
        if self.interrupt:
            current = self.env.get_wrapper_attr("interrupt")
            hook = self._interrupt_hook
            if current != hook:
                if current is not None:
                    warnings.warn(
                        f"OptionQLearning(interrupt=True) replaces the env's interrupt hook "
                        f"{current!r} with its own (Q-value interruption)",
                        stacklevel=3,
                    )
                self.env.get_wrapper_attr("set_interrupt")(hook)
        if self.intra_option and not self.env.get_wrapper_attr("record_primitives"):
            self.env.get_wrapper_attr("set_record_primitives")(True)

    def _interrupt_hook(self, obs: Any, option_id: int, steps_so_far: int) -> bool:
        """Sutton, Precup & Singh's rule: stop option ``option_id`` where it is not the best."""
        s = self.indexer.index(obs)
        col = self._n_prim + option_id
        avail = self._avail
        if avail is not None:
            if not self._avail_mask[s][col]:  # type: ignore[index]
                return True  # Q(s, o) = -inf outside the initiation set
            acts = avail[s]
        else:
            tables = self._tables
            assert tables is not None
            if not tables.can_start(s)[option_id]:
                return True
            self._grow(s)
            acts = self._actions(s)
        row = self._q[s]
        v = row[col]
        for b in acts:
            if row[b] > v:
                return True
        return False

    def _actions(self, s: int) -> list[int]:
        if self._avail is not None:
            return self._avail[s]
        if self._tables is not None:
            init = self._tables.can_start(s)
            n_prim = self._n_prim
            return list(range(n_prim)) + [n_prim + j for j, ok in enumerate(init) if ok]
        return list(range(self.n_actions))

    # --- masks ---------------------------------------------------------------------------
    def _setup_masks(self) -> None:
        try:
            table_fn = self.env.get_wrapper_attr("mask_table")
        except AttributeError:
            table_fn = None
        table = None
        if callable(table_fn):
            try:
                table = table_fn(copy=False)  # the OptionsWrapper's read-only table
            except TypeError:  # another env's mask_table() without the argument
                table = table_fn()
        if table is not None:
            self._mask_table = table
            self._avail = PerState(lambda s: np.flatnonzero(table[s]).tolist())
            self._avail_mask = PerState(lambda s: table[s].tolist())
            self._mask_fn = None
            return
        self._avail = None
        try:
            self._mask_fn = self.env.get_wrapper_attr("action_masks")
        except AttributeError:
            self._mask_fn = None

    def _grow(self, s: int) -> None:
        if s >= self._n_rows:
            self._n_rows = s + 1

    # --- SB3-like accessors --------------------------------------------------------------
    @property
    def q_shape(self) -> tuple[int, int]:
        """Shape of :attr:`q_table` (without making it)."""
        return self._n_rows, self.n_actions

    def visited_q(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows of ``Q`` made so far: ``(states, values)``, sorted by state.

        Every other row is ``initial_q`` everywhere. Costs memory in the visited states only
        (:attr:`q_table` makes all ``n_states`` rows).
        """
        states = np.fromiter(sorted(self._q), dtype=np.int64, count=len(self._q))
        values = np.array([self._q[int(s)] for s in states], dtype=np.float64)
        return states, values.reshape(states.size, self.n_actions)

    @property
    def q_table(self) -> np.ndarray:
        """``Q`` as an ``(n_states, n_actions)`` array (a copy; assign to replace it)."""
        q = np.full(self.q_shape, self.initial_q, dtype=np.float64)
        states, values = self.visited_q()
        q[states] = values
        return q

    @q_table.setter
    def q_table(self, value: np.ndarray) -> None:
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != self.n_actions:
            raise ValueError(
                f"q_table must have shape (n_states, {self.n_actions}), got {arr.shape}"
            )
        self._q.clear()
        keep = np.flatnonzero((arr != self.initial_q).any(axis=1))  # the others are initial_q
        for s, row in zip(keep.tolist(), arr[keep].tolist()):
            self._q[s] = row
        self._n_rows = max(arr.shape[0], 0 if self.indexer.growing else self.indexer.n_states)

    @property
    def logger(self) -> Logger:
        if self._logger is None:
            from stable_baselines3.common.utils import configure_logger

            self._logger = configure_logger(self.verbose, None, "", True)
        return self._logger

    def set_logger(self, logger: Logger) -> None:
        """Use ``logger`` (an SB3 ``Logger``) instead of the default one."""
        self._logger = logger

    def get_env(self) -> VecEnv:
        """The training env as a one-env ``VecEnv`` (what SB3 callbacks expect)."""
        if self._vec_env is None:
            from stable_baselines3.common.vec_env import DummyVecEnv

            env = self.env
            self._vec_env = DummyVecEnv([lambda: env])
        return self._vec_env

    # --- learning ------------------------------------------------------------------------
    def _reset(self) -> int:
        if not self._seeded:
            obs, _ = self.env.reset(seed=self.seed)
            self.env.action_space.seed(self.seed)
            self._seeded = True
        else:
            obs, _ = self.env.reset()
        self._obs = obs
        s = self.indexer.index(obs)
        self._grow(s)
        return s

    def _init_callback(self, callback: Any, progress_bar: bool) -> BaseCallback | None:
        if callback is None and not progress_bar:
            return None
        from stable_baselines3.common.callbacks import (
            BaseCallback,
            CallbackList,
            ConvertCallback,
            ProgressBarCallback,
        )

        if isinstance(callback, list):
            callback = CallbackList(callback)
        elif callback is not None and not isinstance(callback, BaseCallback):
            callback = ConvertCallback(callback)
        if progress_bar:
            callback = CallbackList([c for c in (callback, ProgressBarCallback()) if c])
        assert callback is not None
        callback.init_callback(self)  # type: ignore[arg-type]
        return callback

    def learn(
        self,
        total_timesteps: int,
        callback: Any = None,
        log_interval: int = 100,
        tb_log_name: str = "OptionQLearning",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
        max_episodes: int | None = None,
    ) -> OptionQLearning:
        """Learn for ``total_timesteps`` decisions (env steps), or ``max_episodes`` episodes.

        Args:
            total_timesteps: number of decisions (one option execution counts as one, as one
                ``env.step`` does in SB3); primitive steps are in ``num_primitive_steps``.
            callback: an SB3 callback, a list of them, or a function ``(locals, globals) -> bool``.
            log_interval: log every this many episodes.
            tb_log_name: TensorBoard run name.
            reset_num_timesteps: restart the step counters (SB3's meaning).
            progress_bar: show a progress bar (tqdm / rich).
            max_episodes: also stop after this many episodes of this call.

        Returns:
            self
        """
        if (
            isinstance(total_timesteps, bool)
            or not isinstance(total_timesteps, (int, np.integer))
            or total_timesteps < 0
        ):
            raise ValueError(f"total_timesteps must be an int >= 0, got {total_timesteps!r}")
        if max_episodes is not None and int(max_episodes) < 0:
            raise ValueError(f"max_episodes must be >= 0 or None, got {max_episodes}")
        if reset_num_timesteps:
            self.num_timesteps = 0
            self.num_primitive_steps = 0
            self.num_episodes = 0
        if self.tensorboard_log is not None:
            from stable_baselines3.common.utils import configure_logger

            self._logger = configure_logger(
                self.verbose, self.tensorboard_log, tb_log_name, reset_num_timesteps
            )
        # else: the default logger (stdout at verbose=1) is made on first use, see .logger
        total_timesteps = int(total_timesteps) + (0 if reset_num_timesteps else self.num_timesteps)
        cb = self._init_callback(callback, progress_bar)
        if cb is not None:
            cb.on_training_start(locals(), globals())
            cb.on_rollout_start()
        if max_episodes is None or int(max_episodes) > 0:  # max_episodes=0: no episode to run
            self._loop(total_timesteps, cb, int(log_interval), max_episodes)
        if cb is not None:
            cb.on_rollout_end()
            cb.on_training_end()
        return self

    def _loop(
        self, total: int, cb: BaseCallback | None, log_interval: int, max_episodes: int | None
    ) -> None:
        env = self.env
        Q = self._q
        index = self.indexer.index
        grow = self.indexer.growing
        avail_tab = self._avail
        all_actions = list(range(self.n_actions))
        lr = self.learning_rate
        eps = self.exploration_rate
        gamma = self.gamma
        u = self._u
        n_prim = self._n_prim
        tie = self.tie_break
        tie_prims = tie == "primitives"
        tie_first = tie == "first"
        intra = self.intra_option and self._tables is not None
        self._install_hooks()
        ep_len_window: deque[int] = deque(maxlen=self.stats_window_size)
        ep_ret_window: deque[float] = deque(maxlen=self.stats_window_size)
        ep_disc_window: deque[float] = deque(maxlen=self.stats_window_size)
        t0 = time.perf_counter()
        prim0 = self.num_primitive_steps
        episodes_here = 0
        if self._obs is None:
            s = self._reset()
            self._episode = (0, 0, 0.0, 0.0, 1.0)
        else:
            s = self.indexer.index(self._obs)
            self._grow(s)
            Q = self._q
        ep_len, ep_dec, ep_ret, ep_dret, ep_disc = self._episode
        n = self.num_timesteps
        prim = self.num_primitive_steps
        while n < total:
            # ----- choose (epsilon-greedy over available actions; greedy ties per tie_break)
            if avail_tab is not None:
                acts = avail_tab[s]
            elif self._mask_fn is not None:
                acts = np.flatnonzero(self._mask_fn()).tolist()
            else:
                acts = all_actions
            if u.i >= len(u.buf) - 1:
                u.refill()
            x = u.buf[u.i]
            y = u.buf[u.i + 1]
            u.i += 2
            if x < eps:
                a = acts[int(y * len(acts))]
            else:
                row = Q[s]
                best = row[acts[0]]
                ties = [acts[0]]
                for b in acts[1:]:
                    v = row[b]
                    if v > best:
                        best = v
                        ties = [b]
                    elif v == best:
                        ties.append(b)
                if len(ties) == 1 or tie_first:
                    a = ties[0]
                else:
                    if tie_prims and ties[0] < n_prim:  # acts ascend: primitives come first
                        ties = [b for b in ties if b < n_prim]
                    a = ties[0] if len(ties) == 1 else ties[int(y * len(ties))]
            # ----- act
            obs, r, term, trunc, info = env.step(a)
            s2 = index(obs)
            if grow:
                self._grow(s2)
                Q = self._q
            k = info.get("option_steps", 1)
            disc = info.get("option_discount")
            if disc is None:
                disc = gamma**k
            r = float(r)
            # ----- intra-option updates (Macro-Q + intra-option Q-learning), step by step
            if intra and a >= n_prim:
                self._intra_option_updates(info.get("primitive_transitions") or ())
            # ----- SMDP update (Eq. 3)
            if term:
                target = r
            else:
                if avail_tab is not None:
                    nxt = avail_tab[s2]
                elif self._mask_fn is not None:
                    nxt = np.flatnonzero(self._mask_fn()).tolist()
                else:
                    nxt = all_actions
                row2 = Q[s2]
                target = r + disc * max([row2[b] for b in nxt])
            qs = Q[s]
            qs[a] += lr * (target - qs[a])
            n += 1
            prim += k
            ep_len += k
            ep_dec += 1
            ep_ret += info.get("option_reward_sum", r) if k != 1 else r
            ep_dret += ep_disc * r
            ep_disc *= disc
            done = term or trunc
            if done:
                self.episode_lengths.append(ep_len)
                self.episode_returns.append(ep_ret)
                self.episode_discounted_returns.append(ep_dret)
                self.episode_decisions.append(ep_dec)
                ep_len_window.append(ep_len)
                ep_ret_window.append(ep_ret)
                ep_disc_window.append(ep_dret)
                self.num_episodes += 1
                episodes_here += 1
                ep_len = ep_dec = 0
                ep_ret = ep_dret = 0.0
                ep_disc = 1.0
                if log_interval > 0 and self.num_episodes % log_interval == 0:
                    self.num_timesteps, self.num_primitive_steps = n, prim
                    self._dump_logs(ep_len_window, ep_ret_window, ep_disc_window, t0, prim0)
            if cb is not None:
                self.num_timesteps = n
                self.num_primitive_steps = prim
                cb.update_locals(
                    {
                        "new_obs": np.asarray([obs]),
                        "rewards": np.asarray([r]),
                        "dones": np.asarray([done]),
                        "infos": [info],
                        "actions": np.asarray([a]),
                        "total_timesteps": total,
                    }
                )
                if not cb.on_step():
                    self._obs = None if done else obs
                    break
            if done:
                if max_episodes is not None and episodes_here >= max_episodes:
                    self._obs = None
                    break
                s = self._reset()
            else:
                self._obs = obs
                s = s2
        self.num_timesteps = n
        self.num_primitive_steps = prim
        self._episode = (ep_len, ep_dec, ep_ret, ep_dret, ep_disc)

    def _intra_option_updates(self, transitions: Any) -> None:
        """The spec's order: step by step; per step the primitive, then options by index."""
        tables = self._tables
        assert tables is not None
        Q = self._q
        lr = self.learning_rate
        gamma = self.gamma
        n_prim = self._n_prim
        avail = self._avail
        actions = self._actions
        match_list = tables.match_list
        stops_list = tables.stops_list
        grow = self.indexer.growing
        for st, at, rt, st1, term_t, _running in transitions:
            if grow:
                self._grow(max(st, st1))
                Q = self._q
            qs = Q[st]
            matching = match_list[st][at] if match_list is not None else tables.match(st)[at]
            if term_t:
                qs[at] += lr * (rt - qs[at])
                for j in matching:
                    col = n_prim + j
                    qs[col] += lr * (rt - qs[col])
                continue
            row1 = Q[st1]
            nxt = avail[st1] if avail is not None else actions(st1)
            m1 = max([row1[b] for b in nxt])
            qs[at] += lr * (rt + gamma * m1 - qs[at])
            if not matching:
                continue
            same = st == st1  # then every update changes row1: re-read the max
            stops = stops_list[st1] if stops_list is not None else tables.stops(st1)
            for j in matching:
                col = n_prim + j
                if stops[j]:  # o ends in st1 (or cannot go on there): bootstrap the max
                    if same:
                        m1 = max([row1[b] for b in nxt])
                    target = rt + gamma * m1
                else:
                    target = rt + gamma * row1[col]
                qs[col] += lr * (target - qs[col])

    def _dump_logs(
        self, lens: deque[int], rets: deque[float], drets: deque[float], t0: float, prim0: int
    ) -> None:
        dt = max(time.perf_counter() - t0, 1e-9)
        values: dict[str, float | int] = {
            "rollout/ep_len_mean": float(np.mean(lens)) if lens else 0.0,
            "rollout/ep_rew_mean": float(np.mean(rets)) if rets else 0.0,
            "rollout/ep_disc_rew_mean": float(np.mean(drets)) if drets else 0.0,
            "time/episodes": self.num_episodes,
            "time/total_timesteps": self.num_timesteps,
            "time/primitive_steps": self.num_primitive_steps,
            "time/primitive_steps_per_s": int((self.num_primitive_steps - prim0) / dt),
            "train/exploration_rate": self.exploration_rate,
            "train/learning_rate": self.learning_rate,
        }
        if self._logger is None:
            # no logger given nor TensorBoard: SB3's default one would only print at
            # verbose >= 1, and importing it imports torch (1-2 s a process): print here
            if self.verbose >= 1:
                _print_log_table(values)
            return
        lg = self._logger
        for key, value in values.items():
            exclude = "tensorboard" if key in ("time/episodes", "time/total_timesteps") else None
            lg.record(key, value, exclude=exclude)
        lg.dump(step=self.num_timesteps)

    # --- acting --------------------------------------------------------------------------
    def predict(
        self,
        observation: Any,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Greedy (or epsilon-greedy) actions; accepts one observation or a VecEnv batch.

        Greedy ties go to the lowest action id (with ``tie_break="primitives"``: the lowest
        tied primitive, if a primitive is tied).

        Masks come from ``action_masks`` when given, else from the training env's initiation
        sets (a fixed table), so SB3's ``evaluate_policy`` picks only available options.
        """
        obs_list, batched = self._split_batch(observation)
        masks = None if action_masks is None else np.atleast_2d(np.asarray(action_masks, bool))
        out = []
        for i, o in enumerate(obs_list):
            s = self.indexer.index(o)
            self._grow(s)
            if masks is not None:
                acts = np.flatnonzero(masks[min(i, len(masks) - 1)]).tolist()
            elif self._avail is not None:
                acts = self._avail[s]
            else:
                acts = list(range(self.n_actions))
            if not deterministic and self.rng.random() < self.exploration_rate:
                out.append(acts[int(self.rng.integers(len(acts)))])
                continue
            row = np.asarray(self._q[s])[acts]
            best = np.flatnonzero(row == row.max())
            if self.tie_break == "primitives":
                prims = [i for i in best.tolist() if acts[i] < self._n_prim]
                out.append(acts[prims[0] if prims else int(best[0])])
            else:
                out.append(acts[int(best[0])])
        acts_arr = np.asarray(out, dtype=np.int64)
        return (acts_arr if batched else acts_arr.reshape(())), state

    def _split_batch(self, observation: Any) -> tuple[list[Any], bool]:
        space = self.env.observation_space
        if isinstance(space, gym.spaces.Dict):
            if isinstance(observation, dict):
                first = next(iter(observation.values()))
                if np.ndim(first) >= 1:
                    n = len(first)
                    return [{k: v[i] for k, v in observation.items()} for i in range(n)], True
                return [observation], False
        if isinstance(space, gym.spaces.Tuple):
            if isinstance(observation, tuple) and np.ndim(observation[0]) >= 1:
                return list(zip(*observation)), True
            return [observation], False
        arr = np.asarray(observation)
        if arr.ndim > len(space.shape or ()):
            return list(arr), True
        return [observation], False

    # --- persistence ---------------------------------------------------------------------
    def get_parameters(self) -> dict[str, Any]:
        return {
            "learning_rate": self.learning_rate,
            "exploration_rate": self.exploration_rate,
            "gamma": self.gamma,
            "initial_q": self.initial_q,
            "seed": self.seed,
            "num_timesteps": self.num_timesteps,
            "num_primitive_steps": self.num_primitive_steps,
            "num_episodes": self.num_episodes,
            "n_actions": self.n_actions,
            "indexer": self.indexer.signature(),
            "interrupt": self.interrupt,
            "intra_option": self.intra_option,
            "tie_break": self.tie_break,
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Save Q and the hyperparameters to one zip file, atomically (``x`` -> ``x.zip``)."""
        p = resolve_path(path, for_writing=True)
        buf = io.BytesIO()
        qbuf = io.BytesIO()
        np.save(qbuf, self.q_table, allow_pickle=False)
        with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            # a ZipInfo member is stored as its compress_type says, not as the ZipFile's
            zf.writestr(
                zipfile.ZipInfo("data.json", (1980, 1, 1, 0, 0, 0)),
                json.dumps(self.get_parameters(), sort_keys=True),
                zipfile.ZIP_DEFLATED,
            )
            zf.writestr(
                zipfile.ZipInfo("q_table.npy", (1980, 1, 1, 0, 0, 0)),
                qbuf.getvalue(),
                zipfile.ZIP_DEFLATED,
            )
        atomic_write_bytes(p, buf.getvalue())
        return p

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], env: gym.Env[Any, Any] | None = None, **kwargs: Any
    ) -> OptionQLearning:
        """Load a saved model; ``env`` (required to keep learning) must match its spaces.

        ``interrupt``, ``intra_option`` and ``tie_break`` come back as saved (files written
        before they existed load as ``False``, ``False``, ``"random"``); ``kwargs`` override
        any saved hyperparameter.
        """
        p = resolve_path(path, for_writing=False)
        if not p.exists():
            raise FileNotFoundError(f"model file not found: {path}")
        from smile_sb3.options import BoundedZip, OptionsFileError

        try:
            with BoundedZip(p, str(p)) as zf:
                data = json.loads(zf.read("data.json"))
                q = np.load(io.BytesIO(zf.read("q_table.npy")), allow_pickle=False)
        except OptionsFileError:
            raise  # too large: one line (a ValueError too)
        except (zipfile.BadZipFile, KeyError, ValueError, EOFError) as exc:
            raise ValueError(f"{p} is not a valid OptionQLearning file ({exc})") from exc
        if env is None:
            raise ValueError("OptionQLearning.load needs the env (its observation space indexes Q)")
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise TypeError(f"env must have a Discrete action space, got {env.action_space}")
        if int(env.action_space.n) != data["n_actions"]:
            raise ValueError(
                f"the model has {data['n_actions']} actions but env has {env.action_space}; "
                "load it with the env (and options) it was trained with"
            )
        params = {
            k: data[k] for k in ("learning_rate", "exploration_rate", "gamma", "initial_q", "seed")
        }
        # files saved before these flags existed were learned by the paper's learner
        params["interrupt"] = data.get("interrupt", False)
        params["intra_option"] = data.get("intra_option", False)
        params["tie_break"] = data.get("tie_break", "random")
        params.update(kwargs)
        model = cls(env, **params)
        if model.indexer.growing:
            model.indexer.load_table(data["indexer"].get("table", []))
        elif q.shape[0] != model.indexer.n_states:
            raise ValueError(
                f"the model has {q.shape[0]} states but env has {model.indexer.n_states}"
            )
        model.q_table = q
        model.num_timesteps = data["num_timesteps"]
        model.num_primitive_steps = data["num_primitive_steps"]
        model.num_episodes = data["num_episodes"]
        return model

    def greedy_policy(self, masks: np.ndarray | None = None) -> np.ndarray:
        # masks: (n_states, n_actions) availability; default the env's (fixed) table
        """Greedy action per state (lowest id among ties), respecting ``masks`` if given.

        Unvisited states (``Q = initial_q`` everywhere) get their lowest available action;
        the cost is in the visited states plus one vectorised pass over ``masks``.
        """
        n = self._n_rows
        if masks is None:
            masks = self._mask_table
        policy = np.zeros(n, dtype=np.int64)
        if masks is not None:
            masks = np.asarray(masks, dtype=bool)[:n]
            if masks.shape[1]:  # the lowest available id; action 0 where it is available
                other = np.flatnonzero(~masks[:, 0])
                policy[other] = np.argmax(masks[other], axis=1)
        states, q = self.visited_q()
        if states.size:
            if masks is not None:
                q = np.where(masks[states], q, -np.inf)
            policy[states] = np.argmax(q, axis=1)
        return policy


def _print_log_table(values: dict[str, float | int]) -> None:
    """Print ``values`` as SB3's stdout logger lays them out (a boxed table by section)."""
    rows: list[tuple[str, str]] = []
    section = None
    for key, value in values.items():
        head, _, tail = key.partition("/")
        if head != section:
            rows.append((f"{head}/", ""))
            section = head
        text = f"{value:<8.3g}" if isinstance(value, float) else str(value)
        rows.append((f"    {tail}", text))
    kw = max(len(k) for k, _ in rows)
    vw = max(len(v) for _, v in rows)
    line = "-" * (kw + vw + 7)
    print(line)
    for k, v in rows:
        print(f"| {k:<{kw}} | {v:<{vw}} |")
    print(line)
