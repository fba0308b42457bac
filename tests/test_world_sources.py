"""Worlds from the envs users have: toy-text ``P`` (FrozenLake, Taxi, CliffWalking, a user env)
and enumeration (:func:`smile_sb3.engine.tabulate`: deepcopy, or the ``get_state`` /
``set_state`` hook; MiniGrid through a tiny wrapper), each checked against stepping the env.

Stochastic checks are chi-square goodness-of-fit tests at a stated false-alarm rate: each test
function keeps its total false-alarm probability at or below 1e-3 (Bonferroni over its tests);
the seeds are fixed, so a run is reproducible.
"""

from __future__ import annotations

import copy
import importlib.util
from collections import Counter
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit
from scipy import stats

from smile_sb3.engine import (
    EngineEnv,
    StateHook,
    TabularWorld,
    TabulationError,
    WorldDescriptionError,
    tabulate,
)
from smile_sb3.envs import FourRoomEnv, PlayworldEnv
from smile_sb3.spaces import StateIndexer

ALPHA = 1e-3  # total false-alarm rate of each test function


# --- helpers ---------------------------------------------------------------------------------
def outcomes(world: TabularWorld, s: int, a: int) -> dict[tuple[int, float, bool], float]:
    """``{(next, reward, terminated): probability}`` of ``(s, a)`` in the world."""
    out: dict[tuple[int, float, bool], float] = {}
    for p, s2, r, t in world.transitions(s, a):
        out[(s2, r, t)] = out.get((s2, r, t), 0.0) + p
    return out


def p_value(counts: Counter[Any], probs: dict[Any, float]) -> float:
    """Chi-square goodness of fit of observed ``counts`` to ``probs``; 0 for an impossible
    outcome."""
    if set(counts) - set(probs):
        return 0.0
    keys = sorted(probs)
    obs = np.array([counts.get(k, 0) for k in keys], dtype=float)
    if len(keys) == 1:
        return 1.0
    exp = np.array([probs[k] for k in keys]) * obs.sum()
    return float(stats.chisquare(obs, exp).pvalue)


