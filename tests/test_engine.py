"""The compiled engine against the envs and the Python learners (OptionsWrapper +
OptionQLearning): world specs, exact equality on deterministic worlds, agreement in
distribution on stochastic ones, and each option mechanism on its own."""

from __future__ import annotations

from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from chain_env import ChainEnv
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit

from smile_sb3 import Option, OptionQLearning, OptionSet, OptionsWrapper, UnavailableOptionError
from smile_sb3.engine import (
    CompiledQLearning,
    EngineTask,
    OptionArrays,
    TabularWorld,
    WorldDescriptionError,
    learn_many,
)
from smile_sb3.engine.kernels import sample_steps, seed_state
from smile_sb3.envs import FourRoomEnv, PlayworldEnv

GAMMA = 0.95


# --- helpers ---------------------------------------------------------------------------------
def python_run(
    env: gym.Env[Any, Any],
    options: OptionSet | None,
    episodes: int,
    *,
    step_cap: int | None,
    max_option_steps: int | None = None,
    initial_q: float = 1.0,
    q0: np.ndarray | None = None,
    exploration_rate: float = 0.0,
    seed: int = 0,
    tie_break: str = "first",
    interrupt: bool = False,
    intra_option: bool = False,
    **kw: Any,
) -> OptionQLearning:
    inner = TimeLimit(env, step_cap) if step_cap else env
    wrapped = OptionsWrapper(inner, options, gamma=GAMMA, max_option_steps=max_option_steps)
    model = OptionQLearning(
        wrapped,
        exploration_rate=exploration_rate,
        initial_q=initial_q,
        gamma=GAMMA,
        seed=seed,
        tie_break=tie_break,
        interrupt=interrupt,
        intra_option=intra_option,
        **kw,
    )
    if q0 is not None:
        model.q_table = q0
    model.learn(2**62, max_episodes=episodes, log_interval=0)
    return model


def engine_run(
    world: TabularWorld,
    options: OptionSet | None,
    episodes: int,
    *,
    step_cap: int | None,
    max_option_steps: int | None = None,
    initial_q: float = 1.0,
    q0: np.ndarray | None = None,
    exploration_rate: float = 0.0,
    seed: int = 0,
    tie_break: str = "first",
    interrupt: bool = False,
    intra_option: bool = False,
    **kw: Any,
) -> CompiledQLearning:
    model = CompiledQLearning(
        world,
        options,
        exploration_rate=exploration_rate,
        initial_q=initial_q,
        gamma=GAMMA,
        seed=seed,
        step_cap=step_cap,
        max_option_steps=max_option_steps,
        tie_break=tie_break,
        interrupt=interrupt,
        intra_option=intra_option,
        **kw,
    )
    if q0 is not None:
        model.q_table = q0
    return model.learn(episodes)


def assert_same(py: OptionQLearning, en: CompiledQLearning) -> None:
    np.testing.assert_array_equal(np.asarray(py.episode_lengths), en.episode_lengths)
    np.testing.assert_array_equal(np.asarray(py.episode_decisions), en.episode_decisions)
    np.testing.assert_array_equal(py.q_table, en.q_table)  # exact, not approximate


def shortest_paths(P: np.ndarray, goal: int) -> tuple[np.ndarray, np.ndarray]:
    """Distances to ``goal`` and a shortest-path action per state, in a deterministic P."""
    n, n_act, _ = P.shape
    succ = P.argmax(axis=2)
    dist = np.full(n, 10**9)
    dist[goal] = 0
    queue = deque([goal])
    while queue:
        t = queue.popleft()
        for s in np.flatnonzero((succ == t).any(axis=1)):
            if dist[s] > dist[t] + 1:
                dist[s] = dist[t] + 1
                queue.append(s)
    policy = np.array([int(np.argmin(dist[succ[s]])) for s in range(n)], dtype=np.int64)
    return dist, policy


