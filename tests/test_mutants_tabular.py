"""OptionQLearning (smile_sb3/tabular.py): the behaviour its docstrings state, on a six-state env
(found unchecked by mutation testing: benchmarks/mutation.py, module ``tabular``; written from
the survivors of a partial before-run, their after-run not yet measured)."""

from __future__ import annotations

import re
from pathlib import Path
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


# --- integer-Box observations (a growing state table) and the options' tables -------------------
class _BoxObs(gym.ObservationWrapper[Any, int, Any]):
    """The chain's position as an integer ``Box`` of shape ``(1,)``: a growing state table whose
    ids are handed out in order of first sight (on the walks below: the positions)."""

    def __init__(self, env: gym.Env[Any, int]) -> None:
        super().__init__(env)
        n = env.observation_space.n  # type: ignore[attr-defined]
        self.observation_space = spaces.Box(0, n - 1, shape=(1,), dtype=np.int64)

    def observation(self, observation: Any) -> Any:
        return np.array([int(observation)], dtype=np.int64)


def _options_env(kind: str, base: Any, options: list[Any], gamma: float) -> Any:
    from smile_sb3 import OptionSet, OptionsWrapper

    env = _BoxObs(base) if kind == "box" else base
    return OptionsWrapper(env, OptionSet(2, base.n, options=options), gamma=gamma)


def _learner(env: Any, q: np.ndarray, **kw: Any) -> OptionQLearning:
    args = dict(learning_rate=0.5, gamma=0.5, exploration_rate=0.0, tie_break="first", seed=0)
    args.update(kw)
    m = OptionQLearning(env, **args)
    m.q_table = q
    return m


KINDS = pytest.mark.parametrize("kind", ["discrete", "box"])


def test_an_integer_box_state_table_has_a_row_per_observation_seen() -> None:
    from chain_env import ChainEnv

    m = OptionQLearning(_BoxObs(ChainEnv(4)), exploration_rate=1.0, seed=0)
    assert m.indexer.growing and m.q_table.shape == (0, 2)  # nothing seen yet
    for _ in range(30):
        m.learn(1, reset_num_timesteps=False)
        assert m.q_table.shape == (m.indexer.n_states, 2)
    assert m.indexer.n_states == 4  # 30 random steps on a 4-chain reach every state


class _Ring(gym.Env[Any, int]):
    """Four states on a ring as an integer ``Box``; action 1 = +1, 0 = -1; arriving in 0 pays 1."""

    def __init__(self) -> None:
        self.n = 4
        self.observation_space = spaces.Box(0, 3, shape=(1,), dtype=np.int64)
        self.action_space = spaces.Discrete(2)
        self.s = 0

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        self.s = 0
        return np.array([0]), {}

    def step(self, action: int) -> Any:
        self.s = (self.s + (1 if int(action) == 1 else -1)) % 4
        return np.array([self.s]), float(self.s == 0), False, False, {}


def test_intra_option_rows_of_states_seen_inside_an_option_are_in_q_table() -> None:
    from smile_sb3 import Option, OptionSet, OptionsWrapper

    o_r = Option(np.ones(4, dtype=np.int64), 0, None, 2)  # +1 until 0
    env = OptionsWrapper(_Ring(), OptionSet(2, 4, options=[o_r]), gamma=0.5)
    q = np.zeros((2, 3))
    q[0, 1] = q[1, 2] = 1.0  # +1 in 0, then o_r in 1: 1 -> 2 -> 3 -> 0 (ids: the positions)
    m = _learner(env, q, interrupt=False, intra_option=True)
    m.learn(2)
    # decision 1 (0, +1, 0, 1): Q(0, +1) = 1 + 0.5 (0 + 0.5 * 1 - 1) = 0.75
    # o_r: (1, +1, 0, 2): Q(1, o) = 1 + 0.5 (0 + 0.5 Q(2, o) - 1) = 0.5; (2, +1, 0, 3): all 0;
    # (3, +1, 1, 0): Q(3, +1) = Q(3, o) = 0.5 (1 + 0.5 * max(0, 0.75)) = 0.6875 (o ends in 0);
    # SMDP: R = 0.25, discount 0.125: Q(1, o) = 0.5 + 0.5 (0.25 + 0.125 * 0.75 - 0.5)
    expected = [[0.0, 0.75, 0.0], [0.0, 0.0, 0.421875], [0.0] * 3, [0.0, 0.6875, 0.6875]]
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)


