"""SMDPPPO: gamma**k returns and advantages by hand, equality with MaskablePPO for k = 1,
truncation bootstraps, VecEnvs, save/load, TensorBoard, and the errors for unfit envs."""

from __future__ import annotations

from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.buffers import MaskableRolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from smile_sb3 import Option, OptionSet, OptionsWrapper
from smile_sb3.callbacks import OptionStatsCallback
from smile_sb3.smdp_ppo import SMDPPPO, SMDPDictRolloutBuffer, SMDPRolloutBuffer

GAMMA = 0.9
LAM = 0.8
TINY = {"net_arch": [16]}


# ------------------------------------------------------------------------ the buffer by hand


def _filled(
    ks: list[int],
    rewards: list[float],
    values: list[float],
    episode_starts: list[bool],
    gae_lambda_per: str = "decision",
) -> SMDPRolloutBuffer:
    buf = SMDPRolloutBuffer(
        len(ks),
        spaces.Discrete(4),
        spaces.Discrete(3),
        "cpu",
        gae_lambda=LAM,
        gamma=GAMMA,
        gae_lambda_per=gae_lambda_per,
    )
    for k, r, v, start in zip(ks, rewards, values, episode_starts):
        buf.add(
            np.zeros((1, 1)),
            np.zeros((1, 1)),
            np.array([r]),
            np.array([start]),
            th.tensor([v]),
            th.zeros(1),
            action_masks=np.ones((1, 3)),
            option_steps=np.array([k]),
        )
    return buf


def test_three_decisions_k_1_3_2_by_hand() -> None:
    # Decisions of k = 1, 3, 2 primitive steps; R_t already discounted inside the option.
    buf = _filled([1, 3, 2], [1.0, 2.0, 3.0], [0.5, 1.0, 1.5], [True, False, False])
    buf.compute_returns_and_advantage(th.tensor([2.0]), np.array([False]))
    # delta_2 = 3 + 0.9**2 * 2 - 1.5 = 3.12                         A_2 = 3.12
    # delta_1 = 2 + 0.9**3 * 1.5 - 1 = 2.0935      A_1 = 2.0935 + 0.9**3 * 0.8 * 3.12 = 3.913084
    # delta_0 = 1 + 0.9 * 1 - 0.5 = 1.4            A_0 = 1.4 + 0.9 * 0.8 * 3.913084 = 4.21742048
    np.testing.assert_allclose(buf.advantages.ravel(), [4.21742048, 3.913084, 3.12], rtol=1e-6)
    np.testing.assert_allclose(buf.returns.ravel(), [4.71742048, 4.913084, 4.62], rtol=1e-6)
    np.testing.assert_array_equal(buf.option_steps.ravel(), [1, 3, 2])
    np.testing.assert_allclose(buf.discounts.ravel(), [0.9, 0.729, 0.81], rtol=1e-7)


def test_three_decisions_lambda_per_step_by_hand() -> None:
    buf = _filled([1, 3, 2], [1.0, 2.0, 3.0], [0.5, 1.0, 1.5], [True, False, False], "step")
    buf.compute_returns_and_advantage(th.tensor([2.0]), np.array([False]))
    # traces (0.9 * 0.8)**k: 0.72, 0.373248 (k = 3); deltas as above
    # A_1 = 2.0935 + 0.373248 * 3.12 = 3.25803376;  A_0 = 1.4 + 0.72 * 3.25803376 = 3.7457843072
    np.testing.assert_allclose(buf.advantages.ravel(), [3.7457843072, 3.25803376, 3.12], rtol=1e-6)
    np.testing.assert_allclose(buf.returns.ravel(), [4.2457843072, 4.25803376, 4.62], rtol=1e-6)


