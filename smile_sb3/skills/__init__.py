"""Skill learners: how SMILe learns the option to a subgoal.

:mod:`~smile_sb3.skills.base` holds the :class:`SkillLearner` protocol, the :class:`SkillTask`
and :class:`AcquisitionSettings` a learner is given, and the one acquisition env
(:func:`make_acquisition_env`) that every learner trains on; :mod:`~smile_sb3.skills.tabular`
the tabular learner (Eq. 3, the default); :mod:`~smile_sb3.skills.dqn` the function-approximation
learner and its :class:`NetworkOption`. ``DQNSkillLearner`` and ``NetworkOption`` are imported
on first use (they load torch), and the ``"network"`` option kind is declared here, so that an
options file holding network options loads without importing anything first.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from smile_sb3.options import declare_option_kind
from smile_sb3.skills.base import (
    AcquiredSkill,
    AcquisitionEnv,
    AcquisitionSettings,
    SkillLearner,
    SkillTask,
    StartWalk,
    VisitCounter,
    make_acquisition_env,
)
from smile_sb3.skills.tabular import TabularSkillLearner

if TYPE_CHECKING:
    from smile_sb3.skills.dqn import DQNSkillLearner, NetworkOption

__all__ = [
    "AcquiredSkill",
    "AcquisitionEnv",
    "AcquisitionSettings",
    "DQNSkillLearner",
    "NetworkOption",
    "SkillLearner",
    "SkillTask",
    "StartWalk",
    "TabularSkillLearner",
    "VisitCounter",
    "make_acquisition_env",
]

declare_option_kind("network", "smile_sb3.skills.dqn")
_LAZY = ("DQNSkillLearner", "NetworkOption")


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from smile_sb3.skills import dqn  # torch and SB3: on first use only

    return getattr(dqn, name)
