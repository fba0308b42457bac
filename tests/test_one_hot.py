"""``smile_sb3.wrappers.OneHotObservation`` and the envs it lets SB3 train on (issue 14, 15)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from smile_sb3 import OptionsWrapper, StateIndexer
from smile_sb3.smdp_dqn import SMDPDQN
from smile_sb3.wrappers import OneHotObservation


def test_one_hot_is_the_state_id() -> None:
    env = OneHotObservation(gym.make("Blackjack-v1"))
    assert env.observation_space == spaces.Box(0.0, 1.0, (32 * 11 * 2,), np.float32)
    ix = StateIndexer(gym.make("Blackjack-v1").observation_space)
    obs, _ = env.reset(seed=3)
    raw = env.unwrapped._get_obs()  # Blackjack's own (player sum, dealer card, usable ace)
    assert obs.tolist() == np.eye(ix.n_states, dtype=np.float32)[ix.index(raw)].tolist()
    for _ in range(5):
        obs, _, term, trunc, _ = env.step(0)
        assert obs.sum() == 1.0 and obs.dtype == np.float32
        if term or trunc:
            break


def test_one_hot_keeps_the_options_masks() -> None:
    env = OneHotObservation(OptionsWrapper(gym.make("FrozenLake-v1")))
    env.reset(seed=0)
    assert env.get_wrapper_attr("action_masks")().tolist() == [True] * 4
    obs, _, _, _, info = env.step(1)
    assert obs.shape == (16,) and info["option_steps"] == 1


def test_one_hot_refuses_growing_tables() -> None:
    box = gym.make("FrozenLake-v1")
    box.observation_space = spaces.Box(0, 10, (2,), np.int64)
    with pytest.raises(TypeError, match="fixed-size state table"):
        OneHotObservation(box)


def test_smdp_dqn_on_tuple_observations_names_the_wrapper() -> None:
    with pytest.raises(NotImplementedError, match="OneHotObservation"):
        SMDPDQN("MlpPolicy", gym.make("Blackjack-v1"))
    model = SMDPDQN(
        "MlpPolicy", OneHotObservation(OptionsWrapper(gym.make("Blackjack-v1"))),
        learning_starts=20, seed=0, policy_kwargs={"net_arch": [8]},
    )
    model.learn(60)
    assert model.num_timesteps == 60
