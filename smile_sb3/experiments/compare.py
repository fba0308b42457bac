"""Head to head: SMILe's subgoals against the other subgoal-discovery rules of the field.

``smile-sb3 reproduce compare`` runs, on the same worlds, with the same babbling model, the same
skill acquisition and the same task learners, every rule of :mod:`smile_sb3.discovery`
(``smile``, ``betweenness``, ``eigenoptions``, ``covering``, ``random`` and the Four-Room oracle
``hallways``), so that the subgoal choice is the only difference:

1. *Development.* For each map, rule and development seed, ``SMILe(subgoal_rule=rule)`` develops
   ``skills`` options on the task-free Four-Room, exactly as the Table 1 protocol's SMILe does
   (:func:`smile_sb3.experiments.four_room.develop_smile`, same seeds: the ``smile`` rule's
   option sets are Table 1's).
2. *Tasks* (the Table 1 protocol): the same ``goals`` random goals for every rule; for each
   learner preset (``recommended``: interruption + intra-option learning + primitive-first ties;
   ``paper-literal``: SMDP Q-learning, random ties), development seed, goal and method (Q-learning
   on primitives, or primitives + a rule's options) a fresh learner learns ``episodes`` episodes;
   the sum of primitive steps is the cost. Every rule's task on a (seed, goal) uses the same task
   seed (common random numbers), and Q-learning's is Table 1's.
3. *Report*: mean and max over goals per development seed, the mean over seeds with a 95%
   bootstrap CI across seeds, each rule's ratio to Q-learning (per seed, then the same) and the
   share of goals where it beats Q-learning; the exact diffusion time of each option set; a
   figure of each rule's subgoals on each map. Playworld stage two (optional, ``--playworld``):
   each rule's options (``hallways`` excluded) on tasks 1-5 in turn, Q-learning's total over the
   rule's total (development included) at the end.

*MiniGrid rows.* ``--maps`` also takes MiniGrid worlds, ``minigrid:<env id>`` or
``minigrid:<env id>@<layout seed>`` (:mod:`~smile_sb3.experiments.worlds`; e.g.
``--maps 13x13,minigrid:MiniGrid-FourRooms-v0``): the same protocol and learners on the fixed
layout, goals drawn from the free cells (a goal is a cell, reached facing any way), the tasks
capped by MiniGrid's ``max_steps`` (``step_cap``, 1000). There a rule that cannot read the
world (the Four-Room oracle ``hallways``) is skipped, and said so (``results.json``'s
``skipped_rules``, the table); the diffusion times are over the states reachable from the
start.

Outputs in ``--out``: ``results.json`` (deterministic: identical for every ``--jobs``),
``table.md``, ``subgoals.png``, ``timing.json``, ``options/<map>_<rule>_dev<d>.zip``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments import four_room as fr
from smile_sb3.experiments.protocol import (
    develop,
    development_engines,
    diffusion_of,
    goals_and_engines,
    run_goal_tasks,
)
from smile_sb3.experiments.report import (
    ci_cell,
    ci_cells,
    cli_runner,
    grid_panel,
    pyplot,
    save_figure,
    table,
    write_outputs,
)
from smile_sb3.experiments.runner import start
from smile_sb3.experiments.settings import (
    METHODS,
    BudgetSettings,
    DiffusionSettings,
    FigureSettings,
    GoalSettings,
    MapsSettings,
    Q,
    RulesSettings,
    RunSettings,
    SetSettings,
    add_config_parser,
    check_engine,
    check_ints,
    check_jobs,
    results_config,
    split_list,
    with_defaults,
)
from smile_sb3.experiments.stats import summarise
from smile_sb3.experiments.worlds import minigrid_map, skipped_rules
from smile_sb3.options import atomic_write_bytes
from smile_sb3.tabular import DEFAULT_MECHANISMS, PAPER_LITERAL
from smile_sb3.wrappers.minigrid import plot_minigrid_states

__all__ = ["LEARNER_PRESETS", "CompareConfig", "add_cli", "format_tables", "run"]

LEARNER_PRESETS: dict[str, dict[str, Any]] = {
    "recommended": dict(DEFAULT_MECHANISMS),
    "paper-literal": dict(PAPER_LITERAL),
}
"""Task-learner settings compared (``FourRoomConfig`` / ``PlayworldConfig`` fields):
``OptionQLearning``'s defaults (interruption, intra-option learning, primitive-first ties) and
the paper's SMDP Q-learning with random ties."""

