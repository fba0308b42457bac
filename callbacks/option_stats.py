"""SB3 callback with option statistics for training on an OptionsWrapper."""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["OptionStatsCallback"]

_NOT_TEXT = ("stdout", "log", "json", "csv")


class OptionStatsCallback(BaseCallback):
    """Log how options are used while an SB3 model trains on an ``OptionsWrapper``.

    Reads what :class:`~smile_sb3.OptionsWrapper` puts in ``info`` (``option``,
    ``option_steps``, ``option_interrupted``) and records, in the model's logger (so they reach
    TensorBoard when ``tensorboard_log`` is set):

    - ``options/primitive_steps``: primitive steps so far (sum of ``option_steps``);
    - ``options/option_fraction``: fraction of the recent decisions that ran an option;
    - ``options/mean_duration``: mean ``option_steps`` of the recent option executions;
    - ``options/interrupted_fraction``: fraction of those that stopped before their subgoal;
    - ``options/usage/primitive`` and ``options/usage/o<j>``: share of recent decisions per
      choice, and ``options/usage`` (TensorBoard only): a histogram of the choices, ``-1`` for
      primitives and ``j`` for option ``j``;
    - ``options/ep_extrinsic_return``: mean episode return of the recent episodes, summing
      ``info["reward_extrinsic"]`` when a :class:`~smile_sb3.SubgoalRewardWrapper` reports it,
      else the env reward (for an option, its within-option discounted sum);
      ``options/ep_decisions`` and ``options/ep_primitive_steps``: mean episode lengths.

    Works with any model that calls callbacks with SB3's ``locals`` (``infos``, ``rewards``,
    ``dones``): DQN, :class:`~smile_sb3.smdp_dqn.SMDPDQN`, PPO / MaskablePPO,
    :class:`~smile_sb3.smdp_ppo.SMDPPPO` and :class:`~smile_sb3.OptionQLearning`.

    Args:
        window: number of recent decisions (and episodes) the means are taken over.
        hist_freq: decisions between two histogram records (the scalars are recorded every
            step and written whenever the model dumps its logs).
        verbose: SB3 verbosity.

    Raises:
        ValueError: if ``window`` or ``hist_freq`` is not positive.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3 import OptionsWrapper
        >>> from smile_sb3.smdp_dqn import SMDPDQN
        >>> env = OptionsWrapper(gym.make("FrozenLake-v1"), None)
        >>> stats = OptionStatsCallback()
        >>> _ = SMDPDQN("MlpPolicy", env, learning_starts=10).learn(100, callback=stats)
        >>> stats.primitive_steps
        100
    """

    def __init__(self, window: int = 1000, hist_freq: int = 1000, verbose: int = 0) -> None:
        for name, val in (("window", window), ("hist_freq", hist_freq)):
            if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < 1:
                raise ValueError(f"{name} must be an int >= 1, got {val!r}")
        super().__init__(verbose)
        self.window = int(window)
        self.hist_freq = int(hist_freq)
        self.primitive_steps = 0
        """Primitive steps seen (sum of ``info["option_steps"]``, 1 when missing)."""
        self.decisions = 0
        """Decisions seen (one per env per step)."""
        self.usage: dict[int, int] = {}
        """Decisions per choice over the whole run: ``-1`` primitives, ``j`` option ``j``."""
        self.episode_returns: list[float] = []
        """Extrinsic return of every finished episode."""
        self._choices: deque[int] = deque(maxlen=self.window)
        self._durations: deque[int] = deque(maxlen=self.window)
        self._interrupted: deque[bool] = deque(maxlen=self.window)
        self._ep_returns: deque[float] = deque(maxlen=self.window)
        self._ep_decisions: deque[int] = deque(maxlen=self.window)
        self._ep_prims: deque[int] = deque(maxlen=self.window)
        self._cur_ret = np.zeros(0)
        self._cur_dec = np.zeros(0, dtype=np.int64)
        self._cur_prim = np.zeros(0, dtype=np.int64)
        self._n_options = 0
        self._last_hist = 0

    def _on_training_start(self) -> None:
        n_envs = int(getattr(self.training_env, "num_envs", 1))
        if self._cur_ret.size != n_envs:
            self._cur_ret = np.zeros(n_envs)
            self._cur_dec = np.zeros(n_envs, dtype=np.int64)
            self._cur_prim = np.zeros(n_envs, dtype=np.int64)
        try:
            n_prim = self.training_env.get_attr("n_primitive")[0]
            n_act = int(self.training_env.action_space.n)  # type: ignore[attr-defined]
            self._n_options = max(0, n_act - int(n_prim))
        except (AttributeError, TypeError):
            self._n_options = 0

    @property
    def mean_duration(self) -> float:
        """Mean ``option_steps`` of the recent option executions (``nan`` if none)."""
        return float(np.mean(self._durations)) if self._durations else float("nan")

    def _on_step(self) -> bool:
        infos: list[dict[str, Any]] = self.locals["infos"]
        rewards = np.asarray(self.locals["rewards"], dtype=float).reshape(-1)
        dones = np.asarray(self.locals["dones"]).reshape(-1)
        if self._cur_ret.size != len(infos):
            self._cur_ret = np.zeros(len(infos))
            self._cur_dec = np.zeros(len(infos), dtype=np.int64)
            self._cur_prim = np.zeros(len(infos), dtype=np.int64)
        for i, info in enumerate(infos):
            choice = int(info.get("option", -1))
            k = int(info.get("option_steps", 1))
            self.decisions += 1
            self.primitive_steps += k
            self.usage[choice] = self.usage.get(choice, 0) + 1
            self._choices.append(choice)
            if choice >= 0:
                self._n_options = max(self._n_options, choice + 1)
                self._durations.append(k)
                self._interrupted.append(bool(info.get("option_interrupted", False)))
            self._cur_ret[i] += float(info.get("reward_extrinsic", rewards[i]))
            self._cur_dec[i] += 1
            self._cur_prim[i] += k
            if dones[i]:
                self._ep_returns.append(float(self._cur_ret[i]))
                self.episode_returns.append(float(self._cur_ret[i]))
                self._ep_decisions.append(int(self._cur_dec[i]))
                self._ep_prims.append(int(self._cur_prim[i]))
                self._cur_ret[i] = 0.0
                self._cur_dec[i] = 0
                self._cur_prim[i] = 0
        self._record_scalars()
        if self.decisions - self._last_hist >= self.hist_freq:
            self._record_histogram()
        return True

    def _record_scalars(self) -> None:
        lg = self.logger
        lg.record("options/primitive_steps", self.primitive_steps)
        choices = np.fromiter(self._choices, dtype=np.int64, count=len(self._choices))
        lg.record("options/option_fraction", float(np.mean(choices >= 0)) if choices.size else 0.0)
        if self._durations:
            lg.record("options/mean_duration", self.mean_duration)
            lg.record("options/interrupted_fraction", float(np.mean(self._interrupted)))
        if self._ep_returns:
            lg.record("options/ep_extrinsic_return", float(np.mean(self._ep_returns)))
            lg.record("options/ep_decisions", float(np.mean(self._ep_decisions)))
            lg.record("options/ep_primitive_steps", float(np.mean(self._ep_prims)))

    def _record_histogram(self) -> None:
        self._last_hist = self.decisions
        if not self._choices:
            return
        choices = np.fromiter(self._choices, dtype=np.int64, count=len(self._choices))
        lg = self.logger
        lg.record("options/usage/primitive", float(np.mean(choices < 0)))
        for j in range(self._n_options):
            lg.record(f"options/usage/o{j}", float(np.mean(choices == j)))
        lg.record("options/usage", th.as_tensor(choices, dtype=th.float32), exclude=_NOT_TEXT)

    def _on_training_end(self) -> None:
        self._record_scalars()
        self._record_histogram()
        self.logger.dump(self.num_timesteps)
