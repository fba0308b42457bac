"""``smile_sb3.wrappers.MiniGridState``: MiniGrid's symbolic state as an observation (issue 20).

Most rules are checked on ``Tiny``, a 7x4 MiniGrid world small enough to follow by hand::

    x: 0 1 2 3 4 5 6
    y0 W W W W W W W
    y1 W A K . D G W      A agent (facing right), K yellow key, D locked yellow door, G goal
    y2 W . . B W W W      B red box holding a blue ball
    y3 W W W W W W W
"""

from __future__ import annotations

import copy
import subprocess
import sys
import warnings
from collections import deque
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

minigrid = pytest.importorskip("minigrid")

from gymnasium.utils.env_checker import check_env as gym_check_env  # noqa: E402
from minigrid.core.grid import Grid  # noqa: E402
from minigrid.core.mission import MissionSpace  # noqa: E402
from minigrid.core.world_object import Ball, Box, Door, Goal, Key  # noqa: E402
from minigrid.minigrid_env import MiniGridEnv  # noqa: E402
from stable_baselines3.common.env_checker import check_env as sb3_check_env  # noqa: E402

from smile_sb3 import SMILe, StateIndexer  # noqa: E402
from smile_sb3._cli_common import CLIError, make_env  # noqa: E402
from smile_sb3.cli import main  # noqa: E402
from smile_sb3.plotting import grid_layout  # noqa: E402
from smile_sb3.wrappers import MiniGridState  # noqa: E402
from smile_sb3.wrappers.minigrid import make_minigrid, plot_minigrid_states  # noqa: E402


class Tiny(MiniGridEnv):
    """A 7x4 world: the agent facing right, a yellow key, a yellow door (locked unless
    ``door_locked=False``), the goal, a red box holding a blue ball."""

    def __init__(self, door_locked: bool = True, **kwargs: Any) -> None:
        self.door_locked = door_locked
        kwargs.setdefault("max_steps", 100)
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "tiny"), width=7, height=4, **kwargs
        )

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.grid.wall_rect(0, 0, width, height)
        self.grid.set(4, 2, minigrid.core.world_object.Wall())
        self.grid.set(5, 2, minigrid.core.world_object.Wall())
        self.put_obj(Key("yellow"), 2, 1)
        self.put_obj(Door("yellow", is_locked=self.door_locked), 4, 1)
        self.put_obj(Goal(), 5, 1)
        self.put_obj(Box("red", contains=Ball("blue")), 3, 2)
        self.agent_pos, self.agent_dir = (1, 1), 0
        self.mission = "tiny"


def tiny(**kwargs: Any) -> MiniGridState:
    return MiniGridState(Tiny(), **kwargs)


L, R, F, PICK, TOGGLE = 0, 1, 2, 3, 4  # the actions of Tiny with actions="auto"
PLAN = [PICK, F, F, TOGGLE, R, TOGGLE, L, F, F]  # key, door, box, goal (see the docstring)


def run(env: gym.Env, actions: list[int]) -> list[tuple[list[int], float, bool, list[str]]]:
    out = []
    for a in actions:
        obs, r, term, _, info = env.step(a)
        out.append((obs.tolist(), r, term, info["events"]))
    return out


# --- spaces --------------------------------------------------------------------------------
def test_spaces_of_four_rooms_and_tiny() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"))
    assert env.observation_space == gym.spaces.MultiDiscrete([17, 17, 4])
    assert env.action_space == gym.spaces.Discrete(3)
    assert env.action_names == ("left", "right", "forward") and env.offset == 1
    t = tiny()
    assert t.action_names == ("left", "right", "forward", "pickup", "toggle")
    assert t.primitive_actions == (0, 1, 2, 3, 5)
    assert t.component_names == ("x", "y", "dir", "carrying", "door@4,1", "box@3,2")
    assert t.observation_space == gym.spaces.MultiDiscrete([5, 2, 4, 4, 3, 2])
    assert t.object_names == ["yellow key", "red box", "blue ball"]
    obs, info = t.reset(seed=0)
    assert obs.tolist() == [0, 0, 0, 0, 2, 0] and info["events"] == []
    assert obs.dtype == np.int64 and t.observation_space.contains(obs)


