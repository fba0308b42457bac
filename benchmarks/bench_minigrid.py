"""Benchmark: SMILe on MiniGrid through :class:`~smile_sb3.wrappers.MiniGridState` (Python path).

Three parts, each written to ``OUT/results.json`` (and rendered to ``OUT/table.md``):

- ``speed``: primitive steps per second of a random walk (left / right / forward) on
  MiniGrid-FourRooms-v0: MiniGrid itself (``gym.make``, its egocentric image built every step),
  the adapter building that image anyway (``skip_obs=False``) and the adapter skipping it
  (``skip_obs=True``, the default), measured side by side in one process, ``--repeats``
  interleaved rounds (median per variant; the ratio is what to read on a noisy machine).
- ``fourrooms``: MiniGrid-FourRooms-v0, layout of seed 0 (the agent starts where that layout
  puts it), actions left / right / forward. For each of ``--dev-seeds`` development seeds:
  4 SMILe skills (``SMILe`` defaults on ``make_minigrid(..., develop=True)``: goal removed,
  MiniGrid's step cap 1000) and 4 options to random subgoals (``subgoal_rule="random"``, same
  acquisition). Then ``--goals`` goal cells drawn uniformly (seed ``--goal-seed``) from
  ``free_cells()``; for each (development seed, goal, method) ``OptionQLearning`` (alpha 0.6,
  epsilon 0.2, gamma 0.95, the package defaults otherwise) learns from scratch for 100 episodes
  of at most 1000 primitive steps (MiniGrid's ``max_steps``) with primitives only (Q), the
  random-subgoal options (Random) or the SMILe options (SMILe); the sum of primitive steps is
  recorded, as in Table 1. Ratios as in ``reproduce four-room``: per development seed, mean
  (max) over goals of SMILe's steps over the mean (max) of Q's; mean over seeds [95%
  bootstrap CI across seeds].
- ``events``: MiniGrid-DoorKey-8x8-v0 and MiniGrid-Unlock-v0 (layout of seed 0, actions
  left / right / forward / pickup / toggle, goal removed): 4 SMILe skills per development seed
  (``--event-seeds``). For each skill: its subgoal (what the agent holds, the door) and the
  events (``info["events"]``) its option fires when run once from the start state, if it can
  start there. Summary per world: seeds with a skill whose subgoal holds the key ("key picked
  up"), whose subgoal has the door open ("door open"), and seeds where some option run from
  the start picks up the key / opens the door.
- ``events_all``: the same with all seven actions (``actions="all"``: drop too, so the
  observation also holds where the key lies).

Run (all parts; about 15 minutes on 2 idle cores; what ``benchmarks/results/minigrid/`` holds)::

    python benchmarks/bench_minigrid.py --goals 10 --jobs 2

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
from smile_sb3.experiments.stats import bootstrap_ci
from smile_sb3.options import atomic_write_bytes
from smile_sb3.wrappers.minigrid import MiniGridState, make_minigrid

FOUR_ROOMS = "MiniGrid-FourRooms-v0"
EVENT_WORLDS = ("MiniGrid-DoorKey-8x8-v0", "MiniGrid-Unlock-v0")
TASK = {"learning_rate": 0.6, "exploration_rate": 0.2, "gamma": 0.95}
EPISODES = 100
STEP_CAP = 1000
SKILLS = 4
METHODS = ("q_learning", "random", "smile")
PARTS = ("speed", "fourrooms", "events", "events_all")
REPRODUCE = "python benchmarks/bench_minigrid.py --goals 10 --jobs 2"
"""The command that made ``benchmarks/results/minigrid/`` (all parts)."""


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
def _develop(task: tuple[str, int, str, int, str]) -> dict[str, Any]:
    env_id, dev, rule, skills, actions = task
    env = make_minigrid(env_id, develop=True, actions=actions)
    t, cpu = time.perf_counter(), time.process_time()
    agent = SMILe(env, seed=dev, subgoal_rule=rule)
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
        "options": options.to_bytes().hex(),
    }


# --- tasks ---------------------------------------------------------------------------------
def _task(task: tuple[int, tuple[int, int], str, str | None, int]) -> dict[str, Any]:
    dev, goal, method, options_hex, seed = task
    env = make_minigrid(FOUR_ROOMS, goal=goal, max_steps=STEP_CAP)
    options = None if options_hex is None else OptionSet.from_bytes(bytes.fromhex(options_hex))
    wrapped = OptionsWrapper(env, options, gamma=TASK["gamma"], max_option_steps=STEP_CAP)
    model = OptionQLearning(wrapped, seed=seed, **TASK)
    t = time.perf_counter()
    model.learn(2**62, max_episodes=EPISODES, log_interval=0)
    lengths = list(model.episode_lengths)
    return {
        "dev_seed": dev,
        "goal": list(goal),
        "method": method,
        "steps": int(model.num_primitive_steps),
        "decisions": int(model.num_timesteps),
        "capped_episodes": sum(1 for x in lengths if x >= STEP_CAP),
        "seconds": time.perf_counter() - t,
    }


def _ci(values: list[float]) -> list[float]:
    lo, hi = bootstrap_ci(values)
    return [float(np.mean(values)), lo, hi]


def part_fourrooms(args: argparse.Namespace) -> dict[str, Any]:
    devs = [(FOUR_ROOMS, d, rule, SKILLS, "auto") for d in range(args.dev_seeds) for rule in
            ("smile", "random")]  # fmt: skip
    t0 = time.perf_counter()
    developed = run_tasks(_develop, devs, args.jobs, desc="develop FourRooms")
    dev_wall = time.perf_counter() - t0
    sets = {(r["dev_seed"], r["subgoal_rule"]): r["options"] for r in developed}
    cells = MiniGridState(gym.make(FOUR_ROOMS)).free_cells()
    pick = np.random.default_rng(args.goal_seed).choice(len(cells), args.goals, replace=False)
    goals = [tuple(int(v) for v in cells[i]) for i in sorted(pick)]
    tasks = []
    for d in range(args.dev_seeds):
        for gi, goal in enumerate(goals):
            for mi, method in enumerate(METHODS):
                opts = None if method == "q_learning" else sets[(d, method)]
                tasks.append((d, goal, method, opts, task_seed(args.seed, d, gi, mi)))
    t0 = time.perf_counter()
    results = run_tasks(_task, tasks, args.jobs, desc="FourRooms tasks")
    task_wall = time.perf_counter() - t0
    by = {(r["dev_seed"], tuple(r["goal"]), r["method"]): r["steps"] for r in results}
    summary: dict[str, Any] = {}
    for method in METHODS:
        means = [np.mean([by[(d, g, method)] for g in goals]) for d in range(args.dev_seeds)]
        maxes = [np.max([by[(d, g, method)] for g in goals]) for d in range(args.dev_seeds)]
        summary[method] = {"mean_steps": _ci(means), "max_steps": _ci(maxes)}
    for method in ("smile", "random"):
        mean_r, max_r, better = [], [], []
        for d in range(args.dev_seeds):
            m = [by[(d, g, method)] for g in goals]
            q = [by[(d, g, "q_learning")] for g in goals]
            mean_r.append(float(np.mean(m) / np.mean(q)))
            max_r.append(float(np.max(m) / np.max(q)))
            better += [a < b for a, b in zip(m, q)]
        summary[f"{method}_over_q"] = {
            "mean": _ci(mean_r),
            "max": _ci(max_r),
            "per_seed_mean": mean_r,
            "goals_better": float(np.mean(better)),
        }
    task_steps = sum(r["steps"] for r in results)
    smile_dev = [r for r in developed if r["subgoal_rule"] == "smile"]
    return {
        "env": FOUR_ROOMS,
        "goals": [list(g) for g in goals],
        "development": [{k: v for k, v in r.items() if k != "options"} for r in developed],
        "smile_develop_cpu_s": _ci([r["cpu_s"] for r in smile_dev]),
        "smile_develop_wall_s": _ci([r["wall_s"] for r in smile_dev]),
        "develop_primitive_steps_per_cpu_s": sum(r["primitive_steps"] for r in developed)
        / sum(r["cpu_s"] for r in developed),
        "tasks": results,
        "summary": summary,
        "task_primitive_steps_per_s": task_steps / sum(r["seconds"] for r in results),
        "wall_s": {"development": dev_wall, "tasks": task_wall},
    }


# --- events --------------------------------------------------------------------------------
class _EventLog(gym.Wrapper):
    """Keeps every primitive step's ``info["events"]`` (OptionsWrapper reports the last one)."""

    def reset(self, **kwargs: Any) -> Any:
        self.log: list[str] = []
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> Any:
        out = self.env.step(action)
        self.log += out[4]["events"]
        return out


