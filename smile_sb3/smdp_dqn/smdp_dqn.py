"""SMDP Deep Q-Network: DQN over primitives and options, with option masks."""

from __future__ import annotations

import warnings
from copy import deepcopy
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import (
    DictReplayBufferSamples,
    GymEnv,
    MaybeCallback,
    ReplayBufferSamples,
    Schedule,
)
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnvWrapper
from stable_baselines3.dqn import DQN
from torch.nn import functional as F

from smile_sb3.smdp_dqn.buffers import (
    NEXT_ACTION_MASK_INFO_KEY,
    OPTION_STEPS_INFO_KEY,
    SMDPDictReplayBuffer,
    SMDPDictReplayBufferSamples,
    SMDPReplayBuffer,
    SMDPReplayBufferSamples,
    _validate_smdp_args,
)
from smile_sb3.smdp_dqn.interruption import QNetworkInterrupt, check_margin
from smile_sb3.smdp_dqn.policies import (
    CnnPolicy,
    MaskableDQNPolicy,
    MlpPolicy,
    MultiInputPolicy,
    apply_action_mask,
    as_mask_array,
)

__all__ = [
    "DEFAULT_EXPLORATION_OPTION_PROB",
    "DEFAULT_INTERRUPT_MARGIN",
    "DEFAULT_INTERRUPT_START",
    "DEFAULT_INTRA_OPTION_VALUES",
    "ENV_ACTION_MASK_INFO_KEY",
    "INTERRUPT_STARTS",
    "SMDPDQN",
]

INTERRUPT_STARTS = ("learning_starts", "target_update")
"""The named values of ``interrupt_start`` (an int, a decision count, is the other form)."""
DEFAULT_INTERRUPT_MARGIN = 0.0
"""Default ``interrupt_margin`` (see the class docstring for how it was chosen)."""
DEFAULT_INTERRUPT_START: int | str = "learning_starts"
"""Default ``interrupt_start``."""
DEFAULT_INTRA_OPTION_VALUES = True
"""What ``intra_option_values=None`` resolves to where ``intra_option`` is on (chosen on the
selection seeds 100, 101 of ``benchmarks/bench_sb3.py``, Four-Room: see
``benchmarks/sb3.md``)."""
DEFAULT_EXPLORATION_OPTION_PROB: float | None = None
"""Default ``exploration_option_prob`` (None: uniform over the available actions)."""

SelfSMDPDQN = TypeVar("SelfSMDPDQN", bound="SMDPDQN")

ENV_ACTION_MASK_INFO_KEY = "action_mask"
"""Optional ``info`` key in which an env reports the mask of the state its step landed in
(Gymnasium's convention, e.g. ``Taxi-v3``). Needed only to mask the bootstrap of truncated
episodes, because a VecEnv has already reset the env when the learner sees the step."""

AnySamples = (
    ReplayBufferSamples
    | DictReplayBufferSamples
    | SMDPReplayBufferSamples
    | SMDPDictReplayBufferSamples
)


