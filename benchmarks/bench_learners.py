"""Task learners with interruption, intra-option learning and primitive-first ties (issue 9).

Prints figures; not a test.

1. Table 1 ratios for the five learner rows (SMDP Q-learning as in the paper; + interruption;
   + intra-option learning (Macro-Q); both; both + greedy ties broken among primitives first),
   on Four-Room 13x13 and 10x10: SMILe/Q and Random/Q, each the ratio of the per-development-
   seed mean (or max) over goals of the total primitive steps of the first 100 episodes, then
   the mean over seeds (Table 1's protocol, ``smile_sb3.experiments.four_room``: the same
   option sets, goals and task seeds, so the SMDP row is ``reproduce four-room --paper-literal``
   at the same sizes). Q-learning on primitives is the same learner in every row (no options:
   the flags change nothing there), so it runs once.
2. The generic learner's primitive steps per second on a Four-Room task with SMILe's options,
   plain and with each flag, as a ratio to the plain learner measured in the same run
   (interleaved repeats, best of each).

Every task goes through :func:`run_task`, which takes ``--engine``: ``python`` (OptionQLearning)
or ``compiled`` (the compiled engine, :mod:`smile_sb3.engine`).

Run: ``python benchmarks/bench_learners.py [--goals 200] [--seeds 3] [--jobs 1]``
(``--speed-only`` skips part 1; ``--json FILE`` also writes the figures as JSON).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from typing import Any

import numpy as np

from smile_sb3.experiments.four_room import (
    _KEY_TASK,
    METHODS,
    FourRoomConfig,
    develop_random,
    develop_smile,
    draw_goals,
    goal_world,
    learn_goal,
    learn_goal_compiled,
)
from smile_sb3.experiments.runner import run_tasks, task_seed
from smile_sb3.options import OptionSet
from smile_sb3.tabular import PAPER_LITERAL

#: The five rows of the issue's table: OptionQLearning flags.
ROWS: dict[str, dict[str, Any]] = {
    "SMDP Q-learning (paper)": PAPER_LITERAL,
    "+ interruption": {"interrupt": True, "intra_option": False, "tie_break": "random"},
    "+ intra-option (Macro-Q)": {"interrupt": False, "intra_option": True, "tie_break": "random"},
    "interruption + Macro-Q": {"interrupt": True, "intra_option": True, "tie_break": "random"},
    "both + primitive ties": {"interrupt": True, "intra_option": True, "tie_break": "primitives"},
}
ENGINES = ("python", "compiled")


def run_task(
    engine: str, cfg: FourRoomConfig, options: OptionSet | None, goal: int, seed: int
) -> int:
    """Total primitive steps of one Table 1 task (``cfg``'s learner flags) on ``engine``."""
    if engine == "python":
        return int(learn_goal(cfg, options, goal, seed)["steps"])
    world = goal_world(cfg, goal)
    return int(learn_goal_compiled(cfg, options, world, seed)["steps"])


_W: dict[str, Any] = {}


def _init(engine: str, cfgs: dict[str, FourRoomConfig], sets: dict[str, Any]) -> None:
    _W.clear()
    _W.update(engine=engine, cfgs=cfgs, sets={k: _decode(v) for k, v in sets.items()})


def _decode(hx: str | None) -> OptionSet | None:
    return None if hx is None else OptionSet.from_bytes(bytes.fromhex(hx))


def _task(t: tuple[str, str, str, int, int, int, int]) -> int:
    mp, row, method, dev, gi, goal, mi = t
    cfg = _W["cfgs"][f"{mp}/{row}"]
    seed = task_seed(cfg.seed, _KEY_TASK, dev, gi, mi)  # the seeds of reproduce four-room
    return run_task(_W["engine"], cfg, _W["sets"][f"{mp}/{method}/{dev}"], goal, seed)


def table(args: argparse.Namespace) -> dict[str, Any]:
    """Part 1: per map and row, SMILe/Q and Random/Q (mean and max), with the raw means."""
    cfgs: dict[str, FourRoomConfig] = {}
    sets: dict[str, str | None] = {}
    goals: dict[str, list[int]] = {}
    t0 = time.perf_counter()
    for mp in args.maps:
        base = FourRoomConfig(map=mp, goals=args.goals, seeds=args.seeds, progress=False)
        base.validate()
        goals[mp] = draw_goals(base).tolist()
        for row, flags in ROWS.items():
            cfgs[f"{mp}/{row}"] = dataclasses.replace(base, **flags)
        for dev in range(args.seeds):
            sets[f"{mp}/q_learning/{dev}"] = None
            sets[f"{mp}/smile/{dev}"] = develop_smile(base, dev)["options"]
            sets[f"{mp}/random/{dev}"] = develop_random(base, dev)["options"]
    t_dev = time.perf_counter() - t0
    first = next(iter(ROWS))
    tasks = []
    for mp in args.maps:
        for dev in range(args.seeds):
            for gi, g in enumerate(goals[mp]):
                tasks.append((mp, first, "q_learning", dev, gi, g, METHODS.index("q_learning")))
                for row in ROWS:
                    for m in ("random", "smile"):
                        tasks.append((mp, row, m, dev, gi, g, METHODS.index(m)))
    t1 = time.perf_counter()
    res = run_tasks(
        _task, tasks, args.jobs, initializer=_init, initargs=(args.engine, cfgs, sets),
        desc="tasks", progress=args.progress,
    )  # fmt: skip
    t_tasks = time.perf_counter() - t1
    steps: dict[tuple[str, str, str, int], list[int]] = {}
    for (mp, row, m, dev, _gi, _g, _mi), r in zip(tasks, res):
        steps.setdefault((mp, row, m, dev), []).append(r)
    out: dict[str, Any] = {}
    for mp in args.maps:
        q = [np.asarray(steps[(mp, first, "q_learning", d)], float) for d in range(args.seeds)]
        out[mp] = {"q_learning_mean": float(np.mean([x.mean() for x in q]))}
        for row in ROWS:
            entry: dict[str, float] = {}
            for m in ("smile", "random"):
                x = [np.asarray(steps[(mp, row, m, d)], float) for d in range(args.seeds)]
                entry[f"{m}_mean_steps"] = float(np.mean([v.mean() for v in x]))
                entry[f"{m}/q_mean"] = float(np.mean([v.mean() / w.mean() for v, w in zip(x, q)]))
                entry[f"{m}/q_max"] = float(np.mean([v.max() / w.max() for v, w in zip(x, q)]))
            out[mp][row] = entry
    out["timing"] = {
        "development_s": t_dev,
        "tasks_s": t_tasks,
        "task_primitive_steps": int(sum(res)),
        "task_primitive_steps_per_s": sum(res) / max(t_tasks, 1e-9),
    }
    return out


def speed(args: argparse.Namespace) -> dict[str, Any]:
    """Part 2: primitive steps per CPU second, plain and with each flag (ratio to plain).

    Two workloads on the same task: ``learning`` (epsilon 0.2, the learners of part 1; the
    flags change what the agent does, e.g. interrupted options mean more decisions per
    primitive step) and ``uniform`` (epsilon 1: every decision is a uniform draw over the
    available actions, so intra_option and tie_break leave the trajectory unchanged and the
    ratio is their compute cost alone). CPU time of this process (``time.process_time``), so
    other processes on the machine do not count; best of ``--repeats`` interleaved runs.
    """
    base = FourRoomConfig(map="13x13", seeds=1, goals=1, progress=False)
    options = _decode(develop_smile(base, 0)["options"])
    variants: dict[str, dict[str, Any]] = {
        "plain (paper)": ROWS["SMDP Q-learning (paper)"],
        "interrupt": {**PAPER_LITERAL, "interrupt": True},
        "intra_option": {**PAPER_LITERAL, "intra_option": True},
        "tie_break=primitives": {**PAPER_LITERAL, "tie_break": "primitives"},
        "all three": ROWS["both + primitive ties"],
    }
    out: dict[str, Any] = {}
    goal = 103  # the far corner
    for workload, eps in (("learning", base.exploration_rate), ("uniform", 1.0)):
        best: dict[str, float] = {k: 0.0 for k in variants}
        for rep in range(args.repeats):
            for name, flags in variants.items():
                cfg = dataclasses.replace(
                    base, episodes=args.speed_episodes, exploration_rate=eps, **flags
                )
                t = time.process_time()
                n = run_task("python", cfg, options, goal, 1000 + rep)
                best[name] = max(best[name], n / max(time.process_time() - t, 1e-9))
        plain = best["plain (paper)"]
        out[workload] = {k: {"steps_per_s": v, "cost_vs_plain": plain / v} for k, v in best.items()}
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--goals", type=int, default=200)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--maps", type=lambda s: s.split(","), default=["13x13", "10x10"])
    p.add_argument("--engine", choices=ENGINES, default="python")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--speed-episodes", type=int, default=100)
    p.add_argument("--speed-only", action="store_true")
    p.add_argument("--no-progress", dest="progress", action="store_false")
    p.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = p.parse_args()
    results: dict[str, Any] = {"args": vars(args)}
    print("primitive steps per CPU second, Four-Room 13x13 with SMILe's options (python engine):")
    results["speed"] = speed(args)
    for workload, rows in results["speed"].items():
        print(f"  {workload} (epsilon {0.2 if workload == 'learning' else 1.0}):")
        for name, v in rows.items():
            print(f"    {name:22s} {v['steps_per_s']:>10,.0f}/s   cost x{v['cost_vs_plain']:.2f}")
    sys.stdout.flush()
    if not args.speed_only:
        print(
            f"\nTable 1 ratios, {args.goals} goals x {args.seeds} development seeds, engine "
            f"{args.engine} (per seed: mean or max over goals; then the mean over seeds)"
        )
        results["table"] = {}
        for mp in args.maps:  # one map at a time, printed as soon as it is done
            tab = table(argparse.Namespace(**{**vars(args), "maps": [mp]}))
            results["table"][mp] = tab[mp]
            results["table"][f"timing_{mp}"] = t = tab["timing"]
            print(f"\n{mp} (Q-learning mean {tab[mp]['q_learning_mean']:,.0f} steps)")
            print("| task learner | SMILe/Q mean | SMILe/Q max | Random/Q mean | Random/Q max |")
            print("|---|---|---|---|---|")
            for row in ROWS:
                e = tab[mp][row]
                print(
                    f"| {row} | {e['smile/q_mean']:.2f} | {e['smile/q_max']:.2f} | "
                    f"{e['random/q_mean']:.2f} | {e['random/q_max']:.2f} |"
                )
            print(
                f"development {t['development_s']:.0f} s; tasks {t['tasks_s']:.0f} s, "
                f"{t['task_primitive_steps']:,} primitive steps "
                f"({t['task_primitive_steps_per_s']:,.0f}/s)",
                flush=True,
            )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
