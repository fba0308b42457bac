"""The wrappers' documented behaviour that their mutation run (issue 25) showed unchecked.

OptionsWrapper (SMDP steps, stop reasons, the interrupt hook, masks, recorded primitives, events),
SubgoalRewardWrapper (the intrinsic reward and its checks), OneHotObservation and MiniGridState.
Every value is worked out by hand on ``ChainEnv`` (states 0..5, action 0 left, 1 right, arriving in
``s`` pays ``rewards[s]``) or on small MiniGrid layouts.
"""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from chain_env import ChainEnv
from gymnasium import spaces

from smile_sb3 import Option, OptionSet, OptionsWrapper, StateIndexer, SubgoalRewardWrapper
from smile_sb3.wrappers import OneHotObservation, UnavailableOptionError
from smile_sb3.wrappers.options_wrapper import OptionActionSpace, PrimitiveTransition

REWARDS = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]


def right(subgoal: int, n_actions: int = 2, **kw: Any) -> Option:
    """An option that moves right until ``subgoal``."""
    return Option(np.ones(6, dtype=np.int64), subgoal=subgoal, n_actions=n_actions, **kw)


def wrap(options: list[Option], env: gym.Env | None = None, **kw: Any) -> OptionsWrapper:
    env = ChainEnv(rewards=list(REWARDS)) if env is None else env
    w = OptionsWrapper(env, OptionSet(2, 6, options=options), **kw)
    w.reset(seed=0)
    return w


class EventChain(ChainEnv):
    """ChainEnv that reports ``info["events"]`` (``["at s"]``, and ``[]`` in state 2), numpy
    scalars for reward and flags, and, optionally, its own ``info["action_mask"]``."""

    def __init__(self, mask: bool = False, **kw: Any) -> None:
        super().__init__(rewards=list(REWARDS), **kw)
        self.mask = mask

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = super().reset(seed=seed, options=options)
        if self.mask:
            info["action_mask"] = np.array([0, 1], dtype=np.int8)
        return obs, info

    def step(self, action):
        obs, r, term, trunc, info = super().step(action)
        info["events"] = [] if self.s == 2 else [f"at {self.s}"]
        if self.mask:
            info["action_mask"] = np.array([1, 1], dtype=np.int8)
        return obs, np.float32(r), np.bool_(term), np.bool_(trunc), info


class BoxChain(ChainEnv):
    """ChainEnv observed as an integer ``Box`` of shape ``(1,)`` (a growing state table)."""

    def __init__(self) -> None:
        super().__init__(rewards=list(REWARDS))
        self.observation_space = spaces.Box(0, 5, (1,), np.int64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = super().reset(seed=seed, options=options)
        return np.array([int(obs)]), info

    def step(self, action):
        obs, *rest = super().step(action)
        return (np.array([int(obs)]), *rest)


# --- OptionsWrapper: construction ------------------------------------------------------------
def test_options_wrapper_defaults_gamma_095_and_a_cap_of_1000_steps() -> None:
    w = OptionsWrapper(ChainEnv())
    w.reset(seed=0)
    assert w.gamma == 0.95 and w.max_option_steps == 1000 and w.record_primitives is False
    assert w.interrupt is None and w.options.n_actions == 2 and w.action_space.n == 2
    assert w.step(1)[4]["option_discount"] == 0.95 and "primitive_transitions" not in w.step(1)[4]
    stuck = Option(np.zeros(6, dtype=np.int64), subgoal=5, n_actions=2)  # always left
    _, _, _, _, info = wrap([stuck]).step(2)
    assert info["option_steps"] == 1000 and info["option_stop"] == "cap"


def test_options_wrapper_records_its_constructor_arguments_in_the_spec() -> None:
    w = OptionsWrapper(gym.make("FrozenLake-v1"), None, gamma=0.9, max_option_steps=5,
                       record_primitives=True)  # fmt: skip
    spec = w.spec.additional_wrappers[-1]
    assert spec.name == "OptionsWrapper"
    assert spec.kwargs == {"gamma": 0.9, "max_option_steps": 5, "record_primitives": True}


def test_options_wrapper_argument_checks_name_the_argument() -> None:
    with pytest.raises(TypeError, match="env must be a gymnasium.Env, got int"):
        OptionsWrapper(3)  # type: ignore[arg-type]
    for bad in (True, 2.5, "3", 0, -1):
        with pytest.raises(ValueError, match=r"max_option_steps must be an int >= 1 or None"):
            OptionsWrapper(ChainEnv(), max_option_steps=bad)  # type: ignore[arg-type]
    w = OptionsWrapper(ChainEnv(), max_option_steps=np.int64(3))
    assert w.max_option_steps == 3 and type(w.max_option_steps) is int
    assert OptionsWrapper(ChainEnv(), max_option_steps=1).max_option_steps == 1
    with pytest.raises(TypeError, match="indexer must be a StateIndexer or None, got dict"):
        OptionsWrapper(ChainEnv(), indexer={})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="options must be an OptionSet or None, got list"):
        OptionsWrapper(ChainEnv(), [right(3)])  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"interrupt must be a callable .* got int"):
        OptionsWrapper(ChainEnv(), interrupt=3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="record_primitives must be True or False, got 1"):
        OptionsWrapper(ChainEnv(), record_primitives=1)  # type: ignore[arg-type]
    assert OptionsWrapper(ChainEnv(), record_primitives=np.bool_(True)).record_primitives is True
    ix = StateIndexer(spaces.Discrete(6))
    assert OptionsWrapper(ChainEnv(), indexer=ix).indexer is ix
    with pytest.raises(ValueError, match="^options have 5 states; this env has 6$"):
        OptionsWrapper(ChainEnv(), OptionSet(2, 5))


def test_reset_passes_seed_and_options_to_the_env() -> None:
    w = OptionsWrapper(ChainEnv(), OptionSet(2, 6, options=[right(5)]))
    obs, _ = w.reset(seed=0, options={"start": 3})
    assert int(obs) == 3 and w.state == 3
    assert int(w.step(2)[0]) == 5


def test_no_cap_lets_an_option_run_until_the_episode_ends() -> None:
    stuck = Option(np.zeros(6, dtype=np.int64), subgoal=5, n_actions=2)
    env = gym.wrappers.TimeLimit(ChainEnv(), max_episode_steps=1200)
    _, _, _, trunc, info = wrap([stuck], env, max_option_steps=None).step(2)
    assert info["option_steps"] == 1200 and trunc is True and info["option_stop"] == "episode_end"


def test_a_growing_table_is_loaded_from_the_options_and_masks_come_from_the_options() -> None:
    # the options' indexer saw [0] then [2] then [1]: the wrapper numbers them alike
    sig = {"kind": "box", "space": str(BoxChain().observation_space), "table": [[0], [2], [1]]}
    init = np.array([True, False, True])
    opt = Option(np.ones(3, dtype=np.int64), subgoal=1, n_actions=2, initiation=init)
    second = Option(np.zeros(3, dtype=np.int64), subgoal=0, n_actions=3,
                    initiation=np.array([False, True, False]))  # fmt: skip
    w = OptionsWrapper(BoxChain(), OptionSet(2, 3, indexer=sig, options=[opt, second]))
    assert w.indexer.n_states == 3 and w.indexer.index(np.array([2])) == 1
    assert w.mask_table() is None and w.mask_table(copy=False) is None
    plain = OptionsWrapper(BoxChain())  # no options: an empty table, nothing to load
    assert plain.indexer.n_states == 0 and plain.options.n_actions == 2
    w.reset(seed=0)
    assert w.state == 0 and w.action_masks().tolist() == [True, True, True, False]
    w.step(1)  # [1]: state 2
    assert w.state == 2 and w.action_masks().tolist() == [True, True, True, False]
    w.step(1)  # [2]: state 1, the subgoal (not in the initiation set)
    assert w.state == 1 and w.action_masks().tolist() == [True, True, False, True]
    assert w.action_masks().dtype == bool  # "bool array of shape (n_actions,)"
    w.step(1)  # [3]: a new state 3, beyond the option's table
    assert w.state == 3 and w.action_masks().tolist() == [True, True, False, False]
    _, _, _, _, info = w.step(0)  # back to [2]
    assert w.action_masks().tolist() == [True, True, False, True]
    assert "action_mask" not in info


# --- OptionsWrapper: state, masks, availability ----------------------------------------------
def test_state_and_masks_need_a_reset() -> None:
    w = OptionsWrapper(ChainEnv(), OptionSet(2, 6, options=[right(3)]))
    with pytest.raises(RuntimeError, match=r"call reset\(\) before asking for the state"):
        _ = w.state
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
        w.action_masks()


def test_mask_table_is_read_only_and_copies_on_request() -> None:
    init = np.array([True, True, False, False, True, True])
    w = wrap([right(3, initiation=init)])
    own = w.mask_table(copy=False)
    assert own is w.mask_table(copy=False) and own.flags.writeable is False
    assert own[:, 2].tolist() == [True, True, False, False, True, True]
    assert own[:, :2].all()
    copy = w.mask_table()
    assert copy is not own and copy.flags.writeable and (copy == own).all()
    masks = w.action_masks()
    masks[:] = False  # a copy: the wrapper's masks are unchanged
    assert w.action_masks().tolist() == [True, True, True]


