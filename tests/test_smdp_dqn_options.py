"""SMDPDQN with interruption (interrupt=True) and intra-option transitions (intra_option=True).

Covers: the Q-network interrupt rule at hand-set values (and the initiation-set rule), weights
pushed to DummyVecEnv and SubprocVecEnv workers, training that interrupts under both, the
exact replay-buffer rows of a scripted run on a chain (one-step rows with gamma, the SMDP row
with gamma**k, masks, truncation), masks never violated, save/load, same seed same bytes, and
the configuration errors.
"""

from __future__ import annotations

import collections
import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from chain_env import ChainEnv
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from smile_sb3 import Option, OptionSet, OptionsWrapper
from smile_sb3.smdp_dqn import SMDPDQN
from smile_sb3.smdp_dqn.interruption import QNetworkInterrupt

GAMMA = 0.9
REWARDS = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]  # arriving in s pays s + 1


def chain_options(init: list[int] | None = None) -> OptionSet:
    """One option on the 6-state chain: "right" to subgoal 4, startable in ``init``."""
    init = [0, 1, 2, 3] if init is None else init
    return OptionSet(
        2, 6, options=[Option(np.ones(6, dtype=np.int64), 4, np.isin(np.arange(6), init), 2)]
    )


def chain_env(init: list[int] | None = None, max_steps: int = 50) -> OptionsWrapper:
    base = TimeLimit(ChainEnv(6, REWARDS, terminal=5), max_episode_steps=max_steps)
    return OptionsWrapper(base, chain_options(init), gamma=GAMMA)


def linear_model(env: Any, **kwargs: Any) -> SMDPDQN:
    """SMDPDQN whose Q-network is one Linear layer on the one-hot state: Q(s, a) = W[a, s]."""
    params = {"gamma": GAMMA, "learning_starts": 1000, "seed": 0, "device": "cpu"}
    return SMDPDQN("MlpPolicy", env, policy_kwargs={"net_arch": []}, **{**params, **kwargs})


def set_q(model: SMDPDQN, table: np.ndarray) -> None:
    """Q(s, a) = table[s, a] for the online network (zero bias)."""
    layer = model.q_net.q_net[0]
    with th.no_grad():
        layer.weight.copy_(th.as_tensor(table.T, dtype=th.float32))
        layer.bias.zero_()


def interrupting_table() -> np.ndarray:
    """Q at states 1, 2 keeps the option (2: a tie), Q at 3 prefers "left": stop at 3."""
    q = np.zeros((6, 3))
    q[1] = [0.0, 1.0, 2.0]  # the option is the max
    q[2] = [0.0, 2.0, 2.0]  # a tie: no interruption
    q[3] = [3.0, 0.0, 2.0]  # "left" is worth more: interrupt
    return q


# --------------------------------------------------------------------- the interrupt rule


def test_hook_interrupts_where_q_of_the_option_is_below_the_max() -> None:
    env = chain_env()
    model = linear_model(env)
    set_q(model, interrupting_table())
    env.set_interrupt(model.interrupt_hook())
    env.reset(seed=0)
    obs, reward, term, trunc, info = env.step(2)  # the option from state 0
    assert int(obs) == 3 and info["option_stop"] == "interrupt"
    assert info["option_steps"] == 3 and not (term or trunc)
    assert reward == pytest.approx(2 + GAMMA * 3 + GAMMA**2 * 4)
    assert info["option_discount"] == pytest.approx(GAMMA**3)


def test_hook_interrupts_outside_the_initiation_set_whatever_q_says() -> None:
    env = chain_env(init=[0, 1, 3])  # state 2 is outside the initiation set
    model = linear_model(env)
    q = interrupting_table()
    q[2] = [0.0, 0.0, 100.0]  # the option's value at 2 is never read
    set_q(model, q)
    env.set_interrupt(model.interrupt_hook())
    env.reset(seed=0)
    obs, _, _, _, info = env.step(2)
    assert int(obs) == 2 and info["option_stop"] == "interrupt" and info["option_steps"] == 2


