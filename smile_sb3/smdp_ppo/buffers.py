"""Rollout buffers for PPO over options: GAE and returns with ``gamma**k`` per decision.

A decision of an :class:`~smile_sb3.OptionsWrapper` env lasts ``k = info["option_steps"]``
primitive steps and its reward is already the discounted sum ``R_t = sum_{i<k} gamma^i r_i``
(the wrapper sums it). SB3's and sb3-contrib's rollout buffers discount every decision by a
constant ``gamma``, which is right only for ``k = 1``. The buffers below store ``k`` per decision
and compute (Sutton, Precup and Singh 1999; Schulman et al. 2016, GAE)::

    delta_t = R_t + gamma**k_t * (1 - done_t) * V(s_{t+1}) - V(s_t)
    A_t     = delta_t + c_t * (1 - done_t) * A_{t+1}
    returns = A + V

with the trace coefficient ``c_t = gamma**k_t * lambda`` (``gae_lambda_per="decision"``, the
default) or ``c_t = (gamma * lambda)**k_t`` (``gae_lambda_per="step"``). With every ``k = 1``
both are sb3-contrib's ``MaskableRolloutBuffer`` computation, bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.maskable.buffers import MaskableDictRolloutBuffer, MaskableRolloutBuffer

__all__ = [
    "GAE_LAMBDA_PER",
    "OPTION_DISCOUNT_INFO_KEY",
    "OPTION_STEPS_INFO_KEY",
    "SMDPDictRolloutBuffer",
    "SMDPRolloutBuffer",
    "check_gae_lambda_per",
]

OPTION_STEPS_INFO_KEY = "option_steps"
"""``info`` key with the number of primitive steps ``k`` a decision took (OptionsWrapper's)."""

OPTION_DISCOUNT_INFO_KEY = "option_discount"
"""``info`` key with ``gamma**k`` as the env wrapper computed it (checked where present)."""

GAE_LAMBDA_PER = ("decision", "step")
"""The values of ``gae_lambda_per``: ``lambda`` once per decision, or once per primitive step."""


def check_gae_lambda_per(value: Any) -> str:
    """Return ``value`` if it is one of :data:`GAE_LAMBDA_PER`, else raise ``ValueError``.

    Example:
        >>> check_gae_lambda_per("step")
        'step'
        >>> check_gae_lambda_per("steps")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: gae_lambda_per must be 'decision' or 'step', got 'steps' ...
    """
    if not isinstance(value, str) or value not in GAE_LAMBDA_PER:
        raise ValueError(
            f"gae_lambda_per must be 'decision' or 'step', got {value!r} ('decision': lambda "
            "weights each decision; 'step': lambda**k for a decision of k primitive steps)"
        )
    return value


def check_option_steps(option_steps: Any, n_envs: int) -> np.ndarray:
    """``option_steps`` as an int64 array of shape ``(n_envs,)``, every entry an integer >= 1.

    Example:
        >>> check_option_steps([1, 3], 2)
        array([1, 3])
        >>> check_option_steps([0], 1)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: option_steps must be integers >= 1 (primitive steps per decision), got [0]
    """
    arr = np.asarray(option_steps)
    if arr.size != n_envs:
        raise ValueError(
            f"option_steps must have one entry per env ({n_envs}), got shape {arr.shape}"
        )
    arr = arr.reshape(n_envs)
    if arr.dtype == np.bool_ or not np.all(np.isfinite(arr.astype(np.float64))):
        raise ValueError(f"option_steps must be integers >= 1, got {arr.tolist()}")
    as_int = arr.astype(np.int64)
    if not np.array_equal(as_int, arr) or np.any(as_int < 1):
        raise ValueError(
            f"option_steps must be integers >= 1 (primitive steps per decision), got {arr.tolist()}"
        )
    return as_int


class _SMDPRolloutMixin:
    """What the two SMDP rollout buffers share: ``k`` storage and the SMDP GAE (put before
    sb3-contrib's buffer class in the bases)."""

    # Provided by SB3's RolloutBuffer.
    buffer_size: int
    n_envs: int
    pos: int
    gamma: float
    gae_lambda: float
    rewards: np.ndarray
    values: np.ndarray
    episode_starts: np.ndarray
    advantages: np.ndarray
    returns: np.ndarray
    option_steps: np.ndarray
    gae_lambda_per: str

    def _reset_smdp(self) -> None:
        self.option_steps = np.ones((self.buffer_size, self.n_envs), dtype=np.int64)

    def reset(self) -> None:
        self._reset_smdp()
        super().reset()  # type: ignore[misc]

    def add(
        self,
        *args: Any,
        option_steps: np.ndarray | Sequence[int] | None = None,
        **kwargs: Any,
    ) -> None:
        """sb3-contrib's ``add`` (``obs, action, reward, episode_start, value, log_prob,
        action_masks=``) plus ``option_steps``, the ``k`` of each env's decision."""
        self._store_steps(option_steps)
        super().add(*args, **kwargs)  # type: ignore[misc]

    def _store_steps(self, option_steps: Any) -> None:
        """Write ``k`` at ``self.pos`` (call before the base ``add`` advances it)."""
        if option_steps is None:
            self.option_steps[self.pos] = 1
        else:
            self.option_steps[self.pos] = check_option_steps(option_steps, self.n_envs)

    @property
    def discounts(self) -> np.ndarray:
        """``gamma**k`` of every stored decision, float32, shape ``(buffer_size, n_envs)``.

        Computed in float64 and cast once (for ``k = 1`` it is ``float32(gamma)``, the factor
        SB3 multiplies by).
        """
        return (float(self.gamma) ** self.option_steps.astype(np.float64)).astype(np.float32)

    @property
    def trace_coefficients(self) -> np.ndarray:
        """The GAE trace coefficient ``c_t`` of every decision (float32, like :attr:`discounts`):
        ``gamma**k * lambda`` per decision, or ``(gamma * lambda)**k`` per primitive step."""
        k = self.option_steps.astype(np.float64)
        gamma, lam = float(self.gamma), float(self.gae_lambda)
        if self.gae_lambda_per == "step":
            return ((gamma * lam) ** k).astype(np.float32)
        return ((gamma**k) * lam).astype(np.float32)

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        """SMDP GAE(lambda) advantages and TD(lambda) returns of the stored rollout.

        ``delta_t = R_t + gamma**k_t (1 - done_t) V(s_{t+1}) - V(s_t)`` and
        ``A_t = delta_t + c_t (1 - done_t) A_{t+1}`` (see :attr:`trace_coefficients`);
        ``returns = A + V``. ``done_t`` is "decision ``t`` ended its episode" (read from the
        next decision's ``episode_start``, or ``dones`` for the last one).

        Args:
            last_values: ``V`` of the observation after the last decision, one per env.
            dones: whether each env's last decision ended its episode, shape ``(n_envs,)``.
        """
        last = last_values.clone().cpu().numpy().flatten()
        discounts = self.discounts
        traces = self.trace_coefficients
        last_gae_lam: Any = 0
        for step in reversed(range(self.buffer_size)):
            if step == self.buffer_size - 1:
                next_non_terminal = 1.0 - dones.astype(np.float32)
                next_values = last
            else:
                next_non_terminal = 1.0 - self.episode_starts[step + 1]
                next_values = self.values[step + 1]
            delta = (
                self.rewards[step]
                + discounts[step] * next_values * next_non_terminal
                - self.values[step]
            )
            last_gae_lam = delta + traces[step] * next_non_terminal * last_gae_lam
            self.advantages[step] = last_gae_lam
        self.returns = self.advantages + self.values


class SMDPRolloutBuffer(_SMDPRolloutMixin, MaskableRolloutBuffer):
    """sb3-contrib's ``MaskableRolloutBuffer`` that stores ``k`` per decision (SMDP GAE).

    :meth:`add` takes ``option_steps`` (shape ``(n_envs,)``, integers >= 1; ``None``: all 1)
    besides sb3-contrib's arguments; :meth:`compute_returns_and_advantage` bootstraps with
    ``gamma**k`` (see :mod:`smile_sb3.smdp_ppo.buffers`).

    Args:
        buffer_size: decisions per env in one rollout (PPO's ``n_steps``).
        observation_space: observation space.
        action_space: action space (``Discrete``, ``MultiDiscrete`` or ``MultiBinary``).
        device: torch device of the sampled tensors.
        gae_lambda: GAE's ``lambda`` in ``[0, 1]``.
        gamma: discount per primitive step (the options wrapper's).
        n_envs: number of envs.
        gae_lambda_per: ``"decision"`` (trace ``gamma**k * lambda``) or ``"step"``
            (``(gamma * lambda)**k``).

    Example:
        >>> import torch as th
        >>> from gymnasium import spaces
        >>> buf = SMDPRolloutBuffer(2, spaces.Discrete(3), spaces.Discrete(2), "cpu",
        ...                         gae_lambda=1.0, gamma=0.5)
        >>> for k, r in ((3, 1.0), (1, 2.0)):
        ...     buf.add(np.zeros((1, 1)), np.zeros((1, 1)), np.array([r]), np.array([False]),
        ...             th.zeros(1), th.zeros(1), option_steps=np.array([k]))
        >>> buf.compute_returns_and_advantage(th.tensor([4.0]), np.array([False]))
        >>> buf.returns.ravel().tolist()  # 2 + 0.5 * 4 = 4, then 1 + 0.5**3 * 4 = 1.5
        [1.5, 4.0]
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        gae_lambda: float = 1,
        gamma: float = 0.99,
        n_envs: int = 1,
        gae_lambda_per: str = "decision",
    ) -> None:
        self.gae_lambda_per = check_gae_lambda_per(gae_lambda_per)
        super().__init__(
            buffer_size, observation_space, action_space, device, gae_lambda, gamma, n_envs
        )


class SMDPDictRolloutBuffer(_SMDPRolloutMixin, MaskableDictRolloutBuffer):
    """:class:`SMDPRolloutBuffer` for ``Dict`` observations (sb3-contrib's
    ``MaskableDictRolloutBuffer`` with ``k`` per decision); same arguments."""

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Dict,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        gae_lambda: float = 1,
        gamma: float = 0.99,
        n_envs: int = 1,
        gae_lambda_per: str = "decision",
    ) -> None:
        self.gae_lambda_per = check_gae_lambda_per(gae_lambda_per)
        super().__init__(
            buffer_size, observation_space, action_space, device, gae_lambda, gamma, n_envs
        )
