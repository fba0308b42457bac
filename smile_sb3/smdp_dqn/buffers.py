"""Replay buffers for semi-Markov (option-level) transitions.

A transition produced by :class:`smile_sb3.wrappers.OptionsWrapper` spans ``k >= 1`` primitive
steps: its reward is already the discounted sum ``sum_{i<k} gamma^i r_i`` and its bootstrap term
must be discounted by ``gamma^k`` (SMILe, Eq. 3). The buffers below store ``k`` (read from
``info["option_steps"]``) and the action mask of the next state, and return
``discounts = gamma^k`` in SB3's per-sample ``discounts`` field, which ``DQN.train`` already reads.

Next-state action masks are looked up, per environment, in this order:

1. the ``next_action_masks`` argument of :meth:`SMDPReplayBuffer.add`, if given;
2. ``info["next_action_mask"]`` (bool, shape ``(n_actions,)``), which
   :class:`smile_sb3.smdp_dqn.SMDPDQN` writes before SB3's ``_store_transition`` calls ``add``;
3. otherwise every action is marked available (the target max is then DQN's plain max).

See :class:`smile_sb3.smdp_dqn.SMDPDQN` for how the mask is obtained across a VecEnv auto-reset.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Generic, NamedTuple, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import TensorDict
from stable_baselines3.common.vec_env import VecNormalize

__all__ = [
    "NEXT_ACTION_MASK_INFO_KEY",
    "OPTION_DISCOUNT_INFO_KEY",
    "OPTION_STEPS_INFO_KEY",
    "SMDPDictReplayBuffer",
    "SMDPDictReplayBufferSamples",
    "SMDPReplayBuffer",
    "SMDPReplayBufferSamples",
]

OPTION_STEPS_INFO_KEY = "option_steps"
"""``info`` key holding ``k``, the number of primitive steps of the decision (default 1)."""
OPTION_DISCOUNT_INFO_KEY = "option_discount"
"""``info`` key holding ``gamma^k`` as computed by the environment wrapper (checked if present)."""
NEXT_ACTION_MASK_INFO_KEY = "next_action_mask"
"""``info`` key the buffer reads the next state's boolean action mask from."""


def option_steps_of(
    infos: list[dict[str, Any]], gamma: float, *, learner: str, missing: str | None = None
) -> np.ndarray:
    """``k = info["option_steps"]`` of each env's transition, checked, as an int64 array.

    Each ``k`` must be an integer >= 1; where an info also has ``"option_discount"`` it must
    equal ``gamma ** k`` (the wrapper and the learner use the same gamma). A missing ``k`` is 1
    (a primitive step) unless ``missing`` is given: then it is an error whose message ends with
    ``missing`` (what to do). ``learner`` names the learner in the messages.

    Example:
        >>> option_steps_of([{"option_steps": 3}, {}], 0.9, learner="DQN").tolist()
        [3, 1]
        >>> option_steps_of([{"option_steps": 2, "option_discount": 0.5}], 0.9, learner="DQN")
        ... # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: info['option_discount']=0.5 is not gamma**option_steps=0.81... (DQN ...
    """
    steps = np.ones(len(infos), dtype=np.int64)
    for i, info in enumerate(infos):
        k = info.get(OPTION_STEPS_INFO_KEY)
        if k is None and missing is None:
            k = 1  # a primitive step; an "option_discount" is still checked against gamma**1
        elif k is None:
            raise ValueError(
                f"{learner} needs info['{OPTION_STEPS_INFO_KEY}'] (the primitive steps of the "
                f"decision) on every step; env {i} returned an info with the keys "
                f"{sorted(info)}: {missing}"
            )
        if (
            isinstance(k, (bool, np.bool_))
            or not isinstance(k, (int, np.integer, float, np.floating))
            or not float(k).is_integer()
            or k < 1
        ):
            raise ValueError(
                f"info['{OPTION_STEPS_INFO_KEY}'] must be an integer >= 1, got {k!r} (env {i})"
            )
        steps[i] = int(k)
        discount = info.get(OPTION_DISCOUNT_INFO_KEY)
        if discount is not None and not math.isclose(
            float(discount), gamma ** int(k), rel_tol=1e-6, abs_tol=1e-12
        ):
            raise ValueError(
                f"info['{OPTION_DISCOUNT_INFO_KEY}']={float(discount)!r} is not "
                f"gamma**option_steps={gamma ** int(k)!r} ({learner} gamma={gamma}, "
                f"option_steps={int(k)}, env {i}): give the options wrapper and the learner "
                "the same gamma"
            )
    return steps


