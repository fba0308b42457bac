"""Skills learned by tabular SMDP Q-learning (Eq. 3): :class:`TabularSkillLearner`."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from smile_sb3.options import Option
from smile_sb3.skills.base import (
    OPTION_TERMINATIONS,
    AcquiredSkill,
    SkillTask,
    make_acquisition_env,
)
from smile_sb3.tabular import PAPER_LITERAL, TIE_BREAKS, OptionQLearning

__all__ = ["TabularSkillLearner", "option_from_q"]


class TabularSkillLearner:
    """Skill acquisition with :class:`~smile_sb3.OptionQLearning` (Eq. 3) over ``O^{k-1}``.

    ``task.settings.episodes`` episodes on the acquisition env
    (:func:`~smile_sb3.skills.make_acquisition_env`): each starts from a reset and a random
    walk of up to ``settings.start_walk`` primitive steps (so that the option is learned from
    many start states) and lasts at most ``settings.episode_steps`` decisions. The option's
    policy is greedy in ``Q`` over the actions available in each state; with
    ``settings.option_termination == "learned"`` it also stops where no subgoal value reached.

    Where ``task.engine`` is set (``SMILe`` sets it where the env describes itself), the same
    learner runs on the compiled engine (:func:`smile_sb3.engine.development.acquire_q`): the
    same acquisition in distribution (exactly the same where nothing is random), and the
    option is made from its Q table by the same code.

    Args:
        interrupt: the learner's ``interrupt`` flag (``OptionQLearning``'s; default off: skill
            acquisition keeps the paper's learner, and the development random streams).
        intra_option: the learner's ``intra_option`` flag (default off).
        tie_break: the learner's greedy tie-break rule (default ``"random"``; ``"first"`` makes
            a run with ``exploration_rate=0`` on a deterministic world reproducible on both
            paths).

    Example:
        >>> import gymnasium as gym, smile_sb3
        >>> from smile_sb3.skills import AcquisitionSettings, SkillTask
        >>> task = SkillTask.for_env(gym.make("smile_sb3/FourRoom-v0"), subgoal=40,
        ...                          settings=AcquisitionSettings(episodes=10))
        >>> skill = TabularSkillLearner().acquire(task, seed=0)
        >>> skill.option.subgoal, skill.option.n_actions, skill.steps["episodes"]
        (40, 4, 10)
    """

    option_terminations: ClassVar[tuple[str, ...]] = OPTION_TERMINATIONS
    """Both ``"subgoal"`` and ``"learned"`` (it reads the learned Q table)."""
    engine_acquisition: ClassVar[bool] = True
    """It learns on the compiled engine when ``task.engine`` is set."""

    def __init__(
        self,
        interrupt: bool = PAPER_LITERAL["interrupt"],
        intra_option: bool = PAPER_LITERAL["intra_option"],
        tie_break: str = PAPER_LITERAL["tie_break"],
    ) -> None:
        for name, flag in (("interrupt", interrupt), ("intra_option", intra_option)):
            if not isinstance(flag, (bool, np.bool_)):
                raise TypeError(f"{name} must be True or False, got {flag!r}")
        if tie_break not in TIE_BREAKS:
            raise ValueError(f"tie_break must be one of {list(TIE_BREAKS)}, got {tie_break!r}")
        self.interrupt = bool(interrupt)
        self.intra_option = bool(intra_option)
        self.tie_break = tie_break

    @property
    def is_paper_learner(self) -> bool:
        """Whether the flags are the defaults (the paper's learner; checkpoints say "tabular")."""
        return (self.interrupt, self.intra_option, self.tie_break) == tuple(
            PAPER_LITERAL[k] for k in ("interrupt", "intra_option", "tie_break")
        )

    def __repr__(self) -> str:
        return (
            f"TabularSkillLearner(interrupt={self.interrupt}, intra_option={self.intra_option}, "
            f"tie_break={self.tie_break!r})"
        )

    def acquire(self, task: SkillTask, seed: int) -> AcquiredSkill:
        """Learn the option of ``task`` (see :class:`~smile_sb3.skills.SkillLearner`)."""
        settings = task.settings
        if task.engine is not None:
            return self._acquire_compiled(task, seed)
        acq = make_acquisition_env(task, seed)
        model = OptionQLearning(
            acq.env,
            learning_rate=settings.learning_rate,
            exploration_rate=settings.exploration_rate,
            gamma=settings.gamma,
            seed=seed,
            interrupt=self.interrupt,
            intra_option=self.intra_option,
            tie_break=self.tie_break,
        )
        # every episode ends (subgoal or TimeLimit) within episode_steps decisions
        model.learn(
            settings.episodes * settings.episode_steps,
            max_episodes=settings.episodes,
            log_interval=0,
        )
        masks = acq.options_wrapper.availability(model.q_shape[0])
        return AcquiredSkill(
            option_from_q(task, model.q_table, masks, model.initial_q),
            acq.visit_counts,
            {
                "primitive": model.num_primitive_steps + acq.walk.primitive_steps,
                "decisions": model.num_timesteps,
                "episodes": model.num_episodes,
                "reached": sum(1 for r in model.episode_returns if r > 0),
            },
        )

    def _acquire_compiled(self, task: SkillTask, seed: int) -> AcquiredSkill:
        from smile_sb3.engine.development import acquire_q
        from smile_sb3.engine.options import OptionArrays

        eng = task.engine
        assert eng is not None
        settings = task.settings
        arrays = OptionArrays(
            task.options, eng.world.n_observations, eng.world.n_actions, task.indexer.observation
        )
        res = acquire_q(
            eng,
            arrays,
            task.subgoal,
            seed=seed,
            episodes=settings.episodes,
            episode_steps=settings.episode_steps,
            start_walk=settings.start_walk,
            learning_rate=settings.learning_rate,
            exploration_rate=settings.exploration_rate,
            gamma=settings.gamma,
            intrinsic_reward=settings.intrinsic_reward,
            max_option_steps=settings.max_option_steps,
            interrupt=self.interrupt,
            intra_option=self.intra_option,
            tie_break=self.tie_break,
        )
        option = option_from_q(task, res.q_table, arrays.availability, 0.0)
        return AcquiredSkill(option, res.visit_counts, res.steps, engine="compiled")


def option_from_q(task: SkillTask, q: np.ndarray, masks: np.ndarray, initial_q: float) -> Option:
    """The option a skill acquisition learned: greedy in ``q`` over the available actions
    (the lowest action id among ties; the lowest available action where ``q`` is flat), and with
    ``option_termination="learned"`` also ``beta = 1`` where no subgoal value reached
    (``max_{available} q <= initial_q``).

    Args:
        task: the skill's task (subgoal, option set, settings).
        q: ``Q`` of shape ``(n_states, n_actions)`` (rows never visited hold ``initial_q``).
        masks: the availability of each action, shape ``(n_states, n_actions)``.
        initial_q: the learner's initial value.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3.skills import SkillTask, AcquisitionSettings
        >>> task = SkillTask.for_env(gym.make("FrozenLake-v1"), subgoal=1,
        ...                          settings=AcquisitionSettings(option_termination="learned"))
        >>> q = np.zeros((16, 4)); q[0, 2] = 0.5
        >>> o = option_from_q(task, q, np.ones((16, 4), bool), 0.0)
        >>> int(o.policy[0]), bool(o.termination[0]), bool(o.termination[5])
        (2, False, True)
    """
    masked = np.where(masks, q, -np.inf)
    policy = np.argmax(masked, axis=1).astype(np.int64)
    termination = None
    if task.settings.option_termination == "learned":  # where no subgoal value reached s
        termination = ~(masked.max(axis=1) > initial_q)
    return Option(policy, task.subgoal, n_actions=task.options.n_actions, termination=termination)
