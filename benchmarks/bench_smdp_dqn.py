"""Benchmark: SMDP DQN with SMILe options vs SB3's DQN on primitives (Four-Room, far goal).

Task: :class:`~smile_sb3.envs.FourRoomEnv` (13x13, failure probability 0.3) with the goal in
the bottom-right corner (state 103), start in the top-left corner, reward 1 at the goal,
training episodes of at most ``--train-episode-steps`` primitive steps.

Methods (same hyperparameters, not tuned for either):

- ``smdp_dqn+smile``: :class:`~smile_sb3.smdp_dqn.SMDPDQN` on
  ``OptionsWrapper(env, options)``, where ``options`` are 4 tabular SMILe skills developed once,
  with ``--dev-seed``, on the task-free ``smile_sb3/FourRoom-v0`` (paper defaults). Their
  development cost (primitive steps) is reported separately: it is paid once for any task.
- ``dqn``: SB3's :class:`~stable_baselines3.DQN` on the primitive actions.

``--interrupt`` and ``--intra-option`` run SMDP DQN with ``interrupt=True`` (the Q-network stops
an option where another available action is worth more; the evaluation episodes interrupt
with the current network too) and ``intra_option=True`` (the primitive steps inside options
also enter the replay buffer as one-step transitions); the method is then named
``smdp_dqn+smile+interrupt``, ``smdp_dqn+smile+intra`` or ``smdp_dqn+smile+interrupt+intra``.
Without them the command and its results are as below.

The figures below are of 2026-12-15, before SMDPDQN's issue-23 defaults (``interrupt_start``,
``intra_option_values``); they are kept as that day's record. The current SB3 benchmark, with
today's defaults, more worlds and PPO, is ``benchmarks/bench_sb3.py`` (``benchmarks/sb3.md``).

With both, on the library's current default options (2026-12-15, after the option-termination
default became ``"learned"``; 2 Xeon cores, 101 s wall; the DQN rows equal the table below)::

    python benchmarks/bench_smdp_dqn.py --seeds 0 1 2 3 4 5 6 7 8 9 --workers 2 \
        --interrupt --intra-option

    SMILe options: subgoals [38, 98, 63, 61], development cost 267,518 primitive steps
    | method | reached | mean primitive steps [95% bootstrap CI] | median | mean decisions |
    |---|---|---|---|---|
    | dqn | 10/10 | 11000 [9300, 12700] | 11000 | 11000 |
    | smdp_dqn+smile+interrupt+intra | 10/10 | 12234 [11431, 12928] | 12477 | 10300 |

The goal "SMDP DQN + SMILe options <= DQN on primitives" is **not met** (12,234 vs 11,000; the
CIs overlap). It depends on the one option set a run develops, so the same 10 seeds with the
option sets of development seeds 0, 1, 2 (``--dev-seed``) and both terminations
(``--option-termination``), mean primitive steps to the threshold (DQN: 11,000 in every run):

    | options (termination) | dev seed 0 | dev seed 1 | dev seed 2 | mean |
    |---|---|---|---|---|
    | learned (default) | 12,234 | 13,360 | 10,814 | 12,136 |
    | subgoal (paper)   | 51,732 | 11,531 | 17,512 | 26,925 |

95% CIs: learned [11,431, 12,928], [12,129, 14,346], [9,584, 12,017]; subgoal [47,303,
56,383], [10,028, 13,011], [15,608, 19,262].

Learned termination removes the bad option sets (worst 13,360 against 51,732); one of three
sets beats DQN's mean (10,814), none by more than DQN's CI. An earlier run (before the
development's random streams changed; subgoals [38, 81, 99, 7], subgoal termination) gave 11,738
[9,786, 13,615] in 7,300 decisions: the same picture, level with DQN, not below it.

Each flag alone, seeds 0 1 2 (``--seeds 0 1 2 --workers 2`` plus the flags; mean primitive
steps to threshold, per-seed values in brackets; DQN 10,333 [11000, 6000, 14000] in each run):
plain 15,785 [14294, 19533, 13529] (the rows below), ``--interrupt`` 12,889 [11535, 13511,
13620], ``--intra-option`` 20,292 [21877, 22121, 16877], both 9,554 [8989, 13046, 6626].
Intra-option transitions alone slow it down here; with interruption they help.

Every ``--eval-every`` decisions, ``--eval-episodes`` greedy evaluation episodes (masked for
options) are run, each capped at ``--eval-cap`` primitive steps; an episode succeeds if it
reaches the goal. The measure is the number of training primitive steps taken when the
success rate first reaches ``--threshold`` (evaluation steps not counted); a run that does not
get there within ``--budget`` decisions is reported as not reached.

Run (about 5 minutes on 2 cores; ``--seeds 0 1 2`` for a quicker look)::

    python benchmarks/bench_smdp_dqn.py --seeds 0 1 2 3 4 5 6 7 8 9 --workers 2

Results of that command (2026-12-12; smile-sb3 0.1.0, SB3 2.9.2, torch 2.13 CPU, 2 Xeon cores,
308 s wall). SMILe options: subgoals [38, 81, 99, 7], development cost 291,176 primitive steps
(once, task-free, not included below). All 20 runs reached the threshold::

    | method | seed | reached | primitive steps to threshold | decisions | best success | wall s |
    |---|---|---|---|---|---|---|
    | dqn | 0 | yes | 11000 | 11000 | 1.00 | 67.7 |
    | dqn | 1 | yes | 6000 | 6000 | 0.95 | 36.5 |
    | dqn | 2 | yes | 14000 | 14000 | 1.00 | 73.7 |
    | dqn | 3 | yes | 11000 | 11000 | 1.00 | 48.3 |
    | dqn | 4 | yes | 16000 | 16000 | 1.00 | 45.2 |
    | dqn | 5 | yes | 11000 | 11000 | 0.95 | 27.9 |
    | dqn | 6 | yes | 12000 | 12000 | 1.00 | 34.7 |
    | dqn | 7 | yes | 9000 | 9000 | 0.90 | 28.0 |
    | dqn | 8 | yes | 12000 | 12000 | 1.00 | 19.8 |
    | dqn | 9 | yes | 8000 | 8000 | 0.95 | 7.9 |
    | smdp_dqn+smile | 0 | yes | 14294 | 3000 | 0.95 | 17.3 |
    | smdp_dqn+smile | 1 | yes | 19533 | 4000 | 1.00 | 16.0 |
    | smdp_dqn+smile | 2 | yes | 13529 | 3000 | 1.00 | 14.7 |
    | smdp_dqn+smile | 3 | yes | 50900 | 15000 | 0.90 | 96.9 |
    | smdp_dqn+smile | 4 | yes | 9770 | 2000 | 1.00 | 5.3 |
    | smdp_dqn+smile | 5 | yes | 14561 | 3000 | 1.00 | 6.6 |
    | smdp_dqn+smile | 6 | yes | 18453 | 4000 | 1.00 | 9.8 |
    | smdp_dqn+smile | 7 | yes | 10907 | 2000 | 0.90 | 3.5 |
    | smdp_dqn+smile | 8 | yes | 14558 | 3000 | 0.95 | 6.1 |
    | smdp_dqn+smile | 9 | yes | 41968 | 10000 | 0.90 | 17.7 |

    | method | reached | mean primitive steps [95% bootstrap CI] | median | mean decisions |
    |---|---|---|---|---|
    | dqn | 10/10 | 11000 [9298, 12700] | 11000 | 11000 |
    | smdp_dqn+smile | 10/10 | 20847 [13779, 29488] | 14560 | 4900 |

Read: with the options, SMDP DQN needs fewer *decisions* (mean 4,900 vs 11,000) but more
*primitive steps* (mean 20,847 vs 11,000; median 14,560 vs 11,000) than DQN on primitives,
whose 95% interval of the mean lies entirely below SMDP DQN's. Caveats: evaluations every
1,000 decisions are about 5x coarser in primitive steps for SMDP DQN (one decision is ~4.8
primitive steps here); both use the same ``learning_starts`` in decisions, i.e. a ~5x longer
random warm-up in primitive steps for SMDP DQN; the development cost is not amortised here
(one task only). Not tuned for either method.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium.wrappers import TimeLimit
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

import smile_sb3  # noqa: F401  (registers the envs)
from smile_sb3 import OptionSet, OptionsWrapper, SMILe
from smile_sb3.envs import FourRoomEnv
from smile_sb3.smdp_dqn import SMDPDQN
from smile_sb3.train import DEFAULT_HYPERPARAMS

GOAL = 103  # bottom-right corner of the 13x13 map


@dataclass
class Config:
    """Benchmark settings (one line each)."""

    seeds: list[int] = field(default_factory=lambda: list(range(10)))
    """Seeds of the learners (environment and networks)."""
    dev_seed: int = 0
    """Seed of the SMILe development (options shared by all learner seeds)."""
    n_skills: int = 4
    """Number of SMILe skills."""
    budget: int = 50_000
    """Decision budget of each run."""
    eval_every: int = 1_000
    """Decisions between evaluations."""
    eval_episodes: int = 20
    """Greedy evaluation episodes per evaluation."""
    eval_cap: int = 100
    """Primitive steps per evaluation episode."""
    threshold: float = 0.9
    """Success rate to reach."""
    train_episode_steps: int = 1_000
    """Primitive steps per training episode."""
    gamma: float = 0.95
    """Discount per primitive step (SMILe's)."""
    workers: int = 2
    """Parallel processes."""
    interrupt: bool = False
    """SMDP DQN with interrupt=True."""
    intra_option: bool = False
    """SMDP DQN with intra_option=True."""
    option_termination: str | None = None
    """SMILe's option_termination for the skills (None: SMILe's default, 'learned')."""

    @property
    def smdp_method(self) -> str:
        """The name of the SMDP DQN method (with its flags)."""
        flags = ("+interrupt" if self.interrupt else "") + ("+intra" if self.intra_option else "")
        return "smdp_dqn+smile" + flags


# the same, untuned hyperparameters as `smile-sb3 train` (shared by both methods)
HYPERPARAMS: dict[str, Any] = {**DEFAULT_HYPERPARAMS["dqn"], "device": "cpu"}


def develop_options(cfg: Config, path: Path) -> tuple[OptionSet, int]:
    """Develop the SMILe skills on the task-free Four-Room; return them and their cost."""
    agent = SMILe(
        gym.make("smile_sb3/FourRoom-v0"),
        seed=cfg.dev_seed,
        gamma=cfg.gamma,
        option_termination=cfg.option_termination,
    )
    options = agent.develop(n_skills=cfg.n_skills)
    options.save(path)
    cost = sum(
        r.steps.get("babbling_primitive", 0) + r.steps.get("acquisition_primitive", 0)
        for r in agent.records
    )
    return options, int(cost)


def task_env(cap: int) -> gym.Env[Any, Any]:
    """Four-Room with the far goal, capped at ``cap`` primitive steps."""
    return TimeLimit(FourRoomEnv(goal=GOAL), max_episode_steps=cap)


class EvalUntil(BaseCallback):
    """Evaluates every ``every`` decisions; stops training once the threshold is reached."""

    def __init__(self, cfg: Config, options: OptionSet | None, seed: int) -> None:
        super().__init__()
        self.cfg = cfg
        self.masked = options is not None
        self.interrupt = self.masked and cfg.interrupt
        self.eval_env = OptionsWrapper(task_env(cfg.eval_cap), options, gamma=cfg.gamma)
        self.eval_env.reset(seed=10_000 + seed)
        self.primitive = 0
        self.history: list[tuple[int, int, float]] = []
        self.reached: tuple[int, int] | None = None

    def _on_step(self) -> bool:
        self.primitive += sum(int(i.get("option_steps", 1)) for i in self.locals["infos"])
        if self.num_timesteps % self.cfg.eval_every != 0:
            return True
        rate = self.success_rate()
        self.history.append((self.num_timesteps, self.primitive, rate))
        if rate >= self.cfg.threshold:
            self.reached = (self.num_timesteps, self.primitive)
            return False
        return True

    def success_rate(self) -> float:
        env = self.eval_env
        model: Any = self.model
        if self.interrupt:  # the current network interrupts the evaluation's options too
            env.set_interrupt(model.interrupt_hook())
        wins = 0
        for _ in range(self.cfg.eval_episodes):
            obs, _ = env.reset()
            while True:
                if self.masked:
                    action, _ = model.predict(
                        obs, deterministic=True, action_masks=env.action_masks()
                    )
                else:
                    action, _ = model.predict(obs, deterministic=True)
                obs, _, term, trunc, _ = env.step(int(action))
                if term or trunc:
                    wins += int(term)
                    break
        return wins / self.cfg.eval_episodes


def run_one(job: tuple[str, int, Config, str | None]) -> dict[str, Any]:
    """Train one method with one seed; return its record."""
    method, seed, cfg, options_path = job
    th.set_num_threads(1)
    t0 = time.perf_counter()
    train = Monitor(task_env(cfg.train_episode_steps))
    if method.startswith("smdp_dqn+smile"):
        assert options_path is not None
        options = OptionSet.load(options_path, train)
        env = OptionsWrapper(train, options, gamma=cfg.gamma)
        model: Any = SMDPDQN(
            "MlpPolicy",
            env,
            gamma=cfg.gamma,
            seed=seed,
            interrupt=cfg.interrupt,
            intra_option=cfg.intra_option,
            **HYPERPARAMS,
        )
        cb = EvalUntil(cfg, options, seed)
    else:
        model = DQN("MlpPolicy", train, gamma=cfg.gamma, seed=seed, **HYPERPARAMS)
        cb = EvalUntil(cfg, None, seed)
    model.learn(cfg.budget, callback=cb)
    return {
        "method": method,
        "seed": seed,
        "reached": cb.reached is not None,
        "decisions": cb.reached[0] if cb.reached else None,
        "primitive_steps": cb.reached[1] if cb.reached else None,
        "total_primitive_steps": cb.primitive,
        "final_success": cb.history[-1][2] if cb.history else 0.0,
        "best_success": max((h[2] for h in cb.history), default=0.0),
        "seconds": round(time.perf_counter() - t0, 1),
    }


def bootstrap_ci(values: list[float], n: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95% percentile-bootstrap interval of the mean."""
    rng = np.random.default_rng(seed)
    arr = np.asarray(values, dtype=float)
    means = rng.choice(arr, size=(n, arr.size), replace=True).mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def table(rows: list[dict[str, Any]], cfg: Config, dev_cost: int, subgoals: list[int]) -> str:
    """The result table (Markdown)."""
    out = [
        f"Four-Room 13x13, goal state {GOAL} (bottom-right), threshold success >= "
        f"{cfg.threshold} over {cfg.eval_episodes} greedy episodes capped at {cfg.eval_cap} "
        f"steps, evaluated every {cfg.eval_every} decisions, budget {cfg.budget} decisions.",
        f"SMILe options: {cfg.n_skills} tabular skills (dev seed {cfg.dev_seed}), subgoals "
        f"{subgoals}, development cost {dev_cost} primitive steps (once, task-free; not "
        "included below).",
        "",
        "| method | seed | reached | primitive steps to threshold | decisions | best success "
        "| wall s |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["method"], r["seed"])):
        steps = r["primitive_steps"] if r["reached"] else f"> {r['total_primitive_steps']}"
        dec = r["decisions"] if r["reached"] else f"> {cfg.budget}"
        out.append(
            f"| {r['method']} | {r['seed']} | {'yes' if r['reached'] else 'no'} | {steps} "
            f"| {dec} | {r['best_success']:.2f} | {r['seconds']} |"
        )
    out += [
        "",
        "| method | reached | mean primitive steps [95% bootstrap CI] | median | mean decisions |",
        "|---|---|---|---|---|",
    ]
    for method in sorted({r["method"] for r in rows}):
        rs = [r for r in rows if r["method"] == method]
        ok = [float(r["primitive_steps"]) for r in rs if r["reached"]]
        dec = [float(r["decisions"]) for r in rs if r["reached"]]
        if ok:
            lo, hi = bootstrap_ci(ok)
            summary = (
                f"{np.mean(ok):.0f} [{lo:.0f}, {hi:.0f}] | {np.median(ok):.0f} | {np.mean(dec):.0f}"
            )
        else:
            summary = "- | - | -"
        out.append(f"| {method} | {len(ok)}/{len(rs)} | {summary} |")
    out.append("(means over the runs that reached the threshold)")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    defaults = Config()
    p.add_argument("--seeds", type=int, nargs="+", default=defaults.seeds)
    p.add_argument("--dev-seed", type=int, default=defaults.dev_seed)
    p.add_argument("--budget", type=int, default=defaults.budget)
    p.add_argument("--eval-every", type=int, default=defaults.eval_every)
    p.add_argument("--eval-episodes", type=int, default=defaults.eval_episodes)
    p.add_argument("--workers", type=int, default=defaults.workers)
    p.add_argument("--interrupt", action="store_true", help="SMDP DQN with interrupt=True")
    p.add_argument("--intra-option", action="store_true", help="SMDP DQN with intra_option=True")
    p.add_argument(
        "--option-termination",
        choices=("subgoal", "learned"),
        default=None,
        help="SMILe's option_termination for the skills (default: SMILe's, 'learned')",
    )
    p.add_argument("--out", default="runs/bench_smdp_dqn", help="folder for options and JSON")
    args = p.parse_args(argv)
    cfg = Config(
        seeds=args.seeds,
        dev_seed=args.dev_seed,
        budget=args.budget,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        workers=args.workers,
        interrupt=args.interrupt,
        intra_option=args.intra_option,
        option_termination=args.option_termination,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    options, dev_cost = develop_options(cfg, out / "options")
    print(f"developed {len(options)} skills, subgoals {options.subgoals}, cost {dev_cost} steps")
    jobs = [
        (m, s, cfg, str(out / "options.zip") if m != "dqn" else None)
        for s in cfg.seeds
        for m in (cfg.smdp_method, "dqn")
    ]
    with get_context("spawn").Pool(cfg.workers) as pool:
        rows = []
        for r in pool.imap_unordered(run_one, jobs):
            print(json.dumps(r), flush=True)
            rows.append(r)
    text = table(rows, cfg, dev_cost, options.subgoals)
    print()
    print(text)
    print(f"\ntotal wall time {time.perf_counter() - t0:.0f} s")
    (out / "results.json").write_text(
        json.dumps({"config": asdict(cfg), "dev_cost": dev_cost, "rows": rows}, indent=1)
    )
    (out / "results.md").write_text(text + "\n")


if __name__ == "__main__":
    main()
