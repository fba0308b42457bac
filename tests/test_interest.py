"""Eq. 1 and Eq. 2 on inputs small enough to compute by hand, and their properties."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from smile_sb3.interest import (
    DIRECT_MAX_STATES,
    LOCAL_INTEREST,
    choose_subgoal,
    controllability_local_interest,
    entropy_local_interest,
    get_local_interest,
    global_interest,
    register_local_interest,
    select_solver,
    smile_local_interest,
)

# A 3-state chain 0 <-> 1 <-> 2 where the ends stay put with probability 1/2.
CHAIN = np.array([[0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])


def test_eq1_on_chain_by_hand() -> None:
    # p_in = column sums / 3 = [1, 1, 1] / 3; p_out = [0.5, 1, 0.5]
    # rho = (1 - 1/3) - 1/3 * (1 - p_out) = 2/3 - [1/6, 0, 1/6] = [1/2, 2/3, 1/2]
    rho = smile_local_interest(CHAIN)
    np.testing.assert_allclose(rho, [0.5, 2 / 3, 0.5], atol=1e-15)
    np.testing.assert_allclose(smile_local_interest(sp.csr_matrix(CHAIN)), rho, atol=1e-15)


def test_eq1_asymmetric_in_flow() -> None:
    # everything flows into state 1: p_in = [0, 1, 0] ... / 2 for a 2-state example
    P = np.array([[0.0, 1.0], [0.0, 1.0]])
    # p_in = [0, 2/2] = [0, 1]; p_out = [1, 0]
    # rho0 = 1 - 0 - 0 = 1; rho1 = (1 - 1) - 1 * (1 - 0) = -1
    np.testing.assert_allclose(smile_local_interest(P), [1.0, -1.0])


def test_eq2_on_chain_by_hand() -> None:
    gamma = 0.5
    rho = np.array([0.5, 2 / 3, 0.5])
    # By symmetry I0 = I2 = a, I1 = b:
    #   a = 0.5 + 0.5 (0.5 a + 0.5 b)  ->  0.75 a - 0.25 b = 0.5
    #   b = 2/3 + 0.5 (0.5 a + 0.5 a)  ->  -0.5 a + b = 2/3
    # a = (0.5 + 0.25 * 2/3) / (0.75 - 0.125) = (2/3) / 0.625 = 16/15; b = 2/3 + 8/15 = 6/5
    expected = np.array([16 / 15, 6 / 5, 16 / 15])
    np.testing.assert_allclose(global_interest(CHAIN, rho, gamma), expected, atol=1e-14)
    np.testing.assert_allclose(global_interest(sp.csr_matrix(CHAIN), rho, gamma), expected,
                               atol=1e-14)
    np.testing.assert_allclose(global_interest(CHAIN, rho, gamma, method="iterative"),
                               expected, atol=1e-11)


@st.composite
def stochastic(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, float]:
    n = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    P = rng.random((n, n)) * (rng.random((n, n)) < 0.5)
    P[np.arange(n), rng.integers(0, n, n)] += 0.1  # no empty row
    P /= P.sum(axis=1, keepdims=True)
    rho = rng.normal(size=n)
    gamma = draw(st.floats(0.0, 0.99))
    return P, rho, gamma


@settings(max_examples=60, deadline=None)
@given(stochastic())
def test_global_interest_satisfies_eq2(case: tuple[np.ndarray, np.ndarray, float]) -> None:
    P, rho, gamma = case
    for M in (P, sp.csr_matrix(P)):
        I_ = global_interest(M, rho, gamma)
        np.testing.assert_allclose(I_, rho + gamma * P @ I_, atol=1e-10, rtol=0)
    it = global_interest(sp.csr_matrix(P), rho, gamma, method="iterative", tol=1e-12)
    np.testing.assert_allclose(it, global_interest(P, rho, gamma), atol=1e-9, rtol=0)


def _grid_walk(side: int) -> sp.csr_matrix:
    n = side * side
    idx = np.arange(n).reshape(side, side)
    ar = np.arange(side)
    rows, cols = [], []
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        rows.append(idx.ravel())
        cols.append(idx[np.clip(ar + dr, 0, side - 1)][:, np.clip(ar + dc, 0, side - 1)].ravel())
    return sp.csr_matrix((np.full(4 * n, 0.25), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n, n))


@pytest.mark.parametrize("side,gamma", [(3, 0.5), (12, 0.9), (30, 0.99), (45, 0.0)])
def test_iterative_solve_equals_direct_solve(side: int, gamma: float) -> None:
    P = _grid_walk(side)
    P = sp.csr_matrix(P.multiply(0.9))  # sub-stochastic rows too (as with episode ends)
    rho = np.random.default_rng(side).normal(size=side * side)
    direct = global_interest(P, rho, gamma, method="direct")
    np.testing.assert_allclose(direct, rho + gamma * (P @ direct), atol=1e-12, rtol=0)
    for tol in (1e-12, 1e-6):
        it = global_interest(P, rho, gamma, method="iterative", tol=tol)
        assert np.abs(it - direct).max() <= tol  # the documented max-norm guarantee
    dense = global_interest(P.toarray(), rho, gamma, method="iterative")
    assert np.abs(dense - direct).max() <= 1e-12


def test_auto_solver_is_chosen_by_size() -> None:
    assert select_solver(sp.identity(DIRECT_MAX_STATES)) == "direct"
    assert select_solver(sp.identity(DIRECT_MAX_STATES + 1)) == "iterative"
    assert select_solver(np.eye(3), "iterative") == "iterative"
    with pytest.raises(ValueError, match="method must be 'auto', 'direct' or 'iterative'"):
        select_solver(np.eye(3), "lu")
    # above the threshold "auto" gives the iterative answer, below the direct one, bit for bit
    big = _grid_walk(71)  # 5,041 states
    rho = smile_local_interest(big)
    assert np.array_equal(global_interest(big, rho, 0.9),
                          global_interest(big, rho, 0.9, method="iterative"))
    np.testing.assert_array_equal(global_interest(CHAIN, [1.0, 0.0, 0.0], 0.5),
                                  global_interest(CHAIN, [1.0, 0.0, 0.0], 0.5, method="direct"))


def test_iterative_solve_reports_non_convergence() -> None:
    with pytest.raises(RuntimeError, match="did not converge in max_iter=1"):
        global_interest(_grid_walk(10), np.arange(100.0), 0.99, method="iterative", max_iter=1)
    with pytest.raises(ValueError, match="tol must be a positive number"):
        global_interest(CHAIN, np.zeros(3), 0.5, tol=0.0)


@pytest.mark.parametrize("gamma", [-0.1, 1.0, 1.5, float("nan")])
def test_gamma_outside_unit_interval(gamma: float) -> None:
    with pytest.raises(ValueError, match="gamma"):
        global_interest(CHAIN, np.zeros(3), gamma)


def test_bad_inputs() -> None:
    with pytest.raises(ValueError, match="square"):
        smile_local_interest(np.ones((2, 3)))
    with pytest.raises(ValueError, match="rho must have shape"):
        global_interest(CHAIN, np.zeros(2), 0.5)
    with pytest.raises(ValueError, match="method"):
        global_interest(CHAIN, np.zeros(3), 0.5, method="magic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="local_interest must be one of"):
        get_local_interest("curiosity")


def test_entropy_by_hand() -> None:
    P = np.array([[0.5, 0.5, 0.0], [0.25, 0.25, 0.5], [0.0, 0.0, 1.0]])
    h = entropy_local_interest(P)
    np.testing.assert_allclose(h, [np.log(2), 1.5 * np.log(2), 0.0])
    np.testing.assert_allclose(entropy_local_interest(sp.csr_matrix(P)), h)


def test_controllability_by_hand() -> None:
    # state 0: two actions lead to different states deterministically -> MI = log 2;
    # state 1: both actions give the same coin flip -> MI = 0
    P = np.array([[0.5, 0.5], [0.5, 0.5]])
    Pa = [np.array([[1.0, 0.0], [0.5, 0.5]]), np.array([[0.0, 1.0], [0.5, 0.5]])]
    np.testing.assert_allclose(controllability_local_interest(P, Pa), [np.log(2), 0.0],
                               atol=1e-12)
    assert np.all(controllability_local_interest(P) == 0)


def test_measures_pluggable_by_name() -> None:
    assert {"smile", "entropy", "controllability"} <= set(LOCAL_INTEREST)
    register_local_interest("ones", lambda P, **ctx: np.ones(P.shape[0]))
    try:
        assert get_local_interest("ones")(CHAIN).tolist() == [1.0, 1.0, 1.0]
    finally:
        del LOCAL_INTEREST["ones"]


def test_choose_subgoal_rule() -> None:
    I_ = np.array([1.0, 3.0, 2.0, 3.0])
    c = choose_subgoal(I_, gamma=0.5)
    assert c.subgoal == 1 and c.reason == "argmax"  # ties -> lowest id
    # prominence = |S| (1 - gamma) (max - median) = 4 * 0.5 * (3 - 2.5) = 1
    assert c.prominence == pytest.approx(1.0)
    assert choose_subgoal(I_, gamma=0.5, exclude=[1]).subgoal == 3
    assert choose_subgoal(I_, candidates=np.array([1, 0, 1, 0], bool), gamma=0.5).subgoal == 2
    flat = choose_subgoal(I_, gamma=0.5, min_prominence=1.5)
    assert flat.subgoal is None and flat.reason == "flat"
    assert choose_subgoal(np.ones(3), gamma=0.5).reason == "flat"
    none = choose_subgoal(I_, candidates=np.zeros(4, bool))
    assert none.subgoal is None and none.reason == "no-candidates"
