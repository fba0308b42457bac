"""Benchmark: do SMILe's skills make SB3 agents learn a hard-exploration task faster? (issue 23)

Worlds (``--worlds``; start and far goal fixed, reward only at the goal):

- ``four_room``: :class:`~smile_sb3.envs.FourRoomEnv` 13x13 (104 cells, failure probability
  0.3), start top-left, goal bottom-right (state 103).
- ``nine_room``: ``FourRoomEnv(map="nine_room")``, our 22x22 map of nine 6x6 rooms and ten
  doors (334 cells, :data:`~smile_sb3.envs.NINE_ROOM_22X22`), start top-left, goal
  bottom-right (state 333). The largest world.
- ``minigrid``: MiniGrid-FourRooms-v0 through :func:`~smile_sb3.wrappers.make_minigrid`, the
  layout of seed 0 (``fixed_layout=0``), actions left / right / forward, goal the free cell
  farthest (in moves) from the layout's start; MiniGrid's reward ``1 - 0.9 t / max_steps``.

Methods (``--methods``), one shared set of untuned hyperparameters: ``smile-sb3 train``'s
(``smile_sb3.train.DEFAULT_HYPERPARAMS``: ``dqn`` for the DQNs, ``ppo`` for the PPOs):

- ``dqn``: SB3's DQN on the primitive actions;
- ``smdp_dqn``: :class:`~smile_sb3.smdp_dqn.SMDPDQN` with its defaults on
  ``OptionsWrapper(env, options)``;
- ``ppo``: SB3's PPO on the primitive actions;
- ``smdp_ppo``: ``smile_sb3.smdp_ppo.SMDPPPO`` (imported when the method runs) with options;
- ``maskable_ppo``: sb3-contrib's MaskablePPO with options (the path before issue 23).

``options`` are ``--skills`` tabular SMILe skills developed once per world (``--dev-seed``,
SMILe's defaults) on the world without a goal; their development cost in primitive steps is
recorded beside the results (paid once for every task of that world).

Measure: every ``eval_every`` *primitive* training steps, greedy evaluation episodes (masked
for options; the network interrupts options there as in training once it does so) of at most
``eval_cap`` primitive steps; success = the goal is reached. An evaluation stops as soon as the
threshold can no longer be met (``eval_episodes`` episodes, threshold ``0.9``: at the second
failure). The result of a run is the number of primitive training steps at the first
evaluation that meets the threshold; a run that does not get there within ``budget``
primitive steps counts as the budget and is counted as missed.

Every run is written to ``OUT/runs/<world>/<method>_s<seed>.json`` when it ends; a run whose
file exists is skipped (so an interrupted benchmark resumes), and the summary
(``OUT/results.json``, ``OUT/results.md``) is made from the run files of the configuration.
``--tensorboard DIR`` logs every run (``<world>_<method>_s<seed>``) with the ``options/*``
scalars of :class:`~smile_sb3.callbacks.OptionStatsCallback`.

Run (the committed configuration, ``benchmarks/results/sb3/``)::

    python benchmarks/bench_sb3.py --jobs 2

Parts: ``--worlds four_room --methods dqn smdp_dqn --seeds 0 1 2``. Variants of SMDPDQN for
choosing defaults (``--variant NAME=JSON``, e.g. ``--variant m01='{"interrupt_margin": 0.01}'``,
method ``smdp_dqn:m01``) run on selection seeds (``--seeds 100 101 102``) into another
``--out``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections import deque
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

ROOT = Path(__file__).resolve().parents[1]

WORLDS = ("four_room", "nine_room", "minigrid")
METHODS = ("dqn", "smdp_dqn", "ppo", "smdp_ppo", "maskable_ppo")
OPTION_METHODS = ("smdp_dqn", "smdp_ppo", "maskable_ppo")
PAIRS = (("smdp_dqn", "dqn"), ("smdp_ppo", "ppo"), ("maskable_ppo", "ppo"))
"""(method with options, its plain twin) as the goals compare them."""
TARGET, LARGEST, LARGEST_TARGET = 0.75, "nine_room", 0.5
"""Issue 23's goals: options <= 0.75x the plain twin's mean steps (<= 0.5x on the largest world,
where the option methods must also reach the threshold in every seed), with the CI's upper end
below the twin's mean."""


