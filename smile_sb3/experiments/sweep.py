"""Where SMILe's skills pay off: a sweep of the Table 1 protocol over learner and skill factors.

``smile-sb3 reproduce sweep`` runs the Four-Room Table 1 protocol
(:mod:`smile_sb3.experiments.four_room`) for every combination of the factors

- ``learners``: the task learner (:data:`LEARNERS`: ``smdp`` is the paper's SMDP Q-learning,
  ``both_primitives`` ``OptionQLearning``'s defaults);
- ``epsilons``: the task learners' exploration rate;
- ``initiations``: the options' initiation sets, ``most_visited`` (SMILe's rule) or ``all``;
- ``terminations``: SMILe's ``option_termination``, ``subgoal`` (the paper) or ``learned``;
- ``skills``: an integer (that many options) or ``flat`` (develop until the interest function
  flattens, at most ``max_skills`` options; the Random baseline gets as many options as SMILe
  found on the same development seed);

on every map of ``maps``, with the three methods Q-learning, Random options and SMILe options.

*Development* is shared: an option set depends on the map, the base seed, the termination, the
skills and the development seed only (development runs with SMILe's exploration rate
``development_exploration_rate``, whatever the task learner's), so the configurations that differ
only in the task learner, epsilon or initiation rule (applied after development) use the same
option bytes. Identical tasks (Q-learning does not depend on the option factors) run once.
Development and tasks run on the compiled engine (falling back to the python reference, saying
why; ``results.json``'s ``engines`` per phase says which ran each stage).

*Honest selection*: every configuration is run on the *selection* set (goals, development and
task seeds from ``selection_seed``); the configurations are ranked by the criterion
``SMILe/Q mean on criterion_map, ties by SMILe/Q max``, and the ``report_top`` best are run again
on the *evaluation* set (``evaluation_seed``, 0: the seed of ``benchmarks/results``); the report
gives the evaluation numbers, and ``results.json`` keeps the selection numbers that chose them.

``--backend ray`` sends the same tasks to a Ray cluster (``--address``; a local Ray instance
when none is given), with results byte-identical to the local process pool.

Outputs in ``--out``: ``results.json`` (identical for every ``--jobs`` and backend),
``table.md``, ``breakdown.md`` (the chosen configuration's tasks by the goal's distance to the
nearest subgoal), ``heatmap.png`` (the sensitivity figure) and ``timing.json``;
``--report-only`` rewrites the reports from an existing ``results.json``.

Command line::

    smile-sb3 reproduce sweep --goals 100 --seeds 5 --jobs 2 --out runs/sweep
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments import four_room as fr
from smile_sb3.experiments.protocol import (
    apply_initiation,
    develop,
    development_engines,
    goals_and_engines,
    run_goal_tasks,
)
from smile_sb3.experiments.report import (
    cell_text,
    ci_cells,
    pyplot,
    table,
    write_outputs,
    write_text,
)
from smile_sb3.experiments.runner import BACKENDS, Backend
from smile_sb3.experiments.settings import (
    CHOICES,
    METHODS,
    BudgetSettings,
    FigureSettings,
    GoalSettings,
    MapsSettings,
    Q,
    RunSettings,
    add_config_parser,
    check_engine,
    check_ints,
    check_jobs,
    dataclass_from_args,
    results_config,
    split_list,
    with_defaults,
)
from smile_sb3.experiments.stats import curve_summary, summarise
from smile_sb3.experiments.worlds import four_room_only
from smile_sb3.options import OptionSet

__all__ = [
    "BACKENDS",
    "LEARNERS",
    "SweepConfig",
    "add_cli",
    "configurations",
    "curve_summary",
    "format_breakdown",
    "format_tables",
    "goal_breakdown",
    "heatmap",
    "one_factor_at_a_time",
    "rank",
    "run",
    "shortest_paths",
    "write_report",
]

LEARNERS: dict[str, dict[str, Any]] = {
    "smdp": {"interrupt": False, "intra_option": False, "tie_break": "random"},
    "interrupt": {"interrupt": True, "intra_option": False, "tie_break": "random"},
    "intra": {"interrupt": False, "intra_option": True, "tie_break": "random"},
    "both": {"interrupt": True, "intra_option": True, "tie_break": "random"},
    "both_primitives": {"interrupt": True, "intra_option": True, "tie_break": "primitives"},
}
"""The task learners of the sweep (``FourRoomConfig`` fields ``interrupt``, ``intra_option``,
``tie_break``): ``smdp`` is the paper's, ``both_primitives`` is ``OptionQLearning``'s default."""
INITIATIONS = {"most_visited": "learned", "all": "all"}
"""``initiations`` factor -> ``FourRoomConfig.initiation``."""
TERMINATIONS = ("subgoal", "learned")
_FACTORS = ("learner", "epsilon", "initiation", "termination", "skills")


@dataclass
@with_defaults(goals=100, out="runs/sweep")
class SweepConfig(MapsSettings, BudgetSettings, GoalSettings, RunSettings, FigureSettings):
    """Configuration of the factor sweep (``smile-sb3 reproduce sweep``)."""

    FIELD_ORDER: ClassVar[tuple[str, ...]] = (
        *("maps", "learners", "epsilons", "initiations", "terminations", "skills"),
        *("max_skills", "goals", "seeds", "episodes", "selection_seed", "evaluation_seed"),
        *("criterion_map", "report_top", "jobs", "backend", "address", "out"),
        *("development_exploration_rate", "babbling_episodes", "acquisition_episodes"),
        *("four_room_kwargs", "engine", "progress", "figures", "report_only"),
    )
    """The order of the command-line options and of ``results.json``'s ``config``."""

    learners: str = "smdp,interrupt,intra,both,both_primitives"
    """comma-separated task learners: smdp, interrupt, intra, both, both_primitives"""
    epsilons: str = "0.05,0.2"
    """comma-separated exploration rates of the task learners"""
    initiations: str = "most_visited,all"
    """comma-separated initiation rules: most_visited (SMILe's), all"""
    terminations: str = "subgoal,learned"
    """comma-separated option terminations (SMILe's option_termination): subgoal, learned"""
    skills: str = "4,flat"
    """comma-separated skill counts: integers or 'flat' (until the interest flattens)"""
    max_skills: int = 12
    """cap on the options of 'flat' development"""
    selection_seed: int = 1
    """base seed of the selection set (goals, development, tasks)"""
    evaluation_seed: int = 0
    """base seed of the evaluation set (0: the one of benchmarks/results)"""
    criterion_map: str = "10x10"
    """map whose SMILe/Q mean (ties: max) ranks the configurations on the selection set"""
    report_top: int = 3
    """configurations (the best on the selection set) reported on the evaluation set"""
    backend: str = "local"
    """where tasks run: 'local' (a process pool of --jobs) or 'ray' (a Ray cluster)"""
    address: str = ""
    """Ray cluster address for --backend ray (empty: a local Ray instance)"""
    development_exploration_rate: float = 0.2
    """SMILe's exploration rate in development (shared by every task-learner epsilon)"""
    report_only: bool = False
    """run nothing: rewrite table.md, breakdown.md and heatmap.png from --out's results.json"""

    def learner_list(self) -> tuple[str, ...]:
        return split_list(self.learners)

    def epsilon_list(self) -> tuple[float, ...]:
        return tuple(float(x) for x in split_list(self.epsilons))

    def initiation_list(self) -> tuple[str, ...]:
        return split_list(self.initiations)

    def termination_list(self) -> tuple[str, ...]:
        return split_list(self.terminations)

    def skills_list(self) -> tuple[str, ...]:
        return split_list(self.skills)

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""

        def distinct(
            name: str, values: Sequence[Any], ok: Callable[[Any], bool], what: str
        ) -> None:
            if not values or not all(map(ok, values)) or len(set(values)) < len(values):
                raise ValueError(
                    f"{name} must be a comma-separated list of distinct {what}, got "
                    f"{getattr(self, name)!r}"
                )

        for name, allowed in (
            ("learners", tuple(LEARNERS)),
            ("initiations", tuple(INITIATIONS)),
            ("terminations", TERMINATIONS),
        ):
            values = split_list(getattr(self, name))
            distinct(name, values, allowed.__contains__, f"values from {', '.join(allowed)}")
        try:
            eps = self.epsilon_list()
        except ValueError:
            eps = ()
        distinct("epsilons", eps, lambda e: 0.0 <= e <= 1.0, "numbers in [0, 1]")
        sk = self.skills_list()
        ok = lambda s: s == "flat" or (s.isdigit() and int(s) >= 1)  # noqa: E731
        distinct("skills", sk, ok, "integers >= 1 or 'flat'")
        maps = self.map_list()
        if not maps or len(set(maps)) < len(maps):
            raise ValueError(f"maps must name distinct Four-Room maps, got {self.maps!r}")
        if self.criterion_map not in maps:
            raise ValueError(
                f"criterion_map must be one of the maps {', '.join(maps)}, got "
                f"{self.criterion_map!r}"
            )
        check_ints(self, ("goals", "seeds", "episodes", "max_skills", "report_top"), 1)
        check_ints(self, ("selection_seed", "evaluation_seed"), 0)
        if self.selection_seed == self.evaluation_seed:
            raise ValueError(
                "selection_seed and evaluation_seed must differ (the selection set must not be "
                f"the evaluation set), got {self.selection_seed} for both"
            )
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")
        if not isinstance(self.four_room_kwargs, dict):
            raise ValueError(f"four_room_kwargs must be a dict, got {self.four_room_kwargs!r}")
        check_jobs(self.jobs)
        check_engine(self.engine)
        for m in maps:
            four_room_only(m, "reproduce sweep")
            for s in sk:
                self.four_room(m, 0, s).validate()  # a bad map, skill count or field

    def four_room(
        self,
        map_name: str,
        seed: int,
        skills: str,
        termination: str = "subgoal",
        learner: str = "both_primitives",
        epsilon: float | None = None,
    ) -> fr.FourRoomConfig:
        """The Table 1 configuration of one map, base seed and factor combination.

        Development uses ``initiation="learned"``: the ``all`` rule is applied afterwards.
        """
        rate = self.development_exploration_rate  # SMILe's, in development
        smile_kw = {"exploration_rate": rate, "option_termination": termination}
        over = {
            **LEARNERS[learner],
            "exploration_rate": rate if epsilon is None else float(epsilon),
        }
        over["smile_kwargs"] = {**self.four_room_kwargs.get("smile_kwargs", {}), **smile_kw}
        n = self.max_skills if skills == "flat" else int(skills)
        return fr.FourRoomConfig.of_map(self, map_name, seed, n, {"diffusion": False}, over)

    def results_config(self) -> dict[str, Any]:
        drop = ("jobs", "out", "progress", "backend", "address", "figures", "report_only")
        d = results_config(self, drop)
        d["learner_settings"] = {k: LEARNERS[k] for k in self.learner_list()}
        return d


