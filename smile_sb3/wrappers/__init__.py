"""Gymnasium wrappers: options as macro-actions, the intrinsic subgoal reward, one-hot states,
and MiniGrid's symbolic state (:class:`MiniGridState`; needs ``pip install "smile-sb3[minigrid]"``,
imported only when one is made)."""

from smile_sb3.wrappers.minigrid import MiniGridState
from smile_sb3.wrappers.one_hot import OneHotObservation
from smile_sb3.wrappers.options_wrapper import OptionsWrapper, UnavailableOptionError
from smile_sb3.wrappers.subgoal_reward import SubgoalRewardWrapper

__all__ = [
    "MiniGridState",
    "OneHotObservation",
    "OptionsWrapper",
    "SubgoalRewardWrapper",
    "UnavailableOptionError",
]