@dataclass
class WorldConfig:
    """How one world is run."""

    budget: int
    """Primitive training steps per run."""
    eval_every: int
    """Primitive training steps between evaluations."""
    eval_cap: int
    """Primitive steps per evaluation episode."""
    train_episode_steps: int
    """Primitive steps per training episode (truncation)."""
    seeds: list[int]
    """Seeds of the evaluation set (learners: environment and networks)."""


@dataclass
class Config:
    """Benchmark settings (one line each)."""

    worlds: dict[str, WorldConfig] = field(
        default_factory=lambda: {
            "four_room": WorldConfig(30_000, 1_000, 100, 1_000, list(range(5))),
            "nine_room": WorldConfig(60_000, 2_000, 200, 1_000, list(range(10))),
            "minigrid": WorldConfig(40_000, 2_000, 200, 1_000, list(range(5))),
        }
    )
    """Per world: budget, evaluation, episode cap, seeds."""
    methods: list[str] = field(default_factory=lambda: list(METHODS))
    """Methods to run (and ``smdp_dqn:<variant>`` names)."""
    variants: dict[str, dict[str, Any]] = field(default_factory=dict)
    """SMDPDQN keyword arguments of the ``smdp_dqn:<name>`` methods."""
    dev_seed: int = 0
    """Seed of the SMILe development (one option set per world)."""
    skills: int = 4
    """Number of SMILe skills."""
    eval_episodes: int = 10
    """Greedy evaluation episodes per evaluation (at most)."""
    threshold: float = 0.9
    """Success rate to reach."""
    gamma: float = 0.95
    """Discount per primitive step (SMILe's; the wrapper's and the learners' unless
    ``learner_gamma`` is set)."""
    learner_gamma: float | None = None
    """Discount per primitive step of the learners and their options wrapper only (``None``:
    ``gamma``); the skills are developed with ``gamma`` either way."""

    @property
    def task_gamma(self) -> float:
        """The learners' discount per primitive step."""
        return self.gamma if self.learner_gamma is None else self.learner_gamma


def _hyperparams(kind: str) -> dict[str, Any]:
    from smile_sb3.train import DEFAULT_HYPERPARAMS

    return {**DEFAULT_HYPERPARAMS[kind], "device": "cpu"}


# ------------------------------------------------------------------------------- worlds


def minigrid_far_goal() -> tuple[tuple[int, int], tuple[int, int]]:
    """``(start, goal)`` cells of the MiniGrid world: the free cell farthest from the start."""
    from smile_sb3.wrappers.minigrid import make_minigrid

    env = make_minigrid("MiniGrid-FourRooms-v0", develop=True)
    env.reset(seed=0)
    start = tuple(int(v) for v in env.unwrapped.agent_pos)
    free = set(env.free_cells()) | {start}
    dist = {start: 0}
    frontier = deque([start])
    while frontier:
        x, y = frontier.popleft()
        for nxt in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if nxt in free and nxt not in dist:
                dist[nxt] = dist[(x, y)] + 1
                frontier.append(nxt)
    goal = max(sorted(dist), key=lambda c: dist[c])
    return (start[0], start[1]), goal


def task_env(world: str, cap: int) -> gym.Env[Any, Any]:
    """The world with its far goal, episodes truncated at ``cap`` primitive steps."""
    from gymnasium.wrappers import TimeLimit

    if world == "minigrid":
        from smile_sb3.wrappers.minigrid import make_minigrid

        _, goal = minigrid_far_goal()
        return make_minigrid("MiniGrid-FourRooms-v0", goal=goal, max_steps=cap)
    from smile_sb3.envs import FourRoomEnv

    if world == "four_room":
        return TimeLimit(FourRoomEnv(goal=103), max_episode_steps=cap)
    if world == "nine_room":
        return TimeLimit(FourRoomEnv(map="nine_room", goal=333), max_episode_steps=cap)
    raise ValueError(f"unknown world {world!r}; choose from {list(WORLDS)}")


