"""Interruption of options by a Q-network (Sutton, Precup and Singh 1999, section 5).

:class:`QNetworkInterrupt` is the ``interrupt`` hook of
:class:`~smile_sb3.wrappers.OptionsWrapper` that :class:`~smile_sb3.smdp_dqn.SMDPDQN` installs
with ``interrupt=True``. After a primitive step of a running top-level option ``o`` that did
not end the episode, reach the cap or terminate ``o``, it stops ``o`` in the state ``s`` reached
when ``s`` is outside ``o``'s initiation set, or when
``max_{a available at s} Q(s, a) - Q(s, o) > margin`` (the deliberation cost ``eta`` of
Harb, Bacon, Klissarov and Precup 2018, "When waiting is not an option"; with the default
``margin=0`` this is ``Q(s, o) < max_a Q(s, a)``, section 5's rule, ties not interrupting).

The hook holds its own CPU copy of a Q-network. It pickles (for ``SubprocVecEnv`` workers) as
NumPy arrays of the weights, plus, while ``send_network`` is True, the bytes of ``torch.save``
of the network (so no tensor goes through torch's shared-memory pickling). A worker keeps the
network it received under the hook's ``token``; later copies sent with ``send_network=False``
carry the weights only and update that network in place, which keeps a weight sync cheap.
:meth:`OptionsWrapper.set_interrupt <smile_sb3.wrappers.OptionsWrapper.set_interrupt>` binds
the hook to the wrapper it is installed in (:meth:`QNetworkInterrupt.bind_wrapper`), whose
``action_masks()`` gives the available actions.
"""

from __future__ import annotations

import copy
import io
import uuid
from typing import Any

import numpy as np
import torch as th
from torch import nn

__all__ = ["QNetworkInterrupt"]

_RECEIVED: dict[str, nn.Module] = {}
"""The networks this process has received, by hook token (see the module docstring)."""


