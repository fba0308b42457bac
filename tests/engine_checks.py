"""Checks of the tabular learners' stochastic behaviour, shared by the tests and the mutants.

Each ``check_*`` function raises ``AssertionError`` when the learner it runs is wrong, with
the tolerances of :mod:`stochastic` (alpha = 1e-4 per check). ``tests/test_epsilon.py`` and
``tests/test_engine_distribution.py`` run them on the real learners;
``tests/test_kernel_mutants.py`` runs them on mutated copies of the engine's kernel (they
look the kernel up as ``smile_sb3.engine.kernels.run_episodes`` at call time, so a
monkeypatched kernel is the one they check).

The worlds:

- :class:`StayEnv`: two states, every primitive stays where it is, nothing terminates, reward
  0. Option 0 (primitive 2 for one step, ``beta = 1`` everywhere) can start in state 0; option
  1 cannot (its initiation set is state 1, never reached). In state 0 the available actions
  are ``0, 1, 2`` (primitives) and ``3`` (option 0); action ``4`` (option 1) is masked. With
  a tiny learning rate and ``Q(0, 1) = 1`` the greedy action stays 1, so every decision is an
  independent draw from ``(1 - eps) [a = 1] + eps U{0, 1, 2, 3}``; with ``Q = 0`` and zero
  rewards every value stays exactly 0: all actions tie at every decision.
- :class:`SlipChain` (see :func:`distribution_sample`): a 5-state chain with slips, an option
  with a limited initiation set and a hand-set ``Q`` with ties and a value that interrupts the
  option.
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit
from stochastic import check_categorical, check_same_distribution, check_share, merge_rare

from smile_sb3 import Option, OptionQLearning, OptionSet, OptionsWrapper
from smile_sb3.engine import OptionArrays, TabularWorld
from smile_sb3.engine.kernels import seed_state
from smile_sb3.engine.learner import CompiledQLearning, run_kernel

GAMMA = 0.95
TINY_LR = 1e-9  # Q moves by ~1e-9 per update: the greedy action of a hand-set Q stays put
STAY_AVAILABLE = np.array([True, True, True, True, False])
"""The actions available in StayEnv's state 0 (option 1 is masked)."""


class StayEnv(gym.Env[np.int64, np.int64]):
    """Two states; each of the 3 primitives stays in place; no reward, no termination."""

    def __init__(self) -> None:
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(3)
        self.s = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        super().reset(seed=seed)
        self.s = 0
        return np.int64(0), {}

    def step(self, action: Any) -> Any:
        return np.int64(self.s), 0.0, False, False, {}

    def transition_matrix(self) -> np.ndarray:
        P = np.zeros((2, 3, 2))
        P[0, :, 0] = P[1, :, 1] = 1.0
        return P

    def tabular_description(self) -> dict[str, Any]:
        return {"reward": np.zeros(2), "terminal": [], "start": 0}


def stay_options() -> OptionSet:
    opts = OptionSet(3, 2)
    opts.add(Option(np.array([2, 2]), 1, [True, False], n_actions=3, termination=[True, True]))
    opts.add(Option(np.array([0, 0]), 0, n_actions=4))  # can start in state 1 only
    return opts


class _RecordActions(gym.Wrapper[Any, Any, Any, Any]):
    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        self.actions: list[int] = []

    def step(self, action: Any) -> Any:
        self.actions.append(int(action))
        return self.env.step(action)


def python_action_counts(
    eps: float, tie_break: str, q0: np.ndarray, n: int, seed: int = 0, **flags: Any
) -> np.ndarray:
    """Counts of the ``n`` actions ``OptionQLearning`` takes in StayEnv from ``q0``."""
    rec = _RecordActions(OptionsWrapper(TimeLimit(StayEnv(), 500), stay_options(), gamma=GAMMA))
    model = OptionQLearning(
        rec, learning_rate=TINY_LR, exploration_rate=eps, gamma=GAMMA, seed=seed,
        tie_break=tie_break, **flags,
    )  # fmt: skip
    model.q_table = q0
    model.learn(n, log_interval=0)
    return np.bincount(rec.actions, minlength=5)