def four_room_options() -> OptionSet:
    """Three options on the 10x10 Four-Room: option 1 calls option 0, option 2 calls option 1;
    limited initiation sets; option 2 has extra termination states."""
    env = FourRoomEnv("10x10", failure_prob=0.0)
    P = env.transition_matrix()
    subgoals = (20, 45, 60)
    opts = OptionSet(4, env.n_states)
    d0, p0 = shortest_paths(P, subgoals[0])
    opts.add(Option(p0, subgoals[0], d0 <= 6, n_actions=4))
    d1, p1 = shortest_paths(P, subgoals[1])
    p1[(d0 <= 6) & (d1 > d1[subgoals[0]])] = 4  # call option 0 on the way
    opts.add(Option(p1, subgoals[1], d1 <= 12, n_actions=5))
    d2, p2 = shortest_paths(P, subgoals[2])
    p2[(d1 <= 12) & (d2 > d2[subgoals[1]])] = 5  # call option 1 on the way
    opts.add(Option(p2, subgoals[2], d2 <= 15, n_actions=6, termination=d2 == 3))
    return opts


# --- 1. the world spec -----------------------------------------------------------------------
def _empirical(samples: np.ndarray, n: int) -> np.ndarray:
    return np.bincount(samples, minlength=n) / samples.size


def _assert_close_to(p_hat: np.ndarray, p: np.ndarray, n: int) -> None:
    """Every probability within 5 standard errors (and no mass outside the support)."""
    assert p_hat[p == 0].sum() == 0
    se = np.sqrt(p * (1 - p) / n)
    assert np.all(np.abs(p_hat - p) <= 5 * se + 1e-12), (p_hat[p > 0], p[p > 0])


@pytest.mark.parametrize("state,action", [(0, 0), (25, 1), (40, 3), (62, 2), (103, 0)])
def test_four_room_world_matches_the_env(state: int, action: int) -> None:
    env = FourRoomEnv(goal=103)
    world = TabularWorld.from_env(env)
    n = 3000
    env_next = np.empty(n, dtype=np.int64)
    eng_next = np.empty(n, dtype=np.int64)
    for seed in range(n):  # the same seeds for both
        env.reset(seed=seed, options={"start": state})
        s2, r, term, trunc, _ = env.step(action)
        env_next[seed] = int(s2)
        k = world.successors(state, action)
        assert int(s2) in k
        assert r == world.reward[world.indptr[state * 4 + action] + list(k).index(int(s2))]
        assert term == bool(world.terminal[int(s2)]) and not trunc
        eng_next[seed] = sample_steps(
            world.indptr, world.next_state, world.cum, 4, state, action, 1, seed_state(seed)
        )[0]
    p = np.zeros(world.n_states)
    for s2, prob in world.successors(state, action).items():
        p[s2] = prob
    np.testing.assert_allclose(p, env.transition_matrix()[state, action], atol=1e-12)
    _assert_close_to(_empirical(env_next, world.n_states), p, n)
    _assert_close_to(_empirical(eng_next, world.n_states), p, n)
    assert world.start.tolist() == [1.0] + [0.0] * 103


def test_playworld_world_matches_the_env() -> None:
    env = PlayworldEnv(task=2)
    world = TabularWorld.from_env(env)
    nvec = env.true_state_nvec
    assert world.n_states == env.n_true_states and world.n_observations == 2640
    states = [
        [0, 2, 3, 0, 0, 0],  # in the dark, facing the light panel: fails w.p. 0.2
        [4, 0, 1, 1, 0, 0],  # light on, facing the door panel: opens the door
        [10, 3, 2, 1, 1, 0],  # above the charger: charges
        [6, 1, 2, 1, 1, 1],  # charged, below the task-2 corner (6, 0) facing south
        [6, 1, 0, 1, 1, 1],  # charged, facing north: completes task 2
    ]
    n = 2000
    for st in states:
        sid = int(np.ravel_multi_index(st, nvec))
        for a in range(3):
            env_next = np.empty(n, dtype=np.int64)
            for seed in range(n):
                env.reset(seed=seed, options={"state": st})
                obs, r, term, _, _ = env.step(a)
                nxt = int(np.ravel_multi_index(env.state, nvec))
                env_next[seed] = nxt
                assert r == float(world.terminal[nxt]) and term == bool(world.terminal[nxt])
                assert world.observation_ids[nxt] == int(
                    np.ravel_multi_index(obs, env.observation_space.nvec)
                )
            eng = sample_steps(
                world.indptr, world.next_state, world.cum, 3, sid, a, n, seed_state(1)
            )
            p = np.zeros(world.n_states)
            for s2, prob in world.successors(sid, a).items():
                p[s2] = prob
            _assert_close_to(_empirical(env_next, world.n_states), p, n)
            _assert_close_to(_empirical(eng, world.n_states), p, n)
    # the start distribution: reset's draws
    starts = np.empty(4000, dtype=np.int64)
    for seed in range(starts.size):
        env.reset(seed=seed)
        starts[seed] = np.ravel_multi_index(env.state, nvec)
    _assert_close_to(_empirical(starts, world.n_states), world.start, 4000)