class SMDPReplayBufferSamples(NamedTuple):
    """A batch of option-level transitions (the fields of SB3's ``ReplayBufferSamples`` first).

    Shapes: ``observations`` / ``next_observations`` ``(batch, *obs_shape)``, ``actions``,
    ``dones``, ``rewards``, ``discounts`` and ``option_steps`` ``(batch, 1)``,
    ``next_action_masks`` ``(batch, n_actions)`` of dtype bool.

    Example:
        >>> import numpy as np
        >>> from gymnasium import spaces
        >>> buf = SMDPReplayBuffer(4, spaces.Discrete(2), spaces.Discrete(3), "cpu", gamma=0.5)
        >>> buf.add(np.array([0]), np.array([1]), np.array([2]), np.array([1.0]),
        ...         np.array([False]), [{"option_steps": 2, "next_action_mask": [1, 1, 0]}])
        >>> batch = buf.sample(1)
        >>> batch.option_steps.tolist(), batch.discounts.tolist(), batch.next_action_masks.tolist()
        ([[2]], [[0.25]], [[True, True, False]])
    """

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor
    option_steps: th.Tensor
    next_action_masks: th.Tensor


class SMDPDictReplayBufferSamples(NamedTuple):
    """Dict-observation twin of :class:`SMDPReplayBufferSamples`.

    ``observations`` and ``next_observations`` are dicts of tensors ``(batch, *key_shape)``;
    the other fields are as in :class:`SMDPReplayBufferSamples`.

    Example:
        >>> import numpy as np
        >>> from gymnasium import spaces
        >>> obs_space = spaces.Dict({"pos": spaces.Box(0.0, 1.0, (2,))})
        >>> buf = SMDPDictReplayBuffer(4, obs_space, spaces.Discrete(3), "cpu", gamma=0.5)
        >>> obs = {"pos": np.array([[0.0, 1.0]])}
        >>> buf.add(obs, obs, np.array([0]), np.array([0.0]), np.array([False]),
        ...         [{"option_steps": 1}])
        >>> batch = buf.sample(1)
        >>> batch.observations["pos"].tolist(), batch.discounts.tolist()
        ([[0.0, 1.0]], [[0.5]])
    """

    observations: TensorDict
    actions: th.Tensor
    next_observations: TensorDict
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor
    option_steps: th.Tensor
    next_action_masks: th.Tensor


def _validate_smdp_args(gamma: float, n_steps: int) -> None:
    if n_steps != 1:
        raise ValueError(
            f"n_steps must be 1 for SMDP replay buffers, got n_steps={n_steps}: n-step returns "
            "and options do not mix (an option transition already spans option_steps primitive "
            "steps and is discounted by gamma**option_steps). Use options for temporal "
            "abstraction instead of n-step returns."
        )
    if not 0.0 < gamma <= 1.0:
        raise ValueError(f"gamma must be in (0, 1], got gamma={gamma!r}")


_Samples = TypeVar("_Samples", SMDPReplayBufferSamples, SMDPDictReplayBufferSamples)