def walk_against_world(env: gym.Env[Any, Any], world: TabularWorld, state_of: Any, steps: int,
                       seed: int) -> Counter[tuple[int, int, int, float, bool]]:
    """Random episodes of ``env`` itself; every step ``(s, a, s', r, terminated)`` (states by
    ``state_of(env)``) with the world's successors checked to allow it."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    s = state_of(env)
    seen: Counter[tuple[int, int, int, float, bool]] = Counter()
    for _ in range(steps):
        a = int(rng.integers(env.action_space.n))  # type: ignore[attr-defined]
        _, r, term, trunc, _ = env.step(a)
        s2 = state_of(env)
        key = (s2, float(r), bool(term))
        assert key in outcomes(world, s, a), f"the env made {s} -{a}-> {key}, not in the world"
        seen[(s, a, *key)] += 1
        s = s2
        if term or trunc:
            env.reset()
            s = state_of(env)
    return seen


def toy_state(env: gym.Env[Any, Any]) -> int:
    return int(env.unwrapped.s)  # type: ignore[attr-defined]


# --- toy-text P ------------------------------------------------------------------------------
TOY = [
    ("FrozenLake-v1", {"is_slippery": False}),
    ("FrozenLake-v1", {"map_name": "8x8", "is_slippery": False}),
    ("Taxi-v4", {}),
    ("CliffWalking-v1", {}),
]
TOY_STOCHASTIC = [
    ("FrozenLake-v1", {"map_name": "8x8"}),
    ("CliffWalking-v1", {"is_slippery": True}),
    ("Taxi-v4", {"is_rainy": True}),
]


@pytest.mark.parametrize(("env_id", "kw"), TOY + TOY_STOCHASTIC)
def test_a_toy_text_world_holds_p_exactly(env_id: str, kw: dict[str, Any]) -> None:
    env = gym.make(env_id, **kw)
    base: Any = env.unwrapped
    world = TabularWorld.from_env(env)
    assert world.source == "toy_text"
    assert (world.n_states, world.n_actions) == (len(base.P), env.action_space.n)  # type: ignore[attr-defined]
    np.testing.assert_array_equal(world.start, base.initial_state_distrib)
    for s in range(world.n_states):
        for a in range(world.n_actions):
            want: dict[tuple[int, float, bool], float] = {}
            for p, s2, r, t in base.P[s][a]:
                want[(int(s2), float(r), bool(t))] = want.get((int(s2), float(r), bool(t)), 0) + p
            got = outcomes(world, s, a)
            assert got.keys() == want.keys(), (s, a)
            assert all(abs(got[k] - want[k]) < 1e-12 for k in want), (s, a)


@pytest.mark.parametrize(("env_id", "kw"), TOY)
def test_a_deterministic_toy_text_world_is_what_the_env_does(
    env_id: str, kw: dict[str, Any]
) -> None:
    env = gym.make(env_id, **kw)
    world = TabularWorld.from_env(env)
    assert all(len(world.transitions(s, a)) == 1 for s in range(world.n_states)
               for a in range(world.n_actions))
    seen = walk_against_world(env, world, toy_state, 3000, seed=1)  # asserts every step
    assert len(seen) > 20
    # and from every state, every action: set the env there and step it
    base: Any = env.unwrapped
    env.reset(seed=0)
    for s in range(world.n_states):
        for a in range(world.n_actions):
            base.s = s
            _, r, term, _, _ = base.step(a)
            assert world.transitions(s, a) == [(1.0, int(base.s), float(r), bool(term))]


@pytest.mark.parametrize(("env_id", "kw"), TOY_STOCHASTIC)
def test_a_stochastic_toy_text_world_has_the_env_s_frequencies(
    env_id: str, kw: dict[str, Any]
) -> None:
    env = gym.make(env_id, **kw)
    base: Any = env.unwrapped
    world = TabularWorld.from_env(env)
    rng = np.random.default_rng(0)
    pairs = [(s, a) for s in range(world.n_states) for a in range(world.n_actions)
             if len(outcomes(world, s, a)) > 1]
    chosen = [pairs[i] for i in rng.choice(len(pairs), size=min(8, len(pairs)), replace=False)]
    env.reset(seed=3)
    for s, a in chosen:
        seen: Counter[tuple[int, float, bool]] = Counter()
        for _ in range(600):
            base.s = s
            _, r, term, _, _ = base.step(a)
            seen[(int(base.s), float(r), bool(term))] += 1
        assert p_value(seen, outcomes(world, s, a)) > ALPHA / len(chosen), (s, a, seen)


def test_taxi_starts_as_its_reset_does() -> None:
    env = gym.make("Taxi-v4")
    world = TabularWorld.from_env(env)
    assert int((world.start > 0).sum()) == 300  # passenger not at its destination, not aboard
    starts = Counter(int(env.reset(seed=i)[0]) for i in range(3000))
    assert p_value(starts, {s: float(world.start[s]) for s in np.flatnonzero(world.start)}) > ALPHA


def test_cliff_walking_keeps_two_transitions_into_the_start_apart() -> None:
    """Slippery, from the start going up: a bump into the west wall (-1) and a slip east off
    the cliff (-100) both land on the start; they must not merge into one mean reward."""
    world = TabularWorld.from_env(gym.make("CliffWalking-v1", is_slippery=True))
    start = int(np.flatnonzero(world.start)[0])
    assert start == 36
    into_start = sorted(r for p, s2, r, t in world.transitions(start, 0) if s2 == start)
    assert into_start == [-100.0, -1.0]
    assert world.successors(start, 0) == {start: pytest.approx(2 / 3), 24: pytest.approx(1 / 3)}
    assert (1 / 3, 47, -1.0, True) in world.transitions(35, 2)  # down into the goal: the end


def test_taxi_with_a_fickle_passenger_is_refused() -> None:
    with pytest.raises(ValueError, match="fickle_passenger"):
        TabularWorld.from_env(gym.make("Taxi-v4", fickle_passenger=True))


class ToyUser(gym.Env[int, int]):
    """A user env with the toy-text convention: a 3-state ring, action 1 moves on, state 2 pays."""

    observation_space = spaces.Discrete(3)
    action_space = spaces.Discrete(2)

    def __init__(self, with_start: bool = True, bad: bool = False) -> None:
        self.P = {
            s: {0: [(1.0, s, 0.0, False)], 1: [(0.5, (s + 1) % 3, float(s == 1), s == 1),
                                               (0.5, s, 0.0, False)]}
            for s in range(3)
        }
        if bad:
            self.P[1][0] = [(1.0, 2, 0.0)]  # type: ignore[list-item]
        if with_start:
            self.initial_state_distrib = np.array([1.0, 0.0, 0.0])

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.s = 0
        return 0, {}

    def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        i = int(self.np_random.choice(len(self.P[self.s][a]), p=[t[0] for t in self.P[self.s][a]]))
        _, self.s, r, t = self.P[self.s][a][i]
        return self.s, r, t, False, {}


def test_a_user_env_with_p_is_read_and_a_malformed_one_gets_a_clear_error() -> None:
    world = TabularWorld.from_env(ToyUser())
    assert world.transitions(1, 1) == [(0.5, 1, 0.0, False), (0.5, 2, 1.0, True)]
    assert world.terminal.tolist() == [False, False, True]
    with pytest.raises(ValueError, match="initial_state_distrib"):
        TabularWorld.from_env(ToyUser(with_start=False))
    with pytest.raises(ValueError, match=r"P\[1\]\[0\] holds .*\(prob, next_state, reward, term"):
        TabularWorld.from_env(ToyUser(bad=True))


def test_a_per_transition_terminal_array_is_accepted_and_checked() -> None:
    P = np.zeros((2, 1, 2))
    P[0, 0] = [0.5, 0.5]
    P[1, 0, 1] = 1.0
    T = np.zeros((2, 1, 2), dtype=bool)
    T[0, 0, 1] = True  # 0 -> 1 terminates, 1 -> 1 does not
    w = TabularWorld(P, [0.0, 1.0], T, 0)
    assert w.transitions(0, 0) == [(0.5, 0, 0.0, False), (0.5, 1, 1.0, True)]
    assert w.transitions(1, 0) == [(1.0, 1, 1.0, False)]
    with pytest.raises(ValueError, match="terminal"):
        TabularWorld(P, [0.0, 1.0], np.zeros((2, 2), dtype=bool), 0)


# --- enumeration -----------------------------------------------------------------------------
def test_tabulating_frozen_lake_gives_its_p_on_the_reachable_states() -> None:
    env = gym.make("FrozenLake-v1", is_slippery=False)
    table = tabulate(env)
    exact = TabularWorld.from_env(env)
    assert table.source == "tabulated" and table.step_cap == 100  # gym.make's TimeLimit
    obs = table.observation_ids
    holes_or_goal = set(np.flatnonzero(exact.terminal).tolist())
    for i in range(table.n_states):
        for a in range(table.n_actions):
            (p, j, r, t), = table.transitions(i, a)
            if int(obs[i]) in holes_or_goal:  # reached only by terminating steps: never left
                assert (j, r, t) == (i, 0.0, False)
                continue
            assert [(p, int(obs[j]), r, t)] == exact.transitions(int(obs[i]), a)


SMALL_ROOMS = """\
wwwwwww
w  w  w
w     w
w  w  w
wwwwwww"""


def test_tabulating_a_deterministic_four_room_matches_its_transition_matrix() -> None:
    env = FourRoomEnv(SMALL_ROOMS, failure_prob=0.0)
    table = tabulate(env, step_cap=None)
    exact = TabularWorld.from_env(env)
    assert table.n_states == exact.n_states and table.step_cap is None
    for i in range(table.n_states):
        for a in range(4):
            ((_, j, _, _),) = table.transitions(i, a)
            o = int(table.observation_ids[i])
            assert exact.successors(o, a) == {int(table.observation_ids[j]): 1.0}


@pytest.mark.parametrize("make", [lambda: gym.make("FrozenLake-v1"), lambda: FourRoomEnv()])
def test_a_stochastic_env_is_refused(make: Any) -> None:
    with pytest.raises(TabulationError, match="stochastic"):
        tabulate(make())


class Counter1D(gym.Env[int, int]):
    """A counter that climbs forever (observation: the count, capped for the space)."""

    observation_space = spaces.Discrete(10_000)
    action_space = spaces.Discrete(1)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.n = int(self.np_random.integers(2)) if self.random_start else 0
        return self.n, {}

    def __init__(self, random_start: bool = False) -> None:
        self.random_start = random_start

    def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        self.n += 1
        return self.n, 0.0, False, False, {"events": ["tick"] if self.n % 2 else []}


def test_an_unbounded_env_is_refused_at_max_states() -> None:
    with pytest.raises(TabulationError, match="more than max_states=50"):
        tabulate(Counter1D(), max_states=50)


def test_a_random_start_is_refused() -> None:
    with pytest.raises(TabulationError, match="start state depends on the reset seed"):
        tabulate(Counter1D(random_start=True), max_states=50)


def test_the_time_limit_is_probed_and_events_are_recorded() -> None:
    class Ring(Counter1D):
        def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
            self.n = (self.n + 1) % 4
            return self.n, 0.0, False, False, {"events": ["tick"] if self.n % 2 else []}

    world = tabulate(TimeLimit(Ring(), 37))
    assert world.n_states == 4 and world.step_cap == 37
    assert world.event_names == ("tick",)
    assert world.event_counts[0].tolist() == [1, 0, 1, 0]  # 0->1, 1->2, 2->3, 3->0
    assert tabulate(Ring()).step_cap is None
    assert tabulate(TimeLimit(Ring(), 37), step_cap=None).step_cap is None


class Dim(gym.Env[int, int]):
    """A hidden bit: the observation is the position only; action 1 flips the hidden bit,
    action 0 moves right where the bit is set. The hook makes the world's state (pos, bit)."""

    observation_space = spaces.Discrete(3)
    action_space = spaces.Discrete(2)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.pos, self.bit = 0, 0
        return 0, {}

    def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        if a == 1:
            self.bit ^= 1
        elif self.bit:
            self.pos = min(self.pos + 1, 2)
        return self.pos, float(self.pos == 2), self.pos == 2, False, {}

    def get_state(self) -> tuple[int, int]:
        return (self.pos, self.bit)

    def set_state(self, state: tuple[int, int]) -> None:
        self.pos, self.bit = state