def test_action_subsets() -> None:
    assert tiny(actions="navigation").observation_space == gym.spaces.MultiDiscrete([5, 2, 4])
    every = tiny(actions="all")
    assert every.action_space.n == 7 and every.track_objects  # drop: positions are observed
    assert every.component_names[3:] == (
        "carrying", "door@4,1", "pos:yellow key", "pos:red box", "pos:blue ball"
    )  # fmt: skip
    assert every.observation_space.nvec.tolist() == [5, 2, 4, 4, 3, 11, 11, 11]
    named = tiny(actions=["forward", "toggle"])
    assert named.primitive_actions == (2, 5) and named.component_names[3:] == ("box@3,2",)
    # without pickup the locked door cannot change, so it is no component
    assert tiny(actions=[0, 1, 2, 5], objects=False).component_names[3:] == ("box@3,2",)
    assert tiny(actions="all", objects=False).component_names[3:] == (
        "carrying", "door@4,1", "box@3,2"
    )  # fmt: skip
    door_key = MiniGridState(gym.make("MiniGrid-DoorKey-8x8-v0"))
    assert door_key.action_names == ("left", "right", "forward", "pickup", "toggle")


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"actions": "fly"}, ValueError, "actions must be 'auto'"),
        ({"actions": []}, TypeError, "non-empty list"),
        ({"actions": ["left", "left"]}, ValueError, "listed twice"),
        ({"actions": [9]}, ValueError, "9 is not a MiniGrid action"),
        ({"goal": (0, 0)}, ValueError, r"goal \(0, 0\) is a wall cell"),
        ({"goal": (2, 1)}, ValueError, r"goal \(2, 1\) is a key cell"),
        ({"goal": (1, 1)}, ValueError, "the agent's start cell"),
        ({"goal": (9, 1)}, ValueError, "outside the 7x4 grid"),
        ({"goal": True}, ValueError, "got True"),
        ({"goal": "far"}, TypeError, "goal must be a cell"),
        ({"start": (4, 1)}, ValueError, r"start \(4, 1\) is a door cell"),
        ({"start": (1, 1, 7)}, ValueError, "direction must be 0-3"),
        ({"fixed_layout": -1}, ValueError, "fixed_layout must be an int >= 0"),
        ({"fixed_layout": 1.5}, ValueError, "fixed_layout must be an int"),
        ({"objects": "yes"}, TypeError, "objects must be True, False or None"),
        ({"max_steps": 0}, ValueError, "max_steps must be an int >= 1"),
    ],
)
def test_bad_arguments(kwargs: dict[str, Any], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        tiny(**kwargs)


def test_not_a_minigrid_env() -> None:
    with pytest.raises(TypeError, match="must be a MiniGrid env .* got CartPoleEnv"):
        MiniGridState(gym.make("CartPole-v1"))


# --- steps, events, rewards ------------------------------------------------------------------
def test_tiny_plan_by_hand() -> None:
    env = tiny()
    env.reset(seed=0)
    steps = run(env, PLAN)
    assert steps == [
        ([0, 0, 0, 1, 2, 0], 0.0, False, ["pickup yellow key"]),
        ([1, 0, 0, 1, 2, 0], 0.0, False, []),
        ([2, 0, 0, 1, 2, 0], 0.0, False, []),
        ([2, 0, 0, 1, 0, 0], 0.0, False, ["unlock yellow door", "open yellow door"]),
        ([2, 0, 1, 1, 0, 0], 0.0, False, []),
        ([2, 0, 1, 1, 0, 1], 0.0, False, ["open red box"]),
        ([2, 0, 0, 1, 0, 1], 0.0, False, []),
        ([3, 0, 0, 1, 0, 1], 0.0, False, []),  # on the open door
        ([4, 0, 0, 1, 0, 1], pytest.approx(1 - 0.9 * 9 / 100), True, ["goal"]),
    ]
    assert env.unwrapped.grid.get(3, 2).type == "ball"  # the box gave its content


def test_close_door_and_types() -> None:
    env = tiny()
    env.reset(seed=0)
    run(env, PLAN[:4])
    obs, r, term, trunc, info = env.step(TOGGLE)
    assert obs[4] == 1 and info["events"] == ["close yellow door"]
    assert type(r) is float and type(term) is bool and type(trunc) is bool


def test_no_goal_for_development() -> None:
    env = tiny(goal=False)
    env.reset(seed=0)
    steps = run(env, PLAN)
    assert steps[-1] == ([4, 0, 0, 1, 0, 1], 0.0, False, [])  # the goal tile is gone
    assert env.unwrapped.grid.get(5, 1) is None


def test_goal_moved() -> None:
    env = tiny(goal=(2, 2))
    env.reset(seed=0)
    assert run(env, PLAN)[-1][1:3] == (0.0, False)  # the old goal cell is floor now
    env.reset(seed=0)
    steps = run(env, [R, F, L, F])
    assert steps[-1] == ([1, 1, 0, 0, 2, 0], pytest.approx(1 - 0.9 * 4 / 100), True, ["goal"])
    assert tiny().free_cells() == [(3, 1), (5, 1), (1, 2), (2, 2)]


def test_set_goal_and_free_cells_on_four_rooms() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"), goal=False)
    cells = env.free_cells()
    env.set_goal(cells[10])
    env.reset()
    assert env.unwrapped.grid.get(*cells[10]).type == "goal"
    with pytest.raises(ValueError, match="wall cell"):
        env.set_goal((0, 0))
    assert env.goal == cells[10]  # unchanged after the refusal
    with pytest.raises(gym.error.ResetNeeded):
        env.set_goal(cells[3])
        env.step(0)


def test_success_other_than_the_goal_is_removed() -> None:
    """Unlock ends with a reward when its door opens: kept by default, not with goal=False."""
    plan = _plan_to(
        MiniGridState(gym.make("MiniGrid-Unlock-v0")),
        lambda e, o: e.describe(o)["door@5,4"] == "open",
    )
    for goal, ends in ((None, True), (False, False)):
        env = MiniGridState(gym.make("MiniGrid-Unlock-v0"), goal=goal)
        env.reset(seed=0)
        *_, (obs, r, term, events) = run(env, plan)
        assert "open purple door" in events and term == ends and (r > 0) == ends


def _plan_to(env: MiniGridState, done: Any) -> list[int]:
    """Breadth-first search through set_state / step for the shortest plan to a state."""
    start, _ = env.reset(seed=0)
    seen = {tuple(start.tolist()): []}
    queue = deque([start])
    while queue:
        s = queue.popleft()
        for a in range(env.action_space.n):
            env.set_state(s)
            obs, *_ = env.step(a)
            key = tuple(obs.tolist())
            if key not in seen:
                seen[key] = [*seen[tuple(s.tolist())], a]
                if done(env, obs):
                    return seen[key]
                queue.append(obs)
    raise AssertionError("no plan")


def test_door_key_events() -> None:
    """DoorKey: the plan to an open door picks up the key, then unlocks and opens the door."""
    probe = MiniGridState(gym.make("MiniGrid-DoorKey-5x5-v0"), goal=False)
    plan = _plan_to(probe, lambda e, o: e.describe(o)["door@2,1"] == "open")
    env = MiniGridState(gym.make("MiniGrid-DoorKey-5x5-v0"), goal=False)
    env.reset(seed=0)
    events = [ev for *_, evs in run(env, plan) for ev in evs]
    assert events == ["pickup yellow key", "unlock yellow door", "open yellow door"]
    assert env.describe(env.get_state())["carrying"] == "yellow key"


def test_tracked_objects() -> None:
    env = tiny(actions="all")  # MiniGrid's ids: 3 pickup, 4 drop, 5 toggle
    obs, _ = env.reset(seed=0)
    assert obs.tolist() == [0, 0, 0, 0, 2, 1, 7, 10]  # key at cell 1, box at 7, ball in the box
    steps = run(env, [3, 1, 4, 0, 2, 2, 1, 5, 3])
    assert steps[2] == ([0, 0, 1, 0, 2, 5, 7, 10], 0.0, False, ["drop yellow key"])
    assert steps[7] == ([2, 0, 1, 0, 2, 5, 10, 7], 0.0, False, ["open red box"])
    assert steps[8] == ([2, 0, 1, 3, 2, 5, 10, 10], 0.0, False, ["pickup blue ball"])
    assert env.describe(steps[8][0])["yellow key"] == (1, 2)


# --- the state hook -------------------------------------------------------------------------
def _valid_states(env: MiniGridState) -> list[np.ndarray]:
    env.reset(seed=0)
    ix = StateIndexer(env.observation_space)
    valid = []
    for s in range(ix.n_states):
        obs = ix.observation(s)
        try:
            env.set_state(obs)
        except ValueError:
            continue
        assert env.get_state().tolist() == obs.tolist(), obs
        assert ix.index(env.get_state()) == s
        valid.append(obs)
    return valid


def test_round_trip_every_state_of_tiny() -> None:
    """432 of the 480 observations are possible states (counted by hand in the comments)."""
    # (carrying, box) pairs: carrying the box while it is opened, or its ball while it is
    # closed, are impossible: 6 of 8 remain; the cells left to the agent (7 floor cells minus
    # the key and the box or ball where they lie): 5, 5, 6, 6, 6, 6 = 34; the door cell too
    # where the door is open: 3 * 34 + 6 = 108 per direction
    assert len(_valid_states(tiny())) == 4 * 108


def test_round_trip_every_state_of_four_rooms() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"))
    assert len(_valid_states(env)) == 4 * (len(env.free_cells()) + 1)


@pytest.mark.parametrize(
    ("state", "match"),
    [
        ([3, 1, 0, 0, 2, 0], r"cannot stand at \(4, 2\), a wall"),
        ([3, 0, 0, 0, 1, 0], r"cannot stand at \(4, 1\), a closed door"),
        ([1, 0, 0, 0, 2, 0], "yellow key would lie under the agent"),
        ([0, 0, 0, 3, 2, 0], "blue ball is carried and also inside its box"),
        ([0, 0, 0, 2, 2, 1], "red box is carried and also opened"),
        ([0, 0, 9, 0, 2, 0], "state must be an observation in MultiDiscrete"),
        ([0, 0, 0], "state must be an observation"),
    ],
)
def test_impossible_states(state: list[int], match: str) -> None:
    env = tiny()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.set_state(state)


def test_set_state_before_reset() -> None:
    with pytest.raises(gym.error.ResetNeeded):
        tiny().set_state([0, 0, 0, 0, 2, 0])
    with pytest.raises(gym.error.ResetNeeded):
        tiny().get_state()


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("MiniGrid-DoorKey-8x8-v0", {"actions": "all"}),
        ("MiniGrid-KeyCorridorS3R1-v0", {"actions": "all", "goal": False}),
        ("MiniGrid-UnlockPickup-v0", {"goal": False}),
    ],
)
def test_set_state_replays_the_dynamics(env_id: str, kwargs: dict[str, Any]) -> None:
    """(state, action) -> next state is the same when the state is set instead of walked to."""
    walk = MiniGridState(gym.make(env_id), **kwargs)
    rng = np.random.default_rng(1)
    obs, _ = walk.reset(seed=0)
    seen = []
    for _ in range(1500):
        a = int(rng.integers(walk.action_space.n))
        nxt, _, term, trunc, _ = walk.step(a)
        seen.append((obs, a, nxt, term))
        obs = walk.reset()[0] if term or trunc else nxt
    replay = MiniGridState(gym.make(env_id), **kwargs)
    replay.reset(seed=3)
    for s, a, nxt, term in seen[::5]:
        replay.set_state(s)
        o, _, t, _, _ = replay.step(a)
        assert (o.tolist(), t) == (nxt.tolist(), term)


