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
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from smile_sb3._cli_common import (  # CLIError, make_env, ...: also importable from here
    DEFAULT_ENV,
    CLIError,
    _nonneg_int,
    _positive_int,
    _safe_name,
    check_writable_dir,
    make_env,
)
from smile_sb3.discovery import SUBGOAL_RULES
from smile_sb3.smile import ENGINES

__all__ = ["build_parser", "main"]

_REPRODUCE_MODULES = (
    "smile_sb3.experiments.four_room",
    "smile_sb3.experiments.playworld",
    "smile_sb3.experiments.compare",
    "smile_sb3.experiments.sweep",
)
_TOP_MODULES = ("smile_sb3.train",)
LOCAL_INTEREST_CHOICES = ("smile", "entropy", "controllability")
"""The built-in measures of ``smile_sb3.interest.LOCAL_INTEREST`` (``--local-interest``)."""


def tensorboard_run_dir(log_dir: str | Path, name: str, resume: bool = False) -> Path:
    """``log_dir/name_i``, SB3's run folder convention (``i`` = latest + 1, or latest on resume).

    Example:
        >>> import tempfile
        >>> log = Path(tempfile.mkdtemp())
        >>> tensorboard_run_dir(log, "SMILe").name
        'SMILe_1'
        >>> (log / "SMILe_1").mkdir(); tensorboard_run_dir(log, "SMILe").name
        'SMILe_2'
        >>> tensorboard_run_dir(log, "SMILe", resume=True).name  # continues the latest run
        'SMILe_1'
    """
    from stable_baselines3.common.utils import get_latest_run_id

    latest = get_latest_run_id(str(log_dir), name)
    return Path(log_dir) / f"{name}_{latest if resume and latest > 0 else latest + 1}"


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
    p.add_argument(
        "--seed",
        type=_nonneg_int,
        default=None,
        help="seed (default 0; with --resume, the checkpoint's, which cannot be changed)",
    )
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
        choices=LOCAL_INTEREST_CHOICES,
        help="local interest measure: smile (Eq. 1, default), entropy, controllability",
    )
    p.add_argument(
        "--subgoal-rule",
        default=None,
        choices=tuple(SUBGOAL_RULES),
        help="how subgoals are chosen: smile (Eq. 1-2, the paper; default), betweenness, "
        "eigenoptions, covering, random, hallways (Four-Room oracle); see smile_sb3.discovery",
    )
    p.add_argument(
        "--option-termination",
        default=None,
        choices=("subgoal", "learned"),
        help="where options stop: learned (also where the acquisition learned no value; the "
        "default with the tabular learner) or subgoal (the paper; the default with --learner dqn)",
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
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default=None,
        help="where babbling and acquisition run: auto (default: the compiled engine where the "
        "env describes itself, e.g. Four-Room, Playworld, FrozenLake / Taxi / CliffWalking "
        "through their P; else the Python path), compiled (an error where it cannot) or python "
        "(the reference); with --resume, the checkpoint's unless given",
    )
    p.set_defaults(func=_run_develop)


def _check_resume(agent: Any, args: argparse.Namespace, ckpt: Path) -> None:
    """Refuse a ``--resume`` whose ``--seed`` or ``--skills`` contradicts the checkpoint."""
    if args.seed is not None and args.seed != agent.seed:
        raise CLIError(
            f"--seed {args.seed} differs from the seed {agent.seed} of {ckpt}: a resumed run "
            f"keeps its seed (drop --seed, or start afresh in another --out)"
        )
    if args.skills < len(agent.options):
        raise CLIError(
            f"--skills {args.skills} is below the {len(agent.options)} skills {ckpt} already "
            f"has: pass --skills {len(agent.options)} or more (its options are kept as they are)"
        )