def test_availability_pads_with_unavailable_options_and_truncates() -> None:
    init = np.array([True, False, True, False, True, False])
    second = right(4, n_actions=3, initiation=np.array([False, True, True, False, False, False]))
    w = wrap([right(5, initiation=init), second])
    assert w.availability(8).tolist() == [
        [True, True, s in (0, 2, 4), s in (1, 2)] for s in range(8)
    ]  # fmt: skip
    assert w.availability(2).tolist() == [[True, True, True, False], [True, True, False, True]]
    assert w.availability(np.int64(1)).shape == (1, 4)
    assert w.mask_table().tolist() == w.availability(6).tolist()
    w.step(1)
    assert w.action_masks().tolist() == [True, True, False, True]


def test_action_space_samples_only_available_actions() -> None:
    init = np.array([False, True, True, True, True, False])
    w = wrap([right(5, initiation=init)])
    assert isinstance(w.action_space, OptionActionSpace)
    w.action_space.seed(0)
    assert {int(w.action_space.sample()) for _ in range(60)} == {0, 1}  # state 0: no option
    w.step(1)
    assert {int(w.action_space.sample()) for _ in range(60)} == {0, 1, 2}
    # an explicit mask or probability is the caller's, not the wrapper's
    assert {int(w.action_space.sample(mask=np.array([0, 0, 1], np.int8))) for _ in range(9)} == {2}
    w.reset(seed=0)
    prob = np.array([0.0, 0.0, 1.0])
    assert {int(w.action_space.sample(probability=prob)) for _ in range(9)} == {2}


def test_action_space_before_reset_and_pickled_samples_like_discrete() -> None:
    init = np.array([False] * 6)
    w = OptionsWrapper(ChainEnv(), OptionSet(2, 6, options=[right(5, initiation=init)]))
    w.action_space.seed(0)
    assert {int(w.action_space.sample()) for _ in range(60)} == {0, 1, 2}  # no state yet
    space = OptionActionSpace(3, lambda: np.array([True, False, False]), seed=0)
    copy = pickle.loads(pickle.dumps(space))  # the lambda does not travel (it cannot pickle)
    assert copy._mask_fn is None and copy.n == 3
    copy.seed(0)
    assert {int(copy.sample()) for _ in range(60)} == {0, 1, 2}
    assert {int(space.sample()) for _ in range(20)} == {0}  # the original keeps its masks
    assert {int(OptionActionSpace(3, lambda: None).sample()) for _ in range(60)} == {0, 1, 2}
    # seed= seeds the space like Discrete's
    seeded, plain = OptionActionSpace(50, None, seed=3), spaces.Discrete(50, seed=3)
    assert [int(seeded.sample()) for _ in range(8)] == [int(plain.sample()) for _ in range(8)]


# --- OptionsWrapper: the SMDP step ----------------------------------------------------------
def test_option_step_reports_its_stop_reason_reward_sum_and_discount() -> None:
    # termination at the subgoal 3: rewards 1, 2, 3
    _, r, _, _, info = wrap([right(3)], gamma=0.5).step(2)
    assert r == 1 + 0.5 * 2 + 0.25 * 3 and info["option_reward_sum"] == 6.0
    assert info["option_discount"] == 0.125 and info["option_steps"] == 3
    assert info["option_stop"] == "termination" and info["option_interrupted"] is False
    assert info["option"] == 0
    # the cap: 2 steps of an option to 5
    _, r, _, _, info = wrap([right(5)], gamma=0.5, max_option_steps=2).step(2)
    assert (r, info["option_steps"], info["option_stop"]) == (2.0, 2, "cap")
    assert info["option_interrupted"] is True and info["option_reward_sum"] == 3.0
    # an interrupt state
    w = wrap([right(5)], gamma=0.5)
    w.set_interrupt_states([2])
    _, r, _, _, info = w.step(2)
    assert (r, info["option_steps"], info["option_stop"]) == (2.0, 2, "interrupt")
    assert info["option_interrupted"] is True and w.state == 2
    w.set_interrupt_states(None)  # cleared: the option runs on to its subgoal
    _, _, _, _, info = w.step(2)
    assert info["option_steps"] == 3 and info["option_stop"] == "termination"
    # the episode's end
    env = ChainEnv(rewards=list(REWARDS), terminal=2)
    _, _, term, trunc, info = wrap([right(5)], env).step(2)
    assert (term, trunc, info["option_stop"], info["option_interrupted"]) == (
        True, False, "episode_end", True
    )  # fmt: skip


def test_stop_reason_precedence_episode_end_termination_cap_interrupt() -> None:
    env = ChainEnv(rewards=list(REWARDS), terminal=3)
    info = wrap([right(3)], env).step(2)[4]  # terminated at the subgoal
    assert info["option_stop"] == "episode_end" and info["option_interrupted"] is False
    info = wrap([right(3)], max_option_steps=3).step(2)[4]  # the cap reached at the subgoal
    assert info["option_stop"] == "termination" and info["option_interrupted"] is False
    w = wrap([right(5)], max_option_steps=2)
    w.set_interrupt_states([2])  # cap and interrupt state at once
    assert w.step(2)[4]["option_stop"] == "cap"
    w = wrap([right(3)])
    w.set_interrupt_states([3])  # an interrupt state that is the subgoal
    info = w.step(2)[4]
    assert info["option_stop"] == "termination" and info["option_interrupted"] is False


def test_an_extra_termination_state_stops_the_option_short_of_its_subgoal() -> None:
    term = np.array([False, False, True, False, False, False])
    _, _, _, _, info = wrap([right(5, termination=term)]).step(2)
    assert info["option_steps"] == 2 and info["option_stop"] == "termination"
    assert info["option_interrupted"] is True  # it did not reach its own subgoal


def test_call_and_return_the_caller_picks_again_where_the_callee_ended() -> None:
    # o1: right to 3; o2 (subgoal 2): calls o1 in states 0-1, left elsewhere. o2's own beta is
    # checked only when o1 returns: o2 passes its subgoal 2 inside o1, then steps back to it
    o1 = right(3)
    o2 = Option(np.array([2, 2, 0, 0, 0, 0]), subgoal=2, n_actions=3)
    w = wrap([o1, o2], gamma=0.5, record_primitives=True)
    obs, r, _, _, info = w.step(3)
    assert int(obs) == 2 and info["option_steps"] == 4 and info["option"] == 1
    assert r == 1 + 0.5 * 2 + 0.25 * 3 + 0.125 * 2 and info["option_reward_sum"] == 8.0
    assert info["option_stop"] == "termination" and info["option_interrupted"] is False
    assert info["primitive_transitions"] == [
        PrimitiveTransition(0, 1, 1.0, 1, False, (1, 0)),
        PrimitiveTransition(1, 1, 2.0, 2, False, (1, 0)),
        PrimitiveTransition(2, 1, 3.0, 3, False, (1, 0)),
        PrimitiveTransition(3, 0, 2.0, 2, False, (1,)),
    ]
    assert all(type(t) is PrimitiveTransition for t in info["primitive_transitions"])


class SeesObs(Option):
    """A tabular option that records the observation it is given with each state."""

    seen: list[tuple[int, Any]]

    def act(self, state: int, obs: Any = None) -> int:
        self.seen.append((state, obs))
        return super().act(state, obs)


def test_an_option_is_given_the_state_and_the_current_observation() -> None:
    opt = SeesObs(np.ones(6, dtype=np.int64), subgoal=3, n_actions=2)
    opt.seen = []
    env = BoxChain()
    sig = {"kind": "box", "space": str(env.observation_space), "table": [[0], [1], [2], [3]]}
    w = OptionsWrapper(env, OptionSet(2, 4, indexer=sig, options=[opt]))
    w.reset(seed=0)
    w.step(2)
    assert [(s, o.tolist()) for s, o in opt.seen] == [(0, [0]), (1, [1]), (2, [2])]


def test_a_called_option_outside_its_initiation_set_names_the_caller_and_the_state() -> None:
    o1 = right(5, initiation=np.array([False, True, True, True, True, True]))
    o2 = Option(np.full(6, 2), subgoal=4, n_actions=3, name="caller")
    w = wrap([o1, o2])
    message = "^option 'caller' called option 0 in state 0, outside its initiation set"
    with pytest.raises(UnavailableOptionError, match=message):
        w.step(3)


def test_an_interrupt_state_stops_the_whole_call_stack() -> None:
    o1 = right(4)
    o2 = Option(np.array([2, 2, 2, 2, 1, 1]), subgoal=5, n_actions=3)
    w = wrap([o1, o2])
    w.set_interrupt_states([np.int64(2)])
    obs, _, _, _, info = w.step(3)
    assert int(obs) == 2 and info["option_steps"] == 2 and info["option_stop"] == "interrupt"


