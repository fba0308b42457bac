"""Worlds no one tuned for: the Table 1 protocol and the subgoal rules on generated maps.

``smile-sb3 reproduce generalize`` (issue 21) runs :mod:`~smile_sb3.experiments.compare`'s
protocol (the same development, goals, task learners and seeds; its ``run``, unchanged) on
``maps_per_family`` maps of each generated family (:mod:`smile_sb3.envs.maps`: ``rooms``,
``maze``, ``open``), the maps ``family:seed`` of two disjoint sets of map seeds:

- the *selection* maps (``--selection-seeds``): the maps on which settings may be chosen;
- the *evaluation* maps (``--evaluation-seeds``): the maps the goals are judged on, never used to
  choose anything. The two sets must not share a seed.

Per map it reports what compare gives (rule / Q-learning mean and max over goals, with their
95% bootstrap CIs across development seeds, and the share of goals won), and the development
bill: the primitive steps of developing one option set (babbling and acquisition), the steps
saved per task against Q-learning (Q-learning's mean cost minus the rule's) and the break-even
number of tasks (development steps / steps saved per task; ``"never"`` when nothing is saved).
Per family and set: the mean over maps of each rule's ratios with a 95% bootstrap CI over maps
(:func:`aggregate`), and on the evaluation maps the issue's goals (:func:`verdicts`).

*MiniGrid rows* (``--minigrid MiniGrid-FourRooms-v0,...``; an id, optionally ``@<layout seed>``,
default 0): the same protocol on each MiniGrid world (compare's ``minigrid:<env id>`` maps,
:mod:`~smile_sb3.experiments.worlds`), reported as their own rows (``results.json``'s
``minigrid``; a section of the table) with the same per-rule ratios and development bill. A
MiniGrid world is one fixed world, not a family of map seeds: the selection / evaluation split
does not apply (its rows say set ``fixed``), nothing is chosen on it, it enters no family's
mean and no verdict.

Outputs in ``--out``: ``results.json``, ``table.md``, ``timing.json`` and ``compare/`` (compare's
own outputs on all the maps: its ``results.json`` with every task's cost, ``table.md``, the
option files).
"""

from __future__ import annotations

import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from smile_sb3.envs import FourRoomEnv
from smile_sb3.envs.maps import FAMILIES
from smile_sb3.experiments import compare
from smile_sb3.experiments.report import ci_cell, cli_runner, table, write_outputs
from smile_sb3.experiments.runner import task_seed
from smile_sb3.experiments.settings import (
    BudgetSettings,
    FourRoomKwargsSettings,
    GoalSettings,
    Q,
    RulesSettings,
    RunSettings,
    SetSettings,
    add_config_parser,
    check_ints,
    results_config,
    split_list,
    with_defaults,
)
from smile_sb3.experiments.stats import ci
from smile_sb3.experiments.worlds import MINIGRID_PREFIX, minigrid_map, skipped_rules

__all__ = [
    "LEARNER",
    "SETS",
    "GeneralizeConfig",
    "add_cli",
    "aggregate",
    "break_even",
    "format_tables",
    "map_record",
    "minigrid_maps",
    "parse_seeds",
    "run",
    "smile_variants",
    "verdicts",
]

LEARNER = "recommended"
"""The task-learner preset of every task (:data:`compare.LEARNER_PRESETS`): the library's
defaults."""
SETS = ("selection", "evaluation")
"""The two sets of map seeds, in the report's order."""
FIXED = "fixed"
"""The set of a MiniGrid world's row: one fixed world, outside the selection / evaluation split."""
KEY_BOOT_MAPS = 12
"""The bootstrap key of the intervals over maps."""

_RANGE = re.compile(r"^(\d+)-(\d+)$")


