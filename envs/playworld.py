"""The Playworld of the SMILe paper (Bonarini, Lazaric & Restelli, SAB 2006, §4.2).

See :class:`PlayworldEnv` for the environment card.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ACTION_NAMES", "EVENT_NAMES", "PlayworldEnv"]

#: Action names, indexed by action id.
ACTION_NAMES: tuple[str, ...] = ("turn left", "turn right", "move ahead")
#: The salient events of the paper, as they appear in ``info["events"]``.
EVENT_NAMES: tuple[str, ...] = ("light_on", "light_off", "door_open", "door_close", "charge")

TURN_LEFT, TURN_RIGHT, MOVE_AHEAD = 0, 1, 2
NORTH, EAST, SOUTH, WEST = 0, 1, 2, 3
_DIRECTIONS: tuple[str, ...] = ("north", "east", "south", "west")
_DELTAS: tuple[tuple[int, int], ...] = ((0, -1), (1, 0), (0, 1), (-1, 0))  # (dx, dy); y grows down
DOOR_CLOSED, DOOR_OPEN, DOOR_UNKNOWN = 0, 1, 2

# What lies ahead of a cell in a direction (precomputed per (x, y, orientation)).
_FREE, _WALL, _LIGHT_PANEL, _DOOR_PANEL, _DOOR = 0, 1, 2, 3, 4

_TASKS: tuple[int, ...] = (1, 2, 3, 4, 5)
_NO_EVENTS: tuple[str, ...] = ()

# The true state (x, y, orientation, light, door, charge); door 0 closed / 1 open, even in the dark.
_State = tuple[int, int, int, int, int, int]


def _is_int(value: object) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


class PlayworldEnv(gym.Env[np.ndarray, np.int64]):
    """Two rooms, a door, a light panel, a door panel and a charger (SMILe paper, §4.2).

    **Description.** An abstraction of a robot's playroom, after Stout, Konidaris & Barto (2005)
    as used by the SMILe paper. Two rooms of ``room_size`` cells lie side by side, separated by a
    wall column with one door cell. The left room holds the light panel (switches the light on
    and off) and the door panel (opens and closes the door); the right room holds the charger.
    The animat starts at a random cell of the left room, facing a random direction, with the light
    off and the door closed. In the dark every action fails with probability
    ``dark_failure_prob`` (a failed action changes nothing), the door's status is not perceived
    and the door panel does nothing. With the light on, actions always succeed, so the animat can
    open the door, go to the other room and charge. The default map (``ansi`` render at reset;
    ``L`` light panel, ``P`` door panel, ``D`` closed door, ``d`` open door, ``C`` charger,
    ``^ > v <`` the animat; here ``reset(seed=0)``)::

        #############
        #.....P.....#
        #.....#.....#
        L.....D.....#
        #.....#.....#
        #.v...#....C#
        #############
        light off, door closed (not perceived), charge 0/1, task None

    Coordinates ``(x, y)`` exclude the outer wall: ``x`` runs over the columns from 0 (left room,
    west wall side) to ``2 * width`` (right room, east wall side), the wall column is
    ``x = width``, and ``y`` runs over the rows from 0 (top) to ``height - 1``. With the default
    5 x 5 rooms: left room ``x`` 0..4, door cell ``(5, 2)``, right room ``x`` 6..10; light panel on
    the west wall, faced from ``(0, 2)`` looking west; door panel on the dividing wall, faced from
    ``(4, 0)`` looking east; charger on ``(10, 4)``, the lower-right corner of the right room.

    **Action space** ``Discrete(3)``:

    ===  ==========  ==============================================================
    id   action      effect (when it does not fail)
    ===  ==========  ==============================================================
    0    turn left   orientation rotates counter-clockwise (north -> west)
    1    turn right  orientation rotates clockwise (north -> east)
    2    move ahead  one cell forward; into a wall, a panel or the closed door the
                     animat stays put; facing a panel it toggles the panel instead
                     (the door panel only with the light on); moving onto the
                     charger fills the charge
    ===  ==========  ==============================================================

    **Observation** ``MultiDiscrete([2 * width + 1, height, 4, 2, 3, charge_levels])``, int64:
    ``[x, y, orientation, light, door, charge]`` with orientation 0 north, 1 east, 2 south,
    3 west; light 0 off, 1 on; door 0 closed, 1 open, 2 unknown (always 2 in the dark); charge
    ``0 .. charge_levels - 1`` (the last level is *full*). The observation hides the door in the
    dark, so it is not the full state: the **true state** ``[x, y, orientation, light, door,
    charge]`` has door 0 closed / 1 open even in the dark, with
    ``true_state_nvec = [2 * width + 1, height, 4, 2, 2, charge_levels]``.
    :meth:`transition_matrix` is over true states; :meth:`observation_of` and
    :meth:`observation_ids` map true states to observations. A tabular learner indexes the
    observation (mixed radix, ``np.ravel_multi_index(obs, nvec)``, as ``StateIndexer`` does).

    **Info.** ``info["events"]`` lists the salient events of this step, in the order they
    happened (at most one per step on the default map): ``"light_on"`` / ``"light_off"`` when the
    light changes, ``"door_open"`` / ``"door_close"`` when the door changes, ``"charge"`` when the
    charge level rises to full on the charger. An event fires exactly when its state variable
    changes: moving onto the charger with a full charge is no ``"charge"`` event, and pressing
    the door panel in the dark is no event (the door stays as it was). Charge decay (see
    ``charge_decay_prob``) is not a salient event. ``info["task"]`` is the current task.

    **Rewards.** ``task=None`` (self-development): always 0. ``task`` 1..5 (the paper's stage
    two): 1 on the step that completes the task, 0 otherwise. "Charged" means the charge level is
    full; since the charge starts below full and only the charger fills it, that is the
    Markov progress flag "has charged in this episode" (with decay on, it means "is charged").
    Completion is checked on the true state after each step:

    ====  ========================================================  =========================
    task  paper                                                     completed when
    ====  ========================================================  =========================
    1     charge                                                    charged
    2     charge, move to upper left corner of right room           charged, at (width+1, 0)
    3     charge, move to upper left corner of left room            charged, at (0, 0)
    4     charge, move to left room and close the door              charged, in the left
                                                                    room, door closed
    5     charge, move to left room, close the door, switch the     as 4, and light off
          light off
    ====  ========================================================  =========================

    In an episode run from reset, task 5 can only end on a step that switches the light off
    (the door cannot change in the dark); the door was visible right before it, so the reward is
    a function of the observation and action of that step. :meth:`set_task` switches the task
    between (or during) episodes without touching the learner; it takes effect on the next step
    (if the state already completes the new task, that step is rewarded and terminates).

    **Termination.** ``task=None``: never terminates (wrap it in a ``TimeLimit``; registration
    uses ``max_episode_steps=500``). ``task`` 1..5: terminates on completion.

    **Registered configurations.** ``smile_sb3/Playworld-v0``: the defaults below, task
    ``None``, ``max_episode_steps=500``. Pass ``task=k`` to ``gym.make`` for stage two.

    **Facts vs inference.** From the paper: two rooms with a door between them; light panel and
    door panel in the left room, the light panel switching the light and the door panel the door;
    a charger reached by opening the door and going to the other room (so in the right room);
    the perception of light, door, charge level and position (x, y, orientation); the random
    start in the left room with the light off; failure probability 0.2 of every action in the
    dark, door not perceived and door panel inactive in the dark, no failure with the light on;
    the actions turn left, turn right, move ahead; the five salient events; the five tasks.
    Our inference, each a parameter with the default in brackets: room size [5 x 5] and door row
    [middle]; the panel positions, mounted on walls and toggled by moving ahead while facing
    them [light: west wall, middle row; door: dividing wall, top row]; the charger cell and that
    charging happens on moving onto it [lower-right corner of the right room]; the number of
    charge levels [2: low, full], the starting charge [0] and decay [none]; the initial door
    [closed]. Also ours, not parameters: a failed action changes nothing; the start orientation
    is uniform; the light is perceived as on/off; the door in the dark is observed as
    "unknown"; the tasks' completion predicates above; ``max_episode_steps=500``.

    Args:
        task: Extrinsic task 1..5 as above, or ``None`` for no extrinsic reward.
        room_size: ``(width, height)`` of each of the two rooms, in cells (each >= 2).
        door_row: Row ``y`` of the door cell in the dividing wall; ``None``: ``height // 2``.
        light_panel: ``(x, y, facing)``: the left-room cell from which the animat, facing the wall
            in direction ``facing`` ("north", "east", "south", "west" or 0..3), toggles the light
            by moving ahead. ``None``: ``(0, height // 2, "west")``.
        door_panel: ``(x, y, facing)`` of the door panel, as for ``light_panel``.
            ``None``: ``(width - 1, 0, "east")``.
        charger: ``(x, y)`` of the charger, a right-room cell.
            ``None``: ``(2 * width, height - 1)``.
        charge_levels: Number of charge levels (>= 2); the last one is full.
        initial_charge: Charge level at reset, ``0 .. charge_levels - 2`` (below full, so that
            "charged" can be read from the charge level).
        charge_decay_prob: Probability per step that the charge drops one level (not on a step
            that charged, never below 0). 0 disables decay.
        dark_failure_prob: Probability that an action fails (changes nothing) in the dark.
        door_initially_open: Door state at reset.
        render_mode: ``None``, ``"ansi"`` (text) or ``"rgb_array"`` (uint8 image).

    Raises:
        TypeError: An argument has the wrong type.
        ValueError: An argument has an invalid value.

    Example:
        >>> env = PlayworldEnv(task=1)
        >>> obs, info = env.reset(seed=0)
        >>> obs.tolist()[3:], info["events"]  # light off, door unknown, charge low
        ([0, 2, 0], [])
        >>> env.set_state([0, 2, WEST, 0, DOOR_CLOSED, 0])  # facing the light panel
        >>> for _ in range(20):  # in the dark the press may fail
        ...     obs, reward, terminated, truncated, info = env.step(2)
        ...     if info["events"]:
        ...         break
        >>> info["events"], env.describe_state(obs)
        (['light_on'], 'at (0, 2) facing the light panel, light on, door closed, charge low')
        >>> P = env.transition_matrix()  # P[s, a, s'] over true-state ids
        >>> P.shape, bool(np.allclose(P.sum(axis=2), 1.0))
        ((1760, 3, 1760), True)
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}
    task_kwargs = ("task", "render_mode")
    """Arguments that set the task, not the dynamics (see
    :meth:`smile_sb3.OptionSet.check_env`)."""

    #: Side of one grid cell in ``rgb_array`` renders, in pixels.
    cell_pixels: ClassVar[int] = 16

    def __init__(
        self,
        task: int | None = None,
        room_size: tuple[int, int] = (5, 5),
        door_row: int | None = None,
        light_panel: tuple[int, int, str | int] | None = None,
        door_panel: tuple[int, int, str | int] | None = None,
        charger: tuple[int, int] | None = None,
        charge_levels: int = 2,
        initial_charge: int = 0,
        charge_decay_prob: float = 0.0,
        dark_failure_prob: float = 0.2,
        door_initially_open: bool = False,
        render_mode: str | None = None,
    ) -> None:
        self._check_task(task)
        width, height = self._check_room_size(room_size)
        if door_row is None:
            door_row = height // 2
        if not _is_int(door_row) or not 0 <= door_row < height:
            raise ValueError(
                f"door_row must be an int in 0..{height - 1} (a row of the dividing wall), got "
                f"{door_row!r}; pass None for the middle row."
            )
        self._width, self._height, self._door_row = width, height, int(door_row)
        self._n_cols = 2 * width + 1

        self._light_panel = self._check_panel(
            "light_panel", (0, height // 2, "west") if light_panel is None else light_panel
        )
        self._door_panel = self._check_panel(
            "door_panel", (width - 1, 0, "east") if door_panel is None else door_panel
        )
        if self._light_panel == self._door_panel:
            raise ValueError(
                f"light_panel and door_panel must differ, both are {light_panel!r}; "
                "mount them on different walls or cells."
            )
        self._charger = self._check_charger((2 * width, height - 1) if charger is None else charger)

        if not _is_int(charge_levels) or charge_levels < 2:
            raise ValueError(
                f"charge_levels must be an int >= 2 (the last level is full), got "
                f"{charge_levels!r}."
            )
        self._full = int(charge_levels) - 1
        if not _is_int(initial_charge) or not 0 <= initial_charge < self._full:
            raise ValueError(
                f"initial_charge must be an int in 0..{self._full - 1} (below full charge "
                f"{self._full}, so that 'charged' can be read from the charge level), got "
                f"{initial_charge!r}."
            )
        self._initial_charge = int(initial_charge)
        self._decay = self._check_prob("charge_decay_prob", charge_decay_prob)
        self._dark_fail = self._check_prob("dark_failure_prob", dark_failure_prob)
        if not isinstance(door_initially_open, (bool, np.bool_)):
            raise TypeError(
                f"door_initially_open must be a bool, got {door_initially_open!r} "
                f"({type(door_initially_open).__name__})."
            )
        self._door_initially_open = bool(door_initially_open)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got "
                f"{render_mode!r}."
            )
        self.render_mode = render_mode
        self._task = task
        self._outcomes: list[tuple[int, int, float, tuple[str, ...]]] | None = None

        self.action_space = spaces.Discrete(3)
        self._obs_nvec = np.array([self._n_cols, height, 4, 2, 3, self._full + 1], dtype=np.int64)
        self.observation_space = spaces.MultiDiscrete(self._obs_nvec.copy())
        self._true_nvec = np.array([self._n_cols, height, 4, 2, 2, self._full + 1], dtype=np.int64)

        # What lies ahead of each (x, y, orientation): nested lists for fast scalar lookup.
        self._ahead: list[list[list[int]]] = [
            [[self._ahead_kind(x, y, o) for o in range(4)] for y in range(height)]
            for x in range(self._n_cols)
        ]
        self._free = np.zeros((self._n_cols, height), dtype=bool)
        self._free[:width, :] = True
        self._free[width + 1 :, :] = True
        self._free[width, self._door_row] = True
        self._backgrounds = self._make_backgrounds()

        # (x, y, orientation, light, door, charge); set properly by reset().
        self._state: _State = (0, 0, NORTH, 0, int(self._door_initially_open), initial_charge)

    # ------------------------------------------------------------------ validation helpers
    @staticmethod
    def _check_task(task: object) -> None:
        if task is not None and (not _is_int(task) or task not in _TASKS):
            raise ValueError(
                f"task must be None (no extrinsic reward) or one of {list(_TASKS)}, got {task!r}."
            )

    @staticmethod
    def _check_room_size(room_size: object) -> tuple[int, int]:
        if (
            not isinstance(room_size, (tuple, list))
            or len(room_size) != 2
            or not all(_is_int(v) for v in room_size)
        ):
            raise TypeError(f"room_size must be a (width, height) pair of ints, got {room_size!r}.")
        width, height = int(room_size[0]), int(room_size[1])
        if width < 2 or height < 2:
            raise ValueError(
                f"room_size must have width and height >= 2, got {room_size!r}; the rooms need "
                "space for the panels and the charger."
            )
        return width, height

    @staticmethod
    def _check_prob(name: str, value: Any) -> float:
        if not _is_real(value):
            raise TypeError(f"{name} must be a float in [0, 1], got {value!r}.")
        prob = float(value)
        if not 0.0 <= prob <= 1.0:
            raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}.")
        return prob

    def _check_panel(self, name: str, panel: object) -> tuple[int, int, int]:
        if (
            not isinstance(panel, (tuple, list))
            or len(panel) != 3
            or not _is_int(panel[0])
            or not _is_int(panel[1])
        ):
            raise TypeError(
                f"{name} must be an (x, y, facing) triple with int x, y and facing one of "
                f"{list(_DIRECTIONS)} or 0..3, got {panel!r}."
            )
        x, y, facing = int(panel[0]), int(panel[1]), panel[2]
        if isinstance(facing, str) and facing.lower() in _DIRECTIONS:
            o = _DIRECTIONS.index(facing.lower())
        elif _is_int(facing) and 0 <= int(facing) < 4:
            o = int(facing)
        else:
            raise ValueError(
                f"{name} facing must be one of {list(_DIRECTIONS)} or 0..3, got {facing!r}."
            )
        if not (0 <= x < self._width and 0 <= y < self._height):
            raise ValueError(
                f"{name} cell must lie in the left room (x in 0..{self._width - 1}, y in "
                f"0..{self._height - 1}), as in the paper, got {panel!r}."
            )
        dx, dy = _DELTAS[o]
        nx, ny = x + dx, y + dy
        if 0 <= ny < self._height and 0 <= nx < self._width:
            raise ValueError(
                f"{name} must face a wall of the left room (panels are mounted on walls), but "
                f"{panel!r} faces the free cell ({nx}, {ny}); pick a cell on the room's edge "
                "facing outwards."
            )
        if nx == self._width and ny == self._door_row:
            raise ValueError(
                f"{name} {panel!r} faces the door cell ({nx}, {ny}); mount it on a wall instead."
            )
        return x, y, o

    def _check_charger(self, charger: object) -> tuple[int, int]:
        if (
            not isinstance(charger, (tuple, list))
            or len(charger) != 2
            or not all(_is_int(v) for v in charger)
        ):
            raise TypeError(f"charger must be an (x, y) pair of ints, got {charger!r}.")
        x, y = int(charger[0]), int(charger[1])
        if not (self._width < x < self._n_cols and 0 <= y < self._height):
            raise ValueError(
                f"charger must be a cell of the right room (x in {self._width + 1}.."
                f"{self._n_cols - 1}, y in 0..{self._height - 1}), as in the paper, got "
                f"{charger!r}."
            )
        return x, y

    def _ahead_kind(self, x: int, y: int, o: int) -> int:
        if (x, y, o) == self._light_panel:
            return _LIGHT_PANEL
        if (x, y, o) == self._door_panel:
            return _DOOR_PANEL
        dx, dy = _DELTAS[o]
        nx, ny = x + dx, y + dy
        if not (0 <= nx < self._n_cols and 0 <= ny < self._height):
            return _WALL
        if nx == self._width:
            return _DOOR if ny == self._door_row else _WALL
        return _FREE

    # ------------------------------------------------------------------ properties
    @property
    def task(self) -> int | None:
        """The current extrinsic task (1..5), or ``None`` for no extrinsic reward."""
        return self._task

    @property
    def true_state_nvec(self) -> np.ndarray:
        """Radices of the true state ``[x, y, orientation, light, door, charge]``, shape (6,)."""
        return self._true_nvec.copy()

    @property
    def n_true_states(self) -> int:
        """Number of true-state ids, ``prod(true_state_nvec)`` (unreachable ones included)."""
        return int(np.prod(self._true_nvec))

    @property
    def state(self) -> np.ndarray:
        """A copy of the current true state ``[x, y, orientation, light, door, charge]``."""
        return np.array(self._state, dtype=np.int64)

    @property
    def layout(self) -> dict[str, Any]:
        """The resolved map: room size, door cell, panels ``(x, y, facing)`` and charger."""
        return {
            "room_size": (self._width, self._height),
            "door": (self._width, self._door_row),
            "light_panel": (*self._light_panel[:2], _DIRECTIONS[self._light_panel[2]]),
            "door_panel": (*self._door_panel[:2], _DIRECTIONS[self._door_panel[2]]),
            "charger": self._charger,
        }

    # ------------------------------------------------------------------ task switching
    def set_task(self, task: int | None) -> None:
        """Switch the extrinsic task without resetting anything; effective from the next step.

        Reachable through wrappers with ``env.get_wrapper_attr("set_task")(task)`` and through
        SB3 vector envs with ``vec_env.env_method("set_task", task)``.

        Args:
            task: 1..5, or ``None`` for no extrinsic reward.

        Raises:
            ValueError: ``task`` is not ``None`` or one of 1..5.

        Example:
            >>> env = PlayworldEnv()  # no task: no reward
            >>> _ = env.reset(seed=0)
            >>> env.set_state([10, 3, SOUTH, 1, DOOR_OPEN, 0])  # above the charger, light on
            >>> env.set_task(1)  # task 1: charge
            >>> obs, reward, terminated, truncated, info = env.step(MOVE_AHEAD)
            >>> info["events"], reward, terminated, info["task"]
            (['charge'], 1.0, True, 1)
        """
        self._check_task(task)
        self._task = task

    def task_completed(self, state: Sequence[int] | np.ndarray | None = None) -> bool:
        """Whether the true ``state`` (default: the current one) completes the current task."""
        s = self._state if state is None else self._validated_state(state)
        return self._done(s)

    def _done(self, s: _State) -> bool:
        task = self._task
        if task is None or s[5] != self._full:
            return False
        if task == 1:
            return True
        if task == 2:
            return s[0] == self._width + 1 and s[1] == 0
        if task == 3:
            return s[0] == 0 and s[1] == 0
        in_left_closed = s[0] < self._width and s[4] == DOOR_CLOSED
        if task == 4:
            return in_left_closed
        return in_left_closed and s[3] == 0

    # ------------------------------------------------------------------ dynamics
    def _effect(self, s: _State, action: int) -> tuple[_State, tuple[str, ...]]:
        """The outcome of a successful ``action`` in true state ``s`` (no failure, no decay)."""
        x, y, o, light, door, charge = s
        if action == TURN_LEFT:
            return (x, y, (o + 3) % 4, light, door, charge), _NO_EVENTS
        if action == TURN_RIGHT:
            return (x, y, (o + 1) % 4, light, door, charge), _NO_EVENTS
        kind = self._ahead[x][y][o]
        if kind == _WALL:
            return s, _NO_EVENTS
        if kind == _LIGHT_PANEL:
            return (x, y, o, 1 - light, door, charge), (("light_off",) if light else ("light_on",))
        if kind == _DOOR_PANEL:
            if not light:  # the door panel is deactivated in the dark
                return s, _NO_EVENTS
            return (x, y, o, light, 1 - door, charge), (("door_close",) if door else ("door_open",))
        if kind == _DOOR and not door:
            return s, _NO_EVENTS
        dx, dy = _DELTAS[o]
        x, y = x + dx, y + dy
        if (x, y) == self._charger and charge != self._full:
            return (x, y, o, light, door, self._full), ("charge",)
        return (x, y, o, light, door, charge), _NO_EVENTS

    def _validated_state(self, state: Sequence[int] | np.ndarray) -> _State:
        arr = np.asarray(state)
        if arr.shape != (6,) or not np.issubdtype(arr.dtype, np.integer):
            raise ValueError(
                f"state must be 6 ints [x, y, orientation, light, door, charge], got {state!r}."
            )
        if np.any(arr < 0) or np.any(arr >= self._true_nvec):
            raise ValueError(
                f"state {arr.tolist()} is out of range; each entry must be below "
                f"true_state_nvec = {self._true_nvec.tolist()}."
            )
        if not self._free[arr[0], arr[1]]:
            raise ValueError(
                f"state {arr.tolist()} puts the animat inside a wall at ({arr[0]}, {arr[1]}); "
                "use a free cell."
            )
        values = [int(v) for v in arr]
        return (values[0], values[1], values[2], values[3], values[4], values[5])

    def set_state(self, state: Sequence[int] | np.ndarray) -> None:
        """Put the environment in true state ``[x, y, orientation, light, door, charge]``.

        For tests and planners; the episode's step counting (e.g. ``TimeLimit``) is unaffected.

        Raises:
            ValueError: ``state`` is malformed, out of range or inside a wall.
        """
        self._state = self._validated_state(state)

    def observation_of(self, state: Sequence[int] | np.ndarray) -> np.ndarray:
        """The observation of a true state: the door becomes 2 (unknown) in the dark.

        Args:
            state: True state ``[x, y, orientation, light, door, charge]``, shape (6,).

        Returns:
            Observation, int64 array of shape (6,).
        """
        obs = np.array(state, dtype=np.int64).reshape(6)
        if obs[3] == 0:
            obs[4] = DOOR_UNKNOWN
        return obs

    def observation_ids(self) -> np.ndarray:
        """Observation id of every true-state id.

        Returns:
            int64 array of shape (n_true_states,): entry ``t`` is
            ``np.ravel_multi_index(observation_of(np.unravel_index(t, true_state_nvec)), nvec)``.
        """
        states = np.array(np.unravel_index(np.arange(self.n_true_states), self._true_nvec))
        states[4] = np.where(states[3] == 0, DOOR_UNKNOWN, states[4])
        return np.ravel_multi_index(tuple(states), self._obs_nvec).astype(np.int64)

    def transition_matrix(self, sparse: bool = False) -> Any:
        """Exact dynamics over true states, the same for every task.

        States are flat true-state ids, ``np.ravel_multi_index(state, true_state_nvec)`` with
        ``state = [x, y, orientation, light, door, charge]`` (x most significant). Ids whose
        position is inside a wall are never reached; their rows are self-loops so that every row
        sums to 1. Map ids to observation ids with :meth:`observation_ids`.

        Args:
            sparse: return a ``scipy.sparse.csr_array`` of shape ``(n_true_states * 3,
                n_true_states)`` (row ``s * 3 + a``) instead of the dense array.

        Returns:
            Dense float64 array ``P`` of shape (n_true_states, 3, n_true_states) with
            ``P[s, a, s'] = Pr(s' | s, a)``; 1760 states on the default map (74 MB). With
            ``sparse=True``, the same as CSR (about 0.1 MB).

        Example:
            >>> env = PlayworldEnv(room_size=(2, 2))  # a small map: 320 true states
            >>> P = env.transition_matrix()
            >>> P.shape, bool(np.allclose(P.sum(axis=2), 1.0))
            ((320, 3, 320), True)
            >>> s = np.ravel_multi_index([0, 0, EAST, 0, DOOR_CLOSED, 0], env.true_state_nvec)
            >>> s2 = np.ravel_multi_index([1, 0, EAST, 0, DOOR_CLOSED, 0], env.true_state_nvec)
            >>> float(P[s, MOVE_AHEAD, s2]), float(P[s, MOVE_AHEAD, s])  # in the dark: 20% fail
            (0.8, 0.2)
            >>> env.transition_matrix(sparse=True).shape
            (960, 320)
        """
        import scipy.sparse as sp

        n = self.n_true_states
        rows: list[int] = []
        cols: list[int] = []
        vals: list[float] = []
        for row, col, prob, _events in self._transitions():
            rows.append(row)
            cols.append(col)
            vals.append(prob)
        P = sp.csr_array((vals, (rows, cols)), shape=(n * 3, n))  # duplicates are summed
        if sparse:
            return P
        return P.toarray().reshape(n, 3, n)

    def transition_events(self) -> dict[str, Any]:
        """The salient events of each transition of :meth:`transition_matrix`: ``{name:
        counts}``, ``counts`` a ``scipy.sparse.csr_array`` of shape ``(n_true_states * 3,
        n_true_states)`` (row ``s * 3 + a``) holding 1 where a step ``s --a--> s'`` reports
        ``name`` in ``info["events"]`` (what ``smile_sb3.engine.TabularWorld.from_env`` reads,
        so that the compiled engine's babbling counts the events as the env reports them).

        Example:
            >>> env = PlayworldEnv()
            >>> ev = env.transition_events()
            >>> sorted(ev), int(ev["light_on"].sum()) == int(ev["light_off"].sum())
            (['charge', 'door_close', 'door_open', 'light_off', 'light_on'], True)
        """
        import scipy.sparse as sp

        n = self.n_true_states
        found: dict[str, tuple[list[int], list[int]]] = {name: ([], []) for name in EVENT_NAMES}
        for row, col, _prob, events in self._transitions():
            for name in events:
                found[name][0].append(row)
                found[name][1].append(col)
        return {
            name: sp.csr_array((np.ones(len(r)), (r, c)), shape=(n * 3, n))
            for name, (r, c) in found.items()
        }

    def _transitions(self) -> list[tuple[int, int, float, tuple[str, ...]]]:
        """Every outcome ``(row s * 3 + a, next state, probability, events)`` of every true
        state and action, in the order :meth:`transition_matrix` sums them (made once: the
        dynamics do not change with the task)."""
        if self._outcomes is None:
            self._outcomes = list(self._each_transition())
        return self._outcomes

    def _each_transition(self) -> Any:
        nvec = tuple(int(v) for v in self._true_nvec)
        for sid, idx in enumerate(np.ndindex(*nvec)):
            s: _State = idx
            if not self._free[s[0], s[1]]:
                for a in range(3):
                    yield sid * 3 + a, sid, 1.0, _NO_EVENTS
                continue
            p_fail = self._dark_fail if s[3] == 0 else 0.0
            for a in range(3):
                nxt, events = self._effect(s, a)
                outcomes = (
                    (p_fail, s, False, _NO_EVENTS),
                    (1.0 - p_fail, nxt, "charge" in events, events),
                )
                for prob, s2, charged, evs in outcomes:
                    if prob == 0.0:
                        continue
                    if self._decay > 0.0 and s2[5] > 0 and not charged:
                        low = (*s2[:5], s2[5] - 1)
                        yield (
                            sid * 3 + a,
                            int(np.ravel_multi_index(low, nvec)),
                            (prob * self._decay),
                            evs,
                        )
                        prob *= 1.0 - self._decay
                    yield sid * 3 + a, int(np.ravel_multi_index(s2, nvec)), prob, evs

    def tabular_description(self) -> dict[str, Any]:
        """Reward, terminal states, start and observations of the current task, beside
        :meth:`transition_matrix` (what ``smile_sb3.engine.TabularWorld.from_env`` reads).

        Over true-state ids: reward 1 on arrival in a state that completes the task (and
        termination there; no task: none); the start distribution of :meth:`reset` (uniform
        over the left room's cells and the four orientations, light off, the initial door and
        charge); ``observation_ids`` (:meth:`observation_ids`) and ``n_observations``.

        Example:
            >>> d = PlayworldEnv(task=1).tabular_description()
            >>> int(d["terminal"].sum()) > 0, int((d["start"] > 0).sum()), d["n_observations"]
            (True, 100, 2640)
        """
        n = self.n_true_states
        nvec = tuple(int(v) for v in self._true_nvec)
        terminal = np.zeros(n, dtype=bool)
        if self._task is not None:
            for sid, idx in enumerate(np.ndindex(*nvec)):
                terminal[sid] = self._free[idx[0], idx[1]] and self._done(idx)
        start = np.zeros(n)
        door, charge = int(self._door_initially_open), self._initial_charge
        for x in range(self._width):
            for y in range(self._height):
                for o in range(4):
                    start[np.ravel_multi_index((x, y, o, 0, door, charge), nvec)] = 1.0 / (
                        self._width * self._height * 4
                    )
        return {
            "reward": terminal.astype(np.float64),
            "terminal": terminal,
            "start": start,
            "observation_ids": self.observation_ids(),
            "n_observations": int(np.prod(self._obs_nvec)),
        }

    # ------------------------------------------------------------------ Gymnasium API
    def _obs(self) -> np.ndarray:
        x, y, o, light, door, charge = self._state
        return np.array([x, y, o, light, door if light else DOOR_UNKNOWN, charge], dtype=np.int64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: random left-room cell and orientation, light off.

        Args:
            seed: Seeds ``self.np_random`` (Gymnasium convention).
            options: ``{"state": [x, y, orientation, light, door, charge]}`` starts from that
                true state instead; no other keys.

        Returns:
            ``(observation, {"events": [], "task": task})``.

        Raises:
            ValueError: Unknown option keys or an invalid ``options["state"]``.
        """
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(
                f"reset options may only contain 'state', got unknown keys {sorted(unknown)}."
            )
        if "state" in options:
            self._state = self._validated_state(options["state"])
        else:
            cell = int(self.np_random.integers(self._width * self._height))
            o = int(self.np_random.integers(4))
            self._state = (
                cell % self._width,
                cell // self._width,
                o,
                0,
                int(self._door_initially_open),
                self._initial_charge,
            )
        return self._obs(), {"events": [], "task": self._task}

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply one primitive action.

        Returns:
            ``(observation, reward, terminated, False, {"events": [...], "task": task})``.

        Raises:
            ValueError: ``action`` is not 0, 1 or 2.
        """
        if not _is_int(action):
            arr = np.asarray(action)
            if arr.size != 1 or not np.issubdtype(arr.dtype, np.integer):
                raise ValueError(f"action must be an int in 0..2, got {action!r}.")
            action = arr.item()
        a = int(action)
        if not 0 <= a < 3:
            raise ValueError(f"action must be an int in 0..2, got {action!r}.")
        s = self._state
        rng = self.np_random
        if s[3] == 0 and self._dark_fail > 0.0 and rng.random() < self._dark_fail:
            nxt, events = s, _NO_EVENTS
        else:
            nxt, events = self._effect(s, a)
        if self._decay > 0.0 and nxt[5] > 0 and "charge" not in events:
            if rng.random() < self._decay:
                nxt = (nxt[0], nxt[1], nxt[2], nxt[3], nxt[4], nxt[5] - 1)
        self._state = nxt
        done = self._done(nxt)
        return (
            self._obs(),
            1.0 if done else 0.0,
            done,
            False,
            {"events": list(events), "task": self._task},
        )

    # ------------------------------------------------------------------ description, rendering
    def describe_state(self, obs: Sequence[int] | np.ndarray) -> str:
        """A readable description of an observation.

        Args:
            obs: Observation ``[x, y, orientation, light, door, charge]``.

        Returns:
            E.g. ``"at (0, 2) facing the light panel, light off, door unknown, charge low"``.

        Raises:
            ValueError: ``obs`` is not in the observation space.

        Example:
            >>> env = PlayworldEnv()
            >>> env.describe_state([0, 2, WEST, 0, DOOR_UNKNOWN, 0])
            'at (0, 2) facing the light panel, light off, door unknown, charge low'
            >>> env.describe_state([10, 4, NORTH, 1, DOOR_OPEN, 1])
            'at (10, 4) on the charger facing north, light on, door open, charge full'
        """
        arr = np.asarray(obs)
        if (
            arr.shape != (6,)
            or not np.issubdtype(arr.dtype, np.integer)
            or arr not in (self.observation_space)
        ):
            raise ValueError(
                f"obs must be an observation [x, y, orientation, light, door, charge] within "
                f"nvec {self._obs_nvec.tolist()}, got {obs!r}."
            )
        x, y, o, light, door, charge = (int(v) for v in arr)
        if (x, y, o) == self._light_panel:
            facing = "facing the light panel"
        elif (x, y, o) == self._door_panel:
            facing = "facing the door panel"
        else:
            facing = f"facing {_DIRECTIONS[o]}"
        where = f"at ({x}, {y})"
        if (x, y) == self._charger:
            where += " on the charger"
        elif x == self._width:
            where += " in the doorway"
        door_word = ("closed", "open", "unknown")[door]
        if charge == self._full:
            charge_word = "full"
        elif charge == 0:
            charge_word = "low"
        else:
            charge_word = f"{charge}/{self._full}"
        return (
            f"{where} {facing}, light {'on' if light else 'off'}, door {door_word}, "
            f"charge {charge_word}"
        )

    def _wall_cell_of(self, panel: tuple[int, int, int]) -> tuple[int, int]:
        """Render-grid (column, row) of the wall cell a panel is mounted on."""
        dx, dy = _DELTAS[panel[2]]
        return panel[0] + dx + 1, panel[1] + dy + 1

    def _make_backgrounds(self) -> np.ndarray:
        """rgb backgrounds for each (light, door), shape (2, 2, H_px, W_px, 3), uint8."""
        rows, cols, c = self._height + 2, self._n_cols + 2, self.cell_pixels
        grid = np.zeros((2, 2, rows, cols, 3), dtype=np.uint8)
        grid[...] = (90, 90, 90)  # walls
        for light in (0, 1):
            floor = (235, 235, 220) if light else (60, 60, 80)
            grid[light, :, 1:-1, 1 : self._width + 1] = floor
            grid[light, :, 1:-1, self._width + 2 : -1] = floor
            grid[light, 0, self._door_row + 1, self._width + 1] = (140, 80, 30)  # closed door
            grid[light, 1, self._door_row + 1, self._width + 1] = floor
            col, row = self._wall_cell_of(self._light_panel)
            grid[light, :, row, col] = (250, 210, 0)
            col, row = self._wall_cell_of(self._door_panel)
            grid[light, :, row, col] = (40, 110, 230)
            grid[light, :, self._charger[1] + 1, self._charger[0] + 1] = (40, 180, 70)
        img = np.repeat(np.repeat(grid, c, axis=2), c, axis=3)
        # grid lines
        img[:, :, ::c, :, :] //= 2
        img[:, :, :, ::c, :] //= 2
        return img

    def _render_rgb(self) -> np.ndarray:
        x, y, o, light, door, _ = self._state
        img = self._backgrounds[light, door].copy()
        c = self.cell_pixels
        top, left = (y + 1) * c, (x + 1) * c
        q = c // 4
        img[top + q : top + c - q, left + q : left + c - q] = (220, 30, 30)
        dx, dy = _DELTAS[o]
        cy, cx = top + c // 2 + dy * q, left + c // 2 + dx * q
        img[cy - 2 : cy + 2, cx - 2 : cx + 2] = (255, 255, 255)
        return img

    def _render_ansi(self) -> str:
        x, y, o, light, door, charge = self._state
        rows = [["#"] * (self._n_cols + 2) for _ in range(self._height + 2)]
        for yy in range(self._height):
            for xx in range(self._n_cols):
                if self._free[xx, yy]:
                    rows[yy + 1][xx + 1] = "."
        rows[self._door_row + 1][self._width + 1] = "d" if door else "D"
        col, row = self._wall_cell_of(self._light_panel)
        rows[row][col] = "L"
        col, row = self._wall_cell_of(self._door_panel)
        rows[row][col] = "P"
        rows[self._charger[1] + 1][self._charger[0] + 1] = "C"
        rows[y + 1][x + 1] = "^>v<"[o]
        status = (
            f"light {'on' if light else 'off'}, door {'open' if door else 'closed'}"
            f"{'' if light else ' (not perceived)'}, charge {charge}/{self._full}, "
            f"task {self._task}"
        )
        return "\n".join("".join(r) for r in rows) + "\n" + status + "\n"

    def render(self) -> str | np.ndarray | None:
        """Render the true state: text for ``"ansi"``, an (H, W, 3) uint8 image for
        ``"rgb_array"`` (``(height + 2) * cell_pixels`` by ``(2 * width + 3) * cell_pixels``),
        ``None`` without a render mode."""
        if self.render_mode == "ansi":
            return self._render_ansi()
        if self.render_mode == "rgb_array":
            return self._render_rgb()
        return None
