"""The experiments' reports: markdown cells and tables, and the pieces of their figures.

Each experiment keeps the layout of its own tables and figures; the pieces they share live here.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from smile_sb3.experiments.settings import dataclass_from_args

__all__ = [
    "cell_text",
    "ci_cell",
    "ci_cells",
    "cli_runner",
    "grid_panel",
    "pyplot",
    "save_figure",
    "table",
    "write_json",
    "write_outputs",
    "write_text",
]


def ci_cell(value: float, ci: Sequence[float], spec: str | Callable[[float], str] = ".3f") -> str:
    """``value [low, high]``, each formatted with ``spec`` (a format spec or a function).

    Example:
        >>> ci_cell(0.5, [0.25, 0.75]), ci_cell(2.0, [1.0, 3.0], lambda x: f"{x:g}x")
        ('0.500 [0.250, 0.750]', '2x [1x, 3x]')
    """
    f = spec if callable(spec) else lambda x: f"{x:{spec}}"
    return f"{f(value)} [{f(ci[0])}, {f(ci[1])}]"


def ci_cells(
    row: Mapping[str, Any], keys: Iterable[str], spec: str | Callable[[float], str] = ".3f"
) -> list[str]:
    """:func:`ci_cell` of ``row[k]`` and its interval ``row[k + "_ci"]`` for each ``k`` of ``keys``.

    Example:
        >>> ci_cells({"mean": 1.0, "mean_ci": [0.5, 2.0]}, ["mean"], ".1f")
        ['1.0 [0.5, 2.0]']
    """
    return [ci_cell(row[k], row[f"{k}_ci"], spec) for k in keys]


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    """The lines of a markdown table.

    Example:
        >>> print("\\n".join(table(["a", "b"], [[1, 2]])))
        | a | b |
        |---|---|
        | 1 | 2 |
    """
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    from smile_sb3.options import atomic_write_bytes

    atomic_write_bytes(path, text.encode())


def write_json(path: Path, obj: Any, indent: int | None = 1, newline: bool = False) -> None:
    """Write ``json.dumps(obj, indent=indent)`` (and a final newline with ``newline``) to
    ``path`` atomically."""
    write_text(path, json.dumps(obj, indent=indent) + ("\n" if newline else ""))


def write_outputs(
    out: Path,
    results: dict[str, Any],
    timing: dict[str, Any],
    tables: str | None = None,
    *,
    newline: bool = False,
) -> dict[str, Any]:
    """An experiment's last writes: ``table.md`` (``tables``, where given), ``results.json``
    (deterministic), then ``timing.json`` (wall times; a final newline with ``newline``), and
    ``results["timing"] = timing`` (after ``results.json`` is written); return ``results``."""
    if tables is not None:
        write_text(out / "table.md", tables)
    write_json(out / "results.json", results)
    write_json(out / "timing.json", timing, newline=newline)
    results["timing"] = timing
    return results


def cli_runner(
    cls: type, run: Callable[[Any], dict[str, Any]], tables: Callable[[Any], str], wrote: str
) -> Callable[[Any], int]:
    """The ``func`` of an experiment's sub-command: build the config ``cls`` from the parsed
    options, ``run`` it, print ``tables(results)``, the wall time and jobs of
    ``results["timing"]`` and ``wrote <out>/results.json<wrote>``; exit status 0."""

    def run_cli(args: Any) -> int:
        cfg: Any = dataclass_from_args(cls, args)
        results = run(cfg)
        t = results["timing"]
        print(tables(results), end="")
        print(f"\nwall time {t['wall_s']:.1f} s with {t['jobs']} jobs")
        print(f"wrote {Path(cfg.out) / 'results.json'}{wrote}")
        return 0

    return run_cli


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path, dpi: int = 110) -> str:
    """Lay out, write and close ``fig``; return the file name."""
    plt = pyplot()
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path.name


def grid_panel(ax: Any, env: Any, values: np.ndarray, title: str, fontsize: int = 8) -> Any:
    """Draw per-state ``values`` on ``env``'s map (walls dark), the start marked ``S``."""
    import matplotlib

    cmap = matplotlib.colormaps["magma"].with_extremes(bad="#1b3a5c")
    im = ax.imshow(
        np.ma.masked_invalid(env.grid_values(values)), cmap=cmap, interpolation="nearest"
    )
    r0, c0 = env.cell(env.start_state)
    ax.text(c0, r0, "S", color="cyan", ha="center", va="center", fontsize=fontsize)
    ax.set_title(title, fontsize=fontsize)
    ax.set_xticks([])
    ax.set_yticks([])
    return im


def cell_text(ax: Any, x: float, y: float, text: str, white: bool) -> None:
    """Write ``text`` centred on the image cell ``(x, y)`` (7 pt), white (on dark) or black."""
    ax.text(x, y, text, color="white" if white else "black", ha="center", va="center", fontsize=7)