def configurations(cfg: SweepConfig) -> list[dict[str, Any]]:
    """Every factor combination, in a fixed order, each with its ``name``.

    Example:
        >>> cs = configurations(SweepConfig(learners="smdp", epsilons="0.2", initiations="all",
        ...                                 terminations="subgoal", skills="4,flat"))
        >>> for c in cs:
        ...     print(c["name"])
        smdp|eps=0.2|init=all|term=subgoal|skills=4
        smdp|eps=0.2|init=all|term=subgoal|skills=flat
    """
    factors = (cfg.learner_list(), cfg.epsilon_list(), cfg.initiation_list())
    out = []
    for combo in itertools.product(*factors, cfg.termination_list(), cfg.skills_list()):
        learner, eps, init, term, sk = combo
        name = f"{learner}|eps={eps:g}|init={init}|term={term}|skills={sk}"
        out.append({"name": name, **dict(zip(_FACTORS, combo))})
    return out


# --- statistics ----------------------------------------------------------------------------------
def rank(selection: dict[str, Any], criterion_map: str) -> list[str]:
    """Configuration names, best first: SMILe/Q mean on ``criterion_map``, ties by the max.

    Ties on both keep the order of :func:`configurations`.

    Example:
        >>> def r(mean, mx):
        ...     return {"m": {"summary": {"smile": {"ratio_mean": mean, "ratio_max": mx}}}}
        >>> rank({"a": r(0.9, 1.2), "b": r(0.8, 1.5), "c": r(0.8, 1.1)}, "m")
        ['c', 'b', 'a']
    """
    names = list(selection)

    def key(i: int) -> tuple[float, float, int]:
        s = selection[names[i]][criterion_map]["summary"]["smile"]
        return (s["ratio_mean"], s["ratio_max"], i)

    return [names[i] for i in sorted(range(len(names)), key=key)]