def test_interrupt_hook_is_asked_after_each_step_but_not_where_the_option_ends() -> None:
    calls: list[tuple[int, int, int]] = []

    def hook(obs: Any, option_id: int, steps: int) -> bool:
        calls.append((int(obs), option_id, steps))
        return False

    w = wrap([right(4)], interrupt=hook)
    w.step(1)  # a primitive: never asked
    assert calls == []
    w.reset(seed=0)
    info = w.step(2)[4]
    # not before the first step, not in state 4 where the option terminates
    assert calls == [(1, 0, 1), (2, 0, 2), (3, 0, 3)] and info["option_stop"] == "termination"
    calls.clear()
    w = wrap([right(5)], interrupt=hook, max_option_steps=3)
    w.step(2)
    assert calls == [(1, 0, 1), (2, 0, 2)]  # the step that reaches the cap is not asked
    calls.clear()
    w = wrap([right(5)], ChainEnv(rewards=list(REWARDS), terminal=3), interrupt=hook)
    w.step(2)
    assert calls == [(1, 0, 1), (2, 0, 2)]  # nor the one that ends the episode
    calls.clear()
    # inside a called option the hook is asked with the top-level option's id
    o2 = Option(np.array([2, 2, 2, 2, 1, 1]), subgoal=5, n_actions=3)
    w = wrap([right(4), o2], interrupt=hook)
    w.step(3)
    assert calls == [(1, 1, 1), (2, 1, 2), (3, 1, 3), (4, 1, 4)]


def test_interrupt_hook_true_stops_with_the_partial_transition() -> None:
    w = wrap([right(5)], gamma=0.5, interrupt=lambda obs, j, k: k >= 2)
    obs, r, _, _, info = w.step(2)
    assert int(obs) == 2 and r == 2.0 and info["option_steps"] == 2
    assert info["option_stop"] == "interrupt" and info["option_interrupted"] is True
    w.set_interrupt(None)
    assert w.interrupt is None
    assert w.step(2)[4]["option_steps"] == 3
    with pytest.raises(TypeError, match=r"interrupt must be a callable .* got str"):
        w.set_interrupt("no")  # type: ignore[arg-type]


def test_a_hook_with_bind_wrapper_is_bound_to_the_wrapper() -> None:
    class Hook:
        def __init__(self) -> None:
            self.bound: list[Any] = []

        def bind_wrapper(self, wrapper: Any) -> None:
            self.bound.append(wrapper)

        def __call__(self, obs: Any, option_id: int, steps: int) -> bool:
            return False

    first = Hook()
    w = OptionsWrapper(ChainEnv(), interrupt=first)
    assert first.bound == [w]
    second = Hook()
    w.set_interrupt(second)
    assert second.bound == [w] and w.interrupt is second

    class NotBindable:
        bind_wrapper = None  # an attribute, not a method: ignored

        def __call__(self, obs: Any, option_id: int, steps: int) -> bool:
            return False

    w.set_interrupt(NotBindable())


def test_set_record_primitives_switches_the_key_on_and_checks_its_flag() -> None:
    w = wrap([right(3)])
    assert "primitive_transitions" not in w.step(2)[4]
    w.set_record_primitives(True)
    assert w.record_primitives is True
    w.reset(seed=0)
    assert len(w.step(2)[4]["primitive_transitions"]) == 3
    w.set_record_primitives(False)
    assert "primitive_transitions" not in w.step(1)[4]
    with pytest.raises(TypeError, match="record_primitives must be True or False, got 'on'"):
        w.set_record_primitives("on")  # type: ignore[arg-type]


def test_recorded_primitive_step_lists_its_transition_and_the_usual_keys() -> None:
    w = wrap([right(5)], EventChain(terminal=1), gamma=0.5, record_primitives=True)
    w.step(1)  # state 1, terminal
    w.reset(seed=0)
    obs, r, term, trunc, info = w.step(0)  # left in state 0: stays
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    assert info["primitive_transitions"] == [PrimitiveTransition(0, 0, 0.0, 0, False, ())]
    assert type(info["primitive_transitions"][0]) is PrimitiveTransition
    assert (info["option_steps"], info["option_discount"], info["option"]) == (1, 0.5, -1)
    assert info["option_interrupted"] is False and info["option_stop"] == "primitive"
    assert info["option_reward_sum"] == 0.0 and info["option_events"] == ["at 0"]
    assert info["option_events"] is not info["events"] and "action_mask" not in info
    obs, r, term, trunc, info = w.step(1)  # into the terminal state 1
    assert (int(obs), r, term, w.state) == (1, 1.0, True, 1)
    assert info["primitive_transitions"] == [PrimitiveTransition(0, 1, 1.0, 1, True, ())]
    assert info["action_mask"].tolist() == [True, True, True]
    assert info["action_mask"].flags.writeable is False
    # an env with its own mask: replaced by the wrapper's on every recorded step
    w = wrap([right(5)], EventChain(mask=True), record_primitives=True)
    info = w.step(1)[4]
    assert info["action_mask"].tolist() == [True, True, True]
    assert info["primitive_action_mask"].tolist() == [1, 1]
    # after a recorded primitive step, sample() still reads the masks of the state reached
    init = np.array([True, False, True, True, True, True])
    w = wrap([right(5, initiation=init)], record_primitives=True)
    w.step(1)
    w.action_space.seed(0)
    assert {int(w.action_space.sample()) for _ in range(60)} == {0, 1}


def test_primitive_step_reports_events_types_and_the_final_mask() -> None:
    w = wrap([right(5)], EventChain(terminal=1), gamma=0.5)
    obs, r, term, trunc, info = w.step(0)
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    assert info["option_events"] == ["at 0"] and info["option_events"] is not info["events"]
    assert info["option_reward_sum"] == 0.0 and info["option_stop"] == "primitive"
    assert info["option_interrupted"] is False and "action_mask" not in info
    _, r, term, _, info = w.step(1)
    assert (r, term) == (1.0, True) and info["action_mask"].tolist() == [True, True, True]
    env = gym.wrappers.TimeLimit(ChainEnv(), max_episode_steps=1)
    _, _, _, trunc, info = wrap([right(5)], env).step(0)
    assert trunc is True and info["action_mask"].tolist() == [True, True, True]
    assert "option_events" not in wrap([right(5)]).step(0)[4]  # the env reports no events


def test_option_events_join_every_primitive_steps_events() -> None:
    w = wrap([right(4)], EventChain())
    obs, r, term, trunc, info = w.step(2)
    assert info["option_events"] == ["at 1", "at 3", "at 4"] and info["events"] == ["at 4"]
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    w.reset(seed=0)
    w.step(1)
    info = w.step(2)[4]  # from 1: the first step's events are [] (state 2)
    assert info["option_events"] == ["at 3", "at 4"]
    assert "option_events" not in wrap([right(4)]).step(2)[4]


def test_option_step_over_an_env_with_its_own_mask_and_the_final_mask() -> None:
    init = np.array([True, True, True, False, True, True])
    w = OptionsWrapper(EventChain(mask=True, terminal=5), OptionSet(2, 6, options=[right(3,
                       initiation=init)]))  # fmt: skip
    _, info = w.reset(seed=0)
    assert info["action_mask"].tolist() == [True, True, True]
    assert info["primitive_action_mask"].tolist() == [0, 1]
    _, _, _, _, info = w.step(2)  # to 3, where the option is not available
    assert info["action_mask"].tolist() == [True, True, False]
    assert info["primitive_action_mask"].tolist() == [1, 1]
    _, _, _, _, info = w.step(1)
    assert info["action_mask"].tolist() == [True, True, True]
    # an env that already reports a primitive_action_mask keeps it
    w = OptionsWrapper(ChainEnv())
    info = {"action_mask": np.array([0, 1]), "primitive_action_mask": "mine"}
    w.reset(seed=0)
    w._own_mask(info)
    assert info["primitive_action_mask"] == "mine" and info["action_mask"].tolist() == [1, 1]
    # a terminating option step gives the final state's mask
    env = ChainEnv(rewards=list(REWARDS), terminal=2)
    _, _, term, _, info = wrap([right(5, initiation=init)], env).step(2)
    assert term is True and info["action_mask"].tolist() == [True, True, True]
    assert "action_mask" not in wrap([right(5)]).step(2)[4]  # not at a plain option end
    env = gym.wrappers.TimeLimit(ChainEnv(), max_episode_steps=3)
    _, _, term, trunc, info = wrap([right(5, initiation=init)], env).step(2)
    assert (term, trunc) == (False, True) and info["action_mask"].tolist() == [True, True, False]
    env = gym.wrappers.TimeLimit(ChainEnv(), max_episode_steps=1)
    _, _, term, trunc, info = wrap([right(5)], env, record_primitives=True).step(1)
    assert (term, trunc) == (False, True) and info["action_mask"].tolist() == [True, True, True]


def test_step_checks_the_action() -> None:
    w = wrap([right(3)])
    with pytest.raises(ValueError, match=r"action must be in \[0, 3\), got -1"):
        w.step(-1)
    with pytest.raises(ValueError, match=r"action must be in \[0, 3\), got 3"):
        w.step(3)
    with pytest.raises(ValueError, match="integer action id, got 0.5"):
        w.step(0.5)
    assert int(w.step(np.int64(1))[0]) == 1 and int(w.step(np.array(2))[0]) == 3
    w.reset(seed=0)
    w.step(1)
    w.step(1)
    w.step(1)  # state 3, the subgoal: not in the option's initiation set
    with pytest.raises(UnavailableOptionError, match=r"option 0 \(action 2, 'to_3'\)"):
        w.step(2)


