"""Deprecated: this module moved to :mod:`smile_sb3.skills.dqn`.

Its names still resolve here (with a ``DeprecationWarning``) through a module ``__getattr__``:
the import happens on first use only, so ``smdp_dqn`` (a floor below ``skills``) never imports
``skills`` while it loads, and the two packages do not import each other.
"""

from __future__ import annotations

import warnings
from typing import Any

_MOVED = (
    "DQNSkillLearner",
    "NetworkOption",
    "availability_table",
    "greedy_table",
    "space_from_json",
    "space_to_json",
)
__all__ = list(_MOVED)  # resolved by __getattr__


def moved(name: str, old: str, stacklevel: int = 2) -> Any:
    """``smile_sb3.skills.dqn.<name>``, with a warning that ``old.<name>`` is deprecated."""
    if name not in _MOVED:
        raise AttributeError(f"module {old!r} has no attribute {name!r}")
    from smile_sb3.skills import dqn  # deprecated path, resolved on first use (see above)

    warnings.warn(
        f"{old}.{name} moved to smile_sb3.skills.{name}; import it from there",
        DeprecationWarning,
        stacklevel=stacklevel + 1,
    )
    return getattr(dqn, name)


def __getattr__(name: str) -> Any:
    return moved(name, __name__)