def test_deepcopy_steps_alike() -> None:
    env = tiny(actions="all")
    env.reset(seed=0)
    run(env, [3, 1])
    twin = copy.deepcopy(env)
    acts = [4, 0, 2, 2, 1, 5, 3]
    assert run(twin, acts) == run(env, acts)


# --- layouts, seeds, determinism -------------------------------------------------------------
def _grid(env: MiniGridState) -> list[int]:
    return env.unwrapped.grid.encode().ravel().tolist()


def test_fixed_layout() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"))
    a, _ = env.reset(seed=1)
    grid = _grid(env)
    b, _ = env.reset(seed=2)
    assert a.tolist() == b.tolist() and _grid(env) == grid
    other = MiniGridState(gym.make("MiniGrid-FourRooms-v0"), fixed_layout=5)
    other.reset(seed=1)
    assert _grid(other) != grid
    # the reset seed still seeds the env's generator, which the layout leaves alone
    env.reset(seed=7)
    assert env.unwrapped.np_random.integers(10**9) == np.random.default_rng(7).integers(10**9)


def test_layouts_drawn_at_reset() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"), fixed_layout=None)
    env.reset(seed=1)
    g1 = _grid(env)
    env.reset(seed=2)
    assert _grid(env) != g1
    env.reset(seed=1)
    assert _grid(env) == g1


