"""``smile-sb3 train``: train an agent on an env, with or without SMILe options.

Algorithms (``--algo``):

- ``smdp-dqn``: :class:`~smile_sb3.smdp_dqn.SMDPDQN` (``gamma**k`` bootstraps, option masks);
- ``dqn``: SB3's :class:`~stable_baselines3.DQN`, primitives only. With ``--options`` it is
  refused with a one-line error: DQN neither masks options outside their initiation sets
  (which :class:`~smile_sb3.OptionsWrapper` rejects) nor discounts by ``gamma**k``; use
  ``smdp-dqn``, which is DQN with both;
- ``ppo``: SB3's :class:`~stable_baselines3.PPO`; with options, sb3-contrib's
  :class:`~sb3_contrib.MaskablePPO` (masks from ``action_masks()``). PPO's advantage estimate
  discounts by ``gamma`` per decision, not ``gamma**k``: an approximation with options;
- ``q``: :class:`~smile_sb3.OptionQLearning` (tabular SMDP Q-learning, SMILe Eq. 3).

The env is ``OptionsWrapper(Monitor(gym.make(ENV)), options, gamma)`` (primitives only without
``--options``), so ``Discrete`` / ``MultiDiscrete`` observations reach the networks one-hot
(SB3's ``preprocess_obs``). ``--timesteps`` counts decisions, as SB3 does; the primitive steps
are printed and logged (``options/primitive_steps``) by
:class:`~smile_sb3.callbacks.OptionStatsCallback`.

Example::

    smile-sb3 develop --env smile_sb3/FourRoom-v0 --skills 4 --out runs/fr
    smile-sb3 train --algo smdp-dqn --env smile_sb3/FourRoom-v0 --options runs/fr/options.zip \\
        --timesteps 50000 --tensorboard runs/tb --save runs/fr/smdp_dqn
"""

from __future__ import annotations

import argparse
import ast
import re
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["ALGOS", "DEFAULT_HYPERPARAMS", "TrainResult", "add_cli", "make_train_env", "train"]

ALGOS = ("smdp-dqn", "dqn", "ppo", "q")
"""The values of ``--algo``."""

_DQN_DEFAULTS: dict[str, Any] = {
    "learning_rate": 1e-3,
    "buffer_size": 50_000,
    "learning_starts": 1_000,
    "batch_size": 64,
    "train_freq": 4,
    "gradient_steps": 1,
    "target_update_interval": 500,
    "exploration_fraction": 0.2,
    "exploration_final_eps": 0.05,
    "policy_kwargs": {"net_arch": [64, 64]},
}
DEFAULT_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "smdp-dqn": dict(_DQN_DEFAULTS),
    "dqn": dict(_DQN_DEFAULTS),
    "ppo": {
        "learning_rate": 3e-4,
        "n_steps": 512,
        "batch_size": 64,
        "n_epochs": 10,
        "ent_coef": 0.01,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
    "q": {"learning_rate": 0.6, "exploration_rate": 0.2},
}
"""Defaults per algorithm (SB3's, scaled to small worlds, not tuned; the same values as the
``smile_sb3/FourRoom-v0`` entries of ``smile_sb3/hyperparams/*.yml``). ``gamma`` comes from
``--gamma``."""


@dataclass
class TrainResult:
    """What :func:`train` returns.

    Example:
        >>> result = train("q", "FrozenLake-v1", timesteps=200, seed=0)
        >>> result.algo, result.decisions, result.primitive_steps, result.saved
        ('q', 200, 200, None)
        >>> result.episodes == len(result.model.episode_returns), result.eval_returns
        (True, [])
    """

    model: Any
    """The trained model."""
    algo: str
    """The algorithm (a value of :data:`ALGOS`)."""
    decisions: int
    """Decisions taken while training."""
    primitive_steps: int
    """Primitive steps taken while training."""
    episodes: int
    """Training episodes finished."""
    mean_return: float
    """Mean extrinsic return of the last (up to 100) training episodes (``nan`` if none)."""
    eval_returns: list[float] = field(default_factory=list)
    """Undiscounted primitive returns of the evaluation episodes (if any)."""
    saved: str | None = None
    """Where the model was saved."""


