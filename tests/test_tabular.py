"""OptionQLearning: Eq. 3 by hand, masks, SB3 shape (predict, save/load, logger, callbacks)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from chain_env import ChainEnv
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from smile_sb3 import Option, OptionQLearning, OptionSet, OptionsWrapper
from smile_sb3.tabular import PAPER_LITERAL


def _option_env(gamma: float = 0.9, init: np.ndarray | None = None) -> OptionsWrapper:
    env = ChainEnv(rewards=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    o = Option(np.ones(6, dtype=np.int64), subgoal=3, initiation=init, n_actions=2)
    return OptionsWrapper(env, OptionSet(2, 6, options=[o]), gamma=gamma)


def test_eq3_by_hand_with_option() -> None:
    env = _option_env(gamma=0.9)
    model = OptionQLearning(env, learning_rate=0.5, exploration_rate=0.0, gamma=0.9, seed=0,
                            **PAPER_LITERAL)  # Eq. 3 alone
    q = np.zeros((6, 3))
    q[0, 2] = 1.0  # make the option the greedy choice in state 0
    q[3] = [4.0, 2.0, -1.0]
    model.q_table = q
    model.learn(total_timesteps=1)
    r = 1.0 + 0.9 * 2.0 + 0.81 * 3.0
    # Q(0, o) <- (1 - 0.5) * 1 + 0.5 * (r + 0.9**3 * max_o' Q(3, o'))
    expected = 0.5 * 1.0 + 0.5 * (r + 0.729 * 4.0)
    assert model.q_table[0, 2] == pytest.approx(expected, abs=1e-12)
    assert model.num_timesteps == 1 and model.num_primitive_steps == 3


def test_bootstrap_max_over_available_actions_only() -> None:
    # the option can start only in states 0 and 1: in state 3 its (large) value must be ignored
    init = np.array([True, True, False, False, False, False])
    env = _option_env(gamma=0.9, init=init)
    # the paper's learner: the option runs on outside its initiation set (no interruption)
    model = OptionQLearning(env, learning_rate=1.0, exploration_rate=0.0, gamma=0.9, seed=0,
                            **PAPER_LITERAL)
    q = np.zeros((6, 3))
    q[0, 2] = 1.0
    q[3] = [1.0, 2.0, 100.0]
    model.q_table = q
    model.learn(total_timesteps=1)
    r = 1.0 + 0.9 * 2.0 + 0.81 * 3.0
    assert model.q_table[0, 2] == pytest.approx(r + 0.729 * 2.0)


def test_terminal_transition_does_not_bootstrap() -> None:
    env = ChainEnv(rewards=[0.0, 7.0, 0, 0, 0, 0], terminal=1)
    model = OptionQLearning(env, learning_rate=0.5, exploration_rate=0.0, gamma=0.9, seed=0)
    q = np.zeros((6, 2))
    q[0, 1] = 1.0
    q[1] = [50.0, 50.0]
    model.q_table = q
    model.learn(total_timesteps=1)
    assert model.q_table[0, 1] == pytest.approx(0.5 * 1.0 + 0.5 * 7.0)
    assert model.num_episodes == 1 and model.episode_lengths == [1]


def test_exploration_never_picks_unavailable_option() -> None:
    init = np.array([True, False, True, False, False, False])
    env = gym.wrappers.TimeLimit(ChainEnv(), 30)
    o = Option(np.ones(6, dtype=np.int64), subgoal=5, initiation=init, n_actions=2)
    w = OptionsWrapper(env, OptionSet(2, 6, options=[o]), gamma=0.9)
    model = OptionQLearning(w, exploration_rate=1.0, gamma=0.9, seed=1)
    model.learn(3000)  # the wrapper raises on an unavailable option
    assert model.num_timesteps == 3000


def test_learns_frozenlake_and_evaluate_policy() -> None:
    env = gym.make("FrozenLake-v1", is_slippery=False)
    model = OptionQLearning(env, learning_rate=0.6, exploration_rate=0.3, gamma=0.95, seed=0)
    model.learn(20_000)
    eval_env = DummyVecEnv([lambda: Monitor(gym.make("FrozenLake-v1", is_slippery=False))])
    mean, _ = evaluate_policy(model, eval_env, n_eval_episodes=5, deterministic=True)
    assert mean == 1.0
    act, state = model.predict(np.int64(0), deterministic=True)
    assert act.shape == () and state is None
    acts, _ = model.predict(np.array([0, 4, 8]), deterministic=True)
    assert acts.shape == (3,)


def test_same_seed_same_q_and_different_seed_differs() -> None:
    def run(seed: int) -> np.ndarray:
        m = OptionQLearning(gym.make("smile_sb3/FourRoom-v0", goal=30), seed=seed)
        return m.learn(5000).q_table

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_parameters_at_non_default_values() -> None:
    env = ChainEnv(rewards=[0.0, 1.0, 0, 0, 0, 0], terminal=1)
    m = OptionQLearning(env, learning_rate=0.25, exploration_rate=0.0, gamma=0.5,
                        initial_q=2.0, seed=0)
    assert np.all(m.q_table == 2.0)
    q = m.q_table
    q[0] = [0.0, 3.0]
    m.q_table = q
    m.learn(1)
    # Q(0,1) = 0.75 * 3 + 0.25 * (1 + 0)   (terminal)
    assert m.q_table[0, 1] == pytest.approx(0.75 * 3.0 + 0.25)


def test_save_load_round_trip(tmp_path: Path) -> None:
    env = gym.make("smile_sb3/FourRoom-v0")
    m = OptionQLearning(env, learning_rate=0.3, seed=0).learn(3000)
    p = m.save(tmp_path / "q")
    m2 = OptionQLearning.load(p, env=env)
    np.testing.assert_array_equal(m.q_table, m2.q_table)
    assert m2.learning_rate == 0.3 and m2.num_timesteps == 3000
    obs = np.arange(104)
    assert np.array_equal(m.predict(obs, deterministic=True)[0],
                          m2.predict(obs, deterministic=True)[0])
    with pytest.raises(ValueError, match="actions"):
        OptionQLearning.load(p, env=gym.make("Taxi-v4"))


def test_logger_tensorboard_and_csv(tmp_path: Path) -> None:
    m = OptionQLearning(gym.make("FrozenLake-v1"), seed=0, tensorboard_log=str(tmp_path / "tb"))
    m.learn(3000, log_interval=10)
    assert list((tmp_path / "tb").rglob("events.out.tfevents*"))
    m2 = OptionQLearning(gym.make("FrozenLake-v1"), seed=0)
    m2.set_logger(configure(str(tmp_path / "csv"), ["csv"]))
    m2.learn(3000, log_interval=10)
    text = (tmp_path / "csv" / "progress.csv").read_text()
    assert "time/primitive_steps" in text and "rollout/ep_len_mean" in text


def test_callbacks_and_progress_bar() -> None:
    class Stop(BaseCallback):
        def _on_step(self) -> bool:
            return self.num_timesteps < 50

    m = OptionQLearning(gym.make("FrozenLake-v1"), seed=0)
    m.learn(1000, callback=Stop(), progress_bar=True)
    assert m.num_timesteps == 50
    m.learn(100, callback=[Stop()], reset_num_timesteps=True)
    assert m.num_timesteps == 50


def test_max_episodes() -> None:
    m = OptionQLearning(gym.make("FrozenLake-v1"), seed=0)
    m.learn(10**9, max_episodes=7)
    assert m.num_episodes == 7 and len(m.episode_lengths) == 7


def test_gamma_must_match_the_options_wrapper() -> None:
    with pytest.raises(ValueError, match="differs from the OptionsWrapper's gamma"):
        OptionQLearning(_option_env(gamma=0.9), gamma=0.5)


def test_callback_stop_on_the_last_step_of_an_episode() -> None:
    class StopAtEnd(BaseCallback):
        def _on_step(self) -> bool:
            return not self.locals["dones"][0]

    env = ChainEnv(terminal=2)
    m = OptionQLearning(env, exploration_rate=0.0, seed=0)
    q = np.zeros((6, 2))
    q[:, 1] = 1.0  # always right: the episode ends at step 2
    m.q_table = q
    m.learn(100, callback=StopAtEnd())
    assert m.num_timesteps == 2 and m.episode_lengths == [2]
    m.learn(100, callback=StopAtEnd())  # starts from a reset, not from the terminal state
    assert m.episode_lengths == [2, 2]


def test_episode_spanning_two_learn_calls_is_counted_once() -> None:
    m = OptionQLearning(ChainEnv(terminal=5), exploration_rate=0.0, seed=0)
    q = np.zeros((6, 2))
    q[:, 1] = 1.0
    m.q_table = q
    m.learn(3)
    m.learn(2, reset_num_timesteps=False)
    assert m.episode_lengths == [5]


def test_bad_arguments() -> None:
    env = gym.make("FrozenLake-v1")
    with pytest.raises(ValueError, match="total_timesteps"):
        OptionQLearning(env).learn(1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="learning_rate"):
        OptionQLearning(env, learning_rate=0.0)
    with pytest.raises(ValueError, match="exploration_rate"):
        OptionQLearning(env, exploration_rate=1.5)
    with pytest.raises(ValueError, match="gamma"):
        OptionQLearning(env, gamma=1.0)
    with pytest.raises(TypeError, match="not a VecEnv"):
        OptionQLearning(DummyVecEnv([lambda: env]))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="not supported"):
        OptionQLearning(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="q_table"):
        OptionQLearning(env).q_table = np.zeros((3, 3))


def test_q_rows_exist_for_visited_states_only_and_dense_views_agree(tmp_path: Path) -> None:
    env = gym.wrappers.TimeLimit(ChainEnv(n=40, terminal=39), max_episode_steps=12)
    model = OptionQLearning(env, seed=3, initial_q=0.5).learn(60)
    states, rows = model.visited_q()
    assert 0 < states.size < 40 and states.max() <= 12  # episodes of 12 steps from state 0
    q = model.q_table
    assert q.shape == model.q_shape == (40, 2)
    np.testing.assert_array_equal(q[states], rows)
    others = np.setdiff1d(np.arange(40), states)
    assert (q[others] == 0.5).all()  # rows never made are initial_q
    # the greedy policy (sparse) equals the dense definition, with and without masks
    masks = np.random.default_rng(0).random((40, 2)) < 0.7
    masks[:, 1] |= ~masks[:, 0]  # at least one action per state
    for m in (None, masks):
        dense = q if m is None else np.where(m, q, -np.inf)
        np.testing.assert_array_equal(model.greedy_policy(m), np.argmax(dense, axis=1))
    # assigning a table keeps only the rows that differ from initial_q, and reads back equal
    q2 = q.copy()
    q2[30] = [1.0, 2.0]
    model.q_table = q2
    np.testing.assert_array_equal(model.q_table, q2)
    assert 30 in model.visited_q()[0].tolist()
    model.save(tmp_path / "m")
    np.testing.assert_array_equal(OptionQLearning.load(tmp_path / "m", env).q_table, q2)


def test_learner_stream_is_not_the_envs() -> None:
    """reset(seed=s) seeds the env with s: the learner's generator must not replay its draws."""
    import gymnasium as gym

    env = gym.make("FrozenLake-v1")
    model = OptionQLearning(env, seed=7)
    env.reset(seed=7)
    env_draws = env.unwrapped.np_random.random(16)
    assert not np.allclose(model.rng.random(16), env_draws)
    again = OptionQLearning(gym.make("FrozenLake-v1"), seed=7)
    assert np.array_equal(again.rng.random(16), OptionQLearning(env, seed=7).rng.random(16))