def test_the_hook_path_keeps_hidden_state_apart_and_is_found_through_wrappers() -> None:
    assert isinstance(Dim(), StateHook)
    world = TabularWorld.from_env(TimeLimit(Dim(), 10))  # the hook: from_env tabulates
    assert world.source == "tabulated (Dim.get_state)"
    assert world.n_states == 5 and world.n_observations == 3  # (0,0) (0,1) (1,0) (1,1) (2,*)
    assert sorted(world.observation_ids.tolist()) == [0, 0, 1, 1, 2]
    assert world.step_cap is None  # the TimeLimit is outside the hooked layer: the learner's
    assert EngineEnv.of(TimeLimit(Dim(), 10)).step_cap == 10
    env = Dim()
    seen = walk_against_world(
        env, world, lambda e: _state_id(world, e), 500, seed=0
    )
    assert len(seen) >= 8


def _state_id(world: TabularWorld, env: Any) -> int:
    """The tabulated id of the env's hooked state (by replaying the BFS order)."""
    order = _hook_order(world)
    return order[env.get_state()]


def _hook_order(world: TabularWorld) -> dict[Any, int]:
    env = Dim()
    env.reset(seed=0)
    ids = {env.get_state(): 0}
    queue = [env.get_state()]
    while queue:
        st = queue.pop(0)
        for a in range(2):
            env.set_state(st)
            _, _, term, _, _ = env.step(a)
            k = env.get_state()
            if k not in ids:
                ids[k] = len(ids)
                if not term:
                    queue.append(k)
    assert len(ids) == world.n_states
    return ids


