"""SMDPDQN, its SMDP replay buffers and masked policies.

Covers: gamma**k discounts in the buffers, truncation bootstrapping, n-step rejection, the masked
SMDP target on a hand-set batch, masks in exploration / greedy choice (hypothesis), next-state
masks across VecEnv auto-resets, SubprocVecEnv training (fake and real OptionsWrapper),
save/load, logging, and exact equivalence with DQN when the env has no masks.
"""

from __future__ import annotations

import csv
import functools
import inspect
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit
from hypothesis import given, settings
from hypothesis import strategies as st
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
from stable_baselines3.dqn.policies import DQNPolicy
from stochastic import check_categorical

from smile_sb3 import Option, OptionSet, OptionsWrapper
from smile_sb3.smdp_dqn import (
    SMDPDQN,
    MaskableDQNPolicy,
    SMDPDictReplayBuffer,
    SMDPDictReplayBufferSamples,
    SMDPReplayBuffer,
    SMDPReplayBufferSamples,
)

# Most fakes below report no terminal mask on truncation; SMDPDQN warns once about it
# (checked in test_next_state_masks_across_auto_reset).
pytestmark = pytest.mark.filterwarnings("ignore:An episode was truncated:UserWarning")

GAMMA = 0.9
TINY = {"net_arch": [16]}


# --------------------------------------------------------------------------- test envs


class Chain(gym.Env[np.int64, np.int64]):
    """Primitive chain: states 0..n-1, actions 0 = left, 1 = right; reward 1 at n-1 (terminal)."""

    def __init__(self, n_states: int = 8) -> None:
        self.n_states = n_states
        self.observation_space = spaces.Discrete(n_states)
        self.action_space = spaces.Discrete(2)
        self.s = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        super().reset(seed=seed)
        self.s = 0
        return np.int64(self.s), {}

    def step(self, action: Any) -> tuple[np.int64, SupportsFloat, bool, bool, dict[str, Any]]:
        if int(action) == 0:
            self.s = max(0, self.s - 1)
        else:
            self.s = min(self.n_states - 1, self.s + 1)
        terminated = self.s == self.n_states - 1
        return np.int64(self.s), float(terminated), terminated, False, {}


def fake_available(state: int, j: int) -> bool:
    """Option ``j`` can start in states that are multiples of ``j + 2``."""
    return state % (j + 2) == 0


class FakeOptions(gym.Wrapper[np.int64, np.int64, np.int64, np.int64]):
    """A stand-in for OptionsWrapper: option ``j`` runs "right" for ``option_ks[j]`` steps.

    Follows the OptionsWrapper contract: discounted reward, ``option_steps``,
    ``option_discount``, ``option``, ``option_interrupted`` in ``info``, ``action_masks()``, and a
    ``ValueError`` for an unavailable option. With ``mask_in_info`` it also reports the landed
    state's mask in ``info["action_mask"]`` (Gymnasium's convention).
    """

    def __init__(
        self,
        env: gym.Env[np.int64, np.int64],
        option_ks: tuple[int, ...] = (3, 2),
        gamma: float = GAMMA,
        mask_in_info: bool = False,
    ) -> None:
        super().__init__(env)
        self.option_ks = option_ks
        self.gamma = gamma
        self.mask_in_info = mask_in_info
        self.n_actions = 2 + len(option_ks)
        self.action_space = spaces.Discrete(self.n_actions)
        self.s = 0

    def action_masks(self) -> np.ndarray:
        mask = np.ones(self.n_actions, dtype=np.bool_)
        for j in range(len(self.option_ks)):
            mask[2 + j] = fake_available(self.s, j)
        return mask

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.s = int(obs)
        return obs, info

    def step(self, action: Any) -> tuple[np.int64, SupportsFloat, bool, bool, dict[str, Any]]:
        a = int(action)
        if not self.action_masks()[a]:
            raise ValueError(f"action {a} is not available in state {self.s}")
        k_max = 1 if a < 2 else self.option_ks[a - 2]
        primitive = a if a < 2 else 1
        ret, disc, k = 0.0, 1.0, 0
        term = trunc = False
        info: dict[str, Any] = {}
        while k < k_max and not (term or trunc):
            obs, r, term, trunc, info = self.env.step(np.int64(primitive))
            ret += disc * float(r)
            disc *= self.gamma
            k += 1
        self.s = int(obs)
        info = dict(info)
        info.update(
            option_steps=k,
            option_discount=disc,
            option=a - 2 if a >= 2 else -1,
            option_interrupted=a >= 2 and k < k_max,
        )
        if self.mask_in_info:
            info["action_mask"] = self.action_masks()
        return obs, ret, term, trunc, info


