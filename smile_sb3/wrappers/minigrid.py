"""MiniGrid (Farama's ``minigrid``) as a world SMILe indexes: its symbolic state, not its image.

MiniGrid observes through a ``Dict`` with the agent's 7x7 egocentric image, which
:class:`~smile_sb3.StateIndexer` rightly refuses. :class:`MiniGridState` replaces it by the
symbolic state the env keeps on ``env.unwrapped``: the agent's cell and direction, what it
carries, the doors (open / closed / locked), the boxes (closed / opened) and, optionally, where
the movable objects lie; only the parts that can change under the chosen actions. It also
fixes the layout (``fixed_layout=seed``), removes or moves the goal (``goal=False`` /
``goal=(x, y)``), reports what happened in ``info["events"]`` (``"pickup yellow key"``,
``"open yellow door"``, ...) and gets / sets the symbolic state (:meth:`MiniGridState.get_state`,
:meth:`MiniGridState.set_state`), so that a deterministic world can be enumerated state by state.

``minigrid`` is an optional dependency: ``pip install "smile-sb3[minigrid]"``. This module
imports it only when an adapter is made (:func:`require_minigrid`).
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding

from smile_sb3._validation import check_int

__all__ = [
    "ACTION_NAMES",
    "DEVELOP_MAX_STEPS",
    "MINIGRID_EXTRA",
    "MiniGridState",
    "is_minigrid_id",
    "make_minigrid",
    "plot_minigrid_states",
    "require_minigrid",
]

MINIGRID_EXTRA = 'pip install "smile-sb3[minigrid]"'
"""How to install the optional dependency (named in every missing-``minigrid`` error)."""

ACTION_NAMES = ("left", "right", "forward", "pickup", "drop", "toggle", "done")
"""MiniGrid's actions, by their ids 0-6 (``minigrid.core.actions.Actions``)."""

_ACTION_SETS = {"navigation": (0, 1, 2), "all": tuple(range(7))}
_PICKUP, _DROP, _TOGGLE = 3, 4, 5
_DOOR_STATES = ("open", "closed", "locked")  # MiniGrid's own door encoding: 0, 1, 2

DEVELOP_MAX_STEPS = 1000
"""MiniGrid's step cap in :func:`make_minigrid` ``(develop=True)`` (MiniGrid's own caps, e.g.
100 steps in FourRooms, would cut babbling episodes short); the episode length of
``smile_sb3/FourRoom-v0``."""

_PREFIXES = ("MiniGrid-", "BabyAI-")


def require_minigrid() -> Any:
    """Import ``minigrid`` (which registers its env ids) or raise a one-line ``ImportError``.

    Returns:
        the ``minigrid`` module.

    Raises:
        ImportError: ``minigrid`` is not installed; the message names the extra to install.

    Example:
        >>> require_minigrid().__name__
        'minigrid'
    """
    try:
        import minigrid
    except ImportError as exc:
        raise ImportError(
            f"MiniGrid support needs the minigrid package, which is not installed: "
            f"{MINIGRID_EXTRA} (or pip install minigrid); {exc}"
        ) from None
    return minigrid


def is_minigrid_id(env_id: str) -> bool:
    """Whether ``env_id`` names a MiniGrid env (``MiniGrid-...``, ``BabyAI-...``, or
    ``minigrid:...``).

    Example:
        >>> is_minigrid_id("MiniGrid-FourRooms-v0"), is_minigrid_id("minigrid:BabyAI-GoToObj-v0")
        (True, True)
        >>> is_minigrid_id("smile_sb3/FourRoom-v0")
        False
    """
    if not isinstance(env_id, str):
        return False
    module, sep, _ = env_id.partition(":")
    if sep and module.split(".")[0] == "minigrid":
        return True
    return env_id.startswith(_PREFIXES)


def _split_kwargs(kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    keys = ("actions", "fixed_layout", "goal", "start", "objects", "skip_obs", "max_steps")
    adapter = {k: v for k, v in kwargs.items() if k in keys}
    return adapter, {k: v for k, v in kwargs.items() if k not in keys}


def make_minigrid(env_id: str, *, develop: bool = False, **kwargs: Any) -> MiniGridState:
    """``MiniGridState(gym.make(env_id, ...), ...)``: what ``smile-sb3`` does with MiniGrid ids.

    The keyword arguments of :class:`MiniGridState` (``actions``, ``fixed_layout``, ``goal``,
    ``start``, ``objects``, ``skip_obs``, ``max_steps``) go to the adapter, the others to
    ``gym.make``. With ``develop=True`` the defaults are those of task-free development:
    ``goal=False`` and ``max_steps=DEVELOP_MAX_STEPS``.

    Args:
        env_id: a MiniGrid id (``minigrid`` is imported first, so its ids are registered).
        develop: make the task-free development world.
        **kwargs: the adapter's arguments and ``gym.make``'s.

    Raises:
        ImportError: ``minigrid`` is not installed (the message names the extra).
        gymnasium.error.Error: unknown id (from ``gym.make``).

    Example:
        >>> env = make_minigrid("MiniGrid-FourRooms-v0", develop=True)
        >>> env.goal, env.unwrapped.max_steps, env.action_names
        (False, 1000, ('left', 'right', 'forward'))
    """
    require_minigrid()
    adapter, make_kwargs = _split_kwargs(kwargs)
    if develop:
        adapter.setdefault("goal", False)
        adapter.setdefault("max_steps", DEVELOP_MAX_STEPS)
    return MiniGridState(gym.make(env_id, **make_kwargs), **adapter)


def _cell_arg(value: Any, name: str, with_dir: bool) -> tuple[int, ...]:
    """``(x, y)`` (or ``(x, y, dir)`` where ``with_dir``) as a tuple of ints, else an error."""
    lengths = (2, 3) if with_dir else (2,)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (tuple, list)) or len(value) not in lengths:
        what = "(x, y) or (x, y, direction)" if with_dir else "(x, y)"
        raise TypeError(f"{name} must be a cell {what} of ints, got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name} must hold ints, got {value!r}")
        out.append(int(v))
    if with_dir and len(out) == 3 and not 0 <= out[2] < 4:
        raise ValueError(f"{name}'s direction must be 0-3 (right, down, left, up), got {value!r}")
    return tuple(out)