class _NoModel(gym.Env[np.int64, np.int64]):
    observation_space = spaces.Discrete(2)
    action_space = spaces.Discrete(2)


class _OnlyP(_NoModel):
    def transition_matrix(self) -> np.ndarray:
        return np.ones((2, 2, 2)) / 2


class _NoTerminal(_OnlyP):
    def tabular_description(self) -> dict[str, Any]:
        return {"reward": np.zeros(2), "start": 0}


class _DescribedChain(ChainEnv):
    """The tests' ChainEnv, describing itself for the engine as a user's env would."""

    def transition_matrix(self) -> np.ndarray:
        P = np.zeros((self.n, 2, self.n))
        for s in range(self.n):
            P[s, 0, max(0, s - 1)] = 1.0
            P[s, 1, min(self.n - 1, s + 1)] = 1.0
        return P

    def tabular_description(self) -> dict[str, Any]:
        return {
            "reward": np.asarray(self.rewards, dtype=float),
            "terminal": [] if self.terminal is None else [self.terminal],
            "start": 0,
        }


def test_a_user_env_without_a_description_gets_an_error_naming_what_is_missing() -> None:
    with pytest.raises(WorldDescriptionError, match=r"lacks transition_matrix\(\) and tab"):
        TabularWorld.from_env(_NoModel())
    with pytest.raises(WorldDescriptionError, match=r"_OnlyP .*lacks tabular_description\(\)"):
        TabularWorld.from_env(_OnlyP())
    with pytest.raises(WorldDescriptionError, match=r"lacks \['terminal'\]"):
        TabularWorld.from_env(_NoTerminal())
    with pytest.raises(ValueError, match="row-stochastic"):
        TabularWorld(np.zeros((2, 1, 2)), [0.0, 0.0], [], 0)
    with pytest.raises(ValueError, match="reward must have shape"):
        TabularWorld(np.ones((2, 1, 2)) / 2, [0.0], [], 0)
    with pytest.raises(ValueError, match="start must be a state id"):
        TabularWorld(np.ones((2, 1, 2)) / 2, [0.0, 1.0], [], 5)


def test_a_user_env_that_describes_itself_runs_exactly_as_the_python_path() -> None:
    rewards = [0.0, 0.0, 0.01, 0.0, 0.0, 1.0]
    env = _DescribedChain(6, rewards, terminal=5)
    world = TabularWorld.from_env(TimeLimit(env, 50))  # wrappers are ignored
    py = python_run(_DescribedChain(6, rewards, terminal=5), None, 8, step_cap=40)
    en = engine_run(world, None, 8, step_cap=40)
    assert_same(py, en)
    assert en.episode_terminated.any() and en.q_table.min() < 1.0


def test_reward_per_transition_and_sparse_P() -> None:
    import scipy.sparse as sp

    P = np.zeros((2, 2, 2))
    P[:, 0, 0] = P[:, 1, 1] = 1.0
    R = np.zeros((2, 2, 2))
    R[0, 1, 1] = 5.0  # only the move 0 -> 1 pays
    w = TabularWorld(sp.csr_array(P.reshape(4, 2)), R, [], 0)
    assert w.successors(0, 1) == {1: 1.0}
    assert w.reward.tolist() == [0.0, 5.0, 0.0, 0.0]


# --- 2. deterministic worlds: the engine equals the Python path exactly ----------------------
MECHANISMS: list[dict[str, bool]] = [
    {"interrupt": False, "intra_option": False},
    {"interrupt": True, "intra_option": False},
    {"interrupt": False, "intra_option": True},
    {"interrupt": True, "intra_option": True},
]