def chain_with_time_limit(n_states: int = 8, max_steps: int = 10) -> gym.Env[Any, Any]:
    return TimeLimit(Chain(n_states), max_episode_steps=max_steps)


def make_fake(
    n_states: int = 8,
    max_steps: int = 10,
    option_ks: tuple[int, ...] = (3, 2),
    gamma: float = GAMMA,
    mask_in_info: bool = False,
) -> FakeOptions:
    return FakeOptions(chain_with_time_limit(n_states, max_steps), option_ks, gamma, mask_in_info)


def make_model(env: Any = None, **kwargs: Any) -> SMDPDQN:
    params: dict[str, Any] = dict(
        gamma=GAMMA,
        learning_starts=50,
        train_freq=1,
        target_update_interval=50,
        batch_size=16,
        policy_kwargs=TINY,
        seed=0,
        device="cpu",
    )
    params.update(kwargs)
    return SMDPDQN("MlpPolicy", env if env is not None else make_fake(), **params)


class CollectInfos(BaseCallback):
    """Records every step's infos (to count option steps and check choices)."""

    def __init__(self) -> None:
        super().__init__()
        self.infos: list[dict[str, Any]] = []

    def _on_step(self) -> bool:
        self.infos.extend(self.locals["infos"])
        return True


def add(
    buf: ReplayBuffer,
    infos: list[dict[str, Any]],
    reward: list[float] | None = None,
    done: list[bool] | None = None,
    obs: int = 0,
    next_obs: int = 1,
    **kwargs: Any,
) -> None:
    n = len(infos)
    buf.add(
        np.full(n, obs),
        np.full(n, next_obs),
        np.zeros(n, dtype=np.int64),
        np.array(reward if reward is not None else [0.0] * n, dtype=np.float32),
        np.array(done if done is not None else [False] * n),
        infos,
        **kwargs,
    )


# ------------------------------------------------------------------------------ buffers


def test_buffer_option_discount_is_gamma_to_the_k_exactly() -> None:
    buf = SMDPReplayBuffer(10, spaces.Discrete(8), spaces.Discrete(4), device="cpu", gamma=GAMMA)
    add(buf, [{"option_steps": 3, "option_discount": GAMMA**3}])  # a 3-step option
    add(buf, [{}])  # a primitive: no option info at all
    add(buf, [{"option_steps": 1, "option_discount": GAMMA}])  # a primitive via the wrapper
    samples = buf._get_samples(np.array([0, 1, 2]))
    assert isinstance(samples, SMDPReplayBufferSamples)
    assert samples.discounts.dtype == th.float32
    expected = th.tensor([[GAMMA**3], [GAMMA], [GAMMA]], dtype=th.float32)
    assert th.equal(samples.discounts, expected)
    assert abs(float(samples.discounts[0]) - 0.729) < 1e-7
    assert samples.option_steps.flatten().tolist() == [3, 1, 1]
    # Through the public sample(): every draw of the 3-step option carries gamma**3.
    only = SMDPReplayBuffer(4, spaces.Discrete(8), spaces.Discrete(4), device="cpu", gamma=0.5)
    add(only, [{"option_steps": 3}])
    assert th.equal(only.sample(8).discounts, th.full((8, 1), 0.125))


def test_buffer_keeps_env_columns_aligned() -> None:
    buf = SMDPReplayBuffer(
        10, spaces.Discrete(8), spaces.Discrete(4), device="cpu", n_envs=2, gamma=GAMMA
    )
    add(buf, [{"option_steps": 3}, {"option_steps": 1}], reward=[10.0, 20.0])
    samples = buf.sample(64)
    for r, d, k in zip(samples.rewards, samples.discounts, samples.option_steps, strict=True):
        assert (float(r), int(k)) in {(10.0, 3), (20.0, 1)}
        assert float(d) == pytest.approx(GAMMA ** int(k), rel=1e-6)


