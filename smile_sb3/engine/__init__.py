"""A compiled (numba) engine for tabular experiments.

The Python learners (:class:`~smile_sb3.OptionQLearning` on an
:class:`~smile_sb3.OptionsWrapper`) are the reference and work on any Gymnasium env; this
engine runs the same learner on a :class:`TabularWorld` (an env that describes itself exactly)
about two orders of magnitude faster, for sweeps.

- :class:`TabularWorld`: ``P[s, a, s']`` (dense or CSR), rewards (per arrival state or
  ``R[s, a, s']``), terminal states, start state or distribution, and the learner's state id
  of each state. :meth:`TabularWorld.from_env` reads an env's ``transition_matrix()`` and
  ``tabular_description()`` (``FourRoomEnv`` and ``PlayworldEnv`` have both).
- :class:`OptionArrays`: an :class:`~smile_sb3.OptionSet` as arrays (policy, initiation,
  termination per state); network options are tabulated.
- :class:`CompiledQLearning`: the learner; :func:`learn_many`: many tasks over a process pool.

Semantics (``shared/LEARNERS.md`` and the shared learner spec): a decision is epsilon-greedy
over the available actions ``A(s)`` (primitives, and options whose initiation set holds ``s``)
with the tie-break rule ``"random"`` (uniform among the tied maxima), ``"primitives"`` (tied
primitives first, then tied options) or ``"first"`` (lowest action id). An option runs
call-and-return; after each primitive step the options on the stack that terminate in the new
state return, innermost first, and the decision ends when none is left, the episode ended
(terminated or truncated: everything stops at once), the top-level option ran
``max_option_steps`` steps, or it is interrupted (``interrupt=True``: in the new state the
option is outside its initiation set, i.e. valued ``-inf``, or valued strictly below the best
available action; only the top-level option is interrupted). Then, with ``intra_option=True``,
every primitive step taken inside the option updates, in order, the primitive (Macro-Q) and
every option whose policy, resolved from scratch through its nested calls, takes that
primitive there; last the SMDP update ``Q(s, o) += alpha [R + gamma^k max_{A(s')} Q(s', .) -
Q(s, o)]`` (no bootstrap when the episode terminated).

Example:
    >>> from smile_sb3.engine import CompiledQLearning, TabularWorld
    >>> from smile_sb3.envs import FourRoomEnv
    >>> model = CompiledQLearning(TabularWorld.from_env(FourRoomEnv(goal=25)), seed=1,
    ...                           step_cap=1000).learn(episodes=50)
    >>> int(model.episode_lengths[-10:].mean()) < int(model.episode_lengths[:10].mean())
    True
"""

from smile_sb3.engine.development import EngineEnv
from smile_sb3.engine.learner import (
    TIE_BREAKS,
    CompiledQLearning,
    EngineTask,
    learn_many,
    warm_up,
)
from smile_sb3.engine.options import OptionArrays
from smile_sb3.engine.sources import StateHook, TabulationError
from smile_sb3.engine.world import TabularWorld, WorldDescriptionError, tabulate

__all__ = [
    "TIE_BREAKS",
    "CompiledQLearning",
    "EngineEnv",
    "EngineTask",
    "OptionArrays",
    "StateHook",
    "TabularWorld",
    "TabulationError",
    "WorldDescriptionError",
    "learn_many",
    "tabulate",
    "warm_up",
]
