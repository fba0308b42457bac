"""``smile-sb3 train``: train an agent on an env, with or without SMILe options.

Algorithms (``--algo``):

- ``smdp-dqn``: :class:`~smile_sb3.smdp_dqn.SMDPDQN` (``gamma**k`` bootstraps, option masks);
- ``dqn``: SB3's :class:`~stable_baselines3.DQN`, primitives only. With ``--options`` it is
  refused with a one-line error: DQN neither masks options outside their initiation sets
  (which :class:`~smile_sb3.OptionsWrapper` rejects) nor discounts by ``gamma**k``; use
  ``smdp-dqn``, which is DQN with both;
- ``ppo``: SB3's :class:`~stable_baselines3.PPO`; with options,
  :class:`~smile_sb3.smdp_ppo.SMDPPPO` (sb3-contrib's MaskablePPO with masks from
  ``action_masks()`` and SMDP advantages: ``gamma**k`` bootstraps per decision);
- ``maskable-ppo``: sb3-contrib's :class:`~sb3_contrib.MaskablePPO`, with or without options
  (needs an env with ``action_masks()``; without options the options wrapper gives all-True
  masks). Its advantage estimate discounts by ``gamma`` per decision, not ``gamma**k``: an
  approximation with options, kept for comparison (what ``ppo`` with options was before
  SMDPPPO);
- ``q``: :class:`~smile_sb3.OptionQLearning` (tabular SMDP Q-learning, SMILe Eq. 3).

The option-learning flags (``--interrupt``, ``--intra-option``, ``--tie-break``) set the
constructor arguments ``interrupt``, ``intra_option`` and ``tie_break`` of the learners that
have them (see :data:`LEARNER_FLAGS`); a flag an algorithm does not have is an error.
SMDPDQN's ``--interrupt-margin``, ``--interrupt-start``, ``--intra-option-values`` and
``--exploration-option-prob`` set ``interrupt_margin``, ``interrupt_start``,
``intra_option_values`` and ``exploration_option_prob`` (``--algo smdp-dqn`` only).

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
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from smile_sb3.tabular import TIE_BREAKS

__all__ = [
    "ALGOS",
    "DEFAULT_HYPERPARAMS",
    "LEARNER_FLAGS",
    "TrainResult",
    "add_cli",
    "make_train_env",
    "train",
]

ALGOS = ("smdp-dqn", "dqn", "ppo", "maskable-ppo", "q")
"""The values of ``--algo``."""

LEARNER_FLAGS: dict[str, tuple[str, ...]] = {
    "q": ("interrupt", "intra_option", "tie_break"),
    "smdp-dqn": (
        "interrupt",
        "intra_option",
        "interrupt_margin",
        "interrupt_start",
        "intra_option_values",
        "exploration_option_prob",
    ),
    "dqn": (),
    "ppo": (),
    "maskable-ppo": (),
}
"""The option-learning arguments each algorithm has (``OptionQLearning`` and ``SMDPDQN``)."""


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
_PPO_DEFAULTS: dict[str, Any] = {
    "learning_rate": 3e-4,
    "n_steps": 512,
    "batch_size": 64,
    "n_epochs": 10,
    "ent_coef": 0.01,
    "policy_kwargs": {"net_arch": [64, 64]},
}
DEFAULT_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "smdp-dqn": dict(_DQN_DEFAULTS),
    "dqn": dict(_DQN_DEFAULTS),
    "ppo": dict(_PPO_DEFAULTS),
    "maskable-ppo": dict(_PPO_DEFAULTS),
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
    one_hot: bool = False
    """Whether the observations were one-hot encoded
    (:class:`~smile_sb3.wrappers.OneHotObservation`: SB3's ``MlpPolicy`` takes no ``Tuple`` /
    ``Dict`` observations)."""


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

    Without options, an env whose observations SMILe cannot index (e.g. ``CartPole-v1``'s
    continuous ``Box``) is returned as ``Monitor(gym.make(env_id))``: any env SB3 supports
    trains without options. With options the observations must be ones SMILe indexes
    (``Discrete``, ``MultiDiscrete``, ``Tuple`` / ``Dict`` of ``Discrete``, integer ``Box``).

    Args:
        env_id: a Gymnasium id (this package's envs are registered).
        options_path: an options file (``smile-sb3 develop`` writes one), or ``None``.
        gamma: the discount of the options' reward sums (and of the learner).
        env_kwargs: keyword arguments of ``gym.make`` (e.g. ``{"goal": 103}`` for Four-Room).

    Returns:
        ``(env, options)``; ``options`` is ``None`` without ``options_path``.

    Raises:
        CLIError: the env cannot be made, has no ``Discrete`` action space, or has options
            but observations SMILe cannot index. FileNotFoundError / OptionsFileError: bad
            options.

    Example:
        >>> env, options = make_train_env("FrozenLake-v1", gamma=0.9)
        >>> env.action_space, options, env.gamma
        (Discrete(4), None, 0.9)
        >>> obs, info = env.reset(seed=0)
        >>> env.step(2)[4]["option_steps"]  # a primitive step
        1
        >>> make_train_env("CartPole-v1")[0].observation_space.shape  # Monitor(CartPole)
        (4,)
    """
    from stable_baselines3.common.monitor import Monitor

    from smile_sb3._cli_common import make_env
    from smile_sb3.options import OptionSet
    from smile_sb3.spaces import StateIndexer
    from smile_sb3.wrappers.options_wrapper import OptionsWrapper

    base = Monitor(make_env(env_id, **(env_kwargs or {})))
    if not isinstance(base.action_space, gym.spaces.Discrete):
        raise _cli_error(
            f"env {env_id!r} has the action space {base.action_space}; smile-sb3 train needs a "
            "Discrete one"
        )
    try:
        StateIndexer(base.observation_space)
    except TypeError:
        if options_path is not None:
            raise _cli_error(
                f"--options needs observations SMILe can index (Discrete, MultiDiscrete, Tuple "
                f"or Dict of Discrete, integer Box); {env_id!r} has {base.observation_space}: "
                "train without --options, or discretise the observations first (a "
                "gymnasium.ObservationWrapper)"
            ) from None
        return base, None
    options = OptionSet.load(options_path, base) if options_path is not None else None
    return OptionsWrapper(base, options, gamma=gamma), options