@pytest.mark.parametrize("handle_timeout_termination", [True, False])
def test_buffer_truncation_bootstraps(handle_timeout_termination: bool) -> None:
    buf = SMDPReplayBuffer(
        10,
        spaces.Discrete(8),
        spaces.Discrete(4),
        device="cpu",
        gamma=GAMMA,
        handle_timeout_termination=handle_timeout_termination,
    )
    # Truncated in the middle of an option, after 2 of its primitive steps.
    add(buf, [{"option_steps": 2, "TimeLimit.truncated": True}], done=[True])
    add(buf, [{"option_steps": 3, "TimeLimit.truncated": False}], done=[True])  # terminated
    add(buf, [{"option_steps": 3}], done=[False])  # episode goes on
    samples = buf._get_samples(np.array([0, 1, 2]))
    truncated_done = 0.0 if handle_timeout_termination else 1.0
    assert samples.dones.flatten().tolist() == [truncated_done, 1.0, 0.0]
    # A truncated option is discounted by the steps it actually took.
    assert float(samples.discounts[0]) == pytest.approx(GAMMA**2, rel=1e-7)


def test_buffer_memory_efficient_variant_keeps_discounts() -> None:
    buf = SMDPReplayBuffer(
        10,
        spaces.Discrete(8),
        spaces.Discrete(4),
        device="cpu",
        gamma=GAMMA,
        optimize_memory_usage=True,
        handle_timeout_termination=False,
    )
    add(buf, [{"option_steps": 3}], obs=0, next_obs=5)
    add(buf, [{"option_steps": 2}], obs=5, next_obs=7)
    samples = buf._get_samples(np.array([0]))
    assert float(samples.next_observations[0, 0]) == 5.0
    assert float(samples.discounts[0]) == pytest.approx(GAMMA**3, rel=1e-7)


@pytest.mark.parametrize(
    "build",
    [
        lambda: SMDPReplayBuffer(10, spaces.Discrete(3), spaces.Discrete(3), n_steps=3),
        lambda: SMDPDictReplayBuffer(
            10, spaces.Dict({"x": spaces.Discrete(3)}), spaces.Discrete(3), n_steps=2
        ),
        lambda: make_model(n_steps=3),
        lambda: make_model(replay_buffer_kwargs={"n_steps": 3}),
    ],
    ids=["buffer", "dict-buffer", "SMDPDQN-n_steps", "replay_buffer_kwargs"],
)
def test_n_steps_rejected(build: Any) -> None:
    with pytest.raises(ValueError, match="n-step returns and options do not mix"):
        build()


def test_buffer_validates_option_info() -> None:
    buf = SMDPReplayBuffer(10, spaces.Discrete(8), spaces.Discrete(4), device="cpu", gamma=GAMMA)
    with pytest.raises(ValueError, match="same gamma"):
        add(buf, [{"option_steps": 3, "option_discount": 0.95**3}])
    for bad in (0, 2.5, True, "three", [2]):
        with pytest.raises(ValueError, match="option_steps"):
            add(buf, [{"option_steps": bad}])
    with pytest.raises(ValueError, match="gamma"):
        SMDPReplayBuffer(10, spaces.Discrete(8), spaces.Discrete(4), gamma=0.0)
    with pytest.raises(TypeError, match="Discrete action space"):
        SMDPReplayBuffer(10, spaces.Discrete(8), spaces.Box(-1, 1, (2,)))


