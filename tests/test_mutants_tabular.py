"""OptionQLearning (smile_sb3/tabular.py): the behaviour its docstrings state, on a six-state env
(found unchecked by mutation testing: benchmarks/mutation.py, module ``tabular``; written from
the survivors of a partial before-run, their after-run not yet measured)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from smile_sb3 import OptionQLearning
from smile_sb3.tabular import _print_log_table


class _Grid(gym.Env[Any, int]):
    """Six states as a Dict / Tuple of (Discrete(2), Discrete(3)) or a Discrete(6); 2 actions.

    State ids (the indexer's mixed radix): ``3 a + b``.
    """

    def __init__(self, kind: str) -> None:
        parts = (spaces.Discrete(2), spaces.Discrete(3))
        self.observation_space = {
            "dict": spaces.Dict({"a": parts[0], "b": parts[1]}),
            "tuple": spaces.Tuple(parts),
            "discrete": spaces.Discrete(6),
        }[kind]
        self.action_space = spaces.Discrete(2)

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        return self.observation_space.sample()

    def step(self, action: int) -> Any:
        return self.observation_space.sample(), 0.0, True, False, {}


def _model(kind: str) -> OptionQLearning:
    m = OptionQLearning(_Grid(kind), exploration_rate=0.0, seed=0)
    q = np.zeros((6, 2))
    q[1::2, 1] = 1.0  # odd states: action 1; even states: action 0
    m.q_table = q
    return m


@pytest.mark.parametrize(
    "kind,one,batch",
    [
        ("dict", {"a": 1, "b": 0}, {"a": np.array([0, 1, 1]), "b": np.array([2, 0, 2])}),
        ("tuple", (1, 0), (np.array([0, 1, 1]), np.array([2, 0, 2]))),
        ("discrete", 3, np.array([2, 3, 5])),
    ],
)
def test_predict_takes_one_observation_or_a_vec_env_batch(kind: str, one: Any, batch: Any) -> None:
    m = _model(kind)
    action, state = m.predict(one, deterministic=True)
    assert action.shape == () and int(action) == 1 and state is None  # state 3
    actions, _ = m.predict(batch, deterministic=True)
    assert actions.shape == (3,) and actions.tolist() == [0, 1, 1]  # states 2, 3, 5


def test_predict_action_masks_per_row_or_one_row_for_all() -> None:
    m = _model("discrete")
    assert int(m.predict(2, deterministic=True)[0]) == 0
    assert int(m.predict(2, deterministic=True, action_masks=[False, True])[0]) == 1
    two, _ = m.predict(np.array([2, 3]), deterministic=True, action_masks=[[0, 1], [1, 0]])
    assert two.tolist() == [1, 0]  # masks of 0 / 1 are masks too
    three, _ = m.predict(np.array([2, 3, 4]), deterministic=True, action_masks=[[False, True]])
    assert three.tolist() == [1, 1, 1]  # one mask row: every observation's


def test_print_log_table_lays_out_sections_like_sb3() -> None:
    values = {"rollout/ep_len_mean": 12.5, "rollout/ep_rew_mean": 0.123456, "time/episodes": 3}
    lines = [
        "-" * 30,  # key column 15 ("    ep_len_mean"), value column 8 ("12.5" as <8.3g), 7 more
        "| rollout/        |          |",
        "|     ep_len_mean | 12.5     |",
        "|     ep_rew_mean | 0.123    |",
        "| time/           |          |",
        "|     episodes    | 3        |",
        "-" * 30,
    ]
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        _print_log_table(values)
    assert out.getvalue() == "\n".join(lines) + "\n"


def test_load_restores_the_counts_and_names_what_is_wrong(tmp_path: Any) -> None:
    env = gym.make("FrozenLake-v1", is_slippery=False)
    m = OptionQLearning(env, seed=0).learn(300)
    path = m.save(tmp_path / "m")
    back = OptionQLearning.load(path, env=env)
    assert (back.num_timesteps, back.num_primitive_steps, back.num_episodes) == (
        m.num_timesteps,
        m.num_primitive_steps,
        m.num_episodes,
    )
    np.testing.assert_array_equal(back.q_table, m.q_table)
    missing = tmp_path / "nothing.zip"
    with pytest.raises(FileNotFoundError, match=r"^model file not found: .*nothing\.zip$"):
        OptionQLearning.load(missing, env=env)
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"junk\.zip is not a valid OptionQLearning file \("):
        OptionQLearning.load(junk, env=env)
    with pytest.raises(ValueError, match=r"^OptionQLearning\.load needs the env \(its observation"):
        OptionQLearning.load(path)
    box_actions = gym.make("MountainCarContinuous-v0")
    with pytest.raises(TypeError, match=r"^env must have a Discrete action space, got Box"):
        OptionQLearning.load(path, env=box_actions)
    big = gym.make("FrozenLake-v1", map_name="8x8")
    with pytest.raises(ValueError, match=r"^the model has 16 states but env has 64$"):
        OptionQLearning.load(path, env=big)


def test_greedy_policy_respects_the_envs_initiation_sets_by_default() -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option, OptionSet, OptionsWrapper

    opts = OptionSet(2, 4)
    opts.add(Option(np.ones(4, dtype=np.int64), 3, np.array([True, True, False, False]), 2))
    m = OptionQLearning(OptionsWrapper(ChainEnv(4), opts, gamma=0.95), gamma=0.95)
    q = np.zeros((4, 3))
    q[:, 2] = 5.0  # the option looks best everywhere, but may start only in 0 and 1
    q[2, 0] = 1.0
    m.q_table = q
    policy = m.greedy_policy()
    assert policy.dtype == np.int64
    assert policy.tolist() == [2, 2, 0, 0]  # in 3: the lowest available action (all Q = 0)
    # masks given win over the env's table
    masks = np.array([[False, True, True], [True, True, False], [True] * 3, [False, False, True]])
    assert m.greedy_policy(masks).tolist() == [2, 0, 2, 2]


def test_intra_option_updates_use_the_reward_alone_at_the_episodes_end() -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option, OptionSet, OptionsWrapper

    opts = OptionSet(2, 3)
    opts.add(Option(np.ones(3, dtype=np.int64), 2, np.array([True, True, False]), 2))
    env = OptionsWrapper(ChainEnv(3, [0.0, 0.0, 1.0], terminal=2), opts, gamma=0.9)
    m = OptionQLearning(
        env, learning_rate=0.5, gamma=0.9, initial_q=2.0, exploration_rate=0.0,
        tie_break="first", interrupt=False, intra_option=True,
    )  # fmt: skip
    q = np.full((3, 3), 2.0)
    q[0, 2] = 3.0  # take the option in 0: right, right, into the terminal state 2
    m.q_table = q
    m.learn(100, max_episodes=1, log_interval=0)
    # step (0, right, 0, 1): Q(0, right) = 2 + 0.5 (0 + 0.9 * 2 - 2) = 1.9; the option goes on
    # in 1: Q(0, o) = 3 + 0.5 (0 + 0.9 * Q(1, o) - 3) = 2.4
    # step (1, right, 1, 2), the episode's end: r alone, Q(1, right) = Q(1, o) = 2 + 0.5 (1 - 2)
    # then the SMDP update (Eq. 3, terminal: no bootstrap): Q(0, o) = 2.4 + 0.5 (0.9 - 2.4)
    expected = [[2.0, 1.9, 1.65], [2.0, 1.5, 1.5], [2.0, 2.0, 2.0]]
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)
