"""Four-Room, SMILe §4.1: Table 1 (learning steps over random goals), Fig. 3 (subgoal density).

The Table 1 protocol (paper §4.1; `shared/ENVIRONMENTS.md`), run on
:mod:`~smile_sb3.experiments.protocol`:

1. *Development.* Per development seed, SMILe develops ``skills`` (4) options on the task-free
   Four-Room; the *Random* baseline learns options to ``skills`` distinct random goal states with
   SMILe's own acquisition (``SMILe.acquire``: the same procedure, budget and initiation-set
   rule, no babbling), added in sequence so that a later option can call the earlier ones.
2. *Tasks.* ``goals`` goal states, drawn once and shared by every method and seed. Per seed, goal
   and method (Q-learning with primitives; with primitives + the Random options; with primitives
   + the SMILe options) a fresh task learner learns from scratch for ``episodes`` (100) episodes
   from the start corner; the cost is the sum of its primitive steps. ``--paper-literal``: the
   paper's SMDP Q-learning with random ties and, with ``option_termination="auto"``, options
   that stop only at their subgoal (``benchmarks/results/four_room_paper_literal``; the
   defaults: ``benchmarks/results/four_room``). ``--engine`` runs both stages on the compiled
   engine (the default) or the Python reference; ``results.json``'s ``engines`` says which ran.
3. *Report.* Per seed the mean and max over goals; the mean over seeds with a 95% bootstrap CI
   across seeds, beside the paper's numbers, and the ratios to Q-learning; Fig. 3 (subgoal
   density over ``density_runs`` development runs), learning curves, and the exact diffusion
   time (Machado et al. 2017) of each option set.

Every task is seeded by what it is (``task_seed``), so results are identical whatever ``jobs``.

Command line::

    smile-sb3 reproduce four-room --goals 1000 --seeds 5 --jobs 2 --out runs/four_room
"""

from __future__ import annotations

import json
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments.protocol import (
    compiled_task,
    develop,
    develop_random,
    develop_smile,
    development_engines,
    diffusion_of,
    draw_goals,
    goal_world,
    learn_goal,
    learn_goal_compiled,
    run_goal_tasks,
    task_engine,
)
from smile_sb3.experiments.report import (
    cell_text,
    ci_cell,
    ci_cells,
    grid_panel,
    pyplot,
    save_figure,
    table,
    write_outputs,
)
from smile_sb3.experiments.runner import start
from smile_sb3.experiments.settings import (
    KEY_BOOT,
    KEY_TASK,
    METHODS,
    DiffusionSettings,
    FigureSettings,
    ProtocolSettings,
    RunSettings,
    add_config_parser,
    check_engine,
    check_ints,
    check_jobs,
    dataclass_from_args,
    option_termination_argument,
    results_config,
    with_defaults,
)
from smile_sb3.experiments.stats import summarise as summarise_methods
from smile_sb3.experiments.worlds import four_room_only
from smile_sb3.options import atomic_write_bytes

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

_KEY_TASK = KEY_TASK  # the seed key of the tasks (benchmarks/bench_learners.py reads it)