def test_buffer_stores_next_action_masks() -> None:
    buf = SMDPReplayBuffer(
        10, spaces.Discrete(8), spaces.Discrete(4), device="cpu", n_envs=2, gamma=GAMMA
    )
    explicit = np.array([[True, True, False, True], [True, True, True, False]])
    add(buf, [{}, {}], next_action_masks=explicit)
    via_info = [{"next_action_mask": np.array([1, 1, 0, 0], dtype=np.int8)}, {}]
    add(buf, via_info)
    np.testing.assert_array_equal(buf.next_action_masks[0], explicit)
    np.testing.assert_array_equal(buf.next_action_masks[1, 0], [True, True, False, False])
    np.testing.assert_array_equal(buf.next_action_masks[1, 1], [True] * 4)  # default: all
    samples = buf._get_samples(np.array([0, 0, 0, 0]))
    assert samples.next_action_masks.dtype == th.bool
    assert samples.next_action_masks.shape == (4, 4)
    with pytest.raises(ValueError, match="shape"):
        add(buf, [{"next_action_mask": np.ones(3, dtype=bool)}, {}])


def test_dict_buffer_twin() -> None:
    obs_space = spaces.Dict({"pos": spaces.Discrete(8), "vec": spaces.Box(0, 1, (2,))})
    buf = SMDPDictReplayBuffer(10, obs_space, spaces.Discrete(4), device="cpu", gamma=GAMMA)
    obs = {"pos": np.array([1]), "vec": np.zeros((1, 2), dtype=np.float32)}
    next_obs = {"pos": np.array([4]), "vec": np.ones((1, 2), dtype=np.float32)}
    mask = np.array([[True, False, True, False]])
    buf.add(
        obs,
        next_obs,
        np.array([2]),
        np.array([1.0]),
        np.array([True]),
        [{"option_steps": 3, "TimeLimit.truncated": True}],
        next_action_masks=mask,
    )
    samples = buf._get_samples(np.array([0]))
    assert isinstance(samples, SMDPDictReplayBufferSamples)
    assert float(samples.discounts[0]) == pytest.approx(GAMMA**3, rel=1e-7)
    assert float(samples.dones[0]) == 0.0  # truncation bootstraps
    assert float(samples.next_observations["pos"][0]) == 4.0
    np.testing.assert_array_equal(samples.next_action_masks.numpy(), mask)
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        SMDPDictReplayBuffer(10, obs_space, spaces.Discrete(4), optimize_memory_usage=True)


# ------------------------------------------------------------------------------- target


def test_target_is_reward_plus_gamma_k_times_masked_max(monkeypatch: pytest.MonkeyPatch) -> None:
    model = make_model()
    # Q'(s', .) for next states 0..3 (4 actions: 2 primitives + 2 options).
    q_table = th.tensor(
        [[1.0, 5.0, 3.0, 0.0], [4.0, 2.0, 9.0, 1.0], [7.0, 7.0, 7.0, 7.0], [-1.0, -5.0, -3.0, -2.0]]
    )

    def q_target(next_obs: th.Tensor) -> th.Tensor:
        return q_table[next_obs.long().flatten()]

    monkeypatch.setattr(model, "q_net_target", q_target)
    steps = [3, 1, 2, 3]
    batch = SMDPReplayBufferSamples(
        observations=th.zeros(4, 1),
        actions=th.zeros(4, 1, dtype=th.long),
        next_observations=th.arange(4, dtype=th.float32).reshape(4, 1),
        dones=th.tensor([[0.0], [0.0], [1.0], [0.0]]),
        rewards=th.tensor([[1.0], [0.5], [2.0], [0.25]]),
        discounts=th.tensor([[GAMMA**k] for k in steps], dtype=th.float32),
        option_steps=th.tensor([[k] for k in steps]),
        next_action_masks=th.tensor(
            [
                [True, False, True, False],  # max over {1, 3} = 3 (unmasked: 5)
                [True, True, False, True],  # max over {4, 2, 1} = 4 (unmasked: 9)
                [False, False, False, False],  # terminal: value is zeroed by done
                [False, True, False, False],  # only -5
            ]
        ),
    )
    target = model._compute_target_q_values(batch)
    expected = th.tensor(
        [[1.0 + 0.729 * 3.0], [0.5 + 0.9 * 4.0], [2.0], [0.25 + 0.729 * -5.0]], dtype=th.float32
    )
    th.testing.assert_close(target, expected)