# --- SubgoalRewardWrapper --------------------------------------------------------------------
def test_subgoal_wrapper_records_its_arguments_and_checks_them() -> None:
    w = SubgoalRewardWrapper(gym.make("FrozenLake-v1"), subgoal=3, intrinsic_reward=2,
                             terminate_at_subgoal=False, extrinsic_weight=0.5)  # fmt: skip
    assert w.spec.additional_wrappers[-1].kwargs == {
        "subgoal": 3, "intrinsic_reward": 2, "terminate_at_subgoal": False,
        "extrinsic_weight": 0.5,
    }  # fmt: skip
    assert type(w.intrinsic_reward) is float and type(w.extrinsic_weight) is float
    assert w.intrinsic_reward == 2.0 and w.terminate_at_subgoal is False and w.subgoal == 3
    with pytest.raises(TypeError, match="env must be a gymnasium.Env, got str"):
        SubgoalRewardWrapper("env")  # type: ignore[arg-type]
    for name in ("intrinsic_reward", "extrinsic_weight"):
        with pytest.raises(TypeError, match=f"{name} must be a number, got True"):
            SubgoalRewardWrapper(ChainEnv(), **{name: True})
        with pytest.raises(TypeError, match=f"{name} must be a number, got '1'"):
            SubgoalRewardWrapper(ChainEnv(), **{name: "1"})
        for bad in (float("nan"), float("inf"), np.float32("-inf")):
            with pytest.raises(ValueError, match=f"{name} must be finite"):
                SubgoalRewardWrapper(ChainEnv(), **{name: bad})
        assert getattr(SubgoalRewardWrapper(ChainEnv(), **{name: np.float32(0.5)}), name) == 0.5


def test_set_subgoal_checks_and_sets_the_interrupt_states() -> None:
    inner = OptionsWrapper(ChainEnv(), OptionSet(2, 6, options=[right(5)]))
    w = SubgoalRewardWrapper(inner, subgoal=np.int64(3))
    assert w.subgoal == 3 and type(w.subgoal) is int and inner._interrupt == frozenset({3})
    w.set_subgoal(None)
    assert w.subgoal is None and inner._interrupt == frozenset()
    w.set_subgoal(0)
    assert w.subgoal == 0 and inner._interrupt == frozenset({0})
    w.set_subgoal(5)
    assert w.subgoal == 5
    for bad in (True, np.bool_(False), 2.0, "3"):
        with pytest.raises(TypeError, match="subgoal must be an int state id or None"):
            w.set_subgoal(bad)  # type: ignore[arg-type]
    for bad in (6, -1):
        with pytest.raises(ValueError, match=rf"subgoal must be a state id in \[0, 6\), got {bad}"):
            w.set_subgoal(bad)
    assert w.subgoal == 5  # unchanged by a refusal
    # a growing table takes any state id (the state may not have been seen yet)
    box = SubgoalRewardWrapper(BoxChain(), subgoal=7)
    assert box.subgoal == 7
    # no OptionsWrapper below: nothing to interrupt, no error
    assert SubgoalRewardWrapper(ChainEnv(), subgoal=2).subgoal == 2


def test_subgoal_reward_over_options_is_discounted_by_gamma_to_the_k_minus_1() -> None:
    inner = OptionsWrapper(ChainEnv(rewards=list(REWARDS)), OptionSet(2, 6, options=[right(5)]),
                           gamma=0.5, record_primitives=True)  # fmt: skip
    w = SubgoalRewardWrapper(inner, subgoal=3, intrinsic_reward=4.0, extrinsic_weight=0.5)
    w.reset(seed=0)
    obs, r, term, trunc, info = w.step(2)  # interrupted on arrival at 3, after 3 steps
    assert int(obs) == 3 and term is True and trunc is False
    assert info["reward_intrinsic"] == 4.0 * 0.5**2 and info["reward_extrinsic"] == 2.75
    assert r == 0.5 * 2.75 + 1.0 and info["subgoal_reached"] is True
    assert info["option_reward_sum"] == 0.5 * 6.0 + 4.0  # undiscounted
    assert [t.reward for t in info["primitive_transitions"]] == [0.5, 1.0, 1.5 + 4.0]
    assert [t.next_state for t in info["primitive_transitions"]] == [1, 2, 3]
    w.reset(seed=0)
    obs, r, term, _, info = w.step(1)  # one primitive step, not at the subgoal
    assert (r, term, info["reward_intrinsic"], info["subgoal_reached"]) == (0.5, False, 0.0,
                                                                           False)  # fmt: skip
    assert info["option_reward_sum"] == 0.5
    assert info["primitive_transitions"][0].reward == 0.5


def test_subgoal_reward_without_options_and_without_the_subgoal() -> None:
    w = SubgoalRewardWrapper(ChainEnv(rewards=list(REWARDS)), subgoal=None, extrinsic_weight=2.0)
    w.reset(seed=0)
    _, r, term, _, info = w.step(1)
    assert (r, term, info["reward_intrinsic"], info["subgoal_reached"]) == (2.0, False, 0.0,
                                                                           False)  # fmt: skip
    assert "option_reward_sum" not in info and "primitive_transitions" not in info
    w.set_subgoal(2)
    _, r, term, _, info = w.step(1)
    assert (r, term, info["reward_intrinsic"]) == (4.0 + 1.0, True, 1.0)


class StepsNoGamma(gym.Wrapper):
    """Reports ``option_steps = 3`` on every step, with no ``gamma`` attribute anywhere."""

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = self.env.step(action)
        return obs, r, term, trunc, {**info, "option_steps": 3, "option_reward_sum": float(r)}


def test_subgoal_reward_is_undiscounted_where_no_gamma_is_known() -> None:
    w = SubgoalRewardWrapper(StepsNoGamma(ChainEnv(rewards=list(REWARDS))), subgoal=1,
                             intrinsic_reward=3.0)  # fmt: skip
    w.reset(seed=0)
    _, r, _, _, info = w.step(1)
    assert info["reward_intrinsic"] == 3.0 and r == 4.0 and info["option_reward_sum"] == 4.0


def test_subgoal_reward_returns_python_types_and_passes_truncation_on() -> None:
    w = SubgoalRewardWrapper(EventChain(), subgoal=4, terminate_at_subgoal=False)
    w.reset(seed=0)
    _, r, term, trunc, info = w.step(1)
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    assert type(info["reward_extrinsic"]) is float and type(info["subgoal_reached"]) is bool
    w = SubgoalRewardWrapper(gym.wrappers.TimeLimit(ChainEnv(), max_episode_steps=1), subgoal=4)
    w.reset(seed=0)
    _, _, term, trunc, _ = w.step(1)
    assert (term, trunc) == (False, True)


class ChainWithGamma(ChainEnv):
    """A ChainEnv with a ``gamma`` attribute whose steps report no ``option_steps``."""

    gamma = 0.5


def test_a_step_without_option_steps_is_one_primitive_step_undiscounted() -> None:
    w = SubgoalRewardWrapper(ChainWithGamma(rewards=list(REWARDS)), subgoal=1, intrinsic_reward=3.0)
    w.reset(seed=0)
    _, r, _, _, info = w.step(1)
    assert info["reward_intrinsic"] == 3.0 and r == 4.0


# --- OneHotObservation -----------------------------------------------------------------------
def test_one_hot_uses_the_given_indexer_and_records_no_arguments() -> None:
    env = gym.make("FrozenLake-v1")
    ix = StateIndexer(env.observation_space)
    w = OneHotObservation(env, indexer=ix)
    assert w.indexer is ix and w.n_states == 16 and type(w.n_states) is int
    assert w.observation_space == spaces.Box(0.0, 1.0, (16,), np.float32)
    assert w.spec.additional_wrappers[-1].kwargs == {}
    obs = w.observation(np.int64(5))
    assert obs.dtype == np.float32 and obs.tolist() == [float(s == 5) for s in range(16)]
    with pytest.raises(TypeError, match="indexer must be a StateIndexer or None, got int"):
        OneHotObservation(env, indexer=3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"fixed-size state table; the observation space Box"):
        OneHotObservation(BoxChain())


# --- MiniGridState ---------------------------------------------------------------------------
# minigrid is an optional extra (in the dev extra): without it this whole file is skipped, as
# test_minigrid.py is
minigrid = pytest.importorskip("minigrid")

from minigrid.core.grid import Grid  # noqa: E402
from minigrid.core.mission import MissionSpace  # noqa: E402
from minigrid.core.world_object import Ball, Box, Door, Key, Wall  # noqa: E402
from minigrid.minigrid_env import MiniGridEnv  # noqa: E402
from test_minigrid import Tiny, tiny  # noqa: E402  (its 7x4 world: key, locked door, goal, box)

from smile_sb3.wrappers import MiniGridState  # noqa: E402
from smile_sb3.wrappers.minigrid import (  # noqa: E402
    DEVELOP_MAX_STEPS,
    is_minigrid_id,
    make_minigrid,
    plot_minigrid_states,
)