def _cli_error(message: str) -> Exception:
    from smile_sb3._cli_common import CLIError

    return CLIError(message)


def make_train_env(
    env_id: str,
    options_path: str | None = None,
    gamma: float = 0.95,
    env_kwargs: dict[str, Any] | None = None,
) -> tuple[Any, Any]:
    """``OptionsWrapper(Monitor(gym.make(env_id)), options, gamma)`` and the options.

    Args:
        env_id: a Gymnasium id (this package's envs are registered).
        options_path: an options file (``smile-sb3 develop`` writes one), or ``None``.
        gamma: the discount of the options' reward sums (and of the learner).
        env_kwargs: keyword arguments of ``gym.make`` (e.g. ``{"goal": 103}`` for Four-Room).

    Returns:
        ``(env, options)``; ``options`` is ``None`` without ``options_path``.

    Raises:
        CLIError: the env cannot be made. FileNotFoundError / OptionsFileError: bad options.

    Example:
        >>> env, options = make_train_env("FrozenLake-v1", gamma=0.9)
        >>> env.action_space, options, env.gamma
        (Discrete(4), None, 0.9)
        >>> obs, info = env.reset(seed=0)
        >>> env.step(2)[4]["option_steps"]  # a primitive step
        1
    """
    from stable_baselines3.common.monitor import Monitor

    from smile_sb3._cli_common import make_env
    from smile_sb3.options import OptionSet
    from smile_sb3.wrappers.options_wrapper import OptionsWrapper

    base = Monitor(make_env(env_id, **(env_kwargs or {})))
    if not isinstance(base.action_space, gym.spaces.Discrete):
        raise _cli_error(
            f"env {env_id!r} has the action space {base.action_space}; smile-sb3 train needs a "
            "Discrete one"
        )
    options = OptionSet.load(options_path, base) if options_path is not None else None
    return OptionsWrapper(base, options, gamma=gamma), options


def _build_model(
    algo: str,
    env: Any,
    has_options: bool,
    gamma: float,
    seed: int | None,
    tensorboard: str | None,
    hyperparams: dict[str, Any],
    device: str,
    verbose: int,
) -> Any:
    kwargs = {**DEFAULT_HYPERPARAMS[algo], **hyperparams}
    if algo == "q":
        from smile_sb3.tabular import OptionQLearning

        return OptionQLearning(
            env, gamma=gamma, seed=seed, tensorboard_log=tensorboard, verbose=verbose, **kwargs
        )
    policy = kwargs.pop("policy", "MlpPolicy")
    common: dict[str, Any] = {
        "gamma": gamma,
        "seed": seed,
        "tensorboard_log": tensorboard,
        "device": device,
        "verbose": verbose,
    }
    if algo == "smdp-dqn":
        from smile_sb3.smdp_dqn import SMDPDQN

        return SMDPDQN(policy, env, **common, **kwargs)
    if algo == "dqn":
        if has_options:
            raise _cli_error(
                "--algo dqn cannot use --options: SB3's DQN neither masks options outside "
                "their initiation sets nor discounts by gamma**k; use --algo smdp-dqn"
            )
        from stable_baselines3 import DQN

        return DQN(policy, env, **common, **kwargs)
    if has_options:
        from sb3_contrib import MaskablePPO

        return MaskablePPO(policy, env, **common, **kwargs)
    from stable_baselines3 import PPO

    return PPO(policy, env, **common, **kwargs)


def _evaluate(model: Any, env: Any, episodes: int, seed: int | None) -> list[float]:
    """Greedy episodes (masked); the Monitor below the OptionsWrapper gives the returns."""
    returns: list[float] = []
    obs, _ = env.reset(seed=None if seed is None else seed + 1_000_003)
    masked = len(env.options) > 0
    while len(returns) < episodes:
        if masked:
            action, _ = model.predict(obs, deterministic=True, action_masks=env.action_masks())
        else:
            action, _ = model.predict(obs, deterministic=True)
        obs, _, term, trunc, _ = env.step(int(action))
        if term or trunc:
            returns.append(float(env.get_wrapper_attr("get_episode_rewards")()[-1]))
            obs, _ = env.reset()
    return returns


