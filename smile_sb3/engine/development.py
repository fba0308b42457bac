"""SMILe's development phases on the compiled engine: babbling and skill acquisition.

The Python path (``SMILe.babble`` on an :class:`~smile_sb3.OptionsWrapper`, ``SMILe.acquire``
with :class:`~smile_sb3.skills.TabularSkillLearner` on
:func:`~smile_sb3.skills.make_acquisition_env`) is the reference; these functions run the same
phases on a :class:`TabularWorld` with the engine's kernel
(:func:`smile_sb3.engine.kernels.run_episodes`):

- :func:`babble`: episodes of uniformly random available actions of ``O^k`` (options executed
  as the wrapper executes them), every decision counted into a
  :class:`~smile_sb3.model.TransitionModel`, and the events the world reports on every
  primitive step, inside options too (``info["option_events"]`` of the wrapper's step);
- :func:`acquire_q`: SMDP Q-learning over ``O^{k-1}`` with the subgoal reward of
  :class:`~smile_sb3.SubgoalRewardWrapper` (``intrinsic * gamma^(k-1)`` on arrival, which ends
  the episode; options interrupted there), the start walk of
  :class:`~smile_sb3.skills.StartWalk`, the decision visits of
  :class:`~smile_sb3.skills.VisitCounter` and the learner's flags; the option is then made from
  the Q table by the same code as on the Python path (:mod:`smile_sb3.skills.tabular`).

:class:`EngineEnv` says how the engine sees a Gymnasium env: its world and the step cap of its
time limits (``TimeLimit`` wrappers, and the world's own ``step_cap``), or why it cannot.

The engine's random numbers are its own (SplitMix64 seeded by the phase's seed), so a phase
gives the Python path's results exactly only where nothing is random (a deterministic world,
no exploration, no start walk, ``tie_break="first"``; babbling is random by definition), and
the same distribution of results otherwise.

Example:
    >>> import gymnasium as gym, smile_sb3
    >>> eng = EngineEnv.of(gym.make("smile_sb3/FourRoom-v0"))
    >>> eng.step_cap, eng.world.n_states
    (1000, 104)
    >>> b = babble(eng, OptionArrays(None, 104, 4), seed=0, episodes=2, episode_steps=300)
    >>> b.decisions, b.primitive_steps, b.model.n_updates
    (600, 600, 600)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from smile_sb3._validation import check_int
from smile_sb3.engine import kernels
from smile_sb3.engine.learner import run_kernel
from smile_sb3.engine.options import OptionArrays
from smile_sb3.engine.world import TabularWorld, WorldDescriptionError, describe
from smile_sb3.model import TransitionModel
from smile_sb3.spaces import StateIndexer

__all__ = [
    "SAFE_WRAPPERS",
    "TIME_LIMITS",
    "Acquisition",
    "Babbling",
    "EngineEnv",
    "acquire_q",
    "babble",
]

TIME_LIMITS = (
    "gymnasium.wrappers.common.TimeLimit",
    "rl_zoo3.gym_patches.PatchedTimeLimit",  # what gym.make makes once rl_zoo3 is imported
)
"""``TimeLimit`` wrappers: truncation after ``max_episode_steps`` primitive steps."""

SAFE_WRAPPERS = (
    *TIME_LIMITS,
    "gymnasium.wrappers.common.OrderEnforcing",
    "gymnasium.wrappers.common.PassiveEnvChecker",
    "gymnasium.wrappers.common.RecordEpisodeStatistics",
    "stable_baselines3.common.monitor.Monitor",
)
"""Wrappers that may sit between the env SMILe gets and the layer its world describes: they
change nothing the learner sees (``TimeLimit``'s limit is read as the step cap)."""


def _qualname(obj: Any) -> str:
    cls = type(obj)
    return f"{cls.__module__}.{cls.__qualname__}"


@dataclass
class EngineEnv:
    """How the compiled engine runs a Gymnasium env: its world and the step cap.

    Attributes:
        world: the :class:`TabularWorld` (from :meth:`TabularWorld.from_env`, or given).
        step_cap: primitive steps per episode before truncation: the smallest
            ``max_episode_steps`` of the ``TimeLimit`` wrappers around the env and the world's
            own ``step_cap`` (``None``: no limit).
        layer: the name of the layer the world describes (the unwrapped env, the wrapper that
            offered the state hook, or ``"given"``).
    """

    world: TabularWorld
    step_cap: int | None
    layer: str = ""

    @classmethod
    def of(
        cls,
        env: gym.Env[Any, Any],
        world: TabularWorld | None = None,
        max_states: int = 100_000,
    ) -> EngineEnv:
        """The engine's view of ``env`` (with ``world`` given: that world, trusted).

        Raises:
            WorldDescriptionError: the env cannot describe itself (see
                :meth:`TabularWorld.from_env`), a wrapper the engine does not know sits
                between ``env`` and the layer its world describes, or the world does not fit
                the env's spaces; the message says what to do.
        """
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
        ix = StateIndexer(env.observation_space)
        if ix.growing:
            raise WorldDescriptionError(
                f"the engine needs a fixed state space; {env.observation_space} (an integer Box) "
                "gets its state ids in the order observations are seen"
            )
        if world is None:
            world, layer = describe(env, max_states)
            outer: Any = env
            while outer is not layer and isinstance(outer, gym.Wrapper):
                if _qualname(outer) not in SAFE_WRAPPERS:
                    raise WorldDescriptionError(
                        f"the wrapper {type(outer).__name__} sits between the env and the world "
                        f"its {type(layer).__name__} describes; the engine does not know what it "
                        "changes: describe the wrapped env yourself (SMILe(world=...), e.g. "
                        "smile_sb3.engine.tabulate(env) if it is deterministic) or use the Python "
                        "path (engine='python')"
                    )
                outer = outer.env
            name = type(layer).__name__
        elif not isinstance(world, TabularWorld):
            raise TypeError(f"world must be a TabularWorld or None, got {type(world).__name__}")
        else:
            name = "given"
        if world.n_actions != int(env.action_space.n):  # type: ignore[attr-defined]
            raise WorldDescriptionError(
                f"the world has {world.n_actions} actions, the env's action space is "
                f"{env.action_space}"
            )
        if world.n_observations != ix.n_states:
            raise WorldDescriptionError(
                f"the world has {world.n_observations} observation ids, the env's observation "
                f"space {env.observation_space} has {ix.n_states} states"
            )
        caps = [world.step_cap] if world.step_cap else []
        layer_: Any = env
        while True:
            limit = getattr(layer_, "_max_episode_steps", None)
            if _qualname(layer_) in TIME_LIMITS and limit:
                caps.append(int(limit))
            if not isinstance(layer_, gym.Wrapper):
                break
            layer_ = layer_.env
        return cls(world, min(caps) if caps else None, name)


@dataclass
class Babbling:
    """What one babbling phase on the engine gives (the fields SMILe's records read)."""

    model: TransitionModel
    """The decision-level transition model (counts ``s -> s'`` and ``(s, a) -> s'``)."""
    primitive_steps: int
    decisions: int
    episodes: int
    events: dict[str, int]
    """Counts of the world's event names over every primitive step of the phase, inside
    options too (only those seen, sorted by name)."""
    log: np.ndarray
    """Every decision in order, ``(decisions, 4)``: state id, action, next state id, and the
    world transition of its last primitive step."""
    episode_decisions: np.ndarray
    """Decisions of each episode."""
    episode_lengths: np.ndarray
    """Primitive steps of each episode."""


@dataclass
class Acquisition:
    """What one skill acquisition on the engine gives, before the option is made."""

    q_table: np.ndarray
    """``Q`` over the world's observation ids and the actions of ``O^{k-1}``."""
    visit_counts: np.ndarray
    """Decision visits per observation id (walk steps and resets included)."""
    steps: dict[str, int]
    """``primitive`` (walks included), ``decisions``, ``episodes``, ``reached``."""


def _check_fit(eng: EngineEnv, arrays: OptionArrays) -> None:
    w = eng.world
    if arrays.n_primitive != w.n_actions or arrays.n_states != w.n_observations:
        raise ValueError(
            f"options for {arrays.n_primitive} primitives over {arrays.n_states} states do not "
            f"fit a world with {w.n_actions} actions and {w.n_observations} observation ids"
        )


def _cap(max_option_steps: int | None) -> int:
    return check_int(max_option_steps, "max_option_steps", 1, allow_none=True) or 0


def babble(
    eng: EngineEnv,
    options: OptionArrays,
    *,
    seed: int,
    episodes: int,
    episode_steps: int,
    max_option_steps: int | None = 1000,
    gamma: float = 0.95,
) -> Babbling:
    """One babbling phase: ``episodes`` episodes of at most ``episode_steps`` decisions, each
    a uniformly random action available in the current state (``SMILe.babble``).

    ``gamma`` only discounts rewards inside options (which babbling does not read).
    """
    _check_fit(eng, options)
    w = eng.world
    log = np.zeros((int(episodes) * int(episode_steps), 4), dtype=np.int64)
    taken = np.zeros(w.event_counts.shape[1] if w.event_names else 0, dtype=np.int64)
    lengths, decisions, _, totals = run_kernel(
        w,
        options,
        np.zeros((w.n_observations, options.n_actions)),
        kernels.seed_state(seed),
        int(episodes),
        alpha=1.0,
        eps=1.0,  # every decision uniform over the available actions
        gamma=gamma,
        max_opt=_cap(max_option_steps),
        step_cap=eng.step_cap or 0,
        interrupt_at=np.zeros(w.n_observations, dtype=bool),
        interrupt=False,
        intra=False,
        tie="first",
        learn=False,
        decision_cap=int(episode_steps),
        log=log,
        taken=taken,
    )
    log = log[: int(totals[2])]
    model = TransitionModel.from_decisions(w.n_observations, log[:, 0], log[:, 1], log[:, 2])
    events: dict[str, int] = {}
    if w.event_names:
        per_name = w.event_counts @ taken  # every primitive step's transition
        events = {name: int(c) for name, c in zip(w.event_names, per_name.tolist()) if c}
    return Babbling(
        model=model,
        primitive_steps=int(lengths.sum()),
        decisions=int(decisions.sum()),
        episodes=int(episodes),
        events=dict(sorted(events.items())),
        log=log,
        episode_decisions=decisions,
        episode_lengths=lengths,
    )


def acquire_q(
    eng: EngineEnv,
    options: OptionArrays,
    subgoal: int,
    *,
    seed: int,
    episodes: int,
    episode_steps: int,
    start_walk: int,
    learning_rate: float,
    exploration_rate: float,
    gamma: float,
    intrinsic_reward: float,
    max_option_steps: int | None,
    interrupt: bool = False,
    intra_option: bool = False,
    tie_break: str = "random",
) -> Acquisition:
    """One skill acquisition: ``episodes`` episodes of SMDP Q-learning over ``options`` toward
    ``subgoal`` (an observation id), as :class:`~smile_sb3.skills.TabularSkillLearner` learns
    on :func:`~smile_sb3.skills.make_acquisition_env` (see the module docs)."""
    _check_fit(eng, options)
    w = eng.world
    n = w.n_observations
    interrupt_at = np.zeros(n, dtype=bool)
    if 0 <= subgoal < n:
        interrupt_at[subgoal] = True  # SubgoalRewardWrapper.set_subgoal does so
    q = np.zeros((n, options.n_actions))
    visits = np.zeros(max(n, int(subgoal) + 1), dtype=np.int64)
    lengths, decisions, _, totals = run_kernel(
        w,
        options,
        q,
        kernels.seed_state(seed),
        int(episodes),
        alpha=float(learning_rate),
        eps=float(exploration_rate),
        gamma=float(gamma),
        max_opt=_cap(max_option_steps),
        step_cap=eng.step_cap or 0,
        interrupt_at=interrupt_at,
        interrupt=bool(interrupt),
        intra=bool(intra_option),
        tie=tie_break,
        decision_cap=int(episode_steps),
        subgoal=int(subgoal),
        intrinsic=float(intrinsic_reward),
        walk_max=int(start_walk),
        visits=visits,
    )
    return Acquisition(
        q_table=q,
        visit_counts=visits,
        steps={
            "primitive": int(lengths.sum() + totals[0]),
            "decisions": int(decisions.sum()),
            "episodes": int(episodes),
            "reached": int(totals[1]),
        },
    )