# --- one phase -----------------------------------------------------------------------------------
def _phase(
    cfg: SweepConfig, backend: Backend, seed: int, configs: list[dict[str, Any]], label: str
) -> dict[str, Any]:
    """Develop, run and summarise ``configs`` on every map with base seed ``seed``."""
    maps = cfg.map_list()
    # 1. development, shared by every configuration with the same (map, termination, skills)
    dev_keys = sorted({(m, c["termination"], c["skills"]) for m in maps for c in configs})
    smile_tasks = [
        ("smile", cfg.four_room(m, seed, sk, term), d, sk == "flat")
        for m, term, sk in dev_keys
        for d in range(cfg.seeds)
    ]
    smile_devs = backend.map(develop, smile_tasks, desc=f"{label}: SMILe development", chunksize=1)
    random_tasks = []
    for (_kind, fc, d, _), res in zip(smile_tasks, smile_devs):
        n = len(res["subgoals"])  # Random gets as many options as SMILe found
        random_tasks.append(("random", dataclasses.replace(fc, skills=max(n, 1)), d, False))
    random_devs = backend.map(
        develop, random_tasks, desc=f"{label}: Random development", chunksize=1
    )
    sets: dict[tuple[Any, ...], str] = {}
    development: dict[str, Any] = {}
    for i, (m, term, sk) in enumerate(dev_keys):
        rows = []
        for d in range(cfg.seeds):
            k = i * cfg.seeds + d
            for method, res in (("smile", smile_devs[k]), ("random", random_devs[k])):
                for init, rule in INITIATIONS.items():
                    opts = OptionSet.from_bytes(bytes.fromhex(res["options"]))
                    apply_initiation(dataclasses.replace(smile_tasks[k][1], initiation=rule), opts)
                    sets[(m, method, term, sk, init, d)] = opts.to_bytes().hex()
            rows.append(
                {
                    "smile_subgoals": smile_devs[k]["subgoals"],
                    "random_subgoals": random_devs[k]["subgoals"],
                    "flattened": smile_devs[k]["flattened"],
                    "smile_primitive_steps": smile_devs[k]["primitive_steps"],
                    "random_primitive_steps": random_devs[k]["primitive_steps"],
                }
            )
        development[f"{m}|term={term}|skills={sk}"] = rows
    # 2. tasks: each distinct task once
    map_cfgs = {m: cfg.four_room(m, seed, "1") for m in maps}
    goals, engines = goals_and_engines(cfg.engine, map_cfgs, sets, "sweep")

    def task_of(m: str, c: dict[str, Any], method: str, d: int, gi: int) -> tuple[Any, ...]:
        sk = None if method == Q else (m, method, c["termination"], c["skills"], c["initiation"], d)
        return (m, method, sk, c["learner"], c["epsilon"], d, gi)

    index: dict[tuple[Any, ...], int] = {}
    for m in maps:
        for c in configs:
            for method in METHODS:
                for d in range(cfg.seeds):
                    for gi in range(cfg.goals):
                        index.setdefault(task_of(m, c, method, d, gi), len(index))
    tasks = list(index)
    used = {k for t in tasks if (k := t[2]) is not None}
    learners = {(t[0], t[3], t[4]) for t in tasks}
    cfgs = {k: cfg.four_room(k[0], seed, "1", "subgoal", k[1], k[2]) for k in sorted(learners)}
    results = run_goal_tasks(
        backend,
        [(cfgs[(m, lr, eps)], sk, gi, d, METHODS.index(me)) for m, me, sk, lr, eps, d, gi in tasks],
        {k: v for k, v in sets.items() if k in used},
        goals,
        {m: e["used"] for m, e in engines.items()},
        keep="parts",
        desc=f"{label}: tasks",
    )
    table: dict[str, Any] = {}
    for c in configs:
        per_map: dict[str, Any] = {}
        for m in maps:
            parts = {
                method: np.array(
                    [
                        [results[index[task_of(m, c, method, d, gi)]] for gi in range(cfg.goals)]
                        for d in range(cfg.seeds)
                    ],
                    dtype=np.int64,
                )
                for method in METHODS
            }
            totals = {method: parts[method][..., 0].astype(np.float64) for method in METHODS}
            per_map[m] = {
                "summary": summarise(totals, seed),
                "curves": {
                    method: curve_summary(parts[method], cfg.episodes) for method in METHODS
                },
                "totals": {method: parts[method][..., 0].tolist() for method in METHODS},
            }
        table[c["name"]] = per_map
    return {
        "seed": seed,
        "goals": goals,
        "development": development,
        "configurations": table,
        "engines": {
            "development": development_engines(
                cfg.engine, [*smile_devs, *random_devs], f"sweep ({label})"
            ),
            "tasks": engines,
        },
        "n_tasks": len(tasks),
    }


