"""SMDP PPO: sb3-contrib's MaskablePPO over primitives and options, with ``gamma**k`` GAE.

The policies are sb3-contrib's maskable actor-critic policies (``"MlpPolicy"``,
``"CnnPolicy"``, ``"MultiInputPolicy"``), re-exported here.
"""

from sb3_contrib.ppo_mask.policies import CnnPolicy, MlpPolicy, MultiInputPolicy

from smile_sb3.smdp_ppo.buffers import (
    GAE_LAMBDA_PER,
    SMDPDictRolloutBuffer,
    SMDPRolloutBuffer,
)
from smile_sb3.smdp_ppo.smdp_ppo import SMDPPPO

__all__ = [
    "GAE_LAMBDA_PER",
    "SMDPPPO",
    "CnnPolicy",
    "MlpPolicy",
    "MultiInputPolicy",
    "SMDPDictRolloutBuffer",
    "SMDPRolloutBuffer",
]
