"""Four-Room, SMILe §4.1: Table 1 (learning steps over random goals), Fig. 3 (subgoal density).

Protocol (paper §4.1; `shared/ENVIRONMENTS.md`, "Table 1 protocol"):

1. *Development.* For each development seed, SMILe develops ``skills`` (4) options on the
   task-free Four-Room (``SMILe(env, seed=...)`` with its defaults). The *Random* baseline draws
   ``skills`` distinct random goal states and learns an option to each with the same
   acquisition procedure and budget: ``SMILe.acquire(subgoal, seed, record)`` of a fresh SMILe
   instance, the options added in sequence, so that a later random option can call the earlier
   ones exactly as SMILe's options can. Random options skip babbling and motivating (they need
   no model), and their initiation sets follow SMILe's rule (the most visited states of their
   own acquisition phase).
2. *Tasks.* ``goals`` goal states are drawn once (uniform over the free cells other than the
   start; shared by all methods and development seeds). For each development seed, goal and
   method -- Q-learning with primitives (``q_learning``), with primitives + the random options
   (``random``), with primitives + the SMILe options (``smile``) -- a fresh
   :class:`~smile_sb3.OptionQLearning` learns from scratch for ``episodes`` (100) episodes
   from the start corner on ``OptionsWrapper(TimeLimit(FourRoomEnv(goal=g), step_cap))``; the
   sum of primitive steps over the episodes is recorded. The learner has
   ``OptionQLearning``'s defaults (interruption, intra-option learning, primitive-first ties);
   ``paper_literal=True`` (``--paper-literal``) gives the paper's SMDP Q-learning with random
   ties and, with ``option_termination="auto"`` (the default), options that stop only at their
   subgoal (otherwise ``"learned"``, SMILe's default);
   ``benchmarks/results/four_room_paper_literal`` and ``benchmarks/results/four_room`` hold the
   two. With
   ``engine="compiled"`` (the default) the same learner runs on the compiled engine
   (:mod:`smile_sb3.engine`, the task's ``TabularWorld`` and the options as arrays), in batches
   of tasks per worker process: the same distribution of results, about 50 times faster;
   ``engine="python"`` runs the reference.
3. *Report.* Mean and max over goals per development seed; the mean over seeds with a 95%
   bootstrap CI across seeds, the paper's numbers beside them, and the ratios to Q-learning;
   Fig. 3 (subgoal density over ``density_runs`` development runs) and learning curves.
   Also the exact diffusion time (Machado et al. 2017) of each option set.

Every task is seeded from ``(seed, development seed, goal index, method)`` by
``np.random.SeedSequence``, so results are identical whatever ``jobs`` is.

Command line::

    smile-sb3 reproduce four-room --goals 1000 --seeds 5 --jobs 2 --out runs/four_room
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from smile_sb3.discovery import SUBGOAL_RULES
from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments._common import (
    add_dataclass_args,
    bootstrap_ci,
    check_jobs,
    dataclass_from_args,
    diffusion_times,
    run_tasks,
    task_learner_kwargs,
    task_seed,
)
from smile_sb3.experiments._engine import ENGINES, check_engine, choose_engine
from smile_sb3.options import OptionSet, atomic_write_bytes
from smile_sb3.smile import SMILe
from smile_sb3.tabular import DEFAULT_MECHANISMS, TIE_BREAKS, OptionQLearning
from smile_sb3.wrappers.options_wrapper import OptionsWrapper

__all__ = [
    "METHODS",
    "PAPER_TABLE1",
    "FourRoomConfig",
    "add_cli",
    "compiled_task",
    "develop_random",
    "develop_smile",
    "draw_goals",
    "format_table",
    "goal_world",
    "learn_goal",
    "learn_goal_compiled",
    "run",
]

METHODS = ("q_learning", "random", "smile")
"""The three learners of Table 1, in the paper's order."""
METHOD_LABELS = {
    "q_learning": "Q-Learning",
    "random": "Random (options to random goals)",
    "smile": "SMILe",
}
PAPER_TABLE1 = {
    "q_learning": (1.293e4, 3.569e4),
    "random": (1.756e4, 6.777e4),
    "smile": (0.957e4, 2.044e4),
}
"""The paper's Table 1: (mean, max) over 1000 goals of the steps over the first 100 episodes."""

# keys of the seed sequences (constants, so that seeds never depend on run order)
_KEY_GOALS = 1
_KEY_DEV_SMILE = 2
_KEY_DEV_RANDOM = 3
_KEY_RANDOM_SUBGOALS = 4
_KEY_TASK = 5
_KEY_BOOT = 6
_KEY_REACQUIRE = 7


