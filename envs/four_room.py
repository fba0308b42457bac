"""The Four-Room gridworld of Sutton, Precup & Singh (1999), as used by SMILe (§4.1)."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from smile_sb3.envs.maps import parse_map_spec

__all__ = ["FOUR_ROOM_10X10", "FOUR_ROOM_13X13", "NINE_ROOM_22X22", "FourRoomEnv"]

FOUR_ROOM_13X13 = """\
wwwwwwwwwwwww
w     w     w
w     w     w
w           w
w     w     w
w     w     w
ww wwww     w
w     www www
w     w     w
w     w     w
w           w
w     w     w
wwwwwwwwwwwww"""

# Our inference: a 10x10 interior (12x12 with the outer walls) of the same topology as the
# 13x13 map: four rooms, one-cell hallways, rooms of unequal size, the right wall offset.
FOUR_ROOM_10X10 = """\
wwwwwwwwwwww
w    w     w
w    w     w
w          w
w    w     w
ww wwww    w
w    w ww ww
w    w     w
w          w
w    w     w
w    w     w
wwwwwwwwwwww"""

# Ours (issue 23's hard-exploration benchmark, not from the paper): nine 6x6 rooms in a 3x3
# grid, joined by ten one-cell doors (two of the twelve walls between neighbouring rooms are
# closed), 334 free cells; start top-left (1, 1), the far goal of the benchmark bottom-right
# (20, 20), state 333.
NINE_ROOM_22X22 = """\
wwwwwwwwwwwwwwwwwwwwww
w      w      w      w
w      w      w      w
w             w      w
w      w      w      w
w      w             w
w      w      w      w
ww wwwwwwwwwwwwwww www
w      w      w      w
w      w      w      w
w             w      w
w      w      w      w
w      w      w      w
w      w      w      w
wwww wwwww wwwww wwwww
w      w      w      w
w      w      w      w
w             w      w
w      w      w      w
w      w             w
w      w      w      w
wwwwwwwwwwwwwwwwwwwwww"""

_MAPS = {"13x13": FOUR_ROOM_13X13, "10x10": FOUR_ROOM_10X10, "nine_room": NINE_ROOM_22X22}
# down, right, up, left (the paper's order)
_MOVES = ((1, 0), (0, 1), (-1, 0), (0, -1))
_COLORS = {
    "wall": (40, 40, 40),
    "free": (235, 235, 235),
    "agent": (220, 40, 40),
    "goal": (40, 170, 60),
    "start": (120, 160, 230),
}


class FourRoomEnv(gym.Env[np.int64, np.int64]):
    """Four-Room gridworld (Sutton, Precup & Singh 1999; SMILe §4.1).

    ## Description
    An agent moves among four rooms joined by one-cell hallways. With no goal the world is
    task-free (SMILe's babbling and skill acquisition); with a goal cell it is a navigation task.

    ## Action space
    ``Discrete(4)``:

    | action | meaning |
    |---|---|
    | 0 | down |
    | 1 | right |
    | 2 | up |
    | 3 | left |

    Each action succeeds with probability ``1 - failure_prob`` (moving one cell, or staying put
    when a wall is in the way); it fails with probability ``failure_prob``, and then the agent
    moves to a uniformly random free 4-neighbour of its cell (the intended one included).

    ## Observation
    ``Discrete(n_free)``: the free cells numbered row-major, top-left first. On the default map
    there are 104 states and the hallways are states 25 (top), 51 (left), 62 (right) and 88
    (bottom). ``cell(s)`` and ``state(row, col)`` convert.

    ## Rewards
    ``1`` on arriving at the goal cell, ``0`` otherwise (always 0 without a goal).

    ## Termination
    On arrival at the goal. Without a goal, never (use a ``TimeLimit``).

    ## Registered configurations
    - ``smile_sb3/FourRoom-v0``: the 13x13 map, no goal, ``max_episode_steps=1000``.
    - ``smile_sb3/FourRoom10x10-v0``: the 10x10 variant, no goal, ``max_episode_steps=1000``.

    ## Facts and inference
    From the cited source (Sutton, Precup & Singh 1999): the 13x13 map with 104 free cells.
    From the SMILe paper: the four actions, failure probability 0.3, "when an action fails the
    agent moves to one of the adjacent states at random", the start in the upper-left corner.
    Our inference: the failure model above (a random free neighbour, intended one included);
    staying put on bumping a wall; the 10x10 map (the paper calls the grid 10x10; that map is
    unknown); the row-major state numbering.

    Args:
        map: ``"13x13"`` (default), ``"10x10"``, ``"nine_room"`` (ours: nine 6x6 rooms and ten
            doors, 334 free cells, :data:`NINE_ROOM_22X22`), a generated map ``"family:seed"``
            (``"rooms:3"``, ``"maze:0"``, ``"open:7"``: :func:`smile_sb3.envs.maps.generate`
            with every parameter drawn from the seed), or an ASCII map: ``w`` (or ``#``) for
            walls, space (or ``.``) for free cells, optional ``S`` start and ``G`` goal cells.
        failure_prob: probability that an action fails, in ``[0, 1]``.
        goal: goal state id or ``(row, col)``, or ``None``.
        start: start state id or ``(row, col)``; default the upper-left free cell (or ``S``).
        render_mode: ``None``, ``"ansi"`` or ``"rgb_array"``.

    Example:
        >>> env = FourRoomEnv(goal=103)
        >>> obs, info = env.reset(seed=0)
        >>> int(obs), env.n_states, env.cell(25)
        (0, 104, (3, 6))
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 8}
    task_kwargs = ("goal", "start", "render_mode")
    """Arguments that set the task, not the dynamics: options developed without a goal fit a
    world with one (see :meth:`smile_sb3.OptionSet.check_env`)."""

    def __init__(
        self,
        map: str = "13x13",
        failure_prob: float = 0.3,
        goal: int | tuple[int, int] | None = None,
        start: int | tuple[int, int] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if not isinstance(map, str):
            raise TypeError(
                f"map must be '13x13', '10x10', 'nine_room', a generated map 'family:seed' "
                f"(e.g. 'maze:3') or an ASCII map string, got {map!r}"
            )
        text = _MAPS.get(map) or parse_map_spec(map) or map
        if isinstance(failure_prob, bool) or not isinstance(failure_prob, (int, float)):
            raise TypeError(f"failure_prob must be a float in [0, 1], got {failure_prob!r}")
        if not 0.0 <= float(failure_prob) <= 1.0:
            raise ValueError(f"failure_prob must lie in [0, 1], got {failure_prob!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got "
                f"{render_mode!r}"
            )
        rows = text.strip("\n").split("\n")
        width = max(len(r) for r in rows)
        grid = [r.ljust(width, "w") for r in rows]
        bad = {c for r in grid for c in r} - set("w# .SG")
        if bad:
            raise ValueError(
                f"map may contain only 'w'/'#' (wall), ' '/'.' (free), 'S', 'G'; "
                f"found {sorted(bad)}"
            )
        self.map_text = "\n".join(grid)
        self.shape = (len(grid), width)
        self.walls = np.array([[c in "w#" for c in r] for r in grid], dtype=bool)
        cells = [(i, j) for i in range(self.shape[0]) for j in range(width) if not self.walls[i, j]]
        if not cells:
            raise ValueError("map has no free cell")
        self._cells = cells
        self._index = {c: k for k, c in enumerate(cells)}
        self.n_states = len(cells)
        self.failure_prob = float(failure_prob)
        marks = {ch: (i, j) for i, r in enumerate(grid) for j, ch in enumerate(r) if ch in "SG"}
        self.start_state = self._as_state(
            start if start is not None else marks.get("S", cells[0]), "start"
        )
        g = goal if goal is not None else marks.get("G")
        self.goal_state = None if g is None else self._as_state(g, "goal")
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(self.n_states)
        self.action_space = spaces.Discrete(4)
        # successor tables
        succ = np.empty((self.n_states, 4), dtype=np.int64)
        nbrs: list[list[int]] = []
        for s, (i, j) in enumerate(cells):
            free = []
            for a, (di, dj) in enumerate(_MOVES):
                c = (i + di, j + dj)
                ok = 0 <= c[0] < self.shape[0] and 0 <= c[1] < width and not self.walls[c]
                succ[s, a] = self._index[c] if ok else s
                if ok:
                    free.append(self._index[c])
            nbrs.append(free if free else [s])
        self._succ = succ.tolist()
        self._nbrs = nbrs
        self._state = self.start_state

    # --- helpers -------------------------------------------------------------------------
    def _as_state(self, x: int | tuple[int, int] | Any, name: str) -> int:
        if isinstance(x, tuple):
            if tuple(x) not in self._index:
                raise ValueError(f"{name} {x} is not a free cell of the map")
            return self._index[tuple(x)]
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
            raise TypeError(f"{name} must be a state id or a (row, col) tuple, got {x!r}")
        if not 0 <= int(x) < self.n_states:
            raise ValueError(f"{name} must be a state id in [0, {self.n_states}), got {x}")
        return int(x)

    def cell(self, state: int) -> tuple[int, int]:
        """``(row, col)`` of a state id."""
        return self._cells[int(state)]

    def state(self, row: int, col: int) -> int:
        """State id of a free cell."""
        return self._index[(row, col)]

    def set_goal(self, goal: int | tuple[int, int] | None) -> None:
        """Change the goal (``None`` removes it); works through ``VecEnv.env_method``."""
        self.goal_state = None if goal is None else self._as_state(goal, "goal")

    def transition_matrix(self) -> np.ndarray:
        """Exact dynamics ``P[s, a, s']`` of shape ``(n_states, 4, n_states)``.

        The goal is not absorbing here: ``P`` describes one move from any state.
        """
        P = np.zeros((self.n_states, 4, self.n_states))
        p = self.failure_prob
        for s in range(self.n_states):
            nb = self._nbrs[s]
            for a in range(4):
                P[s, a, self._succ[s][a]] += 1.0 - p
                for t in nb:
                    P[s, a, t] += p / len(nb)
        return P

    def tabular_description(self) -> dict[str, Any]:
        """Reward, terminal states and start of the current task, beside :meth:`transition_matrix`.

        What ``smile_sb3.engine.TabularWorld.from_env`` reads: reward 1 on arrival at the goal
        (and termination there), the fixed start state; no goal: no reward, no termination.

        Example:
            >>> d = FourRoomEnv(goal=103).tabular_description()
            >>> float(d["reward"][103]), bool(d["terminal"][103]), d["start"]
            (1.0, True, 0)
        """
        reward = np.zeros(self.n_states)
        terminal = np.zeros(self.n_states, dtype=bool)
        if self.goal_state is not None:
            reward[self.goal_state] = 1.0
            terminal[self.goal_state] = True
        return {"reward": reward, "terminal": terminal, "start": self.start_state}

    # --- gym API -------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        super().reset(seed=seed)
        self._state = self.start_state
        if options and "start" in options:
            self._state = self._as_state(options["start"], "options['start']")
        return np.int64(self._state), {}

    def step(self, action: Any) -> tuple[np.int64, SupportsFloat, bool, bool, dict[str, Any]]:
        a = int(action)
        if not 0 <= a < 4:
            raise ValueError(f"action must be in [0, 4), got {action!r}")
        rng = self.np_random
        if self.failure_prob > 0.0 and rng.random() < self.failure_prob:
            nb = self._nbrs[self._state]
            s = nb[int(rng.integers(len(nb)))] if len(nb) > 1 else nb[0]
        else:
            s = self._succ[self._state][a]
        self._state = s
        done = s == self.goal_state
        return np.int64(s), 1.0 if done else 0.0, done, False, {}

    def render(self) -> str | np.ndarray | None:  # type: ignore[override]
        if self.render_mode == "ansi":
            return self._ansi()
        if self.render_mode == "rgb_array":
            return self._rgb()
        return None

    def _ansi(self) -> str:
        out = []
        for i in range(self.shape[0]):
            row = []
            for j in range(self.shape[1]):
                if self.walls[i, j]:
                    row.append("#")
                    continue
                s = self._index[(i, j)]
                row.append("A" if s == self._state else "G" if s == self.goal_state else ".")
            out.append("".join(row))
        return "\n".join(out) + "\n"

    def _rgb(self, scale: int = 16) -> np.ndarray:
        img = np.empty((*self.shape, 3), dtype=np.uint8)
        img[self.walls] = _COLORS["wall"]
        img[~self.walls] = _COLORS["free"]
        img[self.cell(self.start_state)] = _COLORS["start"]
        if self.goal_state is not None:
            img[self.cell(self.goal_state)] = _COLORS["goal"]
        img[self.cell(self._state)] = _COLORS["agent"]
        return np.kron(img, np.ones((scale, scale, 1), dtype=np.uint8))

    def grid_values(self, values: np.ndarray, fill: float = np.nan) -> np.ndarray:
        """Lay a per-state vector out on the map: shape ``self.shape``, walls = ``fill``."""
        v = np.asarray(values, dtype=np.float64).ravel()
        if v.size != self.n_states:
            raise ValueError(f"values must have {self.n_states} entries, got {v.size}")
        out = np.full(self.shape, fill)
        for s, c in enumerate(self._cells):
            out[c] = v[s]
        return out