@KINDS
def test_intra_option_skips_steps_no_option_takes_and_never_bootstraps_outside_i(
    kind: str,
) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    init_a = np.array([True, False, False, False])
    o_a = Option(np.ones(4, dtype=np.int64), 3, init_a, 2)  # right from 0 to 3
    o_b = Option(np.zeros(4, dtype=np.int64), 0, None, 3)  # left to 0, from 1, 2, 3
    env = _options_env(kind, ChainEnv(4, [0.0, 1.0, 2.0, 3.0]), [o_a, o_b], 0.5)
    q = np.zeros((4, 4))  # actions: left, right, o_a, o_b
    q[0, 2] = 1.0  # o_a is greedy in 0
    q[1, 2] = 6.0  # o_a cannot start in 1 or 2: these are never read
    q[2] = [0.4, 0.2, 8.0, 0.6]
    m = _learner(env, q, interrupt=False, intra_option=True)
    m.learn(1)
    expected = q.copy()
    # step (0, right, 1, 1): right: 0.5 (1 + 0.5 max(Q(1, left), Q(1, right), Q(1, o_b)) = 0)
    expected[0, 1] = 0.5
    # o_a takes right in 0 and cannot start in 1: bootstrap the max (0), not Q(1, o_a) = 6:
    # Q(0, o_a) = 1 + 0.5 (1 + 0.5 * 0 - 1) = 1
    # step (1, right, 2, 2): no option takes right in 1 (o_a cannot start there, o_b goes left):
    # the primitive only: 0.5 (2 + 0.5 * max(0.4, 0.2, 0.6)) = 1.15
    expected[1, 1] = 1.15
    # step (2, right, 3, 3): the primitive only: 0.2 + 0.5 (3 + 0.5 * 0 - 0.2) = 1.6
    expected[2, 1] = 1.6
    # the SMDP update: R = 1 + 0.5 * 2 + 0.25 * 3 = 2.75, max over A(3) = 0
    expected[0, 2] = 1.0 + 0.5 * (2.75 - 1.0)
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)


@KINDS
def test_intra_option_updates_an_option_that_takes_primitive_zero(kind: str) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    o_left = Option(np.zeros(4, dtype=np.int64), 0, None, 2)  # left to 0, from 1, 2, 3
    env = _options_env(kind, ChainEnv(4, [5.0, 1.0, 2.0, 3.0]), [o_left], 0.5)
    q = np.zeros((4, 3))
    q[0, 1] = 1.0  # right in 0, then o_left in 1
    q[1, 2] = 2.0
    m = _learner(env, q, interrupt=False, intra_option=True)
    m.learn(2)
    # decision 1, (0, right, 1, 1): Q(0, right) = 1 + 0.5 (1 + 0.5 * max Q(1, .) = 2 - 1) = 1.5
    # decision 2, o_left's one step (1, left, 5, 0): left: 0.5 (5 + 0.5 * max(0, 1.5)) = 2.875;
    # o_left takes left (action 0) in 1 and terminates in 0: Q(1, o) = 2 + 0.5 (5.75 - 2)
    # = 3.875; then the SMDP update, the same target: 3.875 + 0.5 (5.75 - 3.875) = 4.8125
    expected = [[0.0, 1.5, 0.0], [2.875, 0.0, 4.8125], [0.0] * 3, [0.0] * 3]
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)


@KINDS
def test_intra_option_update_of_a_second_option_at_the_episodes_end(kind: str) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    o_0 = Option(np.zeros(3, dtype=np.int64), 0, None, 2)  # left to 0
    o_1 = Option(np.ones(3, dtype=np.int64), 2, None, 3)  # right to 2 (the terminal state)
    env = _options_env(kind, ChainEnv(3, [0.0, 0.0, 1.0], terminal=2), [o_0, o_1], 0.9)
    q = np.zeros((3, 4))
    q[0, 3] = 1.0  # o_1 from 0
    m = _learner(env, q, gamma=0.9, interrupt=False, intra_option=True)
    m.learn(1)
    # (0, right, 0, 1): right: 0.5 (0 + 0.9 * 0); o_1 goes on in 1: 1 + 0.5 (0.9 Q(1, o_1) - 1)
    # (1, right, 1, 2), the end: right and o_1 (action 3) get r alone: 0.5 (1 - 0) each
    # SMDP: R = 0 + 0.9 * 1, no bootstrap: Q(0, o_1) = 0.5 + 0.5 (0.9 - 0.5) = 0.7
    expected = [[0.0, 0.0, 0.0, 0.7], [0.0, 0.5, 0.0, 0.5], [0.0] * 4]
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)