def _run_name(algo: str, env_id: str, seed: int | None, has_options: bool) -> str:
    env = re.sub(r"[^A-Za-z0-9_.-]+", "_", env_id)
    return f"{algo}{'_options' if has_options else ''}_{env}_s{seed}"


def train(
    algo: str,
    env_id: str,
    timesteps: int,
    *,
    options: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    seed: int | None = 0,
    gamma: float = 0.95,
    tensorboard: str | None = None,
    save: str | None = None,
    hyperparams: dict[str, Any] | None = None,
    eval_episodes: int = 0,
    progress_bar: bool = False,
    device: str = "auto",
    verbose: int = 0,
) -> TrainResult:
    """Train ``algo`` on ``env_id`` (optionally over options); what ``smile-sb3 train`` runs.

    Args:
        algo: one of :data:`ALGOS`.
        env_id: Gymnasium env id.
        timesteps: decisions to train for.
        options: an options file, or ``None`` for primitives only.
        env_kwargs: keyword arguments of ``gym.make``.
        seed: seed of the learner and the env.
        gamma: discount per primitive step (the options wrapper's and the learner's).
        tensorboard: TensorBoard folder, or ``None``.
        save: where to save the model (``x`` -> ``x.zip``), or ``None``.
        hyperparams: overrides of :data:`DEFAULT_HYPERPARAMS` (constructor arguments).
        eval_episodes: greedy evaluation episodes after training (0: none).
        progress_bar: show a progress bar.
        device: torch device of the networks.
        verbose: SB3 verbosity.

    Returns:
        A :class:`TrainResult`.

    Raises:
        ValueError: unknown ``algo`` or bad numbers. CLIError: ``dqn`` with options, or a bad
            env id.

    Example:
        >>> from smile_sb3.train import train
        >>> result = train("q", "FrozenLake-v1", timesteps=500, seed=0)
        >>> result.decisions
        500
    """
    from smile_sb3.callbacks.option_stats import OptionStatsCallback

    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    if isinstance(timesteps, bool) or int(timesteps) < 1:
        raise ValueError(f"timesteps must be a positive int, got {timesteps!r}")
    if int(eval_episodes) < 0:
        raise ValueError(f"eval_episodes must be >= 0, got {eval_episodes!r}")
    reserved = {"gamma", "seed", "env", "tensorboard_log", "device", "verbose"}
    clash = sorted(reserved & set(hyperparams or {}))
    if clash:
        raise ValueError(
            f"set {', '.join(clash)} with its own option (--gamma, --seed, --env, --tensorboard, "
            "--device, --verbose), not in the hyperparameters"
        )
    env, opts = make_train_env(env_id, options, gamma, env_kwargs)
    has_options = opts is not None and len(opts) > 0
    model = _build_model(
        algo, env, has_options, gamma, seed, tensorboard, dict(hyperparams or {}), device, verbose
    )
    stats = OptionStatsCallback()
    model.learn(
        int(timesteps),
        callback=stats,
        tb_log_name=_run_name(algo, env_id, seed, has_options),
        progress_bar=progress_bar,
    )
    recent = stats.episode_returns[-100:]
    result = TrainResult(
        model=model,
        algo=algo,
        decisions=stats.decisions,
        primitive_steps=stats.primitive_steps,
        episodes=len(stats.episode_returns),
        mean_return=float(np.mean(recent)) if recent else float("nan"),
    )
    if eval_episodes:
        eval_env, _ = make_train_env(env_id, options, gamma, env_kwargs)
        result.eval_returns = _evaluate(model, eval_env, int(eval_episodes), seed)
    if save is not None:
        path = model.save(save)
        result.saved = str(path) if path is not None else _zip_name(save)
    return result


def _zip_name(path: str) -> str:
    return path if path.endswith(".zip") else path + ".zip"