def _warn_if_reward_free(env: Any, env_id: str) -> None:
    """Warn when the env cannot pay any reward (a Four-Room world without a goal).

    Example:
        >>> import warnings
        >>> with warnings.catch_warnings(record=True) as caught:
        ...     warnings.simplefilter("always")
        ...     _warn_if_reward_free(gym.make("smile_sb3/FourRoom-v0"), "FourRoom")
        ...     _warn_if_reward_free(gym.make("smile_sb3/FourRoom-v0", goal=103), "FourRoom")
        >>> [str(w.message)[:22] for w in caught]
        ['FourRoom has no goal: ']
    """
    import warnings

    from smile_sb3.envs.four_room import FourRoomEnv

    inner = env.unwrapped
    if isinstance(inner, FourRoomEnv) and inner.goal_state is None:
        warnings.warn(
            f"{env_id} has no goal: every reward is 0, so there is nothing to learn; give it "
            "one, e.g. --env-kwargs goal=103 (the bottom-right corner; a state id or row,col) "
            "or gym.make(..., goal=103)",
            UserWarning,
            stacklevel=2,
        )


def _sb3_observations(env: Any) -> Any:
    """``OneHotObservation(env)`` where SB3's ``MlpPolicy`` takes no such observation."""
    from smile_sb3.wrappers.one_hot import OneHotObservation

    if isinstance(env.observation_space, (gym.spaces.Tuple, gym.spaces.Dict)):
        return OneHotObservation(env)
    return env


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
    (cls,) = _algo_classes(algo, has_options)
    _check_hyperparams(algo, kwargs, [cls])  # e.g. gae_lambda_per, SMDPPPO's only
    if algo == "maskable-ppo" and not _has_masks(env):
        raise _cli_error(
            "--algo maskable-ppo needs action masks, which the options wrapper gives only to "
            f"observations SMILe can index; this env has {env.observation_space}: use --algo ppo"
        )
    return cls(policy, env, **common, **kwargs)


def _has_masks(env: Any) -> bool:
    try:
        env.get_wrapper_attr("action_masks")
    except AttributeError:
        return False
    return True


