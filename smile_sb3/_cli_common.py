"""What the ``smile-sb3`` sub-commands share: the user-error type, argument parsers, env making.

It sits below :mod:`smile_sb3.cli` and the modules that register sub-commands
(:mod:`smile_sb3.train`, :mod:`smile_sb3.experiments`), so that they need not import the
command line module that imports them.
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["DEFAULT_ENV", "CLIError", "make_env"]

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


def make_env(env_id: str, **kwargs: Any) -> Any:
    """``gym.make(env_id)`` with this package's envs registered and a one-line error."""
    import gymnasium as gym

    import smile_sb3  # noqa: F401  (registers the envs)

    try:
        return gym.make(env_id, **kwargs)
    except gym.error.Error as exc:
        raise CLIError(f"cannot make env {env_id!r}: {exc}") from exc