@dataclass
@with_defaults(out="runs/four_room")
class FourRoomConfig(ProtocolSettings, RunSettings, FigureSettings, DiffusionSettings):
    """Configuration of the Four-Room Table 1 / Fig. 3 experiment (defaults: see module doc).

    Composed of the protocol's settings (:mod:`smile_sb3.experiments.settings`); its own field is
    ``density_runs``.
    """

    FIELD_ORDER: ClassVar[tuple[str, ...]] = (
        *("goals", "seeds", "seed", "jobs", "out", "episodes", "step_cap", "learning_rate"),
        *("exploration_rate", "interrupt", "intra_option", "tie_break", "paper_literal", "gamma"),
        *("goal_set", "skills", "density_runs", "map", "failure_prob", "dev_episode_steps"),
        *("max_option_steps", "babbling_episodes", "acquisition_episodes"),
        *("acquisition_episode_steps", "acquisition_start_walk", "initiation_coverage"),
        *("acquisition_start", "initiation", "interest_gamma", "local_interest"),
        *("option_termination", "subgoal_rule", "smile_kwargs", "diffusion", "figures"),
        *("progress", "engine"),
    )
    """The order of the command-line options and of ``results.json``'s ``config``."""

    density_runs: int = 0
    """SMILe development runs drawn in Fig. 3 (0: as many as --seeds; the paper's figure and
    benchmarks/results: 100); the first `seeds` of them give the options"""

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        super().validate()
        check_ints(self, ("density_runs",), 0)
        check_jobs(self.jobs)
        check_engine(self.engine)

    @property
    def resolved_option_termination(self) -> str:
        """Deprecated: ``option_termination`` with ``"auto"`` resolved.

        The experiments pass :func:`~smile_sb3.experiments.settings.option_termination_argument`
        to SMILe, which resolves its own default (``"learned"`` with the tabular learner).
        """
        warnings.warn(
            "FourRoomConfig.resolved_option_termination is deprecated: SMILe resolves its "
            "default; see smile_sb3.experiments.settings.option_termination_argument",
            DeprecationWarning,
            stacklevel=2,
        )
        return option_termination_argument(self.option_termination, self.paper_literal) or (
            "learned"
        )

    def results_config(self) -> dict[str, Any]:
        """The fields that determine the results (``jobs``, ``out``, ``progress`` do not)."""
        return results_config(self, ("jobs", "out", "progress", "figures"))

    @classmethod
    def of_map(
        cls,
        source: Any,
        map_name: str,
        seed: int,
        skills: int,
        fixed: Mapping[str, Any],
        overrides: Mapping[str, Any],
    ) -> FourRoomConfig:
        """The Table 1 configuration of one map of an experiment that runs the protocol on
        several (``source``: its goals, budget, ``engine`` and ``four_room_kwargs``), with no
        progress bars nor figures; ``fixed``, then ``source.four_room_kwargs``, then
        ``overrides`` replace fields, in that order."""
        same = ("goals", "seeds", "episodes", "babbling_episodes", "acquisition_episodes", "engine")
        kw = {k: getattr(source, k) for k in same}
        kw.update(seed=seed, skills=skills, map=map_name, progress=False, figures=False)
        return cls(**{**kw, **fixed, **source.four_room_kwargs, **overrides})


# --- aggregation -------------------------------------------------------------------------------
def summarise(totals: np.ndarray, seed: int) -> dict[str, Any]:
    """Table 1 numbers from ``totals`` of shape ``(n_methods, n_seeds, n_goals)``.

    Per development seed: mean and max over goals; then the mean over seeds with a 95%
    bootstrap CI across seeds. Ratios are per seed (method / Q-learning), then the same
    (:func:`smile_sb3.experiments.stats.summarise`, laid out with the paper's numbers).
    """
    rows = summarise_methods({m: totals[mi] for mi, m in enumerate(METHODS)}, seed, KEY_BOOT)
    out: dict[str, Any] = {"methods": {}, "ratios": {}}
    for mi, m in enumerate(METHODS):
        r = rows[m]
        out["methods"][m] = {
            **{k: r[k] for k in ("mean", "mean_ci", "max", "max_ci")},
            "max_over_all_seeds": max(r["per_seed_max"]),
            "median": float(np.median(totals[mi])),
            "per_seed_mean": r["per_seed_mean"],
            "per_seed_max": r["per_seed_max"],
            "paper_mean": PAPER_TABLE1[m][0],
            "paper_max": PAPER_TABLE1[m][1],
        }
    for m in METHODS[1:]:
        r = rows[m]
        out["ratios"][m] = {
            **{k: r[f"ratio_{k}"] for k in ("mean", "mean_ci", "max", "max_ci")},
            "paper_mean": PAPER_TABLE1[m][0] / PAPER_TABLE1["q_learning"][0],
            "paper_max": PAPER_TABLE1[m][1] / PAPER_TABLE1["q_learning"][1],
            "per_goal_win_rate": r["win_rate"],
        }
    return out


MEAN_MAX = ("mean", "max")


def _e4(x: float) -> str:
    return f"{x / 1e4:.3f}e4"


def format_table(results: dict[str, Any]) -> str:
    """The markdown Table 1 (ours with 95% CIs beside the paper's) and the ratio table."""
    s, cfg = results["summary"], results["config"]
    ours = [
        [METHOD_LABELS[m], *ci_cells(r, MEAN_MAX, _e4), _e4(r["paper_mean"]), _e4(r["paper_max"])]
        for m, r in s["methods"].items()
    ]
    ratios = []
    for m in ("smile", "random"):
        r, label = s["ratios"][m], f"{METHOD_LABELS[m].split(' ')[0]} / Q-Learning"
        paper = [f"{r['paper_mean']:.3f}", f"{r['paper_max']:.3f}"]
        ratios.append(
            [label, *ci_cells(r, MEAN_MAX), *paper, f"{100 * r['per_goal_win_rate']:.1f}%"]
        )
    columns = ["Mean (ours)", "Max (ours)", "Mean (paper)", "Max (paper)"]
    lines = [
        f"Table 1 (Four-Room, {cfg['goals']} random goals, sum of primitive steps over the first "
        f"{cfg['episodes']} episodes; ours: mean over {cfg['seeds']} development seeds "
        "[95% bootstrap CI across seeds])",
        "",
        *table(["Algorithm", *columns], ours),
        "",
        *table(["Ratio", *columns, "goals where better"], ratios),
    ]
    dt = results.get("diffusion_time")
    if dt:
        lines += [
            "",
            "Diffusion time (Machado et al. 2017; exact; uniform random policy over available "
            "actions; mean over development seeds [min, max])",
            "",
        ]
        rows = []
        for m in METHODS:
            xs = [np.asarray(dt[m][unit]) for unit in ("primitive", "decisions")]
            rows.append(
                [METHOD_LABELS[m], *(ci_cell(x.mean(), [x.min(), x.max()], ".4g") for x in xs)]
            )
        lines += table(["Option set", "primitive steps", "decisions"], rows)
    return "\n".join(lines) + "\n"