def test_three_decisions_with_a_terminal_in_the_middle() -> None:
    # Decision 1 (k = 3) ends its episode: decision 2 starts a new one.
    buf = _filled([1, 3, 2], [1.0, 2.0, 3.0], [0.5, 1.0, 1.5], [True, False, True])
    buf.compute_returns_and_advantage(th.tensor([2.0]), np.array([False]))
    # A_2 = 3.12; delta_1 = 2 - 1 = 1 (no bootstrap, no trace); A_0 = 1.4 + 0.72 * 1 = 2.12
    np.testing.assert_allclose(buf.advantages.ravel(), [2.12, 1.0, 3.12], rtol=1e-6)
    np.testing.assert_allclose(buf.returns.ravel(), [2.62, 2.0, 4.62], rtol=1e-6)
    # The last decision done: no bootstrap from last_values either.
    buf = _filled([1, 3, 2], [1.0, 2.0, 3.0], [0.5, 1.0, 1.5], [True, False, False])
    buf.compute_returns_and_advantage(th.tensor([2.0]), np.array([True]))
    # delta_2 = 3 - 1.5 = 1.5; A_1 = 2.0935 + 0.5832 * 1.5 = 2.9683; A_0 = 1.4 + 0.72 * 2.9683
    np.testing.assert_allclose(buf.advantages.ravel(), [3.537176, 2.9683, 1.5], rtol=1e-6)


@pytest.mark.parametrize("gae_lambda_per", ["decision", "step"])
def test_k_all_one_is_maskable_ppo_bit_for_bit(gae_lambda_per: str) -> None:
    rng = np.random.default_rng(0)
    n_steps, n_envs = 7, 3
    obs_space, act_space = spaces.Box(-1, 1, (2,)), spaces.Discrete(4)
    ours = SMDPRolloutBuffer(
        n_steps, obs_space, act_space, "cpu", 0.95, 0.99, n_envs, gae_lambda_per
    )
    theirs = MaskableRolloutBuffer(n_steps, obs_space, act_space, "cpu", 0.95, 0.99, n_envs)
    for _ in range(n_steps):
        args = (
            rng.normal(size=(n_envs, 2)).astype(np.float32),
            rng.integers(0, 4, size=(n_envs, 1)),
            rng.normal(size=n_envs).astype(np.float32),
            rng.random(n_envs) < 0.3,
            th.tensor(rng.normal(size=n_envs), dtype=th.float32),
            th.tensor(rng.normal(size=n_envs), dtype=th.float32),
        )
        masks = rng.random((n_envs, 4)) < 0.7
        ours.add(*args, action_masks=masks, option_steps=np.ones(n_envs, dtype=int))
        theirs.add(*args, action_masks=masks)
    last = th.tensor(rng.normal(size=n_envs), dtype=th.float32)
    dones = np.array([True, False, False])
    ours.compute_returns_and_advantage(last, dones)
    theirs.compute_returns_and_advantage(last, dones)
    np.testing.assert_array_equal(ours.advantages, theirs.advantages)
    np.testing.assert_array_equal(ours.returns, theirs.returns)
    # ... and with k > 1 they differ (the test can fail).
    ours.option_steps[2, 1] = 4
    ours.compute_returns_and_advantage(last, dones)
    assert not np.array_equal(ours.advantages, theirs.advantages)


def test_dict_buffer_computes_the_same() -> None:
    obs_space = spaces.Dict({"a": spaces.Discrete(4)})
    buf = SMDPDictRolloutBuffer(3, obs_space, spaces.Discrete(3), "cpu", LAM, GAMMA)
    for k, r, v, start in zip([1, 3, 2], [1.0, 2.0, 3.0], [0.5, 1.0, 1.5], [True, False, False]):
        buf.add(
            {"a": np.zeros((1, 1))},
            np.zeros((1, 1)),
            np.array([r]),
            np.array([start]),
            th.tensor([v]),
            th.zeros(1),
            option_steps=[k],
        )
    buf.compute_returns_and_advantage(th.tensor([2.0]), np.array([False]))
    np.testing.assert_allclose(buf.returns.ravel(), [4.71742048, 4.913084, 4.62], rtol=1e-6)


def test_buffer_rejects_bad_arguments() -> None:
    with pytest.raises(ValueError, match="gae_lambda_per must be 'decision' or 'step', got 'x'"):
        SMDPRolloutBuffer(2, spaces.Discrete(2), spaces.Discrete(2), gae_lambda_per="x")
    buf = SMDPRolloutBuffer(2, spaces.Discrete(2), spaces.Discrete(2), "cpu")
    args = (np.zeros((1, 1)), np.zeros((1, 1)), np.ones(1), np.zeros(1), th.zeros(1), th.zeros(1))
    for bad in ([0], [1.5], [True], [1, 1]):
        with pytest.raises(ValueError, match="option_steps must"):
            buf.add(*args, option_steps=np.array(bad))
    buf.add(*args)  # no option_steps: k = 1 (a plain PPO decision)
    assert buf.option_steps[0, 0] == 1


