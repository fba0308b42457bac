"""Deprecated: ``ENGINES`` and ``check_engine`` moved to :mod:`~smile_sb3.experiments.settings`,
``choose_engine`` to :mod:`~smile_sb3.experiments.protocol`; the old names still resolve here,
with a ``DeprecationWarning``."""

from __future__ import annotations

from typing import Any

from smile_sb3.experiments._common import forward

_MOVED = {"ENGINES": "settings", "check_engine": "settings", "choose_engine": "protocol"}
__all__ = sorted(_MOVED)  # resolved by __getattr__


def __getattr__(name: str) -> Any:
    return forward(__name__, _MOVED, name)
