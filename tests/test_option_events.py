"""Events across an option's primitive steps: ``info["option_events"]`` (issue 20).

An env that reports ``info["events"]`` (the Playworld, ``MiniGridState``) says what each
primitive step did; a decision that runs an option takes several primitive steps, and
``OptionsWrapper`` passes on the last step's ``info``. ``info["option_events"]`` lists the
events of every primitive step of the decision, in order; SMILe's babbling counts those, on
the Python path and on the compiled engine.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from smile_sb3 import Option, OptionSet, OptionsWrapper, SMILe


class BellChain(gym.Env[np.int64, np.int64]):
    """States 0..3 on a line, one action (right); arriving in 2 rings a bell, in 3 ends.

    ``info["events"]`` is ``["bell"]`` on the step into state 2 and ``[]`` otherwise. From
    state 0 an option to 3 takes three primitive steps and the bell rings at the second.
    """

    metadata = {"render_modes": []}

    def __init__(self, n_actions: int = 1) -> None:
        self.observation_space = spaces.Discrete(4)
        self.action_space = spaces.Discrete(n_actions)
        self.s = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        super().reset(seed=seed)
        self.s = 0
        return np.int64(0), {"events": []}

    def step(self, action: Any) -> tuple[np.int64, float, bool, bool, dict[str, Any]]:
        self.s = min(3, self.s + 1)
        events = ["bell"] if self.s == 2 else []
        return np.int64(self.s), 0.0, self.s == 3, False, {"events": events}

    def get_state(self) -> int:  # smile_sb3.engine.StateHook: the compiled engine tabulates it
        return self.s

    def set_state(self, state: int) -> None:
        self.s = int(state)


def to_three(n_actions: int = 1, initiation: Any = None) -> Option:
    return Option(
        np.zeros(4, dtype=np.int64), subgoal=3, n_actions=n_actions, initiation=initiation
    )


def test_an_event_at_the_second_of_three_primitive_steps_is_reported() -> None:
    w = OptionsWrapper(BellChain(), OptionSet(1, 4, options=[to_three()]), gamma=0.9)
    w.reset(seed=0)
    obs, _, term, _, info = w.step(1)
    assert int(obs) == 3 and term and info["option_steps"] == 3
    assert info["option_events"] == ["bell"]
    assert info["events"] == []  # the env's own key: the last primitive step's, as before


def test_events_of_a_primitive_step_and_of_an_option_started_later() -> None:
    w = OptionsWrapper(BellChain(), OptionSet(1, 4, options=[to_three()]), gamma=0.9)
    w.reset(seed=0)
    _, _, _, _, info = w.step(0)  # 0 -> 1: nothing
    assert info["option_events"] == [] and info["option_steps"] == 1
    _, _, _, _, info = w.step(1)  # 1 -> 2 -> 3: the bell at the first of two steps
    assert info["option_events"] == ["bell"] and info["option_steps"] == 2
    w.reset(seed=0)
    w.step(0)
    _, _, _, _, info = w.step(0)  # 1 -> 2, a primitive
    assert info["option_events"] == ["bell"] == info["events"]
    # record_primitives takes another code path for primitives
    w.set_record_primitives(True)
    w.reset(seed=0)
    w.step(0)
    _, _, _, _, info = w.step(0)
    assert info["option_events"] == ["bell"]


def test_events_in_order_through_nested_options_and_an_interruption() -> None:
    class TwoBells(BellChain):
        def step(self, action: Any) -> tuple[np.int64, float, bool, bool, dict[str, Any]]:
            obs, r, term, trunc, _ = super().step(action)
            return obs, r, term, trunc, {"events": [f"at {int(obs)}", "tick"]}

    inner = Option(np.zeros(4, dtype=np.int64), subgoal=1, n_actions=1)  # 0 -> 1
    outer = Option(np.array([1, 0, 0, 0]), subgoal=3, n_actions=2)  # calls inner, then right
    w = OptionsWrapper(TwoBells(), OptionSet(1, 4, options=[inner, outer]), gamma=0.9)
    w.reset(seed=0)
    _, _, _, _, info = w.step(2)
    assert info["option_events"] == ["at 1", "tick", "at 2", "tick", "at 3", "tick"]
    # stopped by max_option_steps after two steps: the events of those two
    w = OptionsWrapper(TwoBells(), OptionSet(1, 4, options=[to_three()]), max_option_steps=2)
    w.reset(seed=0)
    _, _, _, _, info = w.step(1)
    assert info["option_stop"] == "cap"
    assert info["option_events"] == ["at 1", "tick", "at 2", "tick"]


def test_no_option_events_key_for_an_env_without_events() -> None:
    from chain_env import ChainEnv

    opts = OptionSet(2, 6, options=[Option(np.ones(6, dtype=np.int64), subgoal=3, n_actions=2)])
    w = OptionsWrapper(ChainEnv(), opts)
    w.reset(seed=0)
    assert "option_events" not in w.step(2)[4]
    assert "option_events" not in w.step(1)[4]


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_babbling_counts_the_events_inside_options(engine: str) -> None:
    """Every babbling episode passes state 2 once, by a primitive or inside the option from 0
    (chosen at random): the bell counts once per episode whatever the choices."""
    agent = SMILe(
        BellChain(),
        seed=0,
        engine=engine,
        babbling_episodes=40,
        babbling_episode_steps=10,
    )
    agent.options = OptionSet(1, 4, options=[to_three(initiation=[True, False, False, False])])
    from smile_sb3.smile import IterationRecord

    record = IterationRecord(iteration=1)
    agent.babble(0, record)
    assert record.engines["babbling"] == engine
    assert record.events == {"bell": 40}