def test_hook_pickles_with_its_network_and_needs_binding() -> None:
    model = linear_model(chain_env())
    set_q(model, interrupting_table())
    hook = model.interrupt_hook()
    clone = pickle.loads(pickle.dumps(hook))
    assert clone.wrapper is None and clone.n_primitive == 2
    np.testing.assert_array_equal(clone.q_values(np.int64(3)), [3.0, 0.0, 2.0])
    with pytest.raises(RuntimeError, match="set_interrupt"):
        clone(np.int64(3), 0, 1)
    # Later copies carry the weights only and update the network this process received.
    set_q(model, np.ones((6, 3)))
    hook.load_weights(model.q_net)
    hook.send_network = False
    update = pickle.loads(pickle.dumps(hook))
    assert update.q_net is clone.q_net
    np.testing.assert_array_equal(clone.q_values(np.int64(3)), [1.0, 1.0, 1.0])
    stranger = model.interrupt_hook()
    stranger.send_network = False
    with pytest.raises(RuntimeError, match="never received"):
        pickle.loads(pickle.dumps(stranger))
    with pytest.raises(TypeError, match="q_net"):
        QNetworkInterrupt(th.nn.Linear(2, 2), 2)


@pytest.mark.parametrize("vec_env_cls", [DummyVecEnv, SubprocVecEnv])
def test_weights_are_pushed_to_the_envs(vec_env_cls: type) -> None:
    kwargs = {"start_method": "fork"} if vec_env_cls is SubprocVecEnv else {}
    venv = make_vec_env(chain_env, n_envs=2, seed=0, vec_env_cls=vec_env_cls, vec_env_kwargs=kwargs)
    try:
        model = linear_model(venv, interrupt=True)
        set_q(model, interrupting_table())
        model._sync_interrupt()  # what train() does after its gradient steps
        venv.reset()
        _, _, _, infos = venv.step(np.array([2, 2]))
        assert [(i["option_steps"], i["option_stop"]) for i in infos] == [(3, "interrupt")] * 2
        set_q(model, np.zeros((6, 3)))  # all ties: the option runs to its subgoal
        model._sync_interrupt()
        venv.reset()
        _, _, _, infos = venv.step(np.array([2, 2]))
        assert [(i["option_steps"], i["option_stop"]) for i in infos] == [(4, "termination")] * 2
    finally:
        venv.close()


# ---------------------------------------------------------------------------- training


class Stops(BaseCallback):
    """Counts info["option_stop"] over training."""

    def __init__(self) -> None:
        super().__init__()
        self.stops: collections.Counter[str] = collections.Counter()

    def _on_step(self) -> bool:
        self.stops.update(info["option_stop"] for info in self.locals["infos"])
        return True


def frozen_lake() -> gym.Env[Any, Any]:
    return gym.make("FrozenLake-v1", is_slippery=False, max_episode_steps=30)


def frozen_lake_options() -> OptionSet:
    options = OptionSet.for_env(frozen_lake())
    # o0: "right" along the top row to state 3; o1: "down" to 14, startable at 2 or 6.
    options.add(Option(np.full(16, 2), 3, np.isin(np.arange(16), [0, 1, 2]), 4))
    options.add(Option(np.full(16, 1), 14, np.isin(np.arange(16), [2, 6]), 5))
    return options


def frozen_lake_vec(vec_env_cls: type) -> Any:
    kwargs = {"start_method": "fork"} if vec_env_cls is SubprocVecEnv else {}
    return make_vec_env(
        frozen_lake,
        n_envs=2,
        seed=0,
        wrapper_class=OptionsWrapper,
        wrapper_kwargs={"options": frozen_lake_options(), "gamma": GAMMA},
        vec_env_cls=vec_env_cls,
        vec_env_kwargs=kwargs,
    )


def train_frozen_lake(vec_env_cls: type, **kwargs: Any) -> tuple[SMDPDQN, Stops]:
    venv = frozen_lake_vec(vec_env_cls)
    model = SMDPDQN(
        "MlpPolicy",
        venv,
        gamma=GAMMA,
        learning_starts=50,
        train_freq=2,
        buffer_size=5000,
        policy_kwargs={"net_arch": [16]},
        seed=0,
        device="cpu",
        **kwargs,
    )
    stops = Stops()
    try:
        model.learn(300, callback=stops)  # an unavailable option raises UnavailableOptionError
    finally:
        venv.close()
    return model, stops


