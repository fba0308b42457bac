"""SMDPDQN's issue-23 mechanisms: the deliberation-cost margin, the interruption start,
intra-option values and option-weighted exploration (values computed by hand)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from chain_env import ChainEnv
from stable_baselines3.common.callbacks import BaseCallback

from smile_sb3 import Option, OptionSet, OptionsWrapper
from smile_sb3.smdp_dqn import SMDPDQN, QNetworkInterrupt

GAMMA = 0.5


def chain(record: bool = False) -> OptionsWrapper:
    """6-state chain, actions 0 left, 1 right, 2 o0 (right to 2), 3 o1 (left to 0).

    Arriving in state s pays s (rewards [0, 1, 2, 3, 4, 5]); state 5 ends the episode.
    """
    o0 = Option(np.ones(6, dtype=np.int64), subgoal=2, n_actions=2)
    o1 = Option(np.zeros(6, dtype=np.int64), subgoal=0, n_actions=3)
    env = ChainEnv(rewards=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0], terminal=5)
    return OptionsWrapper(
        env, OptionSet(2, 6, options=[o0, o1]), gamma=GAMMA, record_primitives=record
    )


def constant_q(net: Any, values: list[float]) -> None:
    """Make an SB3 Q-network output ``values`` for every observation."""
    last = [m for m in net.q_net.modules() if isinstance(m, th.nn.Linear)][-1]
    with th.no_grad():
        last.weight.zero_()
        last.bias.copy_(th.tensor(values))


def model_on(env: Any, **kwargs: Any) -> SMDPDQN:
    kwargs = {"learning_starts": 10_000, "gamma": GAMMA, "seed": 0, "device": "cpu", **kwargs}
    return SMDPDQN("MlpPolicy", env, **kwargs)


# ------------------------------------------------------------------ margin (Harb et al. 2018)


@pytest.mark.parametrize(
    ("margin", "expected"),
    [(0.0, True), (0.125, True), (0.25, False), (0.5, False)],
)
def test_margin_interrupts_only_above_eta(margin: float, expected: bool) -> None:
    env = chain()
    model = model_on(env, interrupt=True, interrupt_margin=margin)
    # Q(s, .) = [0.25, 1.0, 5.0, 0.75]; in state 2 o0 (action 2) is unavailable (its subgoal)
    constant_q(model.q_net, [0.25, 1.0, 5.0, 0.75])
    hook = model.interrupt_hook()
    assert hook.margin == margin
    env.set_interrupt(hook)
    obs, _ = env.reset(options={"start": 2})
    assert env.action_masks().tolist() == [True, True, False, True]
    # o1 running: max over A(2) = 1.0 (not the masked 5.0); 1.0 - 0.75 = 0.25 (exact in
    # binary): interrupted iff 0.25 > eta; at eta = 0.25 (the boundary) it goes on
    assert hook(obs, 1, 1) is expected


def test_margin_zero_is_section_5_rule_ties_do_not_interrupt() -> None:
    env = chain()
    model = model_on(env, interrupt=True)
    constant_q(model.q_net, [0.5, 0.75, 0.0, 0.75])  # Q(s, o1) ties the best primitive
    hook = model.interrupt_hook()
    env.set_interrupt(hook)
    obs, _ = env.reset(options={"start": 3})
    assert hook(obs, 1, 1) is False
    constant_q(hook.q_net, [0.5, 0.8, 0.0, 0.75])
    assert hook(obs, 1, 1) is True


def test_margin_travels_with_the_hook_pickle() -> None:
    import pickle

    env = chain()
    model = model_on(env, interrupt=True, interrupt_margin=0.3)
    copy = pickle.loads(pickle.dumps(model.interrupt_hook()))
    assert copy.margin == 0.3


# ------------------------------------------------------------------------ interrupt_start


def test_interrupt_start_step_by_hand() -> None:
    env = chain()
    kw: dict[str, Any] = {"learning_starts": 100, "target_update_interval": 30}
    assert model_on(env, **kw).interrupt_start_step == 100  # default "learning_starts"
    # the first target update after the first gradient step: 30 * (100 // 30 + 1) = 120
    assert model_on(env, interrupt_start="target_update", **kw).interrupt_start_step == 120
    kw["target_update_interval"] = 50  # 50 * (100 // 50 + 1) = 150 (not 100: no update yet)
    assert model_on(env, interrupt_start="target_update", **kw).interrupt_start_step == 150
    assert model_on(env, interrupt_start=7, **kw).interrupt_start_step == 7


class _Watch(BaseCallback):
    """Records (num_timesteps, hook installed, option stops) after every decision."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[tuple[int, bool, str]] = []

    def _on_step(self) -> bool:
        wrapper = self.training_env.envs[0]  # type: ignore[attr-defined]
        hooked = wrapper.get_wrapper_attr("interrupt") is not None
        for info in self.locals["infos"]:
            self.seen.append((self.num_timesteps, hooked, str(info.get("option_stop"))))
        return True


