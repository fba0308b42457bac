"""SMILe's rules worked out by hand: the learned termination of an option on a hand-made
acquisition, and a record's interest recomputed from its own babbling model with
``interest_gamma`` (Eq. 2), not the task's gamma."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from smile_sb3 import SMILe
from smile_sb3.interest import global_interest, smile_local_interest
from smile_sb3.model import TransitionModel
from smile_sb3.skills import AcquisitionSettings, SkillTask, TabularSkillLearner
from smile_sb3.skills.tabular import option_from_q


class RightChain(gym.Env[np.int64, np.int64]):
    """States 0..5 on a line, start 0; action 0 = right, 1 = left (deterministic); no reward.

    Describes itself (``transition_matrix``, ``tabular_description``), so SMILe can acquire
    on the compiled engine too."""

    n = 6

    def __init__(self) -> None:
        self.observation_space = spaces.Discrete(self.n)
        self.action_space = spaces.Discrete(2)
        self.s = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        super().reset(seed=seed)
        self.s = 0
        return np.int64(0), {}

    def step(self, action: Any) -> Any:
        self.s = min(self.n - 1, self.s + 1) if int(action) == 0 else max(0, self.s - 1)
        return np.int64(self.s), 0.0, False, False, {}

    def transition_matrix(self) -> np.ndarray:
        P = np.zeros((self.n, 2, self.n))
        for s in range(self.n):
            P[s, 0, min(self.n - 1, s + 1)] = P[s, 1, max(0, s - 1)] = 1.0
        return P

    def tabular_description(self) -> dict[str, Any]:
        return {"reward": np.zeros(self.n), "terminal": [], "start": 0}


# --- the learned termination rule -----------------------------------------------------------
def test_learned_termination_is_where_no_available_value_exceeds_initial_q() -> None:
    task = SkillTask.for_env(
        RightChain(), subgoal=4, settings=AcquisitionSettings(option_termination="learned")
    )
    masks = np.ones((6, 2), dtype=bool)
    masks[2, 1] = False
    q = np.array(
        [
            [0.5, 0.5],  # exactly initial_q: no subgoal value reached -> terminates
            [0.5, 0.5 + 1e-12],  # just above: goes on
            [0.5, 9.0],  # above only in a masked action -> terminates
            [0.7, 0.2],  # goes on
            [0.2, 0.1],  # below initial_q everywhere -> terminates
            [0.5, 0.6],
        ]
    )
    o = option_from_q(task, q, masks, initial_q=0.5)
    assert o.termination is not None
    assert o.termination.tolist() == [True, False, True, False, True, False]
    assert [o.terminates(s) for s in range(6)] == [True, False, True, False, True, False]
    assert o.policy.tolist() == [0, 1, 0, 0, 0, 1]  # masked argmax, lowest id among ties
    # the paper's rule: only the subgoal terminates
    plain = option_from_q(SkillTask.for_env(RightChain(), subgoal=4), q, masks, 0.5)
    assert plain.termination is None
    assert [plain.terminates(s) for s in range(6)] == [False] * 4 + [True, False]


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_learned_termination_on_a_hand_made_acquisition(engine: str) -> None:
    """Two greedy episodes (epsilon 0, ties to "right") from state 0 to the subgoal 4, no
    start walk, alpha 0.6, gamma 0.95, intrinsic reward 1. Episode 1: Q(3, right) = 0.6, all
    other values stay 0. Episode 2: Q(2, right) = 0.6 * 0.95 * 0.6 = 0.342, Q(3, right) =
    0.6 + 0.6 * (1 - 0.6) = 0.84. So max Q > 0 in states 2 and 3 only: the option terminates
    in 0, 1, 4 (the subgoal) and 5 (never visited), and may start in 2 and 3 only (SMILe keeps
    states where it would stop at once out of the initiation set)."""
    agent = SMILe(
        RightChain(), seed=0, acquisition_episodes=2, acquisition_episode_steps=20,
        acquisition_start_walk=0, exploration_rate=0.0, learning_rate=0.6, gamma=0.95,
        option_termination="learned", initiation_rule="most_visited", initiation_coverage=1.0,
        skill_learner=TabularSkillLearner(tie_break="first"), engine=engine,
    )  # fmt: skip
    from smile_sb3.smile import IterationRecord

    rec = IterationRecord(0)
    option = agent.acquire(4, seed=0, record=rec)
    assert rec.engines["acquisition"] == engine
    assert option.termination is not None
    assert option.termination.tolist() == [True, True, False, False, True, True]
    assert option.initiation.tolist() == [False, False, True, True, False, False]
    assert option.policy[2:4].tolist() == [0, 0]  # "right" where the value reached


# --- a record's interest ---------------------------------------------------------------------
def test_record_interest_is_eq2_on_its_babbling_model_with_interest_gamma(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The record's ``I`` is ``(Id - interest_gamma P)^-1 rho`` for the ``P`` and ``rho`` of
    the babbling model the iteration built (captured here), read back from the records' JSON;
    with the task's gamma (0.95 here, against interest_gamma = 0.5) it would differ by far
    more than the tolerance."""
    models: list[TransitionModel] = []
    original = SMILe.motivate

    def capture(self: SMILe, model: TransitionModel, record: Any = None) -> int | None:
        models.append(model)
        return original(self, model, record)

    monkeypatch.setattr(SMILe, "motivate", capture)
    agent = SMILe(
        gym.make("smile_sb3/FourRoom-v0"), seed=0, babbling_episodes=2,
        babbling_episode_steps=300, acquisition_episodes=5, interest_gamma=0.5, gamma=0.95,
        engine="python",
    )  # fmt: skip
    agent.develop(1)
    assert len(models) == agent.records[0].babbling_phases
    from smile_sb3.smile import IterationRecord

    rec = IterationRecord.from_dict(agent.records_json()[0])
    model = models[-1]
    idx = model.states()
    assert rec.visited_states == idx.tolist()
    P = model.matrix(idx).toarray()
    rho = smile_local_interest(P)
    np.testing.assert_allclose(rec.visited_local_interest, rho, rtol=1e-12, atol=1e-12)
    expected = np.linalg.solve(np.eye(idx.size) - 0.5 * P, rho)
    np.testing.assert_allclose(rec.visited_interest, expected, rtol=1e-9, atol=1e-12)
    with_task_gamma = global_interest(P, rho, gamma=0.95)
    assert np.abs(with_task_gamma - expected).max() > 1e3 * 1e-9 * np.abs(expected).max()