class SometimesAKey(Tiny):
    def _gen_grid(self, width: int, height: int) -> None:
        super()._gen_grid(width, height)
        if self._rand_bool():
            self.grid.set(2, 1, None)


def test_layout_whose_objects_change_is_refused() -> None:
    env = MiniGridState(SometimesAKey(), fixed_layout=None)
    with pytest.raises(ValueError, match="changed its objects at reset.*fixed_layout=seed"):
        for seed in range(20):
            env.reset(seed=seed)
    fixed = MiniGridState(SometimesAKey())
    for seed in range(20):
        fixed.reset(seed=seed)


def test_start() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"), start=(1, 1, 0))
    obs, _ = env.reset(seed=0)
    assert obs.tolist() == [0, 0, 0] and (1, 1) not in env.free_cells()


def test_same_seed_same_result() -> None:
    def trajectory(seed: int) -> list[Any]:
        env = MiniGridState(gym.make("MiniGrid-DoorKey-8x8-v0"), actions="all")
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        out = [obs.tolist()]
        for _ in range(300):
            obs, r, term, trunc, info = env.step(int(rng.integers(7)))
            out.append((obs.tolist(), r, term, trunc, info))
            if term or trunc:
                out.append(env.reset()[0].tolist())
        return out

    assert trajectory(4) == trajectory(4)