# ------------------------------------------------------------ collect_rollouts, scripted env


class Scripted(gym.Env[np.int64, np.int64]):
    """Plays a script of decisions ``(R, k, terminated, truncated)`` whatever the action.

    Reports ``option_steps`` / ``option_discount`` as OptionsWrapper does (``R`` stands for the
    already-discounted sum of the option's rewards) and has ``action_masks()`` (all True).
    """

    def __init__(self, script: list[tuple[float, int, bool, bool]], gamma: float = GAMMA) -> None:
        self.script = script
        self.gamma = gamma
        self.observation_space = spaces.Discrete(5)
        self.action_space = spaces.Discrete(3)
        self.t = 0

    def action_masks(self) -> np.ndarray:
        return np.ones(3, dtype=bool)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        super().reset(seed=seed)
        return np.int64(self.t % 5), {}

    def step(self, action: Any) -> tuple[np.int64, SupportsFloat, bool, bool, dict[str, Any]]:
        r, k, term, trunc = self.script[self.t % len(self.script)]
        self.t += 1
        info = {"option_steps": k, "option_discount": self.gamma**k}
        return np.int64(self.t % 5), r, term, trunc, info


def _constant_value(model: SMDPPPO, value: float) -> None:
    """Make V(s) = value everywhere (zero weights, constant bias of the value head)."""
    with th.no_grad():
        model.policy.value_net.weight.zero_()
        model.policy.value_net.bias.fill_(value)


def _collect(model: SMDPPPO) -> None:
    model._setup_learn(model.n_steps, None)
    cb = CallbackList([])
    cb.init_callback(model)
    assert model.collect_rollouts(model.env, cb, model.rollout_buffer, model.n_steps)  # type: ignore[arg-type]


@pytest.mark.parametrize("end", ["truncated", "terminated"])
def test_rollout_of_k_1_3_2_with_an_episode_end(end: str) -> None:
    # V = 2 everywhere. Decision 1 (k = 3) ends the episode.
    script = [(1.0, 1, False, False), (2.0, 3, end == "terminated", end == "truncated")]
    script.append((3.0, 2, False, False))
    model = SMDPPPO(
        "MlpPolicy",
        Scripted(script),
        n_steps=3,
        batch_size=3,
        gamma=GAMMA,
        gae_lambda=LAM,
        policy_kwargs=TINY,
        seed=0,
        device="cpu",
    )
    _constant_value(model, 2.0)
    _collect(model)
    buf = model.rollout_buffer
    np.testing.assert_array_equal(buf.option_steps.ravel(), [1, 3, 2])
    if end == "truncated":
        # R_1 + 0.9**3 * V(terminal obs) = 2 + 0.729 * 2 = 3.458 (MaskablePPO: 2 + 0.9 * 2)
        np.testing.assert_allclose(buf.rewards.ravel(), [1.0, 3.458, 3.0], rtol=1e-6)
        # A_2 = 3 + 0.81 * 2 - 2 = 2.62; A_1 = 3.458 - 2; A_0 = 1 + 0.9 * 2 - 2 + 0.72 * 1.458
        np.testing.assert_allclose(buf.advantages.ravel(), [1.84976, 1.458, 2.62], rtol=1e-5)
        np.testing.assert_allclose(buf.returns.ravel(), [3.84976, 3.458, 4.62], rtol=1e-5)
    else:
        np.testing.assert_allclose(buf.rewards.ravel(), [1.0, 2.0, 3.0])
        # A_1 = 2 - 2 = 0; A_0 = 0.8 + 0.72 * 0 = 0.8
        np.testing.assert_allclose(buf.advantages.ravel(), [0.8, 0.0, 2.62], rtol=1e-5)


# ------------------------------------------------------------------ equality with MaskablePPO


def frozen_lake() -> gym.Env[Any, Any]:
    return gym.make("FrozenLake-v1", is_slippery=False, max_episode_steps=12)


