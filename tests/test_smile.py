"""The SMILe development loop: skills, boredom, determinism, checkpoints, other envs."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from smile_sb3 import OptionQLearning, OptionSet, OptionsWrapper, SMILe
from smile_sb3.callbacks import DevelopmentCallback
from smile_sb3.smile import IterationRecord, TabularSkillLearner

SMALL = {"babbling_episodes": 10, "acquisition_episodes": 60}


@pytest.fixture(scope="module")
def developed() -> SMILe:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0)
    agent.develop(n_skills=4)
    return agent


def test_four_room_develops_four_skills(developed: SMILe) -> None:
    opts = developed.options
    assert len(opts) == 4 and len(developed.records) == 4
    assert len(set(opts.subgoals)) == 4
    for k, (o, rec) in enumerate(zip(opts, developed.records)):
        assert o.subgoal == rec.subgoal and o.n_actions == 4 + k  # options over O^{k-1}
        assert rec.steps["babbling_primitive"] > 0 and rec.steps["acquisition_episodes"] == 200
        assert len(rec.babbling_counts) == 104 and len(rec.interest) == 104
        assert rec.initiation_size == int(o.initiation.sum()) > 0
        assert not o.can_start(o.subgoal)
    # later options do call earlier ones
    assert any((o.policy >= 4).any() for o in opts[1:])


def test_first_subgoal_in_a_room_not_on_a_wall(developed: SMILe) -> None:
    env = developed.env.unwrapped
    r, c = env.cell(developed.options[0].subgoal)
    walls = env.walls
    assert not any(walls[r + dr, c + dc] for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)))


def test_boredom_effect(developed: SMILe) -> None:
    """§3.2: after learning a skill, a new babbling phase with it lowers its subgoal's interest."""
    recs = developed.records
    for k in range(3):
        g = recs[k].subgoal
        assert g is not None
        before, after = recs[k].interest[g], recs[k + 1].interest[g]
        assert after < before
        assert recs[k + 1].argmax_state != g  # no longer the most interesting state
        assert after < float(np.nanmedian(np.array(recs[k + 1].interest, dtype=float)))


def test_same_seed_byte_identical_options(tmp_path: Path, developed: SMILe) -> None:
    again = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0)
    again.develop(4)
    a = developed.options.save(tmp_path / "a")
    b = again.options.save(tmp_path / "b")
    assert a.read_bytes() == b.read_bytes()
    other = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=1, **SMALL)
    other.develop(4)
    assert other.options.to_bytes() != developed.options.to_bytes()


class _Crash(DevelopmentCallback):
    """Simulates the process dying right after skill 2 is checkpointed."""

    def on_iteration_end(self, agent: SMILe, record: IterationRecord) -> bool:
        if len(agent.options) == 2:
            raise KeyboardInterrupt("killed")
        return True


def test_killed_after_skill_two_and_resumed(tmp_path: Path, developed: SMILe) -> None:
    env = gym.make("smile_sb3/FourRoom-v0")
    agent = SMILe(env, seed=0, checkpoint_dir=tmp_path)
    with pytest.raises(KeyboardInterrupt):
        agent.develop(4, callback=_Crash())
    resumed = SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"))
    assert len(resumed.options) == 2 and len(resumed.records) == 2
    resumed.develop(4)
    assert resumed.options.to_bytes() == developed.options.to_bytes()
    assert [r.subgoal for r in resumed.records] == [r.subgoal for r in developed.records]


def test_callbacks_per_phase_in_order() -> None:
    calls: list[str] = []

    class Spy(DevelopmentCallback):
        def on_development_start(self, agent, n_skills):
            calls.append("start")

        def on_babbling_end(self, agent, record):
            calls.append("babbling")

        def on_motivating_end(self, agent, record):
            calls.append("motivating")

        def on_acquisition_end(self, agent, record, option):
            calls.append("acquisition")

        def on_iteration_end(self, agent, record):
            calls.append("iteration")
            return len(agent.options) < 1  # stop after the first skill

        def on_development_end(self, agent):
            calls.append("end")

    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, **SMALL)
    agent.develop(3, callback=Spy(), progress_bar=True)
    assert calls == ["start", "babbling", "motivating", "acquisition", "iteration", "end"]
    assert len(agent.options) == 1


def test_flat_interest_sends_back_to_babbling() -> None:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, min_prominence=1e9,
                  max_repeated_babbling=2, babbling_episodes=2)
    with pytest.warns(UserWarning, match="flat"):
        opts = agent.develop(2)
    assert len(opts) == 0 and agent.flattened
    rec = agent.records[0]
    assert rec.subgoal is None and rec.babbling_phases == 3 and rec.repeated_babbling == 2
    assert rec.steps["babbling_episodes"] == 6


