"""SMDP DQN: DQN over primitives and options (``gamma**k`` bootstraps, option masks).

``DQNSkillLearner`` and ``NetworkOption`` moved to :mod:`smile_sb3.skills`; importing them from
here still works (with a ``DeprecationWarning``).
"""

from typing import Any

from smile_sb3.smdp_dqn.buffers import (
    SMDPDictReplayBuffer,
    SMDPDictReplayBufferSamples,
    SMDPReplayBuffer,
    SMDPReplayBufferSamples,
)
from smile_sb3.smdp_dqn.policies import CnnPolicy, MaskableDQNPolicy, MlpPolicy, MultiInputPolicy
from smile_sb3.smdp_dqn.smdp_dqn import SMDPDQN

__all__ = [  # DQNSkillLearner, NetworkOption: deprecated here (see __getattr__)
    "SMDPDQN",
    "CnnPolicy",
    "DQNSkillLearner",
    "MaskableDQNPolicy",
    "MlpPolicy",
    "MultiInputPolicy",
    "NetworkOption",
    "SMDPDictReplayBuffer",
    "SMDPDictReplayBufferSamples",
    "SMDPReplayBuffer",
    "SMDPReplayBufferSamples",
]

_MOVED = ("DQNSkillLearner", "NetworkOption")


def __getattr__(name: str) -> Any:
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from smile_sb3.smdp_dqn import skill_learner

    return skill_learner.moved(name, __name__, stacklevel=3)
