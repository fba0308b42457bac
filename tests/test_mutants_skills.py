"""smile_sb3/skills/ (base.py, tabular.py, dqn.py): the behaviour their docstrings state, on
inputs small enough to work out by hand (found unchecked by mutation testing:
benchmarks/mutation.py, module ``skills``). DQN training only with a handful of steps."""

from __future__ import annotations

import io
import json
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from chain_env import ChainEnv
from gymnasium import spaces

import smile_sb3.skills
from smile_sb3 import Option, OptionSet
from smile_sb3.skills import (
    AcquisitionSettings,
    NetworkOption,
    SkillTask,
    TabularSkillLearner,
    make_acquisition_env,
)
from smile_sb3.skills import dqn as dqn_module
from smile_sb3.skills import tabular as tabular_module
from smile_sb3.skills.dqn import (
    _constant_schedule,
    _from_json,
    _resolve_class,
    availability_table,
    space_from_json,
    space_to_json,
)
from smile_sb3.skills.tabular import option_from_q
from smile_sb3.smdp_dqn.policies import MaskableDQNPolicy, MlpPolicy
from smile_sb3.tabular import OptionQLearning

SIDE_EFFECTS: list[str] = []
"""Filled by ``_Payload``'s unpickling: a loader that unpickles objects would append here."""


def _record(tag: str) -> str:
    SIDE_EFFECTS.append(tag)
    return tag


class _Payload:
    """An object whose unpickling calls ``_record``: what a loader must never do."""

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return (_record, ("unpickled",))


class LeftChain(ChainEnv):
    """ChainEnv started at its right end (state n-1): action 0 (left) walks to state 0."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.s = self.n - 1
        return np.int64(self.s), {}


def _chain(n: int = 6, left: bool = False) -> gym.Env[Any, Any]:
    return gym.wrappers.TimeLimit(LeftChain(n) if left else ChainEnv(n), max_episode_steps=100)


def _task(subgoal: int, n: int = 6, left: bool = False, **settings: Any) -> SkillTask:
    return SkillTask.for_env(_chain(n, left), subgoal, AcquisitionSettings(**settings))


# --- smile_sb3.skills: the lazy names -----------------------------------------------------------
def test_the_lazy_names_come_from_the_dqn_module_and_others_are_attribute_errors() -> None:
    assert smile_sb3.skills.NetworkOption is dqn_module.NetworkOption
    assert smile_sb3.skills.DQNSkillLearner is dqn_module.DQNSkillLearner
    with pytest.raises(AttributeError, match="module 'smile_sb3.skills' has no attribute 'nope'"):
        smile_sb3.skills.nope  # noqa: B018


# --- TabularSkillLearner ------------------------------------------------------------------------
def test_tabular_learner_flags_are_checked_with_messages_and_kept() -> None:
    with pytest.raises(TypeError, match="^interrupt must be True or False, got 1$"):
        TabularSkillLearner(interrupt=1)  # type: ignore[arg-type]
    with pytest.raises(
        ValueError, match=r"^tie_break must be one of \['random', 'primitives', 'first'\], got 'x'$"
    ):
        TabularSkillLearner(tie_break="x")
    learner = TabularSkillLearner(np.bool_(True), True, "first")  # type: ignore[arg-type]
    assert learner.interrupt is True and learner.intra_option is True
    assert not learner.is_paper_learner
    assert repr(learner) == (
        "TabularSkillLearner(interrupt=True, intra_option=True, tie_break='first')"
    )
    assert TabularSkillLearner().is_paper_learner


class _Spy:
    """Records the OptionQLearning models the tabular learner builds."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.models: list[OptionQLearning] = []
        self.envs: list[Any] = []
        spy = self

        class Recorded(OptionQLearning):
            def __init__(self, *args: Any, **kwargs: Any) -> None:
                super().__init__(*args, **kwargs)
                spy.models.append(self)

        def build(task: SkillTask, seed: int) -> Any:
            acq = make_acquisition_env(task, seed)
            spy.envs.append(acq)
            return acq

        monkeypatch.setattr(tabular_module, "OptionQLearning", Recorded)
        monkeypatch.setattr(tabular_module, "make_acquisition_env", build)