# --- analysis: where the options cost or save steps ----------------------------------------------
DISTANCE_BINS: tuple[int, ...] = (0, 1, 3, 5, 8)
"""Lower edges of the goal-to-nearest-subgoal distance bins of :func:`goal_breakdown`."""


def shortest_paths(map_name: str) -> np.ndarray:
    """All-pairs shortest-path lengths (primitive moves, no failures) of a Four-Room map.

    Example:
        >>> d = shortest_paths("13x13")
        >>> int(d[0, 0]), int(d[0, 1]), d.shape
        (0, 1, (104, 104))
    """
    from scipy.sparse.csgraph import shortest_path

    adjacent = FourRoomEnv(map_name).transition_matrix().sum(axis=1) > 0  # (s, s') one move
    np.fill_diagonal(adjacent, False)
    return shortest_path(adjacent, unweighted=True).astype(np.int64)


def _bin_label(k: int, edges: Sequence[int]) -> str:
    lo = edges[k]
    if k + 1 == len(edges):
        return f">= {lo}"
    hi = edges[k + 1] - 1
    return f"{lo}" if hi == lo else f"{lo}-{hi}"


def goal_breakdown(
    results: dict[str, Any], phase: str, name: str, edges: Sequence[int] = DISTANCE_BINS
) -> dict[str, Any]:
    """Per map: SMILe against Q-learning by the goal's distance to the nearest SMILe subgoal.

    For configuration ``name`` of ``phase`` ("selection" or "evaluation"), each paired task
    (development seed ``d``, goal ``g``) is put in the bin of the shortest-path distance from
    ``g`` to the nearest subgoal of seed ``d``'s SMILe options. Per bin: the share of tasks, the
    ratio of the summed steps (SMILe / Q), the share of tasks SMILe wins, and the bin's part of
    SMILe's total minus Q's total (``net``: negative where the options save steps). Per map also
    the distance of each seed's costliest SMILe goal (the goal behind the max column).

    Example (the pairing by hand, one seed, two goals, subgoal state 1 of 13x13):
        >>> res = {"configurations": [{"name": "c", "termination": "subgoal", "skills": "4"}],
        ...        "evaluation": {
        ...     "goals": {"13x13": [1, 103]},
        ...     "development": {"13x13|term=subgoal|skills=4": [{"smile_subgoals": [1]}]},
        ...     "configurations": {"c": {"13x13": {"totals": {
        ...         "q_learning": [[100, 400]], "smile": [[50, 600]], "random": [[1, 1]]}}}}}}
        >>> b = goal_breakdown(res, "evaluation", "c", edges=(0, 1))
        >>> [(r["distance"], r["tasks"], r["ratio"], r["net"]) for r in b["13x13"]["bins"]]
        [('0', 0.5, 0.5, -50.0), ('>= 1', 0.5, 1.5, 200.0)]
    """
    ph = results[phase]
    conf = next(c for c in results["configurations"] if c["name"] == name)
    out: dict[str, Any] = {}
    for m, per in ph["configurations"][name].items():
        dev = ph["development"][f"{m}|term={conf['termination']}|skills={conf['skills']}"]
        dist = shortest_paths(m)
        goals = np.asarray(ph["goals"][m], dtype=np.int64)
        q = np.asarray(per["totals"][Q], dtype=np.float64)
        s = np.asarray(per["totals"]["smile"], dtype=np.float64)
        near = np.stack(
            [
                dist[goals][:, np.asarray(row["smile_subgoals"], dtype=np.int64)].min(axis=1)
                for row in dev
            ]
        )  # (seeds, goals)
        which = np.searchsorted(np.asarray(edges), near, side="right") - 1
        total_net = float((s - q).sum())
        bins = []
        for k in range(len(edges)):
            sel = which == k
            n = int(sel.sum())
            if n == 0:
                continue
            bins.append(
                {
                    "distance": _bin_label(k, edges),
                    "tasks": n / sel.size,
                    "ratio": float(s[sel].sum() / q[sel].sum()),
                    "wins": float(np.mean(s[sel] < q[sel])),
                    "net": float((s[sel] - q[sel]).sum() / q.shape[0]),
                }
            )
        worst = s.argmax(axis=1)
        out[m] = {
            "bins": bins,
            "net_per_seed": total_net / q.shape[0],
            "q_total_per_seed": float(q.sum() / q.shape[0]),
            "max_goal_distance": [int(near[d, worst[d]]) for d in range(q.shape[0])],
            "max_goal_q_ratio": [float(s[d, worst[d]] / q[d, worst[d]]) for d in range(q.shape[0])],
        }
    return out