def test_target_through_the_buffer(monkeypatch: pytest.MonkeyPatch) -> None:
    model = make_model()
    q_values = th.tensor([[10.0, 1.0, 2.0, 8.0]])
    monkeypatch.setattr(model, "q_net_target", lambda obs: q_values.expand(obs.shape[0], -1))
    buf = model.replay_buffer
    assert isinstance(buf, SMDPReplayBuffer) and buf.gamma == GAMMA
    add(
        buf,
        [{"option_steps": 3, "next_action_mask": np.array([False, True, True, True])}],
        reward=[0.5],
    )
    target = model._compute_target_q_values(buf.sample(5))
    th.testing.assert_close(target, th.full((5, 1), 0.5 + GAMMA**3 * 8.0))


# -------------------------------------------------------------------------------- masks


@functools.cache
def masked_model() -> SMDPDQN:
    """A model over 6 actions with random (but fixed) Q-network weights."""
    th.manual_seed(1)
    model = make_model(make_fake(option_ks=(3, 2, 1, 4)), policy_kwargs={"net_arch": [8]})
    with th.no_grad():
        for p in model.q_net.parameters():
            p.normal_(0.0, 3.0)
    return model


masks_6 = st.lists(st.booleans(), min_size=6, max_size=6).filter(any)


@settings(max_examples=60, deadline=None)
@given(mask=masks_6, state=st.integers(0, 7))
def test_greedy_choice_is_masked_argmax(mask: list[bool], state: int) -> None:
    model = masked_model()
    mask_arr = np.array(mask)
    action, _ = model.predict(np.int64(state), deterministic=True, action_masks=mask_arr)
    assert mask_arr[int(action)]
    q = model.q_net(model.policy.obs_to_tensor(np.int64(state))[0]).detach().numpy()[0]
    assert q[int(action)] == q[mask_arr].max()


@settings(max_examples=60, deadline=None)
@given(masks=st.lists(masks_6, min_size=1, max_size=4), seed=st.integers(0, 2**16))
def test_exploration_samples_only_available_actions(masks: list[list[bool]], seed: int) -> None:
    model = masked_model()
    model.exploration_rate = 1.0
    model.action_space.seed(seed)
    mask_arr = np.array(masks)
    obs = np.arange(len(masks)) % 8
    for _ in range(5):
        actions, _ = model.predict(obs, deterministic=False, action_masks=mask_arr)
        assert actions.shape == (len(masks),)
        assert mask_arr[np.arange(len(masks)), actions].all()
        single, _ = model.predict(np.int64(0), deterministic=False, action_masks=mask_arr[0])
        assert mask_arr[0, int(single)]
    model.exploration_rate = 0.0


def test_exploration_is_uniform_over_available_actions() -> None:
    model = masked_model()
    model.exploration_rate = 1.0
    mask = np.array([False, True, False, True, True, False])
    counts = np.bincount(
        [int(model.predict(np.int64(3), action_masks=mask)[0]) for _ in range(600)], minlength=6
    )
    model.exploration_rate = 0.0
    # never a masked action; uniform over the three others (chi-square at alpha = 1e-4)
    check_categorical(counts, mask / mask.sum())


def test_invalid_masks_are_clear_errors() -> None:
    model = masked_model()
    with pytest.raises(ValueError, match="no action"):
        model.predict(np.int64(0), deterministic=True, action_masks=np.zeros(6, dtype=bool))
    with pytest.raises(ValueError, match="shape"):
        model.predict(np.int64(0), deterministic=True, action_masks=np.ones(5, dtype=bool))


def test_training_never_picks_an_unavailable_option() -> None:
    # FakeOptions raises on an unavailable option: warm-up, epsilon-greedy and greedy
    # choices (exploration decays to 0 halfway) must all respect the masks.
    env = DummyVecEnv([lambda: make_fake(max_steps=12)] * 2)
    model = make_model(env, exploration_fraction=0.5, exploration_final_eps=0.0)
    infos = CollectInfos()
    model.learn(400, callback=infos)
    chosen = [info["option"] for info in infos.infos]
    assert {0, 1} <= set(chosen)  # options were used ...
    assert model.primitive_steps == sum(info["option_steps"] for info in infos.infos)
    assert model.primitive_steps > model.num_timesteps  # ... and took several steps each


