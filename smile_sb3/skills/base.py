"""What every skill learner shares: the protocol, its settings and the one acquisition env.

One skill acquisition, top to bottom: the SMILe loop hands a :class:`SkillLearner` a
:class:`SkillTask` (the env, the option set ``O^{k-1}``, the state indexer, the subgoal and the
:class:`AcquisitionSettings`) and a seed; the learner trains on :func:`make_acquisition_env`
(the same env for every learner)::

    ReportMask(TimeLimit(SubgoalRewardWrapper(StartWalk(VisitCounter(OptionsWrapper(env, O))))))

- :class:`~smile_sb3.OptionsWrapper`: primitives and the earlier options as one action space;
- :class:`VisitCounter`: counts the decision states visited (the initiation set rule reads it);
- :class:`StartWalk`: after each reset, a random walk of up to ``start_walk`` primitive steps,
  so that the option is learned from many start states; the walk treats the subgoal like the
  end of an episode (it resets there and walks on), so no episode starts at the subgoal;
- :class:`~smile_sb3.SubgoalRewardWrapper`: the intrinsic reward, the episode ends at the
  subgoal, the env's own reward is ignored;
- ``TimeLimit``: at most ``episode_steps`` decisions per episode;
- :class:`ReportMask`: ``info["action_mask"]`` after every step (SMDPDQN reads it).

The learner returns an :class:`AcquiredSkill`: the option, the visit counts and step counts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from smile_sb3._validation import check_gamma, check_int, check_rate
from smile_sb3.options import Option, OptionSet
from smile_sb3.spaces import StateIndexer
from smile_sb3.wrappers.options_wrapper import OptionsWrapper
from smile_sb3.wrappers.subgoal_reward import SubgoalRewardWrapper

if TYPE_CHECKING:  # the engine (numba) is imported where it runs, not with smile_sb3
    from smile_sb3.engine.development import EngineEnv

__all__ = [
    "AcquiredSkill",
    "AcquisitionEnv",
    "AcquisitionSettings",
    "ReportMask",
    "SkillLearner",
    "SkillTask",
    "StartWalk",
    "VisitCounter",
    "make_acquisition_env",
]

OPTION_TERMINATIONS = ("subgoal", "learned")
_WALK_STREAM = 1
"""The start walk draws from its own stream of the acquisition seed (not the learner's)."""


@dataclass(frozen=True)
class AcquisitionSettings:
    """The settings of one skill acquisition phase (``SMILe`` passes its own to the learner).

    Every learner reads ``episode_steps``, ``start_walk``, ``gamma``, ``intrinsic_reward`` and
    ``max_option_steps`` (they shape the acquisition env). The tabular learner also reads
    ``episodes``, ``learning_rate``, ``exploration_rate`` and ``option_termination``; the DQN
    learner has its own budget and optimiser settings instead.

    Args:
        episodes: episodes of the acquisition phase.
        episode_steps: decisions per acquisition episode (at most).
        start_walk: maximal length of the random walk (primitive steps) after each reset.
        learning_rate: alpha of Eq. 3, in ``(0, 1]``.
        exploration_rate: epsilon, in ``[0, 1]``.
        gamma: gamma of Eq. 3 and of the options' reward sums, in ``[0, 1)``.
        intrinsic_reward: reward paid at the subgoal (``> 0``).
        max_option_steps: cap on one option execution (``None``: no cap).
        option_termination: ``"subgoal"`` or ``"learned"`` (see :class:`~smile_sb3.SMILe`).

    Raises:
        TypeError, ValueError: for a value out of its range (the message names it).

    Example:
        >>> AcquisitionSettings(episodes=20).episode_steps
        200
        >>> AcquisitionSettings(gamma=1.0)
        Traceback (most recent call last):
        ...
        ValueError: gamma must lie in [0, 1), got 1.0
    """

    episodes: int = 200
    episode_steps: int = 200
    start_walk: int = 50
    learning_rate: float = 0.6
    exploration_rate: float = 0.2
    gamma: float = 0.95
    intrinsic_reward: float = 1.0
    max_option_steps: int | None = 1000
    option_termination: str = "subgoal"

    def __post_init__(self) -> None:
        check_int(self.episodes, "episodes", 1)
        check_int(self.episode_steps, "episode_steps", 1)
        check_int(self.start_walk, "start_walk", 0)
        check_int(self.max_option_steps, "max_option_steps", 1, allow_none=True)
        check_rate(self.learning_rate, "learning_rate", lo_open=True)
        check_rate(self.exploration_rate, "exploration_rate", lo_open=False)
        check_gamma(self.gamma)
        r = self.intrinsic_reward
        if isinstance(r, bool) or not isinstance(r, (int, float, np.number)) or not r > 0:
            raise ValueError(f"intrinsic_reward must be a number > 0, got {r!r}")
        if self.option_termination not in OPTION_TERMINATIONS:
            raise ValueError(
                f"option_termination must be 'subgoal' or 'learned', got "
                f"{self.option_termination!r}"
            )


@dataclass(frozen=True)
class SkillTask:
    """The skill to learn: an option over ``options`` that reaches ``subgoal`` in ``env``.

    Args:
        env: the primitive env (with its ``TimeLimit``).
        options: the options the new one may call (``O^{k-1}``; its policy chooses among
            ``options.n_actions`` actions).
        indexer: the state indexer every development phase shares (one growing table for
            integer-Box spaces).
        subgoal: the subgoal state id.
        settings: the acquisition settings.
        engine: where ``env`` describes itself, the compiled engine's view of it
            (:class:`smile_sb3.engine.EngineEnv`): a learner that can (the tabular one) learns
            there instead of on the acquisition env; ``None``: the Python path.

    Raises:
        TypeError: for an argument of the wrong type (the message names it).

    Example:
        >>> import smile_sb3
        >>> task = SkillTask.for_env(gym.make("smile_sb3/FourRoom-v0"), subgoal=40)
        >>> task.options.n_actions, task.indexer.n_states, task.settings.episodes
        (4, 104, 200)
    """

    env: gym.Env[Any, Any]
    options: OptionSet
    indexer: StateIndexer
    subgoal: int
    settings: AcquisitionSettings = field(default_factory=AcquisitionSettings)
    engine: EngineEnv | None = None

    def __post_init__(self) -> None:
        for name, value, cls in (
            ("env", self.env, gym.Env),
            ("options", self.options, OptionSet),
            ("indexer", self.indexer, StateIndexer),
            ("settings", self.settings, AcquisitionSettings),
        ):
            if not isinstance(value, cls):
                raise TypeError(f"{name} must be a {cls.__name__}, got {type(value).__name__}")
        sub = self.subgoal
        if isinstance(sub, bool) or not isinstance(sub, (int, np.integer)) or sub < 0:
            raise TypeError(f"subgoal must be a state id (an int >= 0), got {sub!r}")
        if self.engine is not None:
            from smile_sb3.engine.development import EngineEnv

            if not isinstance(self.engine, EngineEnv):
                raise TypeError(
                    f"engine must be a smile_sb3.engine.EngineEnv or None, got "
                    f"{type(self.engine).__name__}"
                )

    @classmethod
    def for_env(
        cls,
        env: gym.Env[Any, Any],
        subgoal: int,
        settings: AcquisitionSettings | None = None,
        options: OptionSet | None = None,
    ) -> SkillTask:
        """A task on ``env`` with a new indexer and, by default, no options yet."""
        return cls(
            env,
            options if options is not None else OptionSet.for_env(env),
            StateIndexer(env.observation_space),
            subgoal,
            settings if settings is not None else AcquisitionSettings(),
        )


@dataclass
class AcquiredSkill:
    """What a skill learner returns: the option, the visit counts and the step counts.

    Example:
        >>> skill = AcquiredSkill(Option([1, 0], subgoal=1, n_actions=2), np.array([3, 0]))
        >>> skill.option.subgoal, skill.visit_counts.tolist(), skill.steps
        (1, [3, 0], {})
    """

    option: Option
    """The new option (its initiation set is set by the loop from ``visit_counts``)."""
    visit_counts: np.ndarray
    """Decisions taken from each state during the acquisition, int64 ``(n,)``."""
    steps: dict[str, int] = field(default_factory=dict)
    """``primitive`` (walks included), ``decisions``, ``episodes``, ``reached`` (episodes that
    reached the subgoal; learners that do not count it leave it out)."""
    engine: str = "python"
    """Where the skill was learned: ``"python"`` (the acquisition env) or ``"compiled"``."""


@runtime_checkable
class SkillLearner(Protocol):
    """Learns the option to a subgoal during the skill acquisition phase.

    Implementations: :class:`~smile_sb3.skills.TabularSkillLearner` (the default) and
    :class:`~smile_sb3.skills.DQNSkillLearner`. A learner that can build
    ``option_termination="learned"`` options says so with a class attribute
    ``option_terminations = ("subgoal", "learned")`` (default: ``("subgoal",)``); one that
    learns on the compiled engine when ``task.engine`` is set, with ``engine_acquisition =
    True`` (default ``False``: SMILe then gives it the Python acquisition env).

    Example:
        >>> from smile_sb3.skills import TabularSkillLearner
        >>> isinstance(TabularSkillLearner(), SkillLearner)
        True
    """

    def acquire(self, task: SkillTask, seed: int) -> AcquiredSkill:
        """Learn the option of ``task`` (its visit counts and step counts too) from ``seed``."""
        ...


class VisitCounter(gym.Wrapper[Any, Any, Any, Any]):
    """Counts the decision states visited into ``counts`` (for the initiation set rule).

    The state after a reset and after every step that does not end the episode is counted.

    Example:
        >>> counts = np.zeros(16, dtype=np.int64)
        >>> env = gym.make("FrozenLake-v1")
        >>> env = VisitCounter(env, StateIndexer(env.observation_space), counts)
        >>> _ = env.reset(seed=0)
        >>> int(counts[0])
        1
    """

    def __init__(self, env: gym.Env[Any, Any], indexer: StateIndexer, counts: np.ndarray) -> None:
        super().__init__(env)
        self._index = indexer.index
        self.counts = counts

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.counts[self._index(obs)] += 1
        return obs, info

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, r, term, trunc, info = self.env.step(action)
        if not (term or trunc):
            self.counts[self._index(obs)] += 1
        return obs, r, term, trunc, info


class StartWalk(gym.Wrapper[Any, Any, Any, Any]):
    """After each reset, a random walk of ``U{0, ..., max_steps}`` primitive steps.

    A walk step that ends the episode or reaches ``subgoal`` resets the env and the walk goes
    on from there, so an episode never starts at the subgoal (unless a reset puts it there).
    ``primitive_steps`` counts the steps walked.

    Args:
        env: the env (usually a :class:`VisitCounter` over an ``OptionsWrapper``).
        n_primitive: number of primitive actions (the walk draws among them).
        max_steps: maximal walk length (0: no walk).
        seed: seed of the walk's generator.
        indexer: state indexer of ``env``'s observations (to see the subgoal).
        subgoal: the subgoal state id, or ``None``.

    Example:
        >>> env = gym.make("FrozenLake-v1", is_slippery=False)
        >>> walk = StartWalk(env, 4, max_steps=5, seed=0,
        ...                  indexer=StateIndexer(env.observation_space), subgoal=1)
        >>> obs, _ = walk.reset(seed=0)
        >>> obs != 1 and walk.primitive_steps <= 5
        True
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        n_primitive: int,
        max_steps: int,
        seed: int,
        indexer: StateIndexer,
        subgoal: int | None = None,
    ) -> None:
        super().__init__(env)
        self.n_primitive = int(n_primitive)
        check_int(max_steps, "max_steps", 0)
        self.max_steps = int(max_steps)
        self.rng = np.random.default_rng([int(seed), _WALK_STREAM])
        self._index = indexer.index
        self.subgoal = subgoal
        self.primitive_steps = 0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        if self.max_steps <= 0:
            return obs, info
        for _ in range(int(self.rng.integers(0, self.max_steps + 1))):
            obs, _, term, trunc, info = self.env.step(int(self.rng.integers(self.n_primitive)))
            self.primitive_steps += 1
            if term or trunc or self._index(obs) == self.subgoal:
                obs, info = self.env.reset()
        return obs, info


class ReportMask(gym.Wrapper[Any, Any, Any, Any]):
    """Put the reached state's mask in ``info["action_mask"]`` when the wrapper did not.

    (``OptionsWrapper`` reports it only when there are options; SMDPDQN needs it to mask the
    bootstrap of truncated episodes.)

    Example:
        >>> env = ReportMask(gym.make("FrozenLake-v1"), lambda: np.ones(4, dtype=bool))
        >>> _ = env.reset(seed=0)
        >>> env.step(0)[-1]["action_mask"].tolist()
        [True, True, True, True]
    """

    def __init__(self, env: gym.Env[Any, Any], masks: Callable[[], np.ndarray]) -> None:
        super().__init__(env)
        self._masks = masks

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, r, term, trunc, info = self.env.step(action)
        if "action_mask" not in info:
            info["action_mask"] = self._masks()
        return obs, r, term, trunc, info


@dataclass
class AcquisitionEnv:
    """The acquisition env of one skill and the layers a learner reads after training."""

    env: gym.Env[Any, Any]
    """What the learner trains on (the outermost layer)."""
    options_wrapper: OptionsWrapper
    """The ``OptionsWrapper`` at the bottom (masks, ``n_primitive``)."""
    walk: StartWalk
    """The start walk (``walk.primitive_steps``)."""
    visit_counts: np.ndarray
    """Decision visits per state, filled while the learner trains."""


def make_acquisition_env(task: SkillTask, seed: int) -> AcquisitionEnv:
    """Build the acquisition env of ``task`` (see the module docstring).

    ``visit_counts`` has room for every state the indexer can know (its bound for a growing
    integer-Box table) and for the subgoal.

    Example:
        >>> import smile_sb3
        >>> task = SkillTask.for_env(gym.make("smile_sb3/FourRoom-v0"), subgoal=40,
        ...                          settings=AcquisitionSettings(episode_steps=5))
        >>> acq = make_acquisition_env(task, seed=0)
        >>> _ = acq.env.reset(seed=0)
        >>> for _ in range(5):
        ...     *_, term, trunc, info = acq.env.step(0)
        >>> trunc or term, "reward_intrinsic" in info
        (True, True)
    """
    env, indexer, subgoal, settings = task.env, task.indexer, task.subgoal, task.settings
    base = OptionsWrapper(
        env,
        task.options,
        gamma=settings.gamma,
        max_option_steps=settings.max_option_steps,
        indexer=indexer,  # one table for every phase (a growing Box table)
    )
    size = indexer.max_states if indexer.growing else indexer.n_states
    counts = np.zeros(max(size, subgoal + 1), dtype=np.int64)
    counted = VisitCounter(base, indexer, counts)
    walk = StartWalk(counted, base.n_primitive, settings.start_walk, seed, indexer, subgoal)
    rewarded = SubgoalRewardWrapper(
        walk, subgoal=subgoal, intrinsic_reward=settings.intrinsic_reward, extrinsic_weight=0.0
    )
    limited = TimeLimit(rewarded, max_episode_steps=settings.episode_steps)
    return AcquisitionEnv(ReportMask(limited, base.action_masks), base, walk, counts)
