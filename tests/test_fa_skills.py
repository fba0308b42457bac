"""Function approximation in the development loop: DQNSkillLearner and NetworkOption."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback

from smile_sb3 import OptionSet, OptionsWrapper, SMILe
from smile_sb3.envs import FourRoomEnv
from smile_sb3.options import OptionsFileError
from smile_sb3.skills import DQNSkillLearner, NetworkOption
from smile_sb3.skills.dqn import (
    _from_json,
    _to_json,
    availability_table,
    greedy_table,
    space_from_json,
    space_to_json,
)
from smile_sb3.smdp_dqn import SMDPDQN


class GridObs(gym.ObservationWrapper[np.ndarray, Any, Any]):
    """FrozenLake with ``MultiDiscrete([4, 4])`` (row, col) observations: a vector input."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        self.observation_space = spaces.MultiDiscrete([4, 4])

    def observation(self, observation: Any) -> np.ndarray:
        return np.array(divmod(int(observation), 4), dtype=np.int64)


def _frozen_lake(vector: bool = False) -> gym.Env[Any, Any]:
    env = gym.make("FrozenLake-v1", is_slippery=False)
    return GridObs(env) if vector else env


def _develop(env: gym.Env[Any, Any], n_skills: int = 2, seed: int = 0) -> SMILe:
    agent = SMILe(
        env,
        seed=seed,
        babbling_episodes=5,
        babbling_episode_steps=50,
        acquisition_episode_steps=50,
        acquisition_start_walk=3,
        skill_learner=DQNSkillLearner(
            total_timesteps=400, learning_starts=50, policy_kwargs={"net_arch": [32]}
        ),
    )
    agent.develop(n_skills=n_skills)
    return agent


def _all_observations(env: gym.Env[Any, Any]) -> list[Any]:
    from smile_sb3.spaces import StateIndexer

    ix = StateIndexer(env.observation_space)
    return [ix.observation(s) for s in range(ix.n_states)]


@pytest.mark.parametrize("vector", [False, True], ids=["discrete", "multidiscrete"])
def test_develop_save_load_act_identically(tmp_path: Path, vector: bool) -> None:
    env = _frozen_lake(vector)
    agent = _develop(env)
    options = agent.options
    assert len(options) == 2
    assert all(isinstance(o, NetworkOption) for o in options)
    assert options[1].n_actions == 5  # 4 primitives + the first option
    path = options.save(tmp_path / "options")
    loaded = OptionSet.load(path, env)
    assert loaded == options
    assert loaded.to_bytes() == options.to_bytes()
    for o1, o2 in zip(options, loaded):
        assert isinstance(o2, NetworkOption)
        acts = [o1.act(s, obs) for s, obs in enumerate(_all_observations(env))]
        assert acts == [o2.act(s, obs) for s, obs in enumerate(_all_observations(env))]
        # The tabular fallback is the network's greedy action in each state.
        assert acts == o1.policy.tolist() == [o2.act(s) for s in range(o2.n_states)]
        np.testing.assert_array_equal(o1.initiation, o2.initiation)
    # The option's choices respect the earlier option's initiation set.
    second = options[1]
    assert isinstance(second, NetworkOption)
    assert second.availability is not None
    for s in range(second.n_states):
        assert second.availability[s, second.policy[s]]

    # Executing the loaded options gives the same trajectories as the originals.
    def rollout(opts: OptionSet) -> list[tuple[int, float, int]]:
        w = OptionsWrapper(_frozen_lake(vector), opts, gamma=0.95)
        rng = np.random.default_rng(1)
        w.reset(seed=3)
        out = []
        for _ in range(40):
            a = int(rng.choice(np.flatnonzero(w.action_masks())))
            _, r, term, trunc, info = w.step(a)
            out.append((w.state, float(r), int(info["option_steps"])))
            if term or trunc:
                w.reset()
        return out

    assert rollout(options) == rollout(loaded)


def test_same_seed_same_options() -> None:
    a = _develop(_frozen_lake(), n_skills=1, seed=3).options
    b = _develop(_frozen_lake(), n_skills=1, seed=3).options
    assert a.to_bytes() == b.to_bytes()


def test_records_and_steps_are_filled() -> None:
    agent = _develop(_frozen_lake(), n_skills=1)
    steps = agent.records[0].steps
    assert steps["acquisition_decisions"] == 400
    assert steps["acquisition_primitive"] >= 400
    assert steps["acquisition_episodes"] > 0
    assert agent.records[0].initiation_size > 0
    assert agent.options[0].meta["learner"] == "DQNSkillLearner"


def test_four_room_skill_with_network() -> None:
    env = gym.wrappers.TimeLimit(FourRoomEnv(), max_episode_steps=200)
    agent = SMILe(
        env,
        seed=0,
        babbling_episodes=2,
        babbling_episode_steps=200,
        acquisition_episode_steps=50,
        skill_learner=DQNSkillLearner(total_timesteps=300, learning_starts=50),
    )
    options = agent.develop(n_skills=1)
    assert isinstance(options[0], NetworkOption)
    assert options[0].n_states == 104
    w = OptionsWrapper(env, options)
    w.reset(seed=0)
    rng = np.random.default_rng(0)
    ran = 0
    for _ in range(300):
        mask = w.action_masks()
        a = 4 if mask[4] else int(rng.integers(4))
        _, _, term, trunc, info = w.step(a)
        ran += int(info["option"] == 0)
        if term or trunc:
            w.reset()
    assert ran > 0


