"""Figures: interest maps of grid worlds, with subgoals marked."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["grid_layout", "grid_values", "plot_interest_map", "plot_interest_maps"]


def grid_layout(env: Any) -> tuple[tuple[int, int], list[tuple[int, int]]] | None:
    """``(shape, cell_of_state)`` for grid worlds, ``None`` for other envs.

    Knows the protocol of this package's envs (``grid_shape`` and ``state_cell(s)``, or
    ``shape`` and ``cell(s)`` as on :class:`~smile_sb3.envs.FourRoomEnv`; also on a wrapper
    with ``n_states``, as :class:`~smile_sb3.wrappers.MiniGridState`) and Gymnasium's toy
    text grids (``nrow``/``ncol`` of FrozenLake, ``shape`` of CliffWalking).

    Example:
        >>> import gymnasium as gym
        >>> shape, cells = grid_layout(gym.make("FrozenLake-v1"))
        >>> shape, cells[5]
        ((4, 4), (1, 1))
    """
    u = getattr(env, "unwrapped", env)
    n = getattr(getattr(u, "observation_space", None), "n", None)
    if u is not env and n is None:  # a wrapper that lays its states out (MiniGridState)
        try:
            shape, cell = env.get_wrapper_attr("grid_shape"), env.get_wrapper_attr("state_cell")
            n_states = env.get_wrapper_attr("n_states")
        except AttributeError:
            pass
        else:
            return tuple(shape), [tuple(cell(s)) for s in range(int(n_states))]
    if hasattr(u, "grid_shape") and hasattr(u, "state_cell") and n is not None:
        return tuple(u.grid_shape), [tuple(u.state_cell(s)) for s in range(int(n))]
    if hasattr(u, "cell") and hasattr(u, "shape") and n is not None:
        return tuple(u.shape), [tuple(u.cell(s)) for s in range(int(n))]
    if hasattr(u, "nrow") and hasattr(u, "ncol") and n is not None:
        ncol = int(u.ncol)
        return (int(u.nrow), ncol), [divmod(s, ncol) for s in range(int(n))]
    shape = getattr(u, "shape", None)
    if isinstance(shape, tuple) and len(shape) == 2 and n is not None and shape[0] * shape[1] == n:
        return (int(shape[0]), int(shape[1])), [divmod(s, int(shape[1])) for s in range(int(n))]
    return None


def grid_values(
    layout: tuple[tuple[int, int], list[tuple[int, int]]], values: Sequence[float | None]
) -> np.ndarray:
    """Lay per-state values on the grid (max over states sharing a cell; ``nan`` elsewhere).

    Example:
        >>> grid_values(((1, 3), [(0, 0), (0, 2)]), [1.0, 2.0]).tolist()
        [[1.0, nan, 2.0]]
    """
    shape, cells = layout
    out = np.full(shape, np.nan)
    for s, v in enumerate(values):
        if v is None or s >= len(cells) or not np.isfinite(v):
            continue
        c = cells[s]
        out[c] = v if np.isnan(out[c]) else max(out[c], v)
    return out


def plot_interest_map(
    env: Any,
    interest: Sequence[float | None],
    subgoals: Sequence[int] = (),
    path: str | os.PathLike[str] | None = None,
    title: str = "SMILe interest",
) -> Any:
    """Draw ``interest`` on the env's grid with the subgoals marked.

    Subgoal ``k`` of ``subgoals`` is labelled ``k``: the iteration that chose it and the index
    of its option (the numbering of ``records.json``).

    Returns the matplotlib figure; saves a PNG when ``path`` is given.

    Raises:
        ValueError: the env is not a grid world (see :func:`grid_layout`).

    Example:
        >>> import gymnasium as gym
        >>> fig = plot_interest_map(gym.make("FrozenLake-v1"), list(range(16)), subgoals=[5])
        >>> len(fig.axes)  # the map and its colour bar
        2
    """
    from matplotlib.figure import Figure  # no pyplot: never touches the user's backend

    layout = _layout(env)
    fig = Figure(figsize=(5, 5 * layout[0][0] / max(layout[0][1], 1) + 0.6))
    _panel(fig, fig.subplots(), layout, interest, list(enumerate(subgoals)), None, title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_interest_maps(
    env: Any,
    records: Sequence[Any],
    path: str | os.PathLike[str] | None = None,
    title: str = "SMILe interest",
    columns: int = 4,
) -> Any:
    """One panel per development iteration: the interest ``I`` after each new skill.

    Panel ``k`` is titled ``iteration k`` (``record.iteration``, as in ``records.json``) and
    marks the subgoals known before it (labelled by the iteration that chose them) and, ringed,
    the subgoal chosen in iteration ``k``: the boredom effect (interest falls where skills
    already lead) shows from panel to panel. Records without interest are left out.

    Args:
        env: a grid world (see :func:`grid_layout`).
        records: :class:`~smile_sb3.smile.IterationRecord` objects (or their dicts).
        path: where to save a PNG, or ``None``.
        title: the figure's title.
        columns: panels per row.

    Returns:
        The matplotlib figure.

    Raises:
        ValueError: the env is not a grid world, or no record has an interest.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3.smile import IterationRecord
        >>> recs = [IterationRecord(iteration=0, n_states=16, visited_states=list(range(16)),
        ...                         visited_interest=list(range(16)), subgoal=15),
        ...         IterationRecord(iteration=1, n_states=16, visited_states=[3, 4],
        ...                         visited_interest=[1.0, 0.5], subgoal=3)]
        >>> fig = plot_interest_maps(gym.make("FrozenLake-v1"), recs)
        >>> [ax.get_title() for ax in fig.axes if ax.get_title()]
        ['iteration 0: subgoal 15', 'iteration 1: subgoal 3']
    """
    from matplotlib.figure import Figure

    layout = _layout(env)
    rows = [_record_row(r) for r in records]
    drawn = [r for r in rows if r.get("interest")]
    if not drawn:
        raise ValueError("no record has an interest to draw")
    ncols = max(1, min(int(columns), len(drawn)))
    nrows = -(-len(drawn) // ncols)
    aspect = layout[0][0] / max(layout[0][1], 1)
    fig = Figure(figsize=(3.6 * ncols, 3.6 * aspect * nrows + 0.8))
    axes = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    earlier = [(int(r["iteration"]), r.get("subgoal")) for r in rows]
    for ax, rec in zip(axes, drawn):
        k = int(rec["iteration"])
        known = [(i, g) for i, g in earlier if i < k and g is not None]
        sub = rec.get("subgoal")
        head = f"iteration {k}: " + (f"subgoal {sub}" if sub is not None else "no subgoal")
        _panel(fig, ax, layout, rec["interest"], known, sub, head)
    for ax in axes[len(drawn) :]:
        ax.set_axis_off()
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def _record_row(r: Any) -> dict[str, Any]:
    """``iteration``, ``subgoal`` and the dense ``interest`` (``None`` where unvisited; a
    subgoal rule's score for rules other than SMILe's) of a record, an
    :class:`~smile_sb3.smile.IterationRecord` or its dict (sparse or older dense)."""
    if not isinstance(r, dict):
        r = r.to_dict()
    row = {"iteration": r["iteration"], "subgoal": r.get("subgoal")}
    # SMILe's interest, or the score of another subgoal rule (smile_sb3.discovery)
    values = r.get("visited_interest") or r.get("visited_rule_scores")
    if values:
        states = r["visited_states"]
        n = max(int(r.get("n_states", 0)), max(states, default=-1) + 1)
        dense: list[float | None] = [None] * n
        for s, v in zip(states, values):
            dense[int(s)] = None if v is None else float(v)
        row["interest"] = dense
    else:
        row["interest"] = r.get("interest") or []
    return row


def _layout(env: Any) -> tuple[tuple[int, int], list[tuple[int, int]]]:
    layout = grid_layout(env)
    if layout is None:
        raise ValueError(f"{env} is not a grid world: no interest map can be drawn")
    return layout


def _panel(
    fig: Any,
    ax: Any,
    layout: tuple[tuple[int, int], list[tuple[int, int]]],
    interest: Sequence[float | None],
    subgoals: Sequence[tuple[int, int]],
    new_subgoal: int | None,
    title: str,
) -> None:
    """Draw one interest map on ``ax``: ``subgoals`` as ``(label, state)`` stars."""
    import matplotlib

    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="#303030")
    img = grid_values(layout, interest)
    im = ax.imshow(np.ma.masked_invalid(img), cmap=cmap, interpolation="nearest")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="I(s)")
    for label, s in subgoals:
        r, c = layout[1][s]
        ax.plot(c, r, marker="*", color="red", markersize=16, markeredgecolor="white")
        ax.annotate(str(label), (c, r), color="white", ha="center", va="center", fontsize=7)
    if new_subgoal is not None:
        r, c = layout[1][new_subgoal]
        ax.plot(c, r, marker="o", markersize=14, markerfacecolor="none", color="red", mew=2)
    ax.set_title(title, fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