@KINDS
def test_intra_option_self_loop_bootstraps_the_row_just_updated(kind: str) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    # left everywhere; may start in 0 and 1; terminates in 0 (beta(0) = 1) and at its subgoal 2
    o_s = Option(np.zeros(3, dtype=np.int64), 2, [True, True, False], 2,
                 termination=[True, False, False])  # fmt: skip
    env = _options_env(kind, ChainEnv(3, [4.0, 0.0, 0.0]), [o_s], 0.5)
    q = np.zeros((3, 3))
    q[0, 2] = 1.0  # o_s from 0: left into the wall, back in 0, where it terminates
    m = _learner(env, q, interrupt=False, intra_option=True)
    m.learn(1)
    # step (0, left, 4, 0): left: 0.5 (4 + 0.5 * max(0, 0, 1)) = 2.25; o_s terminates in 0, whose
    # row has just changed: U = max(2.25, 0, 1): Q(0, o_s) = 1 + 0.5 (4 + 0.5 * 2.25 - 1)
    # = 3.0625; SMDP: 3.0625 + 0.5 (4 + 0.5 * max(2.25, 0, 3.0625) - 3.0625) = 4.296875
    expected = [[2.25, 0.0, 4.296875], [0.0] * 3, [0.0] * 3]
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)


@KINDS
def test_intra_option_resolves_options_three_calls_deep(kind: str) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    o_0 = Option(np.ones(6, dtype=np.int64), 2, None, 2)  # right to 2
    o_1 = Option(np.array([2, 2, 1, 1, 1, 1]), 4, None, 3)  # o_0 in 0-1, then right to 4
    o_2 = Option(np.array([3, 3, 3, 3, 1, 1]), 5, None, 4)  # o_1 in 0-3, then right to 5
    env = _options_env(kind, ChainEnv(6, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]), [o_0, o_1, o_2], 0.5)
    q = np.zeros((6, 5))
    q[0, 3] = 1.0  # o_1 from 0: right four times, 0 -> 4
    m = _learner(env, q, interrupt=False, intra_option=True)
    m.learn(1)
    # o_2 takes right in 0..3 (through o_1, and in 0-1 through o_1 and o_0) and goes on in
    # 1..4: Q(s, o_2) = 0.5 (r + 0.5 Q(s + 1, o_2)) with Q(s + 1, o_2) = 0 when read
    np.testing.assert_allclose(m.q_table[:, 4], [0.5, 1.0, 1.5, 2.0, 0.0, 0.0], atol=1e-12)


@KINDS
def test_interruption_of_a_second_option_where_another_action_is_worth_more(kind: str) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    o_0 = Option(np.zeros(6, dtype=np.int64), 0, None, 2)  # left to 0
    o_1 = Option(np.ones(6, dtype=np.int64), 5, None, 3)  # right to 5
    env = _options_env(kind, ChainEnv(6, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]), [o_0, o_1], 0.5)
    q = np.zeros((6, 4))
    q[0, 3] = 10.0  # o_1 from 0
    q[2] = [0.0, 1.0, 0.0, 0.0]  # Q(2, o_1) = 0 < 1 = Q(2, right): stop on arrival in 2
    m = _learner(env, q, learning_rate=1.0, interrupt=True, intra_option=False)
    m.learn(1)
    assert m.num_primitive_steps == 2
    assert m.q_table[0, 3] == pytest.approx(1.0 + 0.5 * 2.0 + 0.25 * 1.0)


@KINDS
def test_interruption_outside_the_initiation_set(kind: str) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    init = np.array([True, True, False, False, False, False])
    o_r = Option(np.ones(6, dtype=np.int64), 5, init, 2)  # right to 5; may start in 0, 1
    env = _options_env(kind, ChainEnv(6, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]), [o_r], 0.5)
    q = np.zeros((6, 3))
    q[0, 2] = 10.0
    q[2, 2] = 50.0  # never read: the option cannot start in 2, its value there is -inf
    m = _learner(env, q, learning_rate=1.0, interrupt=True, intra_option=False)
    m.learn(1)
    assert m.num_primitive_steps == 2  # stopped in 2, the first state outside I
    assert m.q_table[2, 2] == 50.0
    assert m.q_table[0, 2] == pytest.approx(1.0 + 0.5 * 2.0 + 0.25 * 0.0)


# --- what the env reports: option_steps, option_discount, option_reward_sum; the episode stats --
class _Script(gym.Env[int, int]):
    """Plays back ``episodes``: lists of ``(obs, reward, terminated, info)``; starts in 0."""

    def __init__(self, episodes: list[list[Any]], n_obs: int = 3) -> None:
        self.episodes = episodes
        self.observation_space = spaces.Discrete(n_obs)
        self.action_space = spaces.Discrete(1)
        self.e = -1
        self.t = 0

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        self.e += 1
        self.t = 0
        return 0, {}

    def step(self, action: int) -> Any:
        obs, r, term, info = self.episodes[self.e][self.t]
        self.t += 1
        return obs, r, term, False, dict(info)