class Open3(MiniGridEnv):
    """A 3x3 floor with no outer wall and a blue ball at (2, 2); the agent at (0, 0) facing down."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "open"), width=3, height=3,
            max_steps=10, see_through_walls=True, agent_view_size=3, **kwargs,
        )  # fmt: skip

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.put_obj(Ball("blue"), 2, 2)
        self.agent_pos, self.agent_dir = (0, 0), 1
        self.mission = "open"


L, R, F, PICK, TOGGLE = 0, 1, 2, 3, 4  # Tiny's actions with actions="auto"
PLAN = [PICK, F, F, TOGGLE, R, TOGGLE, L, F, F]  # key, door, box, goal (test_minigrid.py)


def test_is_minigrid_id_needs_the_prefix_or_the_minigrid_module() -> None:
    assert is_minigrid_id("BabyAI-GoToObj-v0") and is_minigrid_id("minigrid.envs:Anything")
    assert not is_minigrid_id(None) and not is_minigrid_id(3)  # type: ignore[arg-type]
    assert not is_minigrid_id("minigridx:MiniGrid") and not is_minigrid_id("minigrid")
    assert not is_minigrid_id("other:MiniGrid-FourRooms-v0") and not is_minigrid_id("minigrid.x")
    assert is_minigrid_id("minigrid:a:b")  # the module is what comes before the first colon


def test_make_minigrid_splits_the_adapters_arguments_from_gym_makes() -> None:
    env = make_minigrid("MiniGrid-Empty-5x5-v0", actions="all", fixed_layout=3, start=(2, 1),
                        objects=False, skip_obs=False, max_steps=40, size=6)  # fmt: skip
    assert env.unwrapped.width == 6 and env.unwrapped.max_steps == 40  # size went to gym.make
    assert env.action_space.n == 7 and env.fixed_layout == 3 and env.start == (2, 1)
    assert env.track_objects is False and env.skip_obs is False and env.goal is None
    dev = make_minigrid("MiniGrid-Empty-5x5-v0", develop=True, goal=(3, 3), max_steps=50)
    assert dev.goal == (3, 3) and dev.unwrapped.max_steps == 50  # the caller's values win
    assert make_minigrid("MiniGrid-Empty-5x5-v0").unwrapped.max_steps == 100  # MiniGrid's own
    dev = make_minigrid("MiniGrid-Empty-5x5-v0", develop=True)
    assert dev.goal is False and dev.unwrapped.max_steps == DEVELOP_MAX_STEPS == 1000


def test_start_and_goal_cells_are_checked_and_taken_as_ints() -> None:
    env = tiny(start=np.array([2, 2, 3]), goal=[1, 2])
    assert env.start == (2, 2, 3) and env.goal == (1, 2)
    obs, _ = env.reset(seed=0)
    assert obs.tolist()[:3] == [1, 1, 3] and env.unwrapped.agent_dir == 3
    assert env.unwrapped.grid.get(1, 2).type == "goal" and env.unwrapped.grid.get(5, 1) is None
    goal = env.unwrapped.grid.get(1, 2)
    assert goal.init_pos == goal.cur_pos == (1, 2)
    obs, _ = tiny(start=(2, 2)).reset(seed=0)
    assert obs.tolist()[:3] == [1, 1, 0]  # the layout's direction (right) kept
    assert tiny(start=(1, 1, np.int64(0))).start == (1, 1, 0)
    for bad in ((1,), (1, 1, 0, 0), "ab", 5):
        with pytest.raises(TypeError, match=r"start must be a cell \(x, y\) or \(x, y, dir"):
            tiny(start=bad)
    for bad in ((1.0, 1), (True, 1), (1, 1, 0.0)):
        with pytest.raises(TypeError, match="start must hold ints"):
            tiny(start=bad)
    for d in (-1, 4):
        with pytest.raises(ValueError, match="start's direction must be 0-3"):
            tiny(start=(1, 1, d))
    assert tiny(start=(1, 1, 3)).start == (1, 1, 3)
    with pytest.raises(TypeError, match=r"goal must be a cell \(x, y\) of ints"):
        tiny(goal=(1, 2, 0))
    for bad in ((-1, 1), (1, -1), (7, 1), (1, 4)):
        with pytest.raises(ValueError, match="lies outside the 7x4 grid"):
            tiny(goal=bad)
        with pytest.raises(ValueError, match="lies outside the 7x4 grid"):
            tiny(start=bad)
    assert tiny(goal=None).goal is None and tiny(goal=False).goal is False


def test_actions_by_name_or_numpy_id_and_the_refusals() -> None:
    assert tiny(actions="navigation").primitive_actions == (0, 1, 2)
    assert tiny(actions="all").primitive_actions == tuple(range(7))
    assert tiny(actions=("forward", np.int64(0))).primitive_actions == (2, 0)
    assert tiny(actions=[6]).action_names == ("done",)
    for bad in (True, -1, 7, "jump", 2.0):
        with pytest.raises(ValueError, match="is not a MiniGrid action"):
            tiny(actions=[bad])
    for bad in (5, None, ()):
        with pytest.raises(TypeError, match="non-empty list of MiniGrid actions"):
            tiny(actions=bad)


def test_skip_obs_choice_and_its_check() -> None:
    class Plain(gym.Wrapper):
        pass

    assert not MiniGridState(Plain(Tiny())).skip_obs  # an unknown wrapper may read the image
    assert MiniGridState(Plain(Tiny()), skip_obs=True).skip_obs
    assert not MiniGridState(Tiny(), skip_obs=False).skip_obs
    assert MiniGridState(gym.wrappers.RecordEpisodeStatistics(Tiny())).skip_obs
    assert MiniGridState(gym.wrappers.TimeLimit(Tiny(), 5)).skip_obs
    assert MiniGridState(gym.wrappers.TimeLimit(Plain(Tiny()), 5)).skip_obs is False
    with pytest.raises(TypeError, match="skip_obs must be True, False or None, got 1"):
        MiniGridState(Tiny(), skip_obs=1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="env must be a gymnasium.Env, got str"):
        MiniGridState("MiniGrid-Empty-5x5-v0")  # type: ignore[arg-type]


def test_skipped_observation_is_a_fresh_copy_for_the_first_two_steps_then_shared() -> None:
    env = tiny()
    env.reset(seed=0)
    u = env.unwrapped
    seen = []
    real_step = type(u).step

    def spy(self: Any, action: Any) -> Any:
        out = real_step(self, action)
        seen.append(out[0])
        return out

    type(u).step = spy
    try:
        for _ in range(4):
            env.step(L)
    finally:
        type(u).step = real_step
    assert seen[0] is not seen[1] and seen[0]["image"] is not seen[1]["image"]
    assert seen[0] is not env._dummy_obs and seen[1] is not env._dummy_obs
    assert seen[2] is seen[3] is env._dummy_obs
    assert "gen_obs" not in vars(u)


def test_components_without_outer_wall_unlocked_doors_and_boxes_with_positions() -> None:
    env = MiniGridState(Open3(), actions="all")
    assert env.offset == 0 and env.grid_shape == (3, 3)
    assert env.component_names == ("x", "y", "dir", "carrying", "pos:blue ball")
    assert env.observation_space.nvec.tolist() == [3, 3, 4, 2, 10]
    obs, _ = env.reset(seed=0)
    assert obs.tolist() == [0, 0, 1, 0, 8] and env.n_states == 3 * 3 * 4 * 2 * 10
    assert env.state_cell(int(np.ravel_multi_index(obs, env._nvec))) == (0, 0)
    unlocked = MiniGridState(Tiny(door_locked=False))
    assert unlocked.component_names[3:] == ("carrying", "door@4,1", "box@3,2")
    assert unlocked.observation_space.nvec.tolist()[4] == 2  # open or closed only
    obs, _ = unlocked.reset(seed=0)
    assert obs.tolist() == [0, 0, 0, 0, 1, 0]
    # with positions observed, an opened box is seen by its position, not a box component
    every = tiny(actions="all", objects=True)
    assert "box@3,2" not in every.component_names and every.track_objects
    assert not tiny(actions="all", objects=False).track_objects
    assert tiny(objects=True).track_objects and not tiny().track_objects


def test_state_cell_is_row_and_column_of_the_agent() -> None:
    env = tiny()
    ix = StateIndexer(env.observation_space)
    s = ix.index(np.array([3, 1, 2, 0, 2, 0]))  # agent at x = 4, y = 2
    assert env.state_cell(s) == (2, 4) and env.state_cell(np.int64(s)) == (2, 4)


def test_reset_seed_seeds_the_env_generator_and_no_seed_keeps_it() -> None:
    env = tiny()
    env.reset(seed=7)
    rng = np.random.default_rng(7)
    assert env.unwrapped.np_random.integers(10**9) == rng.integers(10**9)
    env.reset()  # no seed: the generator goes on (the layout's seed does not replace it)
    assert env.unwrapped.np_random.integers(10**9) == rng.integers(10**9)
    env.reset(seed=7)
    assert env.unwrapped.np_random.integers(10**9) == np.random.default_rng(7).integers(10**9)
    drawn = MiniGridState(Tiny(), fixed_layout=None)  # MiniGrid's own seeding
    drawn.reset(seed=7)
    fresh = Tiny()
    fresh.reset(seed=7)
    assert drawn.unwrapped.np_random.integers(10**9) == fresh.np_random.integers(10**9)


def test_step_checks_the_action_and_needs_a_reset() -> None:
    env = tiny()
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before step\(\)"):
        env.step(0)
    env.reset(seed=0)
    for bad in (-1, 5, True, 1.5, "0", None):
        with pytest.raises(ValueError, match=r"action must be an int in \[0, 5\) \(actions left"):
            env.step(bad)
    obs, *_ = env.step(np.int64(1))
    assert obs.tolist()[2] == 1


def test_events_drop_close_and_goal_only_on_moving_onto_it() -> None:
    env = tiny()
    env.reset(seed=0)
    for a in PLAN:
        env.step(a)  # on the goal, facing the east wall
    obs, r, term, _, info = env.step(F)  # forward into the wall: still on the goal
    assert info["events"] == [] and r == 0.0 and term is False
    assert env.step(L)[4]["events"] == []  # turning on the goal
    every = tiny(actions="all")  # MiniGrid's ids
    every.reset(seed=0)
    every.step(3)  # pickup the key
    every.step(1)  # face down
    assert every.step(4)[4]["events"] == ["drop yellow key"]
    assert every.step(3)[4]["events"] == ["pickup yellow key"]


def test_goal_cell_reward_and_other_successes_pay_nothing() -> None:
    env = tiny(goal=(3, 1))
    env.reset(seed=0)
    _, r, term, _, info = env.step(PICK)
    assert (r, term, info["events"]) == (0.0, False, ["pickup yellow key"])
    env.step(F)
    _, r, term, _, info = env.step(F)
    assert info["events"] == ["goal"] and term is True and r == pytest.approx(1 - 0.9 * 3 / 100)


def test_set_state_with_tracked_objects_refuses_impossible_places() -> None:
    env = tiny(actions="all")  # x, y, dir, carrying, door, pos: key, box, ball (10: off the grid)
    env.reset(seed=0)
    cases = [
        ([0, 0, 0, 1, 2, 1, 7, 10], "the yellow key is carried and also on the grid"),
        ([0, 0, 0, 0, 2, 1, 7, 2], "the blue ball is on the grid and also inside its box"),
        ([0, 0, 0, 3, 2, 1, 7, 10], "the blue ball is carried and also inside its box"),
        ([0, 0, 0, 0, 2, 1, 10, 10], "the blue ball is nowhere"),
        ([0, 0, 0, 0, 2, 1, 10, 3], r"the blue ball would lie on the yellow door at 4,1"),
        ([0, 0, 0, 0, 2, 0, 7, 10], "the yellow key would lie under the agent"),
        ([0, 0, 0, 0, 2, 1, 1, 10], "the red box would lie on the yellow key at 2,1"),
    ]
    for state, match in cases:
        with pytest.raises(ValueError, match=match):
            env.set_state(state)
    # the box opened, its ball on the floor at (3, 1); the box carried with its ball inside
    for state in ([0, 0, 0, 0, 2, 1, 10, 2], [0, 0, 0, 2, 2, 1, 10, 10]):
        env.set_state(state)
        assert env.get_state().tolist() == state
    env.set_state([0, 0, 0, 0, 2, 1, 10, 2])
    u = env.unwrapped
    assert u.grid.get(3, 1).type == "ball" and u.grid.get(3, 2) is None
    assert u.grid.get(3, 1).cur_pos == (3, 1)
    with pytest.raises(ValueError, match="state must be an observation"):
        env.set_state(np.array([0, 0, 0, 0, 2, 1, 7, 10], dtype=np.float64))


def test_set_state_sets_agent_carrying_doors_and_restarts_the_step_count() -> None:
    env = tiny()
    env.reset(seed=0)
    for a in (R, L, R):
        env.step(a)
    u = env.unwrapped
    assert u.step_count == 3
    env.set_state([2, 0, 2, 1, 0, 1])  # at (3, 1) facing left, holding the key, door and box open
    assert u.step_count == 0 and tuple(u.agent_pos) == (3, 1) and u.agent_dir == 2
    assert u.carrying is not None and u.carrying.type == "key" and u.carrying.cur_pos == (-1, -1)
    door = u.grid.get(4, 1)
    assert door.is_open and not door.is_locked
    assert u.grid.get(3, 2).type == "ball" and u.grid.get(2, 1) is None
    env.set_state([0, 0, 0, 0, 1, 0])  # the door closed (unlocked), the box closed
    assert not door.is_open and not door.is_locked and u.carrying is None
    box = u.grid.get(3, 2)
    assert box.type == "box" and box.contains is not None and box.contains.type == "ball"
    assert u.grid.get(2, 1).type == "key" and u.grid.get(2, 1).cur_pos == (2, 1)
    env.set_state([0, 0, 0, 0, 2, 0])
    assert door.is_locked and not door.is_open
    # stepping on from a set state: the door opens with the key in hand
    env.set_state([2, 0, 0, 1, 2, 0])
    _, _, _, _, info = env.step(TOGGLE)
    assert info["events"] == ["unlock yellow door", "open yellow door"]


def test_describe_names_every_component() -> None:
    env = tiny()
    assert env.describe([2, 1, 1, 3, 0, 1]) == {
        "agent": (3, 2), "dir": "down", "carrying": "blue ball", "door@4,1": "open",
        "box@3,2": "opened",
    }  # fmt: skip
    assert env.describe(np.array([0, 0, 2, 0, 1, 0])) == {
        "agent": (1, 1), "dir": "left", "carrying": None, "door@4,1": "closed", "box@3,2": "closed",
    }  # fmt: skip
    every = tiny(actions="all")
    assert every.describe([0, 0, 3, 0, 2, 1, 10, 2]) == {
        "agent": (1, 1), "dir": "up", "carrying": None, "door@4,1": "locked",
        "yellow key": (2, 1), "red box": None, "blue ball": (3, 1),
    }  # fmt: skip
    assert MiniGridState(Open3(), actions="navigation").describe([2, 1, 0]) == {
        "agent": (2, 1), "dir": "right"
    }  # fmt: skip


def test_set_goal_keeps_the_old_goal_on_a_refusal_and_needs_a_reset() -> None:
    env = tiny(goal=False)
    env.reset(seed=0)
    for bad, error in (((0, 0), ValueError), (True, ValueError), ("x", TypeError)):
        with pytest.raises(error):
            env.set_goal(bad)
        assert env.goal is False
        env.step(L)  # still reset: a refused goal changes nothing
    env.set_goal((3, 1))
    assert env.goal == (3, 1)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(L)
    env.reset(seed=0)
    assert env.unwrapped.grid.get(3, 1).type == "goal"
    env.set_goal(None)
    env.reset(seed=0)
    assert env.unwrapped.grid.get(5, 1).type == "goal"


def test_free_cells_leave_out_the_start_cell() -> None:
    assert tiny(start=(1, 2)).free_cells() == [(1, 1), (3, 1), (5, 1), (2, 2)]
    assert tiny(start=(2, 2, 1)).free_cells() == [(1, 1), (3, 1), (5, 1), (1, 2)]


def test_plot_minigrid_states_draws_a_star_an_arrow_and_a_label_per_state(tmp_path: Any) -> None:
    """Each state: a red star at its agent cell's centre, a white arrow 0.45 tiles long in its
    direction, a label above (number and what the agent carries, the doors, the boxes); the
    figure 6 inches wide, MiniGrid's frame without highlight, no ticks; the saved PNG at 110 dpi.
    """
    from matplotlib.figure import Figure

    env = tiny()
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before plot_minigrid_states"):
        plot_minigrid_states(env, [0])
    env.reset(seed=0)
    ix = StateIndexer(env.observation_space)
    states = [
        ix.index([0, 0, 0, 0, 2, 0]),  # (1, 1) facing right, empty-handed (a state id)
        np.array([1, 1, 1, 1, 2, 0]),  # (2, 2) facing down with the key (an observation)
        [2, 0, 2, 3, 0, 1],  # (3, 1) facing left with the ball
        np.int64(ix.index([3, 0, 3, 0, 0, 0])),  # (4, 1) facing up
    ]
    fig = plot_minigrid_states(gym.wrappers.TimeLimit(env, 10), states, path=tmp_path / "a.png")
    ax = fig.axes[0]
    assert tuple(fig.get_size_inches()) == pytest.approx((6, 6 * 4 / 7))
    frame = env.unwrapped.get_frame(highlight=False, tile_size=32)
    assert (np.asarray(ax.images[0].get_array()) == frame).all()
    assert list(ax.get_xticks()) == [] and list(ax.get_yticks()) == [] and ax.get_title() == ""
    cells, dirs = [(1, 1), (2, 2), (3, 1), (4, 1)], [(1, 0), (0, 1), (-1, 0), (0, -1)]
    centres = [((x + 0.5) * 32, (y + 0.5) * 32) for x, y in cells]
    assert len(ax.lines) == 4
    for line, (cx, cy) in zip(ax.lines, centres):
        assert (list(line.get_xdata()), list(line.get_ydata())) == ([cx], [cy])
        assert line.get_marker() == "*" and line.get_color() == "red"
        assert line.get_markersize() == 18 and line.get_markeredgecolor() == "white"
    arrows, labels = ax.texts[0::2], ax.texts[1::2]
    for ann, (cx, cy), (dx, dy) in zip(arrows, centres, dirs):
        assert ann.get_text() == "" and tuple(ann.xyann) == (cx, cy)
        assert tuple(ann.xy) == pytest.approx((cx + dx * 0.45 * 32, cy + dy * 0.45 * 32))
        assert ann.arrowprops == {"arrowstyle": "->", "color": "white", "lw": 1.5}
    assert [t.get_text() for t in labels] == [
        "0: empty-handed, door@4,1 locked, box@3,2 closed",
        "1: carrying yellow key, door@4,1 locked, box@3,2 closed",
        "2: carrying blue ball, door@4,1 open, box@3,2 opened",
        "3: empty-handed, door@4,1 open, box@3,2 closed",
    ]
    for ann, (cx, cy) in zip(labels, centres):
        assert tuple(ann.xy) == pytest.approx((cx, cy - 0.55 * 32))
        assert ann.get_color() == "white" and ann.get_fontsize() == 7
        assert ann.get_ha() == "center" and ann.get_va() == "bottom"
        box = ann.get_bbox_patch()
        assert box.get_facecolor() == pytest.approx((0, 0, 0, 0.6)) and box.get_linewidth() == 0
        assert box.get_boxstyle().pad == 0.15 and type(box.get_boxstyle()).__name__ == "Round"
    import matplotlib.image

    png = matplotlib.image.imread(tmp_path / "a.png")
    assert png.shape[:2] == (round(6 * 4 / 7 * 110), 660)
    # an axes of the caller's, labels of the caller's, a title, another tile size
    own = Figure()
    ax = own.subplots()
    out = plot_minigrid_states(env, [states[1]], ["key"], ax=ax, title="T", tile_size=8)
    assert out is own and ax.texts[1].get_text() == "key"
    assert ax.get_title() == "T" and ax.title.get_fontsize() == 9
    assert np.asarray(ax.images[0].get_array()).shape == (4 * 8, 7 * 8, 3)
    assert list(ax.lines[0].get_xdata()) == [2.5 * 8]
    assert tuple(ax.texts[0].xy) == pytest.approx((20.0, 20.0 + 0.45 * 8))
    nav = MiniGridState(Tiny(), actions="navigation")
    nav.reset(seed=0)
    fig = plot_minigrid_states(nav, [0], tile_size=8)
    assert [t.get_text() for t in fig.axes[0].texts[1::2]] == ["0"]  # nothing else to say


class LavaStrip(MiniGridEnv):
    """A 5x3 walled strip: the agent at (1, 1) facing right, lava at (2, 1)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "lava"), width=5, height=3,
            max_steps=10, **kwargs,
        )  # fmt: skip

    def _gen_grid(self, width: int, height: int) -> None:
        from minigrid.core.world_object import Lava

        self.grid = Grid(width, height)
        self.grid.wall_rect(0, 0, width, height)
        self.put_obj(Lava(), 2, 1)
        self.agent_pos, self.agent_dir = (1, 1), 0
        self.mission = "lava"


