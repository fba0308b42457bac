"""Gymnasium wrapper that pays an intrinsic reward at a chosen subgoal state."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from smile_sb3.spaces import StateIndexer, shared_indexer

__all__ = ["SubgoalRewardWrapper"]


class SubgoalRewardWrapper(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Intrinsic reward ``R^k(s)``: ``intrinsic_reward`` on arrival at the subgoal, 0 elsewhere.

    The reward returned is ``extrinsic_weight * r_extrinsic + r_intrinsic``, and both parts are
    reported separately in ``info["reward_extrinsic"]`` and ``info["reward_intrinsic"]``
    (``info["subgoal_reached"]`` says whether the step arrived at the subgoal). Over an
    :class:`~smile_sb3.OptionsWrapper`, a transition of ``k`` primitive steps that arrives at the
    subgoal gets the intrinsic reward discounted by ``gamma ** (k - 1)`` (it is the reward of
    its last primitive step), and options are interrupted on arrival at the subgoal, so the
    arrival is never skipped over. ``info["option_reward_sum"]`` and the rewards of
    ``info["primitive_transitions"]`` (see :class:`~smile_sb3.OptionsWrapper`) are rewritten the
    same way (undiscounted).

    Args:
        env: the env, usually an ``OptionsWrapper``; observations must be discrete.
        subgoal: the subgoal state id (see :class:`~smile_sb3.spaces.StateIndexer`), or ``None``
            for no intrinsic reward until :meth:`set_subgoal` is called.
        intrinsic_reward: the reward paid at the subgoal.
        terminate_at_subgoal: end the episode (``terminated=True``) on arrival at the subgoal.
        extrinsic_weight: weight of the env's own reward in the returned reward (0 for pure
            skill learning).

    Example:
        >>> import gymnasium as gym
        >>> env = SubgoalRewardWrapper(gym.make("FrozenLake-v1", is_slippery=False), subgoal=1)
        >>> _ = env.reset(seed=0)
        >>> _, r, terminated, _, info = env.step(2)   # move right, onto state 1
        >>> r, terminated, info["reward_intrinsic"]
        (1.0, True, 1.0)
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        subgoal: int | None = None,
        intrinsic_reward: float = 1.0,
        terminate_at_subgoal: bool = True,
        extrinsic_weight: float = 1.0,
    ) -> None:
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
        for name, val in (
            ("intrinsic_reward", intrinsic_reward),
            ("extrinsic_weight", extrinsic_weight),
        ):
            if isinstance(val, bool) or not isinstance(val, (int, float, np.number)):
                raise TypeError(f"{name} must be a number, got {val!r}")
            if not np.isfinite(val):
                raise ValueError(f"{name} must be finite, got {val!r}")
        gym.utils.RecordConstructorArgs.__init__(
            self,
            subgoal=subgoal,
            intrinsic_reward=intrinsic_reward,
            terminate_at_subgoal=terminate_at_subgoal,
            extrinsic_weight=extrinsic_weight,
        )
        gym.Wrapper.__init__(self, env)
        self.indexer: StateIndexer = shared_indexer(env)
        self.intrinsic_reward = float(intrinsic_reward)
        self.terminate_at_subgoal = bool(terminate_at_subgoal)
        self.extrinsic_weight = float(extrinsic_weight)
        try:
            self._gamma = float(env.get_wrapper_attr("gamma"))
        except AttributeError:
            self._gamma = 1.0
        self.subgoal: int | None = None
        self.set_subgoal(subgoal)

    def set_subgoal(self, subgoal: int | None) -> None:
        """Change the subgoal (works through SB3's ``VecEnv.env_method("set_subgoal", s)``)."""
        if subgoal is not None:
            if isinstance(subgoal, (bool, np.bool_)) or not isinstance(subgoal, (int, np.integer)):
                raise TypeError(f"subgoal must be an int state id or None, got {subgoal!r}")
            n = self.indexer.n_states
            if not self.indexer.growing and not 0 <= int(subgoal) < n:
                raise ValueError(f"subgoal must be a state id in [0, {n}), got {subgoal}")
            subgoal = int(subgoal)
        self.subgoal = subgoal
        try:
            setter = self.env.get_wrapper_attr("set_interrupt_states")
        except AttributeError:
            return
        setter(() if subgoal is None else (subgoal,))

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, r, terminated, truncated, info = self.env.step(action)
        r_ext = float(r)
        hit = self.subgoal is not None and self.indexer.index(obs) == self.subgoal
        r_int = 0.0
        if hit:
            k = int(info.get("option_steps", 1))
            r_int = self.intrinsic_reward * self._gamma ** (k - 1)
            if self.terminate_at_subgoal:
                terminated = True
        info["reward_extrinsic"] = r_ext
        info["reward_intrinsic"] = r_int
        info["subgoal_reached"] = bool(hit)
        w = self.extrinsic_weight
        if "option_reward_sum" in info:  # undiscounted, like the returned reward
            info["option_reward_sum"] = w * float(info["option_reward_sum"]) + (
                self.intrinsic_reward if hit else 0.0
            )
        steps = info.get("primitive_transitions")
        if steps:  # the rewards intra-option learners see
            sg = self.subgoal
            info["primitive_transitions"] = [
                t._replace(
                    reward=w * t.reward + (self.intrinsic_reward if t.next_state == sg else 0.0)
                )
                for t in steps
            ]
        return obs, w * r_ext + r_int, bool(terminated), bool(truncated), info