def test_develop_none_is_bounded() -> None:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, **SMALL)
    with pytest.warns(UserWarning, match="not flattened after 2 skills"):
        opts = agent.develop(None, max_skills=2)
    assert len(opts) == 2 and not agent.flattened


def test_develop_until_flat_with_none() -> None:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, min_prominence=0.6,
                  max_repeated_babbling=0, **SMALL)
    opts = agent.develop(None)
    assert agent.flattened and agent.records[-1].subgoal is None
    assert len(opts) == len(agent.records) - 1


@pytest.mark.parametrize("measure", ["entropy", "controllability"])
def test_other_local_interest_measures(measure: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # the record's rho is the named measure of the babbling model the iteration built
    from smile_sb3.interest import get_local_interest, smile_local_interest

    models: list = []
    motivate = SMILe.motivate
    monkeypatch.setattr(
        SMILe, "motivate", lambda self, m, rec=None: models.append(m) or motivate(self, m, rec)
    )
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, local_interest=measure, **SMALL)
    agent.develop(1)
    model, rec = models[-1], agent.records[0]
    idx = model.states()
    P = model.matrix(idx)
    rho = get_local_interest(measure)(
        P, action_matrices=model.action_matrices(agent.options.n_actions, idx)
    )
    np.testing.assert_allclose(rec.visited_local_interest, rho, rtol=1e-12, atol=1e-12)
    assert not np.allclose(rho, smile_local_interest(P))  # not the default measure


def test_parameters_are_used() -> None:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, babbling_episodes=3,
                  babbling_episode_steps=100, acquisition_episodes=7,
                  acquisition_episode_steps=20, initiation_coverage=0.5, interest_gamma=0.5)
    agent.develop(1)
    rec = agent.records[0]
    assert rec.steps["babbling_decisions"] == 300 * rec.babbling_phases
    assert rec.steps["acquisition_episodes"] <= 7
    full = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, babbling_episodes=3,
                 babbling_episode_steps=100, acquisition_episodes=7,
                 acquisition_episode_steps=20, initiation_coverage=1.0, interest_gamma=0.5)
    full.develop(1)
    assert full.records[0].initiation_size > rec.initiation_size
    everywhere = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, initiation_rule="all", **SMALL)
    everywhere.develop(1)
    assert everywhere.records[0].initiation_size == 103


def test_custom_initiation_rule_and_resume(tmp_path: Path) -> None:
    def near(counts: np.ndarray, subgoal: int) -> np.ndarray:
        mask = np.zeros(counts.shape, bool)
        mask[max(0, subgoal - 3): subgoal] = True
        return mask

    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, initiation_rule=near,
                  checkpoint_dir=tmp_path, **SMALL)
    agent.develop(1)
    assert agent.records[0].initiation_size == 3
    with pytest.raises(ValueError, match="custom initiation_rule"):
        SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"))
    again = SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"), initiation_rule=near)
    assert len(again.options) == 1
    with pytest.raises(ValueError, match="initiation_rule"):
        SMILe(gym.make("smile_sb3/FourRoom-v0"), initiation_rule="nearby")


@pytest.mark.parametrize("env_id,kwargs", [("FrozenLake-v1", {}), ("CliffWalking-v1", {})])
def test_gymnasium_toy_text_end_to_end(tmp_path: Path, env_id: str, kwargs: dict) -> None:
    env = gym.make(env_id, **kwargs)
    agent = SMILe(env, seed=0, babbling_episodes=20, babbling_episode_steps=200,
                  acquisition_episodes=100)
    options = agent.develop(n_skills=2)
    assert len(options) == 2
    options.save(tmp_path / "opts")
    loaded = OptionSet.load(tmp_path / "opts", gym.make(env_id, **kwargs))
    assert loaded == options
    task = OptionsWrapper(gym.make(env_id, **kwargs), loaded, gamma=0.95)
    model = OptionQLearning(task, seed=0).learn(3000)
    assert model.q_table.shape == (env.observation_space.n, 6)
    assert model.num_timesteps == 3000
    # the options ran: some decisions took several primitive steps
    assert model.num_primitive_steps > model.num_timesteps


