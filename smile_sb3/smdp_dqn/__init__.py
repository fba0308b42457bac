"""SMDP DQN: DQN over primitives and options (``gamma**k`` bootstraps, option masks).

``DQNSkillLearner`` and ``NetworkOption`` moved to :mod:`smile_sb3.skills`; importing them from
here still works (with a ``DeprecationWarning``).
"""

from typing import Any

from smile_sb3._validation import warn_moved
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
    from smile_sb3.skills import dqn  # deprecated path, resolved on first use (no circle)

    return warn_moved(getattr(dqn, name), f"{__name__}.{name}", f"smile_sb3.skills.{name}")