def development_env(world: str) -> gym.Env[Any, Any]:
    """The world without a goal (SMILe's task-free development)."""
    from gymnasium.wrappers import TimeLimit

    if world == "minigrid":
        from smile_sb3.wrappers.minigrid import make_minigrid

        return make_minigrid("MiniGrid-FourRooms-v0", develop=True)
    from smile_sb3.envs import FourRoomEnv

    kwargs = {"map": "nine_room"} if world == "nine_room" else {}
    return TimeLimit(FourRoomEnv(**kwargs), max_episode_steps=1000)


def develop_options(world: str, cfg: Config, folder: Path) -> dict[str, Any]:
    """Develop (or read back) the world's SMILe skills; returns their record."""
    from smile_sb3 import SMILe

    folder.mkdir(parents=True, exist_ok=True)
    meta_path = folder / f"{world}_dev{cfg.dev_seed}_k{cfg.skills}.json"
    path = folder / f"{world}_dev{cfg.dev_seed}_k{cfg.skills}.zip"
    if meta_path.exists() and path.exists():
        return dict(json.loads(meta_path.read_text()))
    t0 = time.perf_counter()
    agent = SMILe(development_env(world), seed=cfg.dev_seed, gamma=cfg.gamma)
    options = agent.develop(n_skills=cfg.skills)
    options.save(path)
    cost = sum(
        r.steps.get("babbling_primitive", 0) + r.steps.get("acquisition_primitive", 0)
        for r in agent.records
    )
    meta = {
        "world": world,
        "path": str(path),
        "dev_seed": cfg.dev_seed,
        "skills": cfg.skills,
        "subgoals": [int(g) for g in options.subgoals],
        "development_primitive_steps": int(cost),
        "seconds": round(time.perf_counter() - t0, 1),
    }
    meta_path.write_text(json.dumps(meta, indent=1))
    return meta


# --------------------------------------------------------------------------------- runs


class EvalUntil:
    """SB3 callback factory (built in the worker): evaluate every ``eval_every`` primitive
    steps, stop training at the threshold or the budget."""

    @staticmethod
    def make(world: str, wcfg: WorldConfig, cfg: Config, options: Any, seed: int) -> Any:
        from stable_baselines3.common.callbacks import BaseCallback

        from smile_sb3 import OptionsWrapper

        class _Eval(BaseCallback):  # type: ignore[misc]
            def __init__(self) -> None:
                super().__init__()
                self.masked = options is not None
                env = task_env(world, wcfg.eval_cap)
                self.eval_env = (
                    OptionsWrapper(env, options, gamma=cfg.task_gamma) if options else env
                )
                self.eval_env.reset(seed=10_000 + seed)
                self.primitive = 0
                self.next_eval = wcfg.eval_every
                self.history: list[tuple[int, int, float]] = []
                self.reached: int | None = None
                self.eval_primitive = 0

            def _on_step(self) -> bool:
                infos = self.locals["infos"]
                self.primitive += sum(int(i.get("option_steps", 1)) for i in infos)
                if self.primitive < self.next_eval:
                    return True
                while self.next_eval <= self.primitive:
                    self.next_eval += wcfg.eval_every
                rate = self.success_rate()
                self.history.append((self.num_timesteps, self.primitive, rate))
                if rate >= cfg.threshold:
                    self.reached = self.primitive
                    return False
                return self.primitive < wcfg.budget

            def success_rate(self) -> float:
                env: Any = self.eval_env
                model: Any = self.model
                if self.masked:
                    active = bool(getattr(model, "interrupt_active", False))
                    env.set_interrupt(model.interrupt_hook() if active else None)
                n = cfg.eval_episodes
                allowed = n - int(np.ceil(cfg.threshold * n - 1e-9))  # failures allowed
                wins = fails = 0
                for _ in range(n):
                    obs, _ = env.reset()
                    while True:
                        if self.masked:
                            action, _ = model.predict(
                                obs, deterministic=True, action_masks=env.action_masks()
                            )
                        else:
                            action, _ = model.predict(obs, deterministic=True)
                        obs, _, term, trunc, info = env.step(int(action))
                        self.eval_primitive += int(info.get("option_steps", 1))
                        if term or trunc:
                            wins += int(term)
                            fails += int(not term)
                            break
                    if fails > allowed:  # the threshold cannot be met any more
                        break
                return wins / n

        return _Eval()