def test_bad_arguments() -> None:
    env = gym.make("smile_sb3/FourRoom-v0")
    with pytest.raises(ValueError, match="interest_gamma"):
        SMILe(env, interest_gamma=1.0)
    with pytest.raises(ValueError, match="gamma"):
        SMILe(env, gamma=-0.5)
    with pytest.raises(ValueError, match="babbling_episodes"):
        SMILe(env, babbling_episodes=0)
    with pytest.raises(ValueError, match="local_interest"):
        SMILe(env, local_interest="novelty")
    with pytest.raises(TypeError, match="Discrete primitive action space"):
        SMILe(gym.make("MountainCarContinuous-v0"))
    with pytest.raises(ValueError, match="n_skills"):
        SMILe(env).develop(-1)
    with pytest.raises(FileNotFoundError):
        SMILe.resume("/nonexistent/dir", env)


def test_resume_rejects_other_env(tmp_path: Path) -> None:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, checkpoint_dir=tmp_path, **SMALL)
    agent.develop(1)
    from smile_sb3 import OptionsFileError

    with pytest.raises(OptionsFileError):
        SMILe.resume(tmp_path, gym.make("FrozenLake-v1"))
    (tmp_path / "checkpoint.zip").write_bytes(b"garbage")
    with pytest.raises(OptionsFileError, match="corrupt"):
        SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"))


def test_learned_termination_is_saved_and_used(tmp_path: Path) -> None:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, option_termination="learned",
                  acquisition_episodes=15, babbling_episodes=10)
    opts = agent.develop(2)
    for o in opts:
        assert o.termination is not None and o.termination.any()
        assert not (o.initiation & o.termination).any()  # never starts where it would stop
        s = int(np.flatnonzero(o.termination)[0])
        assert o.terminates(s)
    back = OptionSet.load(opts.save(tmp_path / "o"), gym.make("smile_sb3/FourRoom-v0"))
    assert back == opts and np.array_equal(back[0].termination, opts[0].termination)
    plain = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, acquisition_episodes=15,
                  babbling_episodes=10, option_termination="subgoal")
    assert all(o.termination is None for o in plain.develop(1))
    # the default: learned with the tabular learner, the same options as asking for it
    default = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, acquisition_episodes=15,
                    babbling_episodes=10)
    assert default.option_termination == "learned"
    assert default.develop(2) == opts
    with pytest.raises(ValueError, match="option_termination"):
        SMILe(gym.make("smile_sb3/FourRoom-v0"), option_termination="never")


class _BoxGrid(gym.Env):
    """A 4x4 grid observed as an integer Box (x, y): the growing state table."""

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Box(0, 3, shape=(2,), dtype=np.int64)
        self.action_space = gym.spaces.Discrete(4)
        self.pos = np.zeros(2, dtype=np.int64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = np.zeros(2, dtype=np.int64)
        return self.pos.copy(), {}

    def step(self, action):
        d = [(1, 0), (0, 1), (-1, 0), (0, -1)][int(action)]
        if self.np_random.random() < 0.2:
            d = [(1, 0), (0, 1), (-1, 0), (0, -1)][int(self.np_random.integers(4))]
        self.pos = np.clip(self.pos + d, 0, 3)
        return self.pos.copy(), 0.0, False, False, {}


def test_integer_box_observations_end_to_end(tmp_path: Path) -> None:
    env = gym.wrappers.TimeLimit(_BoxGrid(), 100)
    agent = SMILe(env, seed=0, babbling_episodes=5, acquisition_episodes=30)
    opts = agent.develop(2)
    assert len(opts) == 2 and agent.indexer.n_states == 16
    back = OptionSet.load(opts.save(tmp_path / "o"), gym.wrappers.TimeLimit(_BoxGrid(), 100))
    assert back == opts
    task = OptionsWrapper(gym.wrappers.TimeLimit(_BoxGrid(), 100), back, gamma=0.95)
    model = OptionQLearning(task, seed=0).learn(2000)  # masks respected, no error
    assert model.num_timesteps == 2000


def test_resume_needs_the_custom_learner_and_keeps_the_seed(tmp_path: Path) -> None:
    class Wrapped(TabularSkillLearner):
        pass

    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, checkpoint_dir=tmp_path,
                  skill_learner=Wrapped(), **SMALL)
    agent.develop(1)
    with pytest.raises(ValueError, match="skill_learner"):
        SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"))
    with pytest.raises(ValueError, match="seed cannot be overridden"):
        SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"), skill_learner=Wrapped(),
                     seed=3)
    again = SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"), skill_learner=Wrapped())
    assert isinstance(again.skill_learner, Wrapped)


