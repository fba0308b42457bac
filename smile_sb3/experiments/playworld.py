"""Playworld, SMILe paper §4.2: self-development, then five tasks in turn (Fig. 5, 6 and 7).

``smile-sb3 reproduce playworld [--seeds N] [--jobs N] [--out DIR]`` runs, for each seed:

1. **Stage one (self-development).** :class:`~smile_sb3.SMILe` on the Playworld with no
   extrinsic reward, ``develop(n_skills=max_skills)`` (``max_skills=None``: until the interest
   function flattens). Every primitive step goes through :class:`_EventLog`, a thin wrapper on
   the base env, so that the development's episodes (their lengths, in primitive steps) and the
   salient events of each phase (``info["events"]`` with the step at which they fired) are
   recorded exactly, phase by phase (a development callback cuts the log at the end of each
   babbling and acquisition phase). This is our choice for Fig. 5: a timeline of the events
   in the first and the fifth babbling phase of the same run, no re-run needed.
2. **Stage two (extrinsic tasks).** Two learners with the paper's parameters (alpha 0.6,
   epsilon 0.2, gamma 0.95): :class:`~smile_sb3.OptionQLearning` over the three primitives, and
   the same learner over the primitives plus the SMILe options. Each faces tasks 1 to 5 in turn,
   ``task_episodes`` (1,000) episodes each; the reward is switched with
   ``env.get_wrapper_attr("set_task")`` between two ``learn(..., max_episodes=1000,
   reset_num_timesteps=False)`` calls, so the Q table carries over (no restart). Both have
   ``OptionQLearning``'s defaults (interruption, intra-option learning, primitive-first ties);
   ``paper_literal=True`` (``--paper-literal``) gives the paper's SMDP Q-learning with random
   ties (``benchmarks/results/playworld_paper_literal``; the defaults:
   ``benchmarks/results/playworld``).

Our choices (the paper states none; see the fields): ``option_rule="learned"`` (an option
starts and runs only where its acquisition learned a value; with SMILe's plain rule most options
of a 200-episode acquisition start where their greedy action is a tie among zeros and run until
``max_option_steps``, and SMILe's stage-two totals are several times Q-learning's: see the
benchmark notes), and the step caps ``development_episode_steps`` (the registered 500),
``episode_step_cap`` (10,000: it only cuts the first, random-walk episodes of a task; the cut
episodes are reported) and ``max_option_steps`` (200, in both stages).

Outputs (in ``--out``): ``results.json`` (deterministic: identical for every ``--jobs``),
``summary.md``, ``fig5_events.png`` (and ``fig5_timelines.json``: ``{run: {phase: [[step,
event], ...]}}``), ``fig6_steps_per_episode.png``,
``fig7_cumulative_steps.png``, ``curves.npz`` (per-episode steps of every seed),
``seed_<i>/options.zip`` and ``timing.json`` (wall times, not deterministic).
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from smile_sb3.callbacks.development import DevelopmentCallback
from smile_sb3.discovery import SUBGOAL_RULES
from smile_sb3.envs.playworld import EVENT_NAMES, PlayworldEnv
from smile_sb3.experiments.protocol import choose_engine, development_steps
from smile_sb3.experiments.report import ci_cell, pyplot, save_figure, table, write_json, write_text
from smile_sb3.experiments.runner import run_tasks, task_seed
from smile_sb3.experiments.settings import (
    CHOICES,
    SMILE_FIELDS,
    BudgetSettings,
    RunSettings,
    SkillSettings,
    TaskLearnerSettings,
    add_dataclass_args,
    check_choice,
    check_engine,
    check_jobs,
    dataclass_from_args,
    learner_arguments,
    results_config,
    task_learner_kwargs,
    with_defaults,
)
from smile_sb3.experiments.stats import seed_stat
from smile_sb3.options import Option, OptionSet, atomic_write_bytes
from smile_sb3.smile import SMILe
from smile_sb3.tabular import OptionQLearning
from smile_sb3.wrappers.options_wrapper import OptionsWrapper

__all__ = ["PlayworldConfig", "add_cli", "run", "run_seed"]

#: The paper's numbers (§4.2, Fig. 6 and 7), for the summary.
PAPER = {
    "development_episodes": 2100,
    "development_steps": 250_000,
    "n_skills": 6,
    "crossover": "during task 1",
    "final_ratio_q_over_smile": "almost 2",
}
LEARNERS = ("q_learning", "smile")
_LABELS = {"q_learning": "Q-learning (primitives)", "smile": "SMILe (primitives + options)"}
_COLORS = {"q_learning": "tab:red", "smile": "tab:blue"}


@dataclass
@with_defaults(out="runs/playworld", acquisition_episode_steps=500, max_option_steps=200)
class PlayworldConfig(BudgetSettings, TaskLearnerSettings, SkillSettings, RunSettings):
    """Configuration of the Playworld experiment (SMILe §4.2).

    The defaults are the paper's setup; :meth:`validate` checks every field.

    Example:
        >>> cfg = PlayworldConfig(seeds=2, tasks=(1, 2), task_episodes=10, progress=False)
        >>> cfg.validate()
        >>> cfg.gamma, cfg.max_skills, cfg.option_rule
        (0.95, 6, 'learned')
        >>> PlayworldConfig(option_rule="other").validate()
        Traceback (most recent call last):
            ...
        ValueError: option_rule must be 'smile' or 'learned', got 'other'
    """

    FIELD_ORDER: ClassVar[tuple[str, ...]] = (
        *("seeds", "base_seed", "jobs", "out", "progress", "max_skills"),
        *("development_episode_steps", "babbling_episodes", "babbling_episode_steps"),
        *("acquisition_episodes", "acquisition_episode_steps", "min_prominence"),
        *("max_option_steps", "option_rule", "subgoal_rule", "tasks", "task_episodes"),
        *("episode_step_cap", "learning_rate", "exploration_rate", "gamma", "interrupt"),
        *("intra_option", "tie_break", "paper_literal", "smooth", "fig5_phases", "engine"),
    )
    """The order of ``results.json``'s ``config``."""

    base_seed: int = 0
    """Root seed; the seeds of run ``i`` are ``SeedSequence([base_seed, i, role])`` draws."""
    max_skills: int | None = 6
    """Cap on the number of skills (``None``: develop until the interest function flattens)."""
    development_episode_steps: int = 500
    """TimeLimit (primitive steps per episode) in stage one (the registered Playworld cap)."""
    babbling_episode_steps: int = 1000
    """Decisions per babbling episode, at most (SMILe default; the TimeLimit binds first)."""
    min_prominence: float = 0.02
    """Flatness threshold of the motivating phase (SMILe default)."""
    option_rule: str = "learned"
    """``"smile"``: SMILe's options as they are; ``"learned"``: initiation and termination
    limited to where the option learned something (``SMILe(option_termination="learned")``)."""
    tasks: tuple[int, ...] = (1, 2, 3, 4, 5)
    """The extrinsic tasks of stage two, in order (the paper: 1 to 5)."""
    task_episodes: int = 1000
    """Episodes per task before the reward is switched (the paper: 1,000)."""
    episode_step_cap: int = 10_000
    """TimeLimit (primitive steps per episode) in stage two (ours; the paper states none)."""
    smooth: int = 50
    """Moving-average window (episodes) of Fig. 6, within each task."""
    fig5_phases: tuple[int, int] = (1, 5)
    """Which babbling phases (1-based, repeated ones included) Fig. 5 shows."""

    def validate(self) -> None:
        """Raise ``ValueError`` (one line, naming the field) on an invalid value."""
        for name in (
            *("seeds", "development_episode_steps", "babbling_episodes", "babbling_episode_steps"),
            *("acquisition_episodes", "acquisition_episode_steps", "max_option_steps"),
            *("task_episodes", "episode_step_cap", "smooth"),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} must be a positive int, got {v!r}")
        check_choice("option_rule", self.option_rule, ("smile", "learned"))
        if self.subgoal_rule not in SUBGOAL_RULES or self.subgoal_rule == "hallways":
            raise ValueError(
                f"subgoal_rule must be one of {sorted(set(SUBGOAL_RULES) - {'hallways'})} "
                f"('hallways' is a Four-Room oracle), got {self.subgoal_rule!r}"
            )
        if self.base_seed < 0:
            raise ValueError(f"base_seed must be >= 0, got {self.base_seed!r}")
        if self.max_skills is not None and self.max_skills < 1:
            raise ValueError(f"max_skills must be >= 1 or None, got {self.max_skills!r}")
        if not self.tasks or any(t not in (1, 2, 3, 4, 5) for t in self.tasks):
            raise ValueError(f"tasks must be a non-empty sequence of 1..5, got {self.tasks!r}")
        if len(self.fig5_phases) != 2 or min(self.fig5_phases) < 1:
            raise ValueError(f"fig5_phases must be two 1-based indices, got {self.fig5_phases!r}")
        check_jobs(self.jobs)
        task_learner_kwargs(self)
        check_engine(self.engine)