def run_one(job: tuple[str, str, int, Config, str | None, str | None, str]) -> dict[str, Any]:
    """Train one method with one seed on one world; write and return its record."""
    world, method, seed, cfg, options_path, tensorboard, out_file = job
    import torch as th
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.monitor import Monitor

    import smile_sb3  # noqa: F401  (registers the envs)
    from smile_sb3 import OptionSet, OptionsWrapper
    from smile_sb3.callbacks import OptionStatsCallback

    th.set_num_threads(1)
    wcfg = cfg.worlds[world]
    t0 = time.perf_counter()
    base, _, variant = method.partition(":")
    train: Any = Monitor(task_env(world, wcfg.train_episode_steps))
    options = None
    if base in OPTION_METHODS:
        assert options_path is not None
        options = OptionSet.load(options_path, train)
        train = OptionsWrapper(train, options, gamma=cfg.task_gamma)
    common: dict[str, Any] = {"gamma": cfg.task_gamma, "seed": seed, "tensorboard_log": tensorboard}
    model: Any
    if base == "dqn":
        from stable_baselines3 import DQN

        model = DQN("MlpPolicy", train, **common, **_hyperparams("dqn"))
    elif base == "smdp_dqn":
        from smile_sb3.smdp_dqn import SMDPDQN

        extra = cfg.variants.get(variant, {}) if variant else {}
        model = SMDPDQN("MlpPolicy", train, **common, **_hyperparams("dqn"), **extra)
    elif base == "ppo":
        from stable_baselines3 import PPO

        model = PPO("MlpPolicy", train, **common, **_hyperparams("ppo"))
    elif base == "maskable_ppo":
        from sb3_contrib import MaskablePPO

        model = MaskablePPO("MlpPolicy", train, **common, **_hyperparams("ppo"))
    elif base == "smdp_ppo":
        from smile_sb3.smdp_ppo import SMDPPPO  # type: ignore[import-not-found, unused-ignore]

        model = SMDPPPO("MlpPolicy", train, **common, **_hyperparams("ppo"))
    else:
        raise ValueError(f"unknown method {method!r}; choose from {list(METHODS)}")
    cb = EvalUntil.make(world, wcfg, cfg, options, seed)
    callbacks = [cb] + ([OptionStatsCallback()] if tensorboard else [])
    # decisions <= primitive steps: the callback stops at the primitive budget
    model.learn(
        wcfg.budget,
        callback=CallbackList(callbacks),
        tb_log_name=f"{world}_{method}_s{seed}",
    )
    record = {
        "world": world,
        "method": method,
        "seed": seed,
        "reached": cb.reached is not None,
        "primitive_steps": cb.reached if cb.reached is not None else wcfg.budget,
        "decisions": int(model.num_timesteps),
        "train_primitive_steps": cb.primitive,
        "eval_primitive_steps": cb.eval_primitive,
        "best_success": max((h[2] for h in cb.history), default=0.0),
        "evaluations": len(cb.history),
        "budget": wcfg.budget,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    if base == "smdp_dqn":
        from smile_sb3.train import LEARNER_FLAGS

        record["flags"] = {
            k: getattr(model, k) for k in LEARNER_FLAGS["smdp-dqn"] if hasattr(model, k)
        }
    Path(out_file).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(out_file).with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=1))
    tmp.replace(out_file)
    return record


# ------------------------------------------------------------------------------ summary