def test_tabular_learner_passes_the_settings_and_its_flags_to_option_q_learning(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    spy = _Spy(monkeypatch)
    task = _task(3, episodes=2, episode_steps=5, learning_rate=0.3, exploration_rate=0.7,
                 gamma=0.8)  # fmt: skip
    TabularSkillLearner(interrupt=True, intra_option=True, tie_break="first").acquire(task, 9)
    (model,) = spy.models
    assert (model.learning_rate, model.exploration_rate, model.gamma) == (0.3, 0.7, 0.8)
    assert (model.seed, model.interrupt, model.intra_option, model.tie_break) == (
        9, True, True, "first"
    )  # fmt: skip
    assert model.num_episodes == 2  # settings.episodes
    TabularSkillLearner().acquire(task, 9)  # the paper's learner: both mechanisms off
    assert (spy.models[1].interrupt, spy.models[1].intra_option, spy.models[1].tie_break) == (
        False, False, "random"
    )  # fmt: skip


def test_tabular_skill_by_hand_q_policy_and_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    """Chain 0..3 started at 3, subgoal 1, epsilon 0 and ties to the first action (left):
    3 -> 2 -> 1 in each episode. Eq. 3 with alpha 0.5, gamma 0.9, reward 1 at the subgoal:
    episode 1: Q(3, 0) = 0, Q(2, 0) = 0.5; episode 2: Q(3, 0) = 0.5 * 0.9 * 0.5 = 0.225,
    Q(2, 0) = 0.5 + 0.5 * (1 - 0.5) = 0.75."""
    spy = _Spy(monkeypatch)
    task = _task(1, n=4, left=True, episodes=2, episode_steps=10, start_walk=0,
                 learning_rate=0.5, exploration_rate=0.0, gamma=0.9,
                 option_termination="learned")  # fmt: skip
    skill = TabularSkillLearner(tie_break="first").acquire(task, seed=0)
    (model,) = spy.models
    np.testing.assert_allclose(model.q_table, np.array([[0, 0], [0, 0], [0.75, 0], [0.225, 0]]))
    assert skill.option.policy.tolist() == [0, 0, 0, 0]
    # learned termination: beta = 1 where max Q <= 0 (states 0 and the subgoal 1)
    assert skill.option.termination is not None
    assert skill.option.termination.tolist() == [True, True, False, False]
    assert skill.steps == {"primitive": 4, "decisions": 4, "episodes": 2, "reached": 2}
    assert skill.visit_counts.tolist() == [0, 2, 2, 2] and skill.engine == "python"


def test_tabular_skill_policy_is_greedy_in_q_toward_the_subgoal() -> None:
    """Chain 0..5 from 0, subgoal 3 (to the right): where Q learned anything, the option goes
    right (action 1) on the way to the subgoal."""
    task = _task(3, episodes=30, episode_steps=20, start_walk=0, exploration_rate=0.5)
    skill = TabularSkillLearner().acquire(task, seed=0)
    assert skill.option.policy[:3].tolist() == [1, 1, 1]


def test_reached_counts_the_episodes_that_arrived_at_the_subgoal(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """With no start walk the arrivals at the subgoal are its visit count (the counter sits below
    the subgoal reward), one per episode that reached it."""
    spy = _Spy(monkeypatch)
    task = _task(0, n=5, left=True, episodes=30, episode_steps=5, start_walk=0,
                 exploration_rate=1.0)  # fmt: skip
    skill = TabularSkillLearner().acquire(task, seed=1)
    reached = skill.steps["reached"]
    assert 0 < reached < 30
    assert reached == skill.visit_counts[0]
    assert sum(r > 0 for r in spy.models[0].episode_returns) == reached


def test_primitive_steps_include_the_start_walks(monkeypatch: pytest.MonkeyPatch) -> None:
    spy = _Spy(monkeypatch)
    task = _task(5, episodes=4, episode_steps=3, start_walk=6)
    skill = TabularSkillLearner().acquire(task, seed=2)
    walked = spy.envs[0].walk.primitive_steps
    assert walked > 0
    # no options: one primitive step per decision, plus the walks
    assert skill.steps["primitive"] == skill.steps["decisions"] + walked


def test_option_from_q_masks_unavailable_actions_and_breaks_ties_low() -> None:
    task = _task(3, n=3, option_termination="learned")
    q = np.array([[0.5, 0.9], [0.0, 0.0], [0.2, 0.1]])
    masks = np.array([[True, False], [False, True], [True, True]])
    option = option_from_q(task, q, masks, 0.0)
    # row 0: the better action 1 is unavailable; row 1: flat, lowest available; row 2: greedy
    assert option.policy.tolist() == [0, 1, 0]
    # learned termination: max over the *available* actions <= initial_q
    assert option.termination is not None
    assert option.termination.tolist() == [False, True, False]
    high = option_from_q(task, q, masks, 0.3)
    assert high.termination is not None and high.termination.tolist() == [False, True, True]
    assert option_from_q(_task(3, n=3), q, masks, 0.0).termination is None  # "subgoal"


# --- dqn.py: spaces and class references as JSON -----------------------------------------------
def test_space_descriptions_round_trip_dtypes_and_starts() -> None:
    for space in [
        spaces.Discrete(4, start=-1),
        spaces.MultiDiscrete([2, 3], dtype=np.int32, start=[1, -1]),
        spaces.Box(-1.5, 2.0, shape=(2,), dtype=np.float64),
        spaces.Box(0, 9, shape=(3,), dtype=np.int32),
    ]:
        back = space_from_json(space_to_json(space))
        assert back == space and back.dtype == space.dtype, space
    md = space_from_json(space_to_json(spaces.MultiDiscrete([2, 3], start=[1, -1])))
    assert isinstance(md, spaces.MultiDiscrete) and md.start.tolist() == [1, -1]


def test_space_descriptions_without_the_optional_keys_take_the_defaults() -> None:
    """Descriptions written before ``start`` / ``dtype`` were stored: start 0, dtype int64."""
    assert space_from_json({"type": "Discrete", "n": 3}) == spaces.Discrete(3)
    md = space_from_json({"type": "MultiDiscrete", "nvec": [2, 3]})
    assert isinstance(md, spaces.MultiDiscrete)
    assert md.dtype == np.int64 and md.start.tolist() == [0, 0]


def test_a_float32_box_loads_back_without_a_precision_warning() -> None:
    """The bounds are read in the space's own dtype (not float64 cast down, which warns)."""
    import warnings

    box = spaces.Box(np.array([-1.1, 0.3], np.float32), np.array([2.7, 9.9], np.float32))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        back = space_from_json(space_to_json(box))
    assert isinstance(back, spaces.Box) and back == box and back.low.dtype == np.float32


def test_space_json_errors_name_what_was_given() -> None:
    with pytest.raises(TypeError, match="^cannot describe the space Text"):
        space_to_json(spaces.Text(5))
    with pytest.raises(ValueError, match=r"^unknown space description \{'type': 'Graph'\}$"):
        space_from_json({"type": "Graph"})
    with pytest.raises(ValueError, match=r"^unexpected JSON object \{'x': 1\}$"):
        _from_json({"x": 1})


def test_class_references_resolve_dotted_qualnames_and_refuse_non_classes() -> None:
    assert _resolve_class("smile_sb3.skills:dqn.NetworkOption") is NetworkOption
    assert _resolve_class("torch.nn:Tanh") is th.nn.Tanh
    with pytest.raises(ValueError, match="^'smile_sb3.skills.dqn:greedy_table' is not a class$"):
        _resolve_class("smile_sb3.skills.dqn:greedy_table")
    with pytest.raises(
        ValueError,
        match=r"^class reference 'os:system' in an options file is not allowed: only classes "
        r"from torch, stable_baselines3, sb3_contrib, smile_sb3 are imported on load$",
    ):
        _resolve_class("os:system")
    with pytest.raises(ValueError, match="is not allowed"):
        _resolve_class("smile_sb3.skills.dqn")  # no ':qualname'
    # the module is what precedes the first colon: that module is imported, the rest is looked up
    with pytest.raises(AttributeError, match="NetworkOption:x"):
        _resolve_class("smile_sb3.skills.dqn:NetworkOption:x")


# --- dqn.py: availability_table -----------------------------------------------------------------
def test_availability_table_by_hand_with_two_options() -> None:
    first = Option([1, 1, 0], subgoal=2, n_actions=2, initiation=[True, False, True])
    second = Option([0, 2, 1], subgoal=0, n_actions=3, initiation=[False, True, True])
    opts = OptionSet(n_primitive=2, n_states=3, options=[first, second])
    table = availability_table(opts, 3)
    assert table.dtype == np.bool_
    # primitives always; option 0 (column 2) where it can start (not at its subgoal 2);
    # option 1 (column 3) likewise (not at its subgoal 0)
    assert table.tolist() == [
        [True, True, True, False],
        [True, True, False, True],
        [True, True, False, True],
    ]


# --- dqn.py: NetworkOption ----------------------------------------------------------------------
def _policy(bias: list[float], obs_n: int = 3) -> MaskableDQNPolicy:
    """An MlpPolicy whose Q-values are ``bias`` in every state (last layer's weights zero)."""
    th.manual_seed(0)  # the other layers: the same for the same shapes
    policy = MlpPolicy(spaces.Discrete(obs_n), spaces.Discrete(len(bias)), _constant_schedule)
    last: Any = policy.q_net.q_net[-1]
    with th.no_grad():
        last.weight.zero_()
        last.bias.copy_(th.tensor(bias))
    return policy


def test_network_option_masks_state_zero_and_not_beyond_its_table() -> None:
    policy = _policy([0.0, 0.0, 10.0])
    avail = np.array([[True, True, False], [True, True, True]])
    option = NetworkOption(policy, subgoal=1, availability=avail, policy=[0, 0])
    assert option.act(0, obs=0) == 0  # action 2 is not available in state 0: the tie, lowest
    assert option.act(1, obs=1) == 2
    assert option.act(2, obs=2) == 2  # beyond the table (2 states): no mask
    none_available = NetworkOption(policy, 1, availability=np.zeros((3, 3), bool))
    assert none_available.act(0, obs=0) == 2  # an all-False row masks nothing


def test_network_option_tabular_policy_defaults_to_the_networks_greedy_choice() -> None:
    option = NetworkOption(_policy([0.0, 3.0, 1.0]), subgoal=2)
    assert option.policy.tolist() == [1, 1, 1] and option.n_actions == 3
    avail = np.array([[True, False, True], [True, True, True], [True, False, False]])
    masked = NetworkOption(_policy([0.0, 3.0, 1.0]), subgoal=2, availability=avail)
    assert masked.policy.tolist() == [2, 1, 0]
    assert masked.initiation.tolist() == [True, True, False]  # every state but the subgoal


def test_network_option_round_trip_keeps_the_stored_tables_and_weights() -> None:
    option = NetworkOption(_policy([0.0, 3.0, 1.0]), subgoal=2, policy=[2, 0, 2],
                           initiation=[True, False, True], name="n", meta={"k": 1})  # fmt: skip
    back = NetworkOption._from_payload(*option._payload())
    assert back.policy.tolist() == [2, 0, 2]  # the stored table, not the network's greedy [1, 1, 1]
    assert back.initiation.tolist() == [True, False, False]
    assert back.availability is None and back.name == "n" and back.meta == {"k": 1}
    assert back == option and back.act(0, obs=0) == 1
    # the loaded network acts, it does not learn: its optimiser's learning rate is 0
    assert back.q_policy.optimizer.param_groups[0]["lr"] == 0.0
    avail = np.array([[True, True, False]] * 3)
    with_avail = NetworkOption(_policy([0.0, 3.0, 1.0]), 2, availability=avail)
    again = NetworkOption._from_payload(*with_avail._payload())
    assert again.availability is not None and again.availability.tolist() == avail.tolist()


class _OwnPolicy(MaskableDQNPolicy):
    """A policy class outside the aliases (and outside the trusted modules)."""


def test_network_option_file_names_the_policy_class_by_alias_or_reference() -> None:
    meta, _ = NetworkOption(_policy([0.0, 1.0]), subgoal=1)._payload()
    assert meta["network"]["policy_class"] == "MlpPolicy"
    assert "lr_schedule" not in meta["network"]["policy_kwargs"]["__dict__"][0]
    own = _OwnPolicy(spaces.Discrete(3), spaces.Discrete(2), _constant_schedule)
    meta, blobs = NetworkOption(own, subgoal=1)._payload()
    assert meta["network"]["policy_class"] == f"{__name__}:_OwnPolicy"
    with pytest.raises(ValueError, match="is not allowed"):
        NetworkOption._from_payload(meta, blobs)


def test_network_option_file_refuses_what_is_not_a_maskable_policy_or_discrete() -> None:
    meta, blobs = NetworkOption(_policy([0.0, 1.0]), subgoal=1)._payload()
    bad = json.loads(json.dumps(meta))
    bad["network"]["policy_class"] = "smile_sb3.skills.dqn:NetworkOption"
    with pytest.raises(
        ValueError,
        match="^policy class 'smile_sb3.skills.dqn:NetworkOption' is not a MaskableDQNPolicy$",
    ):
        NetworkOption._from_payload(bad, blobs)
    bad = json.loads(json.dumps(meta))
    bad["network"]["action_space"] = space_to_json(spaces.MultiDiscrete([2]))
    with pytest.raises(
        ValueError, match=r"^a network option needs a Discrete action space, got MultiDiscrete"
    ):
        NetworkOption._from_payload(bad, blobs)


def test_network_option_policy_kwargs_that_json_cannot_hold_are_named() -> None:
    from fractions import Fraction

    policy = MlpPolicy(spaces.Discrete(3), spaces.Discrete(2), _constant_schedule,
                       optimizer_kwargs={"eps": Fraction(1, 10**5)})  # fmt: skip
    with pytest.raises(TypeError, match=r"^policy_kwargs\.optimizer_kwargs\.eps=Fraction"):
        NetworkOption(policy, subgoal=1)._payload()


def test_network_option_files_never_unpickle_objects() -> None:
    """Weights load with ``weights_only=True`` and the tables with ``allow_pickle=False``."""
    option = NetworkOption(_policy([0.0, 1.0]), subgoal=1,
                           availability=np.ones((3, 2), bool))  # fmt: skip
    meta, blobs = option._payload()
    buf = io.BytesIO()
    th.save({"q_net.0.weight": _Payload()}, buf)
    npy = io.BytesIO()
    np.save(npy, np.array([_Payload(), 1], dtype=object), allow_pickle=True)
    for name, blob in [("q_net.pt", buf.getvalue())] + [
        (n, npy.getvalue()) for n in ("policy.npy", "initiation.npy", "availability.npy")
    ]:
        SIDE_EFFECTS.clear()
        with pytest.raises((pickle.UnpicklingError, ValueError)):  # torch's, NumPy's refusal
            NetworkOption._from_payload(meta, {**blobs, name: blob})
        assert SIDE_EFFECTS == [], name


def test_network_options_are_equal_only_with_the_same_tables_and_weights() -> None:
    a = NetworkOption(_policy([0.0, 1.0]), subgoal=1, policy=[1, 1, 1])
    same = NetworkOption(_policy([0.0, 1.0]), subgoal=1, policy=[1, 1, 1])
    other_weights = NetworkOption(_policy([0.0, 2.0]), subgoal=1, policy=[1, 1, 1])
    other_table = NetworkOption(_policy([0.0, 1.0]), subgoal=1, policy=[0, 1, 1])
    assert a == same
    assert a != other_weights and a != other_table
    assert a != Option([1, 1, 1], subgoal=1, n_actions=2)  # a tabular option is another kind


# --- base.py: the task ------------------------------------------------------------------------
def test_task_for_env_keeps_the_options_given() -> None:
    env = _chain(3)
    opts = OptionSet.for_env(env, [Option([1, 1, 0], subgoal=2, n_actions=2)])
    task = SkillTask.for_env(env, 1, options=opts)
    assert task.options is opts and task.options.n_actions == 3
    assert len(SkillTask.for_env(env, 1).options) == 0  # by default no options yet


# --- TabularSkillLearner on the compiled engine ------------------------------------------------
def _engine_task(task: SkillTask) -> SkillTask:
    import dataclasses

    from smile_sb3.engine import EngineEnv, tabulate

    return dataclasses.replace(task, engine=EngineEnv.of(task.env, world=tabulate(task.env)))


def test_compiled_acquisition_by_hand_and_its_arguments(monkeypatch: pytest.MonkeyPatch) -> None:
    """The by-hand chain of test_tabular_skill_by_hand_q_policy_and_steps, intrinsic reward 2:
    Q(2, 0) = 0.5 * 2 = 1, then 1 + 0.5 * (2 - 1) = 1.5; Q(3, 0) = 0.5 * 0.9 * 1 = 0.45."""
    from smile_sb3.engine import development

    calls: list[tuple[tuple[Any, ...], dict[str, Any], Any]] = []
    real = development.acquire_q

    def spy(*args: Any, **kwargs: Any) -> Any:
        res = real(*args, **kwargs)
        calls.append((args, kwargs, res))
        return res

    monkeypatch.setattr(development, "acquire_q", spy)
    task = _engine_task(_task(1, n=4, left=True, episodes=2, episode_steps=10, start_walk=0,
                              learning_rate=0.5, exploration_rate=0.0, gamma=0.9,
                              intrinsic_reward=2.0, max_option_steps=7,
                              option_termination="learned"))  # fmt: skip
    learner = TabularSkillLearner(interrupt=True, intra_option=True, tie_break="first")
    skill = learner.acquire(task, seed=4)
    ((args, kwargs, res),) = calls
    assert args[0] is task.engine and args[2] == 1  # the engine env, the subgoal
    assert args[1].n_actions == 2 and args[1].n_states == 4  # the option arrays of O^{k-1}
    assert kwargs == {
        "seed": 4, "episodes": 2, "episode_steps": 10, "start_walk": 0, "learning_rate": 0.5,
        "exploration_rate": 0.0, "gamma": 0.9, "intrinsic_reward": 2.0, "max_option_steps": 7,
        "interrupt": True, "intra_option": True, "tie_break": "first",
    }  # fmt: skip
    np.testing.assert_allclose(res.q_table, np.array([[0, 0], [0, 0], [1.5, 0], [0.45, 0]]))
    assert skill.engine == "compiled"
    assert skill.option.subgoal == 1 and skill.option.policy.tolist() == [0, 0, 0, 0]
    assert skill.option.termination is not None
    assert skill.option.termination.tolist() == [True, True, False, False]  # max Q <= 0
    assert skill.steps == {"primitive": 4, "decisions": 4, "episodes": 2, "reached": 2}
    assert skill.visit_counts.tolist() == [0, 2, 2, 2]


def test_compiled_acquisition_over_a_network_option_is_the_python_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """O^{k-1} holds a network option (always left, to state 0; it cannot start in state 2):
    the engine tabulates it through the indexer's observations. With nothing random (epsilon 0,
    ties to the first action, no walk) both paths give the same skill; intra-option learning
    updates the option's value where it would have taken the same primitive (state 3)."""
    net = NetworkOption(_policy([5.0, 0.0], obs_n=4), subgoal=0,
                        initiation=[True, True, False, True])  # fmt: skip
    env = _chain(4, left=True)
    opts = OptionSet.for_env(env, [net])
    settings = AcquisitionSettings(episodes=3, episode_steps=10, start_walk=0,
                                   exploration_rate=0.0, option_termination="learned")  # fmt: skip
    task = SkillTask.for_env(env, 1, settings, options=opts)
    learner = TabularSkillLearner(intra_option=True, tie_break="first")
    py = learner.acquire(task, seed=0)
    en = learner.acquire(_engine_task(task), seed=0)
    assert (py.engine, en.engine) == ("python", "compiled") and en.option.n_actions == 3
    assert py.steps == en.steps == {"primitive": 6, "decisions": 6, "episodes": 3, "reached": 3}
    assert py.visit_counts.tolist() == en.visit_counts.tolist() == [0, 3, 3, 3]
    assert py.option.policy.tolist() == en.option.policy.tolist()
    assert py.option.termination is not None and en.option.termination is not None
    assert py.option.termination.tolist() == en.option.termination.tolist()


def test_compiled_acquisition_refuses_options_made_for_other_primitives() -> None:
    task = _engine_task(_task(1, n=4))
    three = OptionSet(n_primitive=3, n_states=4)
    import dataclasses

    with pytest.raises(ValueError, match="the options were made for 3 primitive actions, the "
                       "world has 2"):  # fmt: skip
        TabularSkillLearner().acquire(dataclasses.replace(task, options=three), seed=0)


# --- base.py: the settings ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"episodes": 0}, ValueError, "episodes must be an int >= 1, got 0"),
        ({"episode_steps": 0}, ValueError, "episode_steps must be an int >= 1, got 0"),
        ({"start_walk": -1}, ValueError, "start_walk must be an int >= 0, got -1"),
        ({"max_option_steps": 0}, ValueError,
         "max_option_steps must be an int >= 1 or None, got 0"),
        ({"learning_rate": 0.0}, ValueError, "learning_rate must lie in (0, 1], got 0.0"),
        ({"learning_rate": 1.5}, ValueError, "learning_rate must lie in (0, 1], got 1.5"),
        ({"exploration_rate": -0.1}, ValueError,
         "exploration_rate must lie in [0, 1], got -0.1"),
        ({"gamma": 1.0}, ValueError, "gamma must lie in [0, 1), got 1.0"),
        ({"intrinsic_reward": 0}, ValueError, "intrinsic_reward must be a number > 0, got 0"),
        ({"intrinsic_reward": True}, ValueError,
         "intrinsic_reward must be a number > 0, got True"),
        ({"intrinsic_reward": "1"}, ValueError, "intrinsic_reward must be a number > 0, got '1'"),
        ({"option_termination": "never"}, ValueError,
         "option_termination must be 'subgoal' or 'learned', got 'never'"),
    ],
)  # fmt: skip
def test_settings_errors_name_the_field_and_the_value(
    kwargs: dict[str, Any], error: type, message: str
) -> None:
    import re

    with pytest.raises(error, match=f"^{re.escape(message)}$"):
        AcquisitionSettings(**kwargs)


