"""The Python face of the compiled engine: :class:`CompiledQLearning` and :func:`learn_many`."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from smile_sb3._validation import check_int
from smile_sb3.engine import kernels
from smile_sb3.engine.options import OptionArrays
from smile_sb3.engine.world import TabularWorld
from smile_sb3.options import OptionSet
from smile_sb3.tabular import DEFAULT_MECHANISMS
from smile_sb3.wrappers.options_wrapper import UnavailableOptionError, check_gamma

__all__ = ["TIE_BREAKS", "CompiledQLearning", "EngineTask", "learn_many", "run_kernel", "warm_up"]

TIE_BREAKS = tuple(kernels.TIE_BREAK_CODES)
_NO_VISITS = np.zeros(0, dtype=np.int64)
_NO_LOG = np.zeros((0, 4), dtype=np.int64)
_NO_TAKEN = np.zeros(0, dtype=np.int64)
"""Greedy tie-break rules: ``"random"``, ``"primitives"``, ``"first"`` (see the engine docs)."""


def _rate(x: Any, name: str, lo_open: bool) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a float, got {x!r}")
    v = float(x)
    if not ((0.0 < v <= 1.0) if lo_open else (0.0 <= v <= 1.0)):
        raise ValueError(f"{name} must lie in {'(0, 1]' if lo_open else '[0, 1]'}, got {x!r}")
    return v


def _cap(x: Any, name: str) -> int:
    """An int >= 1, or 0 for ``None`` (the kernel's "no cap")."""
    return check_int(x, name, 1, allow_none=True) or 0


class CompiledQLearning:
    """Tabular SMDP Q-learning over primitives and options, compiled with numba.

    The same learner as ``OptionQLearning`` on ``OptionsWrapper(TimeLimit(env, step_cap),
    options, gamma, max_option_steps)``, run on a :class:`TabularWorld` instead of the env:
    epsilon-greedy over the available actions, the SMDP update of SMILe's Eq. 3, options
    executed call-and-return with nested calls on an explicit stack, and the mechanisms of
    ``shared/LEARNERS.md``: interruption, intra-option (Macro-Q) learning and the tie-break
    rule. On a deterministic world with ``exploration_rate=0`` and ``tie_break="first"`` it
    gives the Python path's per-episode steps and Q table exactly; otherwise the same
    distribution of results (its random numbers are its own: SplitMix64 seeded by ``seed``).

    Args:
        world: the world (dynamics, rewards, terminal states, start).
        options: the options (``None``: primitives only); an :class:`OptionSet` or
            :class:`OptionArrays`.
        learning_rate: alpha in ``(0, 1]``.
        exploration_rate: epsilon in ``[0, 1]``.
        gamma: discount in ``[0, 1)`` (of the learner and of the rewards inside options).
        initial_q: initial value of every ``Q(s, a)``.
        seed: seed of the random numbers (an int >= 0).
        max_option_steps: cap on the primitive steps of one top-level option execution
            (``None``: none), as ``OptionsWrapper``'s.
        step_cap: primitive steps per episode before truncation (``None``: none), as a
            ``TimeLimit`` inside the wrapper; truncation bootstraps, termination does not.
        interrupt: interrupt a running option where it is valued below the best available
            action, or outside its initiation set (Sutton, Precup & Singh 1999, section 5).
        intra_option: also learn from every primitive step inside an option: Macro-Q for the
            primitive, intra-option Q-learning for every option whose policy takes it.
        tie_break: ``"random"`` (uniform among tied maxima), ``"primitives"`` (tied primitives
            first) or ``"first"`` (the lowest action id).

    The mechanisms' defaults are ``OptionQLearning``'s (``smile_sb3.tabular.DEFAULT_MECHANISMS``);
    ``**smile_sb3.tabular.PAPER_LITERAL`` gives the paper's learner.

    Example:
        >>> from smile_sb3.envs import FourRoomEnv
        >>> world = TabularWorld.from_env(FourRoomEnv(goal=103))
        >>> model = CompiledQLearning(world, seed=0, step_cap=1000).learn(episodes=20)
        >>> len(model.episode_lengths), model.q_table.shape
        (20, (104, 4))
    """

    def __init__(
        self,
        world: TabularWorld,
        options: OptionSet | OptionArrays | None = None,
        learning_rate: float = 0.6,
        exploration_rate: float = 0.2,
        gamma: float = 0.95,
        initial_q: float = 0.0,
        seed: int = 0,
        max_option_steps: int | None = 1000,
        step_cap: int | None = None,
        interrupt: bool = DEFAULT_MECHANISMS["interrupt"],
        intra_option: bool = DEFAULT_MECHANISMS["intra_option"],
        tie_break: str = DEFAULT_MECHANISMS["tie_break"],
    ) -> None:
        if not isinstance(world, TabularWorld):
            raise TypeError(f"world must be a TabularWorld, got {type(world).__name__}")
        if isinstance(options, OptionArrays):
            arrays = options
        elif options is None or isinstance(options, OptionSet):
            arrays = OptionArrays(options, world.n_observations, world.n_actions)
        else:
            raise TypeError(
                f"options must be an OptionSet, OptionArrays or None, got {type(options).__name__}"
            )
        if arrays.n_primitive != world.n_actions or arrays.n_states != world.n_observations:
            raise ValueError(
                f"options for {arrays.n_primitive} primitives over {arrays.n_states} states do "
                f"not fit a world with {world.n_actions} actions and {world.n_observations} "
                "observation ids"
            )
        if tie_break not in kernels.TIE_BREAK_CODES:
            raise ValueError(f"tie_break must be one of {list(TIE_BREAKS)}, got {tie_break!r}")
        for name, flag in (("interrupt", interrupt), ("intra_option", intra_option)):
            if not isinstance(flag, (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {flag!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be an int >= 0, got {seed!r}")
        self.world = world
        self.options = arrays
        self.learning_rate = _rate(learning_rate, "learning_rate", lo_open=True)
        self.exploration_rate = _rate(exploration_rate, "exploration_rate", lo_open=False)
        self.gamma = check_gamma(gamma)
        self.initial_q = float(initial_q)
        self.seed = int(seed)
        self.max_option_steps = max_option_steps
        self.step_cap = step_cap
        self._max_opt = _cap(max_option_steps, "max_option_steps")
        self._step_cap = _cap(step_cap, "step_cap")
        self.interrupt = bool(interrupt)
        self.intra_option = bool(intra_option)
        self.tie_break = tie_break
        self._q = np.full((world.n_observations, arrays.n_actions), self.initial_q)
        self._rng = kernels.seed_state(self.seed)
        self._interrupt_at = np.zeros(world.n_observations, dtype=bool)
        self._lengths: list[np.ndarray] = []
        self._decisions: list[np.ndarray] = []
        self._terminated: list[np.ndarray] = []
        self.num_episodes = 0

    # --- accessors -----------------------------------------------------------------------
    @property
    def q_table(self) -> np.ndarray:
        """``Q`` as an ``(n_states, n_actions)`` array (a copy; assign to replace it)."""
        return self._q.copy()

    @q_table.setter
    def q_table(self, value: np.ndarray) -> None:
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape != self._q.shape:
            raise ValueError(f"q_table must have shape {self._q.shape}, got {arr.shape}")
        self._q = np.ascontiguousarray(arr).copy()

    @property
    def episode_lengths(self) -> np.ndarray:
        """Primitive steps of every episode so far."""
        return _cat(self._lengths, np.int64)

    @property
    def episode_decisions(self) -> np.ndarray:
        """Decisions (primitive actions and option executions) of every episode so far."""
        return _cat(self._decisions, np.int64)

    @property
    def episode_terminated(self) -> np.ndarray:
        """Whether each episode terminated (``False``: truncated by ``step_cap``)."""
        return _cat(self._terminated, bool)

    @property
    def num_primitive_steps(self) -> int:
        """Primitive steps over all episodes."""
        return int(sum(int(x.sum()) for x in self._lengths))

    @property
    def num_timesteps(self) -> int:
        """Decisions over all episodes (SB3's ``num_timesteps`` of ``OptionQLearning``)."""
        return int(sum(int(x.sum()) for x in self._decisions))

    def set_world(self, world: TabularWorld) -> None:
        """Switch the task (e.g. another reward); Q, the random state and the counts carry on."""
        if not isinstance(world, TabularWorld):
            raise TypeError(f"world must be a TabularWorld, got {type(world).__name__}")
        if (world.n_actions, world.n_observations) != (
            self.world.n_actions,
            self.world.n_observations,
        ):
            raise ValueError(
                "the new world must have the same actions and observation ids as the old one"
            )
        self.world = world

    def set_interrupt_states(self, states: Iterable[int] | None) -> None:
        """Stop any running option on arrival in one of ``states`` (as the wrapper's)."""
        mask = np.zeros(self.world.n_observations, dtype=bool)
        for s in states or ():
            mask[int(s)] = True
        self._interrupt_at = mask

    # --- learning ------------------------------------------------------------------------
    def learn(self, episodes: int) -> CompiledQLearning:
        """Learn for ``episodes`` more episodes (each from a fresh start state).

        Returns:
            self

        Raises:
            UnavailableOptionError: an option called another option outside its initiation
                set (as ``OptionsWrapper`` raises).
        """
        n = cast(int, check_int(episodes, "episodes", 1))  # never None without allow_none
        lengths, decisions, terminated, _ = run_kernel(
            self.world,
            self.options,
            self._q,
            self._rng,
            n,
            alpha=self.learning_rate,
            eps=self.exploration_rate,
            gamma=self.gamma,
            max_opt=self._max_opt,
            step_cap=self._step_cap,
            interrupt_at=self._interrupt_at,
            interrupt=self.interrupt,
            intra=self.intra_option,
            tie=self.tie_break,
        )
        self._lengths.append(lengths)
        self._decisions.append(decisions)
        self._terminated.append(terminated)
        self.num_episodes += n
        return self


def run_kernel(
    world: TabularWorld,
    arrays: OptionArrays,
    q: np.ndarray,
    rng: np.ndarray,
    episodes: int,
    *,
    alpha: float,
    eps: float,
    gamma: float,
    max_opt: int,
    step_cap: int,
    interrupt_at: np.ndarray,
    interrupt: bool,
    intra: bool,
    tie: str,
    learn: bool = True,
    decision_cap: int = 0,
    subgoal: int = -1,
    intrinsic: float = 0.0,
    walk_max: int = 0,
    visits: np.ndarray = _NO_VISITS,
    log: np.ndarray = _NO_LOG,
    taken: np.ndarray = _NO_TAKEN,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One call of :func:`smile_sb3.engine.kernels.run_episodes` (``q`` and ``rng`` updated in
    place; ``max_opt`` and ``step_cap`` 0 for none; the development arguments as the kernel
    documents them, their defaults a task's).

    Returns:
        per episode the primitive steps, the decisions, whether it terminated; and the kernel's
        totals (walk steps, episodes that reached the subgoal, decisions logged).

    Raises:
        UnavailableOptionError: an option called another option outside its initiation set.
    """
    lengths = np.zeros(episodes, dtype=np.int64)
    decisions = np.zeros(episodes, dtype=np.int64)
    terminated = np.zeros(episodes, dtype=bool)
    err = np.zeros(4, dtype=np.int64)
    totals = np.zeros(3, dtype=np.int64)
    kernels.run_episodes(
        world.indptr,
        world.next_state,
        world.cum,
        world.reward,
        world.entry_terminal,
        world.start_states,
        world.start_cum,
        world.observation_ids,
        arrays.availability,
        arrays.policy,
        arrays.termination,
        arrays.resolved,
        interrupt_at,
        world.n_actions,
        q,
        rng,
        episodes,
        alpha,
        eps,
        gamma,
        max_opt,
        step_cap,
        interrupt,
        intra,
        kernels.TIE_BREAK_CODES[tie],
        learn,
        decision_cap,
        subgoal,
        intrinsic,
        walk_max,
        visits,
        log,
        taken,
        lengths,
        decisions,
        terminated,
        err,
        totals,
    )
    if err[0] == kernels.ERR_UNAVAILABLE_CALL:
        raise UnavailableOptionError(
            f"option {err[1]} called option {err[2]} in state {err[3]}, outside its "
            "initiation set: the option's policy does not respect the masks"
        )
    return lengths, decisions, terminated, totals


def _cat(parts: Sequence[np.ndarray], dtype: Any) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(0, dtype=dtype)


# --- sweeps --------------------------------------------------------------------------------------
@dataclass
class EngineTask:
    """One learning task of a sweep: a world, options, a seed, episodes and learner settings.

    ``kwargs`` are :class:`CompiledQLearning` keyword arguments (``learning_rate``, ...).
    """

    world: TabularWorld
    options: OptionSet | OptionArrays | None
    seed: int
    episodes: int
    kwargs: dict[str, Any] = field(default_factory=dict)


def _run_engine_task(task: EngineTask) -> dict[str, Any]:
    model = CompiledQLearning(task.world, task.options, seed=task.seed, **task.kwargs)
    model.learn(task.episodes)
    return {
        "lengths": model.episode_lengths,
        "decisions": model.episode_decisions,
        "terminated": model.episode_terminated,
        "q_table": model.q_table,
    }


def learn_many(
    tasks: Sequence[EngineTask], jobs: int = 1, progress: bool = False
) -> list[dict[str, Any]]:
    """Run many independent tasks, in a process pool when ``jobs > 1``; results in task order.

    Each task is seeded by its own ``seed``, so the results do not depend on ``jobs``.

    Returns:
        per task: ``{"lengths", "decisions", "terminated", "q_table"}`` arrays.

    Example:
        >>> from smile_sb3.envs import FourRoomEnv
        >>> w = TabularWorld.from_env(FourRoomEnv(goal=5))
        >>> tasks = [EngineTask(w, None, seed=s, episodes=3, kwargs={"step_cap": 50})
        ...          for s in range(2)]
        >>> [r["lengths"].shape for r in learn_many(tasks)]
        [(3,), (3,)]
    """
    from concurrent.futures import ProcessPoolExecutor

    from tqdm.auto import tqdm

    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise ValueError(f"jobs must be an int >= 1, got {jobs!r}")
    tasks = list(tasks)
    if jobs == 1 or len(tasks) <= 1:
        return [_run_engine_task(t) for t in tqdm(tasks, disable=not progress)]
    warm_up()  # compile (or load the cache) once, before the workers start
    with ProcessPoolExecutor(max_workers=min(int(jobs), len(tasks))) as pool:
        chunk = max(1, len(tasks) // (8 * int(jobs)))
        results = pool.map(_run_engine_task, tasks, chunksize=chunk)
        return list(tqdm(results, total=len(tasks), disable=not progress))


def warm_up() -> float:
    """Compile (or load from the on-disk cache) the kernels; return the seconds it took.

    Called before a process pool starts, so that the workers find the cache filled.

    Example:
        >>> warm_up() >= 0.0
        True
    """
    import time

    t0 = time.perf_counter()
    P = np.ones((2, 1, 2)) / 2
    world = TabularWorld(P, [0.0, 1.0], [1], 0)
    CompiledQLearning(world, None, step_cap=5).learn(1)
    return time.perf_counter() - t0
