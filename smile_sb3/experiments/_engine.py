"""The experiments' choice between the compiled engine and the Python learners.

``engine="compiled"`` (the default) runs the task learners of an experiment with
:class:`smile_sb3.engine.CompiledQLearning` when the world describes itself
(:meth:`~smile_sb3.engine.TabularWorld.from_env`) and every option can be laid out as arrays
(:class:`~smile_sb3.engine.OptionArrays`); otherwise the experiment falls back to the Python
path (``OptionsWrapper`` + ``OptionQLearning``) and says why, on stderr and in
``results.json`` (``"engine": {"requested", "used", "reason"}``). Development (SMILe) always
runs on the Python path.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable
from typing import Any

from smile_sb3.options import OptionSet

__all__ = ["ENGINES", "check_engine", "choose_engine"]

ENGINES = ("compiled", "python")
"""The values of the experiments' ``engine`` field (``--engine``)."""


def check_engine(value: Any) -> str:
    """Return ``value`` if it is one of :data:`ENGINES`; raise ``ValueError`` otherwise.

    Example:
        >>> check_engine("python")
        'python'
    """
    if value not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {value!r}")
    return str(value)


def choose_engine(
    requested: str,
    make_world: Callable[[], Any],
    option_sets: Iterable[OptionSet | None],
    observation: Callable[[int], Any] | None = None,
    label: str = "experiment",
) -> dict[str, Any]:
    """Decide which engine runs the task learners; warn on stderr when falling back.

    Args:
        requested: the configured engine (``"compiled"`` or ``"python"``).
        make_world: builds the world (a :class:`~smile_sb3.engine.TabularWorld`) of one task.
        option_sets: every option set the tasks use (``None`` for primitives only).
        observation: ``StateIndexer.observation``, to tabulate network options.
        label: the experiment's name, for the message.

    Returns:
        ``{"requested": ..., "used": "compiled" | "python", "reason": str | None}``.

    Example:
        >>> from smile_sb3.engine import TabularWorld
        >>> from smile_sb3.envs import FourRoomEnv
        >>> choose_engine("compiled", lambda: TabularWorld.from_env(FourRoomEnv(goal=3)), [None])
        {'requested': 'compiled', 'used': 'compiled', 'reason': None}
    """
    check_engine(requested)
    if requested == "python":
        return {"requested": requested, "used": "python", "reason": None}
    from smile_sb3.engine import OptionArrays, WorldDescriptionError

    reason = None
    try:
        world = make_world()
        for opts in option_sets:
            OptionArrays(opts, world.n_observations, world.n_actions, observation)
    except (WorldDescriptionError, TypeError, ValueError) as exc:
        reason = f"{type(exc).__name__}: {exc}"
    if reason is None:
        return {"requested": requested, "used": "compiled", "reason": None}
    print(
        f"{label}: the compiled engine cannot run these tasks ({reason}); falling back to the "
        "Python path (OptionsWrapper + OptionQLearning)",
        file=sys.stderr,
    )
    return {"requested": requested, "used": "python", "reason": reason}
