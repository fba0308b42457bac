"""TensorBoard logging of the SMILe development loop (one step per iteration)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from smile_sb3.callbacks.development import DevelopmentCallback

if TYPE_CHECKING:
    from smile_sb3.options import Option
    from smile_sb3.smile import IterationRecord, SMILe

__all__ = ["TensorBoardDevelopmentCallback", "interest_image"]

_NAN_COLOR = np.array([48, 48, 48], dtype=np.uint8)
_SUBGOAL_COLOR = np.array([230, 30, 30], dtype=np.uint8)


def interest_image(
    grid: np.ndarray, subgoal: tuple[int, int] | None = None, cell_px: int = 12
) -> np.ndarray:
    """Colour a grid of values (viridis, ``nan`` dark grey) as an HWC ``uint8`` image.

    Args:
        grid: values of shape ``(rows, cols)``; ``nan`` marks walls and unvisited cells.
        subgoal: ``(row, col)`` to outline in red, or ``None``.
        cell_px: pixels per cell side.

    Returns:
        Array of shape ``(rows * cell_px, cols * cell_px, 3)``, dtype ``uint8``.

    Example:
        >>> interest_image(np.array([[0.0, 1.0], [np.nan, 0.5]]), (0, 1), cell_px=2).shape
        (4, 4, 3)
    """
    import matplotlib

    if cell_px < 1:
        raise ValueError(f"cell_px must be >= 1, got {cell_px}")
    values = np.asarray(grid, dtype=np.float64)
    finite = np.isfinite(values)
    lo = float(values[finite].min()) if finite.any() else 0.0
    hi = float(values[finite].max()) if finite.any() else 1.0
    scaled = np.where(finite, (values - lo) / (hi - lo) if hi > lo else 0.5, 0.0)
    rgba = matplotlib.colormaps["viridis"](scaled)
    rgb = (rgba[..., :3] * 255).round().astype(np.uint8)
    rgb[~finite] = _NAN_COLOR
    img = np.repeat(np.repeat(rgb, cell_px, axis=0), cell_px, axis=1)
    if subgoal is not None:
        r, c = subgoal
        w = max(1, cell_px // 6)
        block = img[r * cell_px : (r + 1) * cell_px, c * cell_px : (c + 1) * cell_px]
        block[:w] = block[-w:] = _SUBGOAL_COLOR
        block[:, :w] = block[:, -w:] = _SUBGOAL_COLOR
    return np.ascontiguousarray(img)


class TensorBoardDevelopmentCallback(DevelopmentCallback):
    """Write each development iteration to TensorBoard (global step = iteration index).

    Tags (``k`` = iteration):

    - ``development/subgoal`` (``-1`` when nothing was interesting), ``development/n_options``,
      ``development/babbling_phases``, ``development/repeated_babbling``,
      ``development/prominence``, ``development/initiation_size``;
    - ``steps/<phase>_<unit>``: every entry of ``record.steps`` (primitive steps, decisions and
      episodes of babbling and acquisition); ``seconds/<phase>``: wall time per phase;
    - ``events/<name>``: babbling event counts (``info["events"]``, e.g. Playworld's);
    - ``interest/map`` (grid worlds, see :func:`smile_sb3.plotting.grid_layout`): ``I`` on the
      grid as an RGB image, the subgoal outlined in red; ``interest/local_map``: ``rho``;
    - ``interest/global`` and ``interest/local``: histograms of ``I`` and ``rho`` (any env);
    - ``babbling/visits``: histogram of the babbling decision counts per state.

    Args:
        log_dir: folder of the event files (created if needed).
        cell_px: pixels per grid cell in the images.
        images: write the interest images (grid worlds only).
        flush_secs: how often the writer flushes to disk.

    Example:
        >>> import tempfile, gymnasium as gym, smile_sb3
        >>> from smile_sb3 import SMILe
        >>> agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, babbling_episodes=2,
        ...               acquisition_episodes=10)
        >>> log_dir = tempfile.mkdtemp()  # then: tensorboard --logdir <log_dir>
        >>> _ = agent.develop(1, callback=TensorBoardDevelopmentCallback(log_dir))
        >>> any(name.startswith("events.out.tfevents") for name in os.listdir(log_dir))
        True
    """

    def __init__(
        self,
        log_dir: str | os.PathLike[str],
        cell_px: int = 12,
        images: bool = True,
        flush_secs: int = 10,
    ) -> None:
        if int(cell_px) < 1:
            raise ValueError(f"cell_px must be >= 1, got {cell_px!r}")
        self.log_dir = os.fspath(log_dir)
        self.cell_px = int(cell_px)
        self.images = bool(images)
        self.flush_secs = int(flush_secs)
        self.writer: Any = None
        self._layout: tuple[tuple[int, int], list[tuple[int, int]]] | None = None

    def on_development_start(self, agent: SMILe, n_skills: int | None) -> None:
        from torch.utils.tensorboard import SummaryWriter

        from smile_sb3.plotting import grid_layout

        self.writer = SummaryWriter(self.log_dir, flush_secs=self.flush_secs)
        self._layout = grid_layout(agent.env) if self.images else None
        self.writer.add_text(
            "development/config",
            "  \n".join(f"{k}: {v}" for k, v in sorted(agent.get_config().items())),
            len(agent.options),
        )

    def on_iteration_end(self, agent: SMILe, record: IterationRecord) -> bool | None:
        w = self.writer
        if w is None:
            return True
        k = record.iteration
        scalars: dict[str, float] = {
            "development/subgoal": -1 if record.subgoal is None else record.subgoal,
            "development/n_options": len(agent.options),
            "development/babbling_phases": record.babbling_phases,
            "development/repeated_babbling": record.repeated_babbling,
            "development/prominence": record.prominence,
            "development/initiation_size": record.initiation_size,
        }
        scalars.update({f"steps/{name}": v for name, v in record.steps.items()})
        scalars.update({f"seconds/{name}": v for name, v in record.seconds.items()})
        scalars.update({f"events/{name}": v for name, v in record.events.items()})
        for tag, value in scalars.items():
            w.add_scalar(tag, float(value), k)
        # histograms over the visited states (the record stores those only)
        interest = np.asarray(record.visited_interest, dtype=float)
        local = np.asarray(record.visited_local_interest, dtype=float)
        if np.isfinite(interest).any():
            w.add_histogram("interest/global", interest[np.isfinite(interest)], k)
        if local.size:
            w.add_histogram("interest/local", local, k)
        if record.visited_counts:
            w.add_histogram("babbling/visits", np.asarray(record.visited_counts, float), k)
        if self._layout is not None and record.visited_interest:
            from smile_sb3.plotting import grid_values

            cells = self._layout[1]
            sg = record.subgoal
            cell = cells[sg] if sg is not None and 0 <= sg < len(cells) else None
            grid = grid_values(self._layout, list(record.interest))
            img = interest_image(grid, cell, self.cell_px)
            w.add_image("interest/map", img, k, dataformats="HWC")
            if local.size:
                grid_l = grid_values(self._layout, record.local_interest)
                w.add_image(
                    "interest/local_map",
                    interest_image(grid_l, cell, self.cell_px),
                    k,
                    dataformats="HWC",
                )
        w.flush()
        return True

    def on_acquisition_end(self, agent: SMILe, record: IterationRecord, option: Option) -> None:
        if self.writer is not None:
            self.writer.add_text("development/options", f"{option!r}", record.iteration)

    def on_development_end(self, agent: SMILe) -> None:
        if self.writer is not None:
            n = len(agent.options)
            self.writer.add_scalar("development/flattened", float(agent.flattened), n)
            self.writer.flush()
            self.writer.close()
            self.writer = None