def ratio_ci(
    a: list[float], b: list[float], n_resamples: int = 10_000, seed: int = 0
) -> list[float]:
    """95% percentile bootstrap CI of ``mean(a) / mean(b)``, the two samples resampled
    independently (the runs of two methods share nothing but the seed numbers)."""
    rng = np.random.default_rng(seed)
    x, y = np.asarray(a, float), np.asarray(b, float)
    ma = x[rng.integers(0, x.size, (n_resamples, x.size))].mean(axis=1)
    mb = y[rng.integers(0, y.size, (n_resamples, y.size))].mean(axis=1)
    lo, hi = np.quantile(ma / mb, [0.025, 0.975])
    return [float(lo), float(hi)]


def summarize(rows: list[dict[str, Any]], dev: dict[str, dict[str, Any]], cfg: Config) -> dict:
    """Per world and method: mean [95% bootstrap CI], reached; pairs: ratio and payback."""
    from smile_sb3.experiments.stats import bootstrap_ci

    out: dict[str, Any] = {}
    for world in cfg.worlds:
        ws = [r for r in rows if r["world"] == world]
        if not ws:
            continue
        methods: dict[str, Any] = {}
        for method in sorted({r["method"] for r in ws}):
            vals = [float(r["primitive_steps"]) for r in ws if r["method"] == method]
            lo, hi = bootstrap_ci(vals)
            methods[method] = {
                "n": len(vals),
                "reached": sum(r["reached"] for r in ws if r["method"] == method),
                "mean": float(np.mean(vals)),
                "ci": [lo, hi],
                "values": vals,
            }
        pairs = []
        cost = dev.get(world, {}).get("development_primitive_steps")
        for opt, plain in PAIRS:
            if opt in methods and plain in methods:
                a, b = methods[opt], methods[plain]
                saving = b["mean"] - a["mean"]
                pairs.append(
                    {
                        "options": opt,
                        "plain": plain,
                        "ratio": a["mean"] / b["mean"],
                        "ratio_ci": ratio_ci(a["values"], b["values"]),
                        "ci_upper_below_plain_mean": a["ci"][1] < b["mean"],
                        "saving_per_task": saving,
                        "tasks_to_pay_off": (
                            float(np.ceil(cost / saving)) if cost and saving > 0 else None
                        ),
                    }
                )
        goals = []
        for p in pairs:
            if p["options"] == "maskable_ppo":
                continue  # today's path, for comparison only
            a = methods[p["options"]]
            target = LARGEST_TARGET if world == LARGEST else TARGET
            goals.append(
                {
                    "options": p["options"],
                    "plain": p["plain"],
                    "ratio": p["ratio"],
                    "ratio_ci": p["ratio_ci"],
                    "target": target,
                    "holds": bool(p["ratio"] <= target and p["ci_upper_below_plain_mean"]),
                    "every_seed_reached": (a["reached"] == a["n"]) if world == LARGEST else None,
                }
            )
        out[world] = {
            "methods": methods,
            "pairs": pairs,
            "goals": goals,
            "development": dev.get(world),
        }
    return out