_RULE_LABELS = {
    "smile": "SMILe (Eq. 1-2)",
    "smile_betweenness": "SMILe x betweenness",
    "betweenness": "Betweenness (Simsek & Barto 2008)",
    "eigenoptions": "Eigenoptions (Machado et al. 2017)",
    "covering": "Covering options (Jinnai et al. 2019)",
    "random": "Random subgoals",
    "hallways": "Hallways (oracle)",
}


@dataclass
@with_defaults(out="runs/compare")
class CompareConfig(
    RulesSettings,
    MapsSettings,
    BudgetSettings,
    GoalSettings,
    SetSettings,
    RunSettings,
    FigureSettings,
    DiffusionSettings,
):
    """Configuration of the subgoal-rule comparison (``smile-sb3 reproduce compare``)."""

    FIELD_ORDER: ClassVar[tuple[str, ...]] = (
        *("rules", "maps", "learners", "goals", "seeds", "seed", "jobs", "out", "episodes"),
        *("skills", "playworld", "playworld_task_episodes", "babbling_episodes"),
        *("acquisition_episodes", "four_room_kwargs", "playworld_kwargs", "engine", "diffusion"),
        *("figures", "progress"),
    )
    """The order of the command-line options and of ``results.json``'s ``config``."""

    learners: str = "recommended,paper-literal"
    """comma-separated task-learner presets: recommended, paper-literal"""
    playworld: bool = True
    """also compare the rules on Playworld stage two (tasks 1-5; hallways excluded)"""
    playworld_task_episodes: int = 1000
    """Playworld: episodes per task (the paper: 1000)"""
    playworld_kwargs: dict[str, Any] = field(default_factory=dict)
    """other PlayworldConfig fields, e.g. {"max_skills": 4}"""

    def learner_list(self) -> tuple[str, ...]:
        return split_list(self.learners)

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        self.check_rules()
        learners = self.learner_list()
        if not learners or any(x not in LEARNER_PRESETS for x in learners):
            raise ValueError(
                f"learners must be a comma-separated list of {sorted(LEARNER_PRESETS)}, got "
                f"{self.learners!r}"
            )
        if not self.map_list():
            raise ValueError(
                f"maps must name at least one Four-Room map or MiniGrid world "
                f"(minigrid:<env id>), got {self.maps!r}"
            )
        check_ints(self, ("goals", "seeds", "episodes", "skills", "playworld_task_episodes"), 1)
        for name in ("four_room_kwargs", "playworld_kwargs"):
            if not isinstance(getattr(self, name), dict):
                raise ValueError(f"{name} must be a dict, got {getattr(self, name)!r}")
        check_jobs(self.jobs)
        check_engine(self.engine)
        for m in self.map_list():
            rules = self.rules_of(m)
            if not rules:
                raise ValueError(
                    f"no rule of rules {self.rules!r} can run on the map {m!r}: "
                    f"{skipped_rules(m, self.rule_list())}"
                )
            self.four_room(m, self.learner_list()[0], rules[0]).validate()  # a bad map or field

    def rules_of(self, map_name: str) -> tuple[str, ...]:
        """The rules run on ``map_name``: ``rules`` without those that cannot read it
        (:func:`~smile_sb3.experiments.worlds.skipped_rules`; on a Four-Room map, all)."""
        skipped = skipped_rules(map_name, self.rule_list())
        return tuple(r for r in self.rule_list() if r not in skipped)

    def four_room(self, map_name: str, learner: str, rule: str = "smile") -> fr.FourRoomConfig:
        """The Table 1 configuration of one map, learner preset and subgoal rule."""
        # the paper's termination for every rule: the rules are compared here, the terminations
        # in `reproduce sweep`
        fixed = {"subgoal_rule": rule, "density_runs": self.seeds, "option_termination": "subgoal"}
        preset = LEARNER_PRESETS[learner]
        return fr.FourRoomConfig.of_map(self, map_name, self.seed, self.skills, fixed, preset)

    def results_config(self) -> dict[str, Any]:
        d = results_config(self, ("jobs", "out", "progress", "figures"))
        d["learner_presets"] = {k: LEARNER_PRESETS[k] for k in self.learner_list()}
        return d