def _learner_flags(algo: str, flags: dict[str, Any], hyperparams: dict[str, Any]) -> None:
    """Put the flags that were given (not None) into ``hyperparams``, checking ``algo`` has
    them."""
    given = {key: value for key, value in flags.items() if value is not None}
    unsupported = sorted(set(given) - set(LEARNER_FLAGS[algo]))
    if unsupported:
        names = ", ".join("--" + key.replace("_", "-") for key in unsupported)
        has = sorted(a for a, keys in LEARNER_FLAGS.items() if set(unsupported) <= set(keys))
        raise _cli_error(
            f"--algo {algo} has no {names} (it does not learn over options that way); "
            f"use --algo {' or '.join(has)}"
        )
    tie_break = given.get("tie_break")
    if tie_break is not None and tie_break not in TIE_BREAKS:
        raise ValueError(f"tie_break must be one of {', '.join(TIE_BREAKS)}, got {tie_break!r}")
    for key, value in given.items():
        if key in hyperparams and hyperparams[key] != value:
            raise ValueError(
                f"{key} is set twice, to {hyperparams[key]!r} in the hyperparameters and to "
                f"{value!r} by its flag; set it once"
            )
        hyperparams[key] = value


def _algo_classes(algo: str, has_options: bool | None = None) -> list[type]:
    """The classes ``algo`` may build (``ppo``: PPO, or SMDPPPO with options; ``has_options``
    ``None``: both)."""
    if algo == "q":
        from smile_sb3.tabular import OptionQLearning

        return [OptionQLearning]
    if algo == "smdp-dqn":
        from smile_sb3.smdp_dqn import SMDPDQN

        return [SMDPDQN]
    if algo == "dqn":
        from stable_baselines3 import DQN

        return [DQN]
    if algo == "maskable-ppo":
        from sb3_contrib import MaskablePPO

        return [MaskablePPO]
    from stable_baselines3 import PPO

    from smile_sb3.smdp_ppo import SMDPPPO

    if has_options is None:
        return [PPO, SMDPPPO]
    return [SMDPPPO] if has_options else [PPO]


def _init_params(cls: type) -> Any:
    import inspect

    return inspect.signature(cls.__init__).parameters  # type: ignore[misc]


def _check_hyperparams(
    algo: str, hyperparams: dict[str, Any], classes: list[type] | None = None
) -> None:
    """A ``ValueError`` naming the key for an unknown hyperparameter or a non-number.

    A key is unknown when none of ``classes`` (default: every class ``algo`` may build, see
    :func:`_algo_classes`) takes it.

    Example:
        >>> _check_hyperparams("dqn", {"learning_rate": "abc"})  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: hyperparameter learning_rate='abc' of dqn must be a number (e.g. ...)
    """
    every = _algo_classes(algo)
    signatures = {cls: _init_params(cls) for cls in (classes if classes is not None else every)}

    def takes(params: Any, key: str) -> bool:
        return key in params or any(p.kind is p.VAR_KEYWORD for p in params.values())

    for key, value in hyperparams.items():
        if key == "policy":
            continue
        takers = [params for params in signatures.values() if takes(params, key)]
        if not takers:
            cls, params = next(iter(signatures.items()))
            known = sorted(k for k in params if k not in ("self", "env") and k[0] != "_")
            others = [
                c.__name__ for c in every if c not in signatures and takes(_init_params(c), key)
            ]
            hint = (
                f" ({key} is {others[0]}'s, which --algo {algo} builds with --options)"
                if others
                else ""
            )
            raise ValueError(
                f"unknown hyperparameter {key!r} of {algo} ({cls.__name__}){hint}; known: "
                f"{', '.join(known)}"
            )
        for params in takers:
            default = DEFAULT_HYPERPARAMS[algo].get(key, getattr(params.get(key), "default", None))
            numeric = isinstance(default, (int, float)) and not isinstance(default, bool)
            if numeric and not (isinstance(value, (int, float)) and not isinstance(value, bool)):
                raise ValueError(
                    f"hyperparameter {key}={value!r} of {algo} must be a number (e.g. "
                    f"{key}={default!r})"
                )