@pytest.mark.parametrize("goal", [30, 55])
@pytest.mark.parametrize("max_option_steps", [None, 5])
@pytest.mark.parametrize(
    "with_options,flags",
    [(False, MECHANISMS[0])] + [(True, m) for m in MECHANISMS],
    ids=["primitives", "smdp", "interrupt", "intra", "interrupt+intra"],
)
def test_deterministic_four_room_engine_equals_python(
    goal: int, max_option_steps: int | None, with_options: bool, flags: dict[str, bool]
) -> None:
    opts = four_room_options() if with_options else None
    world = TabularWorld.from_env(FourRoomEnv("10x10", failure_prob=0.0, goal=goal))
    kw: dict[str, Any] = {"step_cap": 300, "max_option_steps": max_option_steps, **flags}
    py = python_run(FourRoomEnv("10x10", failure_prob=0.0, goal=goal), opts, 25, **kw)
    en = engine_run(world, opts, 25, **kw)
    assert_same(py, en)
    if with_options:  # options were used: fewer decisions than primitive steps
        assert en.num_timesteps < en.num_primitive_steps


class _FixedStart(gym.Wrapper[Any, Any, Any, Any]):
    def __init__(self, env: PlayworldEnv, state: list[int]) -> None:
        super().__init__(env)
        self.state = state

    def reset(self, **kwargs: Any) -> Any:
        return self.env.reset(seed=kwargs.get("seed"), options={"state": self.state})


def test_deterministic_playworld_engine_equals_python_through_the_observations() -> None:
    # room 3x3, no failures in the dark: deterministic; the door is hidden in the dark
    start = [0, 0, 2, 0, 0, 0]
    env = PlayworldEnv(task=1, room_size=(3, 3), dark_failure_prob=0.0)
    full = TabularWorld.from_env(env)
    sid = int(np.ravel_multi_index(start, env.true_state_nvec))
    world = TabularWorld(
        full.csr(),
        env.tabular_description()["reward"],
        full.terminal,
        sid,
        full.observation_ids,
        full.n_observations,
    )
    py = python_run(_FixedStart(env, start), None, 4, step_cap=2000)
    en = engine_run(world, None, 4, step_cap=2000)
    assert_same(py, en)
    assert en.episode_terminated.all()  # it switched the light on, opened the door, charged


# --- 3. the option mechanisms, one at a time, against the wrapper ----------------------------
def _chain_options(n: int = 8) -> OptionSet:
    """Option 0: right until state 3 (starts in 0..2); option 1: right until 6, calling
    option 0 where it can start."""
    opts = OptionSet(2, n)
    opts.add(Option(np.ones(n, dtype=np.int64), 3, np.arange(n) < 3, n_actions=2))
    p1 = np.where(np.arange(n) < 3, 2, 1)
    opts.add(Option(p1, 6, np.arange(n) < 6, n_actions=3))
    return opts


def _forced(n_states: int, n_actions: int, action: int, state: int = 0) -> np.ndarray:
    """A Q table (1 everywhere) whose greedy choice in ``state`` is ``action``."""
    q = np.ones((n_states, n_actions))
    q[state, action] = 2.0
    return q


def _wrapper_step(env: gym.Env[Any, Any], options: OptionSet, action: int, **kw: Any) -> Any:
    w = OptionsWrapper(env, options, gamma=GAMMA, **kw)
    w.reset(seed=0)
    return w.step(action)


def test_nested_options_run_as_one_decision_like_the_wrapper() -> None:
    opts = _chain_options()
    _, r, term, _, info = _wrapper_step(ChainEnv(8, [0.0] * 8), opts, 3)
    assert info["option_steps"] == 6  # option 1 from 0: option 0 to 3, then 3 steps to 6
    q0 = _forced(8, 4, 3)
    q0[6, 1] = 2.0  # then "right" from 6 to the goal 7
    rewards = [0.0] * 7 + [1.0]
    world = TabularWorld.from_env(_DescribedChain(8, rewards, terminal=7))
    py = python_run(_DescribedChain(8, rewards, terminal=7), opts, 3, step_cap=100, q0=q0)
    en = engine_run(world, opts, 3, step_cap=100, q0=q0)
    assert_same(py, en)
    # the first decision took option 1 for 6 steps: one decision, then one step right to 7
    assert en.episode_lengths[0] == 7 and en.episode_decisions[0] == 2
    one = engine_run(world, opts, 1, step_cap=100, q0=q0).q_table
    assert one[0, 3] == pytest.approx(2 + 0.6 * (GAMMA**6 * 2 - 2))  # k = 6 in Eq. 3