# --- stage one: development with an exact event / episode log ------------------------------------
class _EventLog(gym.Wrapper[np.ndarray, np.int64, np.ndarray, np.int64]):
    """Logs every primitive step's ``info["events"]`` and every episode's length.

    Sits directly on the base env (inside the TimeLimit), so it sees every primitive step,
    whether taken by a primitive action or inside an option. :meth:`cut` returns the log since
    the last cut (one development phase).
    """

    def __init__(self, env: gym.Env[np.ndarray, np.int64]) -> None:
        super().__init__(env)
        self._steps = 0  # primitive steps since the last cut
        self._ep = 0  # primitive steps of the running episode
        self._lengths: list[int] = []
        self._events: list[tuple[int, str]] = []

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        if self._ep > 0:
            self._lengths.append(self._ep)
        self._ep = 0
        return self.env.reset(**kwargs)

    def step(
        self, action: np.int64
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, r, term, trunc, info = self.env.step(action)
        for ev in info.get("events", ()):
            self._events.append((self._steps, str(ev)))
        self._steps += 1
        self._ep += 1
        return obs, r, term, trunc, info

    def cut(self) -> dict[str, Any]:
        """The phase log: ``primitive_steps``, ``episode_lengths``, ``events`` ``[(t, name)]``."""
        if self._ep > 0:  # an episode left open at the end of a phase counts as one
            self._lengths.append(self._ep)
            self._ep = 0
        out = {
            "primitive_steps": self._steps,
            "episode_lengths": self._lengths,
            "events": self._events,
        }
        self._steps = 0
        self._lengths = []
        self._events = []
        return out


class _PhaseRecorder(DevelopmentCallback):
    """Cuts the :class:`_EventLog` at the end of every babbling and acquisition phase."""

    def __init__(self, log: _EventLog) -> None:
        self.log = log
        self.phases: list[dict[str, Any]] = []

    def _cut(self, kind: str, agent: SMILe, record: Any) -> None:
        log = self.log.cut()
        self.phases.append(
            {"kind": kind, "iteration": record.iteration, "skills": len(agent.options), **log}
        )

    def on_babbling_end(self, agent: SMILe, record: Any) -> None:
        self._cut("babbling", agent, record)

    def on_acquisition_end(self, agent: SMILe, record: Any, option: Option) -> None:
        self._cut("acquisition", agent, record)


def _event_counts(events: Sequence[tuple[int, str]]) -> dict[str, int]:
    counts = dict.fromkeys(EVENT_NAMES, 0)
    for _, ev in events:
        counts[ev] = counts.get(ev, 0) + 1
    return counts


STAGE_ONE_PYTHON = (
    "stage one runs on the Python path whatever --engine says: Fig. 5 needs the primitive step "
    "of every salient event of every babbling phase (the _EventLog wrapper, read by a callback "
    "after each phase), and the engine's babbling reports event counts only"
)
"""Why the Playworld's development (stage one) stays on the Python path (``results.json``'s
``engines.development.reason``)."""


def _develop(cfg: PlayworldConfig, seed: int) -> tuple[SMILe, list[dict[str, Any]], PlayworldEnv]:
    base = PlayworldEnv()
    log = _EventLog(base)
    env = TimeLimit(log, max_episode_steps=cfg.development_episode_steps)
    own = ("babbling_episode_steps", "min_prominence", "max_option_steps")
    agent = SMILe(
        env,
        seed=seed,
        **{k: getattr(cfg, k) for k in (*SMILE_FIELDS, *own)},
        option_termination="learned" if cfg.option_rule == "learned" else "subgoal",
        engine="python",  # STAGE_ONE_PYTHON says why
    )
    recorder = _PhaseRecorder(log)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="SMILe: the interest function is flat")
        agent.develop(cfg.max_skills, callback=recorder)
    return agent, recorder.phases, base