class SMDPDQN(DQN):
    """Deep Q-Network over options (SMDP Q-learning with function approximation).

    SB3's :class:`~stable_baselines3.DQN` where one decision may be a whole option lasting
    ``k`` primitive steps: the bootstrap is discounted by ``gamma**k`` (SMILe, Eq. 3; Sutton,
    Precup and Singh 1999), and option masks (``env.action_masks()``, sb3-contrib's convention)
    restrict epsilon-greedy exploration, the greedy choice and the target's max.

    Paper: Bonarini, Lazaric, Restelli, "Incremental Skill Acquisition for Self-Motivated
    Learning Animats", SAB 2006, https://doi.org/10.1007/11840541_30 (DQN:
    https://www.nature.com/articles/nature14236). Defaults are SB3's DQN defaults (Nature DQN,
    SB3 optimizer settings), except ``gamma=0.95``, the SMILe paper's discount, which is also
    :class:`~smile_sb3.OptionsWrapper`'s default; the two must agree.

    Transitions go to :class:`~smile_sb3.smdp_dqn.SMDPReplayBuffer` (or
    :class:`~smile_sb3.smdp_dqn.SMDPDictReplayBuffer` for Dict observations), which reads
    ``info["option_steps"]`` (1 if missing) and samples ``discounts = gamma**k``. When the env
    has no ``action_masks`` method, SMDPDQN is exactly DQN with these discounts.

    Next-state masks and the VecEnv auto-reset: after each ``env.step`` SMDPDQN calls
    ``env.env_method("action_masks")`` once. For an env whose episode goes on, that is the mask
    of the next state; it is stored with the transition (``info["next_action_mask"]``) and used
    for the next decision. For an env that has just finished, the VecEnv has already reset it,
    so that mask belongs to the reset state: it is used for the next decision only. The
    terminal state's mask is then taken from ``info["action_mask"]`` if the env reports it
    there (Gymnasium's convention); otherwise all actions count as available. That matters only
    for truncations (a terminated transition's bootstrap is multiplied by ``1 - done = 0``); a
    one-time warning says so when it happens.

    Interruption (``interrupt=True``; Sutton, Precup and Singh 1999, section 5): after every
    primitive step of a running top-level option ``o`` (that did not end the episode, reach
    ``max_option_steps`` or terminate ``o``), the option stops at the state ``s`` reached if
    ``s`` is outside ``o``'s initiation set or ``Q(s, o) < max_{a available at s} Q(s, a)``
    (ties do not interrupt); the decision is then the partial SMDP transition. The *online*
    Q-network decides (the one that makes the greedy decisions), through a
    :class:`~smile_sb3.smdp_dqn.interruption.QNetworkInterrupt` hook installed in every env
    with ``env_method("set_interrupt", hook)``, which holds a CPU copy of the network. Its
    weights are synced after every :meth:`train` call, i.e. whenever gradient steps change them
    (every ``train_freq`` decisions). With a ``DummyVecEnv`` the hooks share one CPU copy,
    updated in place; with a ``SubprocVecEnv`` (or any other VecEnv) the hook is sent to the
    workers again at each sync (the network once, then its weights as NumPy arrays).
    Interruption starts at ``interrupt_start`` (and never before the first gradient step):
    until then (the ``learning_starts`` warm-up of uniform random decisions, and a network that
    has not learned anything yet) options run to their end. A fresh network has no ties, so
    without that, plain interruption stops nearly every option after one step (LEARNERS.md,
    section 5). ``interrupt_margin`` is the deliberation cost ``eta`` of Harb, Bacon, Klissarov
    and Precup (2018, "When waiting is not an option"): the option stops only where
    ``max_a Q(s, a) - Q(s, o) > eta`` (``eta = 0``: section 5's rule, ties not interrupting).
    The hooks stay installed after :meth:`learn`; :meth:`interrupt_hook` makes one for another env
    (``eval_env.set_interrupt(model.interrupt_hook())``). Needs
    :class:`~smile_sb3.OptionsWrapper` envs whose observations are the network's (no
    observation-changing wrapper above them, no ``VecNormalize(norm_obs=True)``).

    Intra-option learning (``intra_option=True``; Macro-Q, McGovern and Sutton 1998): every
    primitive step taken inside an option enters the replay buffer as a one-step transition
    ``(s_t, a_t, r_t, s_{t+1})`` (discount ``gamma``, mask of ``s_{t+1}``, ``done`` only on the
    step that ends the episode), before the option's SMDP transition (discount ``gamma**k``).
    SMDPDQN switches the wrappers' ``record_primitives`` on and maps the recorded state ids back
    to observations and masks with the wrapper's ``StateIndexer`` and ``availability``. The
    replay buffer then holds one column (``n_envs=1``; each env's transitions in the order
    they were taken, same capacity ``buffer_size``), and ``optimize_memory_usage`` is not
    supported.

    Intra-option values (``intra_option_values=True``, needs ``intra_option``; Sutton, Precup
    and Singh 1999, section 7, the rule of :class:`~smile_sb3.OptionQLearning`): each primitive
    step ``(s, a, r, s')`` inside an option also enters the buffer as ``(s, o_j, r, s')`` for
    every option ``o_j`` that can start in ``s`` and whose policy, resolved at ``s`` through
    the options it calls, takes ``a``; its target is ``r + gamma U(s', o_j)`` with
    ``U = Q_target(s', o_j)`` where ``o_j`` goes on in ``s'`` (stored as a next-state mask
    holding ``o_j`` alone) and ``max_a Q_target(s', a)`` where it terminates or cannot go on.
    The option's policy is read from its state id (tabular options, e.g. SMILe's).

    Exploration (``exploration_option_prob=p``): an exploratory draw (the warm-up and the
    epsilon of epsilon-greedy) in a state where primitives and options are both available
    picks an option with probability ``p`` (uniform among the available options), a primitive
    otherwise; ``None`` draws uniformly over the available actions (with 4 primitives and 4
    options that is ``p = 0.5``).

    Defaults of ``interrupt`` and ``intra_option``: ``None`` switches both on for an env with
    options (``benchmarks/bench_smdp_dqn.py``, 10 seeds on Four-Room with SMILe's options:
    11,738 primitive steps to the success threshold with both on, 20,847 with both off, DQN on
    primitives 11,000; with the current default, learned-termination options 12,234) and off
    for an env without options (nothing to interrupt or to learn
    inside). ``model.interrupt`` and ``model.intra_option`` hold the resolved bools; a saved
    model keeps them (and whether they follow the env).

    Args:
        policy: Policy class or alias (``"MlpPolicy"``, ``"CnnPolicy"``, ``"MultiInputPolicy"``);
            must be a :class:`~smile_sb3.smdp_dqn.policies.MaskableDQNPolicy`.
        env: Environment (typically ``OptionsWrapper(env, options, gamma)``) or its id.
        learning_rate: Learning rate, constant or a schedule of the remaining progress (1 to 0).
        buffer_size: Replay buffer size (decisions, not primitive steps).
        learning_starts: Decisions collected with uniform (masked) actions before learning.
        batch_size: Minibatch size for each gradient update.
        tau: Polyak coefficient for the target network (1 = hard update).
        gamma: Discount per primitive step; the bootstrap uses ``gamma**option_steps``.
        train_freq: Update every ``train_freq`` decisions, or a tuple like ``(2, "episode")``.
        gradient_steps: Gradient steps after each rollout (-1: as many as decisions collected).
        replay_buffer_class: An SMDP buffer class; ``None`` picks SMDPReplayBuffer or
            SMDPDictReplayBuffer from the observation space.
        replay_buffer_kwargs: Extra buffer arguments (``gamma`` defaults to ``gamma``).
        optimize_memory_usage: SB3's memory-efficient buffer (needs
            ``replay_buffer_kwargs={"handle_timeout_termination": False}``).
        n_steps: Must be 1: n-step returns and options do not mix (ValueError otherwise).
        target_update_interval: Decisions between target network updates.
        exploration_fraction: Fraction of training over which epsilon decays.
        exploration_initial_eps: Initial epsilon.
        exploration_final_eps: Final epsilon.
        max_grad_norm: Gradient clipping norm.
        stats_window_size: Episodes averaged for the rollout statistics.
        tensorboard_log: TensorBoard log folder (None: no TensorBoard).
        policy_kwargs: Extra policy arguments (e.g. ``net_arch``).
        verbose: 0 silent, 1 info, 2 debug.
        seed: Seed for the pseudo-random generators.
        device: Torch device (``"auto"``, ``"cpu"``, ``"cuda"``).
        interrupt: Interrupt running options where the Q-network values another available
            action more (see above). ``None`` (default): on where the env is
            :class:`~smile_sb3.OptionsWrapper` envs with at least one option that it can use
            (observations the network's, no ``VecNormalize(norm_obs=True)``), off otherwise;
            resolved at construction and again by :meth:`set_env`.
        intra_option: Also learn from the primitive steps inside options (see above). ``None``
            (default): on under the same condition (and without ``optimize_memory_usage``),
            resolved once, when the replay buffer is built (its layout depends on it).
        interrupt_margin: The deliberation cost ``eta >= 0`` (Q-value units): interrupt only
            where ``max_a Q(s, a) - Q(s, o) > eta``.
        interrupt_start: When interruption starts: ``"learning_starts"``, ``"target_update"``
            (the first target update after the first gradient step) or a decision count; see
            :attr:`interrupt_start_step`.
        intra_option_values: Learn option values from the primitive steps of consistent
            options (see above). ``None``: :data:`DEFAULT_INTRA_OPTION_VALUES` where
            ``intra_option`` is on, off otherwise.
        exploration_option_prob: Probability that an exploratory draw picks an option where
            primitives and options are both available; ``None``: uniform over actions.
        _init_setup_model: Build the networks now (False when loading).

    Raises:
        ValueError: If ``n_steps != 1``, ``gamma`` is outside ``(0, 1]``, the buffer's
            ``gamma`` differs from ``gamma``, or ``intra_option`` is combined with
            ``optimize_memory_usage``; at :meth:`learn`, if ``interrupt`` or ``intra_option``
            meets an env that cannot support it (no OptionsWrapper, other observations).
        TypeError: If the replay buffer class or the policy class is not an SMDP / maskable
            one, or ``interrupt`` / ``intra_option`` / ``intra_option_values`` is not a bool,
            or ``interrupt_margin`` / ``interrupt_start`` / ``exploration_option_prob`` has the
            wrong type.
        ValueError: ``interrupt_margin < 0``, ``exploration_option_prob`` outside ``[0, 1]``,
            an unknown ``interrupt_start``, or ``intra_option_values=True`` without
            ``intra_option``.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3.smdp_dqn import SMDPDQN
        >>> model = SMDPDQN("MlpPolicy", gym.make("CartPole-v1"), learning_starts=50, seed=0)
        >>> model = model.learn(total_timesteps=200)
        >>> model.interrupt, model.intra_option  # None resolved: CartPole has no options
        (False, False)
        >>> action, _ = model.predict(model.env.reset(), deterministic=True)

        With options: ``SMDPDQN("MlpPolicy", OptionsWrapper(env, options, gamma=0.95))``, and
        ``model.predict(obs, action_masks=env.action_masks())`` at evaluation time.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "CnnPolicy": CnnPolicy,
        "MultiInputPolicy": MultiInputPolicy,
    }
    policy: MaskableDQNPolicy

    def __init__(
        self,
        policy: str | type[MaskableDQNPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 32,
        tau: float = 1.0,
        gamma: float = 0.95,
        train_freq: int | tuple[int, str] = 4,
        gradient_steps: int = 1,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        target_update_interval: int = 10_000,
        exploration_fraction: float = 0.1,
        exploration_initial_eps: float = 1.0,
        exploration_final_eps: float = 0.05,
        max_grad_norm: float = 10,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        interrupt: bool | None = None,
        intra_option: bool | None = None,
        interrupt_margin: float = DEFAULT_INTERRUPT_MARGIN,
        interrupt_start: int | str = DEFAULT_INTERRUPT_START,
        intra_option_values: bool | None = None,
        exploration_option_prob: float | None = DEFAULT_EXPLORATION_OPTION_PROB,
        _init_setup_model: bool = True,
    ) -> None:
        _validate_smdp_args(gamma, n_steps)
        self.interrupt_margin = check_margin(interrupt_margin, "interrupt_margin")
        self.interrupt_start: int | str = _check_interrupt_start(interrupt_start)
        if intra_option_values is not None and not isinstance(
            intra_option_values, (bool, np.bool_)
        ):
            raise TypeError(
                f"intra_option_values must be True, False or None (auto), got "
                f"{intra_option_values!r}"
            )
        if intra_option_values and intra_option is False:
            raise ValueError(
                "intra_option_values=True learns option values from the primitive steps that "
                "intra_option=True records, but intra_option=False was given: pass "
                "intra_option=True (or None) with it, or intra_option_values=False"
            )
        self.intra_option_values: bool | None = (
            None if intra_option_values is None else bool(intra_option_values)
        )
        self.exploration_option_prob = _check_probability(
            exploration_option_prob, "exploration_option_prob"
        )
        for name, flag in (("interrupt", interrupt), ("intra_option", intra_option)):
            if flag is not None and not isinstance(flag, (bool, np.bool_)):
                raise TypeError(f"{name} must be True, False or None (auto), got {flag!r}")
        if intra_option and optimize_memory_usage:
            raise ValueError(
                "intra_option=True cannot be combined with optimize_memory_usage=True (the "
                "memory-efficient buffer reads each next observation from the following row, "
                "which intra-option transitions do not keep); set one of them to False"
            )
        # The resolved flags (None until _setup_model resolves them from the env) and which
        # ones follow the env (None given). A model being loaded keeps the file's flags: files
        # from before the automatic default hold explicit bools and no ``_auto_option_flags``.
        self.interrupt: bool | None = None if interrupt is None else bool(interrupt)
        self.intra_option: bool | None = None if intra_option is None else bool(intra_option)
        self._auto_option_flags = (
            (interrupt is None, intra_option is None) if _init_setup_model else (False, False)
        )
        # The interrupt hook (a CPU copy of q_net) and whether it is installed in self.env.
        self._interrupt_hook: QNetworkInterrupt | None = None
        self._interrupt_installed = False
        # Per env: (StateIndexer, availability table) of the OptionsWrapper (intra_option).
        self._intra_tables: dict[int, tuple[Any, np.ndarray]] = {}
        # Per env: what intra_option_values reads about the options (policies, terminations).
        self._option_tables: dict[int, Any] = {}
        # The env's number of primitive actions (None: not asked yet; 0: no OptionsWrapper).
        self._n_primitive_env: int | None = None
        # Total primitive steps (sum of option_steps), next to SB3's decision count.
        self._primitive_steps = 0
        # Masks of the current observations (self._last_obs); None means "ask the env".
        self._last_action_masks: np.ndarray | None = None
        # Whether the env has `action_masks` (None: not checked for the current env yet).
        self._use_masks: bool | None = None
        self._warned_terminal_mask = False
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage,
            n_steps=n_steps,
            target_update_interval=target_update_interval,
            exploration_fraction=exploration_fraction,
            exploration_initial_eps=exploration_initial_eps,
            exploration_final_eps=exploration_final_eps,
            max_grad_norm=max_grad_norm,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=_init_setup_model,
        )

    def _setup_model(self) -> None:
        if isinstance(self.observation_space, spaces.Tuple):
            raise NotImplementedError(
                f"SB3 takes no {self.observation_space} observations: wrap the env in "
                "smile_sb3.wrappers.OneHotObservation (outside any OptionsWrapper) to give the "
                "networks one-hot state ids"
            )
        if self.replay_buffer_class is None:
            if isinstance(self.observation_space, spaces.Dict):
                self.replay_buffer_class = SMDPDictReplayBuffer
            else:
                self.replay_buffer_class = SMDPReplayBuffer
        if not issubclass(self.replay_buffer_class, (SMDPReplayBuffer, SMDPDictReplayBuffer)):
            raise TypeError(
                f"replay_buffer_class must be SMDPReplayBuffer, SMDPDictReplayBuffer or a "
                f"subclass, got {self.replay_buffer_class.__name__}: other buffers bootstrap "
                "with gamma instead of gamma**option_steps"
            )
        # A copy, so that the caller's dict is left as it was.
        self.replay_buffer_kwargs = {"gamma": self.gamma, **self.replay_buffer_kwargs}
        buffer_gamma = self.replay_buffer_kwargs["gamma"]
        if buffer_gamma != self.gamma:
            raise ValueError(
                f"replay_buffer_kwargs['gamma']={buffer_gamma!r} differs from gamma={self.gamma!r}"
            )
        if not issubclass(self.policy_class, MaskableDQNPolicy):
            raise TypeError(
                f"policy must be a MaskableDQNPolicy (or one of {sorted(self.policy_aliases)}), "
                f"got {self.policy_class.__name__}"
            )
        # Resolve the automatic flags before the buffer is built (intra_option sets its layout).
        if self.interrupt is None:
            self.interrupt = self._option_flag_supported("interrupt")
        if self.intra_option is None:
            self.intra_option = self._option_flag_supported("intra_option")
        if self.intra_option_values is None:
            self.intra_option_values = bool(self.intra_option) and DEFAULT_INTRA_OPTION_VALUES
        if self.intra_option_values and not self.intra_option:
            raise ValueError(
                "intra_option_values=True needs intra_option=True (it learns from the primitive "
                "steps that intra_option records), but intra_option resolved to False for this "
                "env (no OptionsWrapper with options, or optimize_memory_usage=True)"
            )
        if self.intra_option and self.replay_buffer is None:
            # One column: each env adds a variable number of transitions per decision.
            self.replay_buffer = self.replay_buffer_class(
                self.buffer_size,
                self.observation_space,
                self.action_space,
                device=self.device,
                n_envs=1,
                optimize_memory_usage=self.optimize_memory_usage,
                **self.replay_buffer_kwargs,
            )
        super()._setup_model()

    # ------------------------------------------------------------------ masks

    def _masking_enabled(self) -> bool:
        """Whether the current env exposes ``action_masks`` (checked once per env)."""
        if self._use_masks is None:
            self._use_masks = self.env is not None and is_masking_supported(self.env)
        return self._use_masks

    def _env_action_masks(self) -> np.ndarray:
        """Masks of the env's current states, bool array ``(n_envs, n_actions)``."""
        if self.env is None:
            raise ValueError("SMDPDQN needs an env to read action masks from")
        masks = np.asarray(get_action_masks(self.env), dtype=bool)
        return masks.reshape(self.n_envs, int(self.action_space.n))  # type: ignore[attr-defined]

    def _current_action_masks(self) -> np.ndarray:
        if self._last_action_masks is None:
            self._last_action_masks = self._env_action_masks()
        return self._last_action_masks

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        super().set_env(env, force_reset=force_reset)
        self._use_masks = None
        self._last_action_masks = None
        self._interrupt_installed = False
        self._intra_tables = {}
        self._option_tables = {}
        self._n_primitive_env = None
        # An automatic interrupt follows the new env; intra_option stays as the replay buffer
        # was built (its layout depends on it).
        if self._auto_option_flags[0]:
            self.interrupt = self._option_flag_supported("interrupt")

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        result = super()._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        if reset_num_timesteps:
            self._primitive_steps = 0
        # The env may have been reset or replaced: ask it again.
        self._use_masks = None
        self._last_action_masks = None
        self._intra_tables = {}
        self._option_tables = {}
        self._n_primitive_env = None
        if self.interrupt or self.intra_option:
            self._check_option_env()
        if self.intra_option:
            self.env.env_method("set_record_primitives", True)  # type: ignore[union-attr]
        if self.interrupt:
            self._interrupt_installed = False
            if self.interrupt_active:  # an already trained network decides from the start
                self._sync_interrupt()
        return result

    # ------------------------------------------- interruption and intra-option learning

    def _option_env_problem(self, interrupt: bool) -> str | None:
        """Why the env cannot serve the option flags (None: it can), for the messages."""
        env = self.env
        if env is None:
            return "needs an env"
        for method in ("set_interrupt", "set_record_primitives", "indexer", "availability"):
            if not env.has_attr(method):
                return (
                    f"needs smile_sb3.OptionsWrapper envs, but the env has no '{method}': wrap "
                    "each env in OptionsWrapper(env, options, gamma)"
                )
        space = env.get_attr("indexer", indices=[0])[0].space
        if space != self.observation_space:
            return (
                f"needs the OptionsWrapper's observations ({space}) to be the model's "
                f"({self.observation_space}): put observation-changing wrappers below the "
                "OptionsWrapper, not above it"
            )
        vec_normalize = self._vec_normalize_env
        if interrupt and vec_normalize is not None and vec_normalize.norm_obs:
            return (
                "interrupt=True cannot be used with VecNormalize(norm_obs=True): the hook "
                "inside each env sees unnormalized observations; use norm_obs=False"
            )
        return None

    def _option_flag_supported(self, name: str) -> bool:
        """The automatic value of ``interrupt`` / ``intra_option`` for the current env.

        True where the env is OptionsWrapper envs with at least one option that the flag can
        use (observations the network's; for ``interrupt`` no ``VecNormalize(norm_obs=True)``,
        for ``intra_option`` no ``optimize_memory_usage``), False otherwise.
        """
        env = self.env
        if env is None or not env.has_attr("n_primitive"):
            return False
        n_actions = int(self.action_space.n)  # type: ignore[attr-defined]
        if int(env.get_attr("n_primitive", indices=[0])[0]) >= n_actions:
            return False  # no options: nothing to interrupt or to learn inside
        if name == "intra_option" and self.optimize_memory_usage:
            return False
        return self._option_env_problem(interrupt=name == "interrupt") is None

    def _check_option_env(self) -> None:
        """Raise ValueError unless the env is OptionsWrapper envs that the flags can use."""
        flags = " and ".join(
            f"{name}=True" for name in ("interrupt", "intra_option") if getattr(self, name)
        )
        problem = self._option_env_problem(interrupt=bool(self.interrupt))
        if problem is not None:
            if self._auto_option_flags[1] and self.intra_option:
                problem += (
                    " (intra_option=None was resolved to True on the env the model was built "
                    "with; pass intra_option=False for an env without options)"
                )
            raise ValueError(problem if problem.startswith("interrupt=") else f"{flags} {problem}")

    def interrupt_hook(self, n_primitive: int | None = None) -> QNetworkInterrupt:
        """A new interrupt hook with a CPU copy of the current online Q-network.

        For an env the model did not train on, e.g. an evaluation env:
        ``eval_env.set_interrupt(model.interrupt_hook())`` (the copy is not updated later).

        Args:
            n_primitive: the number of primitive actions; default: the model env's
                ``n_primitive``.

        Returns:
            A :class:`~smile_sb3.smdp_dqn.interruption.QNetworkInterrupt`.

        Raises:
            ValueError: ``n_primitive`` is not given and the model has no OptionsWrapper env.
        """
        if n_primitive is None:
            if self.env is None or not self.env.has_attr("n_primitive"):
                raise ValueError(
                    "interrupt_hook() needs n_primitive= when the model has no OptionsWrapper "
                    "env (model.set_env(...) or interrupt_hook(n_primitive=N))"
                )
            n_primitive = int(self.env.get_attr("n_primitive", indices=[0])[0])
        return QNetworkInterrupt(self.q_net, n_primitive, margin=self.interrupt_margin)

    @property
    def interrupt_start_step(self) -> int:
        """The decision count (``num_timesteps``) from which the network interrupts options.

        ``interrupt_start="learning_starts"``: ``learning_starts`` (the first gradient step
        comes after it); ``"target_update"``: the first target-network update after the first
        gradient step, ``target_update_interval * (learning_starts // target_update_interval
        + 1)``; an int: that decision count.
        """
        start = self.interrupt_start
        if start == "learning_starts":
            return int(self.learning_starts)
        if start == "target_update":
            interval = max(int(self.target_update_interval), 1)
            return interval * (int(self.learning_starts) // interval + 1)
        return int(start)

    @property
    def interrupt_active(self) -> bool:
        """Whether the network interrupts options now: ``interrupt`` is on, it has had a
        gradient step and ``num_timesteps >= interrupt_start_step``."""
        return (
            bool(self.interrupt)
            and self._n_updates > 0
            and self.num_timesteps >= self.interrupt_start_step
        )

    def _sync_interrupt(self) -> None:
        """Install the interrupt hooks in the envs, or push the current weights to them."""
        env = self.env
        if env is None:
            return
        if self._interrupt_hook is None:
            self._interrupt_hook = self.interrupt_hook()
        else:
            self._interrupt_hook.load_weights(self.q_net)
        base = env
        while isinstance(base, VecEnvWrapper):
            base = base.venv
        if isinstance(base, DummyVecEnv):
            # Same process: one hook per env (each bound to its wrapper), one shared network.
            if not self._interrupt_installed:
                for i in range(env.num_envs):
                    hook = QNetworkInterrupt(
                        self._interrupt_hook.q_net,
                        self._interrupt_hook.n_primitive,
                        copy=False,
                        margin=self.interrupt_margin,
                    )
                    env.env_method("set_interrupt", hook, indices=[i])
        else:
            # Other processes: each worker unpickles (and binds) its own copy; once it has the
            # network, only the weights travel.
            self._interrupt_hook.send_network = not self._interrupt_installed
            env.env_method("set_interrupt", self._interrupt_hook)
        self._interrupt_installed = True

    def _intra_state(self, env_index: int, state: int) -> tuple[Any, np.ndarray]:
        """Observation and action mask of state id ``state`` of env ``env_index``."""
        cached = self._intra_tables.get(env_index)
        if cached is None or state >= cached[1].shape[0]:
            env = self.env
            assert env is not None
            indexer = env.get_attr("indexer", indices=[env_index])[0]
            table = np.asarray(
                env.env_method("availability", indexer.n_states, indices=[env_index])[0],
                dtype=bool,
            )
            cached = self._intra_tables[env_index] = (indexer, table)
        return cached[0].observation(state), cached[1][state]

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: ActionNoise | None = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        if not self._masking_enabled():
            return super()._sample_action(learning_starts, action_noise, n_envs)
        masks = self._current_action_masks()
        if self.num_timesteps < learning_starts:
            # Warm-up: uniform over the available actions.
            action = self._sample_available(as_mask_array(masks, masks.shape[-1]))
        else:
            if self._last_obs is None:
                raise ValueError("self._last_obs was not set")
            action, _ = self.predict(self._last_obs, deterministic=False, action_masks=masks)
        return action, action

    def _sample_available(self, masks: np.ndarray) -> np.ndarray:
        """One exploratory draw per row of ``masks``: uniform among its True entries, or, with
        ``exploration_option_prob=p`` where both primitives and options are available, an
        option with probability ``p`` (uniform among the available ones), else a primitive."""
        p = self.exploration_option_prob
        n_prim = self._env_n_primitive() if p is not None else 0
        space = self.action_space
        if p is None or n_prim <= 0 or n_prim >= masks.shape[-1]:
            return np.array([space.sample(mask=row.astype(np.int8)) for row in masks])
        draws = []
        for row in masks:
            row = row.astype(np.int8)
            prim, opt = row[:n_prim].any(), row[n_prim:].any()
            if prim and opt:
                group = row.copy()
                if space.np_random.random() < p:
                    group[:n_prim] = 0
                else:
                    group[n_prim:] = 0
                row = group
            draws.append(space.sample(mask=row))
        return np.array(draws)

    def _env_n_primitive(self) -> int:
        """The env's ``n_primitive`` (0 for an env that is not OptionsWrapper envs)."""
        if self._n_primitive_env is None:
            env = self.env
            if env is None or not env.has_attr("n_primitive"):
                self._n_primitive_env = 0
            else:
                self._n_primitive_env = int(env.get_attr("n_primitive", indices=[0])[0])
        return self._n_primitive_env

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        self._primitive_steps += sum(int(info.get(OPTION_STEPS_INFO_KEY, 1)) for info in infos)
        self.logger.record("rollout/primitive_steps", self._primitive_steps)
        if self._masking_enabled():
            # After an auto-reset these are the masks of the reset states (see class docstring).
            current = self._env_action_masks()
            for i, info in enumerate(infos):
                if ENV_ACTION_MASK_INFO_KEY in info:
                    info[NEXT_ACTION_MASK_INFO_KEY] = np.asarray(
                        info[ENV_ACTION_MASK_INFO_KEY], dtype=bool
                    )
                elif not dones[i]:
                    info[NEXT_ACTION_MASK_INFO_KEY] = current[i].copy()
                elif info.get("TimeLimit.truncated", False) and not self._warned_terminal_mask:
                    self._warned_terminal_mask = True
                    warnings.warn(
                        "An episode was truncated and the env did not report the terminal "
                        f"state's mask in info['{ENV_ACTION_MASK_INFO_KEY}'] (the VecEnv has "
                        "already reset it): the bootstrap max of such transitions is over all "
                        "actions. Warned once.",
                        stacklevel=2,
                    )
            self._last_action_masks = current
        if self.intra_option:
            self._store_with_primitives(replay_buffer, buffer_action, new_obs, reward, dones, infos)
        else:
            super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)

    def _store_with_primitives(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """SB3's ``_store_transition`` into the one-column buffer of ``intra_option=True``: per
        env, the one-step transitions of the primitive steps inside an option, then the
        decision's SMDP transition."""
        if self._vec_normalize_env is not None:
            new_obs_ = self._vec_normalize_env.get_original_obs()
            reward_ = self._vec_normalize_env.get_original_reward()
        else:
            self._last_original_obs, new_obs_, reward_ = self._last_obs, new_obs, reward
        next_obs = deepcopy(new_obs_)
        for i, done in enumerate(dones):  # as SB3: the terminal observation of finished envs
            terminal = infos[i].get("terminal_observation")
            if done and terminal is not None:
                if self._vec_normalize_env is not None:
                    terminal = self._vec_normalize_env.unnormalize_obs(terminal)
                if isinstance(next_obs, dict):
                    for key in next_obs.keys():
                        next_obs[key][i] = terminal[key]
                else:
                    next_obs[i] = terminal
        obs = self._last_original_obs
        assert obs is not None
        actions = np.asarray(buffer_action).reshape(len(infos), -1)
        for i, info in enumerate(infos):
            obs_i, next_i = _row(obs, i), _row(next_obs, i)
            if int(info.get("option", -1)) >= 0:
                self._add_primitive_steps(replay_buffer, i, info, obs_i, next_i, bool(dones[i]))
            replay_buffer.add(
                obs_i,  # type: ignore[arg-type]
                next_i,  # type: ignore[arg-type]
                actions[i : i + 1],
                np.asarray(reward_)[i : i + 1],
                np.asarray(dones)[i : i + 1],
                [info],
            )
        self._last_obs = new_obs  # type: ignore[assignment]
        if self._vec_normalize_env is not None:
            self._last_original_obs = new_obs_  # type: ignore[assignment]

    def _add_primitive_steps(
        self,
        replay_buffer: ReplayBuffer,
        env_index: int,
        info: dict[str, Any],
        obs: np.ndarray | dict[str, np.ndarray],
        next_obs: np.ndarray | dict[str, np.ndarray],
        done: bool,
    ) -> None:
        """One-step transitions (discount gamma) of the primitive steps of an option decision."""
        steps = info.get("primitive_transitions")
        if steps is None:
            raise ValueError(
                "intra_option=True needs info['primitive_transitions'] on every option "
                "decision: use smile_sb3.OptionsWrapper (SMDPDQN switches record_primitives on)"
            )
        last = len(steps) - 1
        prev_obs = obs
        tables = self._intra_option_tables(env_index) if self.intra_option_values else None
        for t, step in enumerate(steps):
            if t < last:
                next_single, next_mask = self._intra_state(env_index, int(step.next_state))
                step_next = _as_row(next_single, prev_obs)
                step_info: dict[str, Any] = {NEXT_ACTION_MASK_INFO_KEY: next_mask}
                step_done = bool(step.terminated)
            else:  # the step that ended the decision: the decision's next state and mask
                step_next = next_obs
                step_info = {
                    key: info[key]
                    for key in (NEXT_ACTION_MASK_INFO_KEY, "TimeLimit.truncated")
                    if key in info
                }
                step_done = done
            reward_t = np.array([float(step.reward)], dtype=np.float32)
            done_t = np.array([step_done])
            replay_buffer.add(
                prev_obs,  # type: ignore[arg-type]
                step_next,  # type: ignore[arg-type]
                np.array([[int(step.action)]]),
                reward_t,
                done_t,
                [step_info],
            )
            if tables is not None:
                for j, option_info in self._consistent_options(tables, step, step_info):
                    replay_buffer.add(
                        prev_obs,  # type: ignore[arg-type]
                        step_next,  # type: ignore[arg-type]
                        np.array([[tables.n_prim + j]]),
                        reward_t,
                        done_t,
                        [option_info],
                    )
            prev_obs = step_next

    def _intra_option_tables(self, env_index: int) -> Any:
        """The options of env ``env_index`` as the tabular learner reads them (cached)."""
        tables = self._option_tables.get(env_index)
        if tables is None:
            from smile_sb3.tabular import _OptionTables  # the tabular learner's own rule

            env = self.env
            assert env is not None
            options = env.get_attr("options", indices=[env_index])[0]
            n_prim = int(env.get_attr("n_primitive", indices=[env_index])[0])
            tables = self._option_tables[env_index] = _OptionTables(options, n_prim)
        return tables

    def _consistent_options(
        self, tables: Any, step: Any, step_info: dict[str, Any]
    ) -> list[tuple[int, dict[str, Any]]]:
        """Intra-option transitions of one primitive step ``(s, a, r, s')`` (section 7).

        For every option ``j`` that can start in ``s`` and whose policy, resolved from scratch at
        ``s`` through the options it calls, takes ``a`` there: the transition ``(s, o_j, r,
        s')`` with ``discount gamma`` and the bootstrap ``U(s', o_j)``: ``Q(s', o_j)`` where
        ``o_j`` goes on in ``s'`` (the next mask is ``o_j`` alone, so the target's masked max
        is ``Q_target(s', o_j)``), ``max_a Q(s', a)`` where it terminates or cannot go on (the
        step's own next mask). Returns ``(j, info)`` pairs in option order.
        """
        s, a, s2 = int(step.state), int(step.action), int(step.next_state)
        matching = tables.match(s)[a]
        if not matching:
            return []
        stops = tables.stops(s2)
        n_actions = int(self.action_space.n)  # type: ignore[attr-defined]
        out = []
        for j in matching:
            option_info = dict(step_info)
            if not stops[j]:
                only = np.zeros(n_actions, dtype=bool)
                only[tables.n_prim + j] = True
                option_info[NEXT_ACTION_MASK_INFO_KEY] = only
            out.append((int(j), option_info))
        return out

    # ------------------------------------------------------------- learning

    def _compute_target_q_values(self, replay_data: AnySamples) -> th.Tensor:
        """TD target ``r + (1 - done) * gamma**k * max_{a' available} Q_target(s', a')``.

        Args:
            replay_data: A batch from the replay buffer; ``next_action_masks`` (if it has
                them) restrict the max, ``discounts`` (if not None) replace ``gamma``.

        Returns:
            Tensor of shape ``(batch, 1)``.
        """
        discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
        next_masks: th.Tensor | None = getattr(replay_data, "next_action_masks", None)
        with th.no_grad():
            next_q_values = self.q_net_target(replay_data.next_observations)
            if next_masks is not None:
                next_q_values = apply_action_mask(next_q_values, next_masks)
            next_q_values, _ = next_q_values.max(dim=1)
            next_q_values = next_q_values.reshape(-1, 1)
            return replay_data.rewards + (1 - replay_data.dones) * discounts * next_q_values

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        # DQN.train, with the target from _compute_target_q_values (masked max); then the
        # interrupt hooks get the new weights.
        self._train_steps(gradient_steps, batch_size)
        if self.interrupt_active:
            self._sync_interrupt()

    def _train_steps(self, gradient_steps: int, batch_size: int) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)

        losses = []
        for _ in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            target_q_values = self._compute_target_q_values(replay_data)

            current_q_values = self.q_net(replay_data.observations)
            current_q_values = th.gather(current_q_values, dim=1, index=replay_data.actions.long())

            loss = F.smooth_l1_loss(current_q_values, target_q_values)
            losses.append(loss.item())

            self.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()

        self._n_updates += gradient_steps

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Epsilon-greedy action, restricted to available actions when masks are given.

        Args:
            observation: Observation, single or batched (VecEnv).
            state: Unused (recurrent policies); returned unchanged.
            episode_start: Unused (recurrent policies).
            deterministic: Greedy only (no epsilon exploration).
            action_masks: Optional bool mask, ``(n_actions,)`` or ``(n_envs, n_actions)``;
                exploration then samples uniformly among available actions and the greedy
                choice is the masked argmax. Without it, exactly ``DQN.predict``.

        Returns:
            The action(s) and ``state``.

        Raises:
            ValueError: If the mask shape is wrong or a mask has no available action.
        """
        if action_masks is None:
            return super().predict(observation, state, episode_start, deterministic)
        masks = as_mask_array(action_masks, int(self.action_space.n))  # type: ignore[attr-defined]
        # Same global RNG as DQN.predict (seeded by SB3 from the model's seed).
        if not deterministic and np.random.rand() < self.exploration_rate:  # noqa: NPY002
            if self.policy.is_vectorized_observation(observation):
                if isinstance(observation, dict):
                    n_batch = observation[next(iter(observation.keys()))].shape[0]
                else:
                    n_batch = observation.shape[0]
                if masks.shape[0] == 1:
                    masks = np.repeat(masks, n_batch, axis=0)
                if masks.shape[0] != n_batch:
                    raise ValueError(
                        f"got {masks.shape[0]} action masks for a batch of {n_batch} observations"
                    )
                return self._sample_available(masks), state
            return np.array(self._sample_available(masks[:1])[0]), state
        return self.policy.predict(
            observation, state, episode_start, deterministic, action_masks=masks
        )

    def learn(
        self: SelfSMDPDQN,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "SMDPDQN",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfSMDPDQN:
        """Train for ``total_timesteps`` decisions (one option execution counts as one).

        Logs ``rollout/primitive_steps`` (the sum of ``option_steps``) next to SB3's decision
        count ``time/total_timesteps``.
        """
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    @property
    def primitive_steps(self) -> int:
        """Primitive steps taken while learning (sum of ``info["option_steps"]``)."""
        return self._primitive_steps

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_last_action_masks",
            "_use_masks",
            "_warned_terminal_mask",
            "_interrupt_hook",
            "_interrupt_installed",
            "_intra_tables",
            "_option_tables",
            "_n_primitive_env",
        ]


def _check_interrupt_start(value: Any) -> int | str:
    """``interrupt_start``: one of :data:`INTERRUPT_STARTS` or an int >= 0 (a decision count)."""
    if isinstance(value, str):
        if value not in INTERRUPT_STARTS:
            raise ValueError(
                f"interrupt_start must be one of {list(INTERRUPT_STARTS)} or a decision count "
                f"(int >= 0), got {value!r}"
            )
        return value
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(
            f"interrupt_start must be one of {list(INTERRUPT_STARTS)} or an int >= 0, got {value!r}"
        )
    if int(value) < 0:
        raise ValueError(f"interrupt_start must be >= 0 (a decision count), got {value!r}")
    return int(value)


def _check_probability(value: Any, name: str) -> float | None:
    """``None`` or a float in ``[0, 1]``; TypeError / ValueError naming ``name`` otherwise."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a probability in [0, 1] or None, got {value!r}")
    p = float(value)
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1] (or be None), got {value!r}")
    return p


def _row(obs: np.ndarray | dict[str, np.ndarray], i: int) -> np.ndarray | dict[str, np.ndarray]:
    """Env ``i``'s observation of a VecEnv batch, as a batch of one."""
    if isinstance(obs, dict):
        return {key: value[i : i + 1] for key, value in obs.items()}
    return obs[i : i + 1]


def _as_row(
    single: Any, like: np.ndarray | dict[str, np.ndarray]
) -> np.ndarray | dict[str, np.ndarray]:
    """One observation as a batch of one with the dtypes and shapes of ``like``."""
    if isinstance(like, dict):
        return {
            key: np.asarray(single[key], dtype=value.dtype).reshape(value.shape)
            for key, value in like.items()
        }
    return np.asarray(single, dtype=like.dtype).reshape(like.shape)
