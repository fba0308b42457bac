"""The SMDP replay buffers (smile_sb3/smdp_dqn/buffers.py): the behaviour their docstrings state,
on one- and two-env buffers filled by hand (found unchecked by mutation testing:
benchmarks/mutation.py, module ``buffers``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from smile_sb3.smdp_dqn.buffers import (
    SMDPDictReplayBuffer,
    SMDPDictReplayBufferSamples,
    SMDPReplayBuffer,
    SMDPReplayBufferSamples,
    option_steps_of,
)


def _buf(n_envs: int = 1, gamma: float = 0.5, size: int = 4, **kw: Any) -> SMDPReplayBuffer:
    return SMDPReplayBuffer(
        size,
        spaces.Discrete(8),
        spaces.Discrete(3),
        device="cpu",
        n_envs=n_envs,
        gamma=gamma,
        **kw,
    )


def _add(
    buf: SMDPReplayBuffer,
    infos: list[dict[str, Any]],
    obs: int = 0,
    nxt: int = 1,
    action: int = 2,
    reward: float = 1.0,
    done: bool = False,
    **kw: Any,
) -> None:
    n = len(infos)
    buf.add(
        np.full(n, obs),
        np.full(n, nxt),
        np.full(n, action),
        np.full(n, reward, np.float32),
        np.full(n, done),
        infos,
        **kw,
    )


def test_gamma_and_n_steps_arguments() -> None:
    assert _buf(gamma=1.0).gamma == 1.0  # 1 is allowed: (0, 1]
    assert type(_buf(gamma=1).gamma) is float
    for bad in (0.0, -0.1, 1.5):
        with pytest.raises(ValueError, match=rf"gamma must be in \(0, 1\], got gamma={bad!r}"):
            _buf(gamma=bad)
    with pytest.raises(ValueError, match="must be 1 for SMDP replay buffers, got n_steps=2"):
        _buf(n_steps=2)
    with pytest.raises(TypeError, match="need a Discrete action space"):
        SMDPReplayBuffer(4, spaces.Discrete(8), spaces.MultiDiscrete([2, 2]), gamma=0.5)


def test_initial_storage() -> None:
    b = _buf(n_envs=2, size=8)  # SB3: buffer_size transitions over all envs
    assert b.n_actions == 3
    assert b.option_steps.shape == (4, 2) and b.option_steps.dtype == np.int64
    assert (b.option_steps == 1).all()
    assert b.next_action_masks.shape == (4, 2, 3) and b.next_action_masks.all()


def test_one_info_per_env() -> None:
    b = _buf(n_envs=2)
    with pytest.raises(ValueError, match=r"expected 2 infos \(one per env\), got 1"):
        b.add(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2, bool), [{}])


def test_option_steps_values() -> None:
    b = _buf(n_envs=2)
    _add(b, [{"option_steps": 2.0}, {"option_steps": np.int64(3)}])  # integral floats are ints
    assert b.option_steps[0].tolist() == [2, 3]
    for bad in (0, -2, 1.5, False):
        with pytest.raises(
            ValueError,
            match=r"info\['option_steps'\] must be an integer >= 1, "
            rf"got {bad!r} \(env 1\)",
        ):
            _add(b, [{}, {"option_steps": bad}])


def test_option_discount_must_match_gamma_to_the_k() -> None:
    b = _buf(gamma=0.5)
    _add(b, [{"option_steps": 3, "option_discount": 0.125 * (1 + 1e-7)}])  # within rel 1e-6
    _add(b, [{"option_steps": 3, "option_discount": np.float32(0.125)}])
    with pytest.raises(
        ValueError,
        match=r"info\['option_discount'\]=0.126 is not "
        r"gamma\*\*option_steps=0.125 \(the buffer gamma=0.5, option_steps=3, env 0\)",
    ):
        _add(b, [{"option_steps": 3, "option_discount": 0.126}])
    with pytest.raises(ValueError, match="same gamma"):
        _add(b, [{"option_discount": 0.25}])  # k = 1 when missing: gamma**1 = 0.5


def test_masks_explicit_flat_and_from_info() -> None:
    b = _buf(n_envs=2, size=8)
    _add(b, [{}, {}], next_action_masks=np.array([1, 0, 1, 0, 1, 1]))  # reshaped per env
    assert b.next_action_masks[0].tolist() == [[True, False, True], [False, True, True]]
    _add(b, [{"next_action_mask": [0, 1, 0]}, {"next_action_mask": None}])
    assert b.next_action_masks[1].tolist() == [[False, True, False], [True, True, True]]
    # explicit masks win over the infos
    _add(b, [{"next_action_mask": [0, 0, 0]}, {}], next_action_masks=np.ones((2, 3), bool))
    assert b.next_action_masks[2].all()
    with pytest.raises(
        ValueError,
        match=r"info\['next_action_mask'\] must have shape \(3,\), "
        r"got \(2,\) \(env 1\)",
    ):
        _add(b, [{}, {"next_action_mask": [1, 1]}])


def test_a_wrapped_buffer_overwrites_the_oldest_slot() -> None:
    b = _buf(size=2)
    _add(b, [{"option_steps": 2, "next_action_mask": [1, 0, 0]}])
    _add(b, [{"option_steps": 3}])
    _add(b, [{"option_steps": 4}])  # back to slot 0
    assert b.option_steps[:, 0].tolist() == [4, 3]
    assert b.next_action_masks[0, 0].tolist() == [True, True, True]


def test_samples_by_hand() -> None:
    b = _buf(gamma=0.5, size=4)
    _add(
        b, [{"option_steps": 3, "next_action_mask": [1, 0, 1]}], obs=2, nxt=5, action=1, reward=0.75
    )
    _add(b, [{"TimeLimit.truncated": True}], obs=5, nxt=6, action=0, reward=-1.0, done=True)
    _add(b, [{}], obs=6, nxt=7, action=2, reward=2.0, done=True)
    s = b._get_samples(np.array([0, 1, 2]))
    assert isinstance(s, SMDPReplayBufferSamples)
    assert s.observations.flatten().tolist() == [2.0, 5.0, 6.0]
    assert s.next_observations.flatten().tolist() == [5.0, 6.0, 7.0]
    assert s.actions.shape == (3, 1) and s.actions.flatten().tolist() == [1, 0, 2]
    assert s.rewards.shape == (3, 1) and s.rewards.flatten().tolist() == [0.75, -1.0, 2.0]
    # truncated: not done (bootstraps); terminated: done
    assert s.dones.shape == (3, 1) and s.dones.flatten().tolist() == [0.0, 0.0, 1.0]
    assert s.discounts.dtype == th.float32 and s.discounts.shape == (3, 1)
    assert s.discounts.flatten().tolist() == [0.125, 0.5, 0.5]
    assert s.option_steps.dtype == th.int64 and s.option_steps.flatten().tolist() == [3, 1, 1]
    assert s.next_action_masks.tolist() == [[True, False, True], [True] * 3, [True] * 3]
    assert s.next_action_masks.device.type == "cpu" and s.discounts.device.type == "cpu"


def test_memory_efficient_next_observation_is_the_next_slot() -> None:
    b = _buf(size=3, optimize_memory_usage=True, handle_timeout_termination=False)
    _add(b, [{"option_steps": 2}], obs=1, nxt=4)
    _add(b, [{}], obs=4, nxt=6)
    _add(b, [{}], obs=6, nxt=0)  # last slot: its next observation wraps to slot 0
    s = b._get_samples(np.array([0, 1]))
    assert s.next_observations.flatten().tolist() == [4.0, 6.0]
    assert s.discounts.flatten().tolist() == [0.25, 0.5]


def test_sample_draws_env_columns_of_the_same_slot() -> None:
    b = _buf(n_envs=2, gamma=0.5)
    b.add(
        np.array([1, 2]),
        np.array([3, 4]),
        np.array([0, 1]),
        np.array([10.0, 20.0]),
        np.array([False, True]),
        [{"option_steps": 2}, {}],
        next_action_masks=np.array([[1, 0, 0], [0, 1, 0]]),
    )
    np.random.seed(0)  # noqa: NPY002  (SB3's buffers draw from the global NumPy RNG)
    s = b.sample(32)
    seen = set()
    for o, n, a, r, d, g, k, m in zip(
        s.observations,
        s.next_observations,
        s.actions,
        s.rewards,
        s.dones,
        s.discounts,
        s.option_steps,
        s.next_action_masks,
    ):
        row = (float(o), float(n), int(a), float(r), float(d), float(g), int(k), tuple(m.tolist()))
        assert row in {
            (1.0, 3.0, 0, 10.0, 0.0, 0.25, 2, (True, False, False)),
            (2.0, 4.0, 1, 20.0, 1.0, 0.5, 1, (False, True, False)),
        }
        seen.add(row[0])
    assert seen == {1.0, 2.0}  # both env columns are drawn


def _dict_buf(device: str = "cpu", **kw: Any) -> SMDPDictReplayBuffer:
    space = spaces.Dict({"pos": spaces.Discrete(8), "vec": spaces.Box(0.0, 1.0, (2,))})
    return SMDPDictReplayBuffer(4, space, spaces.Discrete(3), device=device, gamma=0.5, **kw)


def test_dict_buffer_samples_by_hand() -> None:
    b = _dict_buf()
    obs = {"pos": np.array([1]), "vec": np.array([[0.25, 0.5]], dtype=np.float32)}
    nxt = {"pos": np.array([6]), "vec": np.array([[1.0, 0.0]], dtype=np.float32)}
    b.add(obs, nxt, np.array([2]), np.array([3.0]), np.array([False]), [{"option_steps": 2}])
    s = b.sample(2)
    assert isinstance(s, SMDPDictReplayBufferSamples)
    assert s.observations["pos"].flatten().tolist() == [1.0, 1.0]
    assert s.observations["vec"].tolist() == [[0.25, 0.5], [0.25, 0.5]]
    assert s.next_observations["pos"].flatten().tolist() == [6.0, 6.0]
    assert s.next_observations["vec"].tolist() == [[1.0, 0.0], [1.0, 0.0]]
    assert s.actions.flatten().tolist() == [2, 2] and s.rewards.flatten().tolist() == [3.0, 3.0]
    assert s.dones.flatten().tolist() == [0.0, 0.0]
    assert s.discounts.flatten().tolist() == [0.25, 0.25]
    assert s.option_steps.flatten().tolist() == [2, 2]
    assert s.next_action_masks.tolist() == [[True] * 3] * 2
    with pytest.raises(ValueError, match="optimize_memory_usage=True is not supported with Dict"):
        _dict_buf(optimize_memory_usage=True)
    assert _dict_buf(optimize_memory_usage=False).n_actions == 3


class _BoxEnv(gym.Env[Any, int]):
    """Only spaces: VecNormalize reads the observation space."""

    def __init__(self, space: spaces.Space[Any]) -> None:
        self.observation_space = space
        self.action_space = spaces.Discrete(3)


def _vec_normalize(space: spaces.Space[Any]) -> VecNormalize:
    """A VecNormalize whose statistics are set by hand: obs (x - (1, 2)) / (2, 4), reward / 2."""
    vn = VecNormalize(DummyVecEnv([lambda: _BoxEnv(space)]), epsilon=0.0)
    for rms in vn.obs_rms.values() if isinstance(vn.obs_rms, dict) else [vn.obs_rms]:
        rms.mean = np.array([1.0, 2.0])
        rms.var = np.array([4.0, 16.0])
    vn.ret_rms.var = np.array(4.0)
    return vn


def test_sample_normalizes_observations_and_rewards_with_the_given_vec_normalize() -> None:
    box = spaces.Box(-10.0, 10.0, (2,))
    b = SMDPReplayBuffer(4, box, spaces.Discrete(3), device="cpu", gamma=0.5)
    b.add(
        np.array([[3.0, 6.0]]),
        np.array([[5.0, -2.0]]),
        np.array([1]),
        np.array([3.0]),
        np.array([False]),
        [{}],
    )
    s = b.sample(1, env=_vec_normalize(box))
    assert s.observations.tolist() == [[1.0, 1.0]]  # ((3 - 1) / 2, (6 - 2) / 4)
    assert s.next_observations.tolist() == [[2.0, -1.0]]
    assert s.rewards.tolist() == [[1.5]]  # 3 / sqrt(4)
    raw = b.sample(1)  # without env: as stored
    assert raw.observations.tolist() == [[3.0, 6.0]] and raw.rewards.tolist() == [[3.0]]


def test_dict_sample_normalizes_observations_and_rewards_with_the_given_vec_normalize() -> None:
    space = spaces.Dict({"pos": spaces.Box(-10.0, 10.0, (2,))})
    b = SMDPDictReplayBuffer(4, space, spaces.Discrete(3), device="cpu", gamma=0.5)
    b.add(
        {"pos": np.array([[3.0, 6.0]])},
        {"pos": np.array([[5.0, -2.0]])},
        np.array([1]),
        np.array([3.0]),
        np.array([False]),
        [{}],
    )
    s = b.sample(1, env=_vec_normalize(space))
    assert s.observations["pos"].tolist() == [[1.0, 1.0]]
    assert s.next_observations["pos"].tolist() == [[2.0, -1.0]]
    assert s.rewards.tolist() == [[1.5]]


def test_dict_sample_draws_env_columns_of_the_same_slot() -> None:
    space = spaces.Dict({"pos": spaces.Discrete(8)})
    b = SMDPDictReplayBuffer(4, space, spaces.Discrete(3), device="cpu", n_envs=2, gamma=0.5)
    b.add(
        {"pos": np.array([1, 2])},
        {"pos": np.array([3, 4])},
        np.array([0, 1]),
        np.array([10.0, 20.0]),
        np.array([False, False]),
        [{"option_steps": 2}, {}],
    )
    np.random.seed(0)  # noqa: NPY002  (SB3's buffers draw from the global NumPy RNG)
    s = b.sample(32)
    rows = set(
        zip(
            s.observations["pos"].flatten().tolist(),
            s.next_observations["pos"].flatten().tolist(),
            s.discounts.flatten().tolist(),
        )
    )
    assert rows == {(1.0, 3.0, 0.25), (2.0, 4.0, 0.5)}  # both columns, each its own fields


def test_dict_sample_refuses_a_normalizer_that_drops_the_dict() -> None:
    class Flattening:
        def __init__(self, flatten_call: int) -> None:
            self.calls, self.flatten_call = 0, flatten_call

        def normalize_obs(self, obs: Any) -> Any:
            self.calls += 1
            return np.zeros(2) if self.calls == self.flatten_call else obs

        def normalize_reward(self, reward: np.ndarray) -> np.ndarray:
            return reward

    b = _dict_buf()
    obs = {"pos": np.array([1]), "vec": np.array([[0.25, 0.5]], dtype=np.float32)}
    b.add(obs, obs, np.array([2]), np.array([3.0]), np.array([False]), [{}])
    for call in (1, 2):  # the observations, then the next observations
        with pytest.raises(TypeError, match="Dict observations expected"):
            b.sample(1, env=Flattening(call))  # type: ignore[arg-type]


def test_every_sampled_field_is_on_the_buffer_device() -> None:
    # "meta": a device other than the default CPU that needs no GPU (tensors without data)
    plain = SMDPReplayBuffer(4, spaces.Discrete(8), spaces.Discrete(3), device="meta", gamma=0.5)
    _add(plain, [{"option_steps": 2}])
    dict_ = _dict_buf(device="meta")
    obs = {"pos": np.array([1]), "vec": np.array([[0.25, 0.5]], dtype=np.float32)}
    dict_.add(obs, obs, np.array([2]), np.array([3.0]), np.array([False]), [{}])
    for s in (plain.sample(2), dict_.sample(2)):
        for name in s._fields:
            tensors = getattr(s, name)
            for t in tensors.values() if isinstance(tensors, dict) else [tensors]:
                assert t.device.type == "meta", name


def test_option_steps_of_with_missing_names_the_env_and_its_keys() -> None:
    infos: list[dict[str, Any]] = [{"option_steps": 2}, {"reward": 1.0, "a": 0}]
    with pytest.raises(
        ValueError,
        match=r"^PPO needs info\['option_steps'\] \(the primitive steps of the decision\) on "
        r"every step; env 1 returned an info with the keys \['a', 'reward'\]: wrap the env$",
    ):
        option_steps_of(infos, 0.9, learner="PPO", missing="wrap the env")
    assert option_steps_of(infos[:1], 0.9, learner="PPO", missing="x").tolist() == [2]
    # without `missing` a missing k is a primitive step, also after an env that has one
    assert option_steps_of([{}, {"option_steps": 3}, {}], 0.9, learner="PPO").tolist() == [1, 3, 1]


def test_a_long_option_float32_discount_that_underflowed_is_accepted() -> None:
    b = _buf(gamma=0.5)
    # 0.5**150 = 7e-46 is below float32's smallest subnormal: a float32 info holds 0.0
    assert float(np.float32(0.5**150)) == 0.0
    _add(b, [{"option_steps": 150, "option_discount": np.float32(0.5**150)}])
    assert b.option_steps[0, 0] == 150


def test_memory_efficient_buffer_reads_the_next_slots_observation() -> None:
    # SB3's memory-efficient variant keeps one observation array: a slot's next observation is
    # the observation stored in the next slot, not the next_obs given to add
    b = _buf(size=3, optimize_memory_usage=True, handle_timeout_termination=False)
    assert b.optimize_memory_usage and not hasattr(b, "next_observations")
    _add(b, [{}], obs=1, nxt=4)
    _add(b, [{}], obs=5, nxt=6)
    assert b._get_samples(np.array([0])).next_observations.flatten().tolist() == [5.0]
    plain = _buf(size=3)
    _add(plain, [{}], obs=1, nxt=4)
    _add(plain, [{}], obs=5, nxt=6)
    assert plain._get_samples(np.array([0])).next_observations.flatten().tolist() == [4.0]