class CountTruncations(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.n = 0

    def _on_step(self) -> bool:
        self.n += sum(bool(info.get("TimeLimit.truncated")) for info in self.locals["infos"])
        return True


def test_on_primitives_it_learns_exactly_what_maskable_ppo_learns() -> None:
    # OptionsWrapper without options: every k = 1; truncations (TimeLimit 12) bootstrap too.
    params: dict[str, Any] = dict(
        n_steps=64,
        batch_size=32,
        n_epochs=2,
        gamma=GAMMA,
        policy_kwargs=TINY,
        seed=3,
        device="cpu",
    )
    # Built and trained one after the other: both draw from torch's global generator.
    ours = SMDPPPO("MlpPolicy", OptionsWrapper(frozen_lake(), None, gamma=GAMMA), **params)
    truncations = CountTruncations()
    ours.learn(128, callback=truncations)
    assert truncations.n > 0
    theirs = MaskablePPO("MlpPolicy", OptionsWrapper(frozen_lake(), None, gamma=GAMMA), **params)
    theirs.learn(128)
    np.testing.assert_array_equal(ours.rollout_buffer.returns, theirs.rollout_buffer.returns)
    for a, b in zip(ours.policy.parameters(), theirs.policy.parameters()):
        th.testing.assert_close(a, b, rtol=0, atol=0)


# ------------------------------------------------------------------- an options env, VecEnvs


def lake_options(base: gym.Env[Any, Any]) -> OptionSet:
    """o0: "right" along the top row to state 3; o1: "down" from 2 or 6 to 14."""
    options = OptionSet.for_env(base)
    top_row = np.isin(np.arange(16), [0, 1, 2])
    options.add(Option(np.full(16, 2), subgoal=3, initiation=top_row, n_actions=4))
    options.add(
        Option(np.full(16, 1), subgoal=14, initiation=np.isin(np.arange(16), [2, 6]), n_actions=5)
    )
    return options


def _lake_vec_env(vec_env_cls: type) -> Any:
    kwargs = {"start_method": "fork"} if vec_env_cls is SubprocVecEnv else {}
    return make_vec_env(
        frozen_lake,
        n_envs=2,
        seed=0,
        wrapper_class=OptionsWrapper,
        wrapper_kwargs={"options": lake_options(frozen_lake()), "gamma": GAMMA},
        vec_env_cls=vec_env_cls,
        vec_env_kwargs=kwargs,
    )


@pytest.mark.parametrize("vec_env_cls", [DummyVecEnv, SubprocVecEnv])
def test_learn_on_an_options_env(vec_env_cls: type, tmp_path: Path) -> None:
    vec_env = _lake_vec_env(vec_env_cls)
    try:
        model = SMDPPPO(
            "MlpPolicy",
            vec_env,
            n_steps=32,
            batch_size=32,
            n_epochs=1,
            gamma=GAMMA,
            policy_kwargs=TINY,
            seed=0,
            device="cpu",
            tensorboard_log=str(tmp_path),
        )
        stats = OptionStatsCallback()
        model.learn(128, callback=stats)  # an unavailable option would raise
        assert model.num_timesteps == 128
        assert stats.primitive_steps > stats.decisions == 128  # options ran
        ks = model.rollout_buffer.option_steps
        assert ks.shape == (32, 2) and ks.max() > 1
        np.testing.assert_allclose(
            model.rollout_buffer.discounts, GAMMA ** ks.astype(float), rtol=1e-6
        )
        assert [p.name for p in tmp_path.iterdir()] == ["SMDPPPO_1"]
    finally:
        vec_env.close()


def test_tensorboard_has_the_option_scalars(tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    env = OptionsWrapper(frozen_lake(), lake_options(frozen_lake()), gamma=GAMMA)
    model = SMDPPPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=32,
        n_epochs=1,
        gamma=GAMMA,
        policy_kwargs=TINY,
        seed=0,
        device="cpu",
        tensorboard_log=str(tmp_path),
    )
    model.learn(128, callback=OptionStatsCallback(hist_freq=32), tb_log_name="run")
    acc = EventAccumulator(str(tmp_path / "run_1"))
    acc.Reload()
    scalars = acc.Tags()["scalars"]
    for tag in ("options/primitive_steps", "options/mean_duration", "train/value_loss"):
        assert tag in scalars, tag


def test_save_load_keeps_predictions_and_hyperparameters(tmp_path: Path) -> None:
    env = OptionsWrapper(frozen_lake(), lake_options(frozen_lake()), gamma=GAMMA)
    model = SMDPPPO(
        "MlpPolicy",
        env,
        n_steps=32,
        batch_size=32,
        n_epochs=1,
        gamma=GAMMA,
        gae_lambda=0.7,
        gae_lambda_per="step",
        policy_kwargs=TINY,
        seed=0,
        device="cpu",
    )
    model.learn(64)
    model.save(tmp_path / "smdp_ppo")
    loaded = SMDPPPO.load(tmp_path / "smdp_ppo", env=env, device="cpu")
    assert isinstance(loaded, SMDPPPO)
    assert (loaded.gae_lambda_per, loaded.gae_lambda, loaded.gamma) == ("step", 0.7, GAMMA)
    assert isinstance(loaded.rollout_buffer, SMDPRolloutBuffer)
    assert loaded.rollout_buffer.gae_lambda_per == "step"
    obs = np.arange(16)
    masks = np.stack([env.availability(16)[s] for s in obs])
    a, _ = model.predict(obs, deterministic=True, action_masks=masks)
    b, _ = loaded.predict(obs, deterministic=True, action_masks=masks)
    np.testing.assert_array_equal(a, b)
    assert masks[np.arange(16), a].all()
    th.testing.assert_close(
        model.policy.predict_values(model.policy.obs_to_tensor(obs)[0]),
        loaded.policy.predict_values(loaded.policy.obs_to_tensor(obs)[0]),
    )
    loaded.learn(32)  # and trains on


# ------------------------------------------------------------------------------ errors


def test_error_when_info_lacks_option_steps() -> None:
    env = gym.make("FrozenLake-v1")  # masks given, but no option_steps in info
    from sb3_contrib.common.wrappers import ActionMasker

    masked = ActionMasker(env, lambda e: np.ones(4, dtype=bool))
    model = SMDPPPO("MlpPolicy", masked, n_steps=16, batch_size=16, seed=0, device="cpu")
    with pytest.raises(ValueError, match=r"needs info\['option_steps'\]") as exc:
        model.learn(16)
    message = str(exc.value)
    assert "env 0 returned an info with the keys [" in message and "'prob'" in message
    assert "OptionsWrapper" in message and "MaskablePPO" in message


def test_error_when_the_env_has_no_action_masks() -> None:
    model = SMDPPPO("MlpPolicy", frozen_lake(), n_steps=16, batch_size=16, seed=0, device="cpu")
    with pytest.raises(ValueError, match=r"needs action masks") as exc:
        model.learn(16)
    message = str(exc.value)
    assert "DummyVecEnv of <" in message and "FrozenLake" in message
    assert "OptionsWrapper" in message and "ActionMasker" in message


def test_error_when_the_wrapper_gamma_differs() -> None:
    env = OptionsWrapper(frozen_lake(), lake_options(frozen_lake()), gamma=0.5)
    model = SMDPPPO("MlpPolicy", env, n_steps=16, batch_size=16, gamma=GAMMA, seed=0)
    with pytest.raises(ValueError, match=r"option_discount.*same gamma"):
        model.learn(16)


def test_error_on_bad_option_steps() -> None:
    env = Scripted([(1.0, 0, False, False)])
    model = SMDPPPO("MlpPolicy", env, n_steps=4, batch_size=4, gamma=GAMMA, seed=0)
    with pytest.raises(ValueError, match=r"option_steps'\] must be an integer >= 1, got 0"):
        model.learn(4)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"gamma": 1.5}, ValueError, "gamma must be a number in"),
        ({"gae_lambda": -0.1}, ValueError, "gae_lambda must be a number in"),
        ({"gae_lambda_per": "primitive"}, ValueError, "gae_lambda_per must be 'decision' or"),
        ({"rollout_buffer_class": MaskableRolloutBuffer}, TypeError, "SMDP rollout buffer"),
        ({"rollout_buffer_kwargs": {"gae_lambda_per": "step"}}, ValueError, "set it once"),
    ],
    ids=["gamma", "gae_lambda", "gae_lambda_per", "buffer_class", "twice"],
)
def test_bad_constructor_arguments(kwargs: dict[str, Any], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        SMDPPPO("MlpPolicy", Scripted([(0.0, 1, False, False)]), n_steps=4, **kwargs)