def test_settings_accept_the_ends_of_their_ranges() -> None:
    s = AcquisitionSettings(episodes=1, episode_steps=1, start_walk=0, max_option_steps=1,
                            learning_rate=1.0, exploration_rate=0.0, gamma=0.0,
                            intrinsic_reward=0.5, option_termination="learned")  # fmt: skip
    assert (s.episodes, s.episode_steps, s.start_walk, s.max_option_steps) == (1, 1, 0, 1)
    ends = AcquisitionSettings(exploration_rate=1.0, max_option_steps=None,
                               intrinsic_reward=np.float32(2.0))  # fmt: skip
    assert ends.max_option_steps is None
    defaults = AcquisitionSettings()
    assert (defaults.episodes, defaults.episode_steps, defaults.start_walk) == (200, 200, 50)
    assert (defaults.learning_rate, defaults.exploration_rate, defaults.gamma) == (0.6, 0.2, 0.95)
    assert (defaults.intrinsic_reward, defaults.max_option_steps) == (1.0, 1000)
    assert defaults.option_termination == "subgoal"


def test_task_errors_name_the_argument_and_what_was_given() -> None:
    import re

    env = _chain()
    good = SkillTask.for_env(env, 2)
    for args, message in [
        (("not an env", good.options, good.indexer, 2), "env must be a Env, got str"),
        ((env, good.options, "ix", 2), "indexer must be a StateIndexer, got str"),
        ((env, good.options, good.indexer, True), "subgoal must be a state id (an int >= 0), "
         "got True"),
        ((env, good.options, good.indexer, 2.0), "subgoal must be a state id (an int >= 0), "
         "got 2.0"),
    ]:  # fmt: skip
        with pytest.raises(TypeError, match=f"^{re.escape(message)}$"):
            SkillTask(*args)  # type: ignore[arg-type]
    with pytest.raises(
        TypeError, match="^engine must be a smile_sb3.engine.EngineEnv or None, got str$"
    ):
        SkillTask(env, good.options, good.indexer, 2, engine="x")  # type: ignore[arg-type]
    assert SkillTask(env, good.options, good.indexer, np.int64(0)).subgoal == 0
    assert good.settings == AcquisitionSettings()
    assert good.indexer.n_states == 6 and good.engine is None


