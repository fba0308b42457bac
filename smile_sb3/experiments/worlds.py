"""The worlds the protocol runs on besides Four-Room: MiniGrid worlds, named by a map string.

The bottom room of :mod:`smile_sb3.experiments`, under the settings (it imports no other room of
it). Every experiment that takes Four-Room maps (``--maps`` of ``reproduce compare``, the
``map`` of a :class:`~smile_sb3.experiments.settings.ProtocolSettings`) also takes a MiniGrid
world written ``minigrid:<env id>`` or ``minigrid:<env id>@<layout seed>`` (e.g.
``minigrid:MiniGrid-FourRooms-v0``, ``minigrid:MiniGrid-FourRooms-v0@3``; the layout seed
defaults to 0): the env made by :func:`~smile_sb3.wrappers.minigrid.make_minigrid` with
``fixed_layout=seed``, one fixed world (the ``minigrid:`` prefix is also Gymnasium's own
``module:id`` form of the id). :func:`minigrid_map` reads such a name; :class:`MiniGridWorld`
is what the protocol asks of it:

- *development*: the task-free world (``make_minigrid(env_id, develop=True)``: no goal, no
  reward, MiniGrid's step cap ``dev_episode_steps``);
- *goals*: the cells of :meth:`~smile_sb3.wrappers.MiniGridState.free_cells` (empty floor, not
  the start cell); a goal is a cell ``(x, y)``, reached in any of the agent's 4 directions;
- *tasks*: ``make_minigrid(env_id, goal=(x, y), max_steps=step_cap)`` on the Python path
  (MiniGrid's own time limit is the step cap); on the compiled engine the task-free world
  tabulated once (:meth:`MiniGridWorld.base_world`) with the goal's reward and termination
  patched in (:meth:`MiniGridWorld.goal_world`): the world that tabulating the goal's env gives
  (``EngineEnv.of(make_minigrid(env_id, goal=..., ...))``), without enumerating it per goal.

MiniGrid worlds are deterministic (``failure_prob`` does not apply); their diffusion times are
over the states reachable from the start (:meth:`MiniGridWorld.transition_tensor`); the
Four-Room oracle ``hallways`` cannot read them (:data:`UNSUPPORTED_RULES`).
"""

from __future__ import annotations

import difflib
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "MINIGRID_PREFIX",
    "UNSUPPORTED_RULES",
    "MiniGridWorld",
    "four_room_only",
    "is_minigrid_map",
    "minigrid_map",
    "skipped_rules",
]

MINIGRID_PREFIX = "minigrid:"
"""The prefix of a MiniGrid map name (``minigrid:<env id>[@<layout seed>]``)."""

UNSUPPORTED_RULES = {
    "hallways": "the hallways rule is an oracle that reads a Four-Room map's walls; a MiniGrid "
    "world has no Four-Room map",
}
"""The subgoal rules that cannot run on a MiniGrid world, and why (the other rules of
:mod:`smile_sb3.discovery` need only the transitions SMILe's babbling saw)."""


def is_minigrid_map(name: Any) -> bool:
    """Whether ``name`` is written as a MiniGrid map (``minigrid:...``; not checked further).

    Example:
        >>> is_minigrid_map("minigrid:MiniGrid-FourRooms-v0"), is_minigrid_map("rooms:3")
        (True, False)
    """
    return isinstance(name, str) and name.startswith(MINIGRID_PREFIX)


def minigrid_map(name: Any) -> MiniGridWorld | None:
    """The MiniGrid world of a map name, or ``None`` for a name that is not a MiniGrid map.

    Raises:
        ImportError: ``minigrid`` is not installed (the message names the extra to install).
        ValueError: ``name`` starts with ``minigrid:`` but names no MiniGrid env, or its layout
            seed is not an integer ``>= 0`` (the message quotes the name and says what to write).

    Example:
        >>> minigrid_map("minigrid:MiniGrid-FourRooms-v0@3")
        MiniGridWorld(env_id='MiniGrid-FourRooms-v0', layout=3)
        >>> minigrid_map("13x13") is None
        True
    """
    if not is_minigrid_map(name):
        return None
    return _parse(name)