def _goal_arg(goal: Any) -> bool | tuple[int, int] | None:
    """``goal`` checked: ``None``, ``False`` or a cell ``(x, y)``."""
    if goal is None or goal is False:
        return goal  # type: ignore[no-any-return]
    if goal is True:
        raise ValueError(
            "goal must be None (the env's own goal), False (no goal) or a cell (x, y), got True"
        )
    x, y = _cell_arg(goal, "goal", False)
    return (x, y)


def _resolve_actions(actions: Any) -> tuple[int, ...] | None:
    """The primitive ids of ``actions``; ``None`` for ``"auto"`` (decided from the layout)."""
    if isinstance(actions, str):
        if actions == "auto":
            return None
        if actions in _ACTION_SETS:
            return _ACTION_SETS[actions]
        raise ValueError(
            f"actions must be 'auto', 'navigation', 'all' or a list of MiniGrid actions (names "
            f"{', '.join(ACTION_NAMES)} or ids 0-6), got {actions!r}"
        )
    if not isinstance(actions, (list, tuple)) or not actions:
        raise TypeError(
            "actions must be 'auto', 'navigation', 'all' or a non-empty list of MiniGrid actions "
            f"(names or ids 0-6), got {actions!r}"
        )
    ids: list[int] = []
    for a in actions:
        if isinstance(a, str) and a in ACTION_NAMES:
            i = ACTION_NAMES.index(a)
        elif isinstance(a, (int, np.integer)) and not isinstance(a, bool) and 0 <= a < 7:
            i = int(a)
        else:
            raise ValueError(
                f"actions: {a!r} is not a MiniGrid action (names {', '.join(ACTION_NAMES)} or "
                f"ids 0-6), in {actions!r}"
            )
        if i in ids:
            raise ValueError(f"actions: {ACTION_NAMES[i]!r} is listed twice in {actions!r}")
        ids.append(i)
    return tuple(ids)


def _pass_through(wrapper: Any) -> bool:
    """Wrappers that never look at MiniGrid's egocentric observation (so it may be skipped)."""
    from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, RecordEpisodeStatistics

    return isinstance(
        wrapper,
        (
            OrderEnforcing,
            PassiveEnvChecker,
            gym.wrappers.TimeLimit,
            RecordEpisodeStatistics,
            gym.ObservationWrapper,
        ),
    )


class _Layout:
    """The objects of one episode's grid: doors, carryable objects (boxes' contents included,
    right after their box), their starting cells, and the grid without the carryables."""

    def __init__(self, u: Any) -> None:
        grid = u.grid
        self.width = int(grid.width)
        cells = grid.grid
        self.doors: list[Any] = []
        self.door_cells: list[int] = []
        self.carry: list[Any] = []
        self.start_cell: list[int] = []  # a box's content starts in its box's cell
        self.box_of: dict[int, int] = {}  # content index -> its box's index
        for i, obj in enumerate(cells):
            if obj is None:
                continue
            if obj.type == "door":
                self.doors.append(obj)
                self.door_cells.append(i)
            elif obj.can_pickup():
                self.carry.append(obj)
                self.start_cell.append(i)
                inner = obj.contains if obj.type == "box" else None
                if inner is not None:
                    self.box_of[len(self.carry)] = len(self.carry) - 1
                    self.carry.append(inner)
                    self.start_cell.append(i)
        # keyed by the objects (WorldObj hashes by identity): survives copy.deepcopy
        self.index: dict[Any, int] = {o: j for j, o in enumerate(self.carry)}
        self.boxes = [j for j, o in enumerate(self.carry) if o.type == "box"]
        self.static = [None if (o is not None and o in self.index) else o for o in cells]
        self.has_goal = any(o is not None and o.type == "goal" for o in self.static)
        self.door_locked = [bool(d.is_locked) for d in self.doors]

    def shape(self) -> tuple[Any, ...]:
        """What must stay the same when the layout changes at reset."""
        types = tuple((o.type, j in self.box_of) for j, o in enumerate(self.carry))
        return (len(self.doors), tuple(self.door_locked), types)


