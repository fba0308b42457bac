"""Seeded generators of gridworld maps for :class:`~smile_sb3.envs.FourRoomEnv` (issue 21).

Three families, each a function of a seed (and optional parameters; a parameter left out is
drawn from the seed):

- ``"rooms"``: rooms and doors. ``rooms`` rooms (2 to 12) laid out on a grid of room slots
  (rows of unequal heights, columns of unequal widths), joined by doors of ``door_width`` cells
  (1 or 2) along a random spanning tree of the neighbouring rooms, plus a few extra doors
  (``extra_doors``, a share of the remaining neighbour pairs) that make loops.
- ``"maze"``: a maze of one-cell corridors (a depth-first "recursive backtracker" maze on a
  ``height`` x ``width`` grid of corridor cells), with ``loops`` (a share of its inner walls)
  knocked out so that it is not a tree.
- ``"open"``: an open room of ``height`` x ``width`` cells with ``obstacles`` (a share of the
  cells) walled in as random blocks; the largest connected part is kept.

Every generated map is connected (every free cell reachable from every other), has an outer
wall, and has between 50 and 1,000 free cells when its size is drawn from the seed (a size
drawn out of that range is drawn again). The text uses :class:`FourRoomEnv`'s ASCII format
(``w`` wall, space free), so
``FourRoomEnv(map=generate_map("maze", 3))`` is the world; ``FourRoomEnv(map="maze:3")`` is the
same, the form to use in ``--env-kwargs`` and configs.

Example:
    >>> from smile_sb3.envs import FourRoomEnv
    >>> m = generate("rooms", seed=0, rooms=2, door_width=1)
    >>> m.params["rooms"], m.free_cells == FourRoomEnv(map=m.text).n_states
    (2, True)
    >>> generate_map("maze", 3) == generate_map("maze", 3)
    True
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["FAMILIES", "GeneratedMap", "generate", "generate_map", "parse_map_spec"]

FAMILIES = ("rooms", "maze", "open")
"""The map families :func:`generate` draws."""

MIN_FREE, MAX_FREE = 50, 1000
"""The free-cell range of a map whose size is drawn from the seed."""

_SPEC = re.compile(r"^(rooms|maze|open):(\d+)$")


@dataclass(frozen=True)
class GeneratedMap:
    """A generated map: its text (``FourRoomEnv``'s format) and how it was made."""

    family: str
    seed: int
    text: str
    params: dict[str, Any] = field(default_factory=dict)
    """The parameters used (those given and those drawn from the seed); ``"rooms"`` maps also
    have ``doors`` (their number) and ``door_cells`` (per door, its ``(row, col)`` cells)."""

    @property
    def grid(self) -> np.ndarray:
        """Boolean array, ``True`` on walls."""
        return np.array([[c == "w" for c in row] for row in self.text.split("\n")], dtype=bool)

    @property
    def free_cells(self) -> int:
        """Number of free cells (= ``FourRoomEnv(map=text).n_states``)."""
        return int((~self.grid).sum())

    @property
    def spec(self) -> str:
        """``"family:seed"`` (the same map when every parameter was drawn from the seed)."""
        return f"{self.family}:{self.seed}"


def _check_int(name: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int in [{lo}, {hi}], got {value!r}")
    if not lo <= int(value) <= hi:
        raise ValueError(f"{name} must lie in [{lo}, {hi}], got {value}")
    return int(value)


def _check_share(name: str, value: Any, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise TypeError(f"{name} must be a float in [0, {hi}], got {value!r}")
    if not 0.0 <= float(value) <= hi:
        raise ValueError(f"{name} must lie in [0, {hi}], got {value}")
    return float(value)


def _text(walls: np.ndarray) -> str:
    return "\n".join("".join("w" if w else " " for w in row) for row in walls)


def _largest_component(walls: np.ndarray) -> np.ndarray:
    """``walls`` with every free cell outside the largest 4-connected free part walled in."""
    h, w = walls.shape
    label = -np.ones((h, w), dtype=np.int64)
    sizes: list[int] = []
    for i in range(h):
        for j in range(w):
            if walls[i, j] or label[i, j] >= 0:
                continue
            k, n = len(sizes), 0
            label[i, j] = k
            queue = deque([(i, j)])
            while queue:
                a, b = queue.popleft()
                n += 1
                for c, d in ((a + 1, b), (a - 1, b), (a, b + 1), (a, b - 1)):
                    if 0 <= c < h and 0 <= d < w and not walls[c, d] and label[c, d] < 0:
                        label[c, d] = k
                        queue.append((c, d))
            sizes.append(n)
    out = walls.copy()
    if sizes:
        out[label != int(np.argmax(sizes))] = True
    return out


def _rooms(rng: np.random.Generator, p: dict[str, Any]) -> np.ndarray:
    n = p["rooms"]
    cols = int(np.ceil(np.sqrt(n)))
    rows = int(np.ceil(n / cols))
    slots = [(r, c) for r in range(rows) for c in range(cols)][:n]
    side_lo, side_hi = p["room_side"]
    heights = rng.integers(side_lo, side_hi + 1, size=rows)
    widths = rng.integers(side_lo, side_hi + 1, size=cols)
    top = np.concatenate([[1], 1 + np.cumsum(heights + 1)[:-1]])
    left = np.concatenate([[1], 1 + np.cumsum(widths + 1)[:-1]])
    walls = np.ones((int(top[-1] + heights[-1] + 1), int(left[-1] + widths[-1] + 1)), bool)
    for r, c in slots:
        walls[top[r] : top[r] + heights[r], left[c] : left[c] + widths[c]] = False
    # the unused slots of a partial last row stay walls; crop the columns they leave empty
    present = set(slots)
    pairs = [
        ((r, c), (r2, c2))
        for r, c in slots
        for r2, c2 in ((r, c + 1), (r + 1, c))
        if (r2, c2) in present
    ]
    # a random spanning tree (randomized Kruskal), then extra doors for loops
    order = rng.permutation(len(pairs))
    parent = {s: s for s in slots}

    def find(s: tuple[int, int]) -> tuple[int, int]:
        while parent[s] != s:
            parent[s] = parent[parent[s]]
            s = parent[s]
        return s

    doors, rest = [], []
    for k in order:
        a, b = pairs[k]
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
            doors.append(pairs[k])
        else:
            rest.append(pairs[k])
    n_extra = round(p["extra_doors"] * len(rest))
    doors += rest[:n_extra]
    dw = p["door_width"]
    door_cells: list[list[tuple[int, int]]] = []
    for (r, c), (r2, c2) in doors:
        if r2 == r:  # side by side: a door in the vertical wall between them
            x = left[c] + widths[c]
            lo = max(top[r], top[r2])
            hi = min(top[r] + heights[r], top[r2] + heights[r2])
            y = int(rng.integers(lo, hi - dw + 1))
            walls[y : y + dw, x] = False
            door_cells.append([(int(y + k), int(x)) for k in range(dw)])
        else:  # one above the other: a door in the horizontal wall
            y = top[r] + heights[r]
            lo = max(left[c], left[c2])
            hi = min(left[c] + widths[c], left[c2] + widths[c2])
            x = int(rng.integers(lo, hi - dw + 1))
            walls[y, x : x + dw] = False
            door_cells.append([(int(y), int(x + k)) for k in range(dw)])
    p["doors"] = len(doors)
    p["door_cells"] = door_cells
    return walls


def _maze(rng: np.random.Generator, p: dict[str, Any]) -> np.ndarray:
    h, w = p["height"], p["width"]
    walls = np.ones((2 * h + 1, 2 * w + 1), dtype=bool)
    seen = np.zeros((h, w), dtype=bool)
    stack = [(int(rng.integers(h)), int(rng.integers(w)))]
    seen[stack[0]] = True
    walls[2 * stack[0][0] + 1, 2 * stack[0][1] + 1] = False
    while stack:
        i, j = stack[-1]
        nxt = [
            (a, b)
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1))
            if 0 <= a < h and 0 <= b < w and not seen[a, b]
        ]
        if not nxt:
            stack.pop()
            continue
        a, b = nxt[int(rng.integers(len(nxt)))]
        seen[a, b] = True
        walls[2 * a + 1, 2 * b + 1] = False
        walls[i + a + 1, j + b + 1] = False  # the wall between (i, j) and (a, b)
        stack.append((a, b))
    inner = [
        (y, x)
        for y in range(1, 2 * h)
        for x in range(1, 2 * w)
        if walls[y, x] and (y % 2) != (x % 2)  # a wall between two corridor cells
    ]
    n_loops = round(p["loops"] * len(inner))
    for k in rng.permutation(len(inner))[:n_loops]:
        walls[inner[k]] = False
    return walls


def _open(rng: np.random.Generator, p: dict[str, Any]) -> np.ndarray:
    h, w = p["height"], p["width"]
    walls = np.ones((h + 2, w + 2), dtype=bool)
    walls[1:-1, 1:-1] = False
    target = round(p["obstacles"] * h * w)
    placed = 0
    while placed < target:
        bh, bw = int(rng.integers(1, 3)), int(rng.integers(1, 4))
        if rng.random() < 0.5:
            bh, bw = bw, bh
        y, x = int(rng.integers(1, h + 1)), int(rng.integers(1, w + 1))
        block = walls[y : min(y + bh, h + 1), x : min(x + bw, w + 1)]
        placed += int((~block).sum())
        block[:] = True
    return _largest_component(walls)


def _draw(
    family: str, rng: np.random.Generator, params: dict[str, Any]
) -> tuple[dict[str, Any], np.ndarray]:
    """Parameters (given or drawn) and the walls of one map."""
    p: dict[str, Any] = {}
    if family == "rooms":
        p["rooms"] = _check_int("rooms", params.get("rooms", int(rng.integers(2, 13))), 2, 12)
        p["door_width"] = _check_int(
            "door_width", params.get("door_width", int(rng.integers(1, 3))), 1, 2
        )
        if "room_side" in params:
            side = params["room_side"]
            if not (isinstance(side, (tuple, list)) and len(side) == 2):
                raise TypeError(f"room_side must be a (lo, hi) pair of ints, got {side!r}")
            lo, hi = (_check_int("room_side", v, 2, 20) for v in side)
            if lo > hi or hi < p["door_width"]:
                raise ValueError(f"room_side must have lo <= hi and hi >= door_width, got {side}")
        else:
            # free cells ~ rooms * side^2: aim at a total drawn log-uniformly in [60, 900]
            total = float(np.exp(rng.uniform(np.log(60), np.log(900))))
            side_mid = max(3.0, np.sqrt(total / p["rooms"]))
            lo = max(3, int(np.floor(side_mid * 0.75)))
            hi = max(lo, int(np.ceil(side_mid * 1.25)))
        p["room_side"] = (max(lo, p["door_width"]), hi)
        p["extra_doors"] = _check_share("extra_doors", params.get("extra_doors", 0.25), 1.0)
        walls = _rooms(rng, p)
    elif family == "maze":
        # free cells ~ 2 h w: h w drawn so that there are about 50-1,000
        cells = float(np.exp(rng.uniform(np.log(28), np.log(480))))
        h0 = max(3, round(np.sqrt(cells) * rng.uniform(0.8, 1.25)))
        p["height"] = _check_int("height", params.get("height", min(30, h0)), 3, 30)
        w0 = max(3, round(cells / p["height"]))
        p["width"] = _check_int("width", params.get("width", min(30, w0)), 3, 30)
        p["loops"] = _check_share("loops", params.get("loops", 0.1), 1.0)
        walls = _maze(rng, p)
    else:
        obstacles = params.get("obstacles", float(rng.uniform(0.1, 0.25)))
        p["obstacles"] = _check_share("obstacles", obstacles, 0.4)
        cells = float(np.exp(rng.uniform(np.log(65), np.log(1200))))
        h0 = max(5, round(np.sqrt(cells) * rng.uniform(0.8, 1.25)))
        p["height"] = _check_int("height", params.get("height", min(40, h0)), 5, 40)
        w0 = max(5, round(cells / p["height"]))
        p["width"] = _check_int("width", params.get("width", min(40, w0)), 5, 40)
        walls = _open(rng, p)
    return p, walls


def generate(family: str, seed: int, **params: Any) -> GeneratedMap:
    """A map of ``family`` drawn with ``seed``; parameters left out are drawn from the seed.

    Args:
        family: ``"rooms"``, ``"maze"`` or ``"open"``.
        seed: any int >= 0; the same seed and parameters give the same map.
        **params: ``rooms`` (2-12), ``door_width`` (1-2), ``room_side`` ((lo, hi) cells, within
            2-20; default drawn so the map has about 50-1,000 free cells), ``extra_doors``
            (share in [0, 1], default 0.25) for ``"rooms"``; ``height``, ``width`` (corridor
            cells, 3-30) and ``loops`` (share in [0, 1], default 0.1) for ``"maze"``;
            ``height``, ``width`` (5-40) and ``obstacles`` (share in [0, 0.4], default drawn in
            [0.1, 0.25]) for ``"open"``.

    Raises:
        ValueError / TypeError: an unknown family or parameter, or a value out of its range.
    """
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {list(FAMILIES)}, got {family!r}")
    seed = _check_int("seed", seed, 0, 2**63 - 1)
    allowed = {
        "rooms": {"rooms", "door_width", "room_side", "extra_doors"},
        "maze": {"height", "width", "loops"},
        "open": {"height", "width", "obstacles"},
    }[family]
    unknown = set(params) - allowed
    if unknown:
        raise TypeError(
            f"generate({family!r}) got unknown parameters {sorted(unknown)}; it takes "
            f"{sorted(allowed)}"
        )
    rng = np.random.default_rng([seed, FAMILIES.index(family)])
    sized = {"rooms": {"room_side"}, "maze": {"height", "width"}, "open": {"height", "width"}}
    free_size = not (sized[family] & set(params))
    for _ in range(100):
        p, walls = _draw(family, rng, params)
        if not free_size or MIN_FREE <= int((~walls).sum()) <= MAX_FREE:
            break
    else:  # pragma: no cover - the size draws land in range within a few tries
        raise RuntimeError(f"no {family} map of {MIN_FREE}-{MAX_FREE} free cells in 100 draws")
    return GeneratedMap(family=family, seed=seed, text=_text(walls), params=p)


def generate_map(family: str, seed: int, **params: Any) -> str:
    """The text of :func:`generate` (``FourRoomEnv(map=...)``'s format)."""
    return generate(family, seed, **params).text


def parse_map_spec(spec: str) -> str | None:
    """The map text of a ``"family:seed"`` spec (e.g. ``"maze:3"``), or ``None`` where ``spec``
    is a map's text (it has several lines, or no ``:``).

    Raises:
        ValueError: a one-line ``spec`` with a ``:`` that is not ``family:seed``.
    """
    text = spec.strip()
    m = _SPEC.match(text)
    if m:
        return generate_map(m.group(1), int(m.group(2)))
    if ":" in text and "\n" not in text:
        raise ValueError(
            f"a generated map is 'family:seed' with family one of {list(FAMILIES)} and seed an "
            f"int >= 0, got {spec!r}"
        )
    return None
