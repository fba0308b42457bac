"""One-hot observations for tabular envs, so that SB3's ``MlpPolicy`` takes any of them."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from smile_sb3.spaces import StateIndexer

__all__ = ["OneHotObservation"]


class OneHotObservation(
    gym.ObservationWrapper[np.ndarray, Any, Any], gym.utils.RecordConstructorArgs
):
    """Observation -> one-hot vector of its state id (:class:`~smile_sb3.StateIndexer`).

    SB3 one-hot encodes ``Discrete`` and ``MultiDiscrete`` observations itself, but refuses
    ``Tuple`` observations (e.g. ``Blackjack-v1``) and takes ``Dict`` ones only with
    ``MultiInputPolicy``. This wrapper turns every observation SMILe can index with a fixed
    table (``Discrete``, ``MultiDiscrete``, ``Tuple`` / ``Dict`` of ``Discrete``) into a
    ``Box(0, 1, (n_states,), float32)`` with a single 1 at the state id, which any SB3 algorithm
    trains on with ``MlpPolicy``. Put it outside :class:`~smile_sb3.OptionsWrapper` (the options
    act on the original observations): ``OneHotObservation(OptionsWrapper(env, options))``;
    ``action_masks()`` and the ``info`` keys pass through.

    Args:
        env: an env with such an observation space.
        indexer: the state indexer to use (default: ``StateIndexer(env.observation_space)``).

    Raises:
        TypeError: the observation space has no fixed-size state table (a continuous ``Box``,
            or an integer ``Box`` whose table grows as states are seen).

    Example:
        >>> import gymnasium as gym
        >>> env = OneHotObservation(gym.make("Blackjack-v1"))
        >>> env.observation_space
        Box(0.0, 1.0, (704,), float32)
        >>> obs, _ = env.reset(seed=0)
        >>> float(obs.sum()), obs.dtype
        (1.0, dtype('float32'))
    """

    def __init__(self, env: gym.Env[Any, Any], indexer: StateIndexer | None = None) -> None:
        if indexer is not None and not isinstance(indexer, StateIndexer):
            raise TypeError(f"indexer must be a StateIndexer or None, got {type(indexer).__name__}")
        ix = indexer if indexer is not None else StateIndexer(env.observation_space)
        if ix.growing:
            raise TypeError(
                f"OneHotObservation needs a fixed-size state table; the observation space "
                f"{env.observation_space} (an integer Box) has a growing one: SB3 takes such a "
                "Box as it is, no wrapper needed"
            )
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        self.indexer = ix
        self.n_states = int(ix.n_states)
        self.observation_space = spaces.Box(0.0, 1.0, (self.n_states,), np.float32)

    def observation(self, observation: Any) -> np.ndarray:
        """The one-hot vector of ``observation``'s state id."""
        out = np.zeros(self.n_states, dtype=np.float32)
        out[self.indexer.index(observation)] = 1.0
        return out