def markdown(summary: dict[str, Any], cfg: Config) -> str:
    """The results table (Markdown)."""
    lines = [
        "| world | method | reached | mean primitive steps to 90% [95% CI] | vs plain twin "
        "| skills' development cost | tasks to pay off |",
        "|---|---|---|---|---|---|---|",
    ]
    for world, ws in summary.items():
        pairs = {p["options"]: p for p in ws["pairs"]}
        dev = ws.get("development") or {}
        for method, m in ws["methods"].items():
            p = pairs.get(method.partition(":")[0]) if method.partition(":")[0] == method else None
            ratio = ""
            if p:
                lo, hi = p["ratio_ci"]
                ratio = f"{p['ratio']:.2f}x [{lo:.2f}, {hi:.2f}] {p['plain']}"
            pay = ""
            cost = ""
            if method.partition(":")[0] in OPTION_METHODS:
                cost = f"{dev.get('development_primitive_steps', 0):,}"
                if p:
                    pay = f"{p['tasks_to_pay_off']:.0f}" if p["tasks_to_pay_off"] else "never"
            lines.append(
                f"| {world} | {method} | {m['reached']}/{m['n']} | {m['mean']:,.0f} "
                f"[{m['ci'][0]:,.0f}, {m['ci'][1]:,.0f}] | {ratio} | {cost} | {pay} |"
            )
    lines += [
        "",
        "Goals of issue 23 (per world; ratio = mean with options / mean of the plain twin):",
        "",
    ]
    for world, ws in summary.items():
        for g in ws.get("goals", []):
            a, b = ws["methods"][g["options"]], ws["methods"][g["plain"]]
            line = (
                f"- {world}, {g['options']} vs {g['plain']}: {g['ratio']:.2f}x "
                f"[{g['ratio_ci'][0]:.2f}, {g['ratio_ci'][1]:.2f}] (goal <= "
                f"{g['target']}x with the CI's upper end {a['ci'][1]:,.0f} below "
                f"{b['mean']:,.0f}): "
                f"**{'holds' if g['holds'] else 'does not hold'}**"
            )
            if g.get("every_seed_reached") is not None:
                line += (
                    f"; every seed reached: {a['reached']}/{a['n']} "
                    f"({'holds' if g['every_seed_reached'] else 'does not hold'}; plain "
                    f"{b['reached']}/{b['n']})"
                )
            lines.append(line)
    budgets = ", ".join(
        f"{w} {c.budget:,} (eval every {c.eval_every:,}, cap {c.eval_cap})"
        for w, c in cfg.worlds.items()
        if w in summary
    )
    lines += [
        "",
        f"Primitive steps until greedy success >= {cfg.threshold} over (at most) "
        f"{cfg.eval_episodes} episodes; a run that misses counts as the budget. Budgets in "
        f"primitive steps: {budgets}.",
    ]
    return "\n".join(lines)


# --------------------------------------------------------------------------------- main


