"""The compiled engine (smile_sb3.engine) against the Python path (OptionQLearning).

Prints figures; not a test. Four parts (``--parts``, default all):

1. ``speed``: primitive steps per second per core on Four-Room 13x13 (Table 1's task learner:
   alpha 0.6, epsilon 0.2, gamma 0.95, 100 episodes, step cap 1000, failure 0.3; the paper's
   SMDP Q-learning, and with 4 options also OptionQLearning's default mechanisms), engine vs
   ``OptionQLearning`` on ``OptionsWrapper``, with no options and with 4 SMILe options (those of
   Table 1's development seed 0, or ``--options FILE``). The same goals for both (the engine
   with more seeds per goal, so that its run lasts long enough to time); the ratio is measured
   side by side in this run (interleaved repeats, best of each).
   "Per core" divides by the CPU time of the process (``time.process_time``), so the figure
   does not depend on how busy the machine is; wall-clock rates are printed beside it.
2. ``compile``: the kernels' first-call compile time (a fresh numba cache directory, in a new
   process) and the time to load them from the cache (a second process, same directory).
3. ``table1``: ``smile-sb3 reproduce four-room --goals 1000 --seeds 5 --jobs 2 --paper-literal``
   (the committed results' learner; development included; ``--table1-args`` adds options, e.g.
   ``"--density-runs 5"``), wall and CPU time
   (user + system of the command and its workers), and the table compared with the committed
   ``benchmarks/results/four_room_paper_literal/results.json`` (the same learner; its tasks on
   the compiled engine since 2026-12-15, its development since 2026-12-23, on the Python path
   before): for each method, mean and max, whether each value lies in the other's 95% CI.
4. ``playworld``: Playworld stage two for ``--pw-seeds`` (5) seeds: each seed's options are
   developed once (Python, SMILe), then stage two (Q-learning and SMILe learners, tasks 1-5,
   1,000 episodes each) runs on both engines; wall and CPU seconds per engine, and the
   stage-two totals of both.

5. ``development``: SMILe's development (babbling, motivating, acquisition; 4 skills, SMILe's
   defaults) on ``smile_sb3/FourRoom-v0``: primitive steps (babbling + acquisition, from the
   records) per CPU second on the compiled engine (``engine="compiled"``, ``--dev-seeds``
   development seeds) and on the Python path (``--dev-py-seeds``), measured side by side in
   this run (interleaved repeats, best of each; the whole ``develop`` call, the motivating
   phase and the Python glue included), and the seconds per phase.
6. ``toytext``: ``smile-sb3 develop --env ID --no-progress`` (4 skills, seed 0) on
   FrozenLake8x8-v1, Taxi-v4 and CliffWalking-v1, as a user runs it (a new process: the
   interpreter, the imports, the world from ``env.unwrapped.P``, development, the files and,
   for grids, the interest map), wall time with ``--engine auto`` (the compiled engine) and
   ``--engine python``; and the ``develop`` call alone, in this process.
7. ``minigrid``: MiniGrid-FourRooms (fixed layout, no goal, observation ``(x, y, direction)``,
   actions left / right / forward, through the test suite's tiny wrapper ``HookedNav`` with
   the ``get_state`` / ``set_state`` hook; issue 20's adapter replaces it): the world
   enumerated by ``tabulate`` and 4 skills developed on the engine, wall time of the whole
   ``SMILe(env).develop(4)``; ``--minigrid-python`` also times the Python path (minutes).

Other processes on the machine slow the wall-clock figures down, not the per-core ones.
``--md FILE`` writes the development parts' figures as a markdown table (from the JSON).

Run: ``python benchmarks/bench_engine.py [--parts speed,compile,table1,playworld,development,
toytext,minigrid] [--out DIR] [--table1-args "--density-runs 5"] [--json FILE] [--md FILE]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "benchmarks" / "results" / "four_room_paper_literal" / "results.json"


def _child_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


# --- 1. speed ------------------------------------------------------------------------------------
def _smile_options(path: str | None) -> Any:
    from smile_sb3.experiments.four_room import FourRoomConfig, develop_smile
    from smile_sb3.options import OptionSet

    if path:
        return OptionSet.load(path, None)
    print("developing SMILe's 4 options (Table 1, development seed 0) ...", flush=True)
    return OptionSet.from_bytes(bytes.fromhex(develop_smile(FourRoomConfig(), 0)["options"]))


def _python_tasks(cfg: Any, goals: list[int], options: Any, seeds: range) -> int:
    from smile_sb3.experiments.four_room import learn_goal

    return sum(learn_goal(cfg, options, g, s)["steps"] for g in goals for s in seeds)


def _engine_tasks(cfg: Any, goals: list[int], options: Any, seeds: range) -> int:
    from smile_sb3.engine import OptionArrays
    from smile_sb3.experiments.four_room import goal_world, learn_goal_compiled

    base = goal_world(cfg, None)
    arrays = OptionArrays(options, base.n_observations, base.n_actions)
    total = 0
    for g in goals:
        world = goal_world(cfg, g)
        for s in seeds:
            total += learn_goal_compiled(cfg, arrays, world, s)["steps"]
    return total


def _timed(fn: Any, *args: Any) -> tuple[int, float, float]:
    c0, w0 = time.process_time(), time.perf_counter()
    steps = fn(*args)
    return steps, time.process_time() - c0, time.perf_counter() - w0


def part_speed(args: argparse.Namespace) -> dict[str, Any]:
    from smile_sb3.engine import warm_up
    from smile_sb3.experiments.four_room import FourRoomConfig

    warm_up()
    paper = FourRoomConfig(paper_literal=True)  # SMDP Q-learning, options run to their end
    default = FourRoomConfig()  # OptionQLearning's defaults: interruption, Macro-Q, prim. ties
    opts = _smile_options(args.options)
    rng = np.random.default_rng(0)
    goals = rng.choice(np.arange(1, 104), size=args.goals, replace=False).tolist()
    out: dict[str, Any] = {}
    rows = (
        ("no options", None, paper),
        ("4 SMILe options", opts, paper),
        ("4 SMILe options, default mechanisms", opts, default),
    )
    for label, o, cfg in rows:
        best = {"python": (0.0, 0.0), "compiled": (0.0, 0.0)}
        for _ in range(args.repeats):
            for name, fn, seeds in (
                ("python", _python_tasks, range(args.py_seeds)),
                ("compiled", _engine_tasks, range(args.engine_seeds)),
            ):
                steps, cpu, wall = _timed(fn, cfg, goals, o, seeds)
                cpu_rate, wall_rate = steps / cpu, steps / wall
                if cpu_rate > best[name][0]:
                    best[name] = (cpu_rate, wall_rate)
        ratio = best["compiled"][0] / best["python"][0]
        out[label] = {
            "python_steps_per_cpu_s": best["python"][0],
            "compiled_steps_per_cpu_s": best["compiled"][0],
            "python_steps_per_wall_s": best["python"][1],
            "compiled_steps_per_wall_s": best["compiled"][1],
            "ratio": ratio,
        }
        print(
            f"  {label:36s} python {best['python'][0]:12,.0f}/s   compiled "
            f"{best['compiled'][0]:14,.0f}/s   ratio {ratio:6.1f}x   (per CPU second; wall: "
            f"{best['python'][1]:,.0f}/s vs {best['compiled'][1]:,.0f}/s)",
            flush=True,
        )
    return out


# --- 2. compile time -----------------------------------------------------------------------------
def part_compile(args: argparse.Namespace) -> dict[str, Any]:
    code = "from smile_sb3.engine import warm_up; print(warm_up())"
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        times = []
        for _ in range(2):
            r = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            )
            times.append(float(r.stdout.strip().splitlines()[-1]))
    print(f"  first call (compile): {times[0]:.2f} s; from the cache: {times[1]:.3f} s")
    return {"compile_s": times[0], "cached_s": times[1]}


# --- 3. Table 1 ----------------------------------------------------------------------------------
def _compare(ours: dict[str, Any], ref: dict[str, Any]) -> dict[str, Any]:
    rows = {}
    for m, r in ours["summary"]["methods"].items():
        q = ref["summary"]["methods"][m]
        row = {}
        for k in ("mean", "max"):
            lo, hi = r[f"{k}_ci"]
            rlo, rhi = q[f"{k}_ci"]
            row[k] = {
                "compiled": r[k],
                "compiled_ci": [lo, hi],
                "python": q[k],
                "python_ci": [rlo, rhi],
                "python_in_compiled_ci": lo <= q[k] <= hi,
                "compiled_in_python_ci": rlo <= r[k] <= rhi,
                "cis_overlap": lo <= rhi and rlo <= hi,
            }
        # per goal (mean over the development seeds), paired: compiled - python
        d = np.asarray(ours["totals"][m], float).mean(0) - np.asarray(ref["totals"][m]).mean(0)
        row["per_goal_difference"] = {
            "mean": float(d.mean()),
            "se": float(d.std(ddof=1) / np.sqrt(d.size)),
        }
        rows[m] = row
    return rows


def part_table1(args: argparse.Namespace) -> dict[str, Any]:
    out = Path(args.out) / "table1"
    cmd = [
        str(Path(sys.executable).with_name("smile-sb3")),
        "reproduce",
        "four-room",
        "--goals",
        "1000",
        "--seeds",
        "5",
        "--jobs",
        "2",
        "--no-progress",
        "--paper-literal",  # the learner of the committed results.json
        "--out",
        str(out),
        *shlex.split(args.table1_args),
    ]
    print("  " + " ".join(cmd[1:]), flush=True)
    c0, w0 = _child_cpu(), time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall, cpu = time.perf_counter() - w0, _child_cpu() - c0
    ours = json.loads((out / "results.json").read_text())
    ref = json.loads(COMMITTED.read_text())
    cmp_ = _compare(ours, ref)
    t = ours["timing"]
    print(
        f"  wall {wall:.1f} s, CPU (user + system, all processes) {cpu:.1f} s; development "
        f"{t['development_s']:.1f} s, tasks {t['tasks_s']:.1f} s wall "
        f"({t['task_primitive_steps']:,} task steps); committed Python run: "
        f"{ref['timing']['wall_s']:.0f} s wall ({ref['timing']['jobs']} jobs)"
    )
    for m, row in cmp_.items():
        pg = row["per_goal_difference"]
        print(
            f"  {m:10s} per-goal totals, compiled - python (paired over goals): "
            f"{pg['mean']:+.1f} +- {pg['se']:.1f} (1 s.e.)"
        )
        for k in ("mean", "max"):
            v = row[k]
            print(
                f"  {m:10s} {k:4s} compiled {v['compiled']:9.1f} [{v['compiled_ci'][0]:.0f}, "
                f"{v['compiled_ci'][1]:.0f}]  python {v['python']:9.1f} [{v['python_ci'][0]:.0f}, "
                f"{v['python_ci'][1]:.0f}]  python in compiled CI: {v['python_in_compiled_ci']}, "
                f"CIs overlap: {v['cis_overlap']}"
            )
    return {"wall_s": wall, "cpu_s": cpu, "timing": t, "comparison": cmp_, "command": cmd}


# --- 4. Playworld stage two ----------------------------------------------------------------------
def _pw_seed(task: tuple[Any, int, tuple[str, ...]]) -> dict[str, Any]:
    from smile_sb3.experiments import playworld as pw
    from smile_sb3.experiments.runner import task_seed

    cfg, i, engines = task
    agent, _, _ = pw._develop(cfg, task_seed(cfg.base_seed, i, 0))
    out: dict[str, Any] = {"run": i, "n_skills": len(agent.options)}
    for engine in engines:
        c0, w0 = time.process_time(), time.perf_counter()
        res = {
            "q_learning": pw._stage_two(cfg, None, task_seed(cfg.base_seed, i, 1), engine),
            "smile": pw._stage_two(cfg, agent.options, task_seed(cfg.base_seed, i, 2), engine),
        }
        out[engine] = {
            "cpu_s": time.process_time() - c0,
            "wall_s": time.perf_counter() - w0,
            "q_total": int(sum(res["q_learning"]["steps"])),
            "smile_total": int(sum(res["smile"]["steps"])),
        }
    return out


def part_playworld(args: argparse.Namespace) -> dict[str, Any]:
    from smile_sb3.engine import warm_up
    from smile_sb3.experiments.playworld import PlayworldConfig
    from smile_sb3.experiments.runner import run_tasks

    warm_up()
    cfg = PlayworldConfig(progress=False, paper_literal=True)  # the committed results' learner
    n_py = args.pw_python_seeds if args.pw_python_seeds is not None else args.pw_seeds
    tasks = [
        (cfg, i, ("python", "compiled") if i < n_py else ("compiled",))
        for i in range(args.pw_seeds)
    ]
    runs = run_tasks(_pw_seed, tasks, 2, progress=False, chunksize=1)
    summary: dict[str, Any] = {"runs": runs}
    for engine in ("python", "compiled"):
        for subset, rs in (("all", [r for r in runs if engine in r]), ("common", runs[:n_py])):
            if not rs or (subset == "common" and (engine == "python" or n_py == args.pw_seeds)):
                continue
            cpu = sum(r[engine]["cpu_s"] for r in rs)
            wall = sum(r[engine]["wall_s"] for r in rs)
            q = np.mean([r[engine]["q_total"] for r in rs])
            s = np.mean([r[engine]["smile_total"] for r in rs])
            summary[f"{engine}_{subset}"] = {
                "seeds": len(rs),
                "cpu_s": cpu,
                "wall_s_sum": wall,
                "q_total": q,
                "smile_total": s,
            }
            print(
                f"  stage two, {len(rs)} seeds, {engine:8s}: CPU {cpu:8.1f} s (sum of the seeds' "
                f"wall times {wall:8.1f} s); mean totals Q-learning {q:,.0f}, SMILe {s:,.0f}"
            )
    if n_py:
        py = sum(r["python"]["cpu_s"] for r in runs[:n_py])
        co = sum(r["compiled"]["cpu_s"] for r in runs[:n_py])
        summary["speedup_cpu"] = py / co
        print(f"  stage two speed-up on the same {n_py} seeds (CPU time): {py / co:.0f}x")
    return summary


# --- 5. development ------------------------------------------------------------------------------
def _develop(engine: str, seeds: range, env_id: str = "smile_sb3/FourRoom-v0") -> dict[str, Any]:
    import gymnasium as gym

    from smile_sb3 import SMILe

    steps = 0
    phases: dict[str, float] = {}
    c0, w0 = time.process_time(), time.perf_counter()
    for seed in seeds:
        agent = SMILe(gym.make(env_id), seed=seed, engine=engine)
        agent.develop(4)
        for r in agent.records:
            steps += r.steps.get("babbling_primitive", 0) + r.steps.get("acquisition_primitive", 0)
            for k, v in r.seconds.items():
                phases[k] = phases.get(k, 0.0) + v
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return {"steps": steps, "cpu_s": cpu, "wall_s": wall, "phase_s": phases, "runs": len(seeds)}


def part_development(args: argparse.Namespace) -> dict[str, Any]:
    from smile_sb3.engine import warm_up

    warm_up()
    _develop("compiled", range(1))  # the world and the first calls, outside the timing
    best: dict[str, dict[str, Any]] = {}
    for rep in range(args.repeats):
        for engine, n in (("python", args.dev_py_seeds), ("compiled", args.dev_seeds)):
            r = _develop(engine, range(100 * rep, 100 * rep + n))
            r["steps_per_cpu_s"] = r["steps"] / r["cpu_s"]
            r["steps_per_wall_s"] = r["steps"] / r["wall_s"]
            if engine not in best or r["steps_per_cpu_s"] > best[engine]["steps_per_cpu_s"]:
                best[engine] = r
    ratio = best["compiled"]["steps_per_cpu_s"] / best["python"]["steps_per_cpu_s"]
    for engine in ("python", "compiled"):
        b = best[engine]
        ph = ", ".join(f"{k} {v / b['runs']:.3f} s" for k, v in sorted(b["phase_s"].items()))
        print(
            f"  {engine:8s} {b['steps_per_cpu_s']:12,.0f} primitive steps per CPU second "
            f"({b['steps_per_wall_s']:,.0f}/s wall; {b['runs']} developments of 4 skills, "
            f"{b['steps'] / b['runs']:,.0f} steps each; per development: {ph})",
            flush=True,
        )
    print(f"  ratio {ratio:.1f}x (goal: compiled >= 5e6 steps/s per core)")
    return {"python": best["python"], "compiled": best["compiled"], "ratio": ratio}


# --- 6. toy-text envs through the CLI -----------------------------------------------------------
TOY_ENVS = ("FrozenLake8x8-v1", "Taxi-v4", "CliffWalking-v1")


def part_toytext(args: argparse.Namespace) -> dict[str, Any]:
    import gymnasium as gym

    from smile_sb3 import SMILe
    from smile_sb3.engine import warm_up

    warm_up()
    out: dict[str, Any] = {}
    for env_id in TOY_ENVS:
        row: dict[str, Any] = {}
        for engine in ("auto", "python"):
            walls, cpus = [], []
            for _ in range(args.repeats):
                with tempfile.TemporaryDirectory() as tmp:
                    cmd = [
                        sys.executable,
                        "-m",
                        "smile_sb3.cli",
                        "develop",
                        "--env",
                        env_id,
                        "--out",
                        str(Path(tmp) / "run"),
                        "--no-progress",
                        "--engine",
                        engine,
                    ]
                    w0, c0 = time.perf_counter(), _child_cpu()
                    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
                    walls.append(time.perf_counter() - w0)
                    cpus.append(_child_cpu() - c0)
            c0, w0 = time.process_time(), time.perf_counter()
            agent = SMILe(gym.make(env_id), seed=0, engine=engine)
            agent.develop(4)
            row[engine] = {
                "cli_wall_s": min(walls),
                "cli_cpu_s": min(cpus),
                "load_average": os.getloadavg()[0],
                "develop_wall_s": time.perf_counter() - w0,
                "develop_cpu_s": time.process_time() - c0,
                "engines": sorted({e for rec in agent.records for e in rec.engines.values()}),
                "subgoals": agent.options.subgoals,
                "first_line": r.stdout.splitlines()[0] if r.stdout else "",
            }
        out[env_id] = row
        print(
            f"  {env_id:18s} smile-sb3 develop: {row['auto']['cli_wall_s']:5.2f} s wall, "
            f"{row['auto']['cli_cpu_s']:5.2f} s CPU at load {row['auto']['load_average']:.1f} "
            f"(--engine python {row['python']['cli_wall_s']:6.2f} s); the develop call alone "
            f"{row['auto']['develop_wall_s']:.3f} s (python {row['python']['develop_wall_s']:.2f} "
            f"s); {row['auto']['first_line']}",
            flush=True,
        )
    return out


# --- 7. MiniGrid FourRooms ------------------------------------------------------------------------
def part_minigrid(args: argparse.Namespace) -> dict[str, Any]:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_world_sources import HookedNav  # the tiny wrapper the tests check

    from smile_sb3 import SMILe
    from smile_sb3.engine import tabulate, warm_up

    warm_up()
    out: dict[str, Any] = {}
    c0, w0 = time.process_time(), time.perf_counter()
    world = tabulate(HookedNav())
    out["tabulate_wall_s"] = time.perf_counter() - w0
    out["states"] = world.n_states
    out["step_cap"] = world.step_cap
    engines = ["compiled"] + (["python"] if args.minigrid_python else [])
    enumerated = {
        "compiled": f", the world's enumeration included: {world.n_states} states, "
        f"{out['tabulate_wall_s']:.2f} s alone",
        "python": "",
    }
    for engine in engines:
        c0, w0 = time.process_time(), time.perf_counter()
        agent = SMILe(HookedNav(), seed=0, engine=engine)
        agent.develop(4)
        out[engine] = {
            "wall_s": time.perf_counter() - w0,
            "cpu_s": time.process_time() - c0,
            "subgoals": agent.options.subgoals,
            "steps": sum(
                r.steps.get("babbling_primitive", 0) + r.steps.get("acquisition_primitive", 0)
                for r in agent.records
            ),
        }
        print(
            f"  MiniGrid FourRooms, {engine}: SMILe(env).develop(4) {out[engine]['wall_s']:.2f} s "
            f"wall ({out[engine]['cpu_s']:.2f} s CPU{enumerated[engine]}; "
            f"{out[engine]['steps']:,} primitive steps)",
            flush=True,
        )
    return out


def development_table(figures: dict[str, Any]) -> str:
    """The development parts' figures as a markdown table."""
    lines = ["| measure | compiled engine | Python path | goal |", "|---|---|---|---|"]
    d = figures.get("development")
    if d:
        lines.append(
            f"| Four-Room development, primitive steps per CPU second | "
            f"{d['compiled']['steps_per_cpu_s']:,.0f} | {d['python']['steps_per_cpu_s']:,.0f} "
            f"({d['ratio']:.0f}x) | >= 5,000,000 |"
        )
    for env_id, row in (figures.get("toytext") or {}).items():
        lines.append(
            f"| `smile-sb3 develop --env {env_id}` (4 skills), wall s (CPU s; load) | "
            f"{row['auto']['cli_wall_s']:.2f} ({row['auto']['cli_cpu_s']:.2f}; "
            f"{row['auto']['load_average']:.1f}) | {row['python']['cli_wall_s']:.2f} "
            f"({row['python']['cli_cpu_s']:.2f}) | <= 2 |"
        )
    m = figures.get("minigrid")
    if m:
        py = f"{m['python']['wall_s']:.1f}" if "python" in m else "not run"
        lines.append(
            f"| MiniGrid FourRooms (test wrapper with the hook), tabulate + develop 4 skills, "
            f"wall s | {m['compiled']['wall_s']:.2f} | {py} | <= 10 |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--parts", default="speed,compile,table1,playworld,development,toytext,minigrid")
    p.add_argument("--out", default=None, help="folder for the Table 1 run (default: a temp)")
    p.add_argument("--options", default=None, help="4 SMILe options (default: develop them)")
    p.add_argument("--goals", type=int, default=6, help="goals of the speed runs")
    p.add_argument("--py-seeds", type=int, default=2, help="seeds per goal, Python speed runs")
    p.add_argument("--engine-seeds", type=int, default=100, help="seeds per goal, engine runs")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--table1-args", default="", help="extra arguments of the Table 1 run")
    p.add_argument("--pw-seeds", type=int, default=5)
    p.add_argument(
        "--pw-python-seeds",
        type=int,
        default=None,
        help="run the Python stage two on the first N seeds only (default: all)",
    )
    p.add_argument("--dev-seeds", type=int, default=20, help="developments, engine (part 5)")
    p.add_argument("--dev-py-seeds", type=int, default=2, help="developments, Python (part 5)")
    p.add_argument(
        "--minigrid-python", action="store_true", help="also time MiniGrid on the Python path"
    )
    p.add_argument("--json", default=None, help="also write the figures to this JSON file")
    p.add_argument("--md", default=None, help="write the development parts' table here")
    args = p.parse_args()
    if args.out is None:
        args.out = tempfile.mkdtemp(prefix="bench_engine_")
    parts = args.parts.split(",")
    figures: dict[str, Any] = {}
    for name, fn in (
        ("speed", part_speed),
        ("compile", part_compile),
        ("table1", part_table1),
        ("playworld", part_playworld),
        ("development", part_development),
        ("toytext", part_toytext),
        ("minigrid", part_minigrid),
    ):
        if name in parts:
            print(f"== {name}", flush=True)
            figures[name] = fn(args)
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1, default=float) + "\n")
    if args.md:
        Path(args.md).write_text(development_table(figures))


if __name__ == "__main__":
    main()
