"""SMDPDQN over SMILe options on Gymnasium's toy-text envs and a MultiDiscrete toy env.

Taxi reports its own primitive ``info["action_mask"]`` (shape ``(6,)``) on every ``reset`` and
``step``; :class:`~smile_sb3.OptionsWrapper` must replace it by its own mask (shape
``(n_actions,)``), otherwise SMDPDQN stores the primitive mask as the next state's mask and
fails with ``info['next_action_mask'] must have shape (8,), got (6,)`` (issue 14, item 1).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit

from smile_sb3 import OptionsWrapper, SMILe
from smile_sb3.smdp_dqn import SMDPDQN


class GridWithMask(gym.Env[np.ndarray, np.int64]):
    """A 3x3 grid with ``MultiDiscrete([3, 3])`` observations that, like Taxi, reports the
    primitive ``info["action_mask"]`` (moves that change the cell) on reset and every step."""

    metadata = {"render_modes": []}

    def __init__(self) -> None:
        self.observation_space = spaces.MultiDiscrete([3, 3])
        self.action_space = spaces.Discrete(4)
        self.pos = np.zeros(2, dtype=np.int64)

    def _mask(self) -> np.ndarray:
        r, c = self.pos
        return np.array([r < 2, c < 2, r > 0, c > 0], dtype=np.int8)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.pos = np.zeros(2, dtype=np.int64)
        return self.pos.copy(), {"action_mask": self._mask()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        dr, dc = [(1, 0), (0, 1), (-1, 0), (0, -1)][int(action)]
        self.pos = np.clip(self.pos + np.array([dr, dc]), 0, 2)
        done = bool((self.pos == 2).all())
        return self.pos.copy(), float(done), done, False, {"action_mask": self._mask()}


def _make(name: str) -> gym.Env[Any, Any]:
    if name == "GridWithMask":
        return TimeLimit(GridWithMask(), max_episode_steps=30)
    return gym.make(name)


@pytest.mark.parametrize(
    "name", ["Taxi-v4", "CliffWalking-v1", "FrozenLake-v1", "GridWithMask"]
)
def test_smdp_dqn_trains_over_options(name: str) -> None:
    agent = SMILe(
        _make(name),
        seed=0,
        babbling_episodes=2,
        babbling_episode_steps=200,
        acquisition_episodes=5,
        acquisition_episode_steps=50,
        min_visits=1,
    )
    options = agent.develop(1)
    assert len(options) == 1
    env = OptionsWrapper(_make(name), options, gamma=0.95)
    n_actions = int(env.action_space.n)
    _, info = env.reset(seed=0)
    if "action_mask" in info:  # the wrapper's own mask, the env's one kept aside
        assert info["action_mask"].shape == (n_actions,)
        assert info["action_mask"].tolist() == env.action_masks().tolist()
        assert info["primitive_action_mask"].shape == (env.n_primitive,)
    model = SMDPDQN(
        "MlpPolicy",
        env,
        gamma=0.95,
        seed=0,
        learning_starts=50,
        buffer_size=1_000,
        policy_kwargs={"net_arch": [16]},
    )
    model.learn(300)
    buf = model.replay_buffer
    assert buf is not None
    n = buf.size()
    assert buf.next_action_masks.shape[-1] == n_actions
    # Every stored next-state mask is the wrapper's availability of the stored next state
    # (transitions that ended an episode included: the wrapper reports the final mask).
    table = env.availability(env.indexer.n_states)
    obs_space = env.observation_space
    for i in range(n):
        raw = buf.next_observations[i, 0]
        if isinstance(obs_space, spaces.Discrete):
            state = env.indexer.index(np.int64(raw.reshape(())))
        else:
            state = env.indexer.index(raw.astype(np.int64))
        assert buf.next_action_masks[i, 0].tolist() == table[state].tolist()


def test_taxi_step_info_carries_the_wrappers_mask() -> None:
    agent = SMILe(
        gym.make("Taxi-v4"), seed=0, babbling_episodes=1, babbling_episode_steps=200,
        acquisition_episodes=3, acquisition_episode_steps=30, min_visits=1,
    )
    options = agent.develop(1)
    env = OptionsWrapper(gym.make("Taxi-v4"), options)
    env.reset(seed=0)
    _, _, _, _, info = env.step(0)
    assert info["action_mask"].shape == (7,)
    assert info["action_mask"].tolist() == env.action_masks().tolist()
    assert info["primitive_action_mask"].shape == (6,)