def _run_develop(args: argparse.Namespace) -> int:
    from smile_sb3.plotting import grid_layout, plot_interest_maps
    from smile_sb3.smile import SMILe

    out = Path(args.out)
    check_writable_dir(out, "--out")
    env = make_env(args.env, develop=True)
    kwargs = {
        k: v
        for k, v in {
            "babbling_episodes": args.babbling_episodes,
            "babbling_episode_steps": args.babbling_episode_steps,
            "acquisition_episodes": args.acquisition_episodes,
            "interest_gamma": args.interest_gamma,
            "local_interest": args.local_interest,
            "subgoal_rule": args.subgoal_rule,
            "option_termination": args.option_termination,
            "engine": args.engine,
        }.items()
        if v is not None
    }
    if args.learner == "dqn":
        from smile_sb3.skills import DQNSkillLearner

        kwargs["skill_learner"] = DQNSkillLearner(total_timesteps=args.dqn_timesteps)
    ckpt = out / "checkpoint.zip"
    if args.resume and ckpt.exists():
        agent = SMILe.resume(ckpt, env, **kwargs)
        resumed = True
        _check_resume(agent, args, ckpt)
        print(f"resuming from {ckpt} with {len(agent.options)} skills")
    else:
        if ckpt.exists() and not args.resume:
            raise CLIError(f"{ckpt} exists: pass --resume to continue it, or choose another --out")
        resumed = False
        seed = 0 if args.seed is None else args.seed
        agent = SMILe(env, seed=seed, checkpoint_dir=out, **kwargs)
    callbacks = []
    if args.tensorboard is not None:
        from smile_sb3.callbacks import TensorBoardDevelopmentCallback

        run = tensorboard_run_dir(
            args.tensorboard, f"SMILe_{_safe_name(args.env)}_s{agent.seed}", resume=resumed
        )
        callbacks.append(TensorBoardDevelopmentCallback(run))
        print(f"TensorBoard run: {run}")
    if agent.engine != "python":
        eng = agent.engine_env()
        if eng is None:
            print(
                f"engine: python (the compiled engine cannot run this env: {agent.engine_reason})"
            )
        else:
            cap = "no step cap" if eng.step_cap is None else f"step cap {eng.step_cap}"
            print(
                f"engine: compiled ({eng.world.source} world of {eng.layer}: "
                f"{eng.world.n_states} states, {cap})"
            )
    try:
        options = agent.develop(args.skills, callback=callbacks, progress_bar=not args.no_progress)
    except KeyboardInterrupt:
        if not ckpt.exists():
            raise KeyboardInterrupt("interrupted before the first skill: nothing saved") from None
        raise KeyboardInterrupt(
            f"interrupted; {ckpt} keeps the skills developed so far: continue with "
            f"--resume --out {out}"
        ) from None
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
    scored = any(r.visited_interest or r.visited_rule_scores for r in agent.records)
    if grid_layout(env) is not None and scored:
        what = "interest I" if agent.records[0].subgoal_rule == "smile" else "subgoal-rule score"
        png = out / "interest_map.png"
        plot_interest_maps(
            env,
            agent.records,
            png,
            title=f"{args.env}: {what} per iteration (as numbered in records.json)",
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


def _output_lock(args: argparse.Namespace) -> Any:
    """The lock a command holds for its whole run: ``develop --out`` and ``reproduce ... --out``
    lock their folder, ``train --save`` its model file (see :mod:`smile_sb3._lock`)."""
    import contextlib

    from smile_sb3._lock import lock_output

    # the folder is checked first: a bad --out / --save is a one-line error, not a traceback
    if args.command in ("develop", "reproduce") and getattr(args, "out", None):
        check_writable_dir(args.out, "--out")
        return lock_output(args.out)
    if args.command == "train" and getattr(args, "save", None):
        from smile_sb3.train import _zip_name

        check_writable_dir(Path(args.save).parent, "--save's folder")
        return lock_output(_zip_name(args.save), file=True, what="model file")
    return contextlib.nullcontext()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``smile-sb3`` command; returns the exit status.

    Example:
        >>> main(["develop", "--env", "NoSuchEnv-v0"])  # a one-line error on stderr
        2
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    from smile_sb3._lock import OutputLockedError
    from smile_sb3.options import OptionsFileError

    show = warnings.showwarning
    warnings.showwarning = _one_line_warning
    try:
        with _output_lock(args):
            return int(args.func(args) or 0)
    except (
        CLIError,
        ValueError,
        TypeError,
        FileNotFoundError,
        OptionsFileError,
        OutputLockedError,
    ) as exc:
        print(f"smile-sb3: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # the commands say in the message what was kept
        print(f"smile-sb3: {exc or 'interrupted'}", file=sys.stderr)
        return 130
    finally:
        warnings.showwarning = show


def _one_line_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """The CLI's warnings: ``smile-sb3: warning: MESSAGE`` on stderr."""
    print(f"smile-sb3: warning: {message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
