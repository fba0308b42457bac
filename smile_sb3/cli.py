"""The ``smile-sb3`` command.

Sub-commands: ``develop`` (this module), ``reproduce <experiment>`` (registered by the modules in
:mod:`smile_sb3.experiments`), ``train`` (registered by :mod:`smile_sb3.train`). A module joins
the CLI by defining ``add_cli(subparsers)`` that adds its parser and sets ``func`` on it.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from smile_sb3._cli_common import (  # CLIError, make_env, ...: also importable from here
    DEFAULT_ENV,
    CLIError,
    _nonneg_int,
    _positive_int,
    make_env,
)

__all__ = ["build_parser", "main"]

_REPRODUCE_MODULES = ("smile_sb3.experiments.four_room", "smile_sb3.experiments.playworld")
_TOP_MODULES = ("smile_sb3.train",)


# --- develop ---------------------------------------------------------------------------------
def _add_develop(sub: Any) -> None:
    p = sub.add_parser(
        "develop",
        help="run the SMILe development loop and save the options",
        description="Run SMILe (babbling -> motivating -> skill acquisition) on a discrete "
        "Gymnasium env. Writes OUT/options.zip, OUT/records.json, OUT/checkpoint.zip and, for "
        "grid envs, OUT/interest_map.png.",
    )
    p.add_argument("--env", default=DEFAULT_ENV, help=f"Gymnasium env id (default {DEFAULT_ENV})")
    p.add_argument("--skills", type=_positive_int, default=4, help="number of skills (default 4)")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="seed (default 0)")
    p.add_argument("--out", default="runs/develop", help="output folder (default runs/develop)")
    p.add_argument(
        "--resume", action="store_true", help="continue from OUT/checkpoint.zip if it exists"
    )
    p.add_argument("--babbling-episodes", type=_positive_int, default=None)
    p.add_argument("--babbling-episode-steps", type=_positive_int, default=None)
    p.add_argument("--acquisition-episodes", type=_positive_int, default=None)
    p.add_argument("--interest-gamma", type=float, default=None)
    p.add_argument(
        "--local-interest",
        default=None,
        help="local interest measure: smile (Eq. 1), entropy, controllability",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--tensorboard", default=None, metavar="DIR", help="TensorBoard folder")
    p.add_argument(
        "--learner",
        choices=("tabular", "dqn"),
        default="tabular",
        help="skill learner: tabular (Eq. 3, default) or dqn (SMDPDQN, function approximation)",
    )
    p.add_argument(
        "--dqn-timesteps", type=_positive_int, default=20_000, help="decisions per skill (dqn)"
    )
    p.set_defaults(func=_run_develop)


def _run_develop(args: argparse.Namespace) -> int:
    from smile_sb3.plotting import grid_layout, plot_interest_map
    from smile_sb3.smile import SMILe

    env = make_env(args.env)
    out = Path(args.out)
    kwargs = {
        k: v
        for k, v in {
            "babbling_episodes": args.babbling_episodes,
            "babbling_episode_steps": args.babbling_episode_steps,
            "acquisition_episodes": args.acquisition_episodes,
            "interest_gamma": args.interest_gamma,
            "local_interest": args.local_interest,
        }.items()
        if v is not None
    }
    if args.learner == "dqn":
        from smile_sb3.skills import DQNSkillLearner

        kwargs["skill_learner"] = DQNSkillLearner(total_timesteps=args.dqn_timesteps)
    ckpt = out / "checkpoint.zip"
    if args.resume and ckpt.exists():
        agent = SMILe.resume(ckpt, env, **kwargs)
        print(f"resuming from {ckpt} with {len(agent.options)} skills")
    else:
        if ckpt.exists() and not args.resume:
            raise CLIError(f"{ckpt} exists: pass --resume to continue it, or choose another --out")
        agent = SMILe(env, seed=args.seed, checkpoint_dir=out, **kwargs)
    callbacks = []
    if args.tensorboard is not None:
        from smile_sb3.callbacks import TensorBoardDevelopmentCallback

        callbacks.append(TensorBoardDevelopmentCallback(args.tensorboard))
    options = agent.develop(args.skills, callback=callbacks, progress_bar=not args.no_progress)
    out.mkdir(parents=True, exist_ok=True)
    path = options.save(out / "options")
    from smile_sb3.options import atomic_write_bytes

    records = {
        "env": args.env,
        "seed": agent.seed,
        "config": agent.get_config(),
        "subgoals": options.subgoals,
        "records": agent.records_json(),
    }
    atomic_write_bytes(out / "records.json", json.dumps(records, indent=1).encode())
    print(f"{len(options)} skills, subgoals {options.subgoals}")
    print(f"wrote {path} and {out / 'records.json'}")
    if grid_layout(env) is not None and agent.records:
        last = next((r for r in reversed(agent.records) if r.interest), None)
        first = agent.records[0]
        png = out / "interest_map.png"
        plot_interest_map(
            env,
            first.interest if first.interest else last.interest,  # type: ignore[union-attr]
            options.subgoals,
            png,
            title=f"{args.env}: interest (iteration 1) and subgoals",
        )
        print(f"wrote {png}")
    return 0


# --- parser ----------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The ``smile-sb3`` argument parser with every registered sub-command.

    Example:
        >>> build_parser().parse_args(["develop", "--skills", "2"]).skills
        2
    """
    parser = argparse.ArgumentParser(
        prog="smile-sb3",
        description="SMILe self-motivated skill discovery for Gymnasium and Stable-Baselines3.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    _add_develop(sub)
    rep = sub.add_parser(
        "reproduce",
        help="reproduce an experiment of the paper",
        description="Reproduce an experiment of the SMILe paper.",
    )
    rep_sub = rep.add_subparsers(dest="experiment", metavar="EXPERIMENT")
    rep_sub.required = True
    for name in _REPRODUCE_MODULES:
        _register(name, rep_sub)
    for name in _TOP_MODULES:
        _register(name, sub)
    return parser


def _register(module: str, sub: Any) -> None:
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name == module:
            return
        raise
    mod.add_cli(sub)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``smile-sb3`` command; returns the exit status.

    Example:
        >>> main(["develop", "--env", "NoSuchEnv-v0"])  # a one-line error on stderr
        2
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    from smile_sb3.options import OptionsFileError

    try:
        return int(args.func(args) or 0)
    except (CLIError, ValueError, TypeError, FileNotFoundError, OptionsFileError) as exc:
        print(f"smile-sb3: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("smile-sb3: interrupted (the last checkpoint is kept)", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