def parse_seeds(name: str, text: str) -> tuple[int, ...]:
    """The map seeds of a comma-separated list of seeds and ranges ``a-b`` (both included).

    Raises:
        ValueError: naming ``name``, on an empty list, a negative, a non-integer, an empty
            range or a seed listed twice.

    Example:
        >>> parse_seeds("evaluation_seeds", "100-102,7")
        (100, 101, 102, 7)
    """
    seeds: list[int] = []
    for item in split_list(text):
        m = _RANGE.match(item)
        if m:
            lo, hi = int(m.group(1)), int(m.group(2))
            if hi < lo:
                raise ValueError(f"{name}: empty range {item!r} (write low-high), in {text!r}")
            seeds += range(lo, hi + 1)
        elif item.isdigit():
            seeds.append(int(item))
        else:
            raise ValueError(
                f"{name} must be comma-separated map seeds (integers >= 0) or ranges a-b, "
                f"got {item!r} in {text!r}"
            )
    if not seeds:
        raise ValueError(f"{name} must list at least one map seed, got {text!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"{name} lists a map seed twice: {text!r}")
    return tuple(seeds)


@dataclass
@with_defaults(out="runs/generalize", goals=300, rules="smile,betweenness,covering,random")
class GeneralizeConfig(
    RulesSettings, BudgetSettings, GoalSettings, SetSettings, FourRoomKwargsSettings, RunSettings
):
    """Configuration of the generated-maps experiment (``smile-sb3 reproduce generalize``)."""

    FIELD_ORDER: ClassVar[tuple[str, ...]] = (
        *("families", "maps_per_family", "selection_seeds", "evaluation_seeds", "minigrid"),
        "rules",
        *("goals", "seeds", "seed", "jobs", "out", "episodes", "skills"),
        *("babbling_episodes", "acquisition_episodes", "four_room_kwargs", "engine", "progress"),
    )
    """The order of the command-line options and of ``results.json``'s ``config``."""

    families: str = ",".join(FAMILIES)
    """comma-separated map families (smile_sb3.envs.maps): rooms, maze, open"""
    maps_per_family: int = 5
    """maps per family and set: the first this many seeds of each set's list"""
    selection_seeds: str = "0-9"
    """map seeds of the selection set (the maps settings may be chosen on): comma-separated seeds
    and ranges a-b"""
    evaluation_seeds: str = "100-109"
    """map seeds of the evaluation set (the maps the goals are judged on; no seed of the
    selection set): comma-separated seeds and ranges a-b"""
    minigrid: str = ""
    """comma-separated MiniGrid env ids (each optionally @<layout seed>, default 0) evaluated
    beside the families as their own rows: fixed worlds, outside the selection / evaluation
    split (needs the minigrid extra)"""

    def family_list(self) -> tuple[str, ...]:
        return split_list(self.families)

    def set_seeds(self) -> dict[str, tuple[int, ...]]:
        """Per set, the map seeds used (the first ``maps_per_family`` of its list)."""
        return {
            "selection": parse_seeds("selection_seeds", self.selection_seeds)[
                : self.maps_per_family
            ],
            "evaluation": parse_seeds("evaluation_seeds", self.evaluation_seeds)[
                : self.maps_per_family
            ],
        }

    def minigrid_list(self) -> tuple[str, ...]:
        """The MiniGrid worlds as compare's map names (``minigrid:<env id>[@<seed>]``)."""
        return minigrid_maps(self.minigrid)

    def map_sets(self) -> dict[str, str]:
        """``{"family:seed": set}`` of every map, per family, selection maps first."""
        seeds = self.set_seeds()
        return {f"{f}:{s}": name for f in self.family_list() for name in SETS for s in seeds[name]}

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        families = self.family_list()
        if (
            not families
            or any(f not in FAMILIES for f in families)
            or len(set(families)) < len(families)
        ):
            raise ValueError(
                f"families must be a comma-separated list of distinct families of "
                f"{', '.join(FAMILIES)}, got {self.families!r}"
            )
        check_ints(self, ("maps_per_family",), 1)
        sel = parse_seeds("selection_seeds", self.selection_seeds)
        ev = parse_seeds("evaluation_seeds", self.evaluation_seeds)
        shared = sorted(set(sel) & set(ev))
        if shared:
            raise ValueError(
                f"selection_seeds and evaluation_seeds must not overlap (the evaluation maps are "
                f"never used to choose), both list {shared}: got selection_seeds "
                f"{self.selection_seeds!r}, evaluation_seeds {self.evaluation_seeds!r}"
            )
        for name, seeds in (("selection_seeds", sel), ("evaluation_seeds", ev)):
            if len(seeds) < self.maps_per_family:
                raise ValueError(
                    f"{name} lists {len(seeds)} map seeds, fewer than maps_per_family "
                    f"({self.maps_per_family}): got {getattr(self, name)!r}"
                )
        worlds = self.minigrid_list()
        if len(set(worlds)) < len(worlds):
            raise ValueError(f"minigrid lists a world twice: {self.minigrid!r}")
        for m in worlds:
            minigrid_map(m)  # ValueError on a bad id, ImportError without the extra
        self.compare().validate()

    def compare(self) -> compare.CompareConfig:
        """The :class:`~smile_sb3.experiments.compare.CompareConfig` that runs every map: the
        recommended learner, no Playworld, no diffusion times, no figures."""
        same = ("rules", "goals", "seeds", "seed", "jobs", "episodes", "skills", "engine")
        own = ("babbling_episodes", "acquisition_episodes", "four_room_kwargs")
        kw = {k: getattr(self, k) for k in (*same, *own)}
        return compare.CompareConfig(
            **kw,
            maps=",".join((*self.map_sets(), *self.minigrid_list())),
            learners=LEARNER,
            playworld=False,
            diffusion=False,
            figures=False,
            progress=self.progress,
            out=str(Path(self.out) / "compare"),
        )

    def results_config(self) -> dict[str, Any]:
        # without MiniGrid worlds or four_room_kwargs the config of before (the results keep
        # their bytes)
        unset = tuple(k for k in ("minigrid", "four_room_kwargs") if not getattr(self, k))
        d = results_config(self, ("jobs", "out", "progress", *unset))
        d["learner_preset"] = {LEARNER: compare.LEARNER_PRESETS[LEARNER]}
        d["maps"] = self.map_sets()
        if self.minigrid:
            d["minigrid_maps"] = {m: FIXED for m in self.minigrid_list()}
        return d


def minigrid_maps(text: str) -> tuple[str, ...]:
    """compare's map names of ``--minigrid``'s comma-separated ids (``minigrid:`` prefixed
    unless written so already); not checked here (:func:`~smile_sb3.experiments.worlds.minigrid_map`
    does).

    Example:
        >>> minigrid_maps("MiniGrid-FourRooms-v0, minigrid:MiniGrid-Empty-5x5-v0@2")
        ('minigrid:MiniGrid-FourRooms-v0', 'minigrid:MiniGrid-Empty-5x5-v0@2')
    """
    return tuple(
        m if m.startswith(MINIGRID_PREFIX) else MINIGRID_PREFIX + m for m in split_list(text)
    )


# --- the development bill and the aggregation ----------------------------------------------------
def break_even(development_steps: float, saved_per_task: float) -> float | str:
    """Tasks after which the skills have repaid their development:
    ``development_steps / saved_per_task``, or ``"never"`` when nothing is saved.

    Example:
        >>> break_even(1000, 200), break_even(1000, 0), break_even(1000, -5)
        (5.0, 'never', 'never')
    """
    if saved_per_task <= 0:
        return "never"
    return float(development_steps) / float(saved_per_task)


def map_record(
    map_name: str,
    set_name: str,
    summary: Mapping[str, Any],
    development_steps: Mapping[str, Sequence[int]],
) -> dict[str, Any]:
    """One map's record: compare's per-rule summary and the development bill.

    Args:
        map_name: ``"family:seed"``, or a MiniGrid world ``"minigrid:<env id>[@<seed>]"``
            (family ``"minigrid"``, seed its layout seed, free cells its goal cells).
        set_name: ``"selection"`` or ``"evaluation"`` (a MiniGrid world: :data:`FIXED`).
        summary: compare's ``summary`` of the map (:func:`smile_sb3.experiments.stats.summarise`).
        development_steps: per rule, the primitive steps of each development seed's option set.
    """
    world = minigrid_map(map_name)
    if world is not None:
        family, seed, free = "minigrid", str(world.layout), world.free_cell_count()
    else:
        family, seed = map_name.split(":")
        free = int(FourRoomEnv(map_name).n_states)
    q = summary[Q]
    rules: dict[str, Any] = {}
    for rule, r in summary.items():
        if rule == Q:
            continue
        dev = float(np.mean(development_steps[rule]))
        saved = float(q["mean"]) - float(r["mean"])
        rules[rule] = {
            **{k: r[k] for k in ("mean", "mean_ci", "max", "max_ci")},
            **{k: r[k] for k in ("ratio_mean", "ratio_mean_ci", "ratio_max", "ratio_max_ci")},
            "win_rate": r["win_rate"],
            "development_steps": dev,
            "steps_saved_per_task": saved,
            "break_even_tasks": break_even(dev, saved),
        }
    return {
        "map": map_name,
        "family": family,
        "seed": int(seed),
        "set": set_name,
        "free_cells": free,
        Q: {k: q[k] for k in ("mean", "mean_ci", "max", "max_ci")},
        "rules": rules,
    }


def aggregate(records: Sequence[Mapping[str, Any]], seed: int) -> dict[str, Any]:
    """Per family and set, per rule: the mean over maps of ``ratio_mean`` and ``ratio_max``
    with a 95% bootstrap CI over maps (``*_ci``), and the number of maps.

    Example:
        >>> recs = [
        ...     {"family": "maze", "set": "evaluation",
        ...      "rules": {"smile": {"ratio_mean": m, "ratio_max": 1.0}}}
        ...     for m in (0.5, 1.0)
        ... ]
        >>> a = aggregate(recs, 0)["maze"]["evaluation"]["smile"]
        >>> a["ratio_mean"], a["ratio_mean_ci"], a["ratio_max_ci"], a["maps"]
        (0.75, [0.5, 1.0], [1.0, 1.0], 2)
    """
    groups: dict[str, dict[str, list[Mapping[str, Any]]]] = {}
    for rec in records:
        groups.setdefault(rec["family"], {}).setdefault(rec["set"], []).append(rec)
    out: dict[str, Any] = {}
    for fi, (family, per_set) in enumerate(groups.items()):
        out[family] = {}
        names = [s for s in SETS if s in per_set] + [s for s in per_set if s not in SETS]
        for si, name in enumerate(names):
            recs = per_set[name]
            rows: dict[str, Any] = {}
            for ri, rule in enumerate(recs[0]["rules"]):
                row: dict[str, Any] = {}
                for ki, key in enumerate(("ratio_mean", "ratio_max")):
                    x = np.array([float(r["rules"][rule][key]) for r in recs])
                    row[key] = float(x.mean())
                    row[key + "_ci"] = ci(x, task_seed(seed, KEY_BOOT_MAPS, fi, si, ri, ki))
                row["maps"] = len(recs)
                rows[rule] = row
            out[family][name] = rows
    return out


def verdicts(families: Mapping[str, Any], smile: str = "smile") -> dict[str, dict[str, str]]:
    """The issue's goals per family on its evaluation maps (from :func:`aggregate`), for the
    SMILe rule ``smile`` (``"smile"``, or a variant such as ``"smile_betweenness"``):

    - ``mean``: SMILe / Q-learning mean <= 0.75;
    - ``max``: SMILe / Q-learning max <= 0.9 with the CI's upper end below 1;
    - ``vs_betweenness``: SMILe's ratio mean <= betweenness's;
    - ``vs_random``: SMILe's ratio mean < random subgoals'.

    Each ``"holds"``, ``"does not hold"`` or ``"not measured"`` (a rule not run, no evaluation
    maps).

    Example:
        >>> fam = {"open": {"evaluation": {
        ...     "smile": {"ratio_mean": 0.7, "ratio_max": 0.8, "ratio_max_ci": [0.7, 1.1]},
        ...     "random": {"ratio_mean": 0.9}}}}
        >>> v = verdicts(fam)["open"]
        >>> v["mean"], v["max"], v["vs_betweenness"], v["vs_random"]
        ('holds', 'does not hold', 'not measured', 'holds')
    """

    def word(ok: bool | None) -> str:
        return "not measured" if ok is None else "holds" if ok else "does not hold"

    out: dict[str, dict[str, str]] = {}
    for family, per_set in families.items():
        ev = per_set.get("evaluation", {})
        s = ev.get(smile)
        b, r = ev.get("betweenness"), ev.get("random")
        out[family] = {
            "mean": word(None if s is None else s["ratio_mean"] <= 0.75),
            "max": word(None if s is None else s["ratio_max"] <= 0.9 and s["ratio_max_ci"][1] < 1),
            "vs_betweenness": word(
                None if s is None or b is None else s["ratio_mean"] <= b["ratio_mean"]
            ),
            "vs_random": word(
                None if s is None or r is None else s["ratio_mean"] < r["ratio_mean"]
            ),
        }
    return out


def smile_variants(rules: Sequence[str]) -> list[str]:
    """The rules of ``rules`` that are SMILe's interest with a mechanism beyond the paper
    (``smile_*``, e.g. ``smile_betweenness``): the goals are judged for each of them too.

    Example:
        >>> smile_variants(["smile", "smile_betweenness", "betweenness"])
        ['smile_betweenness']
    """
    return [r for r in rules if r.startswith("smile_")]


# --- report ---------------------------------------------------------------------------------------
def _break_even_cell(v: float | str) -> str:
    return v if isinstance(v, str) else f"{v:.1f}"


def format_tables(results: Mapping[str, Any]) -> str:
    """The markdown tables: per family and set, per map, the development bill, the goals."""
    cfg = results["config"]
    rules = split_list(cfg["rules"])
    lines = [
        f"Generated maps ({cfg['maps_per_family']} per family and set), Table 1 protocol: "
        f"{cfg['goals']} random goals, {cfg['episodes']} episodes, {cfg['seeds']} development "
        f"seeds, the {LEARNER} learner. rule / Q-learning ratio of the mean (max) cost over "
        "goals; per family and set the mean over maps [95% bootstrap CI over maps].",
        "",
        "### Per family and set",
        "",
    ]
    rows = []
    for family, per_set in results["families"].items():
        for name, per_rule in per_set.items():
            cells = []
            for rule in rules:
                a = per_rule[rule]
                cells.append(
                    f"{ci_cell(a['ratio_mean'], a['ratio_mean_ci'], '.2f')} "
                    f"({ci_cell(a['ratio_max'], a['ratio_max_ci'], '.2f')})"
                )
            rows.append([family, name, str(next(iter(per_rule.values()))["maps"]), *cells])
    lines += table(["family", "set", "maps", *rules], rows)
    lines += ["", "### Per map (ratio mean (max) [95% bootstrap CI across seeds])", ""]
    rows = []
    for rec in results["maps"]:
        cells = [
            f"{ci_cell(r['ratio_mean'], r['ratio_mean_ci'], '.2f')} "
            f"({ci_cell(r['ratio_max'], r['ratio_max_ci'], '.2f')}), wins "
            f"{100 * r['win_rate']:.0f}%"
            for r in (rec["rules"][rule] for rule in rules)
        ]
        rows.append([rec["map"], rec["set"], str(rec["free_cells"]), *cells])
    lines += table(["map", "set", "free cells", *rules], rows)
    lines += [
        "",
        "### The development bill (primitive steps of one option set; steps saved per task "
        "against Q-learning; break-even = development / saved, in tasks)",
        "",
    ]
    rows = []
    for rec in results["maps"]:
        cells = [
            f"{r['development_steps']:.0f} / {r['steps_saved_per_task']:.0f} / "
            f"{_break_even_cell(r['break_even_tasks'])}"
            for r in (rec["rules"][rule] for rule in rules)
        ]
        rows.append([rec["map"], f"{rec[Q]['mean']:.0f}", *cells])
    lines += table(["map", "Q-learning steps per task", *rules], rows)
    lines += [
        "",
        "### The goals on the evaluation maps (SMILe/Q mean <= 0.75; max <= 0.9 with the CI's "
        "upper end < 1; SMILe's mean ratio <= betweenness's; < random subgoals')",
        "",
    ]
    lines += _verdict_table(results["verdicts"])
    for rule, per_family in results.get("verdicts_by_rule", {}).items():
        lines += ["", f"### The goals for {rule} (the same goals, its column as SMILe's)", ""]
        lines += _verdict_table(per_family)
    if results.get("minigrid"):
        lines += _minigrid_tables(results, rules)
    return "\n".join(lines) + "\n"


def _verdict_table(per_family: Mapping[str, Mapping[str, str]]) -> list[str]:
    """One table of :func:`verdicts`: a row per family."""
    rows = [
        [family, v["mean"], v["max"], v["vs_betweenness"], v["vs_random"]]
        for family, v in per_family.items()
    ]
    return table(["family", "mean", "max", "vs betweenness", "vs random"], rows)


def _minigrid_tables(results: Mapping[str, Any], rules: Sequence[str]) -> list[str]:
    """The MiniGrid worlds' rows: ratios and the development bill (no family, no verdict)."""
    lines = [
        "",
        "### MiniGrid worlds (ratio mean (max) [95% bootstrap CI across seeds]; fixed worlds: "
        "the selection / evaluation split does not apply, nothing was chosen on them, and they "
        "enter no family's mean and no verdict)",
        "",
    ]
    recs = results["minigrid"]
    skipped = results.get("skipped_rules", {})
    rows = []
    for rec in recs:
        cells = []
        for rule in rules:
            r = rec["rules"].get(rule)
            if r is None:
                cells.append(f"skipped: {skipped.get(rec['map'], {}).get(rule, 'not run')}")
                continue
            cells.append(
                f"{ci_cell(r['ratio_mean'], r['ratio_mean_ci'], '.2f')} "
                f"({ci_cell(r['ratio_max'], r['ratio_max_ci'], '.2f')}), wins "
                f"{100 * r['win_rate']:.0f}%"
            )
        rows.append([rec["map"].removeprefix(MINIGRID_PREFIX), str(rec["free_cells"]), *cells])
    lines += table(["world", "goal cells", *rules], rows)
    lines += ["", "Their development bill (as above: development / saved / break-even):", ""]
    rows = []
    for rec in recs:
        cells = [
            "skipped"
            if rule not in rec["rules"]
            else f"{rec['rules'][rule]['development_steps']:.0f} / "
            f"{rec['rules'][rule]['steps_saved_per_task']:.0f} / "
            f"{_break_even_cell(rec['rules'][rule]['break_even_tasks'])}"
            for rule in rules
        ]
        rows.append([rec["map"].removeprefix(MINIGRID_PREFIX), f"{rec[Q]['mean']:.0f}", *cells])
    lines += table(["world", "Q-learning steps per task", *rules], rows)
    return lines


# --- the experiment -------------------------------------------------------------------------------
def run(cfg: GeneralizeConfig) -> dict[str, Any]:
    """Run compare on every map; write results.json, table.md, timing.json (and compare/).

    Returns:
        the results dict (also in ``results.json``).
    """
    cfg.validate()
    t0 = time.perf_counter()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)  # compare.run checks and makes out/compare
    res = compare.run(cfg.compare())
    records = [
        map_record(
            m,
            name,
            res["four_room"][m][LEARNER]["summary"],
            res["development_primitive_steps"][m],
        )
        for m, name in cfg.map_sets().items()
    ]
    families = aggregate(records, cfg.seed)
    results: dict[str, Any] = {
        "experiment": "generalize",
        "config": cfg.results_config(),
        "maps": records,
        "families": families,
        "verdicts": verdicts(families),
        "engines": res["engines"],
    }
    variants = smile_variants(cfg.rule_list())
    if variants:  # the goals judged for each SMILe variant too (absent from older results)
        results["verdicts_by_rule"] = {r: verdicts(families, smile=r) for r in variants}
    if cfg.minigrid:  # their own rows: no family, no set, no verdict
        results["minigrid"] = [
            map_record(
                m,
                FIXED,
                res["four_room"][m][LEARNER]["summary"],
                res["development_primitive_steps"][m],
            )
            for m in cfg.minigrid_list()
        ]
        skipped = {m: skipped_rules(m, cfg.rule_list()) for m in cfg.minigrid_list()}
        if any(skipped.values()):
            results["skipped_rules"] = {m: v for m, v in skipped.items() if v}
    timing = {"jobs": res["timing"]["jobs"], "wall_s": time.perf_counter() - t0}
    return write_outputs(out, results, timing, format_tables(results))


# --- command line ---------------------------------------------------------------------------------
def add_cli(subparsers: Any) -> None:
    """Register ``smile-sb3 reproduce generalize``."""
    add_config_parser(
        subparsers,
        GeneralizeConfig,
        cli_runner(GeneralizeConfig, run, format_tables, " and table.md"),
        "generalize",
        help="the Table 1 protocol and the subgoal rules on generated maps (issue 21)",
        description="Run compare's protocol (recommended learner) on --maps-per-family generated "
        "maps of each family, on selection and evaluation map seeds, and write results.json and "
        "table.md to --out: per map, per family and set, the development bill and the goals.",
    )
