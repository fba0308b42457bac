"""Interruption: the OptionsWrapper hook, option_stop, the primitive record, and the learner."""

from __future__ import annotations

import numpy as np
import pytest
from chain_env import ChainEnv
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.vec_env import DummyVecEnv

from smile_sb3 import Option, OptionSet, OptionsWrapper
from smile_sb3.wrappers.options_wrapper import PrimitiveTransition


def right(subgoal: int, n: int = 6, n_actions: int = 2) -> Option:
    return Option(np.ones(n, dtype=np.int64), subgoal=subgoal, n_actions=n_actions)


def chain(options: list[Option], **kw) -> OptionsWrapper:
    env = ChainEnv(rewards=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    return OptionsWrapper(env, OptionSet(2, 6, options=options), gamma=0.5, **kw)


# --- the wrapper ---------------------------------------------------------------------------
def test_hook_asked_after_each_step_and_partial_transition() -> None:
    calls: list[tuple[int, int, int]] = []

    def hook(obs, option_id, steps):
        calls.append((int(obs), option_id, steps))
        return int(obs) == 2

    w = chain([right(5)], interrupt=hook)
    w.reset(seed=0)
    obs, r, term, trunc, info = w.step(2)
    # 0 -> 1 -> 2, stopped at 2: never asked before the first step
    assert calls == [(1, 0, 1), (2, 0, 2)]
    assert int(obs) == 2 and not term and not trunc
    assert info["option_steps"] == 2 and r == pytest.approx(1.0 + 0.5 * 2.0)
    assert info["option_discount"] == pytest.approx(0.25)
    assert info["option_stop"] == "interrupt" and info["option_interrupted"] is True
    assert info["option_reward_sum"] == pytest.approx(3.0)


def test_hook_not_asked_where_the_option_terminates_or_the_cap_stops() -> None:
    calls: list[int] = []
    w = chain([right(3)], interrupt=lambda o, j, k: calls.append(k) or False, max_option_steps=5)
    w.reset(seed=0)
    *_, info = w.step(2)
    assert calls == [1, 2] and info["option_stop"] == "termination"  # not asked at state 3
    assert info["option_interrupted"] is False
    calls.clear()
    w = chain([right(5)], interrupt=lambda o, j, k: calls.append(k) or True, max_option_steps=1)
    w.reset(seed=0)
    *_, info = w.step(2)
    assert calls == [] and info["option_stop"] == "cap" and info["option_steps"] == 1


def test_option_stop_for_every_reason() -> None:
    w = chain([right(4)])
    w.reset(seed=0)
    assert w.step(1)[4]["option_stop"] == "primitive"
    assert w.step(2)[4]["option_stop"] == "termination"
    env = OptionsWrapper(
        TimeLimit(ChainEnv(), max_episode_steps=2), OptionSet(2, 6, options=[right(5)]), gamma=0.5
    )
    env.reset(seed=0)
    assert env.step(2)[4]["option_stop"] == "episode_end"
    w = chain([right(5)], max_option_steps=2)
    w.reset(seed=0)
    assert w.step(2)[4]["option_stop"] == "cap"
    w = chain([right(5)])
    w.set_interrupt_states([1])
    w.reset(seed=0)
    *_, info = w.step(2)
    assert info["option_stop"] == "interrupt" and info["option_steps"] == 1
    # precedence: the episode ends at the subgoal -> "episode_end"
    env2 = OptionsWrapper(ChainEnv(terminal=3), OptionSet(2, 6, options=[right(3)]), gamma=0.5)
    env2.reset(seed=0)
    *_, term, _, info = env2.step(2)
    assert term and info["option_stop"] == "episode_end" and info["option_interrupted"] is False
    # precedence: the cap and the subgoal in the same state -> "termination"
    w = chain([right(2)], max_option_steps=2)
    w.reset(seed=0)
    assert w.step(2)[4]["option_stop"] == "termination"


def test_hook_asked_inside_a_called_option_with_the_top_level_id() -> None:
    o1 = right(3)  # right until 3
    o2 = Option(np.array([2, 2, 2, 1, 1, 1]), subgoal=5, n_actions=3)  # calls o1 in 0-2
    calls: list[tuple[int, int, int]] = []
    w = chain([o1, o2], interrupt=lambda o, j, k: calls.append((int(o), j, k)) or False)
    w.reset(seed=0)
    *_, info = w.step(3)
    assert calls == [(1, 1, 1), (2, 1, 2), (3, 1, 3), (4, 1, 4)]
    assert info["option_steps"] == 5 and info["option_stop"] == "termination"


def test_record_primitives_lists_steps_and_option_stack() -> None:
    o1 = right(2)
    o2 = Option(np.array([2, 2, 1, 1, 1, 1]), subgoal=4, n_actions=3)
    w = chain([o1, o2], record_primitives=True)
    w.reset(seed=0)
    *_, info = w.step(3)
    assert info["primitive_transitions"] == [
        PrimitiveTransition(0, 1, 1.0, 1, False, (1, 0)),
        PrimitiveTransition(1, 1, 2.0, 2, False, (1, 0)),
        PrimitiveTransition(2, 1, 3.0, 3, False, (1,)),
        PrimitiveTransition(3, 1, 4.0, 4, False, (1,)),
    ]
    *_, info = w.step(0)
    assert info["primitive_transitions"] == [PrimitiveTransition(4, 0, 3.0, 3, False, ())]
    w.set_record_primitives(False)
    assert "primitive_transitions" not in w.step(0)[4]


def test_set_interrupt_through_env_method() -> None:
    venv = DummyVecEnv([lambda: chain([right(5)])])
    venv.reset()
    venv.env_method("set_interrupt", lambda o, j, k: k >= 3)
    _, _, _, infos = venv.step(np.array([2]))
    assert infos[0]["option_steps"] == 3 and infos[0]["option_stop"] == "interrupt"
    venv.env_method("set_interrupt", None)
    venv.env_method("set_record_primitives", True)
    _, _, _, infos = venv.step(np.array([0]))
    assert len(infos[0]["primitive_transitions"]) == 1


def test_bad_interrupt_arguments() -> None:
    with pytest.raises(TypeError, match="interrupt must be a callable"):
        chain([right(5)], interrupt=3)
    with pytest.raises(TypeError, match="record_primitives must be True or False"):
        chain([right(5)], record_primitives="yes")
    w = chain([right(5)])
    with pytest.raises(TypeError, match="interrupt must be a callable"):
        w.set_interrupt("no")
    with pytest.raises(TypeError, match="record_primitives"):
        w.set_record_primitives(None)


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped")
def test_env_checker_with_hook_and_record() -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(chain([right(5)], interrupt=lambda o, j, k: False, record_primitives=True),
              skip_render_check=True)


# --- the learner: OptionQLearning(interrupt=True) ----------------------------------------------
def test_learner_interrupts_where_another_action_is_worth_more() -> None:
    from smile_sb3 import OptionQLearning

    w = chain([right(5)])
    model = OptionQLearning(w, learning_rate=1.0, exploration_rate=0.0, gamma=0.5, seed=0,
                            interrupt=True, tie_break="first")
    assert w.interrupt == model._interrupt_hook
    q = np.zeros((6, 3))
    q[0, 2] = 10.0  # start the option in 0
    q[1] = [0.0, 0.0, 0.0]  # a tie at 1: no interruption
    q[2] = [1.0, 0.0, 0.0]  # Q(2, o) = 0 < 1 = Q(2, left): interrupted on arrival in 2
    model.q_table = q
    infos: list[dict] = []
    model.learn(1, callback=lambda lo, gl: infos.append(lo["infos"][0]) or True)
    assert infos[0]["option_stop"] == "interrupt" and infos[0]["option_steps"] == 2
    assert model.num_primitive_steps == 2
    # partial SMDP transition: R = 1 + 0.5 * 2, discount 0.5**2, bootstrap max Q(2, .) = 1
    assert model.q_table[0, 2] == pytest.approx(1.0 + 0.5 * 2.0 + 0.25 * 1.0)


def test_learner_interrupts_outside_the_initiation_set() -> None:
    from smile_sb3 import OptionQLearning

    init = np.array([True, True, False, False, False, False])
    opt = Option(np.ones(6, dtype=np.int64), subgoal=5, initiation=init, n_actions=2)
    w = chain([opt])
    model = OptionQLearning(w, learning_rate=1.0, exploration_rate=0.0, gamma=0.5, seed=0,
                            interrupt=True)
    q = np.zeros((6, 3))
    q[0, 2] = 10.0
    q[2, 2] = 50.0  # never read: the option cannot start in 2, its value there is -inf
    model.q_table = q
    model.learn(1)
    assert model.num_primitive_steps == 2  # stopped in 2, the first state outside I
    assert model.q_table[2, 2] == 50.0
    assert model.q_table[0, 2] == pytest.approx(1.0 + 0.5 * 2.0 + 0.25 * 0.0)


def test_learner_without_interrupt_runs_options_to_the_end() -> None:
    from smile_sb3 import OptionQLearning

    w = chain([right(5)])
    model = OptionQLearning(w, learning_rate=1.0, exploration_rate=0.0, gamma=0.5, seed=0,
                            interrupt=False)
    q = np.zeros((6, 3))
    q[0, 2] = 10.0
    q[2] = [1.0, 0.0, 0.0]
    model.q_table = q
    model.learn(1)
    assert model.num_primitive_steps == 5 and w.interrupt is None


def test_learner_replaces_a_user_hook_with_a_warning_and_keeps_it_otherwise() -> None:
    from smile_sb3 import OptionQLearning

    def mine(obs, j, k):
        return False

    w = chain([right(5)], interrupt=mine)
    OptionQLearning(w, gamma=0.5, seed=0, interrupt=False)
    assert w.interrupt is mine
    with pytest.warns(UserWarning, match="replaces the env's interrupt hook"):
        model = OptionQLearning(w, gamma=0.5, seed=0, interrupt=True)
    assert w.interrupt == model._interrupt_hook


def test_subgoal_reward_wrapper_rewrites_the_reward_sum_and_the_record() -> None:
    from smile_sb3 import SubgoalRewardWrapper

    w = SubgoalRewardWrapper(chain([right(5)], record_primitives=True), subgoal=2,
                             intrinsic_reward=10.0, extrinsic_weight=0.5)
    w.reset(seed=0)
    _, r, term, _, info = w.step(2)  # interrupted on arrival in the subgoal 2
    assert term and info["option_steps"] == 2
    assert r == pytest.approx(0.5 * (1.0 + 0.5 * 2.0) + 10.0 * 0.5)
    assert info["option_reward_sum"] == pytest.approx(0.5 * 3.0 + 10.0)
    assert [t.reward for t in info["primitive_transitions"]] == [0.5, 1.0 + 10.0]