# --- CLI ------------------------------------------------------------------------------------
def _parse_hyperparam(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(
            f"expected KEY=VALUE (e.g. learning_rate=3e-4), got {text!r}"
        )
    try:
        parsed = ast.literal_eval(value)
    except (ValueError, SyntaxError):
        parsed = value
    return key, parsed


def add_cli(subparsers: Any) -> None:
    """Register the ``train`` sub-command (see :mod:`smile_sb3.cli`).

    Args:
        subparsers: the object ``argparse.ArgumentParser.add_subparsers()`` returns; the
            parsed namespace's ``func`` runs the command and returns its exit status.

    Example:
        >>> parser = argparse.ArgumentParser(prog="smile-sb3")
        >>> add_cli(parser.add_subparsers())
        >>> args = parser.parse_args(["train", "--algo", "q", "--env", "FrozenLake-v1",
        ...                           "--timesteps", "200", "--hyperparams",
        ...                           "learning_rate=0.5", "--no-progress"])
        >>> args.algo, args.timesteps, args.hyperparams
        ('q', 200, [('learning_rate', 0.5)])
        >>> args.func(args)  # doctest: +ELLIPSIS
        q on FrozenLake-v1: 200 decisions, 200 primitive steps, ... episodes, mean extrinsic ...
        0
    """
    from smile_sb3._cli_common import DEFAULT_ENV, _nonneg_int, _positive_int

    p = subparsers.add_parser(
        "train",
        help="train SMDP-DQN, DQN, PPO or tabular Q-learning, with or without options",
        description="Train an agent on a Gymnasium env, optionally over SMILe options "
        "(from `smile-sb3 develop`). --algo dqn refuses options (no masks, no gamma**k "
        "bootstraps): use smdp-dqn. PPO with options is sb3-contrib's MaskablePPO.",
    )
    p.add_argument("--algo", required=True, choices=ALGOS, help="the learner")
    p.add_argument("--env", default=DEFAULT_ENV, help=f"Gymnasium env id (default {DEFAULT_ENV})")
    p.add_argument("--options", default=None, metavar="FILE", help="options file (optional)")
    p.add_argument(
        "--env-kwargs",
        type=_parse_hyperparam,
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="gym.make arguments, e.g. goal=103 (Four-Room's bottom-right corner)",
    )
    p.add_argument(
        "--timesteps", type=_positive_int, required=True, metavar="N", help="decisions to train"
    )
    p.add_argument("--seed", type=_nonneg_int, default=0, help="seed (default 0)")
    p.add_argument("--gamma", type=float, default=0.95, help="discount (default 0.95, SMILe's)")
    p.add_argument("--tensorboard", default=None, metavar="DIR", help="TensorBoard folder")
    p.add_argument("--save", default=None, metavar="PATH", help="save the model there (.zip)")
    p.add_argument(
        "--eval-episodes",
        type=_nonneg_int,
        default=0,
        metavar="N",
        help="greedy evaluation episodes after training (default 0)",
    )
    p.add_argument(
        "--hyperparams",
        type=_parse_hyperparam,
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="constructor overrides, e.g. learning_rate=3e-4 'policy_kwargs={\"net_arch\": [32]}'",
    )
    p.add_argument("--device", default="auto", help="torch device (default auto)")
    p.add_argument("--verbose", type=_nonneg_int, default=0, help="SB3 verbosity (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_train)


def _run_train(args: argparse.Namespace) -> int:
    from smile_sb3._validation import check_gamma

    check_gamma(args.gamma)
    result = train(
        args.algo,
        args.env,
        args.timesteps,
        options=args.options,
        env_kwargs=dict(args.env_kwargs),
        seed=args.seed,
        gamma=args.gamma,
        tensorboard=args.tensorboard,
        save=args.save,
        hyperparams=dict(args.hyperparams),
        eval_episodes=args.eval_episodes,
        progress_bar=not args.no_progress,
        device=args.device,
        verbose=args.verbose,
    )
    print(
        f"{args.algo} on {args.env}: {result.decisions} decisions, {result.primitive_steps} "
        f"primitive steps, {result.episodes} episodes, mean extrinsic return "
        f"{result.mean_return:.3f} (last {min(result.episodes, 100)} episodes)"
    )
    if result.eval_returns:
        print(
            f"evaluation: mean return {np.mean(result.eval_returns):.3f} over "
            f"{len(result.eval_returns)} greedy episodes"
        )
    if result.saved is not None:
        print(f"wrote {result.saved}")
    return 0