def test_lava_still_ends_the_episode_without_a_goal_or_with_a_moved_one() -> None:
    for goal in (False, (3, 1), None):
        env = MiniGridState(LavaStrip(), goal=goal)
        env.reset(seed=0)
        _, r, term, _, info = env.step(2)  # forward into the lava
        assert (r, term, info["events"]) == (0.0, True, []), goal


def test_a_carried_object_that_was_not_in_the_layout_is_an_error() -> None:
    env = tiny()
    env.reset(seed=0)
    env.unwrapped.carrying = Key("red")  # e.g. made by the env during the episode
    with pytest.raises(RuntimeError, match="carries a red key that was not in the layout"):
        env.get_state()


def test_start_on_the_goal_tile_or_where_the_goal_was_removed() -> None:
    for goal in (None, False):
        obs, _ = tiny(start=(5, 1), goal=goal).reset(seed=0)
        assert obs.tolist()[:2] == [4, 0]
    with pytest.raises(ValueError, match=r"start \(2, 1\) is a key cell"):
        tiny(start=(2, 1))


class TwoOfEach(MiniGridEnv):
    """An 8x4 world with two doors and two boxes::

    x: 0 1 2 3 4 5 6 7
    y0 W W W W W W W W
    y1 W A . R . B . W      A agent (facing right), R red door (closed), B blue door (locked)
    y2 W g p W W W W W      g green box (empty), p purple box holding a blue key
    y3 W W W W W W W W
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "two"), width=8, height=4,
            max_steps=100, **kwargs,
        )  # fmt: skip

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.grid.wall_rect(0, 0, width, height)
        for x in range(3, 7):
            self.grid.set(x, 2, Wall())
        self.put_obj(Door("red"), 3, 1)
        self.put_obj(Door("blue", is_locked=True), 5, 1)
        self.put_obj(Box("green"), 1, 2)
        self.put_obj(Box("purple", contains=Key("blue")), 2, 2)
        self.agent_pos, self.agent_dir = (1, 1), 0
        self.mission = "two"


def test_two_doors_and_two_boxes_each_have_their_component() -> None:
    env = MiniGridState(TwoOfEach())
    assert env.component_names == (
        "x", "y", "dir", "carrying", "door@3,1", "door@5,1", "box@1,2", "box@2,2"
    )  # fmt: skip
    assert env.observation_space.nvec.tolist() == [6, 2, 4, 4, 2, 3, 2, 2]
    assert env.object_names == ["green box", "purple box", "blue key"]
    obs, _ = env.reset(seed=0)
    assert obs.tolist() == [0, 0, 0, 0, 1, 2, 0, 0]
    plan = [R, TOGGLE, L, F, R, TOGGLE, PICK, L, TOGGLE, F, F, TOGGLE, TOGGLE]
    steps = [(o.tolist(), info["events"]) for o, _, _, _, info in map(env.step, plan)]
    assert [ev for _, ev in steps] == [
        [], ["open green box"], [], [], [], ["open purple box"], ["pickup blue key"], [],
        ["open red door"], [], [], ["unlock blue door", "open blue door"], ["close blue door"],
    ]  # fmt: skip
    assert steps[-1][0] == [3, 0, 0, 3, 0, 1, 1, 1]
    assert env.describe([1, 0, 1, 0, 0, 2, 1, 0]) == {
        "agent": (2, 1), "dir": "down", "carrying": None, "door@3,1": "open",
        "door@5,1": "locked", "box@1,2": "opened", "box@2,2": "closed",
    }  # fmt: skip
    # set_state reads each door and box from its own component
    env.set_state([0, 0, 0, 0, 1, 2, 0, 1])
    u = env.unwrapped
    red, blue = u.grid.get(3, 1), u.grid.get(5, 1)
    assert (red.is_open, red.is_locked, blue.is_open, blue.is_locked) == (False, False, False, True)
    assert u.grid.get(1, 2).type == "box" and u.grid.get(2, 2).type == "key"
    env.set_state([0, 0, 0, 0, 0, 1, 1, 0])
    assert (red.is_open, blue.is_open, blue.is_locked) == (True, False, False)
    assert u.grid.get(1, 2) is None and u.grid.get(2, 2).type == "box"
    assert env.get_state().tolist() == [0, 0, 0, 0, 0, 1, 1, 0]


def test_get_state_before_reset_and_plotting_a_non_minigrid_env_say_what_to_do() -> None:
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before get_state\(\)"):
        tiny().get_state()
    with pytest.raises(TypeError, match="env must be a MiniGridState or wrap one, got"):
        plot_minigrid_states(gym.make("FrozenLake-v1"), [0])


def test_tracked_objects_a_second_toggle_opens_no_box_again() -> None:
    env = tiny(actions="all")  # MiniGrid's ids: 3 pickup, 4 drop, 5 toggle
    env.reset(seed=0)
    events = [info["events"] for *_, info in map(env.step, [3, 1, 4, 0, 2, 2, 1, 5, 3, 5])]
    assert events[7] == ["open red box"] and events[8] == ["pickup blue ball"]
    assert events[9] == []  # the box is gone already: toggling the empty cell opens nothing
    env.reset(seed=0)
    events = [info["events"] for *_, info in map(env.step, [3, 2, 2, 5])]
    assert events[3] == ["unlock yellow door", "open yellow door"]  # no box event


def test_tracked_box_opened_while_another_box_is_carried() -> None:
    env = MiniGridState(TwoOfEach(), actions="all")
    env.reset(seed=0)
    # to (2, 1), face down, pick up the purple box, back to (1, 1), face down, open the green box
    steps = list(map(env.step, [2, 1, 3, 0, 0, 0, 2, 0, 5]))
    assert steps[2][4]["events"] == ["pickup purple box"]
    assert steps[-1][4]["events"] == ["open green box"]
    assert env.describe(steps[-1][0])["carrying"] == "purple box"


class Roller(MiniGridEnv):
    """A 3x3 floor without walls whose red ball rolls by itself between (0, 0) and (1, 0) on
    every step; the agent at (2, 2) facing up."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "roll"), width=3, height=3,
            max_steps=20, see_through_walls=True, agent_view_size=3, **kwargs,
        )  # fmt: skip

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.ball = Ball("red")
        self.put_obj(self.ball, 0, 0)
        self.agent_pos, self.agent_dir = (2, 2), 3
        self.mission = "roll"

    def step(self, action: Any) -> Any:
        out = super().step(action)
        x, y = self.ball.cur_pos
        self.grid.set(x, y, None)
        self.grid.set(1 - x, y, self.ball)
        self.ball.cur_pos = (1 - x, y)
        return out