def _variant(text: str) -> tuple[str, dict[str, Any]]:
    name, sep, spec = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"--variant takes NAME=JSON, got {text!r}")
    try:
        kwargs = json.loads(spec)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"--variant {name}: bad JSON {spec!r} ({exc})") from exc
    if not isinstance(kwargs, dict):
        raise argparse.ArgumentTypeError(f"--variant {name}: JSON must be an object")
    return name, kwargs


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point; returns the summary."""
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    p.add_argument("--worlds", nargs="+", choices=WORLDS, default=list(WORLDS))
    p.add_argument("--methods", nargs="+", default=list(METHODS))
    p.add_argument("--seeds", type=int, nargs="+", default=None, help="default: per world")
    p.add_argument("--variant", type=_variant, action="append", default=[])
    p.add_argument("--budget", type=int, default=None, help="override every world's budget")
    p.add_argument("--eval-every", type=int, default=None, help="override every world's")
    p.add_argument("--eval-episodes", type=int, default=None)
    p.add_argument("--skills", type=int, default=Config.skills, help="SMILe skills per world")
    p.add_argument("--dev-seed", type=int, default=Config.dev_seed, help="development seed")
    p.add_argument(
        "--learner-gamma",
        type=float,
        default=None,
        help="discount of the learners and the options wrapper (default: SMILe's gamma, 0.95); "
        "the skills are developed with 0.95 either way. Use another --out.",
    )
    p.add_argument("--tensorboard", default=None, metavar="DIR", help="TensorBoard folder")
    p.add_argument(
        "--summarize",
        action="store_true",
        help="only summarize the run files there are (list the missing runs); run nothing",
    )
    p.add_argument("--out", default=str(ROOT / "benchmarks/results/sb3"), help="results folder")
    p.add_argument("--work", default=str(ROOT / "runs/bench_sb3"), help="options cache folder")
    args = p.parse_args(argv)
    cfg = Config(variants=dict(args.variant), skills=args.skills, dev_seed=args.dev_seed)
    if args.learner_gamma is not None:
        if not 0.0 < args.learner_gamma <= 1.0:
            p.error(f"--learner-gamma must lie in (0, 1], got {args.learner_gamma}")
        cfg.learner_gamma = args.learner_gamma
    for m in args.methods:
        base, _, var = m.partition(":")
        if base not in METHODS or (var and (base != "smdp_dqn" or var not in cfg.variants)):
            p.error(f"unknown method {m!r}: {list(METHODS)} or smdp_dqn:<a --variant name>")
    cfg.methods = list(args.methods)
    if "smdp_ppo" in cfg.methods:
        import importlib.util

        if importlib.util.find_spec("smile_sb3.smdp_ppo") is None:
            p.error(
                "method smdp_ppo needs smile_sb3.smdp_ppo (issue 23, part 1), which this "
                "checkout lacks: leave it out of --methods"
            )
    cfg.worlds = {w: c for w, c in cfg.worlds.items() if w in args.worlds}
    for c in cfg.worlds.values():
        if args.seeds is not None:
            c.seeds = list(args.seeds)
        if args.budget is not None:
            c.budget = args.budget
        if args.eval_every is not None:
            c.eval_every = args.eval_every
    if args.eval_episodes is not None:
        cfg.eval_episodes = args.eval_episodes
    out, work = Path(args.out), Path(args.work)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    dev: dict[str, dict[str, Any]] = {}
    for world in cfg.worlds:
        if any(m.partition(":")[0] in OPTION_METHODS for m in cfg.methods):
            dev[world] = develop_options(world, cfg, work / "options")
            print(
                f"{world}: {cfg.skills} skills, subgoals {dev[world]['subgoals']}, development "
                f"{dev[world]['development_primitive_steps']:,} primitive steps",
                flush=True,
            )
    # Seed-major order: a benchmark cut short has the first seeds of every world and method.
    jobs, rows = [], []
    n_seeds = max(len(c.seeds) for c in cfg.worlds.values())
    for i in range(n_seeds):
        for world, wcfg in cfg.worlds.items():
            if i >= len(wcfg.seeds):
                continue
            seed = wcfg.seeds[i]
            for method in cfg.methods:
                f = out / "runs" / world / f"{method}_s{seed}.json"
                if f.exists():
                    rows.append(json.loads(f.read_text()))
                    continue
                opt = dev[world]["path"] if method.partition(":")[0] in OPTION_METHODS else None
                jobs.append((world, method, seed, cfg, opt, args.tensorboard, str(f)))
    print(f"{len(rows)} runs already done, {len(jobs)} to run", flush=True)
    missing = [f"{j[0]}/{j[1]}_s{j[2]}" for j in jobs] if args.summarize else []
    if args.summarize:
        jobs = []
        if missing:
            print(f"missing ({len(missing)}): {', '.join(missing)}", flush=True)
    if jobs and args.jobs <= 1:  # in this process (tests, debugging)
        for job in jobs:
            r = run_one(job)
            print(json.dumps(r), flush=True)
            rows.append(r)
    elif jobs:
        with get_context("spawn").Pool(max(1, args.jobs), maxtasksperchild=1) as pool:
            for r in pool.imap_unordered(run_one, jobs):
                print(json.dumps(r), flush=True)
                rows.append(r)
    summary = summarize(rows, dev, cfg)
    text = markdown(summary, cfg)
    print(text)
    print(f"wall {time.perf_counter() - t0:.0f} s", flush=True)
    meta = {
        "command": "python benchmarks/bench_sb3.py "
        + " ".join(a for a in (argv or sys.argv[1:]) if a != "--summarize"),
        "config": asdict(cfg),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "missing_runs": missing,
    }
    (out / "results.json").write_text(
        json.dumps({"meta": meta, "development": dev, "summary": summary}, indent=1)
    )
    if missing:
        text += f"\n\nMissing runs ({len(missing)}, not in the table): {', '.join(missing)}."
    (out / "results.md").write_text(text + "\n")
    return summary


if __name__ == "__main__":
    main()
