"""What the ``smile-sb3`` sub-commands share: the user-error type, argument parsers, env making.

It sits below :mod:`smile_sb3.cli` and the modules that register sub-commands
(:mod:`smile_sb3.train`, :mod:`smile_sb3.experiments`), so that they need not import the
command line module that imports them.
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["DEFAULT_ENV", "CLIError", "check_writable_dir", "make_env"]

DEFAULT_ENV = "smile_sb3/FourRoom-v0"


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


def _int_at_least(low: int, what: str) -> Any:
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = low - 1
        if v < low:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v

    return parse


_positive_int = _int_at_least(1, "a positive integer")
_nonneg_int = _int_at_least(0, "an integer >= 0")


def make_env(env_id: str, *, develop: bool = False, **kwargs: Any) -> Any:
    """``gym.make(env_id)`` with this package's envs registered and a one-line error.

    A MiniGrid id (``MiniGrid-...``, ``BabyAI-...``, ``minigrid:...``) is made with
    :func:`smile_sb3.wrappers.minigrid.make_minigrid`: ``minigrid`` imported, the env wrapped in
    :class:`~smile_sb3.wrappers.MiniGridState` (its arguments taken from ``kwargs``; with
    ``develop=True`` the goal removed), and a line printed that says so. ``develop`` changes
    nothing for other envs.

    Raises:
        CLIError: the env cannot be made (unknown id, bad arguments, ``minigrid`` missing).

    Example:
        >>> make_env("MiniGrid-NoSuchWorld-v0")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        smile_sb3._cli_common.CLIError: cannot make env 'MiniGrid-NoSuchWorld-v0': ...
    """
    import gymnasium as gym

    import smile_sb3  # noqa: F401  (registers the envs)
    from smile_sb3.wrappers.minigrid import is_minigrid_id, make_minigrid

    try:
        if is_minigrid_id(env_id):
            env = make_minigrid(env_id, develop=develop, **kwargs)
            print(f"{env_id}: {_minigrid_note(env)}")
            return env
        return gym.make(env_id, **kwargs)
    except ImportError as exc:
        raise CLIError(f"cannot make env {env_id!r}: {exc}") from None
    except gym.error.Error as exc:
        raise CLIError(f"cannot make env {env_id!r}: {_one_line(exc)}") from exc


def _minigrid_note(env: Any) -> str:
    """What the MiniGrid adapter made of the env, in one line."""
    goal = {None: "the env's own goal", False: "goal removed (task-free development)"}.get(
        env.goal, f"goal at {env.goal}"
    )
    layout = (
        "layouts drawn at reset"
        if env.fixed_layout is None
        else f"layout of seed {env.fixed_layout}"
    )
    return (
        f"MiniGrid env wrapped in smile_sb3.wrappers.MiniGridState: observation "
        f"{env.observation_space} ({', '.join(env.component_names)}), actions "
        f"{', '.join(env.action_names)}, {layout}, {goal}, max_steps {env.unwrapped.max_steps}"
    )


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def check_writable_dir(path: str | Path, flag: str) -> None:
    """Make the folder ``path`` (with parents) and check it takes files; else a ``CLIError``.

    Called before any work, so that a bad ``--out`` fails at once rather than after the work.

    Example:
        >>> import tempfile
        >>> folder = Path(tempfile.mkdtemp())
        >>> check_writable_dir(folder / "new", "--out")
        >>> (folder / "file").write_text("x") and None
        >>> check_writable_dir(folder / "file", "--out")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        smile_sb3._cli_common.CLIError: --out .../file is a file, not a folder: choose a folder
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise CLIError(f"{flag} {p} is a file, not a folder: choose a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=p):
            pass
    except OSError as exc:
        raise CLIError(f"{flag} {p} is not a writable folder ({exc.strerror or exc})") from None


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)