def test_objects_that_move_by_themselves_are_tracked() -> None:
    env = MiniGridState(Roller(), actions=["left", "right"], objects=True)
    obs, _ = env.reset(seed=0)
    assert env.component_names == ("x", "y", "dir", "pos:red ball") and obs.tolist()[3] == 0
    assert [int(env.step(a)[0][3]) for a in (0, 1, 0, 1)] == [1, 0, 1, 0]


class OpenToWin(Tiny):
    """Tiny with an unlocked door whose opening ends the episode with MiniGrid's reward (a
    success other than the Goal tile, as Unlock's)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(door_locked=False, **kwargs)

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = super().step(action)
        if self.grid.get(4, 1).is_open:
            return obs, self._reward(), True, trunc, info
        return obs, r, term, trunc, info


def test_with_a_goal_cell_other_successes_pay_nothing_and_do_not_end_the_episode() -> None:
    plan = [PICK, F, F, TOGGLE]  # the key, to (3, 1), open the door
    env = MiniGridState(OpenToWin())  # goal=None: the env's own success stands
    env.reset(seed=0)
    *_, (_, r, term, _, info) = map(env.step, plan)
    assert term is True and r == pytest.approx(1 - 0.9 * 4 / 100)
    for goal in ((2, 2), False):
        env = MiniGridState(OpenToWin(), goal=goal)
        env.reset(seed=0)
        *_, (_, r, term, _, info) = map(env.step, plan)
        assert (r, term) == (0.0, False) and "open yellow door" in info["events"]


def test_truncation_is_passed_on_and_set_state_needs_a_reset() -> None:
    env = tiny(max_steps=2)
    env.reset(seed=0)
    assert env.step(L)[3] is False and env.step(L)[3] is True
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before set_state\(\)"):
        tiny().set_state([0, 0, 0, 0, 2, 0])


class OpenBox(MiniGridEnv):
    """A 3x3 floor without walls, a red box holding a blue ball at (2, 2); the agent at (1, 1)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "box"), width=3, height=3,
            max_steps=20, see_through_walls=True, agent_view_size=3, **kwargs,
        )  # fmt: skip

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.put_obj(Box("red", contains=Ball("blue")), 2, 2)
        self.agent_pos, self.agent_dir = (1, 1), 0
        self.mission = "box"


