"""Skills learned with function approximation: :class:`DQNSkillLearner` and :class:`NetworkOption`.

:class:`DQNSkillLearner` is a :class:`~smile_sb3.skills.SkillLearner` for the SMILe loop: each
skill is learned by :class:`~smile_sb3.smdp_dqn.SMDPDQN` on the acquisition env of
:func:`~smile_sb3.skills.make_acquisition_env` (the tabular learner's), so the Q-network reads
the observation (one-hot for ``Discrete`` and ``MultiDiscrete`` observations, as SB3's
``preprocess_obs`` does) and chooses among the primitives and the earlier options, with their
initiation sets as masks.
The resulting :class:`NetworkOption` acts with that network; option files store its weights
(``torch.save`` of the Q-network's ``state_dict``, loaded back with ``weights_only=True``) and
its policy class, constructor arguments and spaces as JSON, so no arbitrary object is pickled.
"""

from __future__ import annotations

import importlib
import io
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback

from smile_sb3.options import Option, OptionSet, _npy_bytes, register_option_kind
from smile_sb3.skills.base import AcquiredSkill, SkillTask, make_acquisition_env
from smile_sb3.smdp_dqn.policies import (
    CnnPolicy,
    MaskableDQNPolicy,
    MlpPolicy,
    MultiInputPolicy,
    apply_action_mask,
)
from smile_sb3.smdp_dqn.smdp_dqn import SMDPDQN
from smile_sb3.spaces import StateIndexer

__all__ = [
    "DQNSkillLearner",
    "NetworkOption",
    "availability_table",
    "greedy_table",
    "space_from_json",
    "space_to_json",
]

_POLICY_NAMES: dict[str, type[MaskableDQNPolicy]] = {
    "MlpPolicy": MlpPolicy,
    "MaskableDQNPolicy": MaskableDQNPolicy,
    "CnnPolicy": CnnPolicy,
    "MultiInputPolicy": MultiInputPolicy,
}
_TRUSTED_MODULES = ("torch.", "stable_baselines3.", "sb3_contrib.", "smile_sb3.")
"""Modules that class references in an options file may name (nothing else is imported)."""
_TABLE_CHUNK = 4096


# --- JSON for spaces and policy arguments ------------------------------------------------
def space_to_json(space: spaces.Space[Any]) -> dict[str, Any]:
    """Describe a Gymnasium space as JSON-able data (inverse: :func:`space_from_json`).

    Supports ``Discrete``, ``MultiDiscrete``, ``MultiBinary``, ``Box``, ``Dict`` and ``Tuple``.

    Raises:
        TypeError: for any other space.

    Example:
        >>> space_to_json(spaces.Discrete(3))
        {'type': 'Discrete', 'n': 3, 'start': 0}
    """
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.MultiDiscrete):
        return {
            "type": "MultiDiscrete",
            "nvec": space.nvec.tolist(),
            "start": np.broadcast_to(space.start, space.nvec.shape).tolist(),
            "dtype": str(space.dtype),
        }
    if isinstance(space, spaces.MultiBinary):
        return {"type": "MultiBinary", "n": np.asarray(space.n).tolist()}
    if isinstance(space, spaces.Box):
        return {
            "type": "Box",
            "low": space.low.tolist(),
            "high": space.high.tolist(),
            "shape": list(space.shape),
            "dtype": str(space.dtype),
        }
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "spaces": [[k, space_to_json(s)] for k, s in space.spaces.items()]}
    if isinstance(space, spaces.Tuple):
        return {"type": "Tuple", "spaces": [space_to_json(s) for s in space.spaces]}
    raise TypeError(f"cannot describe the space {space} in an options file")