def test_smile_same_seed_same_options_and_skip_obs_is_invisible() -> None:
    def develop(skip: bool) -> tuple[bytes, list[dict[str, int]]]:
        env = MiniGridState(gym.make("MiniGrid-DoorKey-5x5-v0"), goal=False, skip_obs=skip)
        agent = SMILe(env, seed=0, babbling_episodes=3, babbling_episode_steps=300,
                      acquisition_episodes=10, acquisition_episode_steps=50)  # fmt: skip
        options = agent.develop(2)
        return options.to_bytes(), [r.events for r in agent.records]

    first = develop(True)
    assert first == develop(True) == develop(False)
    assert "pickup yellow key" in first[1][0]  # babbling saw the key picked up


# --- skipping MiniGrid's image observation -----------------------------------------------------
class ReadsImage(gym.Wrapper):
    """A wrapper that reads the egocentric image (its step must see the real one)."""

    def step(self, action: Any) -> Any:
        obs, *rest = self.env.step(action)
        self.seen = obs["image"].copy()
        return obs, *rest


def test_skip_obs_auto() -> None:
    from minigrid.wrappers import ImgObsWrapper

    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"))
    assert env.skip_obs
    env.reset(seed=0)
    env.step(2)
    assert "gen_obs" not in vars(env.unwrapped)  # put back after the step
    assert MiniGridState(ImgObsWrapper(gym.make("MiniGrid-FourRooms-v0"))).skip_obs
    reader = ReadsImage(gym.make("MiniGrid-FourRooms-v0"))
    env = MiniGridState(reader)
    assert not env.skip_obs
    env.reset(seed=0)
    env.step(2)
    assert (reader.seen == env.unwrapped.gen_obs()["image"]).all()


