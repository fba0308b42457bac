"""smile_sb3.envs.maps: seeded map families for FourRoomEnv (issue 21, part 1)."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from smile_sb3.envs import FourRoomEnv
from smile_sb3.envs.maps import FAMILIES, MAX_FREE, MIN_FREE, generate, generate_map


def components(free: np.ndarray) -> list[set[tuple[int, int]]]:
    """4-connected parts of the free cells."""
    seen: set[tuple[int, int]] = set()
    parts = []
    for start in zip(*np.nonzero(free)):
        start = (int(start[0]), int(start[1]))
        if start in seen:
            continue
        part = {start}
        queue = deque([start])
        while queue:
            a, b = queue.popleft()
            for c in ((a + 1, b), (a - 1, b), (a, b + 1), (a, b - 1)):
                if free[c] and c not in part:
                    part.add(c)
                    queue.append(c)
        seen |= part
        parts.append(part)
    return parts


def edges(free: np.ndarray) -> int:
    """Edges of the grid graph between free cells."""
    return int((free[1:, :] & free[:-1, :]).sum() + (free[:, 1:] & free[:, :-1]).sum())


@pytest.mark.parametrize("family", FAMILIES)
def test_maps_are_seeded_connected_walled_and_sized(family: str) -> None:
    texts = set()
    for seed in range(25):
        m = generate(family, seed)
        assert m.text == generate_map(family, seed)  # same seed, same map
        texts.add(m.text)
        grid = m.grid
        assert grid[0].all() and grid[-1].all() and grid[:, 0].all() and grid[:, -1].all()
        assert len(components(~grid)) == 1, (family, seed)
        assert MIN_FREE <= m.free_cells <= MAX_FREE, (family, seed, m.free_cells)
        assert FourRoomEnv(map=m.text).n_states == m.free_cells
    assert len(texts) == 25  # different seeds, different maps


@pytest.mark.parametrize("door_width", [1, 2])
def test_two_rooms_are_joined_by_one_door_of_its_width(door_width: int) -> None:
    m = generate("rooms", 4, rooms=2, door_width=door_width, room_side=(4, 6))
    assert m.params["doors"] == 1
    (door,) = m.params["door_cells"]
    assert len(door) == door_width
    grid = m.grid
    # side by side (2 rooms: one row of two slots): the door lies in one column, in a wall
    # column whose other cells are all walls
    cols = {c for _, c in door}
    assert len(cols) == 1
    col = cols.pop()
    assert (~grid[:, col]).sum() == door_width
    closed = grid.copy()
    for cell in door:
        closed[cell] = True
    parts = components(~closed)
    assert len(parts) == 2
    for part in parts:  # each room a full rectangle of sides in room_side
        rows = {r for r, _ in part}
        cs = {c for _, c in part}
        assert len(part) == len(rows) * len(cs)
        assert 4 <= len(rows) <= 6 and 4 <= len(cs) <= 6


@pytest.mark.parametrize("rooms", [3, 5, 7, 12])
def test_walling_the_doors_leaves_the_rooms(rooms: int) -> None:
    m = generate("rooms", rooms, rooms=rooms, extra_doors=0.0)
    assert m.params["doors"] == rooms - 1  # a spanning tree of the rooms
    closed = m.grid.copy()
    for door in m.params["door_cells"]:
        assert len(door) == m.params["door_width"]
        for cell in door:
            closed[cell] = True
    assert len(components(~closed)) == rooms
    more = generate("rooms", rooms, rooms=rooms, extra_doors=1.0)
    if rooms >= 4:  # a grid of >= 4 rooms has a neighbour pair outside any spanning tree
        assert more.params["doors"] > rooms - 1


def test_a_maze_without_loops_is_a_tree_and_loops_add_cycles() -> None:
    tree = generate("maze", 1, height=6, width=7, loops=0.0)
    free = ~tree.grid
    assert free.sum() == 2 * 6 * 7 - 1  # every corridor cell and the walls between them
    assert edges(free) == free.sum() - 1
    loopy = generate("maze", 1, height=6, width=7, loops=0.3)
    assert edges(~loopy.grid) > (~loopy.grid).sum() - 1


def test_open_room_without_obstacles_is_the_whole_rectangle() -> None:
    m = generate("open", 0, height=6, width=9, obstacles=0.0)
    assert m.free_cells == 54 and m.grid.shape == (8, 11)
    dotted = generate("open", 0, height=20, width=20, obstacles=0.2)
    assert 0.6 * 400 <= dotted.free_cells < 400


def test_spec_strings_build_the_same_world() -> None:
    env = FourRoomEnv(map="rooms:3", goal=0)
    assert env.map_text == generate_map("rooms", 3)
    check_env(FourRoomEnv(map="maze:2"), skip_render_check=True)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: generate("spiral", 0), ValueError, "family must be one of"),
        (lambda: generate("maze", 0, rooms=3), TypeError, r"unknown parameters \['rooms'\]"),
        (lambda: generate("rooms", 0, rooms=13), ValueError, r"rooms must lie in \[2, 12\]"),
        (lambda: generate("rooms", 0, door_width=3), ValueError, "door_width"),
        (lambda: generate("rooms", 0, room_side=5), TypeError, "room_side must be a"),
        (lambda: generate("open", 0, obstacles=0.9), ValueError, "obstacles"),
        (lambda: generate("maze", -1), ValueError, "seed"),
        (lambda: generate("maze", 1.5), TypeError, "seed must be an int"),
        (lambda: FourRoomEnv(map="mazes:3"), ValueError, "'family:seed'"),
    ],
)
def test_bad_arguments_are_refused(call, error, match) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(error, match=match):
        call()
