"""Deprecated: ``ENGINES`` and ``check_engine`` moved to :mod:`~smile_sb3.experiments.settings`,
``choose_engine`` to :mod:`~smile_sb3.experiments.protocol`; the old names still resolve here,
with a ``DeprecationWarning``."""

from __future__ import annotations

import importlib
from typing import Any

from smile_sb3._validation import warn_moved

_MOVED = {"ENGINES": "settings", "check_engine": "settings", "choose_engine": "protocol"}
__all__ = sorted(_MOVED)  # resolved by __getattr__


def __getattr__(name: str) -> Any:
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    new = f"smile_sb3.experiments.{_MOVED[name]}"
    return warn_moved(getattr(importlib.import_module(new), name), f"{__name__}.{name}", new)