class WorkerWeights(BaseCallback):
    """Every few steps: the weights of the interrupt hook in each worker, against the model's
    online network (which only ``train()`` changes, so at a step it holds the latest training
    step's weights). The hooks are installed at the first training step."""

    def __init__(self) -> None:
        super().__init__()
        self.checks = 0
        self.after_training = 0
        self.first: dict[str, th.Tensor] | None = None

    def _on_step(self) -> bool:
        if self.n_calls % 4:
            return True
        own = {k: v.detach().cpu().clone() for k, v in self.model.q_net.state_dict().items()}
        if self.first is None:
            self.first = own
        trained = self.model._n_updates > 0
        for hook in self.training_env.get_attr("interrupt"):
            if hook is None and not trained:
                continue  # installed at the first training step (before it options run out)
            theirs = hook.q_net.state_dict()
            assert theirs.keys() == own.keys()
            for k, v in own.items():
                assert th.equal(theirs[k].cpu(), v), (k, self.model._n_updates)
        self.checks += 1
        self.after_training += trained
        return True


@pytest.mark.parametrize("vec_env_cls", [DummyVecEnv, SubprocVecEnv])
def test_workers_interrupt_with_the_latest_training_steps_weights(vec_env_cls: type) -> None:
    """Through ``learn()``: after each training step the workers' hooks hold the new weights
    (README: "the weights reach the workers after each training step")."""
    venv = frozen_lake_vec(vec_env_cls)
    try:
        model = SMDPDQN(
            "MlpPolicy", venv, gamma=GAMMA, learning_starts=10, train_freq=2, interrupt=True,
            policy_kwargs={"net_arch": [16]}, seed=0, device="cpu", learning_rate=1e-2,
            buffer_size=2000, batch_size=8,
        )  # fmt: skip
        cb = WorkerWeights()
        model.learn(100, callback=cb)
    finally:
        venv.close()
    assert cb.checks >= 10 and cb.after_training >= 8
    assert cb.first is not None
    moved = [not th.equal(v, model.q_net.state_dict()[k].cpu()) for k, v in cb.first.items()]
    assert any(moved)  # training changed the weights, so a stale worker would have failed


def stored_rows(model: SMDPDQN) -> dict[str, np.ndarray]:
    buf = model.replay_buffer
    n = buf.pos  # type: ignore[union-attr]
    return {
        "obs": buf.observations[:n, 0, 0].astype(int),  # type: ignore[union-attr]
        "action": buf.actions[:n, 0, 0].astype(int),  # type: ignore[union-attr]
        "reward": buf.rewards[:n, 0],  # type: ignore[union-attr]
        "next_obs": buf.next_observations[:n, 0, 0].astype(int),  # type: ignore[union-attr]
        "done": buf.dones[:n, 0],  # type: ignore[union-attr]
        "timeout": buf.timeouts[:n, 0],  # type: ignore[union-attr]
        "k": buf.option_steps[:n, 0],  # type: ignore[union-attr]
        "next_mask": buf.next_action_masks[:n, 0],  # type: ignore[union-attr]
    }


@pytest.mark.parametrize("vec_env_cls", [SubprocVecEnv, DummyVecEnv])
def test_training_interrupts_and_never_violates_masks(vec_env_cls: type) -> None:
    # intra_option_values=False: the layout of intra_option alone (the option rows that
    # intra_option_values adds bootstrap with the option alone: see test_smdp_dqn_deliberation)
    model, stops = train_frozen_lake(
        vec_env_cls, interrupt=True, intra_option=True, intra_option_values=False
    )
    assert model.num_timesteps == 300 and stops.stops["interrupt"] > 0
    table = OptionsWrapper(frozen_lake(), frozen_lake_options()).mask_table()
    assert table is not None
    rows = stored_rows(model)
    # Every stored action was available where it was taken ...
    assert table[rows["obs"], rows["action"]].all()
    # ... and every bootstrap is masked with the next state's availability.
    going_on = rows["done"] == 0
    np.testing.assert_array_equal(rows["next_mask"][going_on], table[rows["next_obs"][going_on]])
    # The buffer holds one row per decision plus one per primitive step inside an option.
    assert len(rows["k"]) == 300 + int(rows["k"][rows["action"] >= 4].sum())