def test_an_episode_that_ends_inside_an_option_stops_everything() -> None:
    opts = _chain_options()
    rewards = [0.0, 0.0, 1.0] + [0.0] * 5
    _, r, term, _, info = _wrapper_step(ChainEnv(8, rewards, terminal=2), opts, 3)
    assert term and info["option_steps"] == 2 and r == GAMMA  # inside option 0, inside option 1
    q0 = _forced(8, 4, 3)
    world = TabularWorld.from_env(_DescribedChain(8, rewards, terminal=2))
    py = python_run(_DescribedChain(8, rewards, terminal=2), opts, 3, step_cap=50, q0=q0)
    en = engine_run(world, opts, 3, step_cap=50, q0=q0)
    assert_same(py, en)
    assert en.episode_lengths[0] == 2 and en.episode_decisions[0] == 1
    # the terminal update does not bootstrap: Q(0, option 1) = 2 + 0.6 (gamma * 1 - 2)
    one = engine_run(world, opts, 1, step_cap=50, q0=q0).q_table
    assert one[0, 3] == pytest.approx(2 + 0.6 * (GAMMA - 2))
    # truncation inside an option also stops it (the step cap of 4 cuts option 1's 6 steps)
    en = engine_run(world.with_task([0.0] * 8, []), opts, 1, step_cap=4, q0=q0)
    assert en.episode_lengths.tolist() == [4] and en.episode_decisions.tolist() == [1]


def test_max_option_steps_cuts_an_option_like_the_wrapper() -> None:
    opts = OptionSet(2, 6)
    opts.add(Option(np.zeros(6, dtype=np.int64), 5, n_actions=2))  # "left" never reaches 5
    _, _, _, _, info = _wrapper_step(ChainEnv(6, [0.0] * 6), opts, 2, max_option_steps=4)
    assert info["option_steps"] == 4 and info["option_interrupted"]
    rewards = [0.0] * 5 + [1.0]
    q0 = _forced(6, 3, 2)
    world = TabularWorld.from_env(_DescribedChain(6, rewards, terminal=5))
    kw = {"step_cap": 60, "max_option_steps": 4, "q0": q0}
    py = python_run(_DescribedChain(6, rewards, terminal=5), opts, 3, **kw)
    en = engine_run(world, opts, 3, **kw)
    assert_same(py, en)
    assert en.episode_lengths[0] > 4  # the cut option was one decision of several
    # one decision, cut after 4 steps (the step cap of 4 truncates there too, which
    # bootstraps): Q(0, option) = 2 + 0.6 (gamma^4 max Q(0, .) - 2), max Q(0, .) = 2
    one = {**kw, "step_cap": 4}
    expected = 2 + 0.6 * (GAMMA**4 * 2.0 - 2)
    py1 = python_run(_DescribedChain(6, rewards, terminal=5), opts, 1, **one)
    en1 = engine_run(world, opts, 1, **one)
    assert en1.episode_decisions.tolist() == [1] and en1.episode_lengths.tolist() == [4]
    assert en1.q_table[0, 2] == pytest.approx(expected, abs=1e-12)
    assert py1.q_table[0, 2] == pytest.approx(expected, abs=1e-12)