# --- stage two: the five tasks in turn -----------------------------------------------------------
def _stage_two(
    cfg: PlayworldConfig, options: OptionSet | None, seed: int, engine: str = "python"
) -> dict[str, list[int] | list[bool]]:
    """Run tasks ``cfg.tasks`` in turn with one learner; per-episode steps and successes."""
    if engine == "compiled":
        return _stage_two_compiled(cfg, options, seed)
    base = PlayworldEnv(task=cfg.tasks[0])
    env = OptionsWrapper(
        TimeLimit(base, max_episode_steps=cfg.episode_step_cap),
        options,
        gamma=cfg.gamma,
        max_option_steps=cfg.max_option_steps,
    )
    model = OptionQLearning(env, **learner_arguments(cfg, seed))
    set_task = env.get_wrapper_attr("set_task")
    for task in cfg.tasks:
        set_task(task)  # the next episode is rewarded for the new task; Q is kept
        before = model.num_episodes
        model.learn(
            total_timesteps=10**15,
            max_episodes=cfg.task_episodes,
            reset_num_timesteps=False,
            log_interval=0,
        )
        if model.num_episodes - before != cfg.task_episodes:  # pragma: no cover (a core bug)
            raise RuntimeError(
                f"task {task}: expected {cfg.task_episodes} episodes, got "
                f"{model.num_episodes - before}"
            )
    # Rewards are 0 except 1 on completion, which terminates: success <=> return > 0.
    return {
        "steps": [int(v) for v in model.episode_lengths],
        "decisions": [int(v) for v in model.episode_decisions],
        "success": [bool(r > 0.0) for r in model.episode_returns],
    }


def _stage_two_compiled(
    cfg: PlayworldConfig, options: OptionSet | None, seed: int
) -> dict[str, list[int] | list[bool]]:
    """:func:`_stage_two` on the compiled engine: one Q table across the tasks, the reward
    switched between them (``TabularWorld.with_env_task`` after ``set_task``)."""
    from smile_sb3.engine import CompiledQLearning, OptionArrays, TabularWorld
    from smile_sb3.spaces import StateIndexer

    env = PlayworldEnv(task=cfg.tasks[0])
    world = TabularWorld.from_env(env)
    ix = StateIndexer(env.observation_space)
    arrays = OptionArrays(options, world.n_observations, world.n_actions, ix.observation)
    model = CompiledQLearning(
        world,
        arrays,
        max_option_steps=cfg.max_option_steps,
        step_cap=cfg.episode_step_cap,
        **learner_arguments(cfg, seed),
    )
    for task in cfg.tasks:
        env.set_task(task)
        model.set_world(world.with_env_task(env))  # the reward of the new task; Q is kept
        model.learn(cfg.task_episodes)
    # the reward is 1 on completion, which terminates: success <=> terminated
    return {
        "steps": model.episode_lengths.tolist(),
        "decisions": model.episode_decisions.tolist(),
        "success": model.episode_terminated.tolist(),
    }


def _stage_two_engine(cfg: PlayworldConfig, options: OptionSet) -> dict[str, Any]:
    """Which engine runs stage two (:func:`~smile_sb3.experiments.protocol.choose_engine`)."""
    from smile_sb3.engine import TabularWorld
    from smile_sb3.spaces import StateIndexer

    env = PlayworldEnv(task=cfg.tasks[0])
    return choose_engine(
        cfg.engine,
        lambda: TabularWorld.from_env(env),
        [None, options],
        StateIndexer(env.observation_space).observation,
        label="playworld",
    )


def _describe(env: PlayworldEnv, agent: SMILe, state: int) -> str:
    return env.describe_state(agent.indexer.observation(state))