# --- figures -----------------------------------------------------------------------------------
def subgoal_counts(cfg: FourRoomConfig, subgoals: list[list[int]]) -> np.ndarray:
    """How often each state was the subgoal of each iteration: shape ``(skills, n_states)``."""
    counts = np.zeros((cfg.skills, FourRoomEnv(cfg.map).n_states), dtype=np.int64)
    for sg in subgoals:
        for k, s in enumerate(sg):
            counts[k, s] += 1
    return counts


def plot_subgoal_density(cfg: FourRoomConfig, subgoals: list[list[int]], path: Path) -> np.ndarray:
    """Fig. 3: how often each state was chosen as a subgoal over the development runs.

    Draws the total count on the map and one small panel per iteration; returns the counts,
    shape ``(skills, n_states)``.
    """
    plt = pyplot()

    env = FourRoomEnv(cfg.map, cfg.failure_prob)
    counts = subgoal_counts(cfg, subgoals)
    n_runs = len(subgoals)
    fig = plt.figure(figsize=(11, 5.2))
    gs = fig.add_gridspec(
        2, 2 + (cfg.skills + 1) // 2, width_ratios=[2, 2] + [1.2] * ((cfg.skills + 1) // 2)
    )
    ax = fig.add_subplot(gs[:, :2])
    total = counts.sum(axis=0)
    img = env.grid_values(total / max(n_runs, 1))
    title = (
        f"Fig. 3: subgoals chosen by SMILe, {n_runs} runs x {cfg.skills} skills "
        "(numbers: counts; S: start)"
    )
    im = grid_panel(ax, env, total / max(n_runs, 1), title, fontsize=9)
    for s in range(env.n_states):
        if total[s] > 0:
            r, c = env.cell(s)
            cell_text(ax, c, r, str(total[s]), img[r, c] < 0.5 * np.nanmax(img))
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03, label="subgoals per development run")
    for k in range(cfg.skills):
        grid_panel(fig.add_subplot(gs[k % 2, 2 + k // 2]), env, counts[k], f"skill {k + 1}")
    save_figure(fig, path)
    return counts


def plot_learning_curves(curves: dict[str, Any], episodes: int, path: Path) -> None:
    """Steps per episode (mean over goals and seeds, band: 25-75% of goals) per method."""
    plt = pyplot()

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
    save_figure(fig, path)


# --- the experiment ----------------------------------------------------------------------------
def run(cfg: FourRoomConfig) -> dict[str, Any]:
    """Run the whole protocol; write ``results.json``, ``table.md``, figures and option files.

    ``results.json`` depends on the configuration only (the same bytes for every run and every
    ``--jobs``); wall times and throughput go to ``timing.json``.

    Returns:
        the results dict (also in ``results.json``).
    """
    four_room_only(cfg.map, "reproduce four-room")
    t_start, out, backend = start(cfg)
    jobs = backend.jobs
    # 1. development (SMILe: max(seeds, density_runs) runs; Random: seeds runs)
    n_smile = max(cfg.seeds, cfg.density_runs)
    dev_tasks = [("smile", cfg, d, False) for d in range(n_smile)]
    dev_tasks += [("random", cfg, d, False) for d in range(cfg.seeds)]
    dev = backend.map(develop, dev_tasks, desc="development", chunksize=1)
    smile_dev = dev[:n_smile]
    random_dev = dev[n_smile:]
    t_dev = time.perf_counter()
    option_bytes = {
        "smile": [d["options"] for d in smile_dev[: cfg.seeds]],
        "random": [d["options"] for d in random_dev],
    }
    for m, blobs in option_bytes.items():
        for d, hx in enumerate(blobs):
            atomic_write_bytes(out / "options" / f"{m}_dev{d}.zip", bytes.fromhex(hx))
    # 2. tasks
    goals = draw_goals(cfg).tolist()
    sets = {(m, d): hx for m, blobs in option_bytes.items() for d, hx in enumerate(blobs)}
    engine = task_engine(cfg.engine, cfg, sets.values(), "four-room")
    tasks = [
        (cfg, None if mi == 0 else (METHODS[mi], d), gi, d, mi)
        for d in range(cfg.seeds)
        for gi in range(cfg.goals)
        for mi in range(3)
    ]
    res = run_goal_tasks(backend, tasks, sets, {cfg.map: goals}, {cfg.map: engine["used"]})
    t_tasks = time.perf_counter()
    totals = np.zeros((3, cfg.seeds, cfg.goals), dtype=np.int64)
    lengths = np.zeros((3, cfg.seeds, cfg.goals, cfg.episodes), dtype=np.int64)
    truncated = np.zeros((3, cfg.seeds, cfg.goals), dtype=np.int64)
    decisions = np.zeros((3, cfg.seeds, cfg.goals), dtype=np.int64)
    for (_, _, gi, d, mi), r in zip(tasks, res):
        totals[mi, d, gi] = r["steps"]
        lengths[mi, d, gi] = r["lengths"]
        truncated[mi, d, gi] = r["truncated"]
        decisions[mi, d, gi] = r["decisions"]
    task_steps = int(totals.sum())
    # 3. diffusion times
    diffusion: dict[str, Any] = {}
    if cfg.diffusion:
        every = [None, *option_bytes["random"], *option_bytes["smile"]]
        base, *rest = diffusion_of(cfg, every, backend)
        diffusion["q_learning"] = {u: [v] * cfg.seeds for u, v in base.items()}
        for k, m in enumerate(("random", "smile")):
            chunk = rest[k * cfg.seeds : (k + 1) * cfg.seeds]
            diffusion[m] = {u: [dt[u] for dt in chunk] for u in ("primitive", "decisions")}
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
        "engines": {
            "development": development_engines(cfg.engine, dev, "four-room"),
            "tasks": engine,
        },
        "goals": goals,
        "development": {
            m: [{k: v for k, v in d.items() if k != "options"} for d in runs]
            for m, runs in (("smile", smile_dev), ("random", random_dev))
        },
        "subgoal_cells": {
            m: [[list(env.cell(s)) for s in d["subgoals"]] for d in runs]
            for m, runs in (("smile", smile_dev[: cfg.seeds]), ("random", random_dev))
        },
        "summary": summarise(totals.astype(np.float64), cfg.seed),
        "totals": {m: totals[mi].tolist() for mi, m in enumerate(METHODS)},
        "truncated_episodes": {m: int(truncated[mi].sum()) for mi, m in enumerate(METHODS)},
        "decisions_mean": {m: float(decisions[mi].mean()) for mi, m in enumerate(METHODS)},
        "curves": curves,
        "diffusion_time": diffusion,
    }
    subgoals = [d["subgoals"] for d in smile_dev]
    results["subgoal_density"] = subgoal_counts(cfg, subgoals).tolist()
    if cfg.figures:
        plot_subgoal_density(cfg, subgoals, out / "fig3_subgoal_density.png")
        plot_learning_curves(curves, cfg.episodes, out / "learning_curves.png")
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
    write_outputs(out, results, timing, format_table(results), newline=True)
    del results["timing"]  # the results are results.json's (wall times: timing.json)
    return results


# --- command line ------------------------------------------------------------------------------
def add_cli(subparsers: Any) -> None:
    """Register ``smile-sb3 reproduce four-room``."""
    add_config_parser(
        subparsers,
        FourRoomConfig,
        _run_cli,
        "four-room",
        help="Four-Room Table 1 and Fig. 3 (SMILe §4.1)",
        description="Reproduce SMILe's Four-Room experiment: develop options (SMILe and random "
        "goals), learn many random goals with Q-learning with primitives / random options / "
        "SMILe options, and write results.json, timing.json, table.md and PNG figures to --out.",
    )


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
    four_room_only(cfg.map, "reproduce four-room")
    cfg.validate()
    print(phase_runs(cfg), flush=True)
    results = run(cfg)
    print(format_table(results), end="")
    t = json.loads((Path(cfg.out) / "timing.json").read_text())
    print(
        f"\nwall time {t['wall_s']:.1f} s with {t['jobs']} jobs, "
        f"{results['engines']['development']['used']} development, "
        f"{results['engines']['tasks']['used']} task learners; "
        f"{t['task_primitive_steps']:,} task primitive steps "
        f"({t['task_primitive_steps_per_s']:,.0f}/s)"
    )
    print(f"wrote {Path(cfg.out) / 'results.json'}, table.md and figures")
    return 0