def test_options_are_unavailable_outside_their_initiation_sets() -> None:
    opts = OptionSet(2, 6)
    init = np.array([False, True, True, False, False, False])
    opts.add(Option(np.ones(6, dtype=np.int64), 4, init, n_actions=2))
    q0 = np.ones((6, 3))
    q0[:, 2] = 50.0  # the option looks best everywhere, but may start only in states 1 and 2
    rewards = [0.0] * 5 + [1.0]
    world = TabularWorld.from_env(_DescribedChain(6, rewards, terminal=5))
    py = python_run(_DescribedChain(6, rewards, terminal=5), opts, 4, step_cap=60, q0=q0)
    en = engine_run(world, opts, 4, step_cap=60, q0=q0)
    assert_same(py, en)
    q = en.q_table
    assert np.all(q[[0, 3, 4, 5], 2] == 50.0)  # never started (nor updated) outside I
    assert q[1, 2] != 50.0  # started in state 1 (reached from 0 by a primitive)
    # an option whose policy calls an option outside its initiation set: both refuse
    bad = OptionSet(2, 6)
    bad.add(Option(np.ones(6, dtype=np.int64), 4, init, n_actions=2))
    bad.add(Option(np.full(6, 2, dtype=np.int64), 5, n_actions=3))  # calls option 0 in state 0
    with pytest.raises(UnavailableOptionError):
        _wrapper_step(ChainEnv(6), bad, 3)
    with pytest.raises(UnavailableOptionError, match="option 1 called option 0 in state 0"):
        engine_run(world, bad, 1, step_cap=10, q0=_forced(6, 4, 3))


def test_interruption_is_not_asked_where_the_top_option_terminates() -> None:
    # option 1 (subgoal 2, starts in 0 and 1) calls option 0 (right until 5): passing 2, option
    # 1 terminates there but option 0 runs on (call-and-return), and the interruption rule is
    # not asked there; in 3, outside option 1's initiation set, it interrupts: 3 steps
    opts = OptionSet(2, 8)
    opts.add(Option(np.ones(8, dtype=np.int64), 5, n_actions=2))
    p1 = np.array([2, 2, 1, 1, 1, 1, 1, 1])
    opts.add(Option(p1, 2, np.arange(8) < 2, n_actions=3))
    rewards = [0.0] * 7 + [1.0]
    world = TabularWorld.from_env(_DescribedChain(8, rewards, terminal=7))
    q0 = _forced(8, 4, 3)
    one = engine_run(world, opts, 1, step_cap=4, q0=q0, interrupt=True).q_table
    assert one[0, 3] == pytest.approx(2 + 0.6 * (GAMMA**3 - 2))  # k = 3
    plain = engine_run(world, opts, 1, step_cap=100, q0=q0).q_table
    # without interruption option 1 goes on after 5, right to the goal 7: R = gamma^6, terminal
    assert plain[0, 3] == pytest.approx(2 + 0.6 * (GAMMA**6 - 2))
    for flags in MECHANISMS:
        py = python_run(
            _DescribedChain(8, rewards, terminal=7), opts, 3, step_cap=100, q0=q0, **flags
        )
        en = engine_run(world, opts, 3, step_cap=100, q0=q0, **flags)
        assert_same(py, en)


# --- 4. stochastic worlds: the same distribution of results ----------------------------------
class _OwnEnvSeed(gym.Wrapper[Any, Any, Any, Any]):
    """Seeds the env with ``SeedSequence([seed, 1])`` when asked for ``seed``.

    ``OptionQLearning(seed=s)`` seeds its own generator and the env with the same ``s``: two
    identical PCG64 streams, whose coincident draws bias its results by a few percent (the
    exploration draw of a decision and the failure draw of a step are the same number). The
    engine's random numbers are independent of the world's, so the reference run here gives
    the env a stream of its own."""

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
        if seed is not None:
            seed = int(np.random.SeedSequence([seed, 1]).generate_state(1)[0])
        return self.env.reset(seed=seed, options=options)


def _per_goal_means(
    goals: list[int],
    opts: OptionSet | None,
    engine: bool,
    seeds: int,
    tie_break: str,
    flags: dict[str, bool],
) -> Any:
    out = np.zeros(len(goals))
    for gi, g in enumerate(goals):
        tot = 0
        for seed in range(seeds):
            if engine:
                world = TabularWorld.from_env(FourRoomEnv("10x10", goal=g))
                m: Any = engine_run(
                    world,
                    opts,
                    4,
                    step_cap=250,
                    max_option_steps=50,
                    initial_q=0.0,
                    exploration_rate=0.2,
                    seed=1000 + seed,
                    tie_break=tie_break,
                    **flags,
                )
            else:
                m = python_run(
                    _OwnEnvSeed(FourRoomEnv("10x10", goal=g)),
                    opts,
                    4,
                    step_cap=250,
                    max_option_steps=50,
                    initial_q=0.0,
                    exploration_rate=0.2,
                    seed=seed,
                    tie_break=tie_break,
                    **flags,
                )
            tot += m.num_primitive_steps
        out[gi] = tot / seeds
    return out


