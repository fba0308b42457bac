"""TensorBoard development callback and OptionStatsCallback, read back from the event files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.logger import configure
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import smile_sb3  # noqa: F401
from smile_sb3 import OptionQLearning, OptionSet, OptionsWrapper, SMILe, SubgoalRewardWrapper
from smile_sb3.callbacks import OptionStatsCallback, TensorBoardDevelopmentCallback, interest_image
from smile_sb3.smdp_dqn import SMDPDQN


def _events(folder: Path) -> EventAccumulator:
    acc = EventAccumulator(str(folder), size_guidance={"images": 0, "histograms": 0, "scalars": 0})
    acc.Reload()
    return acc


def _small_agent(env: gym.Env[Any, Any], seed: int = 0) -> SMILe:
    return SMILe(
        env,
        seed=seed,
        babbling_episodes=2,
        babbling_episode_steps=300,
        acquisition_episodes=15,
        acquisition_episode_steps=100,
        engine="python",  # these fixtures were chosen on the Python path's random streams
    )


@pytest.fixture(scope="module")
def four_room_options(tmp_path_factory: pytest.TempPathFactory) -> tuple[OptionSet, Path]:
    log = tmp_path_factory.mktemp("tb_dev")
    agent = _small_agent(gym.make("smile_sb3/FourRoom-v0"))
    options = agent.develop(2, callback=TensorBoardDevelopmentCallback(log, cell_px=4))
    return options, log


def test_development_callback_writes_expected_tags(
    four_room_options: tuple[OptionSet, Path],
) -> None:
    options, log = four_room_options
    acc = _events(log)
    tags = acc.Tags()
    for tag in (
        "development/subgoal",
        "development/n_options",
        "development/babbling_phases",
        "development/prominence",
        "steps/babbling_primitive",
        "steps/babbling_decisions",
        "steps/acquisition_primitive",
        "steps/acquisition_episodes",
        "seconds/babbling",
    ):
        assert tag in tags["scalars"], tag
    assert "interest/map" in tags["images"]
    assert "interest/local_map" in tags["images"]
    assert {"interest/global", "interest/local", "babbling/visits"} <= set(tags["histograms"])
    subgoals = [int(e.value) for e in acc.Scalars("development/subgoal")]
    assert subgoals == options.subgoals
    assert [int(e.value) for e in acc.Scalars("development/n_options")] == [1, 2]
    img = acc.Images("interest/map")[0]
    assert (img.height, img.width) == (13 * 4, 13 * 4)


def test_development_callback_histogram_only_without_grid(tmp_path: Path) -> None:
    class NoGrid(gym.ObservationWrapper[Any, Any, Any]):
        """FrozenLake without the grid attributes (plotting.grid_layout sees no grid)."""

        def __init__(self, env: gym.Env[Any, Any]) -> None:
            super().__init__(env)
            self.observation_space = env.observation_space

        @property
        def unwrapped(self) -> Any:
            return self

        def observation(self, observation: Any) -> Any:
            return observation

    env = gym.wrappers.TimeLimit(NoGrid(gym.make("FrozenLake-v1", is_slippery=False)), 50)
    agent = SMILe(
        env,
        seed=0,
        babbling_episodes=20,
        babbling_episode_steps=50,
        acquisition_episodes=5,
        acquisition_episode_steps=20,
        min_visits=1,
    )
    agent.develop(1, callback=TensorBoardDevelopmentCallback(tmp_path))
    tags = _events(tmp_path).Tags()
    assert "interest/global" in tags["histograms"]
    assert tags["images"] == []


def test_interest_image() -> None:
    grid = np.array([[0.0, 1.0], [np.nan, 0.5]])
    img = interest_image(grid, (0, 1), cell_px=6)
    assert img.shape == (12, 12, 3) and img.dtype == np.uint8
    assert tuple(img[8, 2]) == (48, 48, 48)  # nan cell
    assert tuple(img[0, 6]) == (230, 30, 30)  # subgoal outline
    assert tuple(img[3, 9]) != (230, 30, 30)  # inside the subgoal cell: its colour
    with pytest.raises(ValueError, match="cell_px"):
        interest_image(grid, cell_px=0)
    with pytest.raises(ValueError, match="cell_px"):
        TensorBoardDevelopmentCallback("x", cell_px=0)


def _options_env(options: OptionSet, subgoal: int | None = None) -> gym.Env[Any, Any]:
    env = OptionsWrapper(gym.make("smile_sb3/FourRoom-v0", max_episode_steps=200), options)
    if subgoal is not None:
        return SubgoalRewardWrapper(env, subgoal=subgoal, extrinsic_weight=0.5)
    return env


@pytest.mark.parametrize("algo", ["smdp_dqn", "q", "ppo", "smdp_ppo"])
def test_option_stats_callback(
    four_room_options: tuple[OptionSet, Path], tmp_path: Path, algo: str
) -> None:
    options, _ = four_room_options
    env = _options_env(options, subgoal=103)
    stats = OptionStatsCallback(window=200, hist_freq=50)
    model: Any
    if algo == "smdp_dqn":
        model = SMDPDQN("MlpPolicy", env, learning_starts=50, seed=0, device="cpu")
    elif algo == "q":
        model = OptionQLearning(env, seed=0)
    elif algo == "ppo":
        from sb3_contrib import MaskablePPO

        model = MaskablePPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0)
    else:
        from smile_sb3.smdp_ppo import SMDPPPO

        model = SMDPPPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0)
    model.set_logger(configure(str(tmp_path), ["tensorboard"]))
    model.learn(400, callback=stats)
    assert stats.decisions >= 400
    assert stats.primitive_steps >= stats.decisions
    assert sum(stats.usage.values()) == stats.decisions
    assert any(k >= 0 for k in stats.usage), "options were never chosen"
    assert stats.mean_duration >= 1
    tags = _events(tmp_path).Tags()
    for tag in (
        "options/primitive_steps",
        "options/option_fraction",
        "options/mean_duration",
        "options/usage/primitive",
        "options/usage/o0",
        "options/usage/o1",
    ):
        assert tag in tags["scalars"], tag
    assert "options/usage" in tags["histograms"]


def test_option_stats_extrinsic_return_and_plain_env(tmp_path: Path) -> None:
    # A plain env (no OptionsWrapper): every decision is a primitive step.
    env = gym.make("FrozenLake-v1", is_slippery=False)
    stats = OptionStatsCallback(window=50, hist_freq=10)
    model = DQN("MlpPolicy", env, learning_starts=10, seed=0, device="cpu")
    model.set_logger(configure(str(tmp_path), ["tensorboard"]))
    model.learn(300, callback=stats)
    assert stats.primitive_steps == stats.decisions == 300
    assert set(stats.usage) == {-1}
    assert stats.episode_returns and set(stats.episode_returns) <= {0.0, 1.0}
    tags = _events(tmp_path).Tags()
    assert "options/ep_extrinsic_return" in tags["scalars"]
    # With a SubgoalRewardWrapper the extrinsic part is summed, not the shaped reward.
    shaped = SubgoalRewardWrapper(
        OptionsWrapper(gym.make("FrozenLake-v1", is_slippery=False)), subgoal=1, extrinsic_weight=0
    )
    stats2 = OptionStatsCallback()
    PPO("MlpPolicy", shaped, n_steps=64, batch_size=32, n_epochs=1, seed=0).learn(
        64, callback=stats2
    )
    assert set(stats2.episode_returns) <= {0.0, 1.0}


def test_option_stats_validates_arguments() -> None:
    with pytest.raises(ValueError, match="window"):
        OptionStatsCallback(window=0)
    with pytest.raises(ValueError, match="hist_freq"):
        OptionStatsCallback(hist_freq=True)  # type: ignore[arg-type]


def test_development_callback_logs_babbling_events(tmp_path: Path) -> None:
    class Bumps(gym.Wrapper[Any, Any, Any, Any]):
        """Reports an event whenever the agent bumps into a wall (stays in place)."""

        def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
            self._last, info = self.env.reset(**kwargs)
            return self._last, info

        def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
            obs, r, term, trunc, info = self.env.step(action)
            info["events"] = ["bump"] if obs == self._last else []
            self._last = obs
            return obs, r, term, trunc, info

    agent = _small_agent(Bumps(gym.make("smile_sb3/FourRoom-v0")))
    agent.develop(1, callback=TensorBoardDevelopmentCallback(tmp_path, images=False))
    acc = _events(tmp_path)
    assert acc.Tags()["images"] == []
    bumps = acc.Scalars("events/bump")
    assert bumps and bumps[0].value == agent.records[0].events["bump"] > 0
