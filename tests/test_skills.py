"""smile_sb3.skills: the protocol, the one acquisition env, and the learners that use it."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from chain_env import ChainEnv

from smile_sb3 import Option, OptionSet, SMILe
from smile_sb3.skills import (
    AcquiredSkill,
    AcquisitionSettings,
    DQNSkillLearner,
    SkillLearner,
    SkillTask,
    TabularSkillLearner,
    make_acquisition_env,
)
from smile_sb3.skills import dqn as dqn_module
from smile_sb3.skills import tabular as tabular_module
from smile_sb3.smile import IterationRecord


def _chain(n: int = 6) -> gym.Env[Any, Any]:
    return gym.wrappers.TimeLimit(ChainEnv(n), max_episode_steps=100)


def _task(subgoal: int, n: int = 6, **settings: Any) -> SkillTask:
    return SkillTask.for_env(_chain(n), subgoal, AcquisitionSettings(**settings))


# --- the acquisition env ----------------------------------------------------------------------
def test_subgoal_reward_only_and_visit_counts_by_hand() -> None:
    acq = make_acquisition_env(_task(2, start_walk=0), seed=0)
    obs, _ = acq.env.reset(seed=0)
    assert int(obs) == 0
    _, r1, term1, trunc1, info1 = acq.env.step(1)  # 0 -> 1: the chain pays 2.0, ignored
    _, r2, term2, _, info2 = acq.env.step(1)  # 1 -> 2: the subgoal
    assert (r1, term1, trunc1) == (0.0, False, False)
    assert info1["reward_extrinsic"] == 2.0 and info1["reward_intrinsic"] == 0.0
    assert (r2, term2, info2["reward_intrinsic"]) == (1.0, True, 1.0)
    assert info2["action_mask"].tolist() == [True, True]  # reported even without options
    # counted: the states after the reset and after each step (the counter sits below the
    # subgoal reward, so the arrival at the subgoal counts; the initiation rule leaves it out)
    assert acq.visit_counts.tolist() == [1, 1, 1, 0, 0, 0]
    assert acq.walk.primitive_steps == 0


def test_episodes_are_cut_at_episode_steps_decisions() -> None:
    acq = make_acquisition_env(_task(5, start_walk=0, episode_steps=3), seed=0)
    acq.env.reset(seed=0)
    ends = [acq.env.step(0)[2:4] for _ in range(3)]  # left, left, left: never the subgoal
    assert ends == [(False, False), (False, False), (False, True)]


def test_the_start_walk_stops_at_the_subgoal() -> None:
    """Chain 0-1-2-3, start 0, subgoal 2: a walk that restarts on reaching 2 never gets past it."""
    acq = make_acquisition_env(_task(2, n=4, start_walk=20), seed=3)
    starts = [int(acq.env.reset(seed=3 if i == 0 else None)[0]) for i in range(200)]
    assert set(starts) == {0, 1}  # never 2 (the subgoal) nor 3 (only reachable through 2)
    assert acq.walk.primitive_steps > 0
    assert acq.visit_counts[3] == 0 and acq.visit_counts[2] > 0  # the walk stepped on 2, restarted
    assert acq.visit_counts[0] > 200  # the walk's visits are counted too


def test_same_seed_same_walk() -> None:
    def starts(seed: int) -> list[int]:
        acq = make_acquisition_env(_task(4, start_walk=10), seed=seed)
        return [int(acq.env.reset(seed=seed if i == 0 else None)[0]) for i in range(30)]

    assert starts(1) == starts(1)
    assert starts(1) != starts(2)


def test_both_learners_train_on_the_one_acquisition_env(monkeypatch) -> None:
    built: list[tuple[str, SkillTask]] = []

    def spy(module: str) -> Any:
        def build(task: SkillTask, seed: int) -> Any:
            built.append((module, task))
            return make_acquisition_env(task, seed)

        return build

    monkeypatch.setattr(tabular_module, "make_acquisition_env", spy("tabular"))
    monkeypatch.setattr(dqn_module, "make_acquisition_env", spy("dqn"))
    task = _task(3, episodes=5, episode_steps=10, start_walk=2)
    tab = TabularSkillLearner().acquire(task, seed=0)
    net = DQNSkillLearner(total_timesteps=40, learning_starts=10).acquire(task, seed=0)
    assert [m for m, _ in built] == ["tabular", "dqn"] and all(t is task for _, t in built)
    # both bounded by the env's TimeLimit: at most episode_steps decisions per episode
    assert tab.steps["episodes"] == 5 and tab.steps["decisions"] <= 5 * 10
    assert net.steps["decisions"] == 40 and net.steps["episodes"] >= 40 // 10 - 1
    for skill in (tab, net):
        assert skill.option.subgoal == 3 and skill.option.n_actions == 2
        assert skill.visit_counts.sum() > 0 and not skill.visit_counts[4:].any()  # past 3


# --- settings and the task --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"episodes": 0}, ValueError, "episodes must be an int >= 1, got 0"),
        ({"start_walk": -1}, ValueError, "start_walk must be an int >= 0"),
        ({"max_option_steps": 0}, ValueError, "max_option_steps must be an int >= 1 or None"),
        ({"learning_rate": 0.0}, ValueError, r"learning_rate must lie in \(0, 1\]"),
        ({"exploration_rate": "x"}, TypeError, "exploration_rate must be a float"),
        ({"intrinsic_reward": 0}, ValueError, "intrinsic_reward must be a number > 0"),
        ({"option_termination": "never"}, ValueError, "option_termination must be"),
    ],
)
def test_bad_settings(kwargs: dict[str, Any], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        AcquisitionSettings(**kwargs)


def test_bad_task() -> None:
    env = _chain()
    good = SkillTask.for_env(env, 2)
    with pytest.raises(TypeError, match="options must be a OptionSet, got list"):
        SkillTask(env, [], good.indexer, 2)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="subgoal must be a state id"):
        SkillTask(env, good.options, good.indexer, -1)
    with pytest.raises(TypeError, match="settings must be a AcquisitionSettings"):
        SkillTask(env, good.options, good.indexer, 2, {"episodes": 3})  # type: ignore[arg-type]


# --- the loop depends on learners through the protocol only ------------------------------------
class FixedLearner:
    """Not a subclass of anything: just the protocol's ``acquire(task, seed)``."""

    def __init__(self) -> None:
        self.tasks: list[SkillTask] = []

    def acquire(self, task: SkillTask, seed: int) -> AcquiredSkill:
        self.tasks.append(task)
        n = task.indexer.n_states
        counts = np.zeros(n, dtype=np.int64)
        counts[[0, 1, 4]] = [5, 3, 1]
        option = Option(np.ones(n, dtype=np.int64), task.subgoal, n_actions=task.options.n_actions)
        steps = {"primitive": 7, "decisions": 4, "episodes": 2, "reached": 1}
        return AcquiredSkill(option, counts, steps)