def test_same_seed_same_result_dummy_and_subproc_alike() -> None:
    runs = [
        train_frozen_lake(cls, interrupt=True, intra_option=True)[0]
        for cls in (DummyVecEnv, SubprocVecEnv, DummyVecEnv)
    ]
    first = runs[0]
    for other in runs[1:]:
        for key, value in stored_rows(first).items():
            np.testing.assert_array_equal(value, stored_rows(other)[key], err_msg=key)
        for p0, p1 in zip(first.policy.parameters(), other.policy.parameters(), strict=True):
            assert th.equal(p0, p1)


# ----------------------------------------------------------- intra-option buffer rows


def test_intra_option_buffer_rows_on_a_scripted_chain(monkeypatch: pytest.MonkeyPatch) -> None:
    # Episode 1: the option from 0 runs to its subgoal 4 (k=4), then "right" ends at 5.
    # Episode 2: "left" four times at 0, then the option from 0, truncated at step 7 in 3.
    env = chain_env(max_steps=7)
    # intra_option_values=False: intra_option's rows alone (the option rows it adds are tested
    # in test_smdp_dqn_deliberation)
    model = linear_model(
        env, intra_option=True, intra_option_values=False, learning_starts=100, train_freq=1
    )
    script = iter([2, 1, 0, 0, 0, 0, 2])

    def scripted(*args: Any, **kwargs: Any) -> tuple[np.ndarray, np.ndarray]:
        action = np.array([next(script)])
        return action, action

    monkeypatch.setattr(model, "_sample_action", scripted)
    model.learn(7)
    rows = stored_rows(model)
    g = GAMMA
    right_to_4 = 2 + g * 3 + g**2 * 4 + g**3 * 5
    expected = [
        # obs, action, reward, next obs, done, timeout, k
        (0, 1, 2.0, 1, 0, 0, 1),  # the option's primitive steps (discount gamma) ...
        (1, 1, 3.0, 2, 0, 0, 1),
        (2, 1, 4.0, 3, 0, 0, 1),
        (3, 1, 5.0, 4, 0, 0, 1),
        (0, 2, right_to_4, 4, 0, 0, 4),  # ... then its SMDP transition (gamma**4)
        (4, 1, 6.0, 5, 1, 0, 1),  # a primitive decision: one row only
        (0, 0, 1.0, 0, 0, 0, 1),
        (0, 0, 1.0, 0, 0, 0, 1),
        (0, 0, 1.0, 0, 0, 0, 1),
        (0, 0, 1.0, 0, 0, 0, 1),
        (0, 1, 2.0, 1, 0, 0, 1),
        (1, 1, 3.0, 2, 0, 0, 1),
        (2, 1, 4.0, 3, 1, 1, 1),  # truncated: done, but bootstraps (timeout)
        (0, 2, 2 + g * 3 + g**2 * 4, 3, 1, 1, 3),
    ]
    np.testing.assert_allclose(rows["reward"], [row[2] for row in expected], rtol=1e-6)
    for key, col in (("obs", 0), ("action", 1), ("next_obs", 3), ("done", 4), ("timeout", 5)):
        assert rows[key].tolist() == [row[col] for row in expected], key
    assert rows["k"].tolist() == [row[6] for row in expected]
    buf = model.replay_buffer
    discounts, _, _ = buf._smdp_fields(np.arange(14), np.zeros(14, dtype=int))  # type: ignore[union-attr]
    np.testing.assert_allclose(
        discounts.numpy().ravel(), [g ** row[6] for row in expected], rtol=1e-6
    )
    # Next-state masks: the option is unavailable at 4 (its subgoal) and 5, available at 0-3.
    available = np.isin(rows["next_obs"], [0, 1, 2, 3])
    np.testing.assert_array_equal(rows["next_mask"][:, :2], True)
    np.testing.assert_array_equal(rows["next_mask"][:, 2], available)