@pytest.mark.parametrize("start", [150, "target_update"])
def test_no_interruption_before_interrupt_start(start: int | str) -> None:
    env = chain()
    model = model_on(
        env,
        interrupt=True,
        learning_starts=40,
        train_freq=1,
        target_update_interval=75,
        interrupt_start=start,
        exploration_fraction=0.01,
    )
    begin = model.interrupt_start_step
    assert begin == (150 if start == 150 else 75)
    watch = _Watch()
    model.learn(300, callback=watch)
    before = [s for s in watch.seen if s[0] <= begin]
    after = [s for s in watch.seen if s[0] > begin + 1]
    assert before and not any(hooked for _, hooked, _ in before)
    assert not any(stop == "interrupt" for _, _, stop in before)
    assert after and all(hooked for _, hooked, _ in after)
    assert model.interrupt_active


def test_interrupt_active_false_until_start() -> None:
    model = model_on(chain(), interrupt=True, interrupt_start=10**6, learning_starts=10)
    model.learn(50)
    assert model._n_updates > 0 and not model.interrupt_active
    assert model.env.get_attr("interrupt")[0] is None


# ---------------------------------------------------------------------- intra-option values


def _one_option_decision(**kwargs: Any) -> SMDPDQN:
    """SMDPDQN on the chain; store the decision 'o0 from state 0' (0 -> 1 -> 2)."""
    model = model_on(chain(), intra_option=True, interrupt=False, **kwargs)
    model._setup_learn(10)
    obs = model.env.reset()
    model._last_obs = obs
    new_obs, rewards, dones, infos = model.env.step(np.array([2]))
    assert infos[0]["option_steps"] == 2
    model._store_transition(model.replay_buffer, np.array([[2]]), new_obs, rewards, dones, infos)
    return model


def test_intra_option_values_store_consistent_option_steps() -> None:
    model = _one_option_decision(intra_option_values=True)
    buf = model.replay_buffer
    n = buf.pos
    # rows: (0, right), (0, o0) [o1 cannot start in 0, its subgoal], (1, right), (1, o0),
    # then the SMDP transition (0, o0, k = 2)
    assert n == 5
    assert buf.observations[:n, 0, 0].tolist() == [0, 0, 1, 1, 0]
    assert buf.actions[:n, 0, 0].tolist() == [1, 2, 1, 2, 2]
    assert buf.rewards[:n, 0].tolist() == [1.0, 1.0, 2.0, 2.0, 1.0 + GAMMA * 2.0]
    assert buf.option_steps[:n, 0].tolist() == [1, 1, 1, 1, 2]
    masks = buf.next_action_masks[:n, 0].tolist()
    assert masks[1] == [False, False, True, False]  # o0 goes on in 1: U = Q(1, o0)
    assert masks[3] == [True, True, False, True]  # o0 ends in 2: U = max over A(2)

    # Q_target(s', .) = [0.25, 2.0, 1.0, 0.75] everywhere: the targets by hand
    constant_q(model.q_net_target, [0.25, 2.0, 1.0, 0.75])
    batch = buf._get_samples(np.arange(n))
    target = model._compute_target_q_values(batch).flatten().tolist()
    expected = [
        1.0 + GAMMA * 2.0,  # primitive: max over A(1) = 2.0
        1.0 + GAMMA * 1.0,  # o0 continues in 1: Q(1, o0) = 1.0, not the max
        2.0 + GAMMA * 2.0,  # primitive into 2: max over A(2) = 2.0
        2.0 + GAMMA * 2.0,  # o0 terminates in 2: max over A(2)
        2.0 + GAMMA**2 * 2.0,  # SMDP: R = 1 + 0.5 * 2, gamma**2 max over A(2)
    ]
    np.testing.assert_allclose(target, expected, rtol=0, atol=1e-6)