def test_the_loop_uses_any_learner_of_the_protocol() -> None:
    learner = FixedLearner()
    assert isinstance(learner, SkillLearner)
    agent = SMILe(_chain(), seed=0, babbling_episodes=2, acquisition_episodes=7,
                  skill_learner=learner)  # fmt: skip
    rec = IterationRecord(iteration=0)
    option = agent.acquire(subgoal=5, seed=11, record=rec)
    (task,) = learner.tasks
    assert task.env is agent.env and task.options is agent.options
    assert task.indexer is agent.indexer and task.subgoal == 5
    assert task.settings == agent.acquisition_settings and task.settings.episodes == 7
    # initiation: the most visited states holding 90% of the 9 visits (>= 8.1): 0 and 1 (8)
    # are not enough, so state 4 joins them
    assert np.flatnonzero(option.initiation).tolist() == [0, 1, 4]
    assert rec.steps["acquisition_primitive"] == 7 and rec.steps["acquisition_reached"] == 1
    assert option.meta["learner"] == "FixedLearner" and option.name == "o1_to_5"


def test_learners_of_the_old_form_or_result_are_refused() -> None:
    class OldForm:
        def acquire(self, agent: Any, subgoal: int, seed: int, visit_counts: Any) -> Any:
            raise AssertionError("never called")

    with pytest.raises(TypeError, match=r"skill_learner.acquire must take \(task, seed\)"):
        SMILe(_chain(), skill_learner=OldForm())

    class WrongResult:
        def acquire(self, task: SkillTask, seed: int) -> Any:
            return Option(np.ones(6, dtype=np.int64), 5, n_actions=2), {}

    agent = SMILe(_chain(), seed=0, skill_learner=WrongResult())  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="must return a smile_sb3.skills.AcquiredSkill"):
        agent.acquire(subgoal=5, seed=0)


def test_learned_termination_needs_a_learner_that_supports_it() -> None:
    assert TabularSkillLearner.option_terminations == ("subgoal", "learned")
    with pytest.raises(ValueError, match="option_termination='learned' needs the tabular"):
        SMILe(_chain(), option_termination="learned", skill_learner=FixedLearner())
    opts = SMILe(_chain(), seed=0, option_termination="learned", babbling_episodes=3,
                 acquisition_episodes=20).develop(1)  # fmt: skip
    assert isinstance(opts, OptionSet) and opts[0].termination is not None