# --- Gymnasium and SB3 conventions ------------------------------------------------------------
def test_checkers_zero_warnings() -> None:
    makers = [
        lambda: MiniGridState(gym.make("MiniGrid-FourRooms-v0")),
        lambda: MiniGridState(gym.make("MiniGrid-DoorKey-5x5-v0"), goal=False),
        lambda: tiny(actions="all"),
    ]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for make in makers:
            # skip_render_check: rendering is MiniGrid's own (passed through, see
            # test_render_passes_through); its "human" mode needs a display
            gym_check_env(make(), skip_render_check=True)
            sb3_check_env(make(), warn=True)
    # Gymnasium's checker notes that a wrapper is not the raw env (for every wrapper)
    messages = [str(w.message) for w in caught]
    assert [m for m in messages if "recommend using the raw environment" not in m] == []


def test_render_passes_through() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0", render_mode="rgb_array"))
    env.reset(seed=0)
    assert env.render().shape == (19 * 32, 19 * 32, 3)


def test_make_vec_env() -> None:
    from stable_baselines3.common.env_util import make_vec_env

    vec = make_vec_env(lambda: MiniGridState(gym.make("MiniGrid-FourRooms-v0")), n_envs=2, seed=0)
    assert vec.reset().shape == (2, 3)
    obs, *_ = vec.step(np.array([2, 1]))
    assert obs.shape == (2, 3)


def test_smile_entry_point_and_interest_layout() -> None:
    env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"), goal=False)
    agent = SMILe(env, seed=0, babbling_episodes=2, babbling_episode_steps=300,
                  acquisition_episodes=5, acquisition_episode_steps=50)  # fmt: skip
    options = agent.develop(1)
    assert len(options) == 1
    shape, cells = grid_layout(env)
    s = options.subgoals[0]
    agent_xy = env.describe(StateIndexer(env.observation_space).observation(s))["agent"]
    assert shape == (19, 19) and cells[s] == (agent_xy[1], agent_xy[0]) == env.state_cell(s)


def test_plot_states_on_minigrid_rendering(tmp_path: Path) -> None:
    env = MiniGridState(gym.make("MiniGrid-DoorKey-5x5-v0"))
    with pytest.raises(gym.error.ResetNeeded):
        plot_minigrid_states(env, [0])
    env.reset(seed=0)
    state = env.get_state()
    fig = plot_minigrid_states(gym.wrappers.TimeLimit(env, 10), [state], path=tmp_path / "a.png")
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert "0: empty-handed, door@2,1 locked" in texts
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(TypeError, match="must be a MiniGridState or wrap one"):
        plot_minigrid_states(gym.make("FrozenLake-v1"), [0])