_TWO_EPISODES = [
    [
        (1, 3.0, False, {"option_steps": 2, "option_discount": 0.5, "option_reward_sum": 5.0}),
        (2, 2.0, False, {"option_steps": 3}),  # no discount given: gamma**3; no reward sum: r
        (0, 4.0, True, {"option_reward_sum": 99.0}),  # k = 1: the reward is r
    ],
    [(1, 1.0, True, {})],
]


def _scripted(**kw: Any) -> OptionQLearning:
    args = dict(learning_rate=0.5, gamma=0.9, initial_q=2.0, exploration_rate=0.0, seed=0)
    args.update(kw)
    return OptionQLearning(_Script(_TWO_EPISODES), **args)


def test_eq3_reads_option_steps_and_option_discount_from_the_info() -> None:
    m = _scripted().learn(100, max_episodes=2, log_interval=0)
    # (0 -> 1): target 3 + 0.5 * Q(1) = 4: Q(0) = 2 + 0.5 (4 - 2) = 3
    # (1 -> 2), k = 3 and no discount: 2 + 0.9**3 * 2 = 3.458: Q(1) = 2 + 0.5 * 1.458 = 2.729
    # (2 -> 0), terminal: Q(2) = 2 + 0.5 (4 - 2) = 3; episode 2 (0 -> 1), terminal:
    # Q(0) = 3 + 0.5 (1 - 3) = 2
    np.testing.assert_allclose(m.q_table[:, 0], [2.0, 2.729, 3.0], rtol=0, atol=1e-12)
    assert (m.num_timesteps, m.num_primitive_steps, m.num_episodes) == (4, 7, 2)


def test_episode_statistics_count_primitive_steps_and_undiscounted_rewards() -> None:
    m = _scripted().learn(100, max_episodes=2, log_interval=0)
    assert m.episode_lengths == [6, 1]  # 2 + 3 + 1 primitive steps, then 1
    assert m.episode_decisions == [3, 1]
    # option decisions count info["option_reward_sum"] (r where absent), one-step ones r
    assert m.episode_returns == [5.0 + 2.0 + 4.0, 1.0]
    # sum_t gamma^t r_t: 3 + 0.5 * 2 + (0.5 * 0.9**3) * 4; episode 2 starts at gamma^0
    np.testing.assert_allclose(m.episode_discounted_returns, [4.0 + 0.3645 * 4.0, 1.0])