def test_a_hook_may_return_an_array() -> None:
    """An observation-like array state is keyed by its entries; set_state gets them back."""

    class ArrayHook(Dim):
        def get_state(self) -> Any:
            return np.array([self.pos, self.bit], dtype=np.int64)

        def set_state(self, state: Any) -> None:
            assert isinstance(state, tuple)
            self.pos, self.bit = (int(v) for v in state)

    a, t = tabulate(ArrayHook()), tabulate(Dim())
    assert a.n_states == t.n_states > 1
    assert (a.csr() != t.csr()).nnz == 0


def test_a_bad_hook_gets_a_clear_error() -> None:
    class Unhashable(Dim):
        def get_state(self) -> Any:
            return [self.pos, self.bit]

    class Blind(Dim):
        def get_state(self) -> Any:
            return self.bit  # forgets the position: one state, two observations

        def set_state(self, state: Any) -> None:
            self.bit = state

    class Noisy(Dim):
        def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
            if self.np_random.random() < 0.5:
                a = 1 - a
            return super().step(a)

    with pytest.raises(TypeError, match="hashable"):
        tabulate(Unhashable())
    with pytest.raises(TabulationError, match="same state with two observations"):
        tabulate(Blind())
    with pytest.raises(TabulationError, match=r"stochastic \(or its get_state\(\) / set_state"):
        tabulate(Noisy())