def space_from_json(data: dict[str, Any]) -> spaces.Space[Any]:
    """Rebuild a space described by :func:`space_to_json`.

    Example:
        >>> space_from_json(space_to_json(spaces.MultiDiscrete([2, 3])))
        MultiDiscrete([2 3])
    """
    kind = data.get("type")
    if kind == "Discrete":
        return spaces.Discrete(int(data["n"]), start=int(data.get("start", 0)))
    if kind == "MultiDiscrete":
        return spaces.MultiDiscrete(
            np.asarray(data["nvec"]),
            dtype=np.dtype(data.get("dtype", "int64")),
            start=np.asarray(data["start"]) if "start" in data else None,
        )
    if kind == "MultiBinary":
        return spaces.MultiBinary(data["n"])
    if kind == "Box":
        dtype = np.dtype(data["dtype"])
        return spaces.Box(
            np.asarray(data["low"], dtype=dtype),
            np.asarray(data["high"], dtype=dtype),
            shape=tuple(data["shape"]),
            dtype=dtype,  # type: ignore[arg-type]
        )
    if kind == "Dict":
        return spaces.Dict({k: space_from_json(s) for k, s in data["spaces"]})
    if kind == "Tuple":
        return spaces.Tuple([space_from_json(s) for s in data["spaces"]])
    raise ValueError(f"unknown space description {data!r}")