def test_callbacks_see_the_counts_and_sb3s_locals_at_every_step() -> None:
    from stable_baselines3.common.callbacks import BaseCallback

    class Seen(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.rows: list[Any] = []

        def _on_step(self) -> bool:
            lo = self.locals
            self.rows.append(
                (self.model.num_timesteps, self.model.num_primitive_steps, lo["new_obs"].tolist(),
                 lo["rewards"].tolist(), lo["dones"].tolist(), lo["actions"].tolist())
            )  # fmt: skip
            return True

    seen = Seen()
    _scripted().learn(100, callback=seen, max_episodes=2, log_interval=0)
    assert seen.rows == [
        (1, 2, [1], [3.0], [False], [0]),
        (2, 5, [2], [2.0], [False], [0]),
        (3, 6, [0], [4.0], [True], [0]),
        (4, 7, [1], [1.0], [True], [0]),
    ]


def test_a_function_callback_gets_dicts_and_stopping_mid_episode_resumes_it() -> None:
    calls: list[Any] = []

    def stop_at_once(lo: Any, gl: Any) -> bool:
        calls.append((type(lo), type(gl)))
        return False

    m = _scripted()
    m.learn(100, callback=stop_at_once, log_interval=0)
    assert calls == [(dict, dict)] and m.num_timesteps == 1 and m.episode_lengths == []
    # the next call goes on with the same episode (SB3: learn(reset_num_timesteps=False))
    m.learn(100, max_episodes=1, reset_num_timesteps=False, log_interval=0)
    assert (m.episode_lengths, m.episode_decisions, m.episode_returns) == ([6], [3], [11.0])
    assert m.num_timesteps == 3


def test_after_max_episodes_the_next_learn_starts_a_new_episode() -> None:
    m = _scripted()
    m.learn(100, max_episodes=1, log_interval=0)
    assert (m.num_timesteps, m.num_primitive_steps, m.num_episodes) == (3, 6, 1)
    m.learn(100, max_episodes=1, reset_num_timesteps=False, log_interval=0)
    assert m.episode_lengths == [6, 1] and m.num_timesteps == 4


# --- logging ---------------------------------------------------------------------------------
class _Lengths(gym.Env[int, int]):
    """Episode ``i`` lasts ``lengths[i]`` steps, each paying ``reward``."""

    def __init__(self, lengths: list[int], reward: float = 0.5) -> None:
        self.lengths = lengths
        self.reward = reward
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(1)
        self.e = -1
        self.t = 0

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        self.e += 1
        self.t = 0
        return 0, {}

    def step(self, action: int) -> Any:
        self.t += 1
        return 0, self.reward, self.t >= self.lengths[self.e], False, {}


class _Recorder:
    """An SB3-Logger look-alike that keeps what was recorded, per dump."""

    def __init__(self) -> None:
        self.pending: dict[str, Any] = {}
        self.dumps: list[tuple[int, dict[str, Any]]] = []

    def record(self, key: str, value: Any, exclude: Any = None) -> None:
        self.pending[key] = (value, exclude)

    def dump(self, step: int = 0) -> None:
        self.dumps.append((step, self.pending))
        self.pending = {}


class _Clock:
    def __init__(self, times: list[float]) -> None:
        self.times = iter(times)

    def perf_counter(self) -> float:
        return next(self.times)


def test_logged_values_keys_and_tensorboard_exclusions(monkeypatch: Any) -> None:
    import smile_sb3.tabular as tabular

    m = OptionQLearning(_Lengths([1, 2, 4, 1]), gamma=0.5, stats_window_size=2, seed=0)
    rec = _Recorder()
    m.set_logger(rec)  # type: ignore[arg-type]
    # learn's clock: its start, then one reading per dump: 0.5 s, 1 s, 1.75 s after the start
    monkeypatch.setattr(tabular, "time", _Clock([100.0, 100.5, 101.0, 101.75]))
    m.learn(7, log_interval=1)
    assert [step for step, _ in rec.dumps] == [1, 3, 7]  # dumped at num_timesteps
    tb = "tensorboard"
    last = rec.dumps[-1][1]
    assert last == {
        "rollout/ep_len_mean": ((2 + 4) / 2, None),  # the window: the last 2 episodes
        "rollout/ep_rew_mean": ((1.0 + 2.0) / 2, None),
        "rollout/ep_disc_rew_mean": (((0.5 + 0.25) + (0.5 + 0.25 + 0.125 + 0.0625)) / 2, None),
        "time/episodes": (3, tb),  # as SB3: the counts are not written to TensorBoard
        "time/total_timesteps": (7, tb),
        "time/primitive_steps": (7, None),
        "time/primitive_steps_per_s": (4, None),  # 7 steps in 1.75 s
        "train/exploration_rate": (0.2, None),
        "train/learning_rate": (0.6, None),
    }
    assert [d["rollout/ep_len_mean"][0] for _, d in rec.dumps] == [1.0, 1.5, 3.0]
    assert [d["time/primitive_steps_per_s"][0] for _, d in rec.dumps] == [2, 3, 4]
    # a second call: the rate counts this call's primitive steps over this call's time
    monkeypatch.setattr(tabular, "time", _Clock([200.0, 200.25]))
    m.learn(1, log_interval=1, reset_num_timesteps=False)
    assert rec.dumps[-1][1]["time/primitive_steps_per_s"] == (4, None)  # 1 step in 0.25 s


def test_default_log_interval_and_window_are_100_episodes() -> None:
    m = OptionQLearning(_Lengths([1] * 99 + [101] + [1] * 100), seed=0)
    rec = _Recorder()
    m.set_logger(rec)  # type: ignore[arg-type]
    m.learn(300)
    assert [d["time/episodes"][0] for _, d in rec.dumps] == [100, 200]
    assert rec.dumps[0][1]["rollout/ep_len_mean"][0] == (99 + 101) / 100
    assert rec.dumps[1][1]["rollout/ep_len_mean"][0] == 1.0  # episodes 101-200 only


def test_an_empty_stats_window_logs_zero_means() -> None:
    m = OptionQLearning(_Lengths([1]), stats_window_size=0, seed=0)
    rec = _Recorder()
    m.set_logger(rec)  # type: ignore[arg-type]
    m.learn(1, log_interval=1)
    d = rec.dumps[0][1]
    assert [d[k][0] for k in ("rollout/ep_len_mean", "rollout/ep_rew_mean")] == [0.0, 0.0]
    assert d["rollout/ep_disc_rew_mean"][0] == 0.0


def test_verbose_1_prints_the_log_table_without_a_logger(capsys: Any) -> None:
    OptionQLearning(_Lengths([2]), verbose=1, seed=0).learn(2, log_interval=1)
    out = capsys.readouterr().out
    assert "| rollout/" in out and re.search(r"\n\|     ep_len_mean +\| 2 +\|\n", out)
    OptionQLearning(_Lengths([2]), verbose=0, seed=0).learn(2, log_interval=1)
    assert capsys.readouterr().out == ""


# --- construction, learn's arguments, seeding ------------------------------------------------
def test_defaults_are_the_documented_ones() -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option, OptionSet, OptionsWrapper
    from smile_sb3.tabular import DEFAULT_MECHANISMS

    m = OptionQLearning(ChainEnv(3))
    assert {k: getattr(m, k) for k in DEFAULT_MECHANISMS} == DEFAULT_MECHANISMS
    assert m.initial_q == 0.0 and np.all(m.q_table == 0.0)
    assert (m.num_timesteps, m.num_primitive_steps, m.num_episodes) == (0, 0, 0)
    m.learn(2, reset_num_timesteps=False)  # counted from 0
    assert (m.num_timesteps, m.num_primitive_steps) == (2, 2)
    w = OptionsWrapper(ChainEnv(3), OptionSet(2, 3, options=[Option(np.ones(3, int), 2)]))
    m = OptionQLearning(w)
    assert w.interrupt == m._interrupt_hook and w.record_primitives is True


def test_an_options_wrapper_without_options_gets_no_hooks() -> None:
    from chain_env import ChainEnv

    from smile_sb3 import OptionSet, OptionsWrapper

    w = OptionsWrapper(ChainEnv(3), OptionSet(2, 3))
    OptionQLearning(w, interrupt=True, intra_option=True).learn(5)
    assert w.interrupt is None and w.record_primitives is False


@KINDS
def test_intra_option_false_gives_the_smdp_update_only(kind: str) -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option

    o_a = Option(np.ones(4, dtype=np.int64), 3, None, 2)  # right to 3
    env = _options_env(kind, ChainEnv(4, [0.0, 1.0, 2.0, 3.0]), [o_a], 0.5)
    q = np.zeros((4, 3))
    q[0, 2] = 1.0
    m = _learner(env, q, interrupt=False, intra_option=False)
    m.learn(1)
    expected = q.copy()
    expected[0, 2] = 1.0 + 0.5 * (2.75 - 1.0)  # R = 1 + 0.5 * 2 + 0.25 * 3, max Q(3, .) = 0
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)
    assert env.record_primitives is False
    # the same where the wrapper records the primitive steps anyway
    env = _options_env(kind, ChainEnv(4, [0.0, 1.0, 2.0, 3.0]), [o_a], 0.5)
    env.set_record_primitives(True)
    m = _learner(env, q, interrupt=False, intra_option=False)
    m.learn(1)
    np.testing.assert_allclose(m.q_table, expected, rtol=0, atol=1e-12)