@functools.lru_cache(maxsize=64)
def _parse(name: str) -> MiniGridWorld:
    form = f"write {MINIGRID_PREFIX}<env id> or {MINIGRID_PREFIX}<env id>@<layout seed>"
    env_id, sep, seed = name[len(MINIGRID_PREFIX) :].partition("@")
    if sep and not seed.isdigit():
        raise ValueError(
            f"map {name!r}: the layout seed after '@' must be an integer >= 0, got {seed!r} "
            f"({form}, e.g. {MINIGRID_PREFIX}MiniGrid-FourRooms-v0@0)"
        )
    if not env_id:
        raise ValueError(f"map {name!r} names no MiniGrid env: {form}")
    import gymnasium as gym

    from smile_sb3.wrappers.minigrid import require_minigrid

    require_minigrid()  # ImportError naming the extra; registers MiniGrid's ids
    spec = gym.registry.get(env_id)
    entry = "" if spec is None else str(getattr(spec, "entry_point", ""))
    if spec is None or not (env_id.startswith(("MiniGrid-", "BabyAI-")) or "minigrid" in entry):
        ids = [k for k in gym.registry if k.startswith(("MiniGrid-", "BabyAI-"))]
        close = difflib.get_close_matches(env_id, ids, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise ValueError(
            f"map {name!r}: {env_id!r} is not a registered MiniGrid env id (e.g. "
            f"MiniGrid-FourRooms-v0, MiniGrid-DoorKey-8x8-v0){hint}"
        )
    return MiniGridWorld(env_id, int(seed) if sep else 0)


def four_room_only(map_name: str, experiment: str) -> None:
    """Raise ``ValueError`` if ``map_name`` is a MiniGrid world: ``experiment`` runs Table 1's
    Random baseline (options to random goal *states*, ``develop_random``), built for Four-Room
    maps only.

    Example:
        >>> try:
        ...     four_room_only("minigrid:MiniGrid-FourRooms-v0", "reproduce sweep")
        ... except ValueError as exc:
        ...     print(str(exc)[:60])
        reproduce sweep runs Four-Room maps (Table 1's Random baseli
        >>> four_room_only("13x13", "reproduce sweep")  # a Four-Room map: nothing
    """
    if is_minigrid_map(map_name):
        raise ValueError(
            f"{experiment} runs Four-Room maps (Table 1's Random baseline draws goal states), not "
            f"the MiniGrid world {map_name!r}: run it with reproduce compare --maps minigrid:... "
            "(its rule 'random' is the random-subgoal baseline)"
        )


def skipped_rules(map_name: str, rules: tuple[str, ...]) -> dict[str, str]:
    """The rules of ``rules`` that cannot run on the map ``map_name``, with why (none for a
    Four-Room map).

    Example:
        >>> list(skipped_rules("minigrid:MiniGrid-Empty-5x5-v0", ("smile", "hallways")))
        ['hallways']
        >>> skipped_rules("13x13", ("smile", "hallways"))
        {}
    """
    if not is_minigrid_map(map_name):
        return {}
    return {r: UNSUPPORTED_RULES[r] for r in rules if r in UNSUPPORTED_RULES}


@dataclass(frozen=True)
class MiniGridWorld:
    """A MiniGrid env with one fixed layout, as the protocol's world (see the module doc).

    Every method that takes ``cfg`` reads the settings of a
    :class:`~smile_sb3.experiments.settings.ProtocolSettings`: ``dev_episode_steps`` (the
    development world's step cap) and ``step_cap`` (the tasks').
    """

    env_id: str
    """the MiniGrid env id (``gym.make``'s)"""
    layout: int = 0
    """the layout seed (``MiniGridState(fixed_layout=...)``)"""

    def make(self, **kwargs: Any) -> Any:
        """``make_minigrid(env_id, fixed_layout=layout, **kwargs)``."""
        from smile_sb3.wrappers.minigrid import make_minigrid

        return make_minigrid(self.env_id, fixed_layout=self.layout, **kwargs)

    def dev_env(self, cfg: Any) -> Any:
        """The task-free development world: no goal, no reward, ``dev_episode_steps`` steps."""
        return self.make(develop=True, max_steps=cfg.dev_episode_steps)

    def goal_cells(self) -> list[tuple[int, int]]:
        """The cells a goal may take (``free_cells()``: empty floor, not the start cell)."""
        return list(_free_cells(self.env_id, self.layout))

    def task_env(self, cfg: Any, goal: Any) -> Any:
        """The task with ``goal`` (a cell ``(x, y)``) on the Python path: MiniGrid's step cap
        ``step_cap``, the reward MiniGrid's on arrival at the goal cell."""
        return self.make(goal=(int(goal[0]), int(goal[1])), max_steps=cfg.step_cap)

    def base_world(self, cfg: Any) -> Any:
        """The compiled engine's world of the tasks without a goal (the task-free world with
        the tasks' step cap), tabulated through the adapter's state hook."""
        from smile_sb3.engine import EngineEnv

        return EngineEnv.of(self.make(goal=False, max_steps=cfg.step_cap)).world

    def goal_world(self, cfg: Any, base: Any, goal: Any) -> Any:
        """``base`` (:meth:`base_world`) with the goal's task: every transition that enters the
        cell ``goal`` from another cell terminates and pays MiniGrid's goal reward as the
        tabulated world records it (on a first step: ``1 - 0.9 / step_cap``); the rest of the
        base's rewards and terminations stay.

        Example:
            >>> from smile_sb3.experiments.settings import ProtocolSettings
            >>> w = MiniGridWorld("MiniGrid-Empty-5x5-v0")
            >>> cfg = ProtocolSettings(map="minigrid:MiniGrid-Empty-5x5-v0")
            >>> world = w.goal_world(cfg, w.base_world(cfg), (3, 3))
            >>> sorted({float(r) for r in world.reward}), int(world.entry_terminal.sum())
            ([0.0, 0.9991], 2)
        """
        import scipy.sparse as sp

        env = self.make(goal=False)
        nvec = np.asarray(env.observation_space.nvec)
        digits = np.unravel_index(base.observation_ids, tuple(int(v) for v in nvec))
        x = digits[0] + env.offset
        y = digits[1] + env.offset
        at_goal = (x == int(goal[0])) & (y == int(goal[1]))
        if not at_goal.any():
            raise ValueError(f"goal {tuple(goal)} is not a cell the agent can reach in {self}")
        rows = np.repeat(np.arange(base.n_states * base.n_actions), np.diff(base.indptr))
        cols = base.next_state
        arrive = at_goal[cols] & ~at_goal[rows // base.n_actions]
        reward = np.where(arrive, 1.0 - 0.9 / float(cfg.step_cap), base.reward)
        terminal = arrive | base.entry_terminal
        shape = (base.n_states * base.n_actions, base.n_states)
        # one entry per (s, a) in a deterministic world: the sparse forms hold each entry's
        # value (a zero reward is not stored, which reads back as 0)
        r = sp.csr_array((reward, (rows, cols)), shape=shape)
        t = sp.csr_array((terminal.astype(np.float64), (rows, cols)), shape=shape)
        return base.with_task(r, t)

    def transition_tensor(self, cfg: Any) -> tuple[np.ndarray, np.ndarray]:
        """The dynamics of the task-free world for the exact analysis
        (:func:`~smile_sb3.experiments.analysis.diffusion_times`): ``P[s, a, s']`` over the
        ``StateIndexer`` ids of the observation (those of cells the agent never occupies, e.g.
        walls, hold a self-loop), and the ids of the states reachable from the start (closed
        under the dynamics), the states the diffusion time is over.

        Example:
            >>> from smile_sb3.experiments.settings import ProtocolSettings
            >>> P, states = MiniGridWorld("MiniGrid-Empty-5x5-v0").transition_tensor(
            ...     ProtocolSettings())
            >>> P.shape, len(states)   # 3x3 cells x 4 directions (no wall inside the border)
            ((36, 3, 36), 36)
        """
        return _tensor(self.env_id, self.layout, int(cfg.dev_episode_steps))

    def free_cell_count(self) -> int:
        """The number of goal cells."""
        return len(_free_cells(self.env_id, self.layout))


@functools.lru_cache(maxsize=2)
def _tensor(env_id: str, layout: int, max_steps: int) -> tuple[np.ndarray, np.ndarray]:
    from smile_sb3.engine import EngineEnv

    world = MiniGridWorld(env_id, layout)
    base = EngineEnv.of(world.make(goal=False, max_steps=max_steps)).world
    n, n_act = base.n_observations, base.n_actions
    P = np.zeros((n, n_act, n))
    rows = np.repeat(np.arange(base.n_states * n_act), np.diff(base.indptr))
    s, a = np.divmod(rows, n_act)
    obs = base.observation_ids
    np.add.at(P, (obs[s], a, obs[base.next_state]), base.prob)
    states = np.unique(obs)
    never = np.setdiff1d(np.arange(n), states)
    P[never, :, never] = 1.0
    return P, states


@functools.lru_cache(maxsize=16)
def _free_cells(env_id: str, layout: int) -> tuple[tuple[int, int], ...]:
    return tuple(MiniGridWorld(env_id, layout).make(goal=False).free_cells())