def test_intra_option_and_interrupt_round_trip_save_load(tmp_path: Path) -> None:
    model, _ = train_frozen_lake(DummyVecEnv, interrupt=True, intra_option=True)
    model.save(tmp_path / "model")
    venv = frozen_lake_vec(DummyVecEnv)
    loaded = SMDPDQN.load(tmp_path / "model", env=venv, device="cpu")
    assert loaded.interrupt is True and loaded.intra_option is True
    assert loaded.replay_buffer.n_envs == 1  # type: ignore[union-attr]
    stops = Stops()
    loaded.learn(200, callback=stops, reset_num_timesteps=False)  # trained: interrupts at once
    assert loaded.num_timesteps == 500 and stops.stops["interrupt"] > 0
    plain = SMDPDQN.load(tmp_path / "model", device="cpu")
    assert plain.interrupt and plain.intra_option


# ------------------------------------------------------------------------------ errors


def test_configuration_errors() -> None:
    with pytest.raises(TypeError, match="interrupt must be True, False or None"):
        linear_model(chain_env(), interrupt="yes")
    with pytest.raises(TypeError, match="intra_option must be True, False or None"):
        linear_model(chain_env(), intra_option=1)
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        linear_model(
            chain_env(),
            intra_option=True,
            optimize_memory_usage=True,
            replay_buffer_kwargs={"handle_timeout_termination": False},
        )
    no_wrapper = TimeLimit(ChainEnv(6, REWARDS, terminal=5), max_episode_steps=20)
    for flag in ("interrupt", "intra_option"):
        with pytest.raises(ValueError, match="needs smile_sb3.OptionsWrapper"):
            linear_model(no_wrapper, **{flag: True}).learn(10)
    above = gym.wrappers.TransformObservation(
        chain_env(), lambda obs: {"pos": obs}, gym.spaces.Dict({"pos": gym.spaces.Discrete(6)})
    )
    with pytest.raises(ValueError, match="observation-changing wrappers"):
        SMDPDQN("MultiInputPolicy", above, gamma=GAMMA, interrupt=True, device="cpu").learn(10)
    with pytest.raises(ValueError, match="n_primitive"):
        SMDPDQN("MlpPolicy", no_wrapper, gamma=GAMMA, device="cpu").interrupt_hook()


def test_dict_observations_with_interruption_and_intra_option() -> None:
    # The OptionsWrapper's observations are a Dict of Discrete: the recorded state ids map back
    # to Dict observations, and every stored primitive row obeys the chain's dynamics.
    base = gym.wrappers.TransformObservation(
        TimeLimit(ChainEnv(6, REWARDS, terminal=5), max_episode_steps=12),
        lambda obs: {"pos": obs},
        gym.spaces.Dict({"pos": gym.spaces.Discrete(6)}),
    )
    env = OptionsWrapper(base, chain_options(), gamma=GAMMA)
    model = SMDPDQN(
        "MultiInputPolicy",
        env,
        gamma=GAMMA,
        learning_starts=30,
        train_freq=1,
        policy_kwargs={"net_arch": []},
        seed=1,
        device="cpu",
        interrupt=True,
        intra_option=True,
    )
    stops = Stops()
    model.learn(200, callback=stops)
    buf = model.replay_buffer
    n = buf.pos  # type: ignore[union-attr]
    obs = buf.observations["pos"][:n, 0, 0].astype(int)  # type: ignore[union-attr, index]
    nxt = buf.next_observations["pos"][:n, 0, 0].astype(int)  # type: ignore[union-attr, index]
    act = buf.actions[:n, 0, 0].astype(int)  # type: ignore[union-attr]
    primitive = act < 2
    np.testing.assert_array_equal(
        nxt[primitive], np.clip(obs[primitive] + 2 * act[primitive] - 1, 0, 5)
    )
    assert (act == 2).any() and n > 200  # options were taken, their steps stored too
    assert np.isin(obs[act == 2], [0, 1, 2, 3]).all()  # started only where available
    assert sum(stops.stops.values()) == 200
    # The installed hook reads Dict observations: Q set by hand stops the option at 3.
    set_q(model, interrupting_table())
    model._sync_interrupt()
    vec_env = model.get_env()
    assert vec_env is not None
    vec_env.reset()
    _, _, _, infos = vec_env.step(np.array([2]))
    assert (infos[0]["option_steps"], infos[0]["option_stop"]) == (3, "interrupt")