def test_bad_env_messages_name_what_was_given() -> None:
    with pytest.raises(TypeError, match=r"^env must be a gymnasium\.Env \(not a VecEnv\), got str"):
        OptionQLearning("FrozenLake-v1")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^OptionQLearning needs a Discrete action space, got Box"):
        OptionQLearning(gym.make("MountainCarContinuous-v0"))


def test_learn_accepts_zero_steps_and_names_a_bad_max_episodes() -> None:
    m = _scripted()
    assert m.learn(0) is m and (m.num_timesteps, m.num_episodes) == (0, 0)
    with pytest.raises(ValueError, match=r"^max_episodes must be >= 0 or None, got -1$"):
        m.learn(10, max_episodes=-1)


def test_max_episodes_zero_runs_no_episode() -> None:
    m = _scripted()
    m.learn(100, max_episodes=0, log_interval=0)  # "also stop after 0 episodes": nothing runs
    assert (m.num_timesteps, m.num_episodes, m.episode_lengths) == (0, 0, [])


def test_learn_restarts_the_counters_by_default() -> None:
    from chain_env import ChainEnv

    m = OptionQLearning(ChainEnv(3), seed=0)
    m.learn(3)
    m.learn(2)
    assert (m.num_timesteps, m.num_primitive_steps) == (2, 2)


def test_tensorboard_runs_continue_only_without_reset_num_timesteps(tmp_path: Any) -> None:
    from chain_env import ChainEnv

    m = OptionQLearning(ChainEnv(3), seed=0, tensorboard_log=str(tmp_path))
    m.learn(2)
    m.learn(2)
    m.learn(2, reset_num_timesteps=False)  # SB3: goes on writing the latest run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["OptionQLearning_1", "OptionQLearning_2"]


