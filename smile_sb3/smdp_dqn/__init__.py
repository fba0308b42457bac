"""SMDP DQN: DQN over primitives and options (``gamma**k`` bootstraps, option masks)."""

from smile_sb3.smdp_dqn.buffers import (
    SMDPDictReplayBuffer,
    SMDPDictReplayBufferSamples,
    SMDPReplayBuffer,
    SMDPReplayBufferSamples,
)
from smile_sb3.smdp_dqn.interruption import QNetworkInterrupt
from smile_sb3.smdp_dqn.policies import CnnPolicy, MaskableDQNPolicy, MlpPolicy, MultiInputPolicy
from smile_sb3.smdp_dqn.skill_learner import DQNSkillLearner, NetworkOption
from smile_sb3.smdp_dqn.smdp_dqn import SMDPDQN

__all__ = [
    "SMDPDQN",
    "CnnPolicy",
    "DQNSkillLearner",
    "MaskableDQNPolicy",
    "MlpPolicy",
    "MultiInputPolicy",
    "NetworkOption",
    "QNetworkInterrupt",
    "SMDPDictReplayBuffer",
    "SMDPDictReplayBufferSamples",
    "SMDPReplayBuffer",
    "SMDPReplayBufferSamples",
]