class _SMDPStorageMixin(Generic[_Samples]):
    """What the two SMDP buffers share: the constructor, ``add`` and ``sample``, and the storage
    of ``k`` and next-state masks (put before SB3's buffer class in the bases)."""

    # Provided by SB3's ReplayBuffer.
    buffer_size: int
    n_envs: int
    pos: int
    action_space: spaces.Space
    device: th.device
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    timeouts: np.ndarray

    if TYPE_CHECKING:

        def to_torch(self, array: np.ndarray, copy: bool = True) -> th.Tensor: ...

        @staticmethod
        def _normalize_reward(
            reward: np.ndarray, env: VecNormalize | None = None
        ) -> np.ndarray: ...

    gamma: float
    n_actions: int
    option_steps: np.ndarray
    next_action_masks: np.ndarray

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        gamma: float = 0.99,
        n_steps: int = 1,
    ) -> None:
        _validate_smdp_args(gamma, n_steps)
        self._check_memory_option(optimize_memory_usage)
        super().__init__(  # type: ignore[call-arg]
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self._init_smdp_storage(gamma)

    def _check_memory_option(self, optimize_memory_usage: bool) -> None:
        """Reject an ``optimize_memory_usage`` the buffer cannot honour (before SB3's init)."""

    def add(
        self,
        obs: Any,
        next_obs: Any,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
        next_action_masks: np.ndarray | None = None,
    ) -> None:
        """Add one decision per env; ``next_action_masks`` is ``(n_envs, n_actions)`` bool."""
        self._store_smdp(infos, next_action_masks)
        super().add(obs, next_obs, action, reward, done, infos)  # type: ignore[misc]

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> _Samples:
        """Sample ``batch_size`` transitions (see :class:`SMDPReplayBufferSamples` and
        :class:`SMDPDictReplayBufferSamples`)."""
        return super().sample(batch_size, env=env)  # type: ignore[misc, no-any-return]

    def _init_smdp_storage(self, gamma: float) -> None:
        if not isinstance(self.action_space, spaces.Discrete):
            raise TypeError(
                f"SMDP replay buffers need a Discrete action space (primitives + options), "
                f"got {self.action_space}"
            )
        self.gamma = float(gamma)
        self.n_actions = int(self.action_space.n)
        self.option_steps = np.ones((self.buffer_size, self.n_envs), dtype=np.int64)
        self.next_action_masks = np.ones(
            (self.buffer_size, self.n_envs, self.n_actions), dtype=bool
        )

    def _store_smdp(
        self, infos: list[dict[str, Any]], next_action_masks: np.ndarray | None
    ) -> None:
        """Write ``k`` and the next-state masks at ``self.pos`` (call before the base ``add``)."""
        if len(infos) != self.n_envs:
            raise ValueError(f"expected {self.n_envs} infos (one per env), got {len(infos)}")
        steps = option_steps_of(infos, self.gamma, learner="the buffer")
        self.option_steps[self.pos] = steps

        if next_action_masks is not None:
            masks = np.asarray(next_action_masks, dtype=bool).reshape(self.n_envs, self.n_actions)
        else:
            masks = np.ones((self.n_envs, self.n_actions), dtype=bool)
            for i, info in enumerate(infos):
                mask = info.get(NEXT_ACTION_MASK_INFO_KEY)
                if mask is not None:
                    mask_arr = np.asarray(mask, dtype=bool)
                    if mask_arr.shape != (self.n_actions,):
                        raise ValueError(
                            f"info['{NEXT_ACTION_MASK_INFO_KEY}'] must have shape "
                            f"({self.n_actions},), got {mask_arr.shape} (env {i})"
                        )
                    masks[i] = mask_arr
        self.next_action_masks[self.pos] = masks

    def _smdp_fields(
        self, batch_inds: np.ndarray, env_indices: np.ndarray
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Return ``(discounts, option_steps, next_action_masks)`` tensors for a batch."""
        steps = self.option_steps[batch_inds, env_indices].reshape(-1, 1)
        # Computed in float64, then cast once: gamma**k is as exact as float32 allows.
        discounts = (self.gamma ** steps.astype(np.float64)).astype(np.float32)
        masks = self.next_action_masks[batch_inds, env_indices]
        return (
            th.as_tensor(discounts, device=self.device),
            th.as_tensor(steps, device=self.device),
            th.as_tensor(masks, device=self.device),
        )

    def _sample_fields(
        self, batch_inds: np.ndarray, env_indices: np.ndarray, env: VecNormalize | None
    ) -> dict[str, th.Tensor]:
        """The fields of a batch other than the observations, as ``_get_samples`` returns them."""
        dones = self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])
        discounts, steps, masks = self._smdp_fields(batch_inds, env_indices)
        rewards = self.rewards[batch_inds, env_indices].reshape(-1, 1)
        return {
            "actions": self.to_torch(self.actions[batch_inds, env_indices, :]),
            "dones": self.to_torch(dones.reshape(-1, 1)),
            "rewards": self.to_torch(self._normalize_reward(rewards, env)),
            "discounts": discounts,
            "option_steps": steps,
            "next_action_masks": masks,
        }


# sample() narrows the return type of SB3's (hence the ignore)
class SMDPReplayBuffer(_SMDPStorageMixin[SMDPReplayBufferSamples], ReplayBuffer):  # type: ignore[misc]
    """SB3 ``ReplayBuffer`` for option-level (SMDP) transitions.

    Stores ``k = info["option_steps"]`` (1 when missing, i.e. a primitive step) for every
    transition and samples ``discounts = gamma**k``, so ``DQN.train`` bootstraps with
    ``gamma**k`` instead of ``gamma``. Truncation is handled as in SB3: with
    ``handle_timeout_termination=True`` a transition whose info has ``TimeLimit.truncated``
    (set by SB3's VecEnvs) is sampled with ``dones = 0`` and therefore bootstraps. It also stores
    the boolean action mask of the next state (see the module docstring) and returns it as
    ``next_action_masks`` for a masked target max.

    Args:
        buffer_size: Maximum number of transitions stored (over all envs).
        observation_space: Observation space.
        action_space: Action space; must be ``Discrete`` (primitives + options).
        device: PyTorch device for the sampled tensors.
        n_envs: Number of parallel environments.
        optimize_memory_usage: SB3's memory-efficient variant (not with timeout handling).
        handle_timeout_termination: Bootstrap through truncations (``TimeLimit.truncated``).
        gamma: Discount factor per primitive step; must equal the wrapper's ``gamma``.
        n_steps: Accepted only so that ``n_steps > 1`` fails loudly; must be 1.

    Raises:
        ValueError: If ``n_steps != 1`` or ``gamma`` is not in ``(0, 1]``.
        TypeError: If the action space is not ``Discrete``.

    Example:
        >>> import numpy as np
        >>> from gymnasium import spaces
        >>> buf = SMDPReplayBuffer(10, spaces.Discrete(4), spaces.Discrete(3), gamma=0.9)
        >>> buf.add(np.array([0]), np.array([3]), np.array([2]), np.array([1.0]),
        ...         np.array([False]), [{"option_steps": 3}])
        >>> round(float(buf.sample(1).discounts), 6)
        0.729
    """

    def _get_samples(  # type: ignore[override]
        self, batch_inds: np.ndarray, env: VecNormalize | None = None
    ) -> SMDPReplayBufferSamples:
        # Same as ReplayBuffer._get_samples, plus the SMDP fields at the same (index, env) pairs.
        # SB3's buffers draw from the global NumPy RNG, which SB3 seeds from the model's seed.
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))  # noqa: NPY002
        if self.optimize_memory_usage:
            next_obs = self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :]
        else:
            next_obs = self.next_observations[batch_inds, env_indices, :]
        return SMDPReplayBufferSamples(
            observations=self.to_torch(
                self._normalize_obs(self.observations[batch_inds, env_indices, :], env)  # type: ignore[arg-type]
            ),
            next_observations=self.to_torch(self._normalize_obs(next_obs, env)),  # type: ignore[arg-type]
            **self._sample_fields(batch_inds, env_indices, env),
        )


# sample() narrows the return type of SB3's (hence the ignore)
class SMDPDictReplayBuffer(_SMDPStorageMixin[SMDPDictReplayBufferSamples], DictReplayBuffer):  # type: ignore[misc]
    """Dict-observation twin of :class:`SMDPReplayBuffer` (subclass of ``DictReplayBuffer``).

    Args:
        buffer_size: Maximum number of transitions stored (over all envs).
        observation_space: Dict observation space.
        action_space: Action space; must be ``Discrete`` (primitives + options).
        device: PyTorch device for the sampled tensors.
        n_envs: Number of parallel environments.
        optimize_memory_usage: Not supported by SB3's ``DictReplayBuffer``; must be False.
        handle_timeout_termination: Bootstrap through truncations (``TimeLimit.truncated``).
        gamma: Discount factor per primitive step; must equal the wrapper's ``gamma``.
        n_steps: Accepted only so that ``n_steps > 1`` fails loudly; must be 1.

    Raises:
        ValueError: If ``n_steps != 1``, ``gamma`` is not in ``(0, 1]`` or
            ``optimize_memory_usage`` is True.
        TypeError: If the action space is not ``Discrete``.

    Example:
        >>> import numpy as np
        >>> from gymnasium import spaces
        >>> obs_space = spaces.Dict({"pos": spaces.Box(0.0, 1.0, (2,)), "key": spaces.Discrete(2)})
        >>> buf = SMDPDictReplayBuffer(10, obs_space, spaces.Discrete(3), gamma=0.9)
        >>> obs = {"pos": np.array([[0.5, 0.5]]), "key": np.array([1])}
        >>> buf.add(obs, obs, np.array([2]), np.array([1.0]), np.array([False]),
        ...         [{"option_steps": 2}], next_action_masks=np.array([[True, False, True]]))
        >>> batch = buf.sample(1)
        >>> round(float(batch.discounts), 6), batch.next_action_masks.tolist()
        (0.81, [[True, False, True]])
    """

    def _check_memory_option(self, optimize_memory_usage: bool) -> None:
        if optimize_memory_usage:
            raise ValueError(
                "optimize_memory_usage=True is not supported with Dict observations "
                "(SB3's DictReplayBuffer does not implement it)"
            )

    def _get_samples(  # type: ignore[override]
        self, batch_inds: np.ndarray, env: VecNormalize | None = None
    ) -> SMDPDictReplayBufferSamples:
        # Same as DictReplayBuffer._get_samples, plus the SMDP fields.
        # SB3's buffers draw from the global NumPy RNG, which SB3 seeds from the model's seed.
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))  # noqa: NPY002
        obs_ = self._normalize_obs(
            {key: obs[batch_inds, env_indices, :] for key, obs in self.observations.items()}, env
        )
        next_obs_ = self._normalize_obs(
            {key: obs[batch_inds, env_indices, :] for key, obs in self.next_observations.items()},
            env,
        )
        if not isinstance(obs_, dict) or not isinstance(next_obs_, dict):
            raise TypeError("Dict observations expected from the observation normalizer")
        return SMDPDictReplayBufferSamples(
            observations={key: self.to_torch(obs) for key, obs in obs_.items()},
            next_observations={key: self.to_torch(obs) for key, obs in next_obs_.items()},
            **self._sample_fields(batch_inds, env_indices, env),
        )