def _class_ref(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _resolve_class(ref: str) -> type:
    module, _, qualname = ref.partition(":")
    if not qualname or not (module + ".").startswith(_TRUSTED_MODULES):
        raise ValueError(
            f"class reference {ref!r} in an options file is not allowed: only classes from "
            f"{', '.join(m.rstrip('.') for m in _TRUSTED_MODULES)} are imported on load"
        )
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    if not isinstance(obj, type):
        raise ValueError(f"{ref!r} is not a class")
    return obj


def _to_json(value: Any, where: str) -> Any:
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    if isinstance(value, type):
        return {"__class__": _class_ref(value)}
    if isinstance(value, dict):
        return {"__dict__": [[str(k), _to_json(v, f"{where}.{k}")] for k, v in value.items()]}
    if isinstance(value, (list, tuple)):
        return [_to_json(v, f"{where}[{i}]") for i, v in enumerate(value)]
    raise TypeError(
        f"{where}={value!r} cannot be stored in an options file (only numbers, strings, lists, "
        "dicts and classes can): pass it as a class or leave it at its default"
    )


def _from_json(value: Any) -> Any:
    if isinstance(value, list):
        return [_from_json(v) for v in value]
    if isinstance(value, dict):
        if "__class__" in value:
            return _resolve_class(value["__class__"])
        if "__dict__" in value:
            return {k: _from_json(v) for k, v in value["__dict__"]}
        raise ValueError(f"unexpected JSON object {value!r}")
    return value


def _constant_schedule(_: float) -> float:
    return 0.0


# --- tables --------------------------------------------------------------------------------
def _stack_observations(observations: Sequence[Any], space: spaces.Space[Any]) -> Any:
    if isinstance(space, spaces.Dict):
        return {k: np.stack([np.asarray(o[k]) for o in observations]) for k in space.spaces}
    return np.stack([np.asarray(o) for o in observations])


def availability_table(options: OptionSet, n_states: int) -> np.ndarray:
    """Which actions of ``options`` can start in each state, bool ``(n_states, n_actions)``.

    Primitives are always available; option ``j`` (column ``n_primitive + j``) where its
    initiation set holds.

    Example:
        >>> availability_table(OptionSet(n_primitive=2, n_states=3), 3).shape
        (3, 2)
    """
    table = np.ones((int(n_states), options.n_actions), dtype=bool)
    for j, opt in enumerate(options):
        table[:, options.n_primitive + j] = [opt.can_start(s) for s in range(int(n_states))]
    return table


def greedy_table(
    q_policy: MaskableDQNPolicy, observations: Sequence[Any], availability: np.ndarray
) -> np.ndarray:
    """Greedy action of ``q_policy`` for each observation, among the available actions.

    Args:
        q_policy: a maskable DQN policy.
        observations: one observation per state (state ``s`` is ``observations[s]``).
        availability: bool array ``(n_states, n_actions)``.

    Returns:
        int64 array of shape ``(n_states,)``.

    Example:
        >>> policy = MlpPolicy(spaces.Discrete(3), spaces.Discrete(3), lambda _: 1e-3)
        >>> availability = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], dtype=bool)
        >>> greedy_table(policy, [0, 1, 2], availability)  # one available action per state
        array([2, 0, 1])
    """
    n = len(observations)
    out = np.zeros(n, dtype=np.int64)
    space = q_policy.observation_space
    for lo in range(0, n, _TABLE_CHUNK):
        hi = min(lo + _TABLE_CHUNK, n)
        batch = _stack_observations(observations[lo:hi], space)
        obs_t, _ = q_policy.obs_to_tensor(batch)
        with th.no_grad():
            q = q_policy.q_net(obs_t)
            masks = th.as_tensor(availability[lo:hi], device=q.device)
            out[lo:hi] = apply_action_mask(q, masks).argmax(dim=1).cpu().numpy()
    return out


# --- the option ----------------------------------------------------------------------------
@register_option_kind
class NetworkOption(Option):
    """An option whose policy is a Q-network over the observation (greedy, masked).

    :meth:`act` evaluates the network on the observation (converted as SB3 does:
    ``obs_to_tensor`` then ``preprocess_obs``, i.e. one-hot for ``Discrete`` observations) and
    takes the best action among those available in the state (``availability[state]``).
    Without an observation it falls back to the
    tabular ``policy``: the network's greedy action per state, filled in for the states the
    indexer knows (all of them for a finite observation space), which is what the tabular
    parts of the package (``n_states``, initiation sets) read.

    Args:
        q_policy: the trained :class:`~smile_sb3.smdp_dqn.policies.MaskableDQNPolicy`; it is
            moved to the CPU and put in evaluation mode.
        subgoal: the state id where the option terminates.
        availability: bool array ``(n_states, n_actions)``: the actions (primitives and earlier
            options) available in each state; ``None``: every action everywhere.
        policy: the tabular policy (``(n_states,)`` ints); ``None`` computes it with
            :func:`greedy_table` over the states of ``StateIndexer(observation_space)`` (a
            finite space is needed then).
        initiation: bool array ``(n_states,)``; ``None``: every state but the subgoal.
        name: a readable name.
        meta: JSON-able extra information.

    Raises:
        TypeError: if ``q_policy`` is not a ``MaskableDQNPolicy`` with a ``Discrete`` action
            space.
        ValueError: if the shapes of ``availability`` / ``policy`` disagree.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3.smdp_dqn import SMDPDQN
        >>> model = SMDPDQN("MlpPolicy", gym.make("FrozenLake-v1"), seed=0, device="cpu")
        >>> option = NetworkOption(model.policy, subgoal=15)
        >>> option.n_states, option.act(0, obs=0) == option.act(0)
        (16, True)
    """

    kind: ClassVar[str] = "network"

    def __init__(
        self,
        q_policy: MaskableDQNPolicy,
        subgoal: int,
        availability: np.ndarray | None = None,
        policy: np.ndarray | Sequence[int] | None = None,
        initiation: np.ndarray | Sequence[bool] | None = None,
        name: str | None = None,
        meta: dict[str, Any] | None = None,
    ) -> None:
        if not isinstance(q_policy, MaskableDQNPolicy):
            raise TypeError(
                f"q_policy must be a MaskableDQNPolicy (SMDPDQN's policy), got "
                f"{type(q_policy).__name__}"
            )
        if not isinstance(q_policy.action_space, spaces.Discrete):
            raise TypeError(f"q_policy needs a Discrete action space, got {q_policy.action_space}")
        n_actions = int(q_policy.action_space.n)
        q_policy = q_policy.to("cpu")
        q_policy.set_training_mode(False)
        if availability is not None:
            availability = np.asarray(availability, dtype=bool).copy()
            if availability.ndim != 2 or availability.shape[1] != n_actions:
                raise ValueError(
                    f"availability must have shape (n_states, {n_actions}), got "
                    f"{availability.shape}"
                )
        if policy is None:
            indexer = StateIndexer(q_policy.observation_space)
            if indexer.growing:
                raise ValueError(
                    "policy (the tabular fallback) is needed when the observation space is not "
                    "finite; compute it with greedy_table() over the known states"
                )
            n = indexer.n_states
            avail = availability if availability is not None else np.ones((n, n_actions), bool)
            if avail.shape[0] != n:
                raise ValueError(f"availability covers {avail.shape[0]} states, the space {n}")
            observations = [indexer.observation(s) for s in range(n)]
            policy = greedy_table(q_policy, observations, avail)
        super().__init__(policy, subgoal, initiation, n_actions, name, meta)
        if availability is not None and availability.shape[0] != self.n_states:
            raise ValueError(
                f"availability covers {availability.shape[0]} states, the policy table "
                f"{self.n_states}"
            )
        self.q_policy = q_policy
        self.availability = availability
        self._memo: dict[int, int] = {}

    def clear_cache(self) -> None:
        """Forget the remembered greedy actions (call it after changing the network's weights)."""
        self._memo.clear()

    def _mask(self, state: int) -> np.ndarray | None:
        # An option never acts beyond its table: it terminates there (``terminates``).
        if self.availability is None or not 0 <= state < self.availability.shape[0]:
            return None
        return self.availability[state]

    def q_values(self, obs: Any) -> np.ndarray:
        """The network's Q-values for one observation, shape ``(n_actions,)``."""
        obs_t, _ = self.q_policy.obs_to_tensor(obs)
        with th.no_grad():
            return self.q_policy.q_net(obs_t)[0].cpu().numpy()

    def act(self, state: int, obs: Any = None) -> int:
        """Greedy action of the network on ``obs`` among the actions available in ``state``.

        Observations and state ids correspond one to one (``StateIndexer``), so the answer is
        remembered per state: the network runs once per state (see :meth:`clear_cache`).
        Without ``obs``, the tabular ``policy[state]``.
        """
        if obs is None:
            return super().act(state)
        action = self._memo.get(state)
        if action is None:
            q = self.q_values(obs)
            mask = self._mask(state)
            if mask is not None and mask.any():
                q = np.where(mask, q, -np.inf)
            action = int(np.argmax(q))
            self._memo[state] = action
        return action

    # --- serialisation -------------------------------------------------------------------
    def _payload(self) -> tuple[dict[str, Any], dict[str, bytes]]:
        meta, blobs = super()._payload()
        params = self.q_policy._get_constructor_parameters()
        obs_space = params.pop("observation_space")
        act_space = params.pop("action_space")
        params.pop("lr_schedule", None)
        cls = type(self.q_policy)
        name = next((k for k, v in _POLICY_NAMES.items() if v is cls), None)
        meta["network"] = {
            "policy_class": name if name is not None else _class_ref(cls),
            "policy_kwargs": _to_json(params, "policy_kwargs"),
            "observation_space": space_to_json(obs_space),
            "action_space": space_to_json(act_space),
            "torch_version": th.__version__,
        }
        buf = io.BytesIO()
        th.save(self.q_policy.q_net.state_dict(), buf)
        blobs["q_net.pt"] = buf.getvalue()
        if self.availability is not None:
            blobs["availability.npy"] = _npy_bytes(self.availability)
        return meta, blobs

    @classmethod
    def _from_payload(cls, meta: dict[str, Any], blobs: dict[str, bytes]) -> NetworkOption:
        net = meta["network"]
        ref = net["policy_class"]
        policy_cls = _POLICY_NAMES.get(ref) or _resolve_class(ref)
        if not issubclass(policy_cls, MaskableDQNPolicy):
            raise ValueError(f"policy class {ref!r} is not a MaskableDQNPolicy")
        kwargs = _from_json(net["policy_kwargs"])
        action_space = space_from_json(net["action_space"])
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError(f"a network option needs a Discrete action space, got {action_space}")
        q_policy = policy_cls(
            space_from_json(net["observation_space"]),
            action_space,
            _constant_schedule,
            **kwargs,
        )
        state = th.load(io.BytesIO(blobs["q_net.pt"]), map_location="cpu", weights_only=True)
        q_policy.q_net.load_state_dict(state)
        q_policy.q_net_target.load_state_dict(state)
        policy = np.load(io.BytesIO(blobs["policy.npy"]), allow_pickle=False)
        init = np.load(io.BytesIO(blobs["initiation.npy"]), allow_pickle=False)
        avail = (
            np.load(io.BytesIO(blobs["availability.npy"]), allow_pickle=False)
            if "availability.npy" in blobs
            else None
        )
        return cls(
            q_policy,
            int(meta["subgoal"]),
            availability=avail,
            policy=policy,
            initiation=init,
            name=meta.get("name"),
            meta=meta.get("meta"),
        )

    def __eq__(self, other: object) -> bool:
        base = super().__eq__(other)
        if base is not True or not isinstance(other, NetworkOption):
            return base
        mine = self.q_policy.q_net.state_dict()
        theirs = other.q_policy.q_net.state_dict()
        return mine.keys() == theirs.keys() and all(th.equal(mine[k], theirs[k]) for k in mine)

    __hash__ = None  # type: ignore[assignment]


# --- the skill learner ---------------------------------------------------------------------
class _EpisodeCounter(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.episodes = 0

    def _on_step(self) -> bool:
        self.episodes += int(np.sum(self.locals["dones"]))
        return True


class DQNSkillLearner:
    """Skill acquisition with :class:`~smile_sb3.smdp_dqn.SMDPDQN` (function approximation).

    A drop-in :class:`~smile_sb3.skills.SkillLearner` for :class:`~smile_sb3.SMILe`: the option
    to a subgoal is learned by SMDP DQN on the same acquisition env as the tabular learner's
    (:func:`~smile_sb3.skills.make_acquisition_env`: subgoal reward, a start walk of up to
    ``settings.start_walk`` primitive steps that stops at the subgoal, at most
    ``settings.episode_steps`` decisions per episode), with the settings' ``gamma``,
    ``intrinsic_reward`` and ``max_option_steps``; the decision states visited feed the
    initiation set. The new option is a :class:`NetworkOption` holding the trained Q-network.

    Defaults are SB3's DQN defaults scaled down to small worlds (a few thousand decisions per
    skill): ``learning_starts=500``, ``target_update_interval=500``, ``buffer_size=50_000``,
    ``exploration_fraction=0.5``, ``batch_size=64``; and the CPU (small MLPs run faster there).

    Args:
        total_timesteps: decisions of SMDP DQN per skill.
        policy: policy class or alias (``"MlpPolicy"``, ``"MultiInputPolicy"``, ...).
        learning_rate: Adam learning rate.
        buffer_size: replay buffer size (decisions).
        learning_starts: decisions of uniform (masked) exploration before learning.
        batch_size: minibatch size.
        train_freq: update every this many decisions.
        gradient_steps: gradient steps per update.
        target_update_interval: decisions between target network updates.
        exploration_fraction: fraction of ``total_timesteps`` over which epsilon decays.
        exploration_initial_eps: initial epsilon.
        exploration_final_eps: final epsilon.
        policy_kwargs: extra policy arguments (e.g. ``{"net_arch": [64, 64]}``); values must be
            numbers, strings, lists, dicts or classes so that options files can store them.
        device: torch device for training (the option itself runs on the CPU).
        verbose: SB3 verbosity.
        progress_bar: a progress bar per skill.
        **dqn_kwargs: other :class:`~smile_sb3.smdp_dqn.SMDPDQN` arguments. ``interrupt`` and
            ``intra_option`` are ``False`` here unless given (options run to their end while a
            skill is acquired, as in the paper), not SMDPDQN's automatic ``None``.

    Raises:
        ValueError: if ``total_timesteps < 1``.

    Example:
        >>> import gymnasium as gym
        >>> from smile_sb3 import SMILe
        >>> env = gym.make("FrozenLake-v1", is_slippery=False)
        >>> agent = SMILe(env, seed=0, babbling_episodes=5, babbling_episode_steps=50,
        ...               skill_learner=DQNSkillLearner(total_timesteps=300, learning_starts=50))
        >>> options = agent.develop(n_skills=1)
        >>> type(options[0]).__name__
        'NetworkOption'
    """

    def __init__(
        self,
        total_timesteps: int = 20_000,
        *,
        policy: str | type[MaskableDQNPolicy] = "MlpPolicy",
        learning_rate: float = 1e-3,
        buffer_size: int = 50_000,
        learning_starts: int = 500,
        batch_size: int = 64,
        train_freq: int = 4,
        gradient_steps: int = 1,
        target_update_interval: int = 500,
        exploration_fraction: float = 0.5,
        exploration_initial_eps: float = 1.0,
        exploration_final_eps: float = 0.05,
        policy_kwargs: dict[str, Any] | None = None,
        device: str = "cpu",
        verbose: int = 0,
        progress_bar: bool = False,
        **dqn_kwargs: Any,
    ) -> None:
        if isinstance(total_timesteps, bool) or int(total_timesteps) < 1:
            raise ValueError(f"total_timesteps must be an int >= 1, got {total_timesteps!r}")
        if "gamma" in dqn_kwargs or "seed" in dqn_kwargs or "env" in dqn_kwargs:
            raise ValueError(
                "gamma, seed and env come from the SMILe agent; do not pass them to DQNSkillLearner"
            )
        if policy_kwargs is not None:
            _to_json(policy_kwargs, "policy_kwargs")  # fail now, not when saving the options
        self.total_timesteps = int(total_timesteps)
        self.policy = policy
        self.policy_kwargs = dict(policy_kwargs or {})
        self.device = device
        self.verbose = int(verbose)
        self.progress_bar = bool(progress_bar)
        self.dqn_kwargs: dict[str, Any] = {
            "learning_rate": learning_rate,
            "buffer_size": buffer_size,
            "learning_starts": learning_starts,
            "batch_size": batch_size,
            "train_freq": train_freq,
            "gradient_steps": gradient_steps,
            "target_update_interval": target_update_interval,
            "exploration_fraction": exploration_fraction,
            "exploration_initial_eps": exploration_initial_eps,
            "exploration_final_eps": exploration_final_eps,
            # Options run to their end and only SMDP transitions are learnt (SMDPDQN's automatic
            # default would switch both on once there are options); dqn_kwargs may say otherwise.
            "interrupt": False,
            "intra_option": False,
            **dqn_kwargs,
        }
        self.last_model: SMDPDQN | None = None
        """The SMDPDQN model of the last skill (for inspection)."""

    def acquire(self, task: SkillTask, seed: int) -> AcquiredSkill:
        """Learn the option of ``task`` (see :class:`~smile_sb3.skills.SkillLearner`).

        Of ``task.settings``, ``gamma``, ``intrinsic_reward``, ``max_option_steps``,
        ``episode_steps`` and ``start_walk`` are read; the budget is ``total_timesteps``.

        Returns:
            The :class:`NetworkOption`, the visit counts and the step counts (``primitive``,
            ``decisions``, ``episodes``).
        """
        acq = make_acquisition_env(task, seed)
        indexer = task.indexer
        model = SMDPDQN(
            self.policy,
            acq.env,
            gamma=task.settings.gamma,
            seed=seed,
            policy_kwargs=self.policy_kwargs or None,
            device=self.device,
            verbose=self.verbose,
            **self.dqn_kwargs,
        )
        counter = _EpisodeCounter()
        model.learn(self.total_timesteps, callback=counter, progress_bar=self.progress_bar)
        self.last_model = model
        n_states = indexer.n_states
        availability = acq.options_wrapper.mask_table()
        if availability is None or availability.shape[0] != n_states:
            availability = availability_table(task.options, n_states)
        observations = [indexer.observation(s) for s in range(n_states)]
        policy = greedy_table(model.policy, observations, availability)  # type: ignore[arg-type]
        option = NetworkOption(
            model.policy,  # type: ignore[arg-type]
            task.subgoal,
            availability=availability,
            policy=policy,
            meta={"total_timesteps": self.total_timesteps},
        )
        return AcquiredSkill(
            option,
            acq.visit_counts,
            {
                "primitive": model.primitive_steps + acq.walk.primitive_steps,
                "decisions": int(model.num_timesteps),
                "episodes": counter.episodes,
            },
        )
