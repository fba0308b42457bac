"""Benchmark: SMILe on MiniGrid through :class:`~smile_sb3.wrappers.MiniGridState`.

Three parts, each written to ``OUT/results.json`` (and rendered to ``OUT/table.md``):

- ``speed``: primitive steps per second of a random walk (left / right / forward) on
  MiniGrid-FourRooms-v0: MiniGrid itself (``gym.make``, its egocentric image built every step),
  the adapter building that image anyway (``skip_obs=False``) and the adapter skipping it
  (``skip_obs=True``, the default), measured side by side in one process, ``--repeats``
  interleaved rounds (median per variant; the ratio is what to read on a noisy machine).
- ``fourrooms``: the Table 1 protocol on MiniGrid-FourRooms-v0, layout of seed 0 (the agent
  starts where that layout puts it), actions left / right / forward. For each of ``--seeds``
  development seeds:
  4 SMILe skills (``SMILe`` defaults on ``make_minigrid(..., develop=True)``: goal removed,
  MiniGrid's step cap 1000) and 4 options to random subgoals (``subgoal_rule="random"``, same
  acquisition). Then ``--goals`` goal cells drawn uniformly (seed ``--goal-seed``) from
  ``free_cells()``; for each (development seed, goal, method) ``OptionQLearning`` (alpha 0.6,
  epsilon 0.2, gamma 0.95, the package defaults otherwise) learns from scratch for 100 episodes
  of at most 1000 primitive steps (MiniGrid's ``max_steps``) with primitives only (Q), the
  random-subgoal options (Random) or the SMILe options (SMILe); the sum of primitive steps is
  recorded, as in Table 1. Ratios as in ``reproduce four-room``: per development seed, mean
  (max) over goals of SMILe's steps over the mean (max) of Q's; mean over seeds [95%
  bootstrap CI across seeds]. ``--engine compiled`` (the default) runs development
  (``SMILe(engine="auto")``) and the tasks (:class:`~smile_sb3.engine.CompiledQLearning`, the
  same learner and settings, on each goal's world: the task-free world tabulated once through
  ``MiniGridState``'s ``get_state`` / ``set_state``, the goal's reward and termination patched
  in, :meth:`smile_sb3.experiments.worlds.MiniGridWorld.goal_world`, which is what tabulating
  the goal's env gives, as ``reproduce compare``'s MiniGrid maps have it) on the compiled
  engine, falling back to the Python path (and saying so) for an env that does not tabulate;
  ``--engine python`` runs both on the wrappers (``OptionsWrapper`` + ``OptionQLearning``).
  ``results.json`` records which engine ran each stage (``fourrooms.engines``, and each
  development's ``engines``).

  *The engine's reward at the goal.* MiniGrid pays ``1 - 0.9 t / max_steps`` on reaching the
  goal at step ``t``; a tabulated world has one reward per transition, recorded as on a first
  step (``1 - 0.9 / 1000 = 0.9991``, see :class:`smile_sb3.engine.StateHook`). The protocol's
  measure does not change: it is the primitive steps of each episode, which ends where the
  agent enters the goal cell (the same transitions terminate on both engines) or after 1000
  steps (the same cap), summed over the task's 100 episodes; no reward enters it. What differs
  is the learner's signal: a constant terminal reward instead of one that shrinks with the
  episode's length. With a single terminal reward and no other, the reward's size scales
  every learned value alike (``Q*(s, a) = r * gamma^d``), so the greedy choices it leads to are
  the same; while learning, the Python path's targets vary from episode to episode, so the
  two engines' step counts are draws of the same measure on near-identical learning problems,
  not the same numbers.
- ``events``: MiniGrid-DoorKey-8x8-v0 and MiniGrid-Unlock-v0 (layout of seed 0, actions
  left / right / forward / pickup / toggle, goal removed): 4 SMILe skills per development seed
  (``--event-seeds``). For each skill: its subgoal (what the agent holds, the door) and the
  events its option fires when run once from the start state, if it can start there (the
  wrapper's ``info["option_events"]``: every primitive step's ``info["events"]``). Development
  as in ``fourrooms`` with ``--engine``'s default (``SMILe(engine="auto")``: on the compiled
  engine where the world tabulates); ``babbling_events`` counts every primitive step's events
  (results of 2026-12-17 counted each decision's last primitive step). Summary per world:
  seeds with a skill whose subgoal holds the key ("key picked up"), whose subgoal has the door
  open ("door open"), and seeds where some option run from the start picks up the key / opens
  the door.
- ``events_all``: the same with all seven actions (``actions="all"``: drop too, so the
  observation also holds where the key lies).
- ``engine_check``: ``fourrooms``' tasks on both engines with the same options and task seeds
  (``--check-goals`` goals x ``--check-seeds`` development seeds): how far the compiled
  engine's step counts are from the Python path's (see *the engine's reward at the goal*).

Run (all parts; what ``benchmarks/results/minigrid/`` holds, its parts run as its table says)::

    python benchmarks/bench_minigrid.py --goals 30 --seeds 5

``--parts speed,fourrooms`` runs some; ``--resume`` keeps parts already in ``OUT/results.json``
(a finished part is written at once; ``--redo`` runs the listed ones again); without it an
existing results file is refused.
``--render`` only rewrites ``OUT/table.md`` from ``OUT/results.json``. Nothing here chooses a
setting: every number is of the package defaults.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import smile_sb3
from smile_sb3 import OptionQLearning, OptionSet, OptionsWrapper, SMILe, StateIndexer
from smile_sb3._lock import lock_output
from smile_sb3.experiments.runner import run_tasks, task_seed
from smile_sb3.experiments.settings import ProtocolSettings
from smile_sb3.experiments.stats import bootstrap_ci
from smile_sb3.experiments.worlds import MiniGridWorld
from smile_sb3.options import atomic_write_bytes
from smile_sb3.wrappers.minigrid import MiniGridState, make_minigrid

FOUR_ROOMS = "MiniGrid-FourRooms-v0"
EVENT_WORLDS = ("MiniGrid-DoorKey-8x8-v0", "MiniGrid-Unlock-v0")
TASK: dict[str, Any] = {"learning_rate": 0.6, "exploration_rate": 0.2, "gamma": 0.95}
EPISODES = 100
STEP_CAP = 1000
SKILLS = 4
METHODS = ("q_learning", "random", "smile")
PARTS = ("speed", "fourrooms", "engine_check", "events", "events_all")
REPRODUCE = "python benchmarks/bench_minigrid.py --goals 30 --seeds 5"
"""The command that makes ``benchmarks/results/minigrid/`` (all parts; each part's own command
is in its ``meta``)."""
ENGINES = ("compiled", "python")
WORLD = MiniGridWorld(FOUR_ROOMS)  # layout of seed 0
"""The FourRooms world of the tasks (``compare --maps minigrid:MiniGrid-FourRooms-v0``'s)."""
TASKS = ProtocolSettings(map=f"minigrid:{FOUR_ROOMS}", step_cap=STEP_CAP)
"""What :data:`WORLD` reads of the tasks: their step cap."""


# --- speed ---------------------------------------------------------------------------------
def _walk(env: gym.Env, actions: list[int]) -> float:
    env.reset(seed=0)
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return len(actions) / (time.perf_counter() - t)


def part_speed(args: argparse.Namespace) -> dict[str, Any]:
    import minigrid  # noqa: F401  (registers the ids)

    actions = np.random.default_rng(0).integers(0, 3, args.speed_steps).tolist()
    variants = {
        "minigrid": lambda: gym.make(FOUR_ROOMS, max_steps=STEP_CAP),
        "adapter_with_image": lambda: MiniGridState(
            gym.make(FOUR_ROOMS), max_steps=STEP_CAP, skip_obs=False
        ),
        "adapter": lambda: MiniGridState(gym.make(FOUR_ROOMS), max_steps=STEP_CAP),
    }
    rounds: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(args.repeats):
        for name, make in variants.items():
            rounds[name].append(_walk(make(), actions))
    median = {k: statistics.median(v) for k, v in rounds.items()}
    per_round = [a / m for a, m in zip(rounds["adapter"], rounds["minigrid"])]
    return {
        "steps_per_round": args.speed_steps,
        "steps_per_s": rounds,
        "median_steps_per_s": median,
        "adapter_over_minigrid_per_round": per_round,
        "adapter_over_minigrid": statistics.median(per_round),
        "adapter_over_adapter_with_image": statistics.median(
            a / m for a, m in zip(rounds["adapter"], rounds["adapter_with_image"])
        ),
    }


# --- development ---------------------------------------------------------------------------
def _develop(
    task: tuple[str, int, str, int, str] | tuple[str, int, str, int, str, str],
) -> dict[str, Any]:
    env_id, dev, rule, skills, actions, *rest = task
    engine = rest[0] if rest else "compiled"
    env = make_minigrid(env_id, develop=True, actions=actions)
    t, cpu = time.perf_counter(), time.process_time()
    agent = SMILe(
        env, seed=dev, subgoal_rule=rule, engine="auto" if engine == "compiled" else "python"
    )
    options = agent.develop(skills)
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    steps = sum(
        r.steps.get("babbling_primitive", 0) + r.steps.get("acquisition_primitive", 0)
        for r in agent.records
    )
    ix = StateIndexer(env.observation_space)
    return {
        "env": env_id,
        "dev_seed": dev,
        "subgoal_rule": rule,
        "wall_s": wall,
        "cpu_s": cpu,
        "primitive_steps": int(steps),
        "subgoals": [int(s) for s in options.subgoals],
        "subgoal_states": [env.describe(ix.observation(s)) for s in options.subgoals],
        "acquisition_reached": [int(r.steps.get("acquisition_reached", 0)) for r in agent.records],
        "babbling_events": [r.events for r in agent.records],
        "engines": sorted({e for r in agent.records for e in r.engines.values()}),
        "options": options.to_bytes().hex(),
    }


# --- tasks ---------------------------------------------------------------------------------
def _task(task: tuple[int, tuple[int, int], str, str | None, int]) -> dict[str, Any]:
    dev, goal, method, options_hex, seed = task
    env = WORLD.task_env(TASKS, goal)
    options = None if options_hex is None else OptionSet.from_bytes(bytes.fromhex(options_hex))
    wrapped = OptionsWrapper(env, options, gamma=TASK["gamma"], max_option_steps=STEP_CAP)
    model = OptionQLearning(wrapped, seed=seed, **TASK)
    t = time.perf_counter()
    model.learn(2**62, max_episodes=EPISODES, log_interval=0)
    return _task_record(dev, goal, method, model, list(model.episode_lengths), t, "python")


def _task_record(
    dev: int, goal: Any, method: str, model: Any, lengths: list[int], t0: float, engine: str
) -> dict[str, Any]:
    """One task's row of results.json (either engine's learner after ``learn``)."""
    return {
        "dev_seed": dev,
        "goal": list(goal),
        "method": method,
        "steps": int(model.num_primitive_steps),
        "decisions": int(model.num_timesteps),
        "capped_episodes": sum(1 for x in lengths if x >= STEP_CAP),
        "seconds": time.perf_counter() - t0,
        "engine": engine,
    }


_WORLDS: dict[tuple[int, int], Any] = {}
"""The tabulated goal worlds of the compiled tasks, ``{goal: (world, step_cap)}`` (installed
in each worker by :func:`_install_worlds`, not pickled with every task)."""


def _install_worlds(worlds: dict[tuple[int, int], Any]) -> None:
    _WORLDS.clear()
    _WORLDS.update(worlds)


_BASE: list[Any] = []
"""The task-free world of the tasks, tabulated once (in the process that builds the worlds)."""


def _goal_world(goal: tuple[int, int]) -> tuple[Any, int | None] | str:
    """The goal's task world on the engine: ``(world, step_cap)``, or why it cannot be."""
    try:
        if not _BASE:
            _BASE.append(WORLD.base_world(TASKS))
        world = WORLD.goal_world(TASKS, _BASE[0], goal)
    except (TypeError, ValueError) as exc:  # WorldDescriptionError, TabulationError
        return f"{type(exc).__name__}: {exc}"
    return world, world.step_cap


def _task_compiled(task: tuple[int, tuple[int, int], str, str | None, int]) -> dict[str, Any]:
    """:func:`_task` on the compiled engine: CompiledQLearning on the goal's world."""
    from smile_sb3.engine import CompiledQLearning

    dev, goal, method, options_hex, seed = task
    world, step_cap = _WORLDS[(goal[0], goal[1])]
    options = None if options_hex is None else OptionSet.from_bytes(bytes.fromhex(options_hex))
    t = time.perf_counter()
    model = CompiledQLearning(
        world, options, seed=seed, max_option_steps=STEP_CAP, step_cap=step_cap, **TASK
    )
    model.learn(EPISODES)
    return _task_record(dev, goal, method, model, model.episode_lengths.tolist(), t, "compiled")


def _ci(values: list[float]) -> list[float]:
    lo, hi = bootstrap_ci(values)
    return [float(np.mean(values)), lo, hi]


def _summarize(
    results: list[dict[str, Any]], goals: list[tuple[int, int]], n_dev: int
) -> dict[str, Any]:
    """Table 1's figures of the tasks: per method the mean and max steps over goals, and the
    ratios SMILe / Q, Random / Q and SMILe / Random (per development seed, then the mean over
    seeds [95% bootstrap CI across seeds]; ``goals_better``: the share of (seed, goal) pairs
    where the method took fewer steps than the other)."""
    by = {(r["dev_seed"], tuple(r["goal"]), r["method"]): r["steps"] for r in results}
    summary: dict[str, Any] = {}
    for method in METHODS:
        means = [np.mean([by[(d, g, method)] for g in goals]) for d in range(n_dev)]
        maxes = [np.max([by[(d, g, method)] for g in goals]) for d in range(n_dev)]
        summary[method] = {"mean_steps": _ci(means), "max_steps": _ci(maxes)}
    for method, base in (("smile", "q_learning"), ("random", "q_learning"), ("smile", "random")):
        mean_r, max_r, better = [], [], []
        for d in range(n_dev):
            m = [by[(d, g, method)] for g in goals]
            q = [by[(d, g, base)] for g in goals]
            mean_r.append(float(np.mean(m) / np.mean(q)))
            max_r.append(float(np.max(m) / np.max(q)))
            better += [a < b for a, b in zip(m, q)]
        key = f"{method}_over_{'q' if base == 'q_learning' else base}"
        summary[key] = {
            "mean": _ci(mean_r),
            "max": _ci(max_r),
            "per_seed_mean": mean_r,
            "goals_better": float(np.mean(better)),
        }
    return summary


def _draw_goals(n: int, seed: int) -> list[tuple[int, int]]:
    """``n`` goal cells drawn uniformly without replacement (seed ``seed``) from the free cells."""
    cells = WORLD.goal_cells()
    pick = np.random.default_rng(seed).choice(len(cells), n, replace=False)
    return [(int(cells[i][0]), int(cells[i][1])) for i in sorted(pick)]


def part_fourrooms(args: argparse.Namespace) -> dict[str, Any]:
    devs = [(FOUR_ROOMS, d, rule, SKILLS, "auto", args.engine) for d in range(args.dev_seeds)
            for rule in ("smile", "random")]  # fmt: skip
    t0 = time.perf_counter()
    developed = run_tasks(_develop, devs, args.jobs, desc="develop FourRooms")
    dev_wall = time.perf_counter() - t0
    sets = {(r["dev_seed"], r["subgoal_rule"]): r["options"] for r in developed}
    goals = _draw_goals(args.goals, args.goal_seed)
    tasks = []
    for d in range(args.dev_seeds):
        for gi, goal in enumerate(goals):
            for mi, method in enumerate(METHODS):
                opts = None if method == "q_learning" else sets[(d, method)]
                tasks.append((d, goal, method, opts, task_seed(args.seed, d, gi, mi)))
    t0 = time.perf_counter()
    fallback: dict[str, str] = {}
    if args.engine == "compiled":
        worlds: dict[tuple[int, int], Any] = {}
        for goal in goals:
            got = _goal_world(goal)
            if isinstance(got, str):
                fallback[str(list(goal))] = got
            else:
                worlds[goal] = got
        tabulate_wall = time.perf_counter() - t0
        on_engine = [t for t in tasks if t[1] in worlds]
        done = run_tasks(
            _task_compiled,
            on_engine,
            args.jobs,
            initializer=_install_worlds,
            initargs=(worlds,),
            desc="FourRooms tasks (compiled)",
        )
        rest = [t for t in tasks if t[1] not in worlds]
        if rest:
            print(
                f"the Python path runs {len(rest)} tasks whose world does not tabulate: {fallback}"
            )
        done += run_tasks(_task, rest, args.jobs, desc="FourRooms tasks (python)")
        order = {(t[0], t[1], t[2]): i for i, t in enumerate(tasks)}
        results = sorted(done, key=lambda r: order[(r["dev_seed"], tuple(r["goal"]), r["method"])])
    else:
        tabulate_wall = 0.0
        results = run_tasks(_task, tasks, args.jobs, desc="FourRooms tasks (python)")
    task_wall = time.perf_counter() - t0
    summary = _summarize(results, goals, args.dev_seeds)
    task_steps = sum(r["steps"] for r in results)
    smile_dev = [r for r in developed if r["subgoal_rule"] == "smile"]
    return {
        "env": FOUR_ROOMS,
        "engine": args.engine,
        "engines": {
            "development": sorted({e for r in developed for e in r["engines"]}),
            "tasks": sorted({r["engine"] for r in results}),
        },
        "engine_fallback": fallback,
        "dev_seeds": args.dev_seeds,
        "goals": [list(g) for g in goals],
        "development": [{k: v for k, v in r.items() if k != "options"} for r in developed],
        "smile_develop_cpu_s": _ci([r["cpu_s"] for r in smile_dev]),
        "smile_develop_wall_s": _ci([r["wall_s"] for r in smile_dev]),
        "develop_primitive_steps_per_cpu_s": sum(r["primitive_steps"] for r in developed)
        / sum(r["cpu_s"] for r in developed),
        "tasks": results,
        "summary": summary,
        "task_primitive_steps_per_s": task_steps / sum(r["seconds"] for r in results),
        "wall_s": {"development": dev_wall, "tasks": task_wall, "tabulate": tabulate_wall},
    }


# --- the engines side by side ------------------------------------------------------------------
def part_engine_check(args: argparse.Namespace) -> dict[str, Any]:
    """``fourrooms``' tasks on both engines with the same options and task seeds.

    ``--check-seeds`` development seeds (developed on the engine, as ``fourrooms`` does: the
    same options as its first seeds) and the first ``--check-goals`` of a draw of that many
    goals; every (seed, goal, method) task learned by ``CompiledQLearning`` on the tabulated
    world and by ``OptionQLearning`` on ``OptionsWrapper(MiniGridState)``. Per method: mean
    steps on each engine [95% bootstrap CI across tasks] and the geometric mean over tasks of
    compiled / python steps [CI]; and Table 1's ratios on each engine.
    """
    devs = [(FOUR_ROOMS, d, rule, SKILLS, "auto", "compiled") for d in range(args.check_seeds)
            for rule in ("smile", "random")]  # fmt: skip
    developed = run_tasks(_develop, devs, args.jobs, desc="develop FourRooms")
    sets = {(r["dev_seed"], r["subgoal_rule"]): r["options"] for r in developed}
    goals = _draw_goals(args.check_goals, args.goal_seed)
    tasks = []
    for d in range(args.check_seeds):
        for gi, goal in enumerate(goals):
            for mi, method in enumerate(METHODS):
                opts = None if method == "q_learning" else sets[(d, method)]
                tasks.append((d, goal, method, opts, task_seed(args.seed, d, gi, mi)))
    worlds = {}
    for goal in goals:
        got = _goal_world(goal)
        if isinstance(got, str):
            raise SystemExit(f"engine_check: the world of goal {goal} does not tabulate: {got}")
        worlds[goal] = got
    runs = {
        "compiled": run_tasks(
            _task_compiled, tasks, args.jobs, initializer=_install_worlds, initargs=(worlds,),
            desc="engine check (compiled)",
        ),
        "python": run_tasks(_task, tasks, args.jobs, desc="engine check (python)"),
    }  # fmt: skip
    per_method: dict[str, Any] = {}
    for method in METHODS:
        c = [r["steps"] for r in runs["compiled"] if r["method"] == method]
        p = [r["steps"] for r in runs["python"] if r["method"] == method]
        logs = [float(np.log(a / b)) for a, b in zip(c, p)]
        lo, hi = bootstrap_ci(logs)
        per_method[method] = {
            "compiled_mean_steps": _ci([float(x) for x in c]),
            "python_mean_steps": _ci([float(x) for x in p]),
            "compiled_over_python": [float(np.exp(np.mean(logs))), float(np.exp(lo)),
                                     float(np.exp(hi))],
        }  # fmt: skip
    return {
        "goals": [list(g) for g in goals],
        "dev_seeds": args.check_seeds,
        "per_method": per_method,
        "summary": {e: _summarize(r, goals, args.check_seeds) for e, r in runs.items()},
        "tasks": runs,
    }


# --- events --------------------------------------------------------------------------------
def _run_skills(env_id: str, options: OptionSet, actions: str) -> list[dict[str, Any]]:
    runs = []
    for k in range(len(options)):
        env = make_minigrid(env_id, develop=True, actions=actions)
        wrapper = OptionsWrapper(env, options, gamma=TASK["gamma"], max_option_steps=STEP_CAP)
        wrapper.reset(seed=0)
        a = options.n_primitive + k
        if not wrapper.action_masks()[a]:
            runs.append({"from_start": False, "events": [], "reached": False, "steps": 0})
            continue
        _, _, _, _, info = wrapper.step(a)
        runs.append(
            {
                "from_start": True,
                "events": list(info["option_events"]),  # every primitive step's
                "reached": info["option_stop"] == "termination" and not info["option_interrupted"],
                "steps": int(info["option_steps"]),
            }
        )
    return runs


def _develop_events(task: tuple[str, int, str, int, str]) -> dict[str, Any]:
    out = _develop(task)
    options = OptionSet.from_bytes(bytes.fromhex(out.pop("options")))
    out["skill_runs"] = _run_skills(task[0], options, task[4])
    return out


def part_events(args: argparse.Namespace, actions: str = "auto") -> dict[str, Any]:
    tasks = [(w, d, "smile", SKILLS, actions) for w in EVENT_WORLDS
             for d in range(args.event_seeds)]  # fmt: skip
    runs = run_tasks(_develop_events, tasks, args.jobs, desc=f"DoorKey / Unlock ({actions})")
    summary = {}
    for world in EVENT_WORLDS:
        mine = [r for r in runs if r["env"] == world]
        holds = [any(s.get("carrying") for s in r["subgoal_states"]) for r in mine]
        door_open = [
            any(v == "open" for s in r["subgoal_states"] for k, v in s.items() if "door" in k)
            for r in mine
        ]
        fired = [[ev for run in r["skill_runs"] for ev in run["events"]] for r in mine]
        summary[world] = {
            "seeds": len(mine),
            "subgoal_holds_key": int(sum(holds)),
            "subgoal_door_open": int(sum(door_open)),
            "option_from_start_picks_key": int(sum(any("pickup" in e for e in f) for f in fired)),
            "option_from_start_opens_door": int(
                sum(any(e.startswith("open") and e.endswith("door") for e in f) for f in fired)
            ),
            "develop_cpu_s": _ci([r["cpu_s"] for r in mine]),
        }
    return {"actions": actions, "runs": runs, "summary": summary}


def part_events_all(args: argparse.Namespace) -> dict[str, Any]:
    return part_events(args, actions="all")


# --- report --------------------------------------------------------------------------------
def _fmt(ci: list[float], digits: int = 3) -> str:
    return f"{ci[0]:.{digits}f} [{ci[1]:.{digits}f}, {ci[2]:.{digits}f}]"


def _steps(ci: list[float]) -> str:
    return f"{ci[0]:,.0f} [{ci[1]:,.0f}, {ci[2]:,.0f}]"


def _state(s: dict[str, Any]) -> str:
    parts = [f"at {tuple(s['agent'])} facing {s['dir']}"]
    if "carrying" in s:
        parts.append(f"holding the {s['carrying']}" if s["carrying"] else "empty-handed")
    for k, v in s.items():
        if k.startswith(("door@", "box@")):
            parts.append(f"{k.replace('@', ' at ')} {v}")
        elif k not in ("agent", "dir", "carrying") and v is not None:  # a tracked object
            parts.append(f"the {k} at {tuple(v)}")
    return ", ".join(parts)


def _render_events(ev: dict[str, Any]) -> list[str]:
    actions = {
        "auto": "actions left / right / forward / pickup / toggle",
        "all": 'all seven actions (`actions="all"`: drop too, so the key\'s position is observed)',
    }[ev.get("actions", "auto")]
    lines = [
        "",
        f"## DoorKey and Unlock, {actions}: what SMILe's skills reach (4 skills, goal removed)",
        "",
        "| world | seeds | a subgoal holds the key | a subgoal has the door open | "
        "an option from the start picks up the key | ... opens the door | develop CPU s |",
        "|---|---|---|---|---|---|---|",
    ]
    for world, row in ev["summary"].items():
        lines.append(
            f"| {world} | {row['seeds']} | {row['subgoal_holds_key']} | "
            f"{row['subgoal_door_open']} | {row['option_from_start_picks_key']} | "
            f"{row['option_from_start_opens_door']} | {_fmt(row['develop_cpu_s'], 1)} |"
        )
    lines += ["", "Skills per seed (subgoal; events of its option run from the start):", ""]
    for r in ev["runs"]:
        lines.append(f"- {r['env']} seed {r['dev_seed']}:")
        for k, (s, run) in enumerate(zip(r["subgoal_states"], r["skill_runs"])):
            if run["from_start"]:
                what = ", ".join(run["events"]) or "no event"
                what += "; reaches its subgoal" if run["reached"] else "; stops short"
            else:
                what = "cannot start at the start state"
            lines.append(f"  {k + 1}. {_state(s)} ({what})")
    return lines


names_of = {"q_learning": "Q-Learning", "random": "Random subgoals", "smile": "SMILe"}

_RATIOS = (
    ("smile_over_q", "SMILe / Q-Learning"),
    ("random_over_q", "Random subgoals / Q-Learning"),
    ("smile_over_random", "SMILe / Random subgoals"),
)

_TASK_LEARNER = {
    "python": "OptionsWrapper + OptionQLearning",
    "compiled": "CompiledQLearning on the tabulated world",
}


def _engines_line(fr: dict[str, Any]) -> str:
    eng = fr.get("engines", {"development": ["python"], "tasks": ["python"]})
    line = (
        f"Engines (`--engine {fr.get('engine', 'python')}`): development "
        f"{' + '.join(eng['development'])}, tasks {' + '.join(eng['tasks'])}."
    )
    if fr.get("engine") == "compiled":
        line += (
            " On the engine the goal's reward is MiniGrid's on a first step (0.9991) whatever "
            "the step; the measure, primitive steps to the goal, is the same (see the bench's "
            "docstring)."
        )
    return line


def render(results: dict[str, Any]) -> str:
    """The markdown report of ``results`` (what ``OUT/table.md`` holds)."""
    meta = results["meta"]
    lines = [
        "# SMILe on MiniGrid (smile_sb3.wrappers.MiniGridState)",
        "",
        f"Generated by `{REPRODUCE}` (smile-sb3 {meta['version']}, minigrid "
        f"{meta['minigrid']}, {meta['machine']}); each part as run: "
        + "; ".join(
            f"{part}: `{results[part]['meta']['command']}` ({results[part]['meta']['date']})"
            for part in PARTS
            if part in results and "meta" in results[part]
        )
        + ". Mean [95% bootstrap CI across development seeds]; every setting is a package "
        "default, none chosen from these numbers. Seconds are of a shared, busy machine: read "
        "the ratios.",
    ]
    sp = results.get("speed")
    if sp:
        m = sp["median_steps_per_s"]
        ratios = sp.get("adapter_over_minigrid_per_round", [])
        lines += [
            "",
            "## Speed: random walk on MiniGrid-FourRooms-v0, primitive steps/s "
            f"(median of {len(sp['steps_per_s']['adapter'])} interleaved rounds)",
            "",
            "| variant | steps/s |",
            "|---|---|",
            f"| MiniGrid (`gym.make`, image built every step) | {m['minigrid']:,.0f} |",
            f"| MiniGridState, image built (`skip_obs=False`) | {m['adapter_with_image']:,.0f} |",
            f"| MiniGridState (default: image skipped) | {m['adapter']:,.0f} |",
            "",
            f"The adapter runs {sp['adapter_over_minigrid']:.1f}x MiniGrid's own step rate "
            f"(median of the rounds' ratios; rounds {', '.join(f'{x:.1f}x' for x in ratios)}), "
            f"{sp['adapter_over_adapter_with_image']:.1f}x the adapter that builds the image.",
        ]
    fr = results.get("fourrooms")
    if fr:
        s = fr["summary"]
        n_dev = len({r["dev_seed"] for r in fr["development"]})
        lines += [
            "",
            f"## FourRooms (layout of seed 0): {len(fr['goals'])} goals x {n_dev} development "
            f"seeds, {EPISODES} episodes per task (cap {STEP_CAP} steps)",
            "",
            _engines_line(fr),
            "",
            "Sum of primitive steps over the episodes (mean and max over goals):",
            "",
            "| method | mean | max |",
            "|---|---|---|",
        ]
        names = {"q_learning": "Q-Learning", "random": "Random subgoals", "smile": "SMILe"}
        for method in METHODS:
            row = s[method]
            lines.append(
                f"| {names[method]} | {_steps(row['mean_steps'])} | {_steps(row['max_steps'])} |"
            )
        lines += ["", "| ratio | mean | max | goals where better |", "|---|---|---|---|"]
        for key, label in _RATIOS:
            if key not in s:  # results of an older bench
                continue
            row = s[key]
            lines.append(
                f"| {label} | {_fmt(row['mean'])} | {_fmt(row['max'])} | "
                f"{100 * row['goals_better']:.0f}% |"
            )
        lines += [
            "",
            f"Development of 4 SMILe skills: {_fmt(fr['smile_develop_cpu_s'], 1)} CPU s "
            f"({fr['develop_primitive_steps_per_cpu_s']:,.0f} primitive steps per CPU s over "
            f"all developments); tasks {fr['task_primitive_steps_per_s']:,.0f} primitive "
            f"steps/s ({_TASK_LEARNER[fr.get('engine', 'python')]}).",
            "",
            "SMILe subgoals per development seed:",
            "",
        ]
        for r in fr["development"]:
            if r["subgoal_rule"] == "smile":
                where = "; ".join(_state(x) for x in r["subgoal_states"])
                lines.append(f"- seed {r['dev_seed']}: {where}")
    ec = results.get("engine_check")
    if ec:
        lines += [
            "",
            f"## The engines side by side: FourRooms, {len(ec['goals'])} goals x "
            f"{ec['dev_seeds']} development seeds, the same options and task seeds",
            "",
            "Steps per task on the compiled engine (CompiledQLearning, the goal's reward "
            "0.9991 at every step) and on the Python path (OptionQLearning on the wrappers, "
            "MiniGrid's 1 - 0.9 t / 1000); mean [95% bootstrap CI across tasks]; compiled / "
            "python: geometric mean over the paired tasks [CI]:",
            "",
            "| method | compiled | python | compiled / python |",
            "|---|---|---|---|",
        ]
        for method in METHODS:
            row = ec["per_method"][method]
            lines.append(
                f"| {names_of[method]} | {_steps(row['compiled_mean_steps'])} | "
                f"{_steps(row['python_mean_steps'])} | {_fmt(row['compiled_over_python'])} |"
            )
        lines += ["", "| ratio | compiled | python |", "|---|---|---|"]
        for key, label in _RATIOS:
            c, p = ec["summary"]["compiled"][key], ec["summary"]["python"][key]
            lines.append(f"| {label}, mean | {_fmt(c['mean'])} | {_fmt(p['mean'])} |")
    for key in ("events", "events_all"):
        ev = results.get(key)
        if ev:
            lines += _render_events(ev)
    return "\n".join(lines) + "\n"


def _meta(argv: list[str]) -> dict[str, Any]:
    import minigrid

    return {
        "command": "python benchmarks/bench_minigrid.py " + " ".join(argv),
        "date": time.strftime("%Y-%m-%d"),
        "version": smile_sb3.__version__,
        "minigrid": minigrid.__version__,
        "machine": f"{platform.machine()}, {platform.python_version()}",
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--parts", default=",".join(PARTS), help=f"comma-separated: {PARTS}")
    p.add_argument("--out", default="benchmarks/results/minigrid")
    p.add_argument(
        "--seeds", "--dev-seeds", dest="dev_seeds", type=int, default=5,
        help="development seeds of the fourrooms part",
    )  # fmt: skip
    p.add_argument("--goals", type=int, default=30, help="goal cells of the fourrooms part")
    p.add_argument(
        "--engine", choices=ENGINES, default="compiled",
        help="where the fourrooms part develops and learns its tasks",
    )  # fmt: skip
    p.add_argument("--goal-seed", type=int, default=0)
    p.add_argument("--check-goals", type=int, default=10, help="goals of the engine_check part")
    p.add_argument(
        "--check-seeds", type=int, default=3, help="development seeds of the engine_check part"
    )
    p.add_argument("--event-seeds", type=int, default=5)
    p.add_argument("--seed", type=int, default=0, help="base seed of the task learners")
    p.add_argument("--speed-steps", type=int, default=20_000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--resume", action="store_true", help="keep the parts already in OUT")
    p.add_argument("--redo", action="store_true", help="with --resume: run --parts again")
    p.add_argument("--render", action="store_true", help="only rewrite OUT/table.md")
    args = p.parse_args(argv)
    parts = [x for x in args.parts.split(",") if x]
    bad = sorted(set(parts) - set(PARTS))
    if bad:
        p.error(f"--parts: unknown {bad}; choose from {PARTS}")
    out = Path(args.out)
    path = out / "results.json"
    with lock_output(out):
        if args.render:
            results = json.loads(path.read_text())
        else:
            if path.exists() and not args.resume:
                p.error(f"{path} exists: pass --resume to add parts to it, or another --out")
            results = json.loads(path.read_text()) if path.exists() else {}
            for part in parts:
                if part in results and not args.redo:
                    print(f"{part}: kept from {path}")
                    continue
                t = time.perf_counter()
                results[part] = globals()[f"part_{part}"](args)
                results[part]["seconds"] = time.perf_counter() - t
                results[part]["meta"] = results["meta"] = _meta(argv)
                atomic_write_bytes(path, json.dumps(results, indent=1).encode())
                print(f"{part}: done in {results[part]['seconds']:.0f} s, written to {path}")
        atomic_write_bytes(out / "table.md", render(results).encode())
    print(render(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