def test_progress_bar_runs_sb3s_progress_bar_callback(monkeypatch: Any) -> None:
    import stable_baselines3.common.callbacks as cbs
    from chain_env import ChainEnv

    steps: list[int] = []

    class Bar(cbs.BaseCallback):
        def _on_step(self) -> bool:
            steps.append(self.num_timesteps)
            return True

    monkeypatch.setattr(cbs, "ProgressBarCallback", Bar)
    OptionQLearning(ChainEnv(3), seed=0).learn(3, progress_bar=True)
    assert steps == [1, 2, 3]


class _RandomStart(gym.Env[int, int]):
    """One-step episodes from a start in {0, 1, 2} drawn from the env's ``np_random``; the
    reward is the start's id."""

    def __init__(self) -> None:
        self.observation_space = spaces.Discrete(3)
        self.action_space = spaces.Discrete(5)
        self.s = 0

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        self.s = int(self.np_random.integers(3))
        return self.s, {}

    def step(self, action: int) -> Any:
        return self.s, float(self.s), True, False, {}


def test_seed_seeds_the_env_once_and_its_action_space() -> None:
    env = _RandomStart()
    m = OptionQLearning(env, seed=7)
    m.learn(10)
    ref = _RandomStart()
    starts = [ref.reset(seed=7)[0]] + [ref.reset()[0] for _ in range(9)]
    assert len(set(starts)) > 1  # (so that seeding every reset would show)
    assert m.episode_returns == [float(s) for s in starts]
    space = spaces.Discrete(5)
    space.seed(7)
    assert [env.action_space.sample() for _ in range(8)] == [space.sample() for _ in range(8)]


def test_learning_in_two_calls_equals_learning_in_one() -> None:
    one = OptionQLearning(_RandomStart(), exploration_rate=0.5, seed=3).learn(7)
    two = OptionQLearning(_RandomStart(), exploration_rate=0.5, seed=3).learn(3)
    two.learn(4, reset_num_timesteps=False)
    assert two.episode_returns == one.episode_returns
    np.testing.assert_array_equal(two.q_table, one.q_table)


def test_the_hook_replacement_warning_is_not_attributed_to_the_library() -> None:
    from chain_env import ChainEnv

    from smile_sb3 import Option, OptionSet, OptionsWrapper

    w = OptionsWrapper(ChainEnv(3), OptionSet(2, 3, options=[Option(np.ones(3, int), 2)]),
                       interrupt=lambda obs, j, k: False)  # fmt: skip
    with pytest.warns(UserWarning, match="replaces the env's interrupt hook") as rec:
        OptionQLearning(w, interrupt=True)
    # stacklevel: the caller's line (here this file; under mutmut a frame of its trampoline)
    assert Path(rec[0].filename).parent.name != "smile_sb3"


# --- save / load -----------------------------------------------------------------------------
def test_the_saved_file_is_canonical_sorted_json_fixed_dates_deflated(tmp_path: Any) -> None:
    import json
    import zipfile

    from chain_env import ChainEnv

    path = OptionQLearning(ChainEnv(3), seed=0).learn(5).save(tmp_path / "m")
    with zipfile.ZipFile(path) as zf:
        infos = zf.infolist()
        data = json.loads(zf.read("data.json"))
    assert [i.filename for i in infos] == ["data.json", "q_table.npy"]
    for i in infos:  # no wall-clock time in the file: the zip epoch, as options files have
        assert i.date_time == (1980, 1, 1, 0, 0, 0) and i.compress_type == zipfile.ZIP_DEFLATED
    assert list(data) == sorted(data)


def test_save_adds_zip_even_where_the_bare_name_exists_and_load_reads_a_bare_name(
    tmp_path: Any,
) -> None:
    from chain_env import ChainEnv

    m = OptionQLearning(ChainEnv(3), seed=0).learn(5)
    (tmp_path / "m").write_text("not mine")
    assert m.save(tmp_path / "m") == tmp_path / "m.zip"  # SB3's convention
    assert (tmp_path / "m").read_text() == "not mine"
    (tmp_path / "m.zip").rename(tmp_path / "renamed")  # an existing file is read as named
    back = OptionQLearning.load(tmp_path / "renamed", env=ChainEnv(3))
    np.testing.assert_array_equal(back.q_table, m.q_table)