STOCHASTIC_CASES = [(False, "random", MECHANISMS[0])]
STOCHASTIC_CASES += [(True, "random", m) for m in MECHANISMS]
STOCHASTIC_CASES += [(True, "primitives", MECHANISMS[0]), (True, "primitives", MECHANISMS[3])]


@pytest.mark.slow
@pytest.mark.parametrize("with_options,tie_break,flags", STOCHASTIC_CASES)
def test_stochastic_four_room_engine_agrees_with_python_in_distribution(
    with_options: bool, tie_break: str, flags: dict[str, bool]
) -> None:
    opts = four_room_options() if with_options else None
    rng = np.random.default_rng(5)
    goals = rng.choice(np.arange(1, 84), size=50, replace=False).tolist()
    en = _per_goal_means(goals, opts, True, 2, tie_break, flags)
    py = _per_goal_means(goals, opts, False, 2, tie_break, flags)
    # paired over the 50 goals (each the mean of 2 seeds): the mean difference lies within
    # 3.5 standard errors of 0 (a two-sided test at about 0.05%)
    d = en - py
    se = d.std(ddof=1) / np.sqrt(d.size)
    assert abs(d.mean()) <= 3.5 * se, (en.mean(), py.mean(), se)
    # and the per-goal means go together (goal difficulty is the same for both)
    assert np.corrcoef(en, py)[0, 1] > 0.3


# --- 5. sweeps, options as arrays, arguments -------------------------------------------------
def test_learn_many_is_identical_for_any_jobs() -> None:
    opts = four_room_options()
    tasks = [
        EngineTask(
            TabularWorld.from_env(FourRoomEnv("10x10", goal=g)),
            opts if g % 2 else None,
            seed=g,
            episodes=5,
            kwargs={"step_cap": 200},
        )
        for g in (5, 17, 40, 61)
    ]
    one = learn_many(tasks, jobs=1)
    two = learn_many(tasks, jobs=2)
    for a, b in zip(one, two):
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
    assert len({int(r["lengths"].sum()) for r in one}) > 1  # not all the same task


def test_option_arrays_mirror_the_options() -> None:
    opts = four_room_options()
    oa = OptionArrays(opts, n_states=opts.n_states)
    for j, o in enumerate(opts):
        for s in range(opts.n_states):
            assert oa.initiation[j, s] == o.can_start(s)
            assert oa.termination[j, s] == o.terminates(s)
            assert oa.policy[j, s] == o.act(s)
    # resolved: option 2 in a state where it calls option 1, which calls option 0
    s = next(
        s
        for s in range(opts.n_states)
        if oa.policy[2, s] == 5
        and oa.initiation[1, s]
        and oa.policy[1, s] == 4
        and oa.initiation[0, s]
    )
    assert oa.resolved[2, s] == oa.policy[0, s] < 4
    wrapper = OptionsWrapper(FourRoomEnv("10x10"), opts, gamma=GAMMA)
    np.testing.assert_array_equal(oa.availability, wrapper.mask_table())


def test_custom_option_kinds_are_refused_and_network_options_tabulated() -> None:
    class Moody(Option):
        def act(self, state: int, obs: Any = None) -> int:
            return 0

    opts = OptionSet(2, 3, options=[Moody(np.array([1, 1, 0]), subgoal=2, n_actions=2)])
    with pytest.raises(TypeError, match="Moody.*Python path"):
        OptionArrays(opts, n_states=3)
    from smile_sb3.skills import NetworkOption
    from smile_sb3.smdp_dqn import SMDPDQN
    from smile_sb3.spaces import StateIndexer

    env = gym.make("FrozenLake-v1")
    model = SMDPDQN("MlpPolicy", env, seed=0, device="cpu")
    net = NetworkOption(model.policy, subgoal=15)
    ix = StateIndexer(env.observation_space)
    oa = OptionArrays(OptionSet(4, 16, options=[net]), 16, observation=ix.observation)
    assert oa.policy[0].tolist() == [net.act(s, ix.observation(s)) for s in range(16)]
    with pytest.raises(ValueError, match="observation="):
        OptionArrays(OptionSet(4, 16, options=[net]), 16)