def test_more_bad_arguments() -> None:
    env = gym.make("smile_sb3/FourRoom-v0")
    with pytest.raises(ValueError, match="max_option_steps"):
        SMILe(env, max_option_steps=0)
    with pytest.raises(ValueError, match="intrinsic_reward"):
        SMILe(env, intrinsic_reward=0.0)
    with pytest.raises(TypeError, match="min_prominence"):
        SMILe(env, min_prominence="x")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="skill_learner"):
        SMILe(env, skill_learner=object())  # type: ignore[arg-type]
    from smile_sb3.skills import DQNSkillLearner

    with pytest.raises(ValueError, match="option_termination='learned' needs the tabular"):
        SMILe(env, option_termination="learned", skill_learner=DQNSkillLearner(100))
    # the default with a learner that only stops at the subgoal is the paper's
    assert SMILe(env, skill_learner=DQNSkillLearner(100)).option_termination == "subgoal"
    from stable_baselines3.common.callbacks import CheckpointCallback

    with pytest.raises(TypeError, match="DevelopmentCallback"):
        SMILe(env, **SMALL).develop(1, callback=CheckpointCallback(10, "/tmp"))  # type: ignore[arg-type]


def test_record_names_the_interest_solver(developed: SMILe) -> None:
    assert {r.interest_solver for r in developed.records} == {"direct"}  # 104 states
    # a model of more than DIRECT_MAX_STATES visited states is solved iteratively
    from smile_sb3.interest import DIRECT_MAX_STATES
    from smile_sb3.model import TransitionModel

    n = DIRECT_MAX_STATES + 10
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0)
    model = TransitionModel(None)
    for s in range(n - 1):
        model.update(s, s + 1)
        model.update(s + 1, s)
    rec = IterationRecord(iteration=0)
    agent.motivate(model, rec)
    assert rec.interest_solver == "iterative"


def test_records_store_visited_states_only_and_read_old_records(developed: SMILe) -> None:
    rec = developed.records[0]
    d = rec.to_dict()
    assert "interest" not in d and "babbling_counts" not in d  # no per-state lists
    assert d["n_states"] == 104 and len(d["visited_states"]) == len(d["visited_interest"])
    assert d["visited_states"] == sorted(d["visited_states"])
    assert len(d["visited_states"]) == len(d["visited_counts"]) == len(d["visited_local_interest"])
    # the dense views: 0 / None outside the visited states, the stored values inside
    dense = rec.interest
    assert len(dense) == 104
    assert [dense[s] for s in rec.visited_states] == rec.visited_interest
    assert all(v is None for s, v in enumerate(dense) if s not in set(rec.visited_states))
    assert sum(rec.babbling_counts) == sum(rec.visited_counts) > 0
    # a record of an older version (dense lists of n_states) reads into the same fields
    old = {k: v for k, v in d.items() if not k.startswith("visited_") and k != "n_states"}
    old.update(babbling_counts=rec.babbling_counts, local_interest=rec.local_interest,
               interest=dense)
    back = IterationRecord.from_dict(old)
    assert back.visited_states == rec.visited_states and back.n_states == 104
    assert back.visited_interest == rec.visited_interest
    assert back.visited_counts == rec.visited_counts
    assert back.visited_local_interest == rec.visited_local_interest
    with pytest.raises(ValueError, match="name must be one of"):
        rec.dense("rho")


def test_checkpoint_without_option_termination_resumes_as_the_paper(tmp_path: Path) -> None:
    """Checkpoints written before the field existed had the paper's termination."""
    import json
    import zipfile

    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, checkpoint_dir=tmp_path,
                  option_termination="subgoal", **SMALL)  # fmt: skip
    agent.develop(1)
    ck = tmp_path / "checkpoint.zip"
    with zipfile.ZipFile(ck) as zf:
        files = {n: zf.read(n) for n in zf.namelist()}
        # compressed members with the zip epoch as their date (no wall-clock time in the file)
        assert {(i.compress_type, i.date_time) for i in zf.infolist()} == {
            (zipfile.ZIP_DEFLATED, (1980, 1, 1, 0, 0, 0))
        }
    state = json.loads(files["state.json"])
    assert state["config"].pop("option_termination") == "subgoal"
    files["state.json"] = json.dumps(state).encode()
    old = tmp_path / "old" / "checkpoint.zip"
    old.parent.mkdir()
    with zipfile.ZipFile(old, "w") as zf:
        for n, b in files.items():
            zf.writestr(n, b)
    back = SMILe.resume(old, gym.make("smile_sb3/FourRoom-v0"))
    assert back.option_termination == "subgoal"
    assert SMILe.resume(ck, gym.make("smile_sb3/FourRoom-v0")).option_termination == "subgoal"
