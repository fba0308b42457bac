"""Gymnasium wrappers: options as macro-actions, the intrinsic subgoal reward, one-hot states."""

from smile_sb3.wrappers.one_hot import OneHotObservation
from smile_sb3.wrappers.options_wrapper import OptionsWrapper, UnavailableOptionError
from smile_sb3.wrappers.subgoal_reward import SubgoalRewardWrapper

__all__ = ["OneHotObservation", "OptionsWrapper", "SubgoalRewardWrapper", "UnavailableOptionError"]