def format_breakdown(results: dict[str, Any], phase: str, name: str) -> str:
    """Markdown of :func:`goal_breakdown` for one configuration."""
    b = goal_breakdown(results, phase, name)
    lines = [
        f"Where SMILe's options save or cost steps ({phase} set, {name}): tasks by the goal's "
        "shortest-path distance to the nearest SMILe subgoal of their development seed; ratio = "
        "summed SMILe steps / summed Q-learning steps in the bin; net = the bin's part of "
        "(SMILe total - Q total) per development seed, in primitive steps.",
    ]
    for m, r in b.items():
        lines += [
            "",
            f"#### {m} (Q-learning total per seed {r['q_total_per_seed']:.4g} steps; SMILe - Q "
            f"{r['net_per_seed']:+.4g})",
            "",
        ]
        rows = []
        for x in r["bins"]:
            share, wins = f"{100 * x['tasks']:.1f}%", f"{100 * x['wins']:.1f}%"
            rows.append([x["distance"], share, f"{x['ratio']:.3f}", wins, f"{x['net']:+.4g}"])
        lines += table(
            [
                "distance to nearest subgoal",
                "share of tasks",
                "SMILe/Q (sums)",
                "wins",
                "net steps",
            ],
            rows,
        )
        lines += [
            "",
            "Costliest SMILe goal of each seed (the max column): distance to the nearest subgoal "
            + ", ".join(map(str, r["max_goal_distance"]))
            + "; its SMILe/Q "
            + ", ".join(f"{x:.2f}" for x in r["max_goal_q_ratio"]),
        ]
    return "\n".join(lines) + "\n"


