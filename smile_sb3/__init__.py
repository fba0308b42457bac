"""smile-sb3: SMILe self-motivated skill discovery for Gymnasium and Stable-Baselines3."""

import smile_sb3.envs  # noqa: F401  (registers the environments)
from smile_sb3.interest import global_interest, smile_local_interest
from smile_sb3.model import TransitionModel
from smile_sb3.options import Option, OptionSet, OptionsFileError
from smile_sb3.smile import SMILe
from smile_sb3.spaces import StateIndexer
from smile_sb3.tabular import OptionQLearning
from smile_sb3.wrappers import (
    MiniGridState,
    OptionsWrapper,
    SubgoalRewardWrapper,
    UnavailableOptionError,
)

__version__ = "0.1.0"

__all__ = [
    "MiniGridState",
    "Option",
    "OptionQLearning",
    "OptionSet",
    "OptionsFileError",
    "OptionsWrapper",
    "SMILe",
    "StateIndexer",
    "SubgoalRewardWrapper",
    "TransitionModel",
    "UnavailableOptionError",
    "__version__",
    "global_interest",
    "smile_local_interest",
]