def run_seed(task: tuple[PlayworldConfig, int]) -> dict[str, Any]:
    """One full run (stage one then stage two for both learners) of run index ``i``.

    Args:
        task: ``(config, i)``; every seed of the run is ``task_seed(base_seed, i, role)``.

    Returns:
        a JSON-able dict (deterministic given ``task``), plus ``"_options"`` (the options as
        bytes) and ``"_seconds"`` (wall times), which the caller strips.

    Example:
        >>> import tempfile
        >>> cfg = PlayworldConfig(seeds=1, max_skills=1, babbling_episodes=1,
        ...                       acquisition_episodes=2, tasks=(1,), task_episodes=2,
        ...                       development_episode_steps=100, episode_step_cap=100,
        ...                       max_option_steps=20, progress=False, out=tempfile.mkdtemp())
        >>> result = run_seed((cfg, 0))
        >>> result["run"], result["development"]["n_skills"]
        (0, 1)
        >>> {learner: len(r["steps"]) for learner, r in result["stage_two"].items()}
        {'q_learning': 2, 'smile': 2}
    """
    cfg, i = task
    roles = ("development", "q_learning", "smile")
    seeds = {role: task_seed(cfg.base_seed, i, k) for k, role in enumerate(roles)}
    t0 = time.perf_counter()
    agent, phases, env = _develop(cfg, seeds["development"])
    t_dev = time.perf_counter() - t0
    options = agent.options
    dev_lengths = [n for ph in phases for n in ph["episode_lengths"]]
    dev_steps = int(sum(ph["primitive_steps"] for ph in phases))
    rec_steps = development_steps(agent.records)
    if rec_steps != dev_steps:  # pragma: no cover (the two counts are of the same steps)
        raise RuntimeError(
            f"development step counts disagree: log {dev_steps}, records {rec_steps}"
        )
    skills = []
    for j, (opt, rec) in enumerate(zip(options, agent.records)):
        skills.append(
            {
                "skill": j + 1,
                "subgoal": opt.subgoal,
                "description": _describe(env, agent, opt.subgoal),
                "prominence": round(float(rec.prominence), 6),
                "initiation_size": int(rec.initiation_size),
                "known_states": (
                    int((~opt.termination).sum()) if opt.termination is not None else None
                ),
                "acquisition_reached": int(rec.steps.get("acquisition_reached", 0)),
                "babbling_phases": int(rec.babbling_phases),
            }
        )
    babbling = [ph for ph in phases if ph["kind"] == "babbling"]
    t1 = time.perf_counter()
    engine = _stage_two_engine(cfg, options)
    stage2 = {
        "q_learning": _stage_two(cfg, None, seeds["q_learning"], engine["used"]),
        "smile": _stage_two(cfg, options, seeds["smile"], engine["used"]),
    }
    t_two = time.perf_counter() - t1
    return {
        "run": i,
        "seeds": seeds,
        "development": {
            "episodes": len(dev_lengths),
            "primitive_steps": dev_steps,
            "n_skills": len(options),
            "flattened": bool(agent.flattened),
            "iterations": len(agent.records),
            "babbling_phases": len(babbling),
            "skills": skills,
            "babbling_events": [
                {
                    "phase": k + 1,
                    "iteration": ph["iteration"],
                    "skills": ph["skills"],
                    "primitive_steps": ph["primitive_steps"],
                    "counts": _event_counts(ph["events"]),
                }
                for k, ph in enumerate(babbling)
            ],
            "fig5_timelines": {
                str(k): [list(e) for e in babbling[k - 1]["events"]]
                for k in cfg.fig5_phases
                if k <= len(babbling)
            },
            "episode_lengths": dev_lengths,
        },
        "stage_two": stage2,
        "engines": {
            "development": {
                "requested": cfg.engine,
                "used": "python",
                "phases": {
                    phase: "python"
                    for phase in sorted({p for r in agent.records for p in r.engines})
                },
                "reason": STAGE_ONE_PYTHON,
            },
            "tasks": engine,
        },
        "_options": options.to_bytes(),
        "_seconds": {"development": t_dev, "stage_two": t_two},
    }


# --- analysis ------------------------------------------------------------------------------------
def _crossover(smile_cum: np.ndarray, q_cum: np.ndarray) -> int | None:
    """1-based stage-two episode after which SMILe's total is first below Q-learning's."""
    below = np.flatnonzero(smile_cum < q_cum)
    return None if below.size == 0 else int(below[0]) + 1


