"""``SMILe(initiation_rule="reaching")`` (issue 21): initiation sets kept to the states from which
the learned option reaches its subgoal on the babbling model, checked on hand-made models."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

from smile_sb3 import SMILe
from smile_sb3.envs import FourRoomEnv
from smile_sb3.model import TransitionModel
from smile_sb3.options import Option


def _agent(**kw: object) -> SMILe:
    return SMILe(TimeLimit(FourRoomEnv(), 100), seed=0, engine="python", **kw)  # type: ignore[arg-type]


def _model(n: int, moves: dict[tuple[int, int], dict[int, int]]) -> TransitionModel:
    m = TransitionModel(n)
    for (s, a), nxt in moves.items():
        for s2, c in nxt.items():
            for _ in range(c):
                m.update(s, s2, a)
    return m


def test_reaching_keeps_states_that_reach_and_drops_a_loop() -> None:
    agent = _agent(initiation_rule="reaching")
    n = agent.indexer.n_states
    # states 0 -a0-> 1 -a0-> 2 (subgoal); 3 -a1-> 4 -a1-> 3 (a loop); 5: its action never tried
    model = _model(n, {(0, 0): {1: 3}, (1, 0): {2: 3}, (3, 1): {4: 2}, (4, 1): {3: 2}})
    policy = np.zeros(n, dtype=np.int64)
    policy[[3, 4]] = 1
    option = Option(policy=policy, subgoal=2, n_actions=4)
    ok = agent.reaches_on_model(option, model)
    assert np.flatnonzero(ok).tolist() == [0, 1]


def test_reaching_in_time_with_the_estimated_failure_probability() -> None:
    # from 1, the move succeeds in 1 of 2 tries: reached within L steps with prob 1 - 0.5^L;
    # from 0 it first needs the sure move to 1: 1 - 0.5^(L-1)
    moves = {(0, 0): {1: 4}, (1, 0): {2: 2, 1: 2}}
    for steps, expected in ((1, [1]), (2, [0, 1])):
        agent = _agent(initiation_rule="reaching", acquisition_episode_steps=steps)
        n = agent.indexer.n_states
        option = Option(policy=np.zeros(n, dtype=np.int64), subgoal=2, n_actions=4)
        assert np.flatnonzero(agent.reaches_on_model(option, _model(n, moves))).tolist() == expected
    agent = _agent(initiation_rule="reaching", acquisition_episode_steps=2)
    option = Option(policy=np.zeros(n, dtype=np.int64), subgoal=2, n_actions=4)
    # 1 - 0.5^2 = 0.75 from state 1, 0.5 from state 0
    ok = agent.reaches_on_model(option, _model(n, moves), threshold=0.7)
    assert np.flatnonzero(ok).tolist() == [1]


def test_reaching_through_an_earlier_option() -> None:
    agent = _agent(initiation_rule="reaching")
    n = agent.indexer.n_states
    first = Option(policy=np.zeros(n, dtype=np.int64), subgoal=2, n_actions=4)  # 0 -> 1 -> 2
    agent.options.add(first)
    model = _model(n, {(0, 0): {1: 1}, (1, 0): {2: 1}, (2, 2): {7: 1}})
    policy = np.full(n, 4, dtype=np.int64)  # the earlier option everywhere ...
    policy[2] = 2  # ... but in 2, primitive 2 to the subgoal 7
    second = Option(policy=policy, subgoal=7, n_actions=5)
    ok = agent.reaches_on_model(second, model)
    assert np.flatnonzero(ok).tolist() == [0, 1, 2]


def test_reaching_needs_a_model_and_is_a_named_rule() -> None:
    agent = _agent(initiation_rule="reaching")
    n = agent.indexer.n_states
    option = Option(policy=np.zeros(n, dtype=np.int64), subgoal=2, n_actions=4)
    assert not agent.reaches_on_model(option).any()  # no babbling yet
    with pytest.raises(ValueError, match="'reaching'"):
        _agent(initiation_rule="reachable")


def test_reaching_development_sets_are_within_the_paper_sets() -> None:
    kw = dict(babbling_episodes=3, acquisition_episodes=20, acquisition_episode_steps=100)
    paper = _agent(**kw).develop(2)
    reach = _agent(initiation_rule="reaching", **kw).develop(2)
    # the rule changes nothing before the first initiation set is made: same subgoal, policy
    o_p, o_r = paper[0], reach[0]
    assert o_p.subgoal == o_r.subgoal
    assert (o_p.policy == o_r.policy).all()
    assert (o_r.initiation <= o_p.initiation).all()  # a subset of the paper's set
    assert o_r.initiation.any()