def test_an_env_that_offers_nothing_names_the_three_ways() -> None:
    class Plain(Counter1D):
        pass

    with pytest.raises(WorldDescriptionError, match=r"toy-text P.*get_state\(\)"):
        TabularWorld.from_env(Plain())


# --- MiniGrid through a tiny wrapper -----------------------------------------------------------
needs_minigrid = pytest.mark.skipif(
    importlib.util.find_spec("minigrid") is None, reason="minigrid is not installed"
)


class NavMiniGrid(gym.Wrapper[Any, Any, Any, Any]):
    """A MiniGrid env with one layout (reset with one seed), observation ``(x, y, direction)``,
    actions left / right / forward, optionally the goal removed (what issue 20's adapter will
    do): FourRooms by default, ``empty=True`` a 5 x 5 Empty room (goal kept)."""

    def __init__(self, layout_seed: int = 0, max_steps: int = 100, empty: bool = False) -> None:
        from minigrid.envs import EmptyEnv, FourRoomsEnv

        base: Any = (
            EmptyEnv(size=5, agent_start_pos=(1, 1), max_steps=max_steps)
            if empty
            else FourRoomsEnv(agent_pos=(1, 1), goal_pos=(17, 17), max_steps=max_steps)
        )
        super().__init__(base)
        self.observation_space = spaces.MultiDiscrete([base.width, base.height, 4])
        self.action_space = spaces.Discrete(3)
        self.layout_seed = layout_seed
        self.remove_goal = not empty

    def _obs(self) -> np.ndarray:
        u: Any = self.env.unwrapped
        return np.array([u.agent_pos[0], u.agent_pos[1], u.agent_dir], dtype=np.int64)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[Any, dict[str, Any]]:
        self.env.reset(seed=self.layout_seed)
        if self.remove_goal:
            self.env.unwrapped.grid.set(17, 17, None)  # type: ignore[attr-defined]
        return self._obs(), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        _, r, term, trunc, info = self.env.step(int(action))
        return self._obs(), float(r), term, trunc, info


