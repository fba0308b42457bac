"""Small checks shared by every module (the ground floor: it imports nothing of ours).

Each check returns the value converted to a plain Python number, or raises a ``TypeError`` /
``ValueError`` whose message names the argument and what was received.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

__all__ = ["check_gamma", "check_int", "check_rate", "warn_moved"]


def check_gamma(gamma: float, name: str = "gamma") -> float:
    """Return ``gamma`` as a float if it lies in ``[0, 1)``; raise ``ValueError`` otherwise.

    Example:
        >>> check_gamma(0.9)
        0.9
        >>> check_gamma(1.0)
        Traceback (most recent call last):
        ...
        ValueError: gamma must lie in [0, 1), got 1.0
    """
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a float in [0, 1), got {gamma!r}")
    g = float(gamma)
    if not 0.0 <= g < 1.0:
        raise ValueError(f"{name} must lie in [0, 1), got {gamma!r}")
    return g


def check_rate(x: float, name: str, lo_open: bool) -> float:
    """Return the rate ``x`` as a float if it lies in ``(0, 1]`` (``lo_open``) or ``[0, 1]``.

    Example:
        >>> check_rate(0.6, "learning_rate", lo_open=True)
        0.6
        >>> check_rate(0.0, "learning_rate", lo_open=True)
        Traceback (most recent call last):
        ...
        ValueError: learning_rate must lie in (0, 1], got 0.0
    """
    if isinstance(x, bool) or not isinstance(x, (int, float, np.floating)):
        raise TypeError(f"{name} must be a float, got {x!r}")
    v = float(x)
    ok = (0.0 < v <= 1.0) if lo_open else (0.0 <= v <= 1.0)
    if not ok:
        span = "(0, 1]" if lo_open else "[0, 1]"
        raise ValueError(f"{name} must lie in {span}, got {x!r}")
    return v


def check_int(value: Any, name: str, low: int, *, allow_none: bool = False) -> int | None:
    """Return ``value`` as an int if it is an integer ``>= low`` (or ``None`` if allowed).

    Example:
        >>> check_int(3, "episodes", 1)
        3
        >>> check_int(0, "episodes", 1)
        Traceback (most recent call last):
        ...
        ValueError: episodes must be an int >= 1, got 0
    """
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        extra = " or None" if allow_none else ""
        raise ValueError(f"{name} must be an int >= {low}{extra}, got {value!r}")
    return int(value)


def warn_moved(obj: Any, old: str, new: str, stacklevel: int = 3) -> Any:
    """Return ``obj`` after a ``DeprecationWarning`` that ``old`` moved to ``new``.

    For module ``__getattr__`` functions that keep a moved name importable where it was.

    Example:
        >>> import warnings
        >>> with warnings.catch_warnings(record=True) as caught:
        ...     warnings.simplefilter("always")
        ...     warn_moved(1, "a.x", "b.x")
        1
        >>> str(caught[0].message)
        'a.x moved to b.x; import it from there'
    """
    warnings.warn(f"{old} moved to {new}; import it from there", DeprecationWarning, stacklevel)
    return obj