# --- tasks ---------------------------------------------------------------------------------------
def _playworld_task(task: tuple[Any, int]) -> dict[str, Any]:
    from smile_sb3.experiments import playworld as pw

    out = pw.run_seed(task)
    out.pop("_options", None)
    out.pop("_seconds", None)
    return out


# --- report ---------------------------------------------------------------------------------------
def format_tables(results: dict[str, Any]) -> str:
    """The markdown comparison tables (one per map and learner preset; Playworld after)."""
    cfg = results["config"]
    lines = [
        f"Subgoal rules head to head: Four-Room, {cfg['goals']} random goals, sum of primitive "
        f"steps over {cfg['episodes']} episodes; mean over {cfg['seeds']} development seeds "
        "[95% bootstrap CI across seeds]. Ratio: rule / Q-learning (per seed, then mean). "
        "'wins': share of (seed, goal) tasks where the rule's cost is below Q-learning's.",
    ]
    if any(minigrid_map(m) is not None for m in results["four_room"]):
        lines[0] += (
            " MiniGrid worlds (minigrid:<env id>[@<layout seed>]): the fixed layout, goals drawn "
            "from its free cells (a goal is a cell, reached facing any way), episodes capped by "
            f"MiniGrid's max_steps ({cfg.get('four_room_kwargs', {}).get('step_cap', 1000)})."
        )
    header = ["Subgoals", "Mean", "Max", "ratio mean", "ratio max", "wins", "diffusion time"]
    skipped = results.get("skipped_rules", {})
    for map_name, per_learner in results["four_room"].items():
        notes = [
            f"{_RULE_LABELS.get(r, r)}: skipped ({why})."
            for r, why in skipped.get(map_name, {}).items()
        ]
        for learner, res in per_learner.items():
            rows = []
            for m, r in res["summary"].items():
                label = "Q-learning (no options)" if m == Q else _RULE_LABELS.get(m, m)
                dt = results["diffusion_time"].get(map_name, {}).get(m)
                ratio = ["", "", ""]
                if m != Q:
                    ratio = [
                        *ci_cells(r, ("ratio_mean", "ratio_max")),
                        f"{100 * r['win_rate']:.1f}%",
                    ]
                dts = f"{float(np.mean(dt)):.4g}" if dt else ""
                rows.append([label, *ci_cells(r, ("mean", "max"), ".4g"), *ratio, dts])
            lines += ["", f"### {map_name}, {learner} learner", "", *table(header, rows)]
            if notes:
                lines += ["", *notes]
    pw = results.get("playworld")
    if pw:
        lines += [
            "",
            "### Playworld stage two (tasks 1-5 in turn): Q-learning's total steps over the "
            "rule's (development included) at the end; > 1: the rule's options pay off",
            "",
        ]
        rows = []
        for rule in next(iter(pw.values())):
            stats = [pw[learner][rule]["final_ratio_q_over_smile"] for learner in pw]
            rows.append(
                [_RULE_LABELS.get(rule, rule), *(ci_cell(st["mean"], st["ci95"]) for st in stats)]
            )
        lines += table(["Subgoals", *pw], rows)
    return "\n".join(lines) + "\n"