class MiniGridState(gym.Wrapper[np.ndarray, np.int64, Any, Any], gym.utils.RecordConstructorArgs):
    """A MiniGrid env whose observation is its symbolic state, a ``MultiDiscrete`` vector.

    **Observation.** ``MultiDiscrete(nvec)``, int64, the components in this order (their names
    in :attr:`component_names`, their sizes in ``nvec``); only the parts that can change under
    the chosen actions are included:

    ===============  ==========================================================  ==========
    component        value                                                       when
    ===============  ==========================================================  ==========
    ``x``, ``y``     the agent's cell minus :attr:`offset` (``offset = 1`` when   always
                     the grid has an outer wall: ``x = agent_x - 1``)
    ``dir``          the agent's direction (0 right, 1 down, 2 left, 3 up)         always
    ``carrying``     0 nothing, ``j + 1``: the ``j``-th object of                  ``pickup``
                     :attr:`object_names` (row-major, a box's content after it)
    ``door@x,y``     0 open, 1 closed, 2 locked (MiniGrid's encoding; 2 values     ``toggle``
                     for a door that starts unlocked)
    ``box@x,y``      0 closed, 1 opened (toggled: replaced by its content)        ``toggle``,
                                                                                  no objects
    ``pos:obj``      an object's cell (``(y - offset) * w + x - offset``), or      ``objects``
                     ``w * h``: carried, inside its box or gone
    ===============  ==========================================================  ==========

    Use :meth:`describe` for a readable view of an observation, ``StateIndexer`` to number it.

    **Actions.** ``Discrete(len(actions))``: action ``i`` is MiniGrid's ``actions[i]``
    (:attr:`primitive_actions`). ``"navigation"``: left, right, forward. ``"all"``: the seven.
    ``"auto"`` (default): navigation, plus pickup if the layout has an object to carry and
    toggle if it has a door or a box (drop and done never: drop only adds object positions to
    the state; done does nothing in most MiniGrid envs).

    **Layout.** With ``fixed_layout=seed`` (default 0) every reset regenerates the world from
    that seed: one fixed world, the agent always starting in its cell (or at ``start``). The
    seed given to :meth:`reset` still seeds the env's random generator, which the layout does
    not consume. ``fixed_layout=None``: each reset draws a layout as MiniGrid does (its objects
    must stay the same in number and kind, or reset raises).

    **Goal.** ``goal=None`` (default): the env's own reward and termination.
    ``goal=False``: development without a goal: Goal tiles are removed, every reward is 0 and
    success never ends an episode (lava still does; MiniGrid still truncates at ``max_steps``).
    ``goal=(x, y)``: the Goal tile is moved there (put there if the env has none); reward and
    termination only on arriving there (MiniGrid's ``1 - 0.9 * step_count / max_steps``); other
    successes (e.g. Unlock's open door) pay nothing. :meth:`free_cells` lists the cells a goal
    may take, :meth:`set_goal` moves it (from the next reset): a protocol over goal cells
    (Table 1) is ``for g in env.free_cells(): env.set_goal(g); ...``.

    **Events.** ``info["events"]`` lists what the step did, in this order:
    ``"pickup <color> <type>"``, ``"drop <color> <type>"``, ``"unlock <color> door"`` (then also
    ``"open <color> door"``), ``"open <color> door"``, ``"close <color> door"``,
    ``"open <color> box"``, ``"goal"`` (the agent stepped onto a Goal tile). SMILe counts them
    per babbling phase (``IterationRecord.events``), as for the Playworld.

    **State hook.** :meth:`get_state` returns the observation of the current state,
    :meth:`set_state` puts the env into a state given as such an observation (a reset into
    it: MiniGrid's step count restarts at 0). With them (and ``copy.deepcopy``, which works
    too) a deterministic MiniGrid world can be enumerated state by state.

    **Speed.** MiniGrid's step builds the egocentric image (``gen_obs``), about 97% of its cost.
    The adapter discards that observation, so it skips building it (``skip_obs``): while its
    own ``step`` / ``reset`` runs, ``gen_obs`` returns a stored observation. ``skip_obs=None``
    (default) does so when every wrapper between the adapter and the MiniGrid env is one that
    cannot read it (Gymnasium's ``OrderEnforcing``, ``PassiveEnvChecker``, ``TimeLimit``,
    ``RecordEpisodeStatistics``, any ``ObservationWrapper``); ``True`` always, ``False`` never.

    Args:
        env: a MiniGrid env (``gym.make("MiniGrid-...")``; ``env.unwrapped`` a
            ``minigrid.minigrid_env.MiniGridEnv``).
        actions: ``"auto"``, ``"navigation"``, ``"all"``, or a list of action names
            (:data:`ACTION_NAMES`) or ids.
        fixed_layout: the seed of the one layout, or ``None`` for MiniGrid's layouts per reset.
        goal: ``None`` (the env's), ``False`` (none) or a cell ``(x, y)``.
        start: ``None`` (the layout's), or the agent's start cell ``(x, y)`` or ``(x, y, dir)``.
        objects: include the positions of the movable objects; ``None`` (default): only when
            ``drop`` is among the actions (without drop an object is where it started, carried,
            or in its box, so the state needs no positions).
        skip_obs: skip building MiniGrid's image observation (see above; ``None``: when safe).
        max_steps: set MiniGrid's step cap (``env.unwrapped.max_steps``; it also scales the goal
            reward); ``None`` keeps the env's.

    Raises:
        ImportError: ``minigrid`` is not installed (the message names the extra).
        TypeError / ValueError: a bad argument (the message names it and the value), e.g. a goal
            on a wall or an env that is not a MiniGrid env.

    Example:
        >>> import gymnasium as gym, minigrid  # importing minigrid registers its ids
        >>> from smile_sb3 import SMILe, StateIndexer
        >>> env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"))
        >>> env.observation_space, env.action_names, env.component_names
        (MultiDiscrete([17 17  4]), ('left', 'right', 'forward'), ('x', 'y', 'dir'))
        >>> obs, info = env.reset(seed=0)
        >>> env.describe(obs)["agent"] == tuple(env.unwrapped.agent_pos)
        True
        >>> env.set_state(obs); bool((env.get_state() == obs).all())
        True
        >>> door_key = MiniGridState(gym.make("MiniGrid-DoorKey-5x5-v0"), goal=False)
        >>> door_key.action_names, door_key.component_names[3:]
        (('left', 'right', 'forward', 'pickup', 'toggle'), ('carrying', 'door@2,1'))
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        actions: str | Sequence[str | int] = "auto",
        fixed_layout: int | None = 0,
        goal: bool | tuple[int, int] | None = None,
        start: tuple[int, ...] | None = None,
        objects: bool | None = None,
        skip_obs: bool | None = None,
        max_steps: int | None = None,
    ) -> None:
        require_minigrid()
        from minigrid.minigrid_env import MiniGridEnv

        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
        if not isinstance(env.unwrapped, MiniGridEnv):
            raise TypeError(
                "env must be a MiniGrid env (env.unwrapped a minigrid MiniGridEnv), got "
                f"{type(env.unwrapped).__name__}; make one with gym.make('MiniGrid-...')"
            )
        chosen = _resolve_actions(actions)
        check_int(fixed_layout, "fixed_layout", 0, allow_none=True)  # a seed
        goal_value = _goal_arg(goal)
        start_cell = None if start is None else _cell_arg(start, "start", True)
        for name, flag in (("objects", objects), ("skip_obs", skip_obs)):
            if flag is not None and not isinstance(flag, bool):
                raise TypeError(f"{name} must be True, False or None, got {flag!r}")
        check_int(max_steps, "max_steps", 1, allow_none=True)
        gym.utils.RecordConstructorArgs.__init__(
            self,
            actions=actions,
            fixed_layout=fixed_layout,
            goal=goal,
            start=start,
            objects=objects,
            skip_obs=skip_obs,
            max_steps=max_steps,
        )
        gym.Wrapper.__init__(self, env)
        self._u: Any = env.unwrapped
        if max_steps is not None:
            self._u.max_steps = int(max_steps)
        self.fixed_layout = None if fixed_layout is None else int(fixed_layout)
        self.goal: bool | tuple[int, int] | None = goal_value
        self.start = start_cell
        if skip_obs is None:
            chain, safe = env, True
            while chain is not self._u and isinstance(chain, gym.Wrapper):
                safe = safe and _pass_through(chain)
                chain = chain.env
            skip_obs = safe
        self.skip_obs = bool(skip_obs)

        # the probe: a copy of the env reset to the (first) layout, which fixes the components
        self._probe = copy.deepcopy(self._u)
        probe = self._new_probe()
        self._dummy_obs = probe.gen_obs()  # what gen_obs returns while it is skipped
        self._fresh_steps = 2
        self._arrange(probe)
        layout = _Layout(probe)
        self._probe_layout = layout
        width, height = int(probe.grid.width), int(probe.grid.height)
        self.grid_shape = (height, width)
        """``(height, width)`` of MiniGrid's grid (rows are ``y``, columns ``x``)."""
        border = [
            probe.grid.grid[i]
            for i in range(width * height)
            if i % width in (0, width - 1) or i // width in (0, height - 1)
        ]
        walled = all(o is not None and o.type == "wall" for o in border)
        self.offset = 1 if walled else 0
        """Subtracted from the agent's ``x`` and ``y`` in the observation (1: the outer wall)."""
        self._w, self._h = width - 2 * self.offset, height - 2 * self.offset
        if chosen is None:
            chosen = (0, 1, 2)
            if layout.carry:
                chosen += (_PICKUP,)
            if layout.doors or layout.boxes:
                chosen += (_TOGGLE,)
        self.primitive_actions: tuple[int, ...] = chosen
        """MiniGrid's action id of each of this env's actions."""
        self.action_names = tuple(ACTION_NAMES[a] for a in chosen)
        """The names of this env's actions (``action_names[i]`` is action ``i``)."""
        self.track_objects = ("drop" in self.action_names) if objects is None else bool(objects)
        """Whether the observation holds the movable objects' positions (``objects=``)."""
        can_pick = _PICKUP in chosen and bool(layout.carry)
        can_toggle = _TOGGLE in chosen
        self._has_carry = can_pick
        # a locked door changes only with a key in hand: without pickup it stays locked
        self._doors = [
            j
            for j, locked in enumerate(layout.door_locked)
            if can_toggle and (not locked or can_pick)
        ]
        self._boxes = layout.boxes if (can_toggle and not self.track_objects) else []
        names = ["x", "y", "dir"]
        nvec = [self._w, self._h, 4]
        if self._has_carry:
            names.append("carrying")
            nvec.append(len(layout.carry) + 1)
        for j in self._doors:
            names.append(f"door@{self._xy(layout.door_cells[j], width)}")
            nvec.append(3 if layout.door_locked[j] else 2)
        for j in self._boxes:
            names.append(f"box@{self._xy(layout.start_cell[j], width)}")
            nvec.append(2)
        self._n_cells = self._w * self._h
        if self.track_objects:
            for o in layout.carry:
                names.append(f"pos:{o.color} {o.type}")
                nvec.append(self._n_cells + 1)
        self.component_names = tuple(names)
        """The name of each observation component (see the table above)."""
        self._nvec = tuple(nvec)
        self.observation_space = gym.spaces.MultiDiscrete(np.asarray(nvec, dtype=np.int64))
        self.action_space = gym.spaces.Discrete(len(chosen))
        self._i_carry = 3
        self._i_doors = 3 + int(self._has_carry)
        self._i_boxes = self._i_doors + len(self._doors)
        self._i_pos = self._i_boxes + len(self._boxes)
        self._layout: _Layout | None = None
        self._cells: list[int] = []  # per carryable object: its grid index, -1 off the grid
        self._last: list[int] = []

    # --- helpers ----------------------------------------------------------------------------
    @staticmethod
    def _xy(i: int, width: int) -> str:
        return f"{i % width},{i // width}"

    @property
    def object_names(self) -> list[str]:
        """The carryable objects of the layout (``"yellow key"``, ...), in the order of the
        ``carrying`` values (``carrying = j + 1`` is ``objects[j]``)."""
        layout = self._layout or self._probe_layout
        return [f"{o.color} {o.type}" for o in layout.carry]

    @property
    def n_states(self) -> int:
        """The number of states of the observation space (``prod(nvec)``)."""
        return int(np.prod(self._nvec))

    def _gen_obs_copy(self) -> dict[str, Any]:
        obs = self._dummy_obs
        return {**obs, "image": obs["image"].copy()}

    def _gen_obs(self) -> dict[str, Any]:
        return self._dummy_obs

    def _call(self, fn: Any, *args: Any, **kwargs: Any) -> Any:
        """``fn(*args, **kwargs)`` with MiniGrid's image observation skipped if ``skip_obs``
        (a new copy of the stored one each call: resets are rare)."""
        if not self.skip_obs:
            return fn(*args, **kwargs)
        u = self._u
        u.gen_obs = self._gen_obs_copy
        try:
            return fn(*args, **kwargs)
        finally:
            del u.gen_obs

    def _new_probe(self) -> Any:
        """A copy of the MiniGrid env reset to the (first) layout, before goal and start."""
        probe = copy.deepcopy(self._probe)
        probe.reset(seed=0 if self.fixed_layout is None else self.fixed_layout)
        return probe

    def _arrange(self, u: Any) -> None:
        """Apply ``goal`` and ``start`` to the freshly generated grid of ``u``."""
        from minigrid.core.world_object import Goal

        grid = u.grid
        width, height = int(grid.width), int(grid.height)
        if self.goal is not None:
            for i, obj in enumerate(grid.grid):
                if obj is not None and obj.type == "goal":
                    grid.grid[i] = None
        if self.start is not None:
            x, y = self.start[0], self.start[1]
            if not (0 <= x < width and 0 <= y < height):
                raise ValueError(f"start {self.start} lies outside the {width}x{height} grid")
            cell = grid.get(x, y)
            if cell is not None and not cell.can_overlap():
                raise ValueError(
                    f"start {self.start} is a {cell.type} cell: choose an empty cell (see "
                    "free_cells())"
                )
            u.agent_pos = (x, y)
            if len(self.start) == 3:
                u.agent_dir = self.start[2]
        if isinstance(self.goal, tuple):
            x, y = self.goal
            if not (0 <= x < width and 0 <= y < height):
                raise ValueError(f"goal {self.goal} lies outside the {width}x{height} grid")
            cell = grid.get(x, y)
            if cell is not None:
                raise ValueError(
                    f"goal {self.goal} is a {cell.type} cell: choose an empty cell (see "
                    "free_cells())"
                )
            if (x, y) == tuple(int(v) for v in u.agent_pos):
                raise ValueError(f"goal {self.goal} is the agent's start cell: choose another")
            goal = Goal()
            grid.set(x, y, goal)
            goal.init_pos = goal.cur_pos = (x, y)

    def _place(self) -> None:
        """Read the new episode's layout; check it has the probe's objects."""
        layout = _Layout(self._u)
        if layout.shape() != self._probe_layout.shape():
            raise ValueError(
                "this MiniGrid env changed its objects at reset (doors, keys, boxes differ in "
                "number or kind from the first layout), which the observation cannot hold: "
                "pass fixed_layout=seed for one fixed world"
            )
        self._layout = layout
        self._cells = list(layout.start_cell)
        for j in layout.box_of:  # a box's content starts inside the box
            self._cells[j] = -1
        if self._u.carrying is not None and self._u.carrying in layout.index:
            self._cells[layout.index[self._u.carrying]] = -1

    def _find_objects(self) -> None:
        """Locate every carryable object again (after a step that may have moved one)."""
        layout = self._layout
        assert layout is not None
        cells = self._u.grid.grid
        found = {o: i for i, o in enumerate(cells) if o is not None and o in layout.index}
        self._cells = [found.get(o, -1) for o in layout.carry]

    def _observe(self) -> list[int]:
        u = self._u
        layout = self._layout
        assert layout is not None
        pos = u.agent_pos
        off = self.offset
        vals = [int(pos[0]) - off, int(pos[1]) - off, int(u.agent_dir)]
        if self._has_carry:
            c = u.carrying
            vals.append(0 if c is None else layout.index.get(c, -1) + 1)
            if vals[-1] == 0 and c is not None:
                raise RuntimeError(
                    f"the agent carries a {c.color} {c.type} that was not in the layout at reset"
                )
        for j in self._doors:
            d = layout.doors[j]
            vals.append(0 if d.is_open else (2 if d.is_locked else 1))
        if self._boxes:
            cells = u.grid.grid
            carried = u.carrying
            for j in self._boxes:
                box = layout.carry[j]
                there = cells[layout.start_cell[j]] is box or carried is box
                vals.append(0 if there else 1)
        if self.track_objects:
            w, width, n = self._w, layout.width, self._n_cells
            for i in self._cells:
                vals.append(n if i < 0 else (i // width - off) * w + (i % width - off))
        return vals

    def _events(self, before: list[int], after: list[int], prim: int) -> list[str]:
        layout = self._layout
        assert layout is not None
        events: list[str] = []
        if self._has_carry and before[3] != after[3]:
            if before[3]:
                o = layout.carry[before[3] - 1]
                events.append(f"drop {o.color} {o.type}")
            if after[3]:
                o = layout.carry[after[3] - 1]
                events.append(f"pickup {o.color} {o.type}")
        for k, j in enumerate(self._doors):
            b, a = before[self._i_doors + k], after[self._i_doors + k]
            if b != a:
                color = layout.doors[j].color
                if b == 2:
                    events.append(f"unlock {color} door")
                events.append(f"{'open' if a == 0 else 'close'} {color} door")
        for k, j in enumerate(self._boxes):
            if before[self._i_boxes + k] == 0 and after[self._i_boxes + k] == 1:
                events.append(f"open {layout.carry[j].color} box")
        if self.track_objects and prim == _TOGGLE:
            for j in layout.boxes:
                if before[self._i_pos + j] != self._n_cells and after[self._i_pos + j] == (
                    self._n_cells
                ):
                    if not (self._has_carry and after[3] == j + 1):
                        events.append(f"open {layout.carry[j].color} box")
        if prim == 2 and layout.has_goal:
            x, y = self._u.agent_pos
            cell = self._u.grid.get(int(x), int(y))
            if cell is not None and cell.type == "goal" and after[:2] != before[:2]:
                events.append("goal")
        return events

    # --- the Gymnasium API -------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset to the fixed layout (or a new one); ``seed`` seeds the env's generator.

        Returns:
            ``(observation, info)``; ``info["events"]`` is ``[]``.
        """
        u = self._u
        if self.fixed_layout is None:
            _, info = self._call(self.env.reset, seed=seed, options=options)
        else:
            stream: Any
            if seed is not None:
                stream = seeding.np_random(int(seed))[0]
            else:
                stream = getattr(u, "_np_random", None)
            _, info = self._call(self.env.reset, seed=self.fixed_layout, options=options)
            if stream is not None:
                u.np_random = stream  # the layout's seed does not become the env's generator
        self._arrange(u)
        self._place()
        self._last = self._observe()
        return np.asarray(self._last, dtype=np.int64), {**info, "events": []}

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One MiniGrid step of ``primitive_actions[action]``.

        Returns:
            ``(observation, reward, terminated, truncated, info)``; ``info["events"]`` lists
            what happened (see the class docstring).
        """
        try:
            prim = self.primitive_actions[action]
        except (TypeError, IndexError):
            prim = -1
        if prim < 0 or action < 0 or isinstance(action, bool):
            raise ValueError(
                f"action must be an int in [0, {len(self.primitive_actions)}) (actions "
                f"{', '.join(self.action_names)}), got {action!r}"
            )
        if self._layout is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self.skip_obs:
            u = self._u
            # Gymnasium's PassiveEnvChecker (in gym.make's env) checks that its first two steps
            # return no shared object: new copies for the first steps, then the one dict
            if self._fresh_steps:
                self._fresh_steps -= 1
                u.gen_obs = self._gen_obs_copy
            else:
                u.gen_obs = self._gen_obs
            try:
                _, reward, terminated, truncated, info = self.env.step(prim)
            finally:
                del u.gen_obs
        else:
            _, reward, terminated, truncated, info = self.env.step(prim)
        if self.track_objects:
            cells = self._u.grid.grid
            if prim >= _PICKUP or any(
                i >= 0 and cells[i] is not o for i, o in zip(self._cells, self._layout.carry)
            ):
                self._find_objects()  # after pickup / drop / toggle, or objects that move
        vals = self._observe()
        events = self._events(self._last, vals, prim)
        self._last = vals
        if self.goal is not None:
            success = bool(terminated) and float(reward) > 0
            at_goal = "goal" in events
            if self.goal is False or not at_goal:
                reward = 0.0
                if success:
                    terminated = False
        info = {**info, "events": events}
        return (
            np.asarray(vals, dtype=np.int64),
            float(reward),
            bool(terminated),
            bool(truncated),
            info,
        )

    # --- the symbolic state --------------------------------------------------------------------
    def get_state(self) -> np.ndarray:
        """The current symbolic state: the observation the env would return now.

        Raises:
            gymnasium.error.ResetNeeded: before the first reset.
        """
        if self._layout is None:
            raise gym.error.ResetNeeded("call reset() before get_state()")
        return np.asarray(self._observe(), dtype=np.int64)

    def set_state(self, state: Any) -> None:
        """Put the env into ``state`` (an observation of this env), as a reset into it would.

        The agent's cell and direction, what it carries, the doors, boxes and objects are set;
        everything the observation does not hold is as the episode's layout started (an object
        whose position is not observed lies where it started, or in its box, unless carried).
        MiniGrid's step count restarts at 0.

        Args:
            state: an observation (array-like of ints) in :attr:`observation_space`, e.g.
                ``StateIndexer(env.observation_space).observation(state_id)``.

        Raises:
            ValueError: ``state`` is not in the observation space, or is not a possible state
                (the agent in a wall or a closed door, an object where another one is, ...).
            gymnasium.error.ResetNeeded: before the first reset (the layout is not made yet).
        """
        layout = self._layout
        if layout is None:
            raise gym.error.ResetNeeded("call reset() before set_state()")
        v = np.asarray(state)
        if (
            v.shape != self.observation_space.shape
            or not np.issubdtype(v.dtype, np.integer)
            or not self.observation_space.contains(v.astype(np.int64))
        ):
            raise ValueError(
                f"state must be an observation in {self.observation_space} (components "
                f"{', '.join(self.component_names)}), got {state!r}"
            )
        vals = [int(x) for x in v]
        u = self._u
        off, width = self.offset, layout.width
        x, y = vals[0] + off, vals[1] + off
        carry = vals[3] if self._has_carry else 0
        cells: list[Any] = list(layout.static)
        for k, j in enumerate(self._doors):
            door = layout.doors[j]
            code = vals[self._i_doors + k]
            door.is_open, door.is_locked = code == 0, code == 2
        opened = {j: vals[self._i_boxes + k] == 1 for k, j in enumerate(self._boxes)}
        where: list[int] = []  # per object: its grid index, -1 off the grid
        for j, obj in enumerate(layout.carry):
            name = f"the {obj.color} {obj.type}"
            carried = carry == j + 1
            box = layout.box_of.get(j)  # the box that holds this object at the start
            if self.track_objects:
                p = vals[self._i_pos + j]
                i = -1 if p == self._n_cells else (p // self._w + off) * width + p % self._w + off
                box_gone = box is not None and where[box] == -1 and carry != box + 1
                if box is not None and (i >= 0 or carried) and not box_gone:
                    raise ValueError(
                        f"state {vals}: {name} is {'carried' if carried else 'on the grid'} "
                        "and also inside its box"
                    )
                if box_gone and i == -1 and not carried:
                    raise ValueError(
                        f"state {vals}: {name} is nowhere (its box is opened, and it is neither "
                        "carried nor on the grid)"
                    )
                if carried and i >= 0:
                    raise ValueError(f"state {vals}: {name} is carried and also on the grid")
            elif box is not None:
                box_open = opened.get(box, False)
                if carried and not box_open:
                    raise ValueError(f"state {vals}: {name} is carried and also inside its box")
                i = layout.start_cell[j] if box_open and not carried else -1
            else:
                if carried and opened.get(j, False):
                    raise ValueError(f"state {vals}: {name} is carried and also opened")
                i = -1 if carried or opened.get(j, False) else layout.start_cell[j]
            if i >= 0:
                if cells[i] is not None:
                    raise ValueError(
                        f"state {vals}: {name} would lie on the {cells[i].color} "
                        f"{cells[i].type} at {self._xy(i, width)}"
                    )
                if i == y * width + x:
                    raise ValueError(f"state {vals}: {name} would lie under the agent")
                cells[i] = obj
            where.append(i)
        here = cells[y * width + x]
        if here is not None and not here.can_overlap():
            raise ValueError(
                f"state {vals}: the agent cannot stand at ({x}, {y}), a "
                f"{'closed ' if here.type == 'door' else ''}{here.type} cell"
            )
        u.grid.grid[:] = cells
        for obj, i in zip(layout.carry, where):
            obj.cur_pos = (i % width, i // width) if i >= 0 else (-1, -1)
        for j in layout.box_of:
            layout.carry[layout.box_of[j]].contains = layout.carry[j]
        u.carrying = layout.carry[carry - 1] if carry else None
        u.agent_pos = (x, y)
        u.agent_dir = vals[2]
        u.step_count = 0
        self._cells = where
        self._last = self._observe()

    def describe(self, obs: Any) -> dict[str, Any]:
        """A readable view of an observation: the agent's cell and direction in MiniGrid's
        coordinates, what it carries, the doors, boxes and objects by cell.

        Example:
            >>> import gymnasium as gym, minigrid
            >>> env = MiniGridState(gym.make("MiniGrid-DoorKey-5x5-v0"))
            >>> env.describe([0, 1, 3, 1, 2])
            {'agent': (1, 2), 'dir': 'up', 'carrying': 'yellow key', 'door@2,1': 'locked'}
        """
        vals = [int(v) for v in np.asarray(obs).ravel()]
        layout = self._layout or self._probe_layout
        off = self.offset
        out: dict[str, Any] = {
            "agent": (vals[0] + off, vals[1] + off),
            "dir": ("right", "down", "left", "up")[vals[2]],
        }
        if self._has_carry:
            out["carrying"] = self.object_names[vals[3] - 1] if vals[3] else None
        for k, name in enumerate(self.component_names[self._i_doors : self._i_boxes]):
            out[name] = _DOOR_STATES[vals[self._i_doors + k]]
        for k, name in enumerate(self.component_names[self._i_boxes : self._i_pos]):
            out[name] = ("closed", "opened")[vals[self._i_boxes + k]]
        if self.track_objects:
            for j, o in enumerate(layout.carry):
                p = vals[self._i_pos + j]
                out[f"{o.color} {o.type}"] = (
                    None if p == self._n_cells else (p % self._w + off, p // self._w + off)
                )
        return out

    # --- goals and grids -----------------------------------------------------------------------
    def set_goal(self, goal: bool | tuple[int, int] | None) -> None:
        """Change ``goal`` (``None``, ``False`` or a cell ``(x, y)``); effective from the next
        reset (call one before stepping). The observation is unchanged: options developed
        without a goal carry over.

        Raises:
            ValueError / TypeError: as ``goal`` of the constructor (checked on the probe layout).
        """
        new = _goal_arg(goal)
        old = self.goal
        self.goal = new
        try:
            self._arrange(self._new_probe())
        except (ValueError, TypeError):
            self.goal = old
            raise
        self._layout = None  # a reset is needed

    def free_cells(self) -> list[tuple[int, int]]:
        """The cells ``(x, y)`` a goal may take: empty floor of the layout (any Goal tile
        removed), not the agent's start cell; row-major (by ``y``, then ``x``).

        Example:
            >>> import gymnasium as gym, minigrid
            >>> env = MiniGridState(gym.make("MiniGrid-Empty-5x5-v0"), start=(1, 1))
            >>> env.free_cells()
            [(2, 1), (3, 1), (1, 2), (2, 2), (3, 2), (1, 3), (2, 3), (3, 3)]
        """
        probe = self._new_probe()
        for i, obj in enumerate(probe.grid.grid):
            if obj is not None and obj.type == "goal":
                probe.grid.grid[i] = None
        if self.start is not None:
            probe.agent_pos = (self.start[0], self.start[1])
        width = int(probe.grid.width)
        agent = tuple(int(v) for v in probe.agent_pos)
        return [
            (i % width, i // width)
            for i, obj in enumerate(probe.grid.grid)
            if obj is None and (i % width, i // width) != agent
        ]

    def state_cell(self, state: int) -> tuple[int, int]:
        """The grid cell ``(row, col) = (y, x)`` of the agent in state id ``state`` (the
        numbering of ``StateIndexer``): the protocol of :func:`smile_sb3.plotting.grid_layout`,
        so interest maps draw on MiniGrid's grid."""
        digits = np.unravel_index(int(state), self._nvec)
        return int(digits[1]) + self.offset, int(digits[0]) + self.offset


def _adapter_of(env: Any) -> MiniGridState:
    inner = env
    while not isinstance(inner, MiniGridState):
        if not isinstance(inner, gym.Wrapper):
            raise TypeError(f"env must be a MiniGridState or wrap one, got {env}")
        inner = inner.env
    return inner


def plot_minigrid_states(
    env: Any,
    states: Sequence[Any],
    labels: Sequence[str] | None = None,
    *,
    ax: Any = None,
    path: str | os.PathLike[str] | None = None,
    title: str | None = None,
    tile_size: int = 32,
) -> Any:
    """Mark ``states`` on MiniGrid's own rendering of ``env``'s current grid.

    Each state is a star at its agent cell, an arrow for its direction, and its label (by
    default its number and, for worlds with objects, what the agent carries and the doors).

    Args:
        env: a :class:`MiniGridState` (or a wrapper around one), reset.
        states: state ids (``StateIndexer`` numbering, e.g. ``options.subgoals``) or
            observations.
        labels: one label per state (default ``"0"``, ``"1"``, ...).
        ax: a matplotlib axes to draw on (default: a new figure).
        path: where to save a PNG, or ``None``.
        title: the title.
        tile_size: pixels per cell of MiniGrid's rendering.

    Returns:
        The matplotlib figure.

    Example:
        >>> import gymnasium as gym, minigrid
        >>> env = MiniGridState(gym.make("MiniGrid-FourRooms-v0"))
        >>> _ = env.reset(seed=0)
        >>> fig = plot_minigrid_states(env, [0, 100], title="two states")
        >>> fig.axes[0].get_title()
        'two states'
    """
    from matplotlib.figure import Figure

    from smile_sb3.spaces import StateIndexer

    mg = _adapter_of(env)
    if mg._layout is None:
        raise gym.error.ResetNeeded("call reset() before plot_minigrid_states()")
    frame = mg._u.get_frame(highlight=False, tile_size=int(tile_size))
    indexer = StateIndexer(mg.observation_space)
    if ax is None:
        fig = Figure(figsize=(6, 6 * frame.shape[0] / frame.shape[1]))
        ax = fig.subplots()
    else:
        fig = ax.figure
    ax.imshow(frame)
    arrows = ((1, 0), (0, 1), (-1, 0), (0, -1))
    for k, s in enumerate(states):
        obs = indexer.observation(int(s)) if np.ndim(s) == 0 else np.asarray(s)
        d = mg.describe(obs)
        cx, cy = ((c + 0.5) * tile_size for c in d["agent"])
        dx, dy = arrows[obs[2]]
        ax.plot(cx, cy, marker="*", color="red", markersize=18, markeredgecolor="white")
        ax.annotate(
            "",
            (cx + dx * 0.45 * tile_size, cy + dy * 0.45 * tile_size),
            (cx, cy),
            arrowprops={"arrowstyle": "->", "color": "white", "lw": 1.5},
        )
        extra = [
            f"{'carrying ' + v if v else 'empty-handed'}" if key == "carrying" else f"{key} {v}"
            for key, v in d.items()
            if key not in ("agent", "dir")
        ]
        text = labels[k] if labels is not None else str(k)
        if labels is None and extra:
            text += ": " + ", ".join(extra)
        ax.annotate(
            text,
            (cx, cy - 0.55 * tile_size),
            color="white",
            fontsize=7,
            ha="center",
            va="bottom",
            bbox={"boxstyle": "round,pad=0.15", "fc": "black", "alpha": 0.6, "lw": 0},
        )
    ax.set_xticks([])
    ax.set_yticks([])
    if title is not None:
        ax.set_title(title, fontsize=9)
    if path is not None:
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    return fig