class HookedNav(NavMiniGrid):
    """The same with the state hook: ``(x, y, direction)`` (the layout does not change)."""

    def get_state(self) -> tuple[int, int, int]:
        u: Any = self.env.unwrapped
        return (int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir))

    def set_state(self, state: tuple[int, int, int]) -> None:
        u: Any = self.env.unwrapped
        u.agent_pos = (state[0], state[1])
        u.agent_dir = state[2]
        u.step_count = 0  # as after a reset: MiniGrid's reward decays with it


def _obs_index(env: Any) -> int:
    return StateIndexer(env.observation_space).index(env._obs())


@needs_minigrid
def test_minigrid_tabulates_the_same_by_deepcopy_and_by_hook() -> None:
    by_hook = tabulate(HookedNav(empty=True))
    by_copy = tabulate(NavMiniGrid(empty=True))
    assert by_hook.step_cap == by_copy.step_cap == 100  # MiniGrid's own max_steps, probed
    # 8 free cells x 4 directions, and the goal cell entered facing east or south (the end)
    assert by_hook.n_states == by_copy.n_states == 8 * 4 + 2
    assert by_copy.terminal.sum() == by_hook.terminal.sum() == 2
    hook_of = {int(o): i for i, o in enumerate(by_hook.observation_ids)}
    for i in range(by_copy.n_states):
        for a in range(3):
            ((_, j, r, t),) = by_copy.transitions(i, a)
            ((_, k, r2, t2),) = by_hook.transitions(hook_of[int(by_copy.observation_ids[i])], a)
            assert int(by_copy.observation_ids[j]) == int(by_hook.observation_ids[k])
            assert t == t2 and (r > 0) == (r2 > 0) == t  # MiniGrid pays 1 - 0.9 t / T at the goal
            if t:  # the hook resets the step count: the reward of a first step
                assert r2 == pytest.approx(1 - 0.9 / 100) and r <= r2


@needs_minigrid
def test_minigrid_four_rooms_world_is_what_the_env_does() -> None:
    world = tabulate(HookedNav())
    assert world.step_cap == 100
    assert world.n_states % 4 == 0 and 200 < world.n_states // 4 < 289  # 17 x 17 less walls
    index = {int(o): i for i, o in enumerate(world.observation_ids)}
    env = NavMiniGrid()
    seen = walk_against_world(env, world, lambda e: index[_obs_index(e)], 2000, seed=4)
    assert len(seen) > 300
    # a copy of the env stepped from where the walk left it agrees too
    c = copy.deepcopy(env)
    s = index[_obs_index(c)]
    c.step(0)
    assert world.successors(s, 0) == {index[_obs_index(c)]: 1.0}


# --- Playworld events --------------------------------------------------------------------------
def test_the_playworld_world_carries_its_events_as_the_env_reports_them() -> None:
    env = PlayworldEnv()
    world = TabularWorld.from_env(env)
    assert world.event_names == ("charge", "door_close", "door_open", "light_off", "light_on")
    nvec = env.true_state_nvec
    rng = np.random.default_rng(0)
    checked = Counter[str]()
    env.reset(seed=0)
    for _ in range(4000):
        if rng.random() < 0.02:
            env.reset(seed=int(rng.integers(1 << 30)))
        s = int(np.ravel_multi_index(env.state, nvec))
        a = int(rng.integers(3))
        _, _, _, _, info = env.step(a)
        s2 = int(np.ravel_multi_index(env.state, nvec))
        r = s * 3 + a
        lo, hi = world.indptr[r], world.indptr[r + 1]
        (t,) = [t for t in range(lo, hi) if world.next_state[t] == s2]
        want = {name: int(world.event_counts[k, t]) for k, name in enumerate(world.event_names)}
        got = Counter(info["events"])
        assert {k: v for k, v in want.items() if v} == dict(got)
        checked.update(got)
    assert checked["light_on"] > 0 and checked["light_off"] > 0
