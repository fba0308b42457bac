"""SMDP PPO: sb3-contrib's MaskablePPO over primitives and options, with ``gamma**k`` GAE."""

from __future__ import annotations

from typing import Any, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecEnvWrapper

from smile_sb3.smdp_dqn.buffers import option_steps_of
from smile_sb3.smdp_ppo.buffers import (
    SMDPDictRolloutBuffer,
    SMDPRolloutBuffer,
    _SMDPRolloutMixin,
    check_gae_lambda_per,
)

__all__ = ["SMDPPPO"]

SelfSMDPPPO = TypeVar("SelfSMDPPPO", bound="SMDPPPO")


def _describe_env(env: VecEnv) -> str:
    """A short description of a VecEnv for error messages (its first env, where reachable)."""
    inner: Any = env
    while isinstance(inner, VecEnvWrapper):
        inner = inner.venv
    if isinstance(inner, DummyVecEnv):
        return f"{type(env).__name__} of {inner.envs[0]!r}"
    return f"{type(env).__name__} of {env.num_envs} envs"


class SMDPPPO(MaskablePPO):
    """PPO over options: sb3-contrib's MaskablePPO with SMDP (``gamma**k``) advantages.

    One decision of an :class:`~smile_sb3.OptionsWrapper` env may be an option lasting
    ``k = info["option_steps"]`` primitive steps; its reward is already the option's discounted
    sum ``R_t = sum_{i<k} gamma^i r_i`` (the wrapper sums it). The rollout buffer
    (:class:`~smile_sb3.smdp_ppo.SMDPRolloutBuffer`) keeps ``k`` per decision and computes the
    SMDP TD error and the generalised advantage (Schulman et al. 2016; Sutton, Precup and
    Singh 1999)::

        delta_t = R_t + gamma**k_t * (1 - done_t) * V(s_{t+1}) - V(s_t)
        A_t     = delta_t + gamma**k_t * lambda * (1 - done_t) * A_{t+1}
        returns = A + V

    Lambda weighs decisions (``gae_lambda_per="decision"``, the default), not primitive steps.
    This is the primitive-step TD(lambda) with ``lambda = 1`` inside options and ``lambda`` at
    the decision points: the states inside an option have no value estimate in the rollout (the
    policy does not act there), so nothing can be bootstrapped from them, and the lambda-return
    is the mixture of n-decision returns ``(1 - lambda) sum_n lambda**(n-1) G_t^(n)``, the
    SMDP's own TD(lambda). ``gae_lambda`` then means what it means for PPO on primitives (how
    far, in decisions, credit travels before the value function is trusted) whatever the
    options' lengths, and with every ``k = 1`` the estimate is MaskablePPO's, bit for bit. The
    other consistent choice, ``gae_lambda_per="step"``, uses the trace ``(gamma * lambda)**k_t``:
    ``lambda`` applied once per primitive step, which cuts the trace of a 20-step option to
    ``0.95**20 = 0.36`` of a primitive's and so leans on ``V`` most exactly where options were
    meant to carry credit far.

    Episode ends: a decision that ended its episode (``done``) bootstraps nothing. One that was
    truncated (``TimeLimit.truncated``, inside or at the end of an option) adds
    ``gamma**k * V(terminal_observation)`` to its reward, as SB3 adds ``gamma * V`` (SB3 issue
    #633). Masks come from ``env.action_masks()`` (sb3-contrib's ``get_action_masks``) before
    every decision, as in MaskablePPO; predict with ``model.predict(obs,
    action_masks=env.action_masks())``.

    ``info["option_steps"]`` must be present on every step (an OptionsWrapper reports it, 1 for
    a primitive); where ``info["option_discount"]`` is present it must equal
    ``gamma**option_steps`` (the wrapper and the learner must share ``gamma``). Otherwise
    :meth:`learn` raises a ``ValueError`` that names what it got. ``num_timesteps`` and
    ``total_timesteps`` count decisions, as in SB3;
    :class:`~smile_sb3.callbacks.OptionStatsCallback` logs the primitive steps
    (``options/primitive_steps``) and the option usage to TensorBoard.

    Paper: Bonarini, Lazaric, Restelli, "Incremental Skill Acquisition for Self-Motivated
    Learning Animats", SAB 2006, https://doi.org/10.1007/11840541_30 (PPO:
    https://arxiv.org/abs/1707.06347; GAE: https://arxiv.org/abs/1506.02438; invalid action
    masking: https://arxiv.org/abs/2006.14171). Defaults are MaskablePPO's (i.e. SB3's PPO
    defaults), except ``gamma=0.95``, the SMILe paper's discount and
    :class:`~smile_sb3.OptionsWrapper`'s default; the two must agree.

    Args:
        policy: Policy class or alias (``"MlpPolicy"``, ``"CnnPolicy"``, ``"MultiInputPolicy"``,
            sb3-contrib's maskable actor-critic policies).
        env: Environment (typically ``OptionsWrapper(env, options, gamma)``) or its id.
        learning_rate: Learning rate, constant or a schedule of the remaining progress (1 to 0).
        n_steps: Decisions per env in one rollout (the rollout holds ``n_steps * n_envs``).
        batch_size: Minibatch size.
        n_epochs: Epochs over each rollout.
        gamma: Discount per primitive step; a decision of ``k`` steps bootstraps with
            ``gamma**k``.
        gae_lambda: GAE's ``lambda`` in ``[0, 1]`` (per decision by default).
        clip_range: PPO's clipping parameter (constant or schedule).
        clip_range_vf: Value-function clipping (``None``: none).
        normalize_advantage: Normalise the advantages of each minibatch.
        ent_coef: Entropy coefficient.
        vf_coef: Value-function coefficient.
        max_grad_norm: Gradient clipping norm.
        rollout_buffer_class: An SMDP rollout buffer class
            (:class:`~smile_sb3.smdp_ppo.SMDPRolloutBuffer` or a subclass); ``None`` picks
            ``SMDPRolloutBuffer`` or ``SMDPDictRolloutBuffer`` from the observation space.
        rollout_buffer_kwargs: Extra buffer arguments.
        target_kl: Stop an update early beyond this KL divergence (``None``: no limit).
        stats_window_size: Episodes averaged for the rollout statistics.
        tensorboard_log: TensorBoard log folder (``None``: no TensorBoard).
        policy_kwargs: Extra policy arguments (e.g. ``net_arch``).
        verbose: 0 silent, 1 info, 2 debug.
        seed: Seed for the pseudo-random generators.
        device: Torch device (``"auto"``, ``"cpu"``, ``"cuda"``).
        gae_lambda_per: ``"decision"`` (default; trace ``gamma**k * lambda``) or ``"step"``
            (trace ``(gamma * lambda)**k``), see above. Saved with the model.
        _init_setup_model: Build the networks now (False when loading).

    Raises:
        ValueError: ``gamma`` outside ``(0, 1]``, ``gae_lambda`` outside ``[0, 1]``, a bad
            ``gae_lambda_per``, or ``gae_lambda_per`` also given in ``rollout_buffer_kwargs``
            with another value; at :meth:`learn`, an env without action masks, an info without
            ``option_steps``, or a wrapper whose ``gamma`` is not this one.
        TypeError: ``rollout_buffer_class`` is not an SMDP rollout buffer.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3 import OptionsWrapper
        >>> from smile_sb3.smdp_ppo import SMDPPPO
        >>> env = OptionsWrapper(gym.make("FrozenLake-v1"), None, gamma=0.95)
        >>> model = SMDPPPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0)
        >>> model = model.learn(total_timesteps=64)
        >>> model.num_timesteps, model.gae_lambda_per
        (64, 'decision')
        >>> obs, _ = env.reset(seed=0)
        >>> action, _ = model.predict(obs, action_masks=env.action_masks(), deterministic=True)

        With options: ``SMDPPPO("MlpPolicy", OptionsWrapper(env, options, gamma=0.95))``.
    """

    rollout_buffer: SMDPRolloutBuffer  # type: ignore[assignment]

    def __init__(
        self,
        policy: str | type[MaskableActorCriticPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 3e-4,
        n_steps: int = 2048,
        batch_size: int | None = 64,
        n_epochs: int = 10,
        gamma: float = 0.95,
        gae_lambda: float = 0.95,
        clip_range: float | Schedule = 0.2,
        clip_range_vf: float | Schedule | None = None,
        normalize_advantage: bool = True,
        ent_coef: float = 0.0,
        vf_coef: float = 0.5,
        max_grad_norm: float = 0.5,
        rollout_buffer_class: type[RolloutBuffer] | None = None,
        rollout_buffer_kwargs: dict[str, Any] | None = None,
        target_kl: float | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        gae_lambda_per: str = "decision",
        _init_setup_model: bool = True,
    ) -> None:
        if isinstance(gamma, bool) or not isinstance(gamma, (int, float)) or not 0 < gamma <= 1:
            raise ValueError(f"gamma must be a number in (0, 1], got gamma={gamma!r}")
        if (
            isinstance(gae_lambda, bool)
            or not isinstance(gae_lambda, (int, float))
            or not 0 <= gae_lambda <= 1
        ):
            raise ValueError(
                f"gae_lambda must be a number in [0, 1], got gae_lambda={gae_lambda!r}"
            )
        self.gae_lambda_per = check_gae_lambda_per(gae_lambda_per)
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            batch_size=batch_size,
            n_epochs=n_epochs,
            gamma=gamma,
            gae_lambda=gae_lambda,
            clip_range=clip_range,
            clip_range_vf=clip_range_vf,
            normalize_advantage=normalize_advantage,
            ent_coef=ent_coef,
            vf_coef=vf_coef,
            max_grad_norm=max_grad_norm,
            rollout_buffer_class=rollout_buffer_class,
            rollout_buffer_kwargs=rollout_buffer_kwargs,
            target_kl=target_kl,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        if self.rollout_buffer_class is None:
            if isinstance(self.observation_space, spaces.Dict):
                self.rollout_buffer_class = SMDPDictRolloutBuffer
            else:
                self.rollout_buffer_class = SMDPRolloutBuffer
        elif not (
            isinstance(self.rollout_buffer_class, type)
            and issubclass(self.rollout_buffer_class, _SMDPRolloutMixin)
        ):
            raise TypeError(
                "rollout_buffer_class must be an SMDP rollout buffer (SMDPRolloutBuffer, "
                "SMDPDictRolloutBuffer or a subclass; they store option_steps), got "
                f"{getattr(self.rollout_buffer_class, '__name__', self.rollout_buffer_class)}; "
                "pass None for the default (to load a MaskablePPO file as SMDPPPO: "
                "SMDPPPO.load(path, custom_objects={'rollout_buffer_class': None}))"
            )
        given = self.rollout_buffer_kwargs.get("gae_lambda_per", self.gae_lambda_per)
        if given != self.gae_lambda_per:
            raise ValueError(
                f"gae_lambda_per is set twice, to {self.gae_lambda_per!r} and to {given!r} in "
                "rollout_buffer_kwargs; set it once (SMDPPPO(gae_lambda_per=...))"
            )
        self.rollout_buffer_kwargs = {
            k: v for k, v in self.rollout_buffer_kwargs.items() if k != "gae_lambda_per"
        }
        super()._setup_model()
        self.rollout_buffer.gae_lambda_per = self.gae_lambda_per

    def _option_steps(self, infos: list[dict[str, Any]]) -> np.ndarray:
        """``k`` of each env's decision, from ``info["option_steps"]`` (checked)."""
        return option_steps_of(
            infos,
            self.gamma,
            learner="SMDPPPO",
            missing="wrap the env in smile_sb3.OptionsWrapper (it reports option_steps, 1 for a "
            "primitive), or train with sb3_contrib's MaskablePPO where no decision spans "
            "several steps",
        )

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
        use_masking: bool = True,
    ) -> bool:
        """Collect ``n_rollout_steps`` decisions per env into the SMDP rollout buffer.

        MaskablePPO's loop, with ``k = info["option_steps"]`` stored per decision and the
        truncation bootstrap ``gamma**k * V(terminal_observation)``.

        Args:
            env: the training VecEnv.
            callback: called at every decision (with SB3's ``locals``).
            rollout_buffer: an SMDP rollout buffer.
            n_rollout_steps: decisions per env.
            use_masking: use the env's ``action_masks()``.

        Returns:
            ``False`` if a callback stopped the rollout, else ``True``.

        Raises:
            TypeError: the buffer is not an SMDP rollout buffer.
            ValueError: the env has no ``action_masks`` (with ``use_masking``), or an info
                lacks ``option_steps`` / disagrees on ``gamma``.
        """
        if not isinstance(rollout_buffer, _SMDPRolloutMixin):
            raise TypeError(
                "SMDPPPO collects into an SMDP rollout buffer (SMDPRolloutBuffer or "
                f"SMDPDictRolloutBuffer), got {type(rollout_buffer).__name__}"
            )
        if use_masking and not is_masking_supported(env):
            raise ValueError(
                "SMDPPPO needs action masks (an action_masks() method on every env); got "
                f"{_describe_env(env)}, which has none: wrap the env in smile_sb3.OptionsWrapper "
                "(its action_masks() are the options' initiation sets), or in sb3_contrib's "
                "ActionMasker for masks of your own, or call learn(use_masking=False)"
            )
        smdp_buffer: Any = rollout_buffer  # add() takes option_steps
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)
        n_steps = 0
        action_masks = None
        rollout_buffer.reset()

        callback.on_rollout_start()

        while n_steps < n_rollout_steps:
            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                if use_masking:
                    action_masks = get_action_masks(env)
                actions, values, log_probs = self.policy(obs_tensor, action_masks=action_masks)

            actions = actions.cpu().numpy()
            new_obs, rewards, dones, infos = env.step(actions)
            option_steps = self._option_steps(infos)

            self.num_timesteps += env.num_envs

            callback.update_locals(locals())
            if not callback.on_step():
                return False

            self._update_info_buffer(infos, dones)
            n_steps += 1

            if isinstance(self.action_space, spaces.Discrete):
                actions = actions.reshape(-1, 1)

            # Truncated episodes bootstrap from the terminal observation, over the k steps of
            # the decision that was cut (SB3 issue #633 with gamma**k for gamma).
            for idx, done in enumerate(dones):
                if (
                    done
                    and infos[idx].get("terminal_observation") is not None
                    and infos[idx].get("TimeLimit.truncated", False)
                ):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with th.no_grad():
                        terminal_value = self.policy.predict_values(terminal_obs)[0]
                    rewards[idx] += self.gamma ** int(option_steps[idx]) * terminal_value

            smdp_buffer.add(
                self._last_obs,
                actions,
                rewards,
                self._last_episode_starts,
                values,
                log_probs,
                action_masks=action_masks,
                option_steps=option_steps,
            )
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones

        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))  # type: ignore[arg-type]

        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)

        callback.on_rollout_end()

        return True

    def learn(  # type: ignore[override]
        self: SelfSMDPPPO,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "SMDPPPO",
        reset_num_timesteps: bool = True,
        use_masking: bool = True,
        progress_bar: bool = False,
    ) -> SelfSMDPPPO:
        """MaskablePPO's ``learn`` (``total_timesteps`` counts decisions), logged as
        ``SMDPPPO`` by default."""
        return super().learn(
            total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            use_masking=use_masking,
            progress_bar=progress_bar,
        )
