"""Deprecated: the helpers that lived here moved to the protocol's rooms (``settings``,
``runner``, ``stats``, ``analysis``; ``_ROOMS`` below says which went where). Their old names still
resolve here, with a ``DeprecationWarning``.
"""

from __future__ import annotations

import importlib
from typing import Any

from smile_sb3._validation import warn_moved

_ROOMS = {
    "settings": "check_jobs task_learner_kwargs dataclass_field_docs add_dataclass_args "
    "dataclass_from_args",
    "runner": "task_seed run_tasks",
    "stats": "bootstrap_ci",
    "analysis": "OptionModel DecisionModel option_models decision_model "
    "mean_first_passage_times diffusion_times diffusion_time",
}
_MOVED = {name: room for room, names in _ROOMS.items() for name in names.split()}
__all__ = sorted(_MOVED)  # resolved by __getattr__


def forward(module: str, moved: dict[str, str], name: str) -> Any:
    """``name`` of the room ``moved[name]`` of the experiments, with a ``DeprecationWarning``
    that ``module.name`` moved there (for the deprecated modules' ``__getattr__``)."""
    if name not in moved:
        raise AttributeError(f"module {module!r} has no attribute {name!r}")
    new = f"smile_sb3.experiments.{moved[name]}"
    return warn_moved(getattr(importlib.import_module(new), name), f"{module}.{name}", new, 4)


def __getattr__(name: str) -> Any:
    return forward(__name__, _MOVED, name)