class QNetworkInterrupt:
    """``interrupt`` hook: stop option ``o`` at ``s`` iff ``s`` is outside its initiation set or
    ``max_{a in A(s)} Q(s, a) - Q(s, o) > margin``.

    Args:
        q_net: an SB3 Q-network (``model.q_net``); a CPU copy of it is taken (``copy=True``) or
            it is used as it is (``copy=False``, for a CPU network that the caller keeps in
            sync).
        n_primitive: the number of primitive actions (option ``j`` is action
            ``n_primitive + j``).
        copy: copy the network to the CPU (default) instead of using it as it is.
        margin: the deliberation cost ``eta >= 0``: interrupt only where another available
            action is worth more than ``margin`` above the running option (0: any amount).

    Raises:
        TypeError: ``q_net`` is not an SB3 Q-network, or ``margin`` is not a real number.
        ValueError: ``n_primitive < 1``, or ``margin`` is negative or not finite.

    Example:
        >>> import gymnasium as gym, numpy as np
        >>> from smile_sb3 import Option, OptionSet, OptionsWrapper
        >>> from smile_sb3.smdp_dqn import SMDPDQN
        >>> base = gym.make("FrozenLake-v1", is_slippery=False)
        >>> options = OptionSet.for_env(base)
        >>> options.add(Option(np.full(16, 2), subgoal=3, n_actions=4))  # "right" to state 3
        >>> env = OptionsWrapper(base, options, gamma=0.9)
        >>> model = SMDPDQN("MlpPolicy", env, gamma=0.9, seed=0)
        >>> hook = QNetworkInterrupt(model.q_net, n_primitive=4)
        >>> env.set_interrupt(hook)  # binds the hook to env
        >>> obs, _ = env.reset(seed=0)
        >>> q = model.q_net(model.policy.obs_to_tensor(np.int64(1))[0])[0]
        >>> hook(np.int64(1), 0, 1) == bool(q[4] < q.max())
        True
    """

    def __init__(
        self, q_net: nn.Module, n_primitive: int, copy: bool = True, margin: float = 0.0
    ) -> None:
        if not isinstance(q_net, nn.Module) or not hasattr(q_net, "obs_to_tensor"):
            raise TypeError(
                f"q_net must be an SB3 Q-network (model.q_net), got {type(q_net).__name__}"
            )
        if isinstance(n_primitive, bool) or int(n_primitive) < 1:
            raise ValueError(f"n_primitive must be a positive int, got {n_primitive!r}")
        self.margin = check_margin(margin, "margin")
        self.q_net: Any = _cpu_copy(q_net) if copy else q_net
        self.n_primitive = int(n_primitive)
        self.wrapper: Any = None
        self.token = uuid.uuid4().hex
        self.send_network = True
        """Pickle the network itself (True) or, for a process that has it, its weights only."""

    def bind_wrapper(self, wrapper: Any) -> None:
        """Read the available actions from ``wrapper.action_masks()`` (``set_interrupt`` calls
        this)."""
        self.wrapper = wrapper

    def load_weights(self, q_net: nn.Module) -> None:
        """Copy the weights of ``q_net`` (same architecture) into this hook's network."""
        self.q_net.load_state_dict(q_net.state_dict())

    def q_values(self, obs: Any) -> np.ndarray:
        """``Q(obs, .)`` as a float array of shape ``(n_actions,)``."""
        with th.no_grad():
            obs_t, _ = self.q_net.obs_to_tensor(obs)
            return self.q_net(obs_t)[0].numpy()  # type: ignore[no-any-return]

    def __call__(self, obs: Any, option_id: int, steps_so_far: int) -> bool:
        if self.wrapper is None:
            raise RuntimeError(
                "QNetworkInterrupt is not bound to an OptionsWrapper: install it with "
                "OptionsWrapper.set_interrupt(hook) (or VecEnv.env_method('set_interrupt', hook))"
            )
        mask = np.asarray(self.wrapper.action_masks(), dtype=bool)
        a = self.n_primitive + int(option_id)
        if not mask[a]:
            return True  # outside the initiation set: never valued there
        q = self.q_values(obs)
        return bool(q[mask].max() - q[a] > self.margin)

    def __getstate__(self) -> dict[str, Any]:
        weights = {k: v.detach().cpu().numpy().copy() for k, v in self.q_net.state_dict().items()}
        state = {
            "n_primitive": self.n_primitive,
            "token": self.token,
            "weights": weights,
            "margin": self.margin,
        }
        if self.send_network:
            buf = io.BytesIO()
            th.save(self.q_net, buf)
            state["q_net"] = buf.getvalue()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        token = state["token"]
        if "q_net" in state:
            # Our own bytes, from the learner's process (torch.save of an SB3 Q-network).
            net = th.load(io.BytesIO(state["q_net"]), map_location="cpu", weights_only=False)
            _RECEIVED.clear()  # one network per process is all a worker needs
            _RECEIVED[token] = net
        elif token in _RECEIVED:
            net = _RECEIVED[token]
        else:
            raise RuntimeError(
                "a QNetworkInterrupt with weights only reached a process that never received "
                "its network: send it once with send_network=True"
            )
        net.load_state_dict({k: th.from_numpy(v) for k, v in state["weights"].items()})
        self.q_net = net
        self.n_primitive = int(state["n_primitive"])
        self.margin = float(state.get("margin", 0.0))
        self.token = token
        self.send_network = True
        self.wrapper = None


def check_margin(margin: Any, name: str) -> float:
    """``margin`` as a float ``>= 0``; TypeError / ValueError naming ``name`` otherwise."""
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number >= 0, got {margin!r}")
    value = float(margin)
    if not np.isfinite(value) or value < 0:
        raise ValueError(
            f"{name} must be a finite number >= 0 (the deliberation cost eta in Q-value units), "
            f"got {margin!r}"
        )
    return value


def _cpu_copy(q_net: nn.Module) -> nn.Module:
    net = copy.deepcopy(q_net).to("cpu")
    net.requires_grad_(False)
    net.eval()
    return net