def test_network_option_direct_use_and_errors() -> None:
    env = _frozen_lake()
    model = SMDPDQN("MlpPolicy", env, seed=0, device="cpu")
    option = NetworkOption(model.policy, subgoal=15)  # type: ignore[arg-type]
    assert option.n_states == 16 and option.kind == "network"
    obs = np.int64(5)
    q = option.q_values(obs)
    assert q.shape == (4,)
    assert option.act(5, obs) == int(np.argmax(q))
    avail = np.ones((16, 4), dtype=bool)
    avail[:, int(np.argmax(q))] = False
    masked = NetworkOption(model.policy, subgoal=15, availability=avail)  # type: ignore[arg-type]
    assert masked.act(5, obs) != int(np.argmax(q))
    # The answer is remembered per state until clear_cache() (e.g. after changing weights).
    with th.no_grad():
        last: Any = option.q_policy.q_net.q_net[-1]
        last.bias.copy_(th.tensor([0.0, 0.0, 1e6, 0.0]))
    assert option.act(5, obs) == int(np.argmax(q))
    option.clear_cache()
    assert option.act(5, obs) == 2
    with pytest.raises(TypeError, match="MaskableDQNPolicy"):
        NetworkOption(object(), subgoal=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="availability must have shape"):
        NetworkOption(model.policy, subgoal=1, availability=np.ones((16, 3), bool))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="total_timesteps"):
        DQNSkillLearner(total_timesteps=0)
    with pytest.raises(ValueError, match="come from the SMILe agent"):
        DQNSkillLearner(gamma=0.9)
    with pytest.raises(TypeError, match="cannot be stored"):
        DQNSkillLearner(policy_kwargs={"net_arch": [object()]})


def test_untrusted_class_reference_is_refused(tmp_path: Path) -> None:
    env = _frozen_lake()
    model = SMDPDQN("MlpPolicy", env, seed=0, device="cpu")
    opts = OptionSet.for_env(env, [NetworkOption(model.policy, subgoal=15)])  # type: ignore[arg-type]
    import io
    import json
    import zipfile

    data = opts.to_bytes()
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    manifest = json.loads(members["manifest.json"])
    manifest["options"][0]["network"]["policy_class"] = "os:system"
    members["manifest.json"] = json.dumps(manifest).encode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for n, b in members.items():
            zf.writestr(n, b)
    with pytest.raises((OptionsFileError, ValueError), match="not allowed"):
        OptionSet.from_bytes(buf.getvalue())


def test_json_helpers_round_trip() -> None:
    for space in [
        spaces.Discrete(5, start=2),
        spaces.MultiDiscrete([2, 3]),
        spaces.Box(0, 1, shape=(3,)),
        spaces.MultiBinary(4),
        spaces.Dict({"a": spaces.Discrete(2), "b": spaces.Box(-1, 1, (2,))}),
        spaces.Tuple([spaces.Discrete(2), spaces.Discrete(3)]),
    ]:
        assert space_from_json(space_to_json(space)) == space
    kwargs = {"net_arch": [64, 64], "activation_fn": th.nn.Tanh, "optimizer_kwargs": {"eps": 1e-5}}
    assert _from_json(_to_json(kwargs, "kw")) == kwargs


def test_tables() -> None:
    env = _frozen_lake()
    model = SMDPDQN("MlpPolicy", env, seed=0, device="cpu")
    opts = OptionSet.for_env(env)
    avail = availability_table(opts, 16)
    assert avail.all() and avail.shape == (16, 4)
    table = greedy_table(model.policy, [np.int64(s) for s in range(16)], avail)  # type: ignore[arg-type]
    single = [int(model.policy.predict(np.int64(s), deterministic=True)[0]) for s in range(16)]
    assert table.tolist() == single


def test_checkpoint_resume_with_network_options(tmp_path: Path) -> None:
    def agent(**kw: Any) -> SMILe:
        return SMILe(
            _frozen_lake(),
            seed=5,
            babbling_episodes=5,
            babbling_episode_steps=50,
            acquisition_episode_steps=50,
            skill_learner=DQNSkillLearner(total_timesteps=200, learning_starts=50),
            **kw,
        )

    full = agent().develop(n_skills=2)
    first = agent(checkpoint_dir=tmp_path)
    first.develop(n_skills=1)
    resumed = SMILe.resume(
        tmp_path,
        _frozen_lake(),
        skill_learner=DQNSkillLearner(total_timesteps=200, learning_starts=50),
    )
    assert isinstance(resumed.options[0], NetworkOption)
    assert resumed.develop(n_skills=2).to_bytes() == full.to_bytes()


class _Infos(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.infos: list[dict[str, Any]] = []

    def _on_step(self) -> bool:
        self.infos.extend(self.locals["infos"])
        return True


def test_network_options_in_subprocess_envs() -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    options = _develop(_frozen_lake(), n_skills=1).options
    venv = make_vec_env(
        lambda: _frozen_lake(),
        n_envs=2,
        wrapper_class=OptionsWrapper,
        wrapper_kwargs={"options": options},
        vec_env_cls=SubprocVecEnv,
        seed=0,
    )
    try:
        model = SMDPDQN("MlpPolicy", venv, learning_starts=20, seed=0, device="cpu")
        infos = _Infos()
        model.learn(60, callback=infos)
        # the workers ran the network option (unpickled there) for whole decisions, and the
        # learner counted the primitive steps the workers reported
        ran = [i for i in infos.infos if i["option"] >= 0]
        assert ran and all(i["option_steps"] >= 1 for i in ran)
        assert model.primitive_steps == sum(i["option_steps"] for i in infos.infos)
        assert model.num_timesteps == len(infos.infos) >= 60
    finally:
        venv.close()
