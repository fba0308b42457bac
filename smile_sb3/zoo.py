"""rl-zoo3 entry point: train SMDPDQN and SMDPPPO over SMILe options with the RL Zoo.

``python -m smile_sb3.zoo train ARGS`` runs ``rl_zoo3.train`` after:

- registering ``smdp_dqn`` (:class:`~smile_sb3.smdp_dqn.SMDPDQN`), ``smdp_ppo``
  (:class:`~smile_sb3.smdp_ppo.SMDPPPO`, PPO over options with ``gamma**k`` advantages) and
  ``ppo_mask`` (sb3-contrib's ``MaskablePPO``, per-decision ``gamma``, kept for comparison) in
  rl-zoo3's ``ALGOS`` (and ``smdp_dqn`` / ``smdp_ppo`` in its hyperparameter samplers, as
  ``dqn``'s / ``ppo``'s, for ``--optimize``);
- importing :mod:`smile_sb3` (which registers ``smile_sb3/FourRoom-v0`` and the other envs);
- passing ``--conf-file smile_sb3/hyperparams/<algo>.yml`` when that file exists and no
  ``--conf-file`` is given (rl-zoo3 only looks for ``hyperparams/<algo>.yml`` inside its own
  package);
- turning ``--options FILE`` (our flag, not rl-zoo3's) into the environment variable
  ``SMILE_SB3_OPTIONS``, read by :func:`options_wrapper`, the ``env_wrapper`` of our YAML
  files. With options, rl-zoo3's periodic evaluation is switched off unless ``--eval-freq``
  is given: its ``EvalCallback`` calls ``model.predict`` without action masks, so it could
  choose an option outside its initiation set;
- with ``--options``, adding :class:`~smile_sb3.callbacks.OptionStatsCallback` (rl-zoo3's
  ``callback`` hyperparameter), so that the TensorBoard run has the ``options/*`` scalars,
  unless ``--hyperparams callback:...`` is given;
- passing ``--seed 0`` when no ``--seed`` is given (rl-zoo3 alone draws a random seed), so
  that the same command gives the same run, like the other ``smile-sb3`` commands.

Example::

    smile-sb3 develop --env smile_sb3/FourRoom-v0 --skills 4 --out runs/fr
    python -m smile_sb3.zoo train --algo smdp_dqn --env smile_sb3/FourRoom-v0 \\
        --options runs/fr/options.zip -n 20000 --progress
    python -m smile_sb3.zoo train --algo smdp_ppo --env smile_sb3/FourRoom-v0 \\
        --options runs/fr/options.zip -n 50000

Needs the ``zoo`` extra: ``pip install "smile-sb3[zoo]"`` (rl-zoo3 >= 2.9.2).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

__all__ = [
    "OPTIONS_ENV_VAR",
    "hyperparams_path",
    "main",
    "options_wrapper",
    "register_algos",
    "zoo_arguments",
]

OPTIONS_ENV_VAR = "SMILE_SB3_OPTIONS"
"""Environment variable naming the options file :func:`options_wrapper` loads by default."""

_HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"
_USAGE = (
    "usage: python -m smile_sb3.zoo train --algo ALGO --env ENV [--options FILE] "
    "[rl-zoo3 train arguments]"
)
_OPTIONS_HELP = """
smile_sb3.zoo adds to rl-zoo3's train:
  --options FILE        SMILe options file (from `smile-sb3 develop`) added as macro-actions by
                        the env_wrapper smile_sb3.zoo.options_wrapper of our hyperparameter
                        files; also adds smile_sb3.callbacks.OptionStatsCallback (options/*
                        TensorBoard scalars) and, unless --eval-freq is given, --eval-freq -1
                        (rl-zoo3's evaluation does not mask options)
  --seed SEED           defaults to 0 here (rl-zoo3 alone draws a random seed)
  --conf-file FILE      defaults to smile_sb3/hyperparams/ALGO.yml where it exists
                        (smdp_dqn, smdp_ppo, dqn, ppo, ppo_mask)
"""
_OPTION_STATS = "smile_sb3.callbacks.OptionStatsCallback"


def options_wrapper(
    env: gym.Env[Any, Any],
    options: str | None = None,
    gamma: float = 0.95,
    max_option_steps: int | None = 1000,
) -> gym.Env[Any, Any]:
    """``OptionsWrapper(env, OptionSet.load(options))``: the ``env_wrapper`` of our YAML files.

    Args:
        env: the env (rl-zoo3 passes it with its ``Monitor``).
        options: an options file; ``None`` reads ``$SMILE_SB3_OPTIONS``; neither: primitives.
        gamma: discount of the options' reward sums; must equal the algorithm's ``gamma``.
        max_option_steps: cap on one option execution.

    Returns:
        The wrapped env.

    Example:
        >>> env = options_wrapper(gym.make("FrozenLake-v1"))
        >>> env.action_space
        Discrete(4)
    """
    from smile_sb3.options import OptionSet
    from smile_sb3.wrappers.options_wrapper import OptionsWrapper

    path = options if options is not None else os.environ.get(OPTIONS_ENV_VAR) or None
    opts = OptionSet.load(path, env) if path else None
    return OptionsWrapper(env, opts, gamma=gamma, max_option_steps=max_option_steps)


def register_algos() -> dict[str, Any]:
    """Add ``smdp_dqn``, ``smdp_ppo`` and ``ppo_mask`` to rl-zoo3's ``ALGOS``; return it.

    Returns:
        rl-zoo3's ``rl_zoo3.utils.ALGOS`` (name -> algorithm class), updated in place.

    Raises:
        ImportError: rl-zoo3 is not installed (``pip install "smile-sb3[zoo]"``).

    Example:
        >>> algos = register_algos()
        >>> algos["smdp_dqn"].__name__, algos["smdp_ppo"].__name__, algos["ppo_mask"].__name__
        ('SMDPDQN', 'SMDPPPO', 'MaskablePPO')
    """
    try:
        from rl_zoo3 import hyperparams_opt
        from rl_zoo3.utils import ALGOS
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise ImportError(
            'smile_sb3.zoo needs rl-zoo3: pip install "smile-sb3[zoo]" (or rl-zoo3>=2.9.2)'
        ) from exc
    from sb3_contrib import MaskablePPO

    import smile_sb3  # noqa: F401  (registers the envs)
    from smile_sb3.smdp_dqn import SMDPDQN
    from smile_sb3.smdp_ppo import SMDPPPO

    ALGOS["smdp_dqn"] = SMDPDQN
    ALGOS["smdp_ppo"] = SMDPPPO
    ALGOS.setdefault("ppo_mask", MaskablePPO)
    tables: tuple[dict[str, Any], ...] = (
        hyperparams_opt.HYPERPARAMS_SAMPLER,
        hyperparams_opt.HYPERPARAMS_CONVERTER,
    )
    for table in tables:
        for ours, theirs in (("smdp_dqn", "dqn"), ("smdp_ppo", "ppo")):
            if theirs in table:
                table.setdefault(ours, table[theirs])
    return ALGOS


def hyperparams_path(algo: str) -> Path | None:
    """``smile_sb3/hyperparams/<algo>.yml`` if this package ships one, else ``None``.

    Args:
        algo: an rl-zoo3 algorithm name (``--algo``), e.g. ``"smdp_dqn"``.

    Returns:
        The path of the YAML file, or ``None``.

    Example:
        >>> hyperparams_path("smdp_dqn").name
        'smdp_dqn.yml'
        >>> hyperparams_path("a2c") is None
        True
    """
    path = _HYPERPARAMS_DIR / f"{algo}.yml"
    return path if path.is_file() else None


def _pop_option(args: list[str], *names: str) -> str | None:
    """Remove ``NAME VALUE`` or ``NAME=VALUE`` from ``args``; return the value."""
    value = None
    i = 0
    while i < len(args):
        a = args[i]
        name, eq, rest = a.partition("=")
        if name in names:
            if eq:
                value = rest
                del args[i]
                continue
            if i + 1 >= len(args):
                raise SystemExit(f"smile_sb3.zoo: error: {a} needs a value")
            value = args[i + 1]
            del args[i : i + 2]
            continue
        i += 1
    return value


def _has(args: Sequence[str], *names: str) -> bool:
    return any(a.partition("=")[0] in names for a in args)


def _value(args: Sequence[str], *names: str) -> str | None:
    for i, a in enumerate(args):
        name, eq, rest = a.partition("=")
        if name in names:
            return rest if eq else (args[i + 1] if i + 1 < len(args) else None)
    return None


def zoo_arguments(argv: Sequence[str]) -> tuple[list[str], str | None] | str:
    """``rl_zoo3.train``'s arguments for ``python -m smile_sb3.zoo ARGV``, and the options file.

    Args:
        argv: ``["train", ...]`` as given to :func:`main`.

    Returns:
        ``(arguments, options)``, or an error message.

    Example:
        >>> args, options = zoo_arguments(["train", "--algo", "dqn", "--env", "CartPole-v1"])
        >>> args[args.index("--seed") + 1], options
        ('0', None)
    """
    args = list(argv[1:])
    options = _pop_option(args, "--options")
    if options is not None and not Path(options).exists() and not Path(options + ".zip").exists():
        return f"options file not found: {options}"
    algo = _value(args, "--algo") or "ppo"
    if not _has(args, "--conf-file", "-conf"):
        conf = hyperparams_path(algo)
        if conf is not None:
            args += ["--conf-file", str(conf)]
    if not _has(args, "--seed"):
        args += ["--seed", "0"]
    if options is not None:
        if not _has(args, "--eval-freq"):
            args += ["--eval-freq", "-1"]
        callback = f"callback:{_OPTION_STATS!r}"
        if not _has(args, "--hyperparams", "-params"):
            args += ["--hyperparams", callback]
        elif not any(a.startswith("callback:") for a in args):
            at = next(i for i, a in enumerate(args) if a in ("--hyperparams", "-params"))
            args.insert(at + 1, callback)
    return args, options


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rl_zoo3.train`` with this package's algorithms, envs and hyperparameters.

    Args:
        argv: ``["train", ...rl-zoo3 train arguments..., "--options", FILE]``; default
            ``sys.argv[1:]``.

    Returns:
        The exit status (0 on success, 2 on a usage error).

    Example:
        >>> import contextlib, io, tempfile
        >>> log_folder = tempfile.mkdtemp()
        >>> with contextlib.redirect_stdout(io.StringIO()):  # rl-zoo3 prints its config
        ...     status = main(["train", "--algo", "smdp_dqn", "--env", "smile_sb3/FourRoom-v0",
        ...                    "-n", "100", "--seed", "0", "--device", "cpu", "-f", log_folder])
        >>> status, sorted(p.name for p in Path(log_folder).glob("smdp_dqn/*/*.zip"))
        (0, ['smile_sb3-FourRoom-v0.zip'])
        >>> main(["enjoy"])  # only "train" is a sub-command (the usage goes to stderr)
        2
        >>> main(["--help"])  # doctest: +ELLIPSIS
        usage: python -m smile_sb3.zoo train --algo ALGO --env ENV [--options FILE] ...
        0
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in ("-h", "--help"):
        print(_USAGE)
        print(
            "\nrl-zoo3's trainer with SMDPDQN (smdp_dqn), SMDPPPO (smdp_ppo) and MaskablePPO "
            "(ppo_mask) registered, "
            "this package's envs and hyperparameter files; see `python -m smile_sb3.zoo train "
            "--help` for every argument."
        )
        print(_OPTIONS_HELP, end="")
        return 0
    if not args or args[0] != "train":
        print(_USAGE, file=sys.stderr)
        print("smile_sb3.zoo: error: the only sub-command is 'train'", file=sys.stderr)
        return 2
    register_algos()
    from rl_zoo3.train import train as zoo_train

    if _has(args, "-h", "--help"):
        sys.argv, old_argv = ["python -m smile_sb3.zoo train", "--help"], sys.argv
        try:
            zoo_train()
        except SystemExit:
            pass
        finally:
            sys.argv = old_argv
        print(_OPTIONS_HELP, end="")
        return 0
    prepared = zoo_arguments(args)
    if isinstance(prepared, str):
        print(f"smile_sb3.zoo: error: {prepared}", file=sys.stderr)
        return 2
    args, options = prepared
    old_argv = sys.argv
    old_env = os.environ.get(OPTIONS_ENV_VAR)
    try:
        if options is not None:
            os.environ[OPTIONS_ENV_VAR] = options
        sys.argv = ["python -m smile_sb3.zoo train", *args]
        zoo_train()
    finally:
        sys.argv = old_argv
        if options is not None:
            if old_env is None:
                os.environ.pop(OPTIONS_ENV_VAR, None)
            else:
                os.environ[OPTIONS_ENV_VAR] = old_env
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
