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
from smile_sb3.tabular import OptionQLearning

__all__ = ["TabularSkillLearner"]


class TabularSkillLearner:
    """Skill acquisition with :class:`~smile_sb3.OptionQLearning` (Eq. 3) over ``O^{k-1}``.

    ``task.settings.episodes`` episodes on the acquisition env
    (:func:`~smile_sb3.skills.make_acquisition_env`): each starts from a reset and a random
    walk of up to ``settings.start_walk`` primitive steps (so that the option is learned from
    many start states) and lasts at most ``settings.episode_steps`` decisions. The option's
    policy is greedy in ``Q`` over the actions available in each state; with
    ``settings.option_termination == "learned"`` it also stops where no subgoal value reached.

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

    def acquire(self, task: SkillTask, seed: int) -> AcquiredSkill:
        """Learn the option of ``task`` (see :class:`~smile_sb3.skills.SkillLearner`)."""
        settings = task.settings
        acq = make_acquisition_env(task, seed)
        model = OptionQLearning(
            acq.env,
            learning_rate=settings.learning_rate,
            exploration_rate=settings.exploration_rate,
            gamma=settings.gamma,
            seed=seed,
            # skill acquisition keeps the paper's learner (and the development random streams)
            interrupt=False,
            intra_option=False,
            tie_break="random",
        )
        # every episode ends (subgoal or TimeLimit) within episode_steps decisions
        model.learn(
            settings.episodes * settings.episode_steps,
            max_episodes=settings.episodes,
            log_interval=0,
        )
        masks = acq.options_wrapper.availability(model.q_table.shape[0])
        policy = model.greedy_policy(masks)
        termination = None
        if settings.option_termination == "learned":
            q = model.q_table
            if masks is not None:
                q = np.where(masks[: q.shape[0]], q, -np.inf)
            termination = ~(q.max(axis=1) > model.initial_q)  # no subgoal value reached s
        option = Option(
            policy, task.subgoal, n_actions=task.options.n_actions, termination=termination
        )
        return AcquiredSkill(
            option,
            acq.visit_counts,
            {
                "primitive": model.num_primitive_steps + acq.walk.primitive_steps,
                "decisions": model.num_timesteps,
                "episodes": model.num_episodes,
                "reached": sum(1 for r in model.episode_returns if r > 0),
            },
        )