def plot_subgoals(results: dict[str, Any], path: Path) -> None:
    """One panel per map and rule: how often each cell was a subgoal over the seeds."""
    plt = pyplot()
    maps = list(results["subgoals"])
    rules = split_list(results["config"]["rules"])
    fig, axes = plt.subplots(
        len(maps), len(rules), figsize=(2.3 * len(rules), 2.5 * len(maps)), squeeze=False
    )
    for i, m in enumerate(maps):
        world = minigrid_map(m)
        for j, rule in enumerate(rules):
            ax = axes[i, j]
            if rule not in results["subgoals"][m]:
                ax.set_axis_off()
                ax.set_title(f"{m.removeprefix('minigrid:')}: {rule} (skipped)", fontsize=7)
                continue
            cells = [s for sg in results["subgoals"][m][rule] for s in sg]
            if world is not None:  # the subgoal states on MiniGrid's own rendering
                env = world.make(goal=False)
                env.reset(seed=0)
                states, counts = np.unique(np.asarray(cells, dtype=np.int64), return_counts=True)
                plot_minigrid_states(
                    env, states.tolist(), [f"x{c}" for c in counts], ax=ax, tile_size=16
                )
                ax.set_title(f"{m.removeprefix('minigrid:')}: {rule}", fontsize=7)
                continue
            env = FourRoomEnv(m)
            counts = np.bincount(np.asarray(cells, dtype=np.int64), minlength=env.n_states)
            grid_panel(ax, env, counts, f"{m}: {rule}")
    fig.suptitle("Subgoals chosen by each rule (counts over development seeds; S: start)")
    save_figure(fig, path, dpi=100)