def test_without_intra_option_values_only_primitives_and_the_decision() -> None:
    model = _one_option_decision(intra_option_values=False)
    buf = model.replay_buffer
    assert buf.pos == 3
    assert buf.actions[:3, 0, 0].tolist() == [1, 1, 2]


def test_intra_option_values_default_and_plain_env() -> None:
    from smile_sb3.smdp_dqn.smdp_dqn import DEFAULT_INTRA_OPTION_VALUES

    assert model_on(chain()).intra_option_values is DEFAULT_INTRA_OPTION_VALUES
    assert model_on(chain(), intra_option=False).intra_option_values is False
    plain = model_on(ChainEnv(), intra_option_values=None)
    assert plain.intra_option is False and plain.intra_option_values is False
    with pytest.raises(ValueError, match="intra_option_values=True needs intra_option"):
        model_on(ChainEnv(), intra_option_values=True)


# ------------------------------------------------------------------------------ exploration


@pytest.mark.parametrize(("p", "share"), [(0.0, 0.0), (1.0, 1.0), (0.25, 0.25), (None, 0.5)])
def test_exploration_option_prob_share_of_options(p: float | None, share: float) -> None:
    model = model_on(chain(), exploration_option_prob=p)
    mask = np.array([[True, True, True, True]] * 4000)
    draws = model._sample_available(mask)
    assert abs(float(np.mean(draws >= 2)) - share) < 0.03
    # where no option is available, primitives only, whatever p
    only_prim = model._sample_available(np.array([[True, True, False, False]] * 200))
    assert set(only_prim.tolist()) <= {0, 1}


def test_exploration_option_prob_ignored_on_a_plain_env() -> None:
    model = model_on(ChainEnv(), exploration_option_prob=1.0)
    draws = model._sample_available(np.array([[True, True]] * 400))
    assert set(draws.tolist()) == {0, 1}


# ------------------------------------------------------------------ save / load, bad values


def test_flags_round_trip_through_save_load(tmp_path: Path) -> None:
    model = model_on(
        chain(),
        interrupt=True,
        interrupt_margin=0.07,
        interrupt_start=123,
        intra_option_values=True,
        exploration_option_prob=0.3,
    )
    model.save(tmp_path / "m")
    loaded = SMDPDQN.load(tmp_path / "m", env=chain())
    assert loaded.interrupt_margin == 0.07
    assert loaded.interrupt_start == 123
    assert loaded.intra_option_values is True
    assert loaded.exploration_option_prob == 0.3
    assert loaded.interrupt_hook().margin == 0.07


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"interrupt_margin": -0.1}, ValueError, "interrupt_margin"),
        ({"interrupt_margin": float("inf")}, ValueError, "interrupt_margin"),
        ({"interrupt_margin": "0.1"}, TypeError, "interrupt_margin"),
        ({"interrupt_start": "soon"}, ValueError, "interrupt_start"),
        ({"interrupt_start": -1}, ValueError, "interrupt_start"),
        ({"interrupt_start": 1.5}, TypeError, "interrupt_start"),
        ({"interrupt_start": True}, TypeError, "interrupt_start"),
        ({"exploration_option_prob": 1.5}, ValueError, "exploration_option_prob"),
        ({"exploration_option_prob": "half"}, TypeError, "exploration_option_prob"),
        ({"intra_option_values": "yes"}, TypeError, "intra_option_values"),
        ({"intra_option_values": True, "intra_option": False}, ValueError, "intra_option"),
    ],
)
def test_bad_values(kwargs: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        model_on(chain(), **kwargs)


def test_hook_rejects_a_bad_margin() -> None:
    model = model_on(chain())
    with pytest.raises(ValueError, match="margin"):
        QNetworkInterrupt(model.q_net, 2, margin=-1.0)