@dataclass
class FourRoomConfig:
    """Configuration of the Four-Room Table 1 / Fig. 3 experiment (defaults: see module doc)."""

    goals: int = 1000
    """number of random goal states (the paper: 1000)"""
    seeds: int = 5
    """number of development seeds (SMILe and Random option sets) for the confidence intervals"""
    seed: int = 0
    """base seed: every other seed is derived from it with np.random.SeedSequence"""
    jobs: int = 1
    """worker processes (0: all CPUs); results do not depend on it"""
    out: str = "runs/four_room"
    """output folder (results.json, timing.json, table.md, PNG figures, option files)"""
    episodes: int = 100
    """learning episodes per goal (the paper: 100)"""
    step_cap: int = 1000
    """TimeLimit of one task episode in primitive steps (0: none); 1000 as smile_sb3/FourRoom-v0"""
    learning_rate: float = 0.6
    """alpha of the task learners (the paper's Playworld value)"""
    exploration_rate: float = 0.2
    """epsilon of the task learners (the paper's Playworld value)"""
    interrupt: bool = DEFAULT_MECHANISMS["interrupt"]
    """task learners: interrupt options where another action is worth more (Sutton et al. 5)"""
    intra_option: bool = DEFAULT_MECHANISMS["intra_option"]
    """task learners: learn from the primitive steps inside options (Macro-Q, intra-option)"""
    tie_break: str = DEFAULT_MECHANISMS["tie_break"]
    """task learners: greedy ties 'random', 'primitives' (primitives first) or 'first'"""
    paper_literal: bool = False
    """task learners: the paper's SMDP Q-learning with random ties (overrides the three above);
    with option_termination 'auto' also the paper's option termination (at the subgoal only)"""
    gamma: float = 0.95
    """discount of the task learners and of option rewards (the paper's Playworld value)"""
    goal_set: str = "nonstart"
    """goal distribution: 'nonstart' (uniform over free cells other than the start) or 'all'"""
    skills: int = 4
    """options per set (the paper: 4)"""
    density_runs: int = 0
    """SMILe development runs drawn in Fig. 3 (0: as many as --seeds; the paper's figure and
    benchmarks/results: 100); the first `seeds` of them give the options"""
    map: str = "13x13"
    """Four-Room map: '13x13' (Sutton, Precup & Singh 1999), '10x10' or an ASCII map"""
    failure_prob: float = 0.3
    """probability that an action fails (the paper: 0.3)"""
    dev_episode_steps: int = 1000
    """TimeLimit of the task-free development env (as smile_sb3/FourRoom-v0)"""
    max_option_steps: int = 1000
    """cap on one option execution, in development and tasks (0: none; SMILe's default)"""
    babbling_episodes: int = 50
    """SMILe: episodes per babbling phase (SMILe's default)"""
    acquisition_episodes: int = 200
    """SMILe and Random: episodes of one skill acquisition (SMILe's default)"""
    acquisition_episode_steps: int = 200
    """SMILe and Random: decisions per acquisition episode (SMILe's default)"""
    acquisition_start_walk: int = 50
    """SMILe and Random: max random-walk steps before each acquisition episode (SMILe default)"""
    initiation_coverage: float = 0.9
    """SMILe and Random: initiation set = most-visited states holding this share of visits"""
    acquisition_start: str = "reset"
    """SMILe and Random: where acquisition episodes start: 'reset' (the start corner, then the
    random walk; SMILe's procedure) or 'uniform' (a uniformly random free cell; a side
    experiment: SMILe's subgoals are kept and their options re-learned from such starts)"""
    initiation: str = "learned"
    """initiation sets in the tasks: 'learned' (SMILe's rule) or 'all' (every state but the
    subgoal; a side experiment, applied after development)"""
    interest_gamma: float = 0.9
    """SMILe: gamma of the global interest, Eq. 2 (SMILe's default)"""
    local_interest: str = "smile"
    """SMILe: local interest measure: smile (Eq. 1), entropy or controllability"""
    option_termination: str = "auto"
    """SMILe and Random options: 'learned' (beta = 1 also where the acquisition learned no
    value; the sweep's choice), 'subgoal' (the paper) or 'auto' (learned, or subgoal with
    paper_literal)"""
    subgoal_rule: str = "smile"
    """SMILe: how subgoals are chosen (smile_sb3.discovery): smile (Eq. 1-2, the paper),
    betweenness, eigenoptions, covering, random, hallways (an oracle)"""
    smile_kwargs: dict[str, Any] = field(default_factory=dict)
    """other SMILe constructor arguments, e.g. {"min_prominence": 0.01}"""
    diffusion: bool = True
    """compute the exact diffusion time of every option set"""
    figures: bool = True
    """draw the PNG figures"""
    progress: bool = True
    """show progress bars"""
    engine: str = "compiled"
    """task learners: 'compiled' (the numba engine, smile_sb3.engine; falls back to 'python' with
    a message if it cannot run them) or 'python' (OptionsWrapper + OptionQLearning, the
    reference); the same learner, results equal in distribution, not bit for bit"""

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        pos = ("goals", "seeds", "episodes", "skills", "dev_episode_steps")
        for name in pos:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        for name in ("seed", "step_cap", "max_option_steps", "density_runs"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
        check_jobs(self.jobs)
        task_learner_kwargs(self)
        check_engine(self.engine)
        if self.acquisition_start not in ("reset", "uniform"):
            raise ValueError(
                f"acquisition_start must be 'reset' or 'uniform', got {self.acquisition_start!r}"
            )
        if self.option_termination not in ("auto", "subgoal", "learned"):
            raise ValueError(
                "option_termination must be 'auto', 'subgoal' or 'learned', got "
                f"{self.option_termination!r}"
            )
        if self.initiation not in ("learned", "all"):
            raise ValueError(f"initiation must be 'learned' or 'all', got {self.initiation!r}")
        if self.subgoal_rule not in SUBGOAL_RULES:
            raise ValueError(
                f"subgoal_rule must be one of {sorted(SUBGOAL_RULES)}, got {self.subgoal_rule!r}"
            )
        if self.goal_set not in ("nonstart", "all"):
            raise ValueError(f"goal_set must be 'nonstart' or 'all', got {self.goal_set!r}")
        if not 0.0 < self.learning_rate <= 1.0:
            raise ValueError(f"learning_rate must lie in (0, 1], got {self.learning_rate}")
        if not 0.0 <= self.exploration_rate <= 1.0:
            raise ValueError(f"exploration_rate must lie in [0, 1], got {self.exploration_rate}")
        if not 0.0 <= self.gamma < 1.0:
            raise ValueError(f"gamma must lie in [0, 1), got {self.gamma}")
        if not isinstance(self.smile_kwargs, dict):
            raise ValueError(f"smile_kwargs must be a dict, got {self.smile_kwargs!r}")
        n_free = FourRoomEnv(self.map).n_states  # ValueError on a bad map
        if self.skills > n_free - 1:
            raise ValueError(f"skills must be < {n_free} (free cells), got {self.skills}")

    def smile_arguments(self) -> dict[str, Any]:
        """Keyword arguments of :class:`~smile_sb3.SMILe` (development and Random options)."""
        kw: dict[str, Any] = {
            "babbling_episodes": self.babbling_episodes,
            "acquisition_episodes": self.acquisition_episodes,
            "acquisition_episode_steps": self.acquisition_episode_steps,
            "acquisition_start_walk": self.acquisition_start_walk,
            "initiation_coverage": self.initiation_coverage,
            "interest_gamma": self.interest_gamma,
            "local_interest": self.local_interest,
            "subgoal_rule": self.subgoal_rule,
            "learning_rate": self.learning_rate,
            "exploration_rate": self.exploration_rate,
            "gamma": self.gamma,
            "max_option_steps": self.option_cap,
            "option_termination": self.resolved_option_termination,
        }
        kw.update(self.smile_kwargs)
        return kw

    @property
    def resolved_option_termination(self) -> str:
        """``option_termination`` with ``"auto"`` resolved (``"subgoal"`` for the paper)."""
        if self.option_termination != "auto":
            return self.option_termination
        return "subgoal" if self.paper_literal else "learned"

    @property
    def option_cap(self) -> int | None:
        """``max_option_steps`` as OptionsWrapper takes it (``None`` for 0)."""
        return self.max_option_steps or None

    def results_config(self) -> dict[str, Any]:
        """The fields that determine the results (``jobs``, ``out``, ``progress`` do not)."""
        d = dataclasses.asdict(self)
        for k in ("jobs", "out", "progress", "figures"):
            d.pop(k)
        return d


# --- development -------------------------------------------------------------------------------
class _UniformStart(gym.Wrapper[Any, Any, Any, Any]):
    """Each reset starts in a uniformly random free cell (seeded by ``reset(seed=...)``)."""

    def __init__(self, env: FourRoomEnv) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(0)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        start = int(self._rng.integers(self.env.unwrapped.n_states))  # type: ignore[attr-defined]
        return self.env.reset(seed=seed, options={**(options or {}), "start": start})


def _dev_env(cfg: FourRoomConfig, uniform_start: bool = False) -> TimeLimit[Any, Any]:
    base = FourRoomEnv(cfg.map, cfg.failure_prob)
    env: gym.Env[Any, Any] = _UniformStart(base) if uniform_start else base
    return TimeLimit(env, cfg.dev_episode_steps)


def _acquire_in_sequence(
    cfg: FourRoomConfig, subgoals: list[int], key: int, dev: int
) -> tuple[SMILe, int]:
    """Learn one option per subgoal with ``SMILe.acquire``, each added before the next."""
    from smile_sb3.smile import IterationRecord

    agent = SMILe(
        _dev_env(cfg, uniform_start=cfg.acquisition_start == "uniform"),
        seed=task_seed(cfg.seed, key, dev),
        **cfg.smile_arguments(),
    )
    steps = 0
    for k, sg in enumerate(subgoals):
        rec = IterationRecord(iteration=k, subgoal=int(sg))
        opt = agent.acquire(int(sg), task_seed(cfg.seed, key, dev, k + 1), rec)
        agent.options.add(opt)
        agent.records.append(rec)
        steps += rec.steps.get("acquisition_primitive", 0)
    return agent, steps


def _free_goals(cfg: FourRoomConfig, env: FourRoomEnv) -> np.ndarray:
    states = np.arange(env.n_states)
    if cfg.goal_set == "nonstart":
        states = states[states != env.start_state]
    return states


def draw_goals(cfg: FourRoomConfig) -> np.ndarray:
    """The task goals: ``cfg.goals`` states drawn uniformly (with replacement) from the goal set.

    Returns:
        int array of shape ``(cfg.goals,)``.
    """
    env = FourRoomEnv(cfg.map, cfg.failure_prob)
    rng = np.random.default_rng(task_seed(cfg.seed, _KEY_GOALS))
    return rng.choice(_free_goals(cfg, env), size=cfg.goals, replace=True).astype(np.int64)


def develop_smile(cfg: FourRoomConfig, dev: int, until_flat: bool = False) -> dict[str, Any]:
    """SMILe development run ``dev``: ``cfg.skills`` options on the task-free Four-Room.

    With ``until_flat=True`` SMILe develops until its interest function flattens, at most
    ``cfg.skills`` options (``SMILe.develop(None, max_skills=cfg.skills)``).

    Returns:
        a JSON-able dict: ``subgoals``, per-iteration ``records`` summary, development
        primitive steps, and ``options`` (the option file's bytes, hex-encoded).
    """
    agent = SMILe(
        _dev_env(cfg), seed=task_seed(cfg.seed, _KEY_DEV_SMILE, dev), **cfg.smile_arguments()
    )
    if until_flat:
        options = agent.develop(None, max_skills=cfg.skills)
    else:
        options = agent.develop(cfg.skills)
    steps = sum(
        r.steps.get("babbling_primitive", 0) + r.steps.get("acquisition_primitive", 0)
        for r in agent.records
    )
    if cfg.acquisition_start == "uniform":  # keep the subgoals, re-learn the options
        again, more = _acquire_in_sequence(cfg, options.subgoals, _KEY_REACQUIRE, dev)
        options = again.options
        steps += more
    options = _apply_initiation(cfg, options)
    return {
        "dev": dev,
        "seed": agent.seed,
        "subgoals": options.subgoals,
        "initiation_sizes": [int(o.initiation.sum()) for o in options],
        "flattened": agent.flattened,
        "primitive_steps": int(steps),
        "repeated_babbling": [r.repeated_babbling for r in agent.records],
        "options": options.to_bytes().hex(),
    }


def develop_random(cfg: FourRoomConfig, dev: int) -> dict[str, Any]:
    """Random baseline ``dev``: options to ``cfg.skills`` distinct random goal states.

    Each option is learned with ``SMILe.acquire`` (the same acquisition procedure, budget and
    initiation-set rule as SMILe's) and added before the next one is learned, so that later
    options may call earlier ones. Subgoals are drawn from the task goal set.

    Returns:
        the same keys as :func:`develop_smile`.
    """
    env = FourRoomEnv(cfg.map, cfg.failure_prob)
    rng = np.random.default_rng(task_seed(cfg.seed, _KEY_RANDOM_SUBGOALS, dev))
    subgoals = rng.choice(_free_goals(cfg, env), size=cfg.skills, replace=False)
    agent, steps = _acquire_in_sequence(cfg, subgoals.tolist(), _KEY_DEV_RANDOM, dev)
    _apply_initiation(cfg, agent.options)
    return {
        "dev": dev,
        "seed": agent.seed,
        "subgoals": agent.options.subgoals,
        "initiation_sizes": [int(o.initiation.sum()) for o in agent.options],
        "flattened": False,
        "primitive_steps": int(steps),
        "repeated_babbling": [],
        "options": agent.options.to_bytes().hex(),
    }


def _apply_initiation(cfg: FourRoomConfig, options: OptionSet) -> OptionSet:
    """With ``cfg.initiation == "all"``, let every option start anywhere but at its subgoal."""
    if cfg.initiation == "all":
        for o in options:
            o.initiation = np.ones(o.n_states, dtype=bool)
            o.initiation[o.subgoal] = False
    return options


def _dev_task(task: tuple[FourRoomConfig, str, int]) -> dict[str, Any]:
    cfg, kind, dev = task
    return develop_smile(cfg, dev) if kind == "smile" else develop_random(cfg, dev)


# --- tasks -------------------------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(cfg: FourRoomConfig, option_bytes: dict[str, list[str]], goals: list[int]) -> None:
    """Install the shared read-only data of the task workers (called once per process)."""
    sets: dict[tuple[str, int], OptionSet | None] = {}
    for method in METHODS:
        for dev in range(cfg.seeds):
            if method == "q_learning":
                sets[(method, dev)] = None
            else:
                sets[(method, dev)] = OptionSet.from_bytes(
                    bytes.fromhex(option_bytes[method][dev]), source=f"{method} dev {dev}"
                )
    _WORKER.clear()
    _WORKER.update(cfg=cfg, sets=sets, goals=goals)


def learn_goal(
    cfg: FourRoomConfig, options: OptionSet | None, goal: int, seed: int
) -> dict[str, Any]:
    """One task: Q-learning from scratch for ``cfg.episodes`` episodes towards ``goal``.

    Returns:
        ``{"steps": total primitive steps, "lengths": primitive steps per episode,
        "truncated": episodes cut by the step cap, "decisions": total decisions}``.
    """
    base = FourRoomEnv(cfg.map, cfg.failure_prob, goal=int(goal))
    inner: Any = TimeLimit(base, cfg.step_cap) if cfg.step_cap > 0 else base
    env = OptionsWrapper(inner, options, gamma=cfg.gamma, max_option_steps=cfg.option_cap)
    model = OptionQLearning(
        env,
        learning_rate=cfg.learning_rate,
        exploration_rate=cfg.exploration_rate,
        gamma=cfg.gamma,
        seed=seed,
        **task_learner_kwargs(cfg),
    )
    model.learn(2**62, max_episodes=cfg.episodes, log_interval=0)
    lengths = list(model.episode_lengths)
    cap = cfg.step_cap
    return {
        "steps": int(model.num_primitive_steps),
        "lengths": lengths,
        "truncated": sum(1 for x in lengths if cap > 0 and x >= cap),
        "decisions": int(model.num_timesteps),
    }


def _goal_task(task: tuple[int, int, int]) -> dict[str, Any]:
    dev, gi, mi = task
    cfg: FourRoomConfig = _WORKER["cfg"]
    method = METHODS[mi]
    seed = task_seed(cfg.seed, _KEY_TASK, dev, gi, mi)
    return learn_goal(cfg, _WORKER["sets"][(method, dev)], _WORKER["goals"][gi], seed)


# --- tasks on the compiled engine --------------------------------------------------------------
def goal_world(cfg: FourRoomConfig, goal: int | None) -> Any:
    """The :class:`~smile_sb3.engine.TabularWorld` of the task with ``goal`` (``None``: none)."""
    from smile_sb3.engine import TabularWorld

    return TabularWorld.from_env(FourRoomEnv(cfg.map, cfg.failure_prob, goal=goal))


def compiled_task(
    cache: dict[str, Any], cfg: FourRoomConfig, key: Any, options: OptionSet | None, goal: int
) -> tuple[Any, Any]:
    """The world of the task with ``goal`` and the option arrays of ``options`` on the compiled
    engine, cached in a worker's ``cache``: one base world per map (its dynamics), the arrays
    per ``key`` (an option set's name), one world per ``(map, goal)`` (the base, rewarded at
    ``goal``).

    Returns:
        ``(world, arrays)`` for :func:`learn_goal_compiled`.

    Example:
        >>> cache: dict = {}
        >>> world, arrays = compiled_task(cache, FourRoomConfig(map="10x10"), "q", None, 5)
        >>> compiled_task(cache, FourRoomConfig(map="10x10"), "q", None, 5)[0] is world
        True
    """
    from smile_sb3.engine import OptionArrays

    bases = cache.setdefault("bases", {})
    base = bases.get(cfg.map)
    if base is None:
        base = bases[cfg.map] = goal_world(cfg, None)
    arrays_by_key = cache.setdefault("arrays", {})
    arrays = arrays_by_key.get(key)
    if arrays is None:
        arrays = arrays_by_key[key] = OptionArrays(options, base.n_observations, base.n_actions)
    worlds = cache.setdefault("worlds", {})
    world = worlds.get((cfg.map, goal))
    if world is None:
        env = FourRoomEnv(cfg.map, cfg.failure_prob, goal=goal)
        world = worlds[(cfg.map, goal)] = base.with_env_task(env)
    return world, arrays


def learn_goal_compiled(cfg: FourRoomConfig, options: Any, world: Any, seed: int) -> dict[str, Any]:
    """:func:`learn_goal` on the compiled engine: the same task, the same returned keys.

    Args:
        cfg: the configuration.
        options: the :class:`~smile_sb3.engine.OptionArrays` (or ``OptionSet`` / ``None``).
        world: the task's :class:`~smile_sb3.engine.TabularWorld` (its goal).
        seed: the task's seed.
    """
    from smile_sb3.engine import CompiledQLearning

    model = CompiledQLearning(
        world,
        options,
        learning_rate=cfg.learning_rate,
        exploration_rate=cfg.exploration_rate,
        gamma=cfg.gamma,
        seed=seed,
        max_option_steps=cfg.option_cap,
        step_cap=cfg.step_cap or None,
        **task_learner_kwargs(cfg),
    )
    model.learn(cfg.episodes)
    lengths = model.episode_lengths.tolist()
    cap = cfg.step_cap
    return {
        "steps": int(model.num_primitive_steps),
        "lengths": lengths,
        "truncated": sum(1 for x in lengths if cap > 0 and x >= cap),
        "decisions": int(model.num_timesteps),
    }


def _goal_batch(batch: list[tuple[int, int, int]]) -> list[dict[str, Any]]:
    cfg: FourRoomConfig = _WORKER["cfg"]
    out = []
    for dev, gi, mi in batch:
        key = (METHODS[mi], dev)
        goal = int(_WORKER["goals"][gi])
        world, arrays = compiled_task(_WORKER, cfg, key, _WORKER["sets"][key], goal)
        seed = task_seed(cfg.seed, _KEY_TASK, dev, gi, mi)
        out.append(learn_goal_compiled(cfg, arrays, world, seed))
    return out


# --- aggregation -------------------------------------------------------------------------------
def _ci(values: np.ndarray, seed: int, stat: Any = np.mean) -> list[float]:
    lo, hi = bootstrap_ci(values, stat, seed=seed)
    return [lo, hi]


def summarise(totals: np.ndarray, seed: int) -> dict[str, Any]:
    """Table 1 numbers from ``totals`` of shape ``(n_methods, n_seeds, n_goals)``.

    Per development seed: mean and max over goals; then the mean over seeds with a 95%
    bootstrap CI across seeds. Ratios are per seed (method / Q-learning), then the same.
    """
    out: dict[str, Any] = {"methods": {}, "ratios": {}}
    means = totals.mean(axis=2)  # (methods, seeds)
    maxes = totals.max(axis=2)
    for mi, m in enumerate(METHODS):
        out["methods"][m] = {
            "mean": float(means[mi].mean()),
            "mean_ci": _ci(means[mi], task_seed(seed, _KEY_BOOT, mi, 0)),
            "max": float(maxes[mi].mean()),
            "max_ci": _ci(maxes[mi], task_seed(seed, _KEY_BOOT, mi, 1)),
            "max_over_all_seeds": float(maxes[mi].max()),
            "median": float(np.median(totals[mi])),
            "per_seed_mean": means[mi].tolist(),
            "per_seed_max": maxes[mi].tolist(),
            "paper_mean": PAPER_TABLE1[m][0],
            "paper_max": PAPER_TABLE1[m][1],
        }
    q = METHODS.index("q_learning")
    for mi, m in enumerate(METHODS):
        if m == "q_learning":
            continue
        rm = means[mi] / means[q]
        rx = maxes[mi] / maxes[q]
        out["ratios"][m] = {
            "mean": float(rm.mean()),
            "mean_ci": _ci(rm, task_seed(seed, _KEY_BOOT, mi, 2)),
            "max": float(rx.mean()),
            "max_ci": _ci(rx, task_seed(seed, _KEY_BOOT, mi, 3)),
            "paper_mean": PAPER_TABLE1[m][0] / PAPER_TABLE1["q_learning"][0],
            "paper_max": PAPER_TABLE1[m][1] / PAPER_TABLE1["q_learning"][1],
            "per_goal_win_rate": float(np.mean(totals[mi] < totals[q])),
        }
    return out


def _e4(x: float) -> str:
    return f"{x / 1e4:.3f}e4"


def format_table(results: dict[str, Any]) -> str:
    """The markdown Table 1 (ours with 95% CIs beside the paper's) and the ratio table."""
    s = results["summary"]
    cfg = results["config"]
    n_seeds = cfg["seeds"]
    lines = [
        f"Table 1 (Four-Room, {cfg['goals']} random goals, sum of primitive steps over the first "
        f"{cfg['episodes']} episodes; ours: mean over {n_seeds} development seeds "
        "[95% bootstrap CI across seeds])",
        "",
        "| Algorithm | Mean (ours) | Max (ours) | Mean (paper) | Max (paper) |",
        "|---|---|---|---|---|",
    ]
    for m in METHODS:
        r = s["methods"][m]
        lines.append(
            f"| {METHOD_LABELS[m]} | {_e4(r['mean'])} [{_e4(r['mean_ci'][0])}, "
            f"{_e4(r['mean_ci'][1])}] | {_e4(r['max'])} [{_e4(r['max_ci'][0])}, "
            f"{_e4(r['max_ci'][1])}] | {_e4(r['paper_mean'])} | {_e4(r['paper_max'])} |"
        )
    lines += [
        "",
        "| Ratio | Mean (ours) | Max (ours) | Mean (paper) | Max (paper) | goals where better |",
        "|---|---|---|---|---|---|",
    ]
    for m in ("smile", "random"):
        r = s["ratios"][m]
        lines.append(
            f"| {METHOD_LABELS[m].split(' ')[0]} / Q-Learning | {r['mean']:.3f} "
            f"[{r['mean_ci'][0]:.3f}, {r['mean_ci'][1]:.3f}] | {r['max']:.3f} "
            f"[{r['max_ci'][0]:.3f}, {r['max_ci'][1]:.3f}] | {r['paper_mean']:.3f} | "
            f"{r['paper_max']:.3f} | {100 * r['per_goal_win_rate']:.1f}% |"
        )
    dt = results.get("diffusion_time")
    if dt:
        lines += [
            "",
            "Diffusion time (Machado et al. 2017; exact; uniform random policy over available "
            "actions; mean over development seeds [min, max])",
            "",
            "| Option set | primitive steps | decisions |",
            "|---|---|---|",
        ]
        for m in METHODS:
            p = np.asarray(dt[m]["primitive"])
            d = np.asarray(dt[m]["decisions"])
            lines.append(
                f"| {METHOD_LABELS[m]} | {p.mean():.4g} [{p.min():.4g}, {p.max():.4g}] | "
                f"{d.mean():.4g} [{d.min():.4g}, {d.max():.4g}] |"
            )
    return "\n".join(lines) + "\n"


# --- figures -----------------------------------------------------------------------------------
def plot_subgoal_density(cfg: FourRoomConfig, subgoals: list[list[int]], path: Path) -> np.ndarray:
    """Fig. 3: how often each state was chosen as a subgoal over the development runs.

    Draws the total count on the map and one small panel per iteration; returns the counts,
    shape ``(skills, n_states)``.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    env = FourRoomEnv(cfg.map, cfg.failure_prob)
    counts = np.zeros((cfg.skills, env.n_states), dtype=np.int64)
    for sg in subgoals:
        for k, s in enumerate(sg):
            counts[k, s] += 1
    n_runs = len(subgoals)
    fig = plt.figure(figsize=(11, 5.2))
    gs = fig.add_gridspec(
        2, 2 + (cfg.skills + 1) // 2, width_ratios=[2, 2] + [1.2] * ((cfg.skills + 1) // 2)
    )
    cmap = matplotlib.colormaps["magma"].with_extremes(bad="#1b3a5c")
    ax = fig.add_subplot(gs[:, :2])
    total = counts.sum(axis=0)
    img = env.grid_values(total / max(n_runs, 1))
    im = ax.imshow(np.ma.masked_invalid(img), cmap=cmap, interpolation="nearest")
    r0, c0 = env.cell(env.start_state)
    ax.text(c0, r0, "S", color="cyan", ha="center", va="center", fontsize=11, weight="bold")
    for s in range(env.n_states):
        if total[s] > 0:
            r, c = env.cell(s)
            ax.text(
                c,
                r,
                str(total[s]),
                color="white" if img[r, c] < 0.5 * np.nanmax(img) else "black",
                ha="center",
                va="center",
                fontsize=7,
            )
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03, label="subgoals per development run")
    ax.set_title(
        f"Fig. 3: subgoals chosen by SMILe, {n_runs} runs x {cfg.skills} skills "
        "(numbers: counts; S: start)",
        fontsize=9,
    )
    ax.set_xticks([])
    ax.set_yticks([])
    for k in range(cfg.skills):
        a = fig.add_subplot(gs[k % 2, 2 + k // 2])
        a.imshow(
            np.ma.masked_invalid(env.grid_values(counts[k])), cmap=cmap, interpolation="nearest"
        )
        a.set_title(f"skill {k + 1}", fontsize=8)
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return counts


def plot_learning_curves(curves: dict[str, Any], episodes: int, path: Path) -> None:
    """Steps per episode (mean over goals and seeds, band: 25-75% of goals) per method."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    x = np.arange(1, episodes + 1)
    colors = {"q_learning": "tab:blue", "random": "tab:orange", "smile": "tab:green"}
    for m in METHODS:
        c = curves[m]
        for ax in axes:
            ax.plot(x, c["mean"], color=colors[m], label=METHOD_LABELS[m], lw=1.6)
            ax.fill_between(x, c["q25"], c["q75"], color=colors[m], alpha=0.18, lw=0)
    axes[0].set_ylabel("primitive steps per episode")
    axes[0].set_title("mean over goals and seeds (band: 25-75% of goals)", fontsize=9)
    axes[1].set_yscale("log")
    axes[1].set_title("same, log scale", fontsize=9)
    for ax in axes:
        ax.set_xlabel("episode")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- the experiment ----------------------------------------------------------------------------
def run(cfg: FourRoomConfig) -> dict[str, Any]:
    """Run the whole protocol; write ``results.json``, ``table.md``, figures and option files.

    ``results.json`` depends on the configuration only (the same bytes for every run and every
    ``--jobs``); wall times and throughput go to ``timing.json``.

    Returns:
        the results dict (also in ``results.json``).
    """
    cfg.validate()
    t_start = time.perf_counter()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = check_jobs(cfg.jobs)
    # 1. development (SMILe: max(seeds, density_runs) runs; Random: seeds runs)
    n_smile = max(cfg.seeds, cfg.density_runs)
    dev_tasks = [(cfg, "smile", d) for d in range(n_smile)]
    dev_tasks += [(cfg, "random", d) for d in range(cfg.seeds)]
    dev = run_tasks(
        _dev_task, dev_tasks, jobs, desc="development", progress=cfg.progress, chunksize=1
    )
    smile_dev = dev[:n_smile]
    random_dev = dev[n_smile:]
    t_dev = time.perf_counter()
    option_bytes = {
        "smile": [d["options"] for d in smile_dev[: cfg.seeds]],
        "random": [d["options"] for d in random_dev],
    }
    opt_dir = out / "options"
    for m, blobs in option_bytes.items():
        for d, hx in enumerate(blobs):
            atomic_write_bytes(opt_dir / f"{m}_dev{d}.zip", bytes.fromhex(hx))
    # 2. tasks
    goals = draw_goals(cfg).tolist()
    tasks = [(d, gi, mi) for d in range(cfg.seeds) for gi in range(cfg.goals) for mi in range(3)]
    sets = [OptionSet.from_bytes(bytes.fromhex(hx)) for m in option_bytes.values() for hx in m]
    engine = choose_engine(cfg.engine, lambda: goal_world(cfg, None), sets, label="four-room")
    if engine["used"] == "compiled":
        from smile_sb3.engine import warm_up

        warm_up()  # compile once (or load the cache) before the workers start
        size = max(1, min(256, len(tasks) // (8 * jobs)))
        batches = [tasks[i : i + size] for i in range(0, len(tasks), size)]
        res = [
            r
            for b in run_tasks(
                _goal_batch,
                batches,
                jobs,
                initializer=_init_worker,
                initargs=(cfg, option_bytes, goals),
                desc="tasks (compiled)",
                progress=cfg.progress,
                chunksize=1,
            )
            for r in b
        ]
    else:
        res = run_tasks(
            _goal_task,
            tasks,
            jobs,
            initializer=_init_worker,
            initargs=(cfg, option_bytes, goals),
            desc="tasks",
            progress=cfg.progress,
        )
    t_tasks = time.perf_counter()
    totals = np.zeros((3, cfg.seeds, cfg.goals), dtype=np.int64)
    lengths = np.zeros((3, cfg.seeds, cfg.goals, cfg.episodes), dtype=np.int64)
    truncated = np.zeros((3, cfg.seeds, cfg.goals), dtype=np.int64)
    decisions = np.zeros((3, cfg.seeds, cfg.goals), dtype=np.int64)
    for (d, gi, mi), r in zip(tasks, res):
        totals[mi, d, gi] = r["steps"]
        lengths[mi, d, gi] = r["lengths"]
        truncated[mi, d, gi] = r["truncated"]
        decisions[mi, d, gi] = r["decisions"]
    task_steps = int(totals.sum())
    # 3. diffusion times
    diffusion: dict[str, Any] = {}
    if cfg.diffusion:
        P = FourRoomEnv(cfg.map, cfg.failure_prob).transition_matrix()
        base = diffusion_times(P, None, cfg.option_cap)
        diffusion["q_learning"] = {u: [v] * cfg.seeds for u, v in base.items()}
        for m in ("random", "smile"):
            diffusion[m] = {"primitive": [], "decisions": []}
            for hx in option_bytes[m]:
                dt = diffusion_times(P, OptionSet.from_bytes(bytes.fromhex(hx)), cfg.option_cap)
                for u, v in dt.items():
                    diffusion[m][u].append(v)
    # 4. curves and summary
    curves = {}
    for mi, m in enumerate(METHODS):
        flat = lengths[mi].reshape(-1, cfg.episodes)
        curves[m] = {
            "mean": flat.mean(axis=0).tolist(),
            "q25": np.quantile(flat, 0.25, axis=0).tolist(),
            "median": np.median(flat, axis=0).tolist(),
            "q75": np.quantile(flat, 0.75, axis=0).tolist(),
            "per_seed_mean": lengths[mi].mean(axis=1).tolist(),
        }
    env = FourRoomEnv(cfg.map, cfg.failure_prob)
    results: dict[str, Any] = {
        "experiment": "four_room_table1",
        "config": cfg.results_config(),
        "engine": engine,
        "goals": goals,
        "development": {
            "smile": [{k: v for k, v in d.items() if k != "options"} for d in smile_dev],
            "random": [{k: v for k, v in d.items() if k != "options"} for d in random_dev],
        },
        "subgoal_cells": {
            "smile": [[list(env.cell(s)) for s in d["subgoals"]] for d in smile_dev[: cfg.seeds]],
            "random": [[list(env.cell(s)) for s in d["subgoals"]] for d in random_dev],
        },
        "summary": summarise(totals.astype(np.float64), cfg.seed),
        "totals": {m: totals[mi].tolist() for mi, m in enumerate(METHODS)},
        "truncated_episodes": {m: int(truncated[mi].sum()) for mi, m in enumerate(METHODS)},
        "decisions_mean": {m: float(decisions[mi].mean()) for mi, m in enumerate(METHODS)},
        "curves": curves,
        "diffusion_time": diffusion,
    }
    if cfg.figures:
        counts = plot_subgoal_density(
            cfg, [d["subgoals"] for d in smile_dev], out / "fig3_subgoal_density.png"
        )
        results["subgoal_density"] = counts.tolist()
        plot_learning_curves(curves, cfg.episodes, out / "learning_curves.png")
    else:
        dens = np.zeros((cfg.skills, env.n_states), dtype=np.int64)
        for rec in smile_dev:
            for k, s in enumerate(rec["subgoals"]):
                dens[k, s] += 1
        results["subgoal_density"] = dens.tolist()
    t_end = time.perf_counter()
    dev_steps = sum(d["primitive_steps"] for d in dev)
    timing = {
        "jobs": jobs,
        "wall_s": t_end - t_start,
        "development_s": t_dev - t_start,
        "tasks_s": t_tasks - t_dev,
        "task_primitive_steps": task_steps,
        "task_primitive_steps_per_s": task_steps / max(t_tasks - t_dev, 1e-9),
        "development_primitive_steps": int(dev_steps),
        "total_primitive_steps_per_s": (task_steps + dev_steps) / max(t_end - t_start, 1e-9),
    }
    table = format_table(results)
    atomic_write_bytes(out / "table.md", table.encode())
    atomic_write_bytes(out / "results.json", json.dumps(results, indent=1).encode())
    atomic_write_bytes(out / "timing.json", (json.dumps(timing, indent=1) + "\n").encode())
    return results


# --- command line ------------------------------------------------------------------------------
def add_cli(subparsers: Any) -> None:
    """Register ``smile-sb3 reproduce four-room``."""
    p = subparsers.add_parser(
        "four-room",
        help="Four-Room Table 1 and Fig. 3 (SMILe §4.1)",
        description="Reproduce SMILe's Four-Room experiment: develop options (SMILe and random "
        "goals), learn many random goals with Q-learning with primitives / random options / "
        "SMILe options, and write results.json, timing.json, table.md and PNG figures to --out.",
    )
    add_dataclass_args(
        p,
        FourRoomConfig,
        overrides={
            "tie_break": {"choices": TIE_BREAKS},
            "engine": {"choices": ENGINES},
            "option_termination": {"choices": ("auto", "subgoal", "learned")},
        },
    )
    p.set_defaults(func=_run_cli)


def phase_runs(cfg: FourRoomConfig) -> str:
    """How many runs each phase of :func:`run` does, as the CLI prints it.

    Example:
        >>> print(phase_runs(FourRoomConfig(goals=10, seeds=2)))
        development: 2 SMILe runs (Fig. 3: all 2; options: the first 2) + 2 Random runs
        tasks: 2 seeds x 10 goals x 3 methods = 60 learning runs of 100 episodes
    """
    n_smile = max(cfg.seeds, cfg.density_runs)
    n_tasks = cfg.seeds * cfg.goals * len(METHODS)
    return (
        f"development: {n_smile} SMILe runs (Fig. 3: all {n_smile}; options: the first "
        f"{cfg.seeds}) + {cfg.seeds} Random runs\n"
        f"tasks: {cfg.seeds} seeds x {cfg.goals} goals x {len(METHODS)} methods = {n_tasks} "
        f"learning runs of {cfg.episodes} episodes"
    )


def _run_cli(args: Any) -> int:
    cfg = dataclass_from_args(FourRoomConfig, args)
    cfg.validate()
    print(phase_runs(cfg), flush=True)
    results = run(cfg)
    print(format_table(results), end="")
    t = json.loads((Path(cfg.out) / "timing.json").read_text())
    print(
        f"\nwall time {t['wall_s']:.1f} s with {t['jobs']} jobs, {results['engine']['used']} "
        "task learners; "
        f"{t['task_primitive_steps']:,} task primitive steps "
        f"({t['task_primitive_steps_per_s']:,.0f}/s)"
    )
    print(f"wrote {Path(cfg.out) / 'results.json'}, table.md and figures")
    return 0