# --- base.py: the acquisition env's layers ------------------------------------------------------
def test_visit_counter_skips_the_state_after_a_step_that_ends_the_episode() -> None:
    from smile_sb3.skills import VisitCounter
    from smile_sb3.spaces import StateIndexer

    counts = np.zeros(4, dtype=np.int64)
    inner = gym.wrappers.TimeLimit(ChainEnv(4, terminal=2), max_episode_steps=3)
    env = VisitCounter(inner, StateIndexer(inner.observation_space), counts)
    env.reset(seed=0)  # 0
    env.step(1)  # 1
    assert env.step(1)[2] is True  # 2: terminal, not counted
    assert counts.tolist() == [1, 1, 0, 0]
    env.reset()
    env.step(0)  # 0
    env.step(0)  # 0
    assert env.step(0)[3] is True  # truncated at 3 steps: not counted
    assert counts.tolist() == [4, 1, 0, 0]


def _expected_walk(seed: int, max_steps: int, n: int, subgoal: int, resets: int) -> list[int]:
    """The start states a walk on ChainEnv(n) from 0 gives, drawn as StartWalk documents:
    its own generator ``default_rng([seed, 1])``, a length ``U{0..max_steps}``, then uniform
    primitives; a step onto the subgoal resets to 0 and the walk goes on."""
    rng = np.random.default_rng([seed, 1])
    starts = []
    for _ in range(resets):
        s = 0
        for _ in range(int(rng.integers(0, max_steps + 1))):
            a = int(rng.integers(2))
            s = max(0, s - 1) if a == 0 else min(n - 1, s + 1)
            if s == subgoal:
                s = 0
        starts.append(s)
    return starts