@pytest.mark.parametrize("mask_in_info", [False, True])
def test_next_state_masks_across_auto_reset(mask_in_info: bool) -> None:
    # 6 states, 6 primitive steps per episode: episodes both terminate and truncate.
    env = DummyVecEnv([lambda: make_fake(n_states=6, max_steps=6, mask_in_info=mask_in_info)] * 2)
    model = make_model(env, learning_starts=10_000)  # warm-up only: uniform masked actions
    if mask_in_info:
        model.learn(300)
    else:
        with pytest.warns(UserWarning, match="truncated"):
            model.learn(300)
    buf = model.replay_buffer
    assert isinstance(buf, SMDPReplayBuffer)
    n_truncated = 0
    for pos in range(buf.pos):
        for e in range(2):
            next_state = int(buf.next_observations[pos, e, 0])
            truth = np.array([True, True, *(fake_available(next_state, j) for j in range(2))])
            stored = buf.next_action_masks[pos, e]
            if not buf.dones[pos, e]:
                np.testing.assert_array_equal(stored, truth)
            elif buf.timeouts[pos, e]:
                n_truncated += 1
                # The env has already been reset: only info["action_mask"] knows the mask.
                np.testing.assert_array_equal(stored, truth if mask_in_info else [True] * 4)
    assert n_truncated > 0


# ---------------------------------------------------------------- SB3 integration


def test_subproc_vec_env_with_fake_wrapper() -> None:
    vec_env = make_vec_env(
        chain_with_time_limit,
        n_envs=2,
        seed=0,
        wrapper_class=FakeOptions,
        wrapper_kwargs={"gamma": GAMMA},
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "fork"},
    )
    try:
        model = make_model(vec_env)
        infos = CollectInfos()
        model.learn(300, callback=infos)
        assert model.num_timesteps == 300
        # the workers' option steps reach the learner's count; options (3 and 2 steps) ran
        assert model.primitive_steps == sum(info["option_steps"] for info in infos.infos)
        assert {info["option_steps"] for info in infos.infos} == {1, 2, 3}
        assert model.primitive_steps > 300
    finally:
        vec_env.close()


def frozen_lake() -> gym.Env[Any, Any]:
    return gym.make("FrozenLake-v1", is_slippery=False, max_episode_steps=30)


def test_subproc_vec_env_with_options_wrapper() -> None:
    base = frozen_lake()
    options = OptionSet.for_env(base)
    top_row = np.isin(np.arange(16), [0, 1, 2])
    # o0: "right" along the top row to state 3; o1 ("down" to 14), which can start at 2 or 6.
    options.add(Option(np.full(16, 2), subgoal=3, initiation=top_row, n_actions=4))
    options.add(
        Option(
            np.full(16, 1), subgoal=14, initiation=np.isin(np.arange(16), [2, 6]), n_actions=5
        )
    )
    vec_env = make_vec_env(
        frozen_lake,
        n_envs=2,
        seed=0,
        wrapper_class=OptionsWrapper,
        wrapper_kwargs={"options": options, "gamma": GAMMA},
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "fork"},
    )
    try:
        assert vec_env.action_space == spaces.Discrete(6)
        model = make_model(vec_env)
        model.learn(300)  # an unavailable option would raise UnavailableOptionError
        assert model.num_timesteps == 300
        assert model.primitive_steps > 300
        obs = vec_env.reset()
        assert isinstance(obs, np.ndarray)
        masks = np.stack(vec_env.env_method("action_masks"))
        actions, _ = model.predict(obs, deterministic=True, action_masks=masks)
        assert masks[np.arange(2), actions].all()
    finally:
        vec_env.close()


def test_wrapper_and_learner_gamma_must_agree() -> None:
    model = make_model(make_fake(gamma=0.95), gamma=GAMMA, learning_starts=0)
    with pytest.raises(ValueError, match="same gamma"):
        model.learn(50)