def _evaluate(model: Any, env: Any, episodes: int, seed: int | None, masked: bool) -> list[float]:
    """Greedy episodes (masked with options); the innermost Monitor gives the returns."""
    returns: list[float] = []
    if getattr(model, "interrupt_active", False) and hasattr(model, "interrupt_hook"):
        env.set_interrupt(model.interrupt_hook())  # SMDPDQN: its network interrupts here too
    obs, _ = env.reset(seed=None if seed is None else seed + 1_000_003)
    masks = env.get_wrapper_attr("action_masks") if masked else None
    while len(returns) < episodes:
        if masks is not None:
            action, _ = model.predict(obs, deterministic=True, action_masks=masks())
        else:
            action, _ = model.predict(obs, deterministic=True)
        obs, _, term, trunc, _ = env.step(int(action))
        if term or trunc:
            returns.append(float(env.get_wrapper_attr("get_episode_rewards")()[-1]))
            obs, _ = env.reset()
    return returns


def _run_name(algo: str, env_id: str, seed: int | None, has_options: bool) -> str:
    from smile_sb3._cli_common import _safe_name

    env = _safe_name(env_id)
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
    interrupt: bool | None = None,
    intra_option: bool | None = None,
    tie_break: str | None = None,
    interrupt_margin: float | None = None,
    interrupt_start: int | str | None = None,
    intra_option_values: bool | None = None,
    exploration_option_prob: float | None = None,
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
        interrupt: ``interrupt`` of ``q`` and ``smdp-dqn`` (``None``: the learner's default).
        intra_option: ``intra_option`` of ``q`` and ``smdp-dqn`` (``None``: the default).
        tie_break: ``tie_break`` of ``q``, one of :data:`TIE_BREAKS` (``None``: the default).
        interrupt_margin: ``interrupt_margin`` of ``smdp-dqn`` (``None``: the default).
        interrupt_start: ``interrupt_start`` of ``smdp-dqn`` (``None``: the default).
        intra_option_values: ``intra_option_values`` of ``smdp-dqn`` (``None``: the default).
        exploration_option_prob: ``exploration_option_prob`` of ``smdp-dqn`` (``None``: the
            default, uniform over the available actions).

    Returns:
        A :class:`TrainResult`.

    Raises:
        ValueError: unknown ``algo`` or bad numbers, or a flag also set in ``hyperparams`` to
            another value. CLIError: ``dqn`` with options, a bad env id, or a flag ``algo``
            does not have (see :data:`LEARNER_FLAGS`).
        KeyboardInterrupt: interrupted (Ctrl-C) while learning; with ``save``, the model so far
            is saved first as ``<save>_interrupted.zip``, and the message says so.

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
    hyperparams = dict(hyperparams or {})
    flags = {
        "interrupt": interrupt,
        "intra_option": intra_option,
        "tie_break": tie_break,
        "interrupt_margin": interrupt_margin,
        "interrupt_start": interrupt_start,
        "intra_option_values": intra_option_values,
        "exploration_option_prob": exploration_option_prob,
    }
    _learner_flags(algo, flags, hyperparams)
    _check_hyperparams(algo, hyperparams)
    env, opts = make_train_env(env_id, options, gamma, env_kwargs)
    has_options = opts is not None and len(opts) > 0
    if algo == "q" and not hasattr(env, "options"):
        raise _cli_error(
            f"--algo q (tabular) needs observations SMILe can index (Discrete, MultiDiscrete, "
            f"Tuple or Dict of Discrete, integer Box); {env_id!r} has {env.observation_space}: "
            "use an SB3 algorithm (smdp-dqn, dqn, ppo)"
        )
    wrapped = env if algo == "q" else _sb3_observations(env)
    one_hot = wrapped is not env
    env = wrapped
    model = _build_model(
        algo, env, has_options, gamma, seed, tensorboard, hyperparams, device, verbose
    )
    _warn_if_reward_free(env, env_id)
    stats = OptionStatsCallback()
    try:
        model.learn(
            int(timesteps),
            callback=stats,
            tb_log_name=_run_name(algo, env_id, seed, has_options),
            progress_bar=progress_bar,
        )
    except KeyboardInterrupt:
        if save is None:
            raise KeyboardInterrupt(
                f"interrupted after {stats.decisions} decisions; nothing saved (pass --save PATH "
                "to keep the model of an interrupted run)"
            ) from None
        stem = save[:-4] if save.endswith(".zip") else save
        path = model.save(stem + "_interrupted")
        where = str(path) if path is not None else stem + "_interrupted.zip"
        raise KeyboardInterrupt(
            f"interrupted after {stats.decisions} of {int(timesteps)} decisions; the model so "
            f"far is saved to {where} ({_zip_name(save)} is not written)"
        ) from None
    recent = stats.episode_returns[-100:]
    result = TrainResult(
        model=model,
        algo=algo,
        decisions=stats.decisions,
        primitive_steps=stats.primitive_steps,
        episodes=len(stats.episode_returns),
        mean_return=float(np.mean(recent)) if recent else float("nan"),
        one_hot=one_hot,
    )
    if eval_episodes:
        eval_env, _ = make_train_env(env_id, options, gamma, env_kwargs)
        if one_hot:
            eval_env = _sb3_observations(eval_env)
        result.eval_returns = _evaluate(model, eval_env, int(eval_episodes), seed, has_options)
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
        "bootstraps): use smdp-dqn. PPO with options is SMDPPPO (MaskablePPO with gamma**k "
        "advantages); --algo maskable-ppo is sb3-contrib's MaskablePPO as it is (gamma per "
        "decision), for comparison.",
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
    p.add_argument(
        "--interrupt",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="interrupt a running option where another available action is worth more "
        "(--algo q, smdp-dqn; default: the learner's)",
    )
    p.add_argument(
        "--intra-option",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also learn from the primitive steps inside options (--algo q, smdp-dqn; "
        "default: the learner's)",
    )
    p.add_argument(
        "--tie-break",
        choices=TIE_BREAKS,
        default=None,
        help="greedy ties: uniform (random), primitives first, or the lowest action id "
        "(--algo q; default: the learner's)",
    )
    p.add_argument(
        "--interrupt-margin",
        type=float,
        default=None,
        metavar="ETA",
        help="deliberation cost: interrupt only where max_a Q(s, a) - Q(s, o) > ETA "
        "(--algo smdp-dqn; default: the learner's)",
    )
    p.add_argument(
        "--interrupt-start",
        type=_interrupt_start,
        default=None,
        metavar="WHEN",
        help="when interruption starts: learning_starts, target_update or a decision count "
        "(--algo smdp-dqn; default: the learner's)",
    )
    p.add_argument(
        "--intra-option-values",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="learn option values from the primitive steps of consistent options "
        "(--algo smdp-dqn; needs intra-option; default: the learner's)",
    )
    p.add_argument(
        "--exploration-option-prob",
        type=float,
        default=None,
        metavar="P",
        help="probability that an exploratory action is an option where options and "
        "primitives are available (--algo smdp-dqn; default: uniform over the actions)",
    )
    p.add_argument("--device", default="auto", help="torch device (default auto)")
    p.add_argument("--verbose", type=_nonneg_int, default=0, help="SB3 verbosity (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_train)


def _interrupt_start(text: str) -> int | str:
    """``--interrupt-start``: a decision count or a name (checked by SMDPDQN)."""
    return int(text) if text.strip().lstrip("-").isdigit() else text


def _run_train(args: argparse.Namespace) -> int:
    from pathlib import Path

    from smile_sb3._cli_common import check_writable_dir
    from smile_sb3._validation import check_gamma

    check_gamma(args.gamma)
    if args.save is not None:
        check_writable_dir(Path(args.save).parent, "--save's folder")
    if args.tensorboard is not None:
        check_writable_dir(args.tensorboard, "--tensorboard")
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
        interrupt=args.interrupt,
        intra_option=args.intra_option,
        tie_break=args.tie_break,
        interrupt_margin=args.interrupt_margin,
        interrupt_start=args.interrupt_start,
        intra_option_values=args.intra_option_values,
        exploration_option_prob=args.exploration_option_prob,
    )
    print(
        f"{args.algo} on {args.env}: {result.decisions} decisions, {result.primitive_steps} "
        f"primitive steps, {result.episodes} episodes, mean extrinsic return "
        f"{result.mean_return:.3f} (last {min(result.episodes, 100)} episodes)"
    )
    if result.one_hot:
        print(
            f"(observations of {args.env} one-hot encoded by smile_sb3.wrappers.OneHotObservation:"
            " SB3's MlpPolicy takes no Tuple or Dict observations)"
        )
    if result.eval_returns:
        print(
            f"evaluation: mean return {np.mean(result.eval_returns):.3f} over "
            f"{len(result.eval_returns)} greedy episodes"
        )
    if result.saved is not None:
        print(f"wrote {result.saved}")
    return 0