def test_start_walk_draws_its_lengths_and_actions_from_its_own_stream() -> None:
    from smile_sb3.skills import StartWalk
    from smile_sb3.spaces import StateIndexer

    inner = ChainEnv(6)
    walk = StartWalk(inner, 2, max_steps=4, seed=7, indexer=StateIndexer(inner.observation_space),
                     subgoal=3)  # fmt: skip
    starts = [int(walk.reset(seed=0)[0]) for _ in range(40)]
    assert starts == _expected_walk(7, 4, 6, 3, 40)
    rng = np.random.default_rng([7, 1])
    lengths = []
    for _ in range(40):
        k = int(rng.integers(0, 5))
        lengths.append(k)
        rng.integers(2, size=k)
    assert walk.primitive_steps == sum(lengths) > 0
    one = StartWalk(ChainEnv(6), 2, max_steps=1, seed=7, indexer=StateIndexer(spaces.Discrete(6)))
    assert {int(one.reset(seed=0)[0]) for _ in range(30)} == {0, 1}  # a walk of 0 or 1 step
    assert one.subgoal is None
    with pytest.raises(ValueError, match="^max_steps must be an int >= 0, got -1$"):
        StartWalk(ChainEnv(6), 2, max_steps=-1, seed=0, indexer=StateIndexer(spaces.Discrete(6)))