def engine_action_counts(
    eps: float, tie_break: str, q0: np.ndarray, n: int, seed: int = 0, **flags: Any
) -> np.ndarray:
    """Counts of the ``n`` actions the engine's kernel takes in StayEnv from ``q0``."""
    world = TabularWorld.from_env(StayEnv())
    arrays = OptionArrays(stay_options(), 2, 3)
    log = np.zeros((n, 4), dtype=np.int64)
    q = np.array(q0, dtype=np.float64)
    episodes = -(-n // 500)
    run_kernel(
        world, arrays, q, seed_state(seed), episodes, alpha=TINY_LR, eps=eps, gamma=GAMMA,
        max_opt=0, step_cap=500, interrupt_at=np.zeros(2, bool),
        interrupt=flags.get("interrupt", True), intra=flags.get("intra_option", True),
        tie=tie_break, log=log,
    )  # fmt: skip
    assert (log[:, 0] == 0).all()  # every decision was taken in state 0
    return np.bincount(log[:, 1], minlength=5)


def check_epsilon(counts_fn: Any, n: int = 20_000, seed: int = 0) -> None:
    """Epsilon-greedy over the available actions: the greedy action w.p. ``1 - eps``, else a
    uniform draw over the 4 available actions of state 0 (never the masked action 4).

    Rejects a learner that ignores epsilon (no non-greedy draw), explores with another rate,
    draws non-uniformly (e.g. the greedy action more often, the options less) or draws a
    masked action (a count in a probability-0 cell fails at once).
    """
    eps = 0.2
    q0 = np.zeros((2, 5))
    q0[0, 1] = 1.0
    counts = counts_fn(eps, "random", q0, n, seed)
    assert counts.sum() == n
    # the share of exploratory decisions: 3/4 of them take a non-greedy action
    check_share(int(n - counts[1]), n, eps * 3 / 4)
    probs = np.where(STAY_AVAILABLE, eps / 4, 0.0)
    probs[1] += 1 - eps
    check_categorical(counts, probs)


def check_ties(counts_fn: Any, n: int = 4000, seed: int = 1) -> None:
    """Greedy ties (``eps = 0``, every value 0): ``"random"`` is uniform over the available
    actions, ``"primitives"`` uniform over the primitives, ``"first"`` the lowest id.

    Rejects a learner whose random tie-break is not uniform, picks the first (or last) tied
    action, includes a masked action among the tied, or prefers options under
    ``"primitives"``.
    """
    q0 = np.zeros((2, 5))
    check_categorical(counts_fn(0.0, "random", q0, n, seed), STAY_AVAILABLE / 4)
    prims = np.array([1, 1, 1, 0, 0]) / 3
    check_categorical(counts_fn(0.0, "primitives", q0, n, seed), prims)
    first = counts_fn(0.0, "first", q0, 600, seed)
    assert first.tolist() == [600, 0, 0, 0, 0]


# --- engine vs Python in distribution ---------------------------------------------------------
class SlipChain(gym.Env[np.int64, np.int64]):
    """States 0..4, start 0, terminal 4 (reward 1); action 0 left, 1 right; a move slips (stays)
    with probability 0.25."""

    n = 5
    slip = 0.25

    def __init__(self) -> None:
        self.observation_space = spaces.Discrete(self.n)
        self.action_space = spaces.Discrete(2)
        self.s = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        super().reset(seed=seed)
        self.s = 0
        return np.int64(0), {}

    def step(self, action: Any) -> Any:
        if self.np_random.random() >= self.slip:
            self.s = max(0, self.s - 1) if int(action) == 0 else min(self.n - 1, self.s + 1)
        done = self.s == self.n - 1
        return np.int64(self.s), float(done), done, False, {}

    def transition_matrix(self) -> np.ndarray:
        P = np.zeros((self.n, 2, self.n))
        for s in range(self.n):
            for a, s2 in ((0, max(0, s - 1)), (1, min(self.n - 1, s + 1))):
                P[s, a, s2] += 1 - self.slip
                P[s, a, s] += self.slip
        return P

    def tabular_description(self) -> dict[str, Any]:
        return {"reward": np.eye(self.n)[-1], "terminal": [self.n - 1], "start": 0}


class _OwnEnvSeed(gym.Wrapper[Any, Any, Any, Any]):
    """The env's stream apart from the learner's (``OptionQLearning(seed=s)`` also seeds the
    env with ``s``; see tests/test_engine.py)."""

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        if seed is not None:
            seed = int(np.random.SeedSequence([seed, 1]).generate_state(1)[0])
        return self.env.reset(seed=seed, options=options)


def slip_options() -> OptionSet:
    """Option 0: "right" to the goal 4, may start in 0 and 1 only."""
    opts = OptionSet(2, 5)
    opts.add(Option(np.ones(5, dtype=np.int64), 4, [True, True, False, False, False], n_actions=2))
    return opts


def slip_q0() -> np.ndarray:
    """A hand-set ``Q`` where each mechanism decides something:

    - state 0: "left" (which stays in 0) and the option tie at 2, "right" is 1;
    - state 1: "right" (1.5) is valued above the option (1): the option is interrupted there;
    - state 2: outside the option's initiation set (interrupted there too); "left" and
      "right" tie at 1;
    - state 3: "right" (1.5) is best.
    """
    q = np.ones((5, 3))
    q[0] = [2.0, 1.0, 2.0]
    q[1] = [0.5, 1.5, 1.0]
    q[3, 1] = 1.5
    q[4] = 0.0
    return q


DIST_EPISODES = 2
DIST_SETTINGS: dict[str, Any] = {
    "exploration_rate": 0.5, "tie_break": "random", "interrupt": True, "intra_option": False,
}  # fmt: skip


def _outcome(lengths: np.ndarray, decisions: np.ndarray) -> int:
    """One category per run: the first episode's (steps, decisions), capped at 11 and 7."""
    return int(min(lengths[0], 11) * 8 + min(decisions[0], 7))


def distribution_sample(engine: bool, runs: int, seed: int = 0, **overrides: Any) -> np.ndarray:
    """Counts, over ``runs`` independent runs from :func:`slip_q0`, of the first episode's
    (steps, decisions) category; each run learns ``DIST_EPISODES`` episodes (cap 12 steps).

    One learner per sample, seeded once; each run sets ``Q`` back to :func:`slip_q0` and
    goes on with the learner's (and the world's) random streams, so the runs are independent.
    """
    kw = {**DIST_SETTINGS, **overrides}
    out = np.zeros(12 * 8, dtype=np.int64)
    opts = slip_options()
    m: Any
    if engine:
        world = TabularWorld.from_env(SlipChain())
        m = CompiledQLearning(
            world, OptionArrays(opts, 5, 2), gamma=GAMMA, seed=seed, step_cap=12,
            max_option_steps=None, **kw,
        )  # fmt: skip
    else:
        env = OptionsWrapper(TimeLimit(_OwnEnvSeed(SlipChain()), 12), opts, gamma=GAMMA)
        m = OptionQLearning(env, gamma=GAMMA, seed=seed, **kw)
    for _ in range(runs):
        m.q_table = slip_q0()
        if engine:
            m.learn(DIST_EPISODES)
        else:
            m.learn(2**62, max_episodes=DIST_EPISODES, log_interval=0, reset_num_timesteps=False)
    lengths = np.asarray(m.episode_lengths).reshape(runs, DIST_EPISODES)
    decisions = np.asarray(m.episode_decisions).reshape(runs, DIST_EPISODES)
    for ln, dec in zip(lengths, decisions):
        out[_outcome(ln, dec)] += 1
    return out


@functools.lru_cache(maxsize=4)
def _python_reference(runs: int) -> np.ndarray:
    return distribution_sample(False, runs, 2)


def check_engine_matches_python(
    engine_overrides: dict[str, Any] | None = None,
    python_overrides: dict[str, Any] | None = None,
    runs: int = 1500,
) -> None:
    """The engine and the Python path give the same distribution of first episodes (chi-square
    test of homogeneity over the (steps, decisions) categories, rare ones merged).

    With the settings of :data:`DIST_SETTINGS` (epsilon 0.5, random ties, interruption) each of
    these changes on one side moves the distribution far beyond the test's tolerance (p-values
    below 1e-6 over the seeds tried, against alpha = 1e-4): exploration off, ties to the first
    action, interruption off. The Python sample without overrides is computed once per process.
    """
    en = distribution_sample(True, runs, 1, **(engine_overrides or {}))
    if python_overrides:
        py = distribution_sample(False, runs, 2, **python_overrides)
    else:
        py = _python_reference(runs)
    check_same_distribution(*merge_rare(en, py))
