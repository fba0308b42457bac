"""The Python face of the compiled engine (smile_sb3/engine/learner.py): the behaviour its
docstrings state, on a three-state chain (found unchecked by mutation testing:
benchmarks/mutation.py, module ``engine_learner``)."""

from __future__ import annotations

import concurrent.futures
from typing import Any

import numpy as np
import pytest

from smile_sb3 import Option, OptionSet
from smile_sb3.engine import CompiledQLearning, EngineTask, TabularWorld, learn_many
from smile_sb3.engine.learner import warm_up


def _chain(goal_reward: float = 1.0) -> TabularWorld:
    """States 0 - 1 - 2, actions left (0) and right (1), deterministic; 2 is terminal."""
    P = np.zeros((3, 2, 3))
    for s in range(3):
        P[s, 0, max(s - 1, 0)] = 1.0
        P[s, 1, min(s + 1, 2)] = 1.0
    return TabularWorld(P, [0.0, 0.0, goal_reward], [2], 0)


def _right_option() -> OptionSet:
    """One option: go right from 0 or 1 until state 2."""
    opts = OptionSet(2, 3)
    opts.add(Option(np.ones(3, dtype=np.int64), 2, np.array([True, True, False]), n_actions=2))
    return opts


def _tasks(n: int) -> list[EngineTask]:
    kw = {"step_cap": 20, "exploration_rate": 0.5, "initial_q": 0.5}
    return [
        EngineTask(_chain(), _right_option() if i % 2 else None, seed=i, episodes=3, kwargs=kw)
        for i in range(n)
    ]


def _direct(task: EngineTask) -> dict[str, np.ndarray]:
    m = CompiledQLearning(task.world, task.options, seed=task.seed, **task.kwargs)
    m.learn(task.episodes)
    return {
        "lengths": m.episode_lengths,
        "decisions": m.episode_decisions,
        "terminated": m.episode_terminated,
        "q_table": m.q_table,
    }


def _assert_results(results: list[dict[str, Any]], tasks: list[EngineTask]) -> None:
    assert len(results) == len(tasks)
    for got, task in zip(results, tasks):
        want = _direct(task)
        assert sorted(got) == sorted(want)
        for key in want:
            np.testing.assert_array_equal(got[key], want[key])


class _FakePool:
    """Stands in for ProcessPoolExecutor: records its size, maps in this process."""

    made: list[int] = []

    def __init__(self, max_workers: int | None = None) -> None:
        _FakePool.made.append(-1 if max_workers is None else max_workers)

    def __enter__(self) -> _FakePool:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def map(self, fn: Any, tasks: Any, chunksize: int = 1) -> Any:
        assert isinstance(chunksize, int) and chunksize >= 1
        return (fn(t) for t in tasks)


