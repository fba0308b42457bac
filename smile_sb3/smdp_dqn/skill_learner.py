"""Deprecated: this module moved to :mod:`smile_sb3.skills.dqn`.

Its names still resolve here (with a ``DeprecationWarning``) through a module ``__getattr__``:
the import happens on first use only, so ``smdp_dqn`` (a floor below ``skills``) never imports
``skills`` while it loads, and the two packages do not import each other.
"""

from __future__ import annotations

from typing import Any

from smile_sb3._validation import warn_moved

_MOVED = (
    "DQNSkillLearner NetworkOption availability_table greedy_table space_from_json space_to_json"
).split()
__all__ = list(_MOVED)  # resolved by __getattr__


def __getattr__(name: str) -> Any:
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from smile_sb3.skills import dqn  # deprecated path, resolved on first use (see above)

    return warn_moved(getattr(dqn, name), f"{__name__}.{name}", f"smile_sb3.skills.{name}")
