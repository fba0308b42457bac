"""The suite's engine checks kill each hand-written mutant of the numba kernel.

tests/kernel_mutants.py lists the mutants (a source-text substitution of
``smile_sb3/engine/kernels.py`` each, run as plain Python) and the checks that must kill them;
here each check runs with the mutated kernel in place of ``kernels.run_episodes`` and must
fail. The checks are the suite's own: the epsilon and tie checks of tests/test_epsilon.py, the
distribution comparison of tests/test_engine_distribution.py and exact-equality tests of
tests/test_engine.py, called as they are. The unmutated plain-Python kernel passes all of
them and equals the compiled kernel bit for bit (so a kill is the mutation's doing).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import test_engine
from engine_checks import (
    check_engine_matches_python,
    check_epsilon,
    check_ties,
    engine_action_counts,
)
from kernel_mutants import MUTANTS, Mutant, load_kernels, plain_run_episodes

from smile_sb3.engine import TabularWorld, kernels
from smile_sb3.envs import FourRoomEnv

CHECKS: dict[str, Callable[[], None]] = {
    "epsilon": lambda: check_epsilon(engine_action_counts, n=6000),
    "ties": lambda: check_ties(engine_action_counts, n=1200),
    "distribution": check_engine_matches_python,
    "exact interruption": (
        test_engine.test_interruption_is_not_asked_where_the_top_option_terminates
    ),
    "exact four-room interrupt": lambda: (
        test_engine.test_deterministic_four_room_engine_equals_python(
            30, None, True, test_engine.MECHANISMS[1]
        )
    ),
    "exact nested options": test_engine.test_nested_options_run_as_one_decision_like_the_wrapper,
    "exact max option steps": test_engine.test_max_option_steps_cuts_an_option_like_the_wrapper,
    "exact initiation sets": (
        test_engine.test_options_are_unavailable_outside_their_initiation_sets
    ),
}


def test_every_mutant_names_checks_that_exist() -> None:
    assert 5 <= len(MUTANTS) <= 10
    for m in MUTANTS:
        m.source()  # its text occurs once in kernels.py
        assert m.killed_by and set(m.killed_by) <= set(CHECKS), m.name


def test_the_plain_python_kernel_equals_the_compiled_one(monkeypatch: pytest.MonkeyPatch) -> None:
    world = TabularWorld.from_env(FourRoomEnv("10x10", goal=55))
    kw = {
        "step_cap": 200, "max_option_steps": 20, "initial_q": 0.0, "exploration_rate": 0.2,
        "seed": 3, "tie_break": "random", "interrupt": True, "intra_option": True,
    }  # fmt: skip
    opts = test_engine.four_room_options()
    compiled = test_engine.engine_run(world, opts, 8, **kw)
    monkeypatch.setattr(kernels, "run_episodes", plain_run_episodes(load_kernels()))
    plain = test_engine.engine_run(world, opts, 8, **kw)
    np.testing.assert_array_equal(plain.q_table, compiled.q_table)
    np.testing.assert_array_equal(plain.episode_lengths, compiled.episode_lengths)
    assert plain._rng.tolist() == compiled._rng.tolist()  # the same random numbers drawn


@pytest.mark.parametrize("check", list(CHECKS))
def test_the_unmutated_plain_kernel_passes_every_check(
    check: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(kernels, "run_episodes", plain_run_episodes(load_kernels()))
    CHECKS[check]()


@pytest.mark.parametrize(
    "mutant,check",
    [(m, c) for m in MUTANTS for c in m.killed_by],
    ids=[f"{m.name}-{c}" for m in MUTANTS for c in m.killed_by],
)
def test_the_suite_kills_the_mutant(
    mutant: Mutant, check: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(kernels, "run_episodes", plain_run_episodes(load_kernels(mutant.source())))
    with pytest.raises(AssertionError):
        CHECKS[check]()
