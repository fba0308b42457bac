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
    "smile_sb3.experiments.generalize",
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
    p.add_argument(
        "--env",
        default=None,
        help=f"Gymnasium env id (default {DEFAULT_ENV}; with --resume, the checkpoint's)",
    )
    p.add_argument(
        "--env-kwargs",
        type=_parse_key_value,
        nargs="+",
        default=None,
        metavar="KEY=VALUE",
        help="gym.make arguments, e.g. is_slippery=False (with --resume, the checkpoint's)",
    )
    p.add_argument(
        "--skills",
        type=_positive_int,
        default=None,
        help="number of skills (default 4; with --resume, the checkpoint's)",
    )
    p.add_argument(
        "--seed",
        type=_nonneg_int,
        default=None,
        help="seed (default 0; with --resume, the checkpoint's, which cannot be changed)",
    )
    p.add_argument("--out", default="runs/develop", help="output folder (default runs/develop)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue from OUT/checkpoint.zip if it exists (its env, env kwargs, skills and "
        "settings; a different value given is refused)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="start afresh in OUT even if it holds a run (its checkpoint, options, records and "
        "interest map are replaced)",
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
        default=None,
        help="skill learner: tabular (Eq. 3, default) or dqn (SMDPDQN, function approximation)",
    )
    p.add_argument(
        "--dqn-timesteps",
        type=_positive_int,
        default=None,
        help="decisions per skill (dqn; default 20000)",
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


_SETTINGS = {  # develop's flags that set a SMILe constant: (flag, config key)
    "babbling_episodes": "--babbling-episodes",
    "babbling_episode_steps": "--babbling-episode-steps",
    "acquisition_episodes": "--acquisition-episodes",
    "interest_gamma": "--interest-gamma",
    "local_interest": "--local-interest",
    "subgoal_rule": "--subgoal-rule",
    "option_termination": "--option-termination",
}
_DEVELOP_OUTPUTS = ("checkpoint.zip", "options.zip", "records.json", "interest_map.png")


def _parse_key_value(text: str) -> tuple[str, Any]:
    from smile_sb3.train import _parse_hyperparam

    return _parse_hyperparam(text)


def _shown(value: Any) -> str:
    """A flag's value as the command line writes it (``{"a": 1}`` as ``a=1``)."""
    if isinstance(value, dict):
        return " ".join(f"{k}={v}" for k, v in value.items()) or "(none)"
    return str(value)


def _refuse_changed(flag: str, given: Any, kept: Any, ckpt: Path) -> None:
    if given is not None and given != kept:
        raise CLIError(
            f"{flag} {_shown(given)} differs from the {_shown(kept)} of {ckpt}: a resumed run "
            f"keeps the settings it started with (drop {flag}, or start afresh with --overwrite "
            "or in another --out)"
        )


def _resume_settings(args: argparse.Namespace, ckpt: Path) -> dict[str, Any]:
    """The run to continue: env, env kwargs, skills, learner from ``ckpt``; flags checked.

    A flag given with ``--resume`` must agree with the checkpoint (``--skills`` may grow the
    run; ``--engine`` may change where the phases run): else a :class:`CLIError`.
    """
    from smile_sb3.smile import read_checkpoint

    state, _ = read_checkpoint(ckpt)
    run = state.get("run") or {}
    cfg = state["config"]
    done = sum(1 for r in state["records"] if r.get("subgoal") is not None)
    if run:
        _refuse_changed("--env", args.env, run["env"], ckpt)
        given_kwargs = None if args.env_kwargs is None else dict(args.env_kwargs)
        _refuse_changed("--env-kwargs", given_kwargs, run["env_kwargs"], ckpt)
        _refuse_changed("--learner", args.learner, run["learner"], ckpt)
        _refuse_changed("--dqn-timesteps", args.dqn_timesteps, run.get("dqn_timesteps"), ckpt)
    if args.seed is not None and args.seed != cfg["seed"]:
        raise CLIError(
            f"--seed {args.seed} differs from the seed {cfg['seed']} of {ckpt}: a resumed run "
            f"keeps its seed (drop --seed, or start afresh with --overwrite or in another --out)"
        )
    for key, flag in _SETTINGS.items():
        _refuse_changed(flag, getattr(args, key), cfg.get(key), ckpt)
    skills = args.skills if args.skills is not None else run.get("skills", 4)
    if skills < done:
        raise CLIError(
            f"--skills {skills} is below the {done} skills {ckpt} already has: pass --skills "
            f"{done} or more (its options are kept as they are)"
        )
    return {
        "env": run.get("env", args.env or DEFAULT_ENV),
        "env_kwargs": run.get("env_kwargs", dict(args.env_kwargs or [])),
        "skills": skills,
        "learner": run.get("learner", args.learner or "tabular"),
        "dqn_timesteps": run.get("dqn_timesteps", args.dqn_timesteps),
    }


def _run_develop(args: argparse.Namespace) -> int:
    from smile_sb3.plotting import grid_layout, plot_interest_maps
    from smile_sb3.smile import SMILe

    out = Path(args.out)
    check_writable_dir(out, "--out")
    if args.resume and args.overwrite:
        raise CLIError("--resume and --overwrite contradict each other: pass one of them")
    if args.tensorboard is not None:
        check_writable_dir(args.tensorboard, "--tensorboard")
    ckpt = out / "checkpoint.zip"
    resumed = args.resume and ckpt.exists()
    if resumed:
        run = _resume_settings(args, ckpt)
    else:
        if ckpt.exists() and not args.overwrite:
            raise CLIError(
                f"{ckpt} exists: pass --resume to continue it, --overwrite to start afresh, or "
                "choose another --out"
            )
        run = {
            "env": args.env or DEFAULT_ENV,
            "env_kwargs": dict(args.env_kwargs or []),
            "skills": 4 if args.skills is None else args.skills,
            "learner": args.learner or "tabular",
            "dqn_timesteps": args.dqn_timesteps,
        }
    env = make_env(run["env"], develop=True, **run["env_kwargs"])
    if args.overwrite:
        for name in _DEVELOP_OUTPUTS:
            (out / name).unlink(missing_ok=True)
    kwargs: dict[str, Any] = (
        {} if resumed else {k: getattr(args, k) for k in _SETTINGS if getattr(args, k) is not None}
    )
    if args.engine is not None:
        kwargs["engine"] = args.engine
    if run["learner"] == "dqn":
        from smile_sb3.skills import DQNSkillLearner

        steps = 20_000 if run["dqn_timesteps"] is None else run["dqn_timesteps"]
        kwargs["skill_learner"] = DQNSkillLearner(total_timesteps=steps)
    if resumed:
        agent = SMILe.resume(ckpt, env, **kwargs)
        print(f"resuming from {ckpt} with {len(agent.options)} skills ({run['env']})")
    else:
        seed = 0 if args.seed is None else args.seed
        agent = SMILe(env, seed=seed, checkpoint_dir=out, **kwargs)
    agent.run_info = run
    callbacks = []
    if args.tensorboard is not None:
        from smile_sb3.callbacks import TensorBoardDevelopmentCallback

        tb_run = tensorboard_run_dir(
            args.tensorboard, f"SMILe_{_safe_name(run['env'])}_s{agent.seed}", resume=resumed
        )
        callbacks.append(TensorBoardDevelopmentCallback(tb_run))
        print(f"TensorBoard run: {tb_run}")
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
        options = agent.develop(
            run["skills"], callback=callbacks, progress_bar=not args.no_progress
        )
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
        "env": run["env"],
        "env_kwargs": run["env_kwargs"],
        "seed": agent.seed,
        "config": agent.get_config(),
        "subgoals": options.subgoals,
        "records": agent.records_json(),
    }
    atomic_write_bytes(out / "records.json", json.dumps(records, indent=1).encode())
    print(f"{len(options)} skills, subgoals {options.subgoals}")
    useless = [r.iteration for r in agent.records if r.warnings]
    if useless:
        print(
            f"{len(useless)} of them may be useless (iterations {useless}: see the warnings "
            "above, kept in records.json as each record's warnings)"
        )
    print(f"wrote {path} and {out / 'records.json'}")
    scored = any(r.visited_interest or r.visited_rule_scores for r in agent.records)
    if grid_layout(env) is not None and scored:
        what = "interest I" if agent.records[0].subgoal_rule == "smile" else "subgoal-rule score"
        png = out / "interest_map.png"
        plot_interest_maps(
            env,
            agent.records,
            png,
            title=f"{run['env']}: {what} per iteration (as numbered in records.json)",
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

    stack = contextlib.ExitStack()
    # the folder is checked first: a bad --out / --save is a one-line error, not a traceback;
    # a folder made for a run that fails before writing anything there is removed again
    try:
        if args.command in ("develop", "reproduce") and getattr(args, "out", None):
            stack.enter_context(_removed_if_left_empty(Path(args.out)))
            check_writable_dir(args.out, "--out")
            stack.enter_context(lock_output(args.out))
        elif args.command == "train" and getattr(args, "save", None):
            from smile_sb3.train import _zip_name

            stack.enter_context(_removed_if_left_empty(Path(args.save).parent))
            check_writable_dir(Path(args.save).parent, "--save's folder")
            stack.enter_context(lock_output(_zip_name(args.save), file=True, what="model file"))
    except BaseException:
        stack.close()
        raise
    return stack


def _removed_if_left_empty(folder: Path) -> Any:
    """A context that removes, on exit, the folders of ``folder``'s path it did not find on
    entry and that are still empty (deepest first)."""
    import contextlib

    @contextlib.contextmanager
    def scope() -> Any:
        created = [p for p in (folder, *folder.parents) if not p.exists()]
        try:
            yield
        finally:
            for p in created:
                try:
                    p.rmdir()
                except OSError:
                    break

    return scope()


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