# --- the command line and the optional dependency ----------------------------------------------
def test_make_env_applies_the_adapter(capsys: pytest.CaptureFixture[str]) -> None:
    env = make_env("MiniGrid-FourRooms-v0", goal=(5, 5), max_steps=500)
    assert isinstance(env, MiniGridState) and env.goal == (5, 5)
    assert env.unwrapped.max_steps == 500
    out = capsys.readouterr().out
    assert out.startswith("MiniGrid-FourRooms-v0: MiniGrid env wrapped in ") and "goal at" in out
    dev = make_env("minigrid:MiniGrid-DoorKey-5x5-v0", develop=True)
    assert dev.goal is False and dev.unwrapped.max_steps == 1000
    assert make_minigrid("MiniGrid-DoorKey-5x5-v0", size=5).unwrapped.width == 5


def test_bad_minigrid_id_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(CLIError, match="cannot make env 'MiniGrid-FourRoom-v0'"):
        make_env("MiniGrid-FourRoom-v0")
    assert main(["develop", "--env", "MiniGrid-FourRoom-v0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("smile-sb3: error: cannot make env 'MiniGrid-FourRoom-v0'")
    assert "\n" not in err and "MiniGrid-FourRooms" in err  # gymnasium's suggestion


def test_missing_extra(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "minigrid", None)  # import minigrid now fails
    with pytest.raises(ImportError, match=r'pip install "smile-sb3\[minigrid\]"'):
        MiniGridState(gym.make("CartPole-v1"))
    assert main(["develop", "--env", "MiniGrid-Empty-5x5-v0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and 'pip install "smile-sb3[minigrid]"' in err


def test_package_imports_without_minigrid() -> None:
    code = (
        "import sys; sys.modules['minigrid'] = None\n"
        "import smile_sb3\n"
        "from smile_sb3 import MiniGridState\n"
        "try:\n"
        "    MiniGridState(None)\n"
        "except ImportError as exc:\n"
        "    print(exc)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.count("\n") == 1 and 'pip install "smile-sb3[minigrid]"' in out


FAST = ["--babbling-episodes", "2", "--babbling-episode-steps", "200",
        "--acquisition-episodes", "5", "--no-progress"]  # fmt: skip


@pytest.fixture(scope="module")
def empty_options(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("mg") / "dev"
    argv = ["develop", "--env", "MiniGrid-Empty-6x6-v0", "--skills", "2", "--out", str(out)]
    assert main([*argv, *FAST]) == 0
    return out


def test_cli_develop(empty_options: Path) -> None:
    for name in ("options.zip", "records.json", "interest_map.png"):
        assert (empty_options / name).exists(), name


def test_cli_develop_says_it_wrapped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["develop", "--env", "MiniGrid-Empty-5x5-v0", "--skills", "1", "--out", str(tmp_path)]
    assert main([*argv, *FAST]) == 0
    out = capsys.readouterr().out
    assert "MiniGrid env wrapped in smile_sb3.wrappers.MiniGridState" in out
    assert "goal removed (task-free development)" in out and "1 skills" in out


@pytest.mark.parametrize(
    ("algo", "extra"),
    [
        ("q", ["--timesteps", "300"]),
        ("smdp-dqn", ["--timesteps", "100", "--hyperparams", "learning_starts=92"]),
        ("ppo", ["--timesteps", "32", "--hyperparams", "n_steps=32", "batch_size=32",
                 "n_epochs=1"]),
    ],
)
def test_cli_train_with_options(
    empty_options: Path, algo: str, extra: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["train", "--algo", algo, "--env", "MiniGrid-Empty-6x6-v0", "--options",
            str(empty_options / "options.zip"), "--env-kwargs", "goal=(4,4)", "max_steps=200",
            "--no-progress", "--eval-episodes", "1", *extra]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert f"{algo} on MiniGrid-Empty-6x6-v0" in out and "goal at (4, 4)" in out
