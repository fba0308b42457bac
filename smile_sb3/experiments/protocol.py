"""The one protocol under every experiment: develop option sets, run goal tasks, in task order.

Read top-down:

1. *Development* (:func:`develop`): for a world and a development seed, an option set of
   SMILe (:func:`develop_smile`, any subgoal rule of :mod:`smile_sb3.discovery` through
   ``subgoal_rule``) or of the Random baseline (:func:`develop_random`: options to random goal
   states, learned with SMILe's acquisition in sequence). Each returns a JSON-able record with
   the option file's bytes (hex).
2. *Goal tasks* (:func:`run_goal_tasks`): option sets x goals x development seeds, each a fresh
   task learner from scratch (:func:`learn_goal` on the Python path, :func:`learn_goal_compiled`
   on the compiled engine, which :func:`task_engine` chooses), seeded from ``(seed, KEY_TASK,
   dev, goal index, method index)``; the results come back in task order.
3. *Analysis* (:func:`diffusion_of`): the exact diffusion time of option sets.

The world is the Four-Room map ``cfg.map`` (a generated map ``family:seed`` included), or a
MiniGrid world written ``minigrid:<env id>[@<layout seed>]``
(:mod:`~smile_sb3.experiments.worlds`): its goals are cells ``(x, y)``, its tasks MiniGrid's
own (the step cap MiniGrid's ``max_steps``), its diffusion times over the reachable states.

Everything here takes :class:`~smile_sb3.experiments.settings.ProtocolSettings` (any
experiment's config that composes them), never an experiment's config class.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments.analysis import diffusion_times
from smile_sb3.experiments.runner import Backend, task_seed
from smile_sb3.experiments.settings import (
    KEY_DEV_RANDOM,
    KEY_DEV_SMILE,
    KEY_GOALS,
    KEY_RANDOM_SUBGOALS,
    KEY_REACQUIRE,
    KEY_TASK,
    ProtocolSettings,
    check_engine,
    check_jobs,
    learner_arguments,
)
from smile_sb3.experiments.worlds import minigrid_map
from smile_sb3.options import OptionSet
from smile_sb3.smile import SMILe
from smile_sb3.tabular import OptionQLearning
from smile_sb3.wrappers.options_wrapper import OptionsWrapper

__all__ = [
    "GoalTask",
    "acquire_in_sequence",
    "apply_initiation",
    "choose_engine",
    "compiled_task",
    "develop",
    "develop_random",
    "develop_smile",
    "development_engines",
    "development_steps",
    "diffusion_of",
    "draw_goals",
    "goal_world",
    "goals_and_engines",
    "learn_goal",
    "learn_goal_compiled",
    "phase_engines",
    "run_goal_tasks",
    "task_engine",
    "uniform_start_world",
]


# --- the engine ----------------------------------------------------------------------------------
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


def task_engine(
    requested: str, cfg: ProtocolSettings, option_sets: Iterable[str], label: str
) -> dict[str, Any]:
    """:func:`choose_engine` for the Four-Room goal tasks of ``cfg`` with the option sets
    ``option_sets`` (option files' bytes, hex)."""
    return choose_engine(
        requested,
        lambda: goal_world(cfg, None),
        [OptionSet.from_bytes(bytes.fromhex(h)) for h in option_sets],
        label=label,
    )


def goals_and_engines(
    requested: str, cfgs: Mapping[str, ProtocolSettings], sets: Mapping[Any, str], label: str
) -> tuple[dict[str, list[int]], dict[str, dict[str, Any]]]:
    """Per map of ``cfgs`` (map -> its settings): the goal states (:func:`draw_goals`) and the
    engine (:func:`task_engine`) of its tasks with the option sets of ``sets`` whose key starts
    with the map's name."""
    goals = {m: draw_goals(c).tolist() for m, c in cfgs.items()}
    engines = {
        m: task_engine(requested, c, [v for k, v in sets.items() if k[0] == m], f"{label} ({m})")
        for m, c in cfgs.items()
    }
    return goals, engines


# --- development ---------------------------------------------------------------------------------
class _UniformStart(gym.Wrapper[Any, Any, Any, Any]):
    """Each reset starts in a uniformly random free cell (seeded by ``reset(seed=...)``)."""

    def __init__(self, env: FourRoomEnv) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(0)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        start = int(self._rng.integers(self.env.unwrapped.n_states))  # type: ignore[attr-defined]
        return self.env.reset(seed=seed, options={**(options or {}), "start": start})


def dev_env(cfg: ProtocolSettings, uniform_start: bool = False) -> gym.Env[Any, Any]:
    world = minigrid_map(cfg.map)
    if world is not None:
        if uniform_start:
            raise ValueError(
                f"acquisition_start='uniform' is for Four-Room maps, not the MiniGrid world "
                f"{cfg.map!r}"
            )
        return world.dev_env(cfg)  # type: ignore[no-any-return]
    base = FourRoomEnv(cfg.map, cfg.failure_prob)
    env: gym.Env[Any, Any] = _UniformStart(base) if uniform_start else base
    return TimeLimit(env, cfg.dev_episode_steps)


def uniform_start_world(cfg: ProtocolSettings) -> Any:
    """The compiled engine's world of ``dev_env(cfg, uniform_start=True)``: the task-free
    Four-Room with every episode starting in a uniformly random free cell (as ``_UniformStart``).

    Example:
        >>> w = uniform_start_world(ProtocolSettings(map="10x10"))
        >>> len(w.start_states) == w.n_states, float(w.start.min()) == 1 / w.n_states
        (True, True)
    """
    from smile_sb3.engine import TabularWorld

    world = TabularWorld.from_env(FourRoomEnv(cfg.map, cfg.failure_prob))
    return world.with_start(np.full(world.n_states, 1.0 / world.n_states))


def acquire_in_sequence(
    cfg: ProtocolSettings, subgoals: list[int], key: int, dev: int
) -> tuple[SMILe, int]:
    """Learn one option per subgoal with ``SMILe.acquire``, each added before the next.

    With ``cfg.acquisition_start == "uniform"`` the episodes start in a uniformly random free
    cell: on the Python path through the ``_UniformStart`` wrapper, on the compiled engine from
    :func:`uniform_start_world` (the engine does not run an unknown wrapper; it is given the
    world instead)."""
    from smile_sb3.smile import IterationRecord

    kw = cfg.smile_arguments()
    uniform = cfg.acquisition_start == "uniform"
    if uniform and kw.get("engine") != "python" and kw.get("world") is None:
        kw["world"] = uniform_start_world(cfg)
    agent = SMILe(dev_env(cfg, uniform_start=uniform), seed=task_seed(cfg.seed, key, dev), **kw)
    steps = 0
    for k, sg in enumerate(subgoals):
        rec = IterationRecord(iteration=k, subgoal=int(sg))
        opt = agent.acquire(int(sg), task_seed(cfg.seed, key, dev, k + 1), rec)
        agent.options.add(opt)
        agent.records.append(rec)
        steps += rec.steps.get("acquisition_primitive", 0)
    return agent, steps


def free_goals(cfg: ProtocolSettings, env: FourRoomEnv) -> np.ndarray:
    states = np.arange(env.n_states)
    if cfg.goal_set == "nonstart":
        states = states[states != env.start_state]
    return states


def draw_goals(cfg: ProtocolSettings) -> np.ndarray:
    """The task goals: ``cfg.goals`` states drawn uniformly (with replacement) from the goal set.

    On a MiniGrid world the goals are cells ``(x, y)`` drawn the same way from its
    ``free_cells()`` (``goal_set="nonstart"``: the start cell is never one).

    Returns:
        int array of shape ``(cfg.goals,)`` (MiniGrid: ``(cfg.goals, 2)``, ``(x, y)`` rows).
    """
    rng = np.random.default_rng(task_seed(cfg.seed, KEY_GOALS))
    world = minigrid_map(cfg.map)
    if world is not None:
        cells = np.asarray(world.goal_cells(), dtype=np.int64)
        return cells[rng.choice(len(cells), size=cfg.goals, replace=True)]
    env = FourRoomEnv(cfg.map, cfg.failure_prob)
    return rng.choice(free_goals(cfg, env), size=cfg.goals, replace=True).astype(np.int64)


def develop_smile(cfg: ProtocolSettings, dev: int, until_flat: bool = False) -> dict[str, Any]:
    """SMILe development run ``dev``: ``cfg.skills`` options on the task-free Four-Room.

    With ``until_flat=True`` SMILe develops until its interest function flattens, at most
    ``cfg.skills`` options (``SMILe.develop(None, max_skills=cfg.skills)``).

    Returns:
        a JSON-able dict: ``subgoals``, per-iteration ``records`` summary, development
        primitive steps, and ``options`` (the option file's bytes, hex-encoded).
    """
    agent = SMILe(
        dev_env(cfg), seed=task_seed(cfg.seed, KEY_DEV_SMILE, dev), **cfg.smile_arguments()
    )
    if until_flat:
        options = agent.develop(None, max_skills=cfg.skills)
    else:
        options = agent.develop(cfg.skills)
    steps = development_steps(agent.records)
    agents = [agent]
    if cfg.acquisition_start == "uniform":  # keep the subgoals, re-learn the options
        again, more = acquire_in_sequence(cfg, options.subgoals, KEY_REACQUIRE, dev)
        options = again.options
        steps += more
        agents.append(again)
    repeated = [r.repeated_babbling for r in agent.records]
    return _record_of(dev, agents, apply_initiation(cfg, options), agent.flattened, steps, repeated)


def development_steps(records: Iterable[Any]) -> int:
    """The primitive steps of SMILe's babbling and acquisition in ``records``."""
    return sum(
        int(r.steps.get("babbling_primitive", 0)) + int(r.steps.get("acquisition_primitive", 0))
        for r in records
    )


def _record_of(
    dev: int,
    agents: Sequence[SMILe],
    options: OptionSet,
    flattened: bool,
    steps: int,
    repeated_babbling: list[int],
) -> dict[str, Any]:
    """The record of one development run (see :func:`develop_smile`)."""
    return {
        "dev": dev,
        "seed": agents[0].seed,
        "subgoals": options.subgoals,
        "initiation_sizes": [int(o.initiation.sum()) for o in options],
        "flattened": flattened,
        "primitive_steps": int(steps),
        "repeated_babbling": repeated_babbling,
        "engines": phase_engines(agents),
        "options": options.to_bytes().hex(),
    }


def phase_engines(agents: Sequence[SMILe]) -> dict[str, Any]:
    """Where the phases of the SMILe agents of one development run ran: per phase
    (``babbling``, ``acquisition``) ``"compiled"``, ``"python"`` or ``"mixed"`` (from their
    records' ``engines``; a phase that never ran is left out), and ``reason``: why a phase ran
    on the Python path under ``engine="auto"`` (``SMILe.engine_reason``; ``None``: none did).

    Example:
        >>> from smile_sb3.smile import IterationRecord
        >>> a = SMILe(FourRoomEnv(), seed=0, engine="python")
        >>> a.records = [IterationRecord(0, engines={"babbling": "python"})]
        >>> phase_engines([a])
        {'babbling': 'python', 'reason': None}
    """
    out: dict[str, Any] = _merged(p for a in agents for r in a.records for p in r.engines.items())
    out["reason"] = next((a.engine_reason for a in agents if a.engine_reason), None)
    return out


def _merged(pairs: Iterable[tuple[str, str]]) -> dict[str, str]:
    """Per phase of the ``(phase, engine)`` pairs: its one engine, or ``"mixed"``."""
    used: dict[str, set[str]] = {}
    for phase, eng in pairs:
        used.setdefault(phase, set()).add(eng)
    return {p: next(iter(e)) if len(e) == 1 else "mixed" for p, e in sorted(used.items())}


def development_engines(
    requested: str, runs: Iterable[Mapping[str, Any]], label: str | None = None
) -> dict[str, Any]:
    """The development stage's engine for ``results.json``: ``requested`` (the experiment's
    ``engine``), ``used`` (``"compiled"`` or ``"python"`` where every phase of every run in
    ``runs`` ran there, ``"mixed"`` otherwise), ``phases`` (per phase, the same over the runs)
    and ``reason`` (the first run's reason for the Python path, ``None``: none).

    Args:
        requested: ``"compiled"`` or ``"python"``.
        runs: the records of :func:`develop` (their ``engines``, :func:`phase_engines`).
        label: the experiment's name: where ``"compiled"`` was requested and a phase ran on
            the Python path, say so on stderr (as :func:`choose_engine` does for the tasks).

    Example:
        >>> development_engines("compiled", [{"engines": {"babbling": "compiled",
        ...     "acquisition": "compiled", "reason": None}}])
        {'requested': 'compiled', 'used': 'compiled', 'phases': {'acquisition': 'compiled', \
'babbling': 'compiled'}, 'reason': None}
    """
    runs = list(runs)
    phases = _merged(p for run in runs for p in run["engines"].items() if p[0] != "reason")
    reason = next((r["engines"]["reason"] for r in runs if r["engines"].get("reason")), None)
    values = set(phases.values())
    result = {
        "requested": check_engine(requested),
        "used": values.pop() if len(values) == 1 else ("mixed" if values else None),
        "phases": phases,
        "reason": reason,
    }
    if label is not None and requested == "compiled" and result["used"] != "compiled":
        print(
            f"{label}: development ran (partly) on the Python path ({result['phases']}): {reason}",
            file=sys.stderr,
        )
    return result


def develop_random(cfg: ProtocolSettings, dev: int) -> dict[str, Any]:
    """Random baseline ``dev``: options to ``cfg.skills`` distinct random goal states.

    Each option is learned with ``SMILe.acquire`` (the same acquisition procedure, budget and
    initiation-set rule as SMILe's) and added before the next one is learned, so that later
    options may call earlier ones. Subgoals are drawn from the task goal set.

    Returns:
        the same keys as :func:`develop_smile`.

    Raises:
        ValueError: ``cfg.map`` is a MiniGrid world (its subgoals would be states, not goal
            cells; compare's ``random`` subgoal rule is the random baseline there).
    """
    if minigrid_map(cfg.map) is not None:
        raise ValueError(
            f"the Random baseline of Table 1 (develop_random) runs on Four-Room maps, not the "
            f"MiniGrid world {cfg.map!r}: use the subgoal rule 'random' (reproduce compare)"
        )
    env = FourRoomEnv(cfg.map, cfg.failure_prob)
    rng = np.random.default_rng(task_seed(cfg.seed, KEY_RANDOM_SUBGOALS, dev))
    subgoals = rng.choice(free_goals(cfg, env), size=cfg.skills, replace=False)
    agent, steps = acquire_in_sequence(cfg, subgoals.tolist(), KEY_DEV_RANDOM, dev)
    return _record_of(dev, [agent], apply_initiation(cfg, agent.options), False, steps, [])


def apply_initiation(cfg: ProtocolSettings, options: OptionSet) -> OptionSet:
    """With ``cfg.initiation == "all"``, let every option start anywhere but at its subgoal."""
    if cfg.initiation == "all":
        for o in options:
            o.initiation = np.ones(o.n_states, dtype=bool)
            o.initiation[o.subgoal] = False
    return options


def develop(task: tuple[str, ProtocolSettings, int, bool]) -> dict[str, Any]:
    """One development task ``(kind, settings, dev, until_flat)``: :func:`develop_smile`
    (``kind == "smile"``) or :func:`develop_random`."""
    kind, cfg, dev, flat = task
    if kind == "smile":
        return develop_smile(cfg, dev, until_flat=flat)
    return develop_random(cfg, dev)


# --- goal tasks ----------------------------------------------------------------------------------
def learn_goal(
    cfg: ProtocolSettings, options: OptionSet | None, goal: Any, seed: int
) -> dict[str, Any]:
    """One task: Q-learning from scratch for ``cfg.episodes`` episodes towards ``goal``.

    Returns:
        ``{"steps": total primitive steps, "lengths": primitive steps per episode,
        "truncated": episodes cut by the step cap, "decisions": total decisions}``.
    """
    world = minigrid_map(cfg.map)
    inner: Any
    if world is not None:  # MiniGrid's own max_steps is the step cap
        inner = world.task_env(cfg, goal)
    else:
        base = FourRoomEnv(cfg.map, cfg.failure_prob, goal=int(goal))
        inner = TimeLimit(base, cfg.step_cap) if cfg.step_cap > 0 else base
    env = OptionsWrapper(inner, options, gamma=cfg.gamma, max_option_steps=cfg.option_cap)
    model = OptionQLearning(env, **learner_arguments(cfg, seed))
    model.learn(2**62, max_episodes=cfg.episodes, log_interval=0)
    return _record(cfg, model, list(model.episode_lengths))


def _record(cfg: ProtocolSettings, model: Any, lengths: list[int]) -> dict[str, Any]:
    cap = cfg.step_cap
    return {
        "steps": int(model.num_primitive_steps),
        "lengths": lengths,
        "truncated": sum(1 for x in lengths if cap > 0 and x >= cap),
        "decisions": int(model.num_timesteps),
    }


def goal_world(cfg: ProtocolSettings, goal: Any) -> Any:
    """The :class:`~smile_sb3.engine.TabularWorld` of the task with ``goal`` (``None``: none;
    on a MiniGrid world a cell ``(x, y)``)."""
    from smile_sb3.engine import TabularWorld

    world = minigrid_map(cfg.map)
    if world is not None:
        base = world.base_world(cfg)
        return base if goal is None else world.goal_world(cfg, base, goal)

    return TabularWorld.from_env(FourRoomEnv(cfg.map, cfg.failure_prob, goal=goal))


def compiled_task(
    cache: dict[str, Any], cfg: ProtocolSettings, key: Any, options: OptionSet | None, goal: Any
) -> tuple[Any, Any]:
    """The world of the task with ``goal`` and the option arrays of ``options`` on the compiled
    engine, cached in a worker's ``cache``: one base world per map (its dynamics), the arrays
    per ``key`` (an option set's name), one world per ``(map, goal)`` (the base, rewarded at
    ``goal``).

    Returns:
        ``(world, arrays)`` for :func:`learn_goal_compiled`.

    Example:
        >>> cache: dict = {}
        >>> world, arrays = compiled_task(cache, ProtocolSettings(map="10x10"), "q", None, 5)
        >>> compiled_task(cache, ProtocolSettings(map="10x10"), "q", None, 5)[0] is world
        True
    """
    from smile_sb3.engine import OptionArrays

    def cached(kind: str, k: Any, make: Callable[[], Any]) -> Any:
        table = cache.setdefault(kind, {})
        if k not in table:
            table[k] = make()
        return table[k]

    base = cached("bases", cfg.map, lambda: goal_world(cfg, None))
    arrays = cached(
        "arrays", key, lambda: OptionArrays(options, base.n_observations, base.n_actions)
    )
    mg = minigrid_map(cfg.map)
    if mg is not None:  # the base (tabulated once) with the goal cell's task
        cell = (int(goal[0]), int(goal[1]))
        world = cached("worlds", (cfg.map, cell), lambda: mg.goal_world(cfg, base, cell))
        return world, arrays
    world = cached(
        "worlds",
        (cfg.map, goal),
        lambda: base.with_env_task(FourRoomEnv(cfg.map, cfg.failure_prob, goal=goal)),
    )
    return world, arrays


def learn_goal_compiled(
    cfg: ProtocolSettings, options: Any, world: Any, seed: int
) -> dict[str, Any]:
    """:func:`learn_goal` on the compiled engine: the same task, the same returned keys.

    Args:
        cfg: the configuration.
        options: the :class:`~smile_sb3.engine.OptionArrays` (or ``OptionSet`` / ``None``).
        world: the task's :class:`~smile_sb3.engine.TabularWorld` (its goal).
        seed: the task's seed.
    """
    from smile_sb3.engine import CompiledQLearning

    model = CompiledQLearning(
        world,
        options,
        max_option_steps=cfg.option_cap,
        step_cap=cfg.step_cap or None,
        **learner_arguments(cfg, seed),
    )
    model.learn(cfg.episodes)
    return _record(cfg, model, model.episode_lengths.tolist())


GoalTask = tuple[ProtocolSettings, Hashable, int, int, int]
"""``(settings, option-set key or None, goal index, development seed, method index)``."""

_WORKER: dict[str, Any] = {}
_KEEP: dict[str, Callable[[dict[str, Any]], Any]] = {
    "all": lambda r: r,
    "steps": lambda r: int(r["steps"]),
    "parts": lambda r: (
        int(r["steps"]),
        int(r["lengths"][0]),
        int(sum(r["lengths"][1:10])),
        int(sum(r["lengths"][-10:])),
    ),
}
"""What a goal task sends back: its whole record, its total steps, or ``(steps, episode 1, sum
of episodes 2-10, sum of the last 10 episodes)``."""


def _install(
    sets: Mapping[Any, str], goals: dict[str, list[int]], engines: dict[str, str], keep: str
) -> None:
    """Install the shared read-only data of the task workers (once per process)."""
    _WORKER.clear()
    _WORKER["sets"] = {k: OptionSet.from_bytes(bytes.fromhex(v), str(k)) for k, v in sets.items()}
    _WORKER.update(goals=goals, engines=engines, keep=_KEEP[keep])


def _goal_batch(batch: list[GoalTask]) -> list[Any]:
    out = []
    for cfg, key, gi, dev, mi in batch:
        seed = task_seed(cfg.seed, KEY_TASK, dev, gi, mi)
        raw = _WORKER["goals"][cfg.map][gi]
        goal = int(raw) if np.ndim(raw) == 0 else (int(raw[0]), int(raw[1]))  # MiniGrid: a cell
        options = None if key is None else _WORKER["sets"][key]
        if _WORKER["engines"][cfg.map] == "compiled":
            world, arrays = compiled_task(_WORKER, cfg, (cfg.map, key), options, goal)
            res = learn_goal_compiled(cfg, arrays, world, seed)
        else:
            res = learn_goal(cfg, options, goal, seed)
        out.append(_WORKER["keep"](res))
    return out


def run_goal_tasks(
    backend: Backend,
    tasks: Sequence[GoalTask],
    sets: Mapping[Any, str],
    goals: dict[str, list[int]],
    engines: dict[str, str],
    *,
    keep: str = "all",
    desc: str = "tasks",
) -> list[Any]:
    """Run the goal tasks on ``backend``; their results (``keep``) in task order.

    Args:
        backend: where they run (a local process pool or Ray).
        tasks: ``(settings, set key, goal index, dev, method index)``; a key ``None`` is
            primitives only.
        sets: the option files' bytes (hex) of every key the tasks name.
        goals: the goal states of each map (a MiniGrid world's: cells ``[x, y]``).
        engines: ``"compiled"`` or ``"python"`` per map (:func:`task_engine`).
        keep: ``"all"`` (``learn_goal``'s dict), ``"steps"`` or ``"parts"``.
        desc: progress bar label.
    """
    if "compiled" in engines.values():
        from smile_sb3.engine import warm_up

        warm_up()  # compile once (or load the cache) before the workers start
    size = max(1, min(256, len(tasks) // (8 * check_jobs(backend.jobs))))
    batches = [list(tasks[i : i + size]) for i in range(0, len(tasks), size)]
    done = backend.map(
        _goal_batch,
        batches,
        initializer=_install,
        initargs=(sets, goals, engines, keep),
        desc=desc,
        chunksize=1,
    )
    return [r for b in done for r in b]


# --- analysis ------------------------------------------------------------------------------------
def diffusion_of(
    cfg: ProtocolSettings, option_sets: Sequence[str | None], backend: Backend | None = None
) -> list[dict[str, float]]:
    """The exact diffusion times (:func:`~smile_sb3.experiments.analysis.diffusion_times`) of
    each option set (bytes as hex; ``None``: primitives only) on ``cfg``'s Four-Room, in order;
    one option set per task on ``backend`` (its workers) where given, else in this process (the
    same computation either way). On a MiniGrid world: over the states reachable from its
    start (:meth:`~smile_sb3.experiments.worlds.MiniGridWorld.transition_tensor`)."""
    tasks = [(cfg, h) for h in option_sets]
    if backend is None:
        return [_diffusion_task(t) for t in tasks]
    return backend.map(_diffusion_task, tasks, desc="diffusion", chunksize=1)


def _diffusion_task(task: tuple[ProtocolSettings, str | None]) -> dict[str, float]:
    cfg, h = task
    world = minigrid_map(cfg.map)
    if world is not None:
        P, states = world.transition_tensor(cfg)
        options = None if h is None else OptionSet.from_bytes(bytes.fromhex(h))
        return diffusion_times(P, options, cfg.option_cap, states=states)
    P = FourRoomEnv(cfg.map, cfg.failure_prob).transition_matrix()
    options = None if h is None else OptionSet.from_bytes(bytes.fromhex(h))
    return diffusion_times(P, options, cfg.option_cap)