def test_bad_arguments_name_the_argument() -> None:
    world = TabularWorld.from_env(FourRoomEnv(goal=3))
    with pytest.raises(ValueError, match="tie_break must be one of"):
        CompiledQLearning(world, tie_break="last")
    with pytest.raises(ValueError, match="seed must be an int >= 0"):
        CompiledQLearning(world, seed=-1)
    with pytest.raises(ValueError, match="step_cap must be"):
        CompiledQLearning(world, step_cap=0)
    with pytest.raises(ValueError, match="learning_rate must lie"):
        CompiledQLearning(world, learning_rate=0.0)
    with pytest.raises(ValueError, match="episodes must be an int >= 1"):
        CompiledQLearning(world).learn(0)
    with pytest.raises(ValueError, match="made for 2 primitive actions, the world has 4"):
        CompiledQLearning(world, _chain_options())
    with pytest.raises(TypeError, match="world must be a TabularWorld"):
        CompiledQLearning(FourRoomEnv())  # type: ignore[arg-type]


def test_task_switching_keeps_q_and_counts() -> None:
    env = PlayworldEnv(task=1)
    world = TabularWorld.from_env(env)
    model = CompiledQLearning(world, seed=3, step_cap=3000, initial_q=1.0).learn(5)
    q = model.q_table
    env.set_task(3)
    model.set_world(world.with_env_task(env))
    model.learn(2)
    assert model.num_episodes == 7 and len(model.episode_lengths) == 7
    assert not np.array_equal(model.q_table, q)


# --- 6. the experiments' engine choice -------------------------------------------------------
def test_experiments_fall_back_to_the_python_path_and_say_why(capsys) -> None:
    from smile_sb3.experiments.protocol import choose_engine
    from smile_sb3.experiments.settings import check_engine

    def world() -> TabularWorld:
        return TabularWorld.from_env(FourRoomEnv("10x10", goal=3))

    assert choose_engine("compiled", world, [None, four_room_options()])["used"] == "compiled"
    assert choose_engine("python", world, [None])["used"] == "python"
    assert capsys.readouterr().err == ""
    undescribed = choose_engine("compiled", lambda: TabularWorld.from_env(_NoModel()), [None])
    assert undescribed["used"] == "python" and "transition_matrix()" in undescribed["reason"]
    assert "falling back to the Python path" in capsys.readouterr().err

    class Moody(Option):
        def act(self, state: int, obs: Any = None) -> int:
            return 0

    moody = OptionSet(4, 84, options=[Moody(np.zeros(84, dtype=np.int64), 5, n_actions=4)])
    odd = choose_engine("compiled", world, [moody], label="four-room")
    assert odd["used"] == "python" and "Moody" in odd["reason"]
    assert capsys.readouterr().err.startswith("four-room: the compiled engine cannot run")
    with pytest.raises(ValueError, match="engine must be one of compiled, python"):
        check_engine("numba")


@pytest.mark.filterwarnings("ignore:SMILe. the interest function is flat")
def test_four_room_experiment_runs_on_either_engine(tmp_path: Any) -> None:
    from smile_sb3.experiments.four_room import FourRoomConfig, run

    base = dict(
        goals=4, seeds=1, episodes=3, density_runs=1, babbling_episodes=3,
        acquisition_episodes=10, diffusion=False, figures=False, progress=False, step_cap=400,
    )  # fmt: skip
    res = {
        e: run(FourRoomConfig(**base, engine=e, out=str(tmp_path / e)))  # type: ignore[arg-type]
        for e in ("compiled", "python")
    }
    assert res["compiled"]["engines"]["tasks"]["used"] == "compiled"
    assert res["python"]["engines"]["tasks"] == {
        "requested": "python",
        "used": "python",
        "reason": None,
    }
    # --engine covers development too: each phase ran where the engine says
    for e in ("compiled", "python"):
        assert res[e]["engines"]["development"] == {
            "requested": e,
            "used": e,
            "phases": {"acquisition": e, "babbling": e},
            "reason": None,
        }
    for r in res.values():
        for m in ("q_learning", "random", "smile"):
            assert np.asarray(r["totals"][m]).shape == (1, 4)
            assert len(r["curves"][m]["mean"]) == 3