def analyse(cfg: PlayworldConfig, runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per-seed and aggregate numbers of Fig. 6 / 7 from the runs of :func:`run_seed`."""
    n_task = cfg.task_episodes
    per_seed = []
    for r in runs:
        q = np.asarray(r["stage_two"]["q_learning"]["steps"], dtype=np.int64)
        s = np.asarray(r["stage_two"]["smile"]["steps"], dtype=np.int64)
        dev = int(r["development"]["primitive_steps"])
        q_cum = np.cumsum(q)
        s_cum = dev + np.cumsum(s)
        cross = _crossover(s_cum, q_cum)
        stays = cross is not None and bool(np.all(s_cum[cross - 1 :] < q_cum[cross - 1 :]))
        tasks = {}
        for k, task in enumerate(cfg.tasks):
            sl = slice(k * n_task, (k + 1) * n_task)
            tail = slice(max(k * n_task, (k + 1) * n_task - 100), (k + 1) * n_task)
            tasks[str(task)] = {
                learner: {
                    "steps": int(np.sum(arr[sl])),
                    "mean_steps_last_100": float(np.mean(arr[tail])),
                    "success_rate": float(
                        np.mean(r["stage_two"][learner]["success"][sl.start : sl.stop])
                    ),
                    "capped_episodes": int(
                        np.sum(~np.asarray(r["stage_two"][learner]["success"][sl], dtype=bool))
                    ),
                }
                for learner, arr in (("q_learning", q), ("smile", s))
            }
        per_seed.append(
            {
                "run": r["run"],
                "development_episodes": r["development"]["episodes"],
                "development_steps": dev,
                "n_skills": r["development"]["n_skills"],
                "flattened": r["development"]["flattened"],
                "q_total": int(q_cum[-1]),
                "smile_stage_two_total": int(s_cum[-1] - dev),
                "smile_total": int(s_cum[-1]),
                "final_ratio_q_over_smile": float(q_cum[-1] / s_cum[-1]),
                "final_difference_q_minus_smile": int(q_cum[-1] - s_cum[-1]),
                "crossover_episode": cross,
                "crossover_task": None if cross is None else cfg.tasks[(cross - 1) // n_task],
                "stays_below_after_crossover": stays,
                "tasks": tasks,
            }
        )
    agg: dict[str, Any] = {}
    for key in (
        "development_episodes",
        "development_steps",
        "n_skills",
        "q_total",
        "smile_stage_two_total",
        "smile_total",
        "final_ratio_q_over_smile",
    ):
        agg[key] = seed_stat([p[key] for p in per_seed], seed=cfg.base_seed)
    crosses = [p["crossover_episode"] for p in per_seed]
    agg["crossover_episode"] = {
        "per_seed": crosses,
        "seeds_with_crossover": sum(c is not None for c in crosses),
        "median": None
        if any(c is None for c in crosses)
        else float(np.median(np.asarray(crosses, dtype=np.float64))),
        "per_seed_task": [p["crossover_task"] for p in per_seed],
    }
    agg["tasks"] = {
        str(task): {
            learner: {
                key: seed_stat([p["tasks"][str(task)][learner][key] for p in per_seed], 0)
                for key in ("steps", "mean_steps_last_100", "capped_episodes")
            }
            for learner in LEARNERS
        }
        for task in cfg.tasks
    }
    # event counts per babbling phase, over seeds
    n_ph = max(len(r["development"]["babbling_events"]) for r in runs)
    ev_table = []
    for k in range(n_ph):
        rows = [
            r["development"]["babbling_events"][k]
            for r in runs
            if k < len(r["development"]["babbling_events"])
        ]
        ev_table.append(
            {
                "phase": k + 1,
                "seeds": len(rows),
                "mean_skills": float(np.mean([row["skills"] for row in rows])),
                "mean_counts": {
                    ev: float(np.mean([row["counts"].get(ev, 0) for row in rows]))
                    for ev in EVENT_NAMES
                },
            }
        )
    agg["babbling_event_counts"] = ev_table
    return {"per_seed": per_seed, "aggregate": agg}


# --- figures -------------------------------------------------------------------------------------
def _smooth_blocks(x: np.ndarray, window: int, block: int) -> np.ndarray:
    """Trailing moving average of ``x`` (last axis), restarted at every task boundary."""
    out = np.empty(x.shape, dtype=np.float64)
    for start in range(0, x.shape[-1], block):
        seg = x[..., start : start + block].astype(np.float64)
        c = np.cumsum(seg, axis=-1)
        n = np.arange(1, seg.shape[-1] + 1)
        w = np.minimum(n, window)
        shifted = np.zeros_like(c)
        shifted[..., window:] = c[..., :-window] if seg.shape[-1] > window else 0.0
        out[..., start : start + block] = (c - shifted) / w
    return out


def _task_lines(ax: Any, cfg: PlayworldConfig, offset: float = 0.0, label: bool = True) -> None:
    for k, task in enumerate(cfg.tasks):
        x0 = offset + k * cfg.task_episodes
        if k:
            ax.axvline(x0, color="0.6", lw=0.8, ls="--")
        if label:
            ax.text(
                x0 + cfg.task_episodes / 2,
                1.0,
                f"Task {task}",
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="bottom",
                fontsize=8,
            )


def _plot(cfg: PlayworldConfig, runs: Sequence[dict[str, Any]], out: Path) -> list[str]:
    plt = pyplot()

    written = []
    # Fig. 5: event timelines of the first and fifth babbling phase of run 0
    r0 = runs[0]["development"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 4.6), sharex=False)
    for ax, k in zip(axes, cfg.fig5_phases):
        tl = r0["fig5_timelines"].get(str(k))
        if tl is None:
            ax.set_title(f"babbling phase {k}: not reached ({r0['babbling_phases']} phases)")
            ax.set_yticks([])
            continue
        info = r0["babbling_events"][k - 1]
        for row, ev in enumerate(EVENT_NAMES):
            ts = [t for t, e in tl if e == ev]
            ax.scatter(ts, [row] * len(ts), marker="|", s=120, color=f"C{row}")
        ax.set_yticks(range(len(EVENT_NAMES)))
        ax.set_yticklabels([f"{ev} ({info['counts'][ev]})" for ev in EVENT_NAMES], fontsize=8)
        ax.set_ylim(-0.7, len(EVENT_NAMES) - 0.3)
        ax.set_xlim(0, max(1, info["primitive_steps"]))
        ax.set_title(
            f"babbling phase {k} (iteration {info['iteration'] + 1}, {info['skills']} skills): "
            f"events over {info['primitive_steps']:,} primitive steps",
            fontsize=9,
        )
        ax.set_xlabel("primitive step in the phase", fontsize=8)
    fig.suptitle("Fig. 5: salient events while babbling (run 0; counts in brackets)", fontsize=10)
    written.append(save_figure(fig, out / "fig5_events.png"))

    # Fig. 6: steps per episode
    n_two = cfg.task_episodes * len(cfg.tasks)
    x = np.arange(1, n_two + 1)
    fig, (ax_d, ax) = plt.subplots(
        1, 2, figsize=(11, 4.2), sharey=True, gridspec_kw={"width_ratios": [1, 3]}
    )
    for r in runs:
        d = np.asarray(r["development"]["episode_lengths"], dtype=np.float64)
        ax_d.plot(np.arange(1, d.size + 1), d, color=_COLORS["smile"], lw=0.5, alpha=0.35)
    ax_d.set_title("stage one: SMILe self-development", fontsize=9)
    ax_d.set_xlabel("development episode", fontsize=8)
    ax_d.set_ylabel("primitive steps per episode", fontsize=8)
    ax_d.set_yscale("log")
    for learner in LEARNERS:
        arr = np.asarray([r["stage_two"][learner]["steps"] for r in runs], dtype=np.float64)
        sm = _smooth_blocks(arr, cfg.smooth, cfg.task_episodes)
        mean = sm.mean(axis=0)
        ax.plot(x, mean, color=_COLORS[learner], lw=1.1, label=_LABELS[learner])
        ax.fill_between(x, sm.min(axis=0), sm.max(axis=0), color=_COLORS[learner], alpha=0.2)
    _task_lines(ax, cfg)
    ax.set_xlabel("stage-two episode", fontsize=8)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(
        f"stage two: mean over {len(runs)} seeds of a {cfg.smooth}-episode moving average "
        "(band: min-max over seeds)",
        fontsize=9,
        pad=14,
    )
    fig.suptitle("Fig. 6: steps per episode", fontsize=10)
    written.append(save_figure(fig, out / "fig6_steps_per_episode.png"))

    # Fig. 7: cumulative steps and their difference
    q = np.cumsum([r["stage_two"]["q_learning"]["steps"] for r in runs], axis=1).astype(float)
    dev = np.asarray([r["development"]["primitive_steps"] for r in runs], dtype=np.float64)
    s = dev[:, None] + np.cumsum([r["stage_two"]["smile"]["steps"] for r in runs], axis=1)
    x0 = np.arange(0, n_two + 1)
    q0 = np.hstack([np.zeros((len(runs), 1)), q])
    s0 = np.hstack([dev[:, None], s])
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for arr, learner in ((q0, "q_learning"), (s0, "smile")):
        ax.plot(x0, arr.mean(axis=0), color=_COLORS[learner], label=_LABELS[learner])
        ax.fill_between(x0, arr.min(axis=0), arr.max(axis=0), color=_COLORS[learner], alpha=0.2)
    ax.set_ylabel("total primitive steps", fontsize=8)
    ax.legend(fontsize=8, loc="upper left")
    _task_lines(ax, cfg)
    ax.set_title(
        "SMILe's total starts at its stage-one steps (episode 0); mean, band min-max over seeds",
        fontsize=9,
        pad=14,
    )
    diff = q0 - s0
    ax2.plot(x0, diff.mean(axis=0), color="k", label="Q-learning - SMILe")
    ax2.fill_between(x0, diff.min(axis=0), diff.max(axis=0), color="0.5", alpha=0.3)
    ax2.axhline(0, color="0.3", lw=0.8)
    _task_lines(ax2, cfg, label=False)
    ax2.set_xlabel("stage-two episode", fontsize=8)
    ax2.set_ylabel("difference of totals", fontsize=8)
    ax2.legend(fontsize=8, loc="upper left")
    fig.suptitle("Fig. 7: total steps of both learners and their difference", fontsize=10)
    written.append(save_figure(fig, out / "fig7_cumulative_steps.png"))
    return written


# --- summary -------------------------------------------------------------------------------------
def _fmt(st: dict[str, Any], digits: int = 0) -> str:
    return ci_cell(st["mean"], st["ci95"], f",.{digits}f")


def _summary(cfg: PlayworldConfig, results: dict[str, Any], runs: Sequence[dict[str, Any]]) -> str:
    agg = results["aggregate"]
    per = results["per_seed"]
    n = len(per)
    cross = agg["crossover_episode"]
    lines = [
        "# Playworld (SMILe §4.2): Fig. 5-7 reproduced",
        "",
        f"{n} seeds (base seed {cfg.base_seed}); mean [95% bootstrap CI over seeds].",
        "",
        "| quantity | paper | ours |",
        "|---|---|---|",
        f"| self-development episodes | about 2,100 | {_fmt(agg['development_episodes'])} |",
        f"| self-development primitive steps | about 250,000 | {_fmt(agg['development_steps'])} |",
        f"| skills | 6 | {_fmt(agg['n_skills'], 1)} (cap {cfg.max_skills}; flattened before "
        f"the cap in {sum(p['flattened'] for p in per)}/{n} seeds) |",
        f"| SMILe total (incl. stage one) below Q-learning's | during task 1 | "
        f"{cross['seeds_with_crossover']}/{n} seeds; episodes {cross['per_seed']} "
        f"(tasks {cross['per_seed_task']}) |",
        f"| Q-learning total / SMILe total at the end | almost 2 | "
        f"{_fmt(agg['final_ratio_q_over_smile'], 2)} |",
        f"| Q-learning total steps | - | {_fmt(agg['q_total'])} |",
        f"| SMILe total steps (stage one + two) | - | {_fmt(agg['smile_total'])} |",
        f"| SMILe stage-two steps | - | {_fmt(agg['smile_stage_two_total'])} |",
        "",
        "## Stage two per task (primitive steps summed over the task's episodes)",
        "",
    ]
    rows = []
    for task in cfg.tasks:
        q, s = (agg["tasks"][str(task)][learner] for learner in LEARNERS)
        steps = [_fmt(q["steps"]), _fmt(s["steps"])]
        last = [_fmt(q["mean_steps_last_100"], 1), _fmt(s["mean_steps_last_100"], 1)]
        capped = f"{q['capped_episodes']['mean']:.1f} / {s['capped_episodes']['mean']:.1f}"
        rows.append([task, *steps, *last, capped])
    header = ["task", "Q-learning steps", "SMILe steps", "Q-learning last-100 mean"]
    header += [
        "SMILe last-100 mean",
        f"capped episodes ({cfg.episode_step_cap:,} steps), Q / SMILe",
    ]
    lines += [*table(header, rows), "", "## Per seed", ""]
    rows = []
    for p in per:
        c = p["crossover_episode"]
        dev = [f"{p[k]:,}" for k in ("development_episodes", "development_steps")]
        totals = [f"{p[k]:,}" for k in ("q_total", "smile_total")]
        crossover = "none" if c is None else f"{c} ({p['crossover_task']})"
        ratio = f"{p['final_ratio_q_over_smile']:.2f}"
        rows.append([p["run"], *dev, p["n_skills"], *totals, ratio, crossover])
    header = ["run", "dev episodes", "dev steps", "skills", "Q total", "SMILe total", "ratio"]
    lines += table([*header, "crossover episode (task)"], rows)
    lines += ["", "## Skills (subgoals) of each seed", ""]
    for r in runs:
        lines.append(f"- run {r['run']}:")
        for sk in r["development"]["skills"]:
            lines.append(f"  {sk['skill']}. {sk['description']}")
    lines += ["", "## Events per babbling phase (mean over seeds; Fig. 5 shows run 0)", ""]
    rows = [
        [row["phase"], row["seeds"], f"{row['mean_skills']:.1f}"]
        + [f"{row['mean_counts'][ev]:.1f}" for ev in EVENT_NAMES]
        for row in agg["babbling_event_counts"]
    ]
    lines += table(["phase", "seeds", "skills", *EVENT_NAMES], rows)
    lines += [
        "",
        "## Protocol (choices that are ours)",
        "",
        f"- Stage one: SMILe defaults except acquisition episodes of at most "
        f"{cfg.acquisition_episode_steps} decisions (= the {cfg.development_episode_steps}-step "
        f"TimeLimit) and option executions cut at {cfg.max_option_steps} primitive steps; "
        f"{cfg.babbling_episodes} babbling episodes and {cfg.acquisition_episodes} acquisition "
        f"episodes per phase; cap of {cfg.max_skills} skills; option rule "
        f"`{cfg.option_rule}` ('learned': an option starts and runs only in states where its "
        "acquisition learned a positive value, and stops elsewhere; 'smile': SMILe's options "
        "as they are).",
        f"- Stage two: tasks {list(cfg.tasks)}, {cfg.task_episodes} episodes each, reward "
        "switched with `set_task` without restarting; alpha "
        f"{cfg.learning_rate}, epsilon {cfg.exploration_rate}, gamma {cfg.gamma}; episodes "
        f"capped at {cfg.episode_step_cap:,} primitive steps.",
        "- Steps are primitive steps everywhere (an option counts its primitive steps); "
        "development episodes are every episode the env ran in stage one (babbling and "
        "acquisition).",
        "",
    ]
    return "\n".join(lines)


# --- entry points --------------------------------------------------------------------------------
def run(cfg: PlayworldConfig) -> dict[str, Any]:
    """Run the experiment and write every output to ``cfg.out``.

    Args:
        cfg: the configuration.

    Returns:
        the content of ``results.json``.

    Raises:
        ValueError: an invalid configuration value.

    Example:
        >>> import os, tempfile
        >>> cfg = PlayworldConfig(seeds=1, max_skills=1, babbling_episodes=1,
        ...                       acquisition_episodes=2, tasks=(1,), task_episodes=2,
        ...                       development_episode_steps=100, episode_step_cap=100,
        ...                       max_option_steps=20, progress=False, out=tempfile.mkdtemp())
        >>> results = run(cfg)
        >>> results["experiment"], len(results["runs"]), results["config"]["tasks"]
        ('playworld', 1, (1,))
        >>> sorted(os.listdir(cfg.out))  # doctest: +NORMALIZE_WHITESPACE
        ['curves.npz', 'fig5_events.png', 'fig5_timelines.json', 'fig6_steps_per_episode.png',
         'fig7_cumulative_steps.png', 'results.json', 'seed_0', 'summary.md', 'timing.json']
    """
    cfg.validate()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    runs = run_tasks(
        run_seed,
        [(cfg, i) for i in range(cfg.seeds)],
        jobs=cfg.jobs,
        desc="playworld runs",
        progress=cfg.progress,
        chunksize=1,
    )
    seconds = []
    for r in runs:
        d = out / f"seed_{r['run']}"
        d.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(d / "options.zip", r.pop("_options"))
        seconds.append(r.pop("_seconds"))
    analysis = analyse(cfg, runs)
    cfg_dict = results_config(cfg, ("jobs", "out", "progress"))
    results = {
        "experiment": "playworld",
        "paper": PAPER,
        "config": cfg_dict,
        **analysis,
        "runs": [
            {
                "run": r["run"],
                "seeds": r["seeds"],
                "development": {
                    k: v
                    for k, v in r["development"].items()
                    if k not in ("episode_lengths", "fig5_timelines")
                },
                "stage_two_success_rate": {
                    learner: float(np.mean(r["stage_two"][learner]["success"]))
                    for learner in LEARNERS
                },
                "engines": r["engines"],
            }
            for r in runs
        ],
    }
    write_json(out / "results.json", results, newline=True)
    timelines = {str(r["run"]): r["development"]["fig5_timelines"] for r in runs}
    write_json(out / "fig5_timelines.json", timelines, indent=None, newline=True)
    arrays: dict[str, np.ndarray] = {
        "development_steps": np.asarray([r["development"]["primitive_steps"] for r in runs]),
    }
    for learner in LEARNERS:
        arrays[f"{learner}_steps"] = np.asarray(
            [r["stage_two"][learner]["steps"] for r in runs], dtype=np.int32
        )
    for r in runs:
        arrays[f"development_episode_lengths_{r['run']}"] = np.asarray(
            r["development"]["episode_lengths"], dtype=np.int32
        )
    np.savez_compressed(out / "curves.npz", **arrays)  # type: ignore[arg-type]
    _plot(cfg, runs, out)
    write_text(out / "summary.md", _summary(cfg, results, runs))
    timing = {
        "wall_seconds": time.perf_counter() - t0,
        "jobs": check_jobs(cfg.jobs),
        "per_run": seconds,
    }
    write_json(out / "timing.json", timing, newline=True)
    return results


def _skills_arg(text: str) -> int | None:
    if text.lower() in ("none", "0"):
        return None
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a positive integer or 'none', got {text!r}"
        ) from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer or 'none', got {text!r}")
    return v


def _tasks_arg(text: str) -> tuple[int, ...]:
    try:
        tasks = tuple(int(t) for t in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated tasks among 1..5, got {text!r}"
        ) from None
    if not tasks or any(t not in (1, 2, 3, 4, 5) for t in tasks):
        raise argparse.ArgumentTypeError(f"expected comma-separated tasks among 1..5, got {text!r}")
    return tasks


def add_cli(subparsers: Any) -> None:
    """Register ``smile-sb3 reproduce playworld``.

    Args:
        subparsers: the object ``argparse.ArgumentParser.add_subparsers()`` returns (the
            ``reproduce`` command's); the parsed namespace's ``func`` runs :func:`run`.

    Example:
        >>> parser = argparse.ArgumentParser(prog="smile-sb3 reproduce")
        >>> add_cli(parser.add_subparsers())
        >>> args = parser.parse_args(["playworld", "--seeds", "2", "--max-skills", "none",
        ...                           "--tasks", "1,3", "--out", "runs/pw", "--no-progress"])
        >>> args.seeds, args.max_skills, args.tasks, args.out, args.task_episodes
        (2, None, (1, 3), 'runs/pw', 1000)
    """
    from smile_sb3._cli_common import _nonneg_int, _positive_int

    p = subparsers.add_parser(
        "playworld",
        help="Playworld: self-development, then tasks 1-5 (paper Fig. 5-7)",
        description="Reproduce SMILe §4.2: SMILe self-development on the Playworld, then "
        "Q-learning with primitives vs Q-learning with the SMILe options on tasks 1-5 in turn. "
        "Writes results.json, summary.md and fig5/6/7 PNGs to --out.",
    )
    pos = {"type": _positive_int}
    # the fields with an option, in the order of --help, and how each is parsed (the help: the
    # field's docstring)
    cli: dict[str, dict[str, Any]] = {
        "seeds": pos,
        "jobs": {},
        "out": {},
        "base_seed": {"type": _nonneg_int},
        "max_skills": {"type": _skills_arg, "metavar": "N|none"},
        "tasks": {"type": _tasks_arg, "metavar": "1,2,3,4,5"},
        "task_episodes": pos,
        "episode_step_cap": pos,
        "development_episode_steps": pos,
        "babbling_episodes": pos,
        "acquisition_episodes": pos,
        "acquisition_episode_steps": pos,
        "max_option_steps": pos,
        "option_rule": {"choices": ("smile", "learned")},
        "subgoal_rule": {"choices": tuple(r for r in SUBGOAL_RULES if r != "hallways")},
        "interrupt": {},
        "intra_option": {},
        "tie_break": CHOICES["tie_break"],
        "paper_literal": {},
        "engine": CHOICES["engine"],
    }
    add_dataclass_args(p, PlayworldConfig, only=cli, overrides=cli)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_cli)


def _run_cli(args: argparse.Namespace) -> int:
    from smile_sb3._cli_common import CLIError

    if args.jobs < 0:
        raise CLIError(f"--jobs must be >= 0 (0 = all CPUs), got {args.jobs}")
    cfg = dataclass_from_args(PlayworldConfig, args, progress=not args.no_progress)
    results = run(cfg)
    agg = results["aggregate"]
    print(
        f"development: {agg['development_episodes']['mean']:,.0f} episodes, "
        f"{agg['development_steps']['mean']:,.0f} primitive steps, "
        f"{agg['n_skills']['mean']:.1f} skills (mean of {cfg.seeds} seeds)"
    )
    print(
        f"totals: Q-learning {agg['q_total']['mean']:,.0f}, SMILe {agg['smile_total']['mean']:,.0f}"
        f", ratio {agg['final_ratio_q_over_smile']['mean']:.2f}; crossover episodes "
        f"{agg['crossover_episode']['per_seed']}"
    )
    print(f"wrote {Path(cfg.out) / 'results.json'}, summary.md and figures")
    return 0
