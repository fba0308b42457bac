"""The compiled engine against the Python path in distribution, with a test that has power.

The setting (tests/engine_checks.py, ``SlipChain``): a 5-state chain with slips, one option
with a limited initiation set and a hand-set ``Q`` in which exploration (epsilon 0.5), random
ties and interruption (by value, and outside the initiation set) each decide part of the first
episode. The statistic: the joint distribution of the first episode's (primitive steps,
decisions) over 1500 independent runs per side, compared by a chi-square test of homogeneity
at alpha = 1e-4 (tests/stochastic.py).

Its power is part of the suite: the same comparison rejects either side with exploration off,
ties broken to the first action, or interruption off; tests/test_kernel_mutants.py runs it
against mutated kernels.
"""

from __future__ import annotations

from typing import Any

import pytest
from engine_checks import check_engine_matches_python

SWITCHED_OFF: dict[str, dict[str, Any]] = {
    "epsilon": {"exploration_rate": 0.0},
    "tie rule": {"tie_break": "first"},
    "interruption": {"interrupt": False},
}


def test_engine_agrees_with_python_in_distribution() -> None:
    check_engine_matches_python()


@pytest.mark.parametrize("mechanism", list(SWITCHED_OFF))
def test_the_comparison_rejects_an_engine_without(mechanism: str) -> None:
    with pytest.raises(AssertionError, match="differ in distribution"):
        check_engine_matches_python(engine_overrides=SWITCHED_OFF[mechanism])


@pytest.mark.parametrize("mechanism", list(SWITCHED_OFF))
def test_the_comparison_rejects_a_python_learner_without(mechanism: str) -> None:
    with pytest.raises(AssertionError, match="differ in distribution"):
        check_engine_matches_python(python_overrides=SWITCHED_OFF[mechanism])
