"""Callbacks: for the SMILe development loop, and for SB3 training on options.

:class:`OptionStatsCallback` (an SB3 ``BaseCallback``) is imported on first use, so that
tabular-only use of smile_sb3 does not load torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from smile_sb3.callbacks.development import (
    DevelopmentCallback,
    DevelopmentCallbackList,
    DevelopmentProgressBar,
)
from smile_sb3.callbacks.tensorboard import TensorBoardDevelopmentCallback, interest_image

if TYPE_CHECKING:
    from smile_sb3.callbacks.option_stats import OptionStatsCallback

__all__ = [
    "DevelopmentCallback",
    "DevelopmentCallbackList",
    "DevelopmentProgressBar",
    "OptionStatsCallback",
    "TensorBoardDevelopmentCallback",
    "interest_image",
]


def __getattr__(name: str) -> Any:
    if name == "OptionStatsCallback":
        from smile_sb3.callbacks.option_stats import OptionStatsCallback

        return OptionStatsCallback
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