# --- the experiment -------------------------------------------------------------------------------
def run(cfg: CompareConfig) -> dict[str, Any]:
    """Run the comparison; write results.json, table.md, subgoals.png, timing.json, options.

    Returns:
        the results dict (also in ``results.json``).
    """
    t0, out, backend = start(cfg)
    jobs = backend.jobs
    rules, maps, learners = cfg.rule_list(), cfg.map_list(), cfg.learner_list()
    # 1. development: one option set per (map, rule, seed); the learner does not matter here
    rules_of = {m: cfg.rules_of(m) for m in maps}  # a rule that cannot read a map is skipped
    dev_tasks = [
        ("smile", cfg.four_room(m, learners[0], r), d, False)
        for m in maps
        for r in rules_of[m]
        for d in range(cfg.seeds)
    ]
    devs = backend.map(develop, dev_tasks, desc="development", chunksize=1)
    sets: dict[tuple[str, str, int], str] = {}
    subgoals: dict[str, dict[str, list[list[int]]]] = {
        m: {r: [] for r in rules_of[m]} for m in maps
    }
    dev_steps: dict[str, dict[str, list[int]]] = {m: {r: [] for r in rules_of[m]} for m in maps}
    for (_, fc, d, _), res in zip(dev_tasks, devs):
        sets[(fc.map, fc.subgoal_rule, d)] = res["options"]
        subgoals[fc.map][fc.subgoal_rule].append(res["subgoals"])
        dev_steps[fc.map][fc.subgoal_rule].append(res["primitive_steps"])
        atomic_write_bytes(
            out / "options" / f"{fc.map}_{fc.subgoal_rule}_dev{d}.zip",
            bytes.fromhex(res["options"]),
        )
    t_dev = time.perf_counter()
    # 2. tasks
    first = {m: cfg.four_room(m, learners[0]) for m in maps}  # the learner does not matter
    goals, engines = goals_and_engines(cfg.engine, first, sets, "compare")
    tasks = []
    for m in maps:
        for learner in learners:
            fc = cfg.four_room(m, learner)
            for meth in (Q, *rules_of[m]):
                key = None if meth == Q else (m, meth)
                mi = METHODS.index("q_learning" if meth == Q else "smile")  # Table 1's seeds
                tasks += [
                    (fc, None if key is None else (*key, d), gi, d, mi)
                    for d in range(cfg.seeds)
                    for gi in range(cfg.goals)
                ]
    steps = run_goal_tasks(
        backend, tasks, sets, goals, {m: e["used"] for m, e in engines.items()}, keep="steps"
    )
    t_tasks = time.perf_counter()
    four: dict[str, Any] = {}
    it = iter(steps)
    for m in maps:
        four[m] = {}
        for learner in learners:
            totals = {}
            for meth in (Q, *rules_of[m]):
                arr = np.array([[next(it) for _ in range(cfg.goals)] for _ in range(cfg.seeds)])
                totals[meth] = arr.astype(np.float64)
            four[m][learner] = {
                "summary": summarise(totals, cfg.seed),
                "totals": {k: v.astype(np.int64).tolist() for k, v in totals.items()},
            }
    # 3. diffusion times
    diffusion: dict[str, dict[str, list[float]]] = {}
    if cfg.diffusion:
        for m in maps:
            hx = [sets[(m, r, d)] for r in rules_of[m] for d in range(cfg.seeds)]
            fc = cfg.four_room(m, learners[0])
            dts = [dt["primitive"] for dt in diffusion_of(fc, [None, *hx], backend)]
            diffusion[m] = {Q: dts[:1]}
            for k, r in enumerate(rules_of[m]):
                diffusion[m][r] = dts[1 + k * cfg.seeds : 1 + (k + 1) * cfg.seeds]
    # 4. Playworld stage two
    playworld: dict[str, Any] = {}
    t_pw0 = time.perf_counter()
    if cfg.playworld:
        from smile_sb3.experiments import playworld as pw

        pw_rules = [r for r in rules if r != "hallways"]
        base = {k: getattr(cfg, k) for k in ("seeds", "babbling_episodes", "acquisition_episodes")}
        base.update(base_seed=cfg.seed, task_episodes=cfg.playworld_task_episodes, progress=False)
        base.update(cfg.playworld_kwargs)
        if "tasks" in base:
            base["tasks"] = tuple(base["tasks"])
        pw_tasks = []
        for learner in learners:
            for r in pw_rules:
                kw = {**base, "subgoal_rule": r, "engine": cfg.engine, **LEARNER_PRESETS[learner]}
                pcfg = pw.PlayworldConfig(**kw)
                pcfg.validate()
                pw_tasks += [(pcfg, i) for i in range(cfg.seeds)]
        runs = backend.map(_playworld_task, pw_tasks, desc="playworld", chunksize=1)
        k = 0
        for learner in learners:
            playworld[learner] = {}
            for r in pw_rules:
                chunk = runs[k : k + cfg.seeds]
                pcfg = pw_tasks[k][0]
                k += cfg.seeds
                agg = pw.analyse(pcfg, chunk)["aggregate"]
                playworld[learner][r] = {
                    key: agg[key]
                    for key in ("final_ratio_q_over_smile", "smile_total", "q_total", "n_skills")
                }
    t_end = time.perf_counter()
    results: dict[str, Any] = {
        "experiment": "compare_subgoal_rules",
        "config": cfg.results_config(),
        "goals": goals,
        "subgoals": subgoals,
        "development_primitive_steps": dev_steps,
        "four_room": four,
        "diffusion_time": diffusion,
        "playworld": playworld,
        "engines": {
            "development": development_engines(cfg.engine, devs, "compare"),
            "tasks": engines,
        },
    }
    skipped = {m: skipped_rules(m, rules) for m in maps if skipped_rules(m, rules)}
    if skipped:  # only where a map skipped a rule: the results of Four-Room maps keep their bytes
        results["skipped_rules"] = skipped
    if cfg.figures:
        plot_subgoals(results, out / "subgoals.png")
    timing = {
        "jobs": jobs,
        "wall_s": t_end - t0,
        "development_s": t_dev - t0,
        "tasks_s": t_tasks - t_dev,
        "playworld_s": t_end - t_pw0,
    }
    return write_outputs(out, results, timing, format_tables(results))


# --- command line ---------------------------------------------------------------------------------
def add_cli(subparsers: Any) -> None:
    """Register ``smile-sb3 reproduce compare``."""
    add_config_parser(
        subparsers,
        CompareConfig,
        cli_runner(CompareConfig, run, format_tables, ", table.md and subgoals.png"),
        "compare",
        help="SMILe against other subgoal-discovery rules (betweenness, eigenoptions, ...)",
        description="Develop options with every subgoal rule (same babbling, acquisition and "
        "task learner), learn the Table 1 tasks (and Playworld stage two) with them, and "
        "write results.json, table.md and subgoals.png to --out.",
    )