def test_start_walk_resets_when_the_env_ends_the_episode() -> None:
    from smile_sb3.skills import StartWalk
    from smile_sb3.spaces import StateIndexer

    inner = ChainEnv(4, terminal=1)  # stepping right from 0 ends the episode at 1
    walk = StartWalk(inner, 2, max_steps=30, seed=0, indexer=StateIndexer(spaces.Discrete(4)))
    starts = {int(walk.reset(seed=0)[0]) for _ in range(30)}
    assert starts == {0} and walk.primitive_steps > 0


def test_the_acquisition_walk_is_the_documented_stream_of_the_seed() -> None:
    acq = make_acquisition_env(_task(3, start_walk=5), seed=11)
    starts = [int(acq.env.reset(seed=0)[0]) for _ in range(30)]
    assert starts == _expected_walk(11, 5, 6, 3, 30)


def test_report_mask_keeps_the_wrappers_own_mask() -> None:
    from smile_sb3 import OptionsWrapper
    from smile_sb3.skills.base import ReportMask

    inner = gym.wrappers.TimeLimit(ChainEnv(3), max_episode_steps=1)
    opts = OptionSet.for_env(inner, [Option([1, 1, 0], subgoal=2, n_actions=2)])
    wrapped = OptionsWrapper(inner, opts)  # reports its mask where the episode ends
    env = ReportMask(wrapped, lambda: np.zeros(3, dtype=bool))
    env.reset(seed=0)
    *_, trunc, info = env.step(1)  # 0 -> 1: the option can start in 1
    assert trunc and info["action_mask"].tolist() == [True, True, True]