def heatmap(results: dict[str, Any], path: str | Path, phase: str = "selection") -> None:
    """The sensitivity figure: SMILe/Q (mean and max) of every configuration of ``phase``.

    Rows: task learner x epsilon; columns: initiation x termination x skills; one panel per map
    and statistic; a diverging colour scale centred on 1 (log scale), numbers in the cells.
    """
    from matplotlib.colors import LogNorm

    plt = pyplot()

    confs = results["configurations"]
    table = results[phase]["configurations"]
    confs = [c for c in confs if c["name"] in table]
    rows = list(dict.fromkeys((c["learner"], c["epsilon"]) for c in confs))
    cols = list(dict.fromkeys((c["initiation"], c["termination"], c["skills"]) for c in confs))
    maps = list(next(iter(table.values())))
    fig, axes = plt.subplots(
        2,
        len(maps),
        figsize=(0.95 * len(cols) * len(maps) + 4.5, 0.42 * len(rows) * 2 + 3.2),
        squeeze=False,
        layout="constrained",
    )
    norm = LogNorm(vmin=0.25, vmax=4.0)
    im: Any = None
    for j, m in enumerate(maps):
        for i, stat in enumerate(("mean", "max")):
            grid = np.full((len(rows), len(cols)), np.nan)
            for c in confs:
                r = table[c["name"]][m]["summary"]["smile"][f"ratio_{stat}"]
                a = rows.index((c["learner"], c["epsilon"]))
                b = cols.index((c["initiation"], c["termination"], c["skills"]))
                grid[a, b] = r
            ax = axes[i, j]
            im = ax.imshow(np.clip(grid, 0.25, 4.0), cmap="RdBu_r", norm=norm, aspect="auto")
            for (a, b), v in np.ndenumerate(grid):
                if np.isfinite(v):
                    cell_text(ax, b, a, f"{v:.2f}", abs(np.log(max(v, 1e-9))) > 0.9)  # dark
            ax.set_yticks(
                range(len(rows)),
                [f"{lr}, eps {e:g}" if j == 0 else "" for lr, e in rows],
                fontsize=7,
            )
            ax.set_xticks(range(len(cols)), ["\n".join(map(str, c)) for c in cols], fontsize=6)
            if i == 1:
                ax.set_xlabel("initiation / termination / skills", fontsize=7)
            ax.set_title(f"{m}: SMILe/Q {stat} ({phase} set)", fontsize=9)
    cb = fig.colorbar(im, ax=axes, shrink=0.7, label="SMILe / Q-learning (below 1: SMILe faster)")
    cb.ax.minorticks_off()
    cb.set_ticks([0.25, 0.5, 1.0, 2.0, 4.0], labels=["0.25", "0.5", "1", "2", ">= 4"])
    fig.savefig(str(path), dpi=110, bbox_inches="tight")
    plt.close(fig)


# --- report --------------------------------------------------------------------------------------
def _ratios(res: dict[str, Any]) -> list[str]:
    """SMILe/Q mean and max, Random/Q mean and max of one summary, with their intervals."""
    s = res["summary"]
    return [*ci_cells(s["smile"], RATIOS), *ci_cells(s["random"], RATIOS)]


