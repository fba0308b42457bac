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
