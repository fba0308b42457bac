"""Skill learners: how SMILe learns the option to a subgoal.

:mod:`~smile_sb3.skills.base` holds the :class:`SkillLearner` protocol, the
:class:`AcquisitionSettings` and the one acquisition env (:func:`make_acquisition_env`) that
both learners train on; :mod:`~smile_sb3.skills.tabular` the tabular learner (Eq. 3, the
default); :mod:`~smile_sb3.skills.dqn` the function-approximation learner and its
:class:`NetworkOption` (importing this package registers the ``"network"`` option kind).
"""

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
from smile_sb3.skills.dqn import DQNSkillLearner, NetworkOption
from smile_sb3.skills.tabular import TabularSkillLearner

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