def test_acquisition_env_layers_read_the_settings() -> None:
    from smile_sb3.spaces import StateIndexer

    task = _task(2, gamma=0.7, max_option_steps=3, intrinsic_reward=2.5, start_walk=0)
    acq = make_acquisition_env(task, seed=0)
    base = acq.options_wrapper
    assert (base.gamma, base.max_option_steps, base.indexer) == (0.7, 3, task.indexer)
    assert acq.walk.max_steps == 0 and acq.walk.subgoal == 2
    acq.env.reset(seed=0)
    acq.env.step(1)
    _, r, term, _, info = acq.env.step(1)
    assert (r, term, info["reward_intrinsic"], info["reward_extrinsic"]) == (2.5, True, 2.5, 3.0)
    assert info["option_discount"] == 0.7
    # visit counts: room for every state and for the subgoal, int64
    assert acq.visit_counts.dtype == np.int64 and acq.visit_counts.shape == (6,)
    box = gym.wrappers.TimeLimit(gym.make("smile_sb3/FourRoom-v0").unwrapped, 10)

    def growing(subgoal: int) -> SkillTask:  # an integer-Box table bounded by max_states=50
        ix = StateIndexer(spaces.Box(0, 5, (2,), np.int64), max_states=50)
        return SkillTask(box, OptionSet.for_env(box), ix, subgoal)

    assert make_acquisition_env(growing(3), seed=0).visit_counts.shape == (50,)
    assert make_acquisition_env(growing(60), seed=0).visit_counts.shape == (61,)


def test_acquisition_env_offers_the_tasks_options() -> None:
    env = _chain(3)
    opts = OptionSet.for_env(env, [Option([1, 1, 0], subgoal=2, n_actions=2)])
    acq = make_acquisition_env(SkillTask.for_env(env, 1, options=opts), seed=0)
    assert acq.options_wrapper.options is opts and acq.env.action_space == spaces.Discrete(3)
    acq.env.reset(seed=0)
    # the option runs right toward its subgoal 2 and is stopped on arrival at the skill's 1
    obs, *_, info = acq.env.step(2)
    assert int(obs) == 1 and info["option"] == 0 and info["reward_intrinsic"] == 1.0


def test_network_option_weights_load_with_weights_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """The module's promise, explicit whatever torch's default (False before torch 2.6, which
    pyproject allows)."""
    seen: list[dict[str, Any]] = []
    real = th.load

    def load(*args: Any, **kwargs: Any) -> Any:
        seen.append(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(th, "load", load)
    option = NetworkOption(_policy([0.0, 1.0]), subgoal=1)
    NetworkOption._from_payload(*option._payload())
    assert [k.get("weights_only") for k in seen] == [True]
