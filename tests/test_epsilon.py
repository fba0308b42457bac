"""Epsilon pinned in every learner that has one: the share of exploratory decisions matches
epsilon and the exploratory draws are uniform over the available actions (masked options
never drawn), with the binomial / chi-square tolerances of tests/stochastic.py (alpha = 1e-4
per check, seeded).

The world (tests/engine_checks.py, ``StayEnv``): one state in play, 4 available actions
(3 primitives and option 0) and one masked option; the greedy action is held fixed, so each
decision is an independent draw from ``(1 - eps) [greedy] + eps U{available}``. A learner
that ignores epsilon, explores at another rate, draws non-uniformly, or draws the masked
option fails (each was tried by breaking the code: see /work/notes/issue25.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from engine_checks import (
    GAMMA,
    STAY_AVAILABLE,
    StayEnv,
    check_epsilon,
    check_ties,
    engine_action_counts,
    python_action_counts,
    stay_options,
)
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv
from stochastic import check_categorical, check_share, check_uniform

from smile_sb3 import OptionQLearning, OptionsWrapper
from smile_sb3.smdp_dqn import SMDPDQN

MECHANISMS = [
    {"interrupt": True, "intra_option": True},  # OptionQLearning's defaults
    {"interrupt": False, "intra_option": False},  # the paper's learner
]


# --- OptionQLearning (tabular, Python) --------------------------------------------------------
@pytest.mark.parametrize("flags", MECHANISMS, ids=["defaults", "paper"])
def test_option_q_learning_explores_with_epsilon_uniformly_over_available_actions(
    flags: dict[str, bool],
) -> None:
    check_epsilon(lambda *a: python_action_counts(*a, **flags))


def test_option_q_learning_tie_rules() -> None:
    check_ties(python_action_counts)


def test_option_q_learning_epsilon_one_and_zero() -> None:
    q0 = np.zeros((2, 5))
    q0[0, 1] = 1.0
    assert python_action_counts(0.0, "random", q0, 500).tolist() == [0, 500, 0, 0, 0]
    counts = python_action_counts(1.0, "random", q0, 2000)
    assert counts[~STAY_AVAILABLE].sum() == 0
    check_uniform(counts[STAY_AVAILABLE])


def test_option_q_learning_predict_explores_with_epsilon() -> None:
    env = OptionsWrapper(TimeLimit(StayEnv(), 500), stay_options(), gamma=GAMMA)
    model = OptionQLearning(env, exploration_rate=0.4, gamma=GAMMA, seed=5)
    q0 = np.zeros((2, 5))
    q0[0, 1] = 1.0
    model.q_table = q0
    n = 4000
    counts = np.bincount([int(model.predict(np.int64(0))[0]) for _ in range(n)], minlength=5)
    check_share(int(n - counts[1]), n, 0.4 * 3 / 4)
    probs = np.where(STAY_AVAILABLE, 0.1, 0.0)
    probs[1] += 0.6
    check_categorical(counts, probs)
    assert {int(model.predict(np.int64(0), deterministic=True)[0]) for _ in range(50)} == {1}


# --- the compiled engine's kernel -------------------------------------------------------------
@pytest.mark.parametrize("flags", MECHANISMS, ids=["defaults", "paper"])
def test_engine_explores_with_epsilon_uniformly_over_available_actions(
    flags: dict[str, bool],
) -> None:
    check_epsilon(lambda *a: engine_action_counts(*a, **flags))


def test_engine_tie_rules() -> None:
    check_ties(engine_action_counts)


def test_engine_epsilon_one_and_zero() -> None:
    q0 = np.zeros((2, 5))
    q0[0, 1] = 1.0
    assert engine_action_counts(0.0, "random", q0, 500).tolist() == [0, 500, 0, 0, 0]
    counts = engine_action_counts(1.0, "random", q0, 2000)
    assert counts[~STAY_AVAILABLE].sum() == 0
    check_uniform(counts[STAY_AVAILABLE])


# --- SMDPDQN ----------------------------------------------------------------------------------
class _Actions(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.actions: list[int] = []

    def _on_step(self) -> bool:
        self.actions.extend(int(a) for a in self.locals["actions"])
        return True


def _stay_env() -> OptionsWrapper:
    return OptionsWrapper(TimeLimit(StayEnv(), 500), stay_options(), gamma=GAMMA)


def _stay_dqn(n_envs: int = 1, **kw: Any) -> SMDPDQN:
    env = DummyVecEnv([_stay_env] * n_envs) if n_envs > 1 else _stay_env()
    return SMDPDQN(
        "MlpPolicy", env, gamma=GAMMA, seed=3, policy_kwargs={"net_arch": [8]}, device="cpu",
        **kw,
    )  # fmt: skip


def test_smdp_dqn_warm_up_is_uniform_and_training_explores_with_epsilon() -> None:
    """Through ``learn()``: the warm-up decisions (before ``learning_starts``) are uniform
    over the available actions; after it, a constant epsilon of 0.25 with the (untrained:
    ``gradient_steps=0``) network's masked greedy action. Rejects a learner whose warm-up or
    exploration draws masked options or is not uniform, or that explores at another rate."""
    warm, n, eps = 320, 1600, 0.25  # decisions, over 8 envs
    model = _stay_dqn(
        8, learning_starts=warm, gradient_steps=0, train_freq=20, exploration_initial_eps=eps,
        exploration_final_eps=eps, interrupt=False, intra_option=False,
    )  # fmt: skip
    obs = np.int64(0)
    greedy = int(model.predict(obs, deterministic=True, action_masks=STAY_AVAILABLE)[0])
    cb = _Actions()
    model.learn(warm + n, callback=cb)
    acts = np.asarray(cb.actions)
    assert acts.size == warm + n
    before = np.bincount(acts[:warm], minlength=5)
    check_categorical(before, STAY_AVAILABLE / 4)
    after = np.bincount(acts[warm:], minlength=5)
    assert after[~STAY_AVAILABLE].sum() == 0
    check_share(int(n - after[greedy]), n, eps * 3 / 4)
    probs = np.where(STAY_AVAILABLE, eps / 4, 0.0)
    probs[greedy] += 1 - eps
    check_categorical(after, probs)
    # the network did not move: the greedy action is still the one above
    assert int(model.predict(obs, deterministic=True, action_masks=STAY_AVAILABLE)[0]) == greedy


def test_smdp_dqn_predict_explores_with_its_exploration_rate() -> None:
    model = _stay_dqn(learning_starts=0)
    obs = np.int64(0)
    greedy = int(model.predict(obs, deterministic=True, action_masks=STAY_AVAILABLE)[0])
    model.exploration_rate = 0.4
    n = 800
    counts = np.bincount(
        [int(model.predict(obs, action_masks=STAY_AVAILABLE)[0]) for _ in range(n)], minlength=5
    )
    probs = np.where(STAY_AVAILABLE, 0.4 / 4, 0.0)
    probs[greedy] += 0.6
    check_share(int(n - counts[greedy]), n, 0.4 * 3 / 4)
    check_categorical(counts, probs)
    # deterministic=True never explores
    model.exploration_rate = 1.0
    assert {
        int(model.predict(obs, deterministic=True, action_masks=STAY_AVAILABLE)[0])
        for _ in range(50)
    } == {greedy}