RATIOS = ("ratio_mean", "ratio_max")
RATIO_COLUMNS = ("SMILe/Q mean", "SMILe/Q max", "Random/Q mean", "Random/Q max")
CURVE_KEYS = ("episode_1", "episodes_2_10", "last_10")


def one_factor_at_a_time(results: dict[str, Any], name: str, phase: str = "selection") -> str:
    """Markdown: configuration ``name`` and every configuration of ``phase`` that differs from
    it in exactly one factor, with SMILe/Q and Random/Q (mean and max) per map.

    Example:
        >>> def r(mean):
        ...     s = {"ratio_mean": mean, "ratio_mean_ci": [mean, mean], "ratio_max": 1.0,
        ...          "ratio_max_ci": [1.0, 1.0], "win_rate": 0.5}
        ...     return {"m": {"summary": {"smile": s, "random": s}}}
        >>> confs = [dict(name=n, learner=lr, epsilon=0.2, initiation="all",
        ...               termination="subgoal", skills=sk)
        ...          for n, lr, sk in (("a", "smdp", "4"), ("b", "both", "4"), ("c", "both", "2"))]
        >>> res = {"configurations": confs,
        ...        "selection": {"configurations": {"a": r(3.0), "b": r(0.8), "c": r(0.9)}}}
        >>> text = one_factor_at_a_time(res, "b")
        >>> for row in text.splitlines()[2:]:
        ...     print(row.split(" | ")[:3])
        ['| (the configuration)', 'm', '0.800 [0.800, 0.800]']
        ['| learner = smdp', 'm', '3.000 [3.000, 3.000]']
        ['| skills = 2', 'm', '0.900 [0.900, 0.900]']
    """
    confs = {c["name"]: c for c in results["configurations"]}
    done = results[phase]["configurations"]
    base = confs[name]
    rows = [("(the configuration)", name)]
    for f in _FACTORS:
        for n, c in confs.items():
            if n in done and c[f] != base[f] and all(c[g] == base[g] for g in _FACTORS if g != f):
                v = f"{c[f]:g}" if isinstance(c[f], float) else str(c[f])
                rows.append((f"{f} = {v}", n))
    out = [[label, m, *_ratios(res)] for label, n in rows for m, res in done[n].items()]
    return "\n".join(table(["change", "map", *RATIO_COLUMNS], out)) + "\n"


def format_tables(results: dict[str, Any]) -> str:
    """Markdown: the evaluation table of the chosen configurations, then the selection ranking."""
    cfg = results["config"]
    lines = [
        f"Sweep (Four-Room, {cfg['goals']} goals x {cfg['seeds']} development seeds, "
        f"{cfg['episodes']} episodes). Ratios: method / Q-learning (per seed, then mean "
        "[95% bootstrap CI across seeds]); wins: share of paired (seed, goal) tasks where SMILe "
        "costs less than Q-learning; curves: mean primitive steps per episode (SMILe / Q).",
        "",
        f"Chosen on the selection set (base seed {cfg['selection_seed']}) by: "
        f"{results['selection']['criterion']}; reported on the evaluation set (base seed "
        f"{cfg['evaluation_seed']}).",
    ]

    def block(title: str, confs: dict[str, Any], names: list[str]) -> None:
        rows = []
        for name in names:
            for m, res in confs[name].items():
                cu = res["curves"]
                cur = [f"{cu['smile'][k]:.0f} / {cu[Q][k]:.0f}" for k in CURVE_KEYS]
                wins = f"{100 * res['summary']['smile']['win_rate']:.1f}%"
                rows.append([name, m, *_ratios(res), wins, *cur])
        header = ["Configuration", "Map", *RATIO_COLUMNS, "wins", "ep 1", "ep 2-10", "last 10"]
        lines.extend(["", f"### {title}", "", *table(header, rows)])

    block(
        f"Evaluation set (base seed {cfg['evaluation_seed']})",
        results["evaluation"]["configurations"],
        results["selection"]["chosen"],
    )
    block(
        f"Selection set (base seed {cfg['selection_seed']}), ranked by the criterion",
        results["selection"]["configurations"],
        results["selection"]["ranking"],
    )
    for phase in ("evaluation", "selection"):
        dev = results[phase]["development"]
        lines += ["", f"Development, {phase} set (SMILe options per seed; flattened: seeds)", ""]
        rows = []
        for key, runs in dev.items():
            flat = sum(bool(r["flattened"]) for r in runs)
            n = ", ".join(str(len(r["smile_subgoals"])) for r in runs)
            rows.append([key, n, f"{flat} of {len(runs)}"])
        lines += table(["Development key", "options per seed", "flattened"], rows)
    return "\n".join(lines) + "\n"