def test_set_state_checks_an_object_in_the_first_cell_too() -> None:
    env = MiniGridState(OpenBox(), actions="all")  # pos: box, ball (9: off the grid)
    obs, _ = env.reset(seed=0)
    assert env.component_names[3:] == ("carrying", "pos:red box", "pos:blue ball")
    assert obs.tolist() == [1, 1, 0, 0, 8, 9]
    with pytest.raises(ValueError, match="the blue ball is on the grid and also inside its box"):
        env.set_state([1, 1, 0, 0, 8, 0])  # the ball at (0, 0), the box still closed
    with pytest.raises(ValueError, match="the blue ball is carried and also on the grid"):
        env.set_state([1, 1, 0, 2, 9, 0])  # the box opened, the ball in hand and at (0, 0)
    env.set_state([1, 1, 0, 0, 9, 0])  # the box opened, the ball at (0, 0)
    assert env.unwrapped.grid.get(0, 0).type == "ball"
    assert env.unwrapped.grid.get(0, 0).cur_pos == (0, 0)
    assert env.get_state().tolist() == [1, 1, 0, 0, 9, 0]


def test_set_state_without_toggle_keeps_the_box_closed() -> None:
    env = tiny(actions=["left", "right", "forward", "pickup"])
    assert env.component_names[3:] == ("carrying",)
    env.reset(seed=0)
    env.set_state([1, 1, 0, 1])  # at (2, 2) holding the key
    u = env.unwrapped
    assert u.grid.get(3, 2).type == "box" and u.carrying.type == "key"
    assert env.get_state().tolist() == [1, 1, 0, 1]


class SeesReset(gym.Wrapper):
    """Records the options and the image of every reset it passes on."""

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        self.options, self.image = kwargs.get("options"), obs["image"].copy()
        return obs, info


def test_reset_passes_options_on_and_shows_a_reading_wrapper_the_real_image() -> None:
    for fixed in (None, 0):
        inner = SeesReset(gym.make("MiniGrid-Empty-Random-5x5-v0"))
        env = MiniGridState(inner, fixed_layout=fixed)
        assert env.skip_obs is False  # a wrapper that may read the image
        for seed in (1, 2, 3):
            env.reset(seed=seed, options={"k": seed})
            assert inner.options == {"k": seed}
            assert (inner.image == env.unwrapped.gen_obs()["image"]).all()


def test_fixed_layout_is_the_same_world_with_or_without_skipping_the_image() -> None:
    cells = []
    for skip in (True, False):
        env = MiniGridState(gym.make("MiniGrid-Empty-Random-5x5-v0"), fixed_layout=4,
                            skip_obs=skip)  # fmt: skip
        starts = {tuple(env.reset(seed=seed)[0].tolist()) for seed in range(4)}
        assert len(starts) == 1
        cells.append(starts.pop())
    drawn = MiniGridState(gym.make("MiniGrid-Empty-Random-5x5-v0"), fixed_layout=None)
    drawn_starts = {tuple(drawn.reset(seed=seed)[0].tolist()) for seed in range(8)}
    assert cells[0] == cells[1] and len(drawn_starts) > 1


class Handed(Tiny):
    """Tiny whose reset puts its key in the agent's hand (left on the grid as well)."""

    def reset(self, **kwargs: Any) -> Any:
        out = super().reset(**kwargs)
        self.carrying = self.grid.get(2, 1)
        return out


class HandedNew(Tiny):
    """Tiny whose reset hands the agent a red key that is nowhere in the grid."""

    def reset(self, **kwargs: Any) -> Any:
        out = super().reset(**kwargs)
        self.carrying = Key("red")
        return out


def test_an_object_carried_at_reset_is_off_the_grid_in_the_observation() -> None:
    env = MiniGridState(Handed(), actions="all")  # pos: key, box, ball
    obs, _ = env.reset(seed=0)
    assert obs.tolist()[3] == 1 and obs.tolist()[5:] == [10, 7, 10]  # carried, not at cell 1
    with pytest.raises(RuntimeError, match="carries a red key that was not in the layout"):
        MiniGridState(HandedNew()).reset(seed=0)


def test_the_probe_layout_is_seed_0_for_drawn_layouts_and_the_fixed_seed_otherwise() -> None:
    def left_out(fixed: int | None) -> list[tuple[int, int]]:
        env = MiniGridState(gym.make("MiniGrid-Empty-Random-5x5-v0"), fixed_layout=fixed)
        free = env.free_cells()
        return [(x, y) for y in (1, 2, 3) for x in (1, 2, 3) if (x, y) not in free]

    # the agent's start cell, the only floor cell that is not free: (2, 1) in layout 0
    assert left_out(None) == left_out(0) == [(2, 1)]
    assert left_out(1) == [(2, 2)] and left_out(4) == [(2, 3)]


class Bare(MiniGridEnv):
    """A 3x3 floor without walls or objects; the agent at (0, 0) facing down."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "bare"), width=3, height=3,
            max_steps=10, see_through_walls=True, agent_view_size=3, **kwargs,
        )  # fmt: skip

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.agent_pos, self.agent_dir = (0, 0), 1
        self.mission = "bare"


def test_a_goal_in_a_world_without_other_objects_or_walls() -> None:
    env = MiniGridState(Bare(), goal=(0, 1))
    assert env.offset == 0
    env.reset(seed=0)
    _, r, term, _, info = env.step(F)
    assert info["events"] == ["goal"] and term is True and r == pytest.approx(1 - 0.9 / 10)
    assert MiniGridState(Bare(), goal=(1, 0)).goal == (1, 0)  # a goal in row 0 / column 0
    for start in ((0, 1), (1, 0), (0, 2, 3)):
        obs, _ = MiniGridState(Bare(), start=start).reset(seed=0)
        assert obs.tolist()[:2] == list(start[:2])
    with pytest.raises(ValueError, match="lies outside the 3x3 grid"):
        MiniGridState(Bare(), start=(3, 0))


def test_minigrid_state_records_its_constructor_arguments_in_the_spec() -> None:
    env = MiniGridState(gym.make("MiniGrid-Empty-5x5-v0"), actions="all", fixed_layout=3,
                        goal=(2, 2), start=(1, 1, 0), objects=False, skip_obs=True,
                        max_steps=40)  # fmt: skip
    assert env.spec.additional_wrappers[-1].kwargs == {
        "actions": "all", "fixed_layout": 3, "goal": (2, 2), "start": (1, 1, 0),
        "objects": False, "skip_obs": True, "max_steps": 40,
    }  # fmt: skip


class Gap(MiniGridEnv):
    """A 5x4 walled grid with one floor cell in its outer wall (``gap``); the agent at (1, 1)."""

    def __init__(self, gap: tuple[int, int], **kwargs: Any) -> None:
        self.gap = gap
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "gap"), width=5, height=4,
            max_steps=10, **kwargs,
        )  # fmt: skip

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.grid.wall_rect(0, 0, width, height)
        self.grid.set(*self.gap, None)
        self.agent_pos, self.agent_dir = (1, 1), 0
        self.mission = "gap"


@pytest.mark.parametrize("gap", [(0, 1), (4, 2), (2, 0), (1, 3)])
def test_a_gap_anywhere_in_the_outer_wall_means_no_offset(gap: tuple[int, int]) -> None:
    env = MiniGridState(Gap(gap))
    obs, _ = env.reset(seed=0)
    assert env.offset == 0 and obs.tolist()[:2] == [1, 1]
    assert env.observation_space.nvec.tolist()[:2] == [5, 4]