def test_load_refuses_pickled_arrays_and_oversized_files_naming_the_path(tmp_path: Any) -> None:
    import io
    import zipfile

    from chain_env import ChainEnv

    from smile_sb3.options import OptionsFileError

    path = OptionQLearning(ChainEnv(3), seed=0).save(tmp_path / "m")
    with zipfile.ZipFile(path) as zf:
        data = zf.read("data.json")
    buf = io.BytesIO()
    np.save(buf, np.array([[0.0, 1.0]] * 3, dtype=object), allow_pickle=True)
    pickled = tmp_path / "pickled.zip"
    with zipfile.ZipFile(pickled, "w") as zf:
        zf.writestr("data.json", data)
        zf.writestr("q_table.npy", buf.getvalue())
    with pytest.raises(ValueError, match=r"pickled\.zip is not a valid OptionQLearning file"):
        OptionQLearning.load(pickled, env=ChainEnv(3))
    big = tmp_path / "big.zip"
    with zipfile.ZipFile(big, "w") as zf:
        for i in range(4097):  # more members than any file smile-sb3 writes
            zf.writestr(f"{i}", b"")
    with pytest.raises(OptionsFileError, match="^" + re.escape(str(big)) + ": holds 4,097"):
        OptionQLearning.load(big, env=ChainEnv(3))


def test_load_restores_an_integer_box_state_table(tmp_path: Any) -> None:
    from chain_env import ChainEnv

    m = OptionQLearning(_BoxObs(ChainEnv(4, [0.0, 1.0, 2.0, 3.0])), exploration_rate=1.0, seed=0)
    m.learn(40)
    back = OptionQLearning.load(m.save(tmp_path / "m"), env=_BoxObs(ChainEnv(4)))
    for x in (3, 1, 2, 0):  # not the order of first sight
        obs = np.array([x])
        assert back.indexer.index(obs) == m.indexer.index(obs)
    np.testing.assert_array_equal(back.q_table, m.q_table)


# --- masks, batches --------------------------------------------------------------------------
class _MaskTableEnv(gym.Env[int, int]):
    """Two states, three actions; a ``mask_table()`` without the ``copy`` argument: action 1
    is unavailable in state 0, action 2 in state 1."""

    def __init__(self) -> None:
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(3)

    def mask_table(self) -> np.ndarray:
        return np.array([[True, False, True], [True, True, False]])

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        super().reset(seed=seed)
        return 0, {}

    def step(self, action: int) -> Any:
        return 1, 0.0, True, False, {}


def test_a_mask_table_without_the_copy_argument_is_used() -> None:
    m = OptionQLearning(_MaskTableEnv(), exploration_rate=0.0)
    m.q_table = np.array([[0.0, 5.0, 1.0], [0.0, 1.0, 5.0]])  # the masked actions look best
    assert m.greedy_policy().tolist() == [2, 1]
    assert m.predict(np.array([0, 1]), deterministic=True)[0].tolist() == [2, 1]


def test_greedy_policy_takes_masks_of_zeros_and_ones() -> None:
    m = OptionQLearning(_MaskTableEnv(), exploration_rate=0.0)
    m.q_table = np.array([[0.0, 5.0, 1.0], [0.0, 1.0, 5.0]])
    masks = np.array([[0, 1, 1], [1, 0, 0]])
    assert m.greedy_policy(masks).tolist() == m.greedy_policy(masks.astype(bool)).tolist()
    assert m.greedy_policy(masks).tolist() == [1, 0]
    # read as truth values, as predict reads action_masks: any nonzero is available (in an
    # unvisited state: the lowest available action)
    m.q_table = np.zeros((2, 3))
    assert m.greedy_policy(np.array([[0, 1, 2], [1, 0, 1]])).tolist() == [1, 0]


def test_predict_explores_for_every_observation_of_a_batch() -> None:
    m = OptionQLearning(_MaskTableEnv(), exploration_rate=1.0, seed=0)
    actions, _ = m.predict(np.array([0, 1, 0, 1, 0]))
    assert actions.shape == (5,)
    assert all(a != {0: 1, 1: 2}[s] for s, a in zip([0, 1, 0, 1, 0], actions.tolist()))


def test_predict_on_a_one_component_tuple_space() -> None:
    class One(_Grid):
        def __init__(self) -> None:
            super().__init__("discrete")
            self.observation_space = spaces.Tuple((spaces.Discrete(3),))

    m = OptionQLearning(One(), exploration_rate=0.0)
    m.q_table = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    assert int(m.predict((1,), deterministic=True)[0]) == 1
    assert m.predict((np.array([0, 1, 2]),), deterministic=True)[0].tolist() == [0, 1, 0]


def test_print_log_table_prints_ints_as_sb3_does() -> None:
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        _print_log_table({"time/total_timesteps": 123456, "time/fps": 1.5})
    assert "| 123456   |" in out.getvalue()  # str(int), not "1.23e+05"


def test_predict_returns_int64_actions_even_for_an_empty_batch() -> None:
    m = OptionQLearning(_MaskTableEnv(), exploration_rate=0.0)
    actions, _ = m.predict(np.zeros(0, dtype=np.int64))
    assert actions.shape == (0,) and actions.dtype == np.int64
    assert m.predict(np.array([0, 1]))[0].dtype == np.int64