def test_save_load_round_trip(tmp_path: Path) -> None:
    env = make_fake()
    model = make_model(env)
    model.learn(300)
    model.save(tmp_path / "smdp_dqn")
    loaded = SMDPDQN.load(tmp_path / "smdp_dqn", env=make_fake(), device="cpu")
    assert isinstance(loaded, SMDPDQN) and isinstance(loaded.policy, MaskableDQNPolicy)
    assert loaded.gamma == GAMMA and loaded.replay_buffer_kwargs["gamma"] == GAMMA
    assert loaded.primitive_steps == model.primitive_steps
    states = np.arange(8)
    masks = np.array(
        [[True, True, fake_available(int(s), 0), fake_available(int(s), 1)] for s in states]
    )
    for action_masks in (None, masks):
        a0, _ = model.predict(states, deterministic=True, action_masks=action_masks)
        a1, _ = loaded.predict(states, deterministic=True, action_masks=action_masks)
        np.testing.assert_array_equal(a0, a1)
    obs_t = model.policy.obs_to_tensor(states)[0]
    assert th.equal(model.q_net(obs_t), loaded.q_net(obs_t))
    assert th.equal(model.q_net_target(obs_t), loaded.q_net_target(obs_t))
    # A loaded model keeps learning with masks (no stale state from the save).
    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.num_timesteps == 400
    assert SMDPDQN.load(tmp_path / "smdp_dqn", device="cpu").predict(states)[0].shape == (8,)


def test_logs_primitive_steps_next_to_decisions(tmp_path: Path) -> None:
    model = make_model(make_fake(max_steps=8))
    model.set_logger(configure(str(tmp_path), ["csv"]))
    infos = CollectInfos()
    model.learn(200, callback=infos, log_interval=1)
    with open(tmp_path / "progress.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows and "rollout/primitive_steps" in rows[0]
    for row in rows:
        assert int(float(row["rollout/primitive_steps"])) >= int(row["time/total_timesteps"])
    assert model.primitive_steps == sum(info["option_steps"] for info in infos.infos)


def test_dict_observations_use_the_dict_buffer() -> None:
    env = gym.wrappers.TransformObservation(
        make_fake(),
        lambda obs: {"pos": obs},
        spaces.Dict({"pos": spaces.Discrete(8)}),
    )
    model = SMDPDQN(
        "MultiInputPolicy",
        env,
        gamma=GAMMA,
        learning_starts=20,
        policy_kwargs=TINY,
        seed=0,
        device="cpu",
    )
    assert isinstance(model.replay_buffer, SMDPDictReplayBuffer)
    model.learn(150)  # FakeOptions raises on an unavailable option
    mask = np.array([True, False, False, False])
    action, _ = model.predict({"pos": np.int64(2)}, deterministic=True, action_masks=mask)
    assert int(action) == 0


def test_configuration_errors() -> None:
    with pytest.raises(TypeError, match="MaskableDQNPolicy"):
        SMDPDQN(DQNPolicy, make_fake())  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="replay_buffer_class"):
        make_model(replay_buffer_class=ReplayBuffer)
    with pytest.raises(ValueError, match="differs from gamma"):
        make_model(replay_buffer_kwargs={"gamma": 0.5})
    with pytest.raises(ValueError, match="gamma"):
        make_model(gamma=1.5)


def test_learn_default_tb_log_name() -> None:
    assert inspect.signature(SMDPDQN.learn).parameters["tb_log_name"].default == "SMDPDQN"


def test_without_masks_it_is_dqn() -> None:
    # A primitive-only env without action_masks: SMDPDQN must reproduce DQN exactly.
    def run(cls: type[DQN]) -> DQN:
        model = cls(
            "MlpPolicy",
            chain_with_time_limit(max_steps=20),
            gamma=GAMMA,
            learning_starts=30,
            train_freq=1,
            target_update_interval=40,
            batch_size=8,
            policy_kwargs=TINY,
            seed=3,
            device="cpu",
        )
        return model.learn(250)

    smdp, dqn = run(SMDPDQN), run(DQN)
    assert isinstance(smdp.replay_buffer, SMDPReplayBuffer)
    assert smdp._n_updates == dqn._n_updates > 200
    for p_smdp, p_dqn in zip(smdp.policy.parameters(), dqn.policy.parameters(), strict=True):
        assert th.equal(p_smdp, p_dqn)