def _run_skills(env_id: str, options: OptionSet, actions: str) -> list[dict[str, Any]]:
    runs = []
    for k in range(len(options)):
        env = _EventLog(make_minigrid(env_id, develop=True, actions=actions))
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
                "events": env.log,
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


def render(results: dict[str, Any]) -> str:
    """The markdown report of ``results`` (what ``OUT/table.md`` holds)."""
    meta = results["meta"]
    lines = [
        "# SMILe on MiniGrid (Python path, smile_sb3.wrappers.MiniGridState)",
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
        for method in ("smile", "random"):
            row = s[f"{method}_over_q"]
            lines.append(
                f"| {names[method]} / Q-Learning | {_fmt(row['mean'])} | {_fmt(row['max'])} | "
                f"{100 * row['goals_better']:.0f}% |"
            )
        lines += [
            "",
            f"Development of 4 SMILe skills: {_fmt(fr['smile_develop_cpu_s'], 1)} CPU s "
            f"({fr['develop_primitive_steps_per_cpu_s']:,.0f} primitive steps per CPU s over "
            f"all developments); tasks {fr['task_primitive_steps_per_s']:,.0f} primitive "
            "steps/s (OptionsWrapper + OptionQLearning).",
            "",
            "SMILe subgoals per development seed:",
            "",
        ]
        for r in fr["development"]:
            if r["subgoal_rule"] == "smile":
                where = "; ".join(_state(x) for x in r["subgoal_states"])
                lines.append(f"- seed {r['dev_seed']}: {where}")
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
    p.add_argument("--dev-seeds", type=int, default=3)
    p.add_argument("--goals", type=int, default=5)
    p.add_argument("--goal-seed", type=int, default=0)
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