def write_report(results: dict[str, Any], out: Path, figures: bool = True) -> None:
    """Write ``table.md``, ``breakdown.md`` (the chosen configuration, evaluation set) and, with
    ``figures``, ``heatmap.png`` (every configuration, selection set) from a sweep's results."""
    write_text(out / "table.md", format_tables(results))
    chosen = results["selection"]["chosen"][0]
    text = format_breakdown(results, "evaluation", chosen)
    text += (
        f"\nOne factor at a time from {chosen} (selection set, base seed "
        f"{results['selection']['seed']}; the numbers that chose it):\n\n"
        + one_factor_at_a_time(results, chosen, "selection")
    )
    write_text(out / "breakdown.md", text)
    if figures:
        heatmap(results, out / "heatmap.png", "selection")


# --- the experiment ------------------------------------------------------------------------------
def run(cfg: SweepConfig) -> dict[str, Any]:
    """Run the sweep: every configuration on the selection set, the best on the evaluation set.

    Writes ``results.json``, ``table.md`` and ``timing.json`` to ``cfg.out``.

    Returns:
        the results dict (that of ``results.json``, plus ``timing``).
    """
    cfg.validate()
    out = Path(cfg.out)
    if cfg.report_only:
        path = out / "results.json"
        if not path.is_file():
            raise FileNotFoundError(
                f"report_only needs a finished sweep's results.json in out={cfg.out!r}; there is "
                f"no {path} (run the sweep first, or point --out at its folder)"
            )
        done: dict[str, Any] = json.loads(path.read_text())
        write_report(done, out, figures=cfg.figures)
        return done
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    configs = configurations(cfg)
    backend = Backend(cfg.jobs, cfg.progress, cfg.backend, cfg.address)
    try:
        sel = _phase(cfg, backend, cfg.selection_seed, configs, "selection")
        t_sel = time.perf_counter()
        ranking = rank(sel["configurations"], cfg.criterion_map)
        chosen = ranking[: cfg.report_top]
        by_name = {c["name"]: c for c in configs}
        ev = _phase(cfg, backend, cfg.evaluation_seed, [by_name[n] for n in chosen], "evaluation")
    finally:
        backend.close()
    t_end = time.perf_counter()
    criterion = (
        f"smallest SMILe/Q mean on {cfg.criterion_map} (ties: smallest SMILe/Q max) on the "
        "selection set"
    )
    sel.update(criterion=criterion, ranking=ranking, chosen=chosen)
    results: dict[str, Any] = {
        "experiment": "sweep",
        "config": cfg.results_config(),
        "configurations": configs,
        "selection": sel,
        "evaluation": ev,
    }
    write_report(results, out, figures=cfg.figures)
    timing = {
        "backend": cfg.backend,
        "jobs": check_jobs(cfg.jobs),
        "wall_s": t_end - t0,
        "selection_s": t_sel - t0,
        "evaluation_s": t_end - t_sel,
    }
    return write_outputs(out, results, timing)


# --- command line --------------------------------------------------------------------------------
def add_cli(subparsers: Any) -> None:
    """Register ``smile-sb3 reproduce sweep``."""
    add_config_parser(
        subparsers,
        SweepConfig,
        _run_cli,
        "sweep",
        help="where SMILe's skills pay off: the Table 1 protocol over learner and skill factors",
        description="Run the Four-Room Table 1 protocol for every combination of the factors on "
        "a selection set, pick the best by the stated criterion, report it on the evaluation "
        "set; write results.json, table.md and timing.json to --out.",
        overrides={**CHOICES, "backend": {"choices": BACKENDS}},
    )


def _run_cli(args: Any) -> int:
    cfg = dataclass_from_args(SweepConfig, args)
    results = run(cfg)
    print(format_tables(results), end="")
    reports = "table.md, breakdown.md" + (" and heatmap.png" if cfg.figures else "")
    if cfg.report_only:
        print(f"\nrewrote {reports} in {cfg.out} from its results.json")
        return 0
    t = results["timing"]
    print(f"\nwall time {t['wall_s']:.1f} s ({t['backend']} backend, {t['jobs']} jobs)")
    print(f"wrote {Path(cfg.out) / 'results.json'}, {reports} and timing.json")
    return 0