@pytest.fixture
def fake_pool(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    _FakePool.made = []
    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", _FakePool)
    return _FakePool.made


def test_learn_many_gives_each_tasks_own_run_in_task_order(fake_pool: list[int]) -> None:
    tasks = _tasks(4)
    _assert_results(learn_many(tasks), tasks)  # options, seed, episodes and kwargs: the task's
    assert fake_pool == []  # jobs=1 by default: no pool
    _assert_results(learn_many(tasks, jobs=2), tasks)
    assert fake_pool == [2]


def test_learn_many_uses_a_pool_of_min_jobs_tasks_workers_only_when_both_exceed_one(
    fake_pool: list[int],
) -> None:
    learn_many(_tasks(2), jobs=1)
    learn_many(_tasks(1), jobs=3)  # one task: in this process
    learn_many([], jobs=2)
    assert fake_pool == []
    learn_many(_tasks(2), jobs=2)
    learn_many(_tasks(2), jobs=5)  # never more workers than tasks
    learn_many(_tasks(3), jobs=np.int64(2))
    assert fake_pool == [2, 2, 2]


def test_learn_many_in_a_real_pool_with_more_than_eight_tasks_per_job() -> None:
    tasks = [
        EngineTask(_chain(), None, seed=i, episodes=1, kwargs={"step_cap": 5}) for i in range(17)
    ]
    _assert_results(learn_many(tasks, jobs=2), tasks)


def test_learn_many_jobs_must_be_an_int_at_least_one() -> None:
    for bad in (0, -1, True, 1.0, "2"):
        for n in (1, 2):
            with pytest.raises(ValueError, match=rf"^jobs must be an int >= 1, got {bad!r}$"):
                learn_many(_tasks(n), jobs=bad)  # type: ignore[arg-type]


def test_learn_many_progress_bar_only_when_asked(
    fake_pool: list[int], capsys: pytest.CaptureFixture[str]
) -> None:
    for jobs in (1, 2):
        learn_many(_tasks(2), jobs=jobs)
        assert capsys.readouterr().err == ""
        learn_many(_tasks(2), jobs=jobs, progress=True)
        assert "2/2" in capsys.readouterr().err  # a bar with the number of tasks


# --------------------------------------------------------------------------- arguments
def test_rates_lie_in_their_documented_intervals() -> None:
    w = _chain()
    m = CompiledQLearning(w, learning_rate=1, exploration_rate=0)  # ints are rates too
    assert (m.learning_rate, m.exploration_rate) == (1.0, 0.0)
    assert type(m.learning_rate) is float and type(m.exploration_rate) is float
    assert CompiledQLearning(w, exploration_rate=1.0).exploration_rate == 1.0
    assert CompiledQLearning(w, learning_rate=np.float32(0.5)).learning_rate == 0.5
    for bad in (0.0, -0.5, 1.5):
        with pytest.raises(ValueError, match=rf"^learning_rate must lie in \(0, 1\], got {bad}$"):
            CompiledQLearning(w, learning_rate=bad)
    for bad in (-0.1, 1.1):
        with pytest.raises(
            ValueError, match=rf"^exploration_rate must lie in \[0, 1\], got {bad}$"
        ):
            CompiledQLearning(w, exploration_rate=bad)
    for bad in (True, "0.5", None):
        with pytest.raises(TypeError, match=rf"^learning_rate must be a float, got {bad!r}$"):
            CompiledQLearning(w, learning_rate=bad)  # type: ignore[arg-type]
        with pytest.raises(TypeError, match=rf"^exploration_rate must be a float, got {bad!r}$"):
            CompiledQLearning(w, exploration_rate=bad)  # type: ignore[arg-type]


def test_seed_flags_and_caps_are_checked_and_kept() -> None:
    w = _chain()
    m = CompiledQLearning(w, seed=np.int64(7), initial_q=2, max_option_steps=None, step_cap=9)
    assert m.seed == 7 and type(m.seed) is int
    assert m.initial_q == 2.0 and type(m.initial_q) is float
    assert m.max_option_steps is None and m.step_cap == 9
    assert CompiledQLearning(w, seed=0).seed == 0
    for bad in (-1, True, 1.5, "3"):
        with pytest.raises(ValueError, match=rf"^seed must be an int >= 0, got {bad!r}$"):
            CompiledQLearning(w, seed=bad)  # type: ignore[arg-type]
    m = CompiledQLearning(w, interrupt=np.bool_(False), intra_option=np.bool_(True))
    assert m.interrupt is False and m.intra_option is True
    for name in ("interrupt", "intra_option"):
        for bad in (1, 0, None, "yes"):
            with pytest.raises(TypeError, match=rf"^{name} must be a bool, got {bad!r}$"):
                CompiledQLearning(w, **{name: bad})
    for name in ("max_option_steps", "step_cap"):
        with pytest.raises(ValueError, match=name):
            CompiledQLearning(w, **{name: 0})
    assert CompiledQLearning(w, tie_break="random").tie_break == "random"


def test_options_must_be_an_option_set_or_arrays_that_fit_the_world() -> None:
    w = _chain()
    with pytest.raises(TypeError, match=r"^world must be a TabularWorld, got dict$"):
        CompiledQLearning({})  # type: ignore[arg-type]
    with pytest.raises(
        TypeError, match=r"^options must be an OptionSet, OptionArrays or None, got list$"
    ):
        CompiledQLearning(w, [])  # type: ignore[arg-type]
    from smile_sb3.engine import OptionArrays

    arrays = OptionArrays(_right_option(), 3, 2)
    assert CompiledQLearning(w, arrays).options is arrays  # used as given
    assert CompiledQLearning(w, _right_option()).q_table.shape == (3, 3)
    assert CompiledQLearning(w).q_table.shape == (3, 2)  # None: primitives only
    four = OptionSet(2, 4)
    four.add(Option(np.ones(4, dtype=np.int64), 3, n_actions=2))
    with pytest.raises(
        ValueError,
        match=r"^options for 2 primitives over 4 states do not fit a world with 2 actions and "
        r"3 observation ids$",
    ):
        CompiledQLearning(w, OptionArrays(four, 4, 2))
    three = OptionSet(3, 3)
    three.add(Option(np.ones(3, dtype=np.int64), 2, n_actions=3))
    with pytest.raises(ValueError, match="options for 3 primitives over 3 states"):
        CompiledQLearning(w, OptionArrays(three, 3, 3))


# --------------------------------------------------------------------------- accessors
def test_q_table_is_a_copy_both_ways_and_its_shape_is_checked() -> None:
    m = CompiledQLearning(_chain(), initial_q=0.25)
    q = m.q_table
    assert q.tolist() == [[0.25, 0.25]] * 3
    q[0, 0] = 9.0
    assert m.q_table[0, 0] == 0.25  # the getter's copy
    new = np.arange(6.0).reshape(3, 2)
    m.q_table = new
    new[0, 0] = 99.0
    assert m.q_table.tolist() == [[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]]  # the setter's copy
    m.q_table = [[1, 2], [3, 4], [5, 6]]  # any array-like, as floats
    assert m.q_table.dtype == np.float64 and m.q_table[2, 1] == 6.0
    with pytest.raises(ValueError, match=r"^q_table must have shape \(3, 2\), got \(2, 3\)$"):
        m.q_table = np.zeros((2, 3))


def test_counts_before_and_after_learning() -> None:
    m = CompiledQLearning(_chain(), _right_option(), exploration_rate=0.0, tie_break="first")
    for arr, dtype in (
        (m.episode_lengths, np.int64),
        (m.episode_decisions, np.int64),
        (m.episode_terminated, np.bool_),
    ):
        assert arr.shape == (0,) and arr.dtype == dtype
    assert (m.num_primitive_steps, m.num_timesteps, m.num_episodes) == (0, 0, 0)
    q = np.zeros((3, 3))
    q[:2, 2] = 1.0  # the option is greedy in 0 and 1: one decision of 2 steps per episode
    m.q_table = q
    assert m.learn(2) is m
    m.learn(1)
    assert m.episode_lengths.tolist() == [2, 2, 2] and m.episode_decisions.tolist() == [1, 1, 1]
    assert m.episode_terminated.tolist() == [True] * 3
    assert m.episode_lengths.dtype == np.int64 and m.episode_decisions.dtype == np.int64
    assert m.episode_terminated.dtype == np.bool_
    assert (m.num_primitive_steps, m.num_timesteps, m.num_episodes) == (6, 3, 3)
    with pytest.raises(ValueError, match="episodes must be an int >= 1"):
        m.learn(0)


def test_step_cap_truncates_and_max_option_steps_cuts_options() -> None:
    q = np.zeros((3, 3))
    q[:2, 2] = 1.0
    m = CompiledQLearning(_chain(), _right_option(), exploration_rate=0.0, step_cap=1)
    m.q_table = q
    m.learn(1)  # truncated after 1 step
    assert m.episode_lengths.tolist() == [1] and m.episode_terminated.tolist() == [False]
    m = CompiledQLearning(_chain(), _right_option(), exploration_rate=0.0, max_option_steps=1)
    m.q_table = q
    m.learn(1)  # the option is cut after each step: two decisions of one step
    assert m.episode_lengths.tolist() == [2] and m.episode_decisions.tolist() == [2]
    m = CompiledQLearning(_chain(), _right_option(), exploration_rate=0.0, step_cap=None)
    m.q_table = q
    m.learn(1)
    assert m.episode_lengths.tolist() == [2] and m.episode_decisions.tolist() == [1]


def test_set_interrupt_states_stops_options_on_arrival_and_none_clears() -> None:
    q = np.zeros((3, 3))
    q[:2, 2] = 1.0
    m = CompiledQLearning(
        _chain(), _right_option(), exploration_rate=0.0, interrupt=False, intra_option=False
    )
    m.q_table = q
    m.set_interrupt_states([1])
    m.learn(1)  # the option stops in 1, then starts again there
    assert m.episode_decisions.tolist() == [2] and m.episode_lengths.tolist() == [2]
    m.set_interrupt_states(None)
    m.learn(1)
    assert m.episode_decisions.tolist() == [2, 1]
    m.set_interrupt_states(np.array([1]))
    m.set_interrupt_states([])
    m.learn(1)
    assert m.episode_decisions.tolist() == [2, 1, 1]


def test_set_world_keeps_q_and_checks_the_new_world() -> None:
    m = CompiledQLearning(_chain(), exploration_rate=0.0, learning_rate=1.0, tie_break="first")
    m.q_table = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    other = _chain(goal_reward=5.0)
    m.set_world(other)
    assert m.world is other
    m.learn(1)  # right, right: Q(1, right) = 5 with alpha = 1
    assert m.q_table[1, 1] == 5.0 and m.num_episodes == 1
    with pytest.raises(TypeError, match=r"^world must be a TabularWorld, got OptionSet$"):
        m.set_world(_right_option())  # type: ignore[arg-type]
    P = np.zeros((4, 2, 4))
    P[:, :, 0] = 1.0
    with pytest.raises(ValueError, match="same actions and observation ids"):
        m.set_world(TabularWorld(P, np.zeros(4), [3], 0))
    P3 = np.zeros((3, 3, 3))
    P3[:, :, 0] = 1.0
    with pytest.raises(ValueError, match="same actions and observation ids"):
        m.set_world(TabularWorld(P3, np.zeros(3), [2], 0))


def test_warm_up_returns_the_seconds_it_took() -> None:
    import time

    t0 = time.perf_counter()
    seconds = warm_up()
    assert 0.0 <= seconds <= time.perf_counter() - t0


def test_defaults_are_the_python_paths_and_seed_zero() -> None:
    import inspect

    from smile_sb3 import OptionQLearning, OptionsWrapper

    w = _chain()
    m = CompiledQLearning(w)
    py = inspect.signature(OptionQLearning).parameters
    for name in ("learning_rate", "exploration_rate", "gamma", "initial_q", "interrupt"):
        assert getattr(m, name) == py[name].default, name
    assert (m.intra_option, m.tie_break) == (py["intra_option"].default, py["tie_break"].default)
    assert m.q_table.tolist() == [[0.0, 0.0]] * 3
    wrapper = inspect.signature(OptionsWrapper).parameters
    assert m.max_option_steps == wrapper["max_option_steps"].default == 1000
    assert m.step_cap is None
    # seed 0 by default: the same run as seed=0, another than seed=1
    runs = [
        CompiledQLearning(w, exploration_rate=1.0, **kw).learn(5).episode_lengths.tolist()
        for kw in ({}, {"seed": 0}, {"seed": 1})
    ]
    assert runs[0] == runs[1] != runs[2]


def test_run_kernel_returns_per_episode_arrays_and_three_totals() -> None:
    from smile_sb3.engine import OptionArrays
    from smile_sb3.engine.kernels import seed_state
    from smile_sb3.engine.learner import run_kernel

    q = np.zeros((3, 2))
    q[:, 1] = 1.0  # right, right
    lengths, decisions, terminated, totals = run_kernel(
        _chain(), OptionArrays(None, 3, 2), q, seed_state(0), 2, alpha=0.5, eps=0.0,
        gamma=0.9, max_opt=0, step_cap=0, interrupt_at=np.zeros(3, bool), interrupt=False,
        intra=False, tie="first",
    )  # fmt: skip
    assert lengths.tolist() == [2, 2] and decisions.tolist() == [2, 2]
    assert terminated.tolist() == [True, True]
    assert (lengths.dtype, decisions.dtype, terminated.dtype) == (np.int64, np.int64, np.bool_)
    # walk steps, episodes that reached the subgoal, decisions logged: none in a task
    assert totals.tolist() == [0, 0, 0]


def test_an_option_calling_an_unavailable_option_is_named_with_its_state() -> None:
    from smile_sb3 import UnavailableOptionError

    opts = OptionSet(2, 3)
    right = np.ones(3, dtype=np.int64)
    opts.add(Option(right, 2, np.array([True, True, False]), n_actions=2))
    opts.add(Option(right, 2, np.array([False, True, False]), n_actions=3))  # not from 0
    opts.add(Option(np.full(3, 3), 2, np.array([True, True, False]), n_actions=4))  # calls 1
    m = CompiledQLearning(_chain(), opts, exploration_rate=0.0)
    q = np.zeros((3, 5))
    q[0, 4] = 1.0  # option 2 in state 0
    m.q_table = q
    with pytest.raises(
        UnavailableOptionError,
        match=r"^option 2 called option 1 in state 0, outside its initiation set",
    ):
        m.learn(1)
