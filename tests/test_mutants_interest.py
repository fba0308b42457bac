"""Local and global interest (Eq. 1, Eq. 2), the alternatives and the subgoal choice: behaviour the
docstrings state, on inputs computed by hand (found unchecked by mutation testing:
benchmarks/mutation.py, module ``interest``)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.sparse as sp

from smile_sb3 import interest as mod
from smile_sb3.interest import (
    DIRECT_MAX_STATES,
    LOCAL_INTEREST,
    SubgoalChoice,
    choose_subgoal,
    controllability_local_interest,
    entropy_local_interest,
    get_local_interest,
    global_interest,
    register_local_interest,
    select_solver,
    smile_local_interest,
)

LN2 = float(np.log(2.0))


def test_matrix_argument_checks() -> None:
    # a nested list is taken as a dense matrix
    np.testing.assert_allclose(smile_local_interest([[0.0, 1.0], [1.0, 0.0]]), [0.5, 0.5])
    with pytest.raises(TypeError, match="P must be an ndarray or scipy.sparse matrix, got str"):
        smile_local_interest("abc")
    with pytest.raises(ValueError, match=r"P must be a square \(n_states, n_states\) matrix, got "
                       r"shape \(2, 3\)"):
        smile_local_interest(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"got shape \(4,\)"):
        entropy_local_interest(np.zeros(4))
    with pytest.raises(ValueError, match="square"):
        global_interest(sp.csr_matrix(np.zeros((3, 2))), [0.0, 0.0, 0.0])


def test_eq1_self_loops_do_not_count_as_leaving() -> None:
    P = np.array([[1.0, 0.0], [0.5, 0.5]])
    # p_in = [1.5, 0.5] / 2 = [0.75, 0.25]; p_out = row sum - diagonal = [0, 0.5]
    # rho = (1 - p_in) - p_in (1 - p_out) = [0.25 - 0.75, 0.75 - 0.125] = [-0.5, 0.625]
    np.testing.assert_allclose(smile_local_interest(P), [-0.5, 0.625], atol=1e-15)
    np.testing.assert_allclose(smile_local_interest(sp.csr_matrix(P)), [-0.5, 0.625], atol=1e-15)
    assert smile_local_interest(np.zeros((0, 0))).shape == (0,)
    # one state: p_in = 1, p_out = 0 -> rho = 0 - 1 = -1; never left: p_in = 0 -> rho = 1
    np.testing.assert_array_equal(smile_local_interest(np.ones((1, 1))), [-1.0])
    np.testing.assert_array_equal(smile_local_interest(np.zeros((1, 1))), [1.0])


def test_entropy_sparse_equals_dense_and_ignores_zeros() -> None:
    dense = np.array([[0.5, 0.5, 0.0], [1.0, 0.0, 0.0], [0.25, 0.25, 0.5]])
    # row 2: -(2 * 0.25 ln 0.25 + 0.5 ln 0.5) = 1.5 ln 2
    want = [LN2, 0.0, 1.5 * LN2]
    np.testing.assert_allclose(entropy_local_interest(dense), want, atol=1e-15)
    Q = sp.csr_matrix(dense)
    before = Q.data.copy()
    got = entropy_local_interest(Q)
    np.testing.assert_allclose(got, want, atol=1e-15)
    assert isinstance(got, np.ndarray) and got.shape == (3,)
    np.testing.assert_array_equal(Q.data, before)  # the input is not changed
    # an explicitly stored zero contributes 0, not nan
    explicit = sp.csr_matrix((np.array([0.0, 1.0]), np.array([0, 1]), np.array([0, 2, 2])),
                             shape=(2, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and without a log(0) warning
        np.testing.assert_array_equal(entropy_local_interest(explicit), [0.0, 0.0])


def test_controllability_by_hand() -> None:
    P = np.array([[0.5, 0.5], [0.5, 0.5]])
    np.testing.assert_array_equal(controllability_local_interest(P), [0.0, 0.0])
    np.testing.assert_array_equal(controllability_local_interest(P, []), [0.0, 0.0])
    a1 = np.array([[1.0, 0.0], [0.0, 0.0]])  # never tried in state 1
    a2 = np.array([[0.0, 1.0], [0.5, 0.5]])
    # state 0: H = ln 2, both actions deterministic -> ln 2 - 0
    # state 1: only a2 tried, H(S'|1, a2) = ln 2 -> ln 2 - ln 2 = 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # states an action never tried: no 0/0 warning
        np.testing.assert_allclose(controllability_local_interest(P, [a1, a2]), [LN2, 0.0],
                                   atol=1e-15)
        # state 1, where no action was tried, has no controllability whatever its entropy
        np.testing.assert_allclose(controllability_local_interest(P, [a1]), [LN2, 0.0],
                                   atol=1e-15)
    # the mean over the actions tried: H(S'|0) = ln 2, H(S'|0, a) = ln 2 and 0 -> ln 2 / 2
    half = np.array([[0.5, 0.5], [0.0, 0.0]])
    np.testing.assert_allclose(controllability_local_interest(P, [half, a1]), [LN2 / 2, 0.0],
                               atol=1e-15)
    # an action untried in a state does not count there: state 1 is decided by a2 alone
    swap = np.array([[0.0, 1.0], [1.0, 0.0]])
    np.testing.assert_allclose(controllability_local_interest(P, [a1, swap]), [LN2, LN2],
                               atol=1e-15)
    np.testing.assert_allclose(
        controllability_local_interest(sp.csr_matrix(P), [sp.csr_matrix(a1), sp.csr_matrix(a2)]),
        [LN2, 0.0], atol=1e-15)
    # an action more random than the mixture: the difference is clipped at 0; untried: 0
    D = np.array([[1.0, 0.0], [1.0, 0.0]])
    noisy = np.array([[0.5, 0.5], [0.0, 0.0]])
    np.testing.assert_array_equal(controllability_local_interest(D, [noisy]), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"action matrices must have P's shape \(2, 2\), got "
                       r"\(3, 3\)"):
        controllability_local_interest(P, [np.eye(3)])
    with pytest.raises(ValueError, match=r"action_matrices\[i\] must be a square"):
        controllability_local_interest(P, [np.ones((2, 3))])


def test_registry_by_name_with_context() -> None:
    P = np.array([[0.5, 0.5], [0.5, 0.5]])
    a1, a2 = np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([[0.0, 1.0], [1.0, 0.0]])
    measure = get_local_interest("controllability")
    np.testing.assert_allclose(measure(P, action_matrices=[a1, a2], counts=[1, 2]), [LN2, LN2])
    np.testing.assert_array_equal(measure(P), [0.0, 0.0])  # no action matrices in the context
    np.testing.assert_allclose(get_local_interest("entropy")(P, counts=[1, 1]), [LN2, LN2])
    assert measure.__name__ == "controllability_local_interest"
    assert measure.__doc__ == controllability_local_interest.__doc__
    assert sorted(LOCAL_INTEREST) >= ["controllability", "entropy", "smile"]


def test_register_and_get_errors() -> None:
    with pytest.raises(TypeError, match="fn must be callable, got int"):
        register_local_interest("x", 3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"local_interest must be one of \[.*'smile'.*\] or a "
                       r"callable, got 'nope'"):
        get_local_interest("nope")

    def mine(P: object, **ctx: object) -> np.ndarray:
        return np.zeros(2)

    assert get_local_interest(mine) is mine
    register_local_interest(7, mine)  # type: ignore[arg-type]  # the name is taken as str
    try:
        assert get_local_interest("7") is mine
    finally:
        del LOCAL_INTEREST["7"]


def test_select_solver_boundary() -> None:
    assert select_solver(sp.identity(DIRECT_MAX_STATES)) == "direct"
    assert select_solver(sp.identity(DIRECT_MAX_STATES + 1)) == "iterative"
    assert select_solver(sp.identity(DIRECT_MAX_STATES + 1), "direct") == "direct"
    with pytest.raises(ValueError, match=r"method must be 'auto', 'direct' or 'iterative', got "
                       r"'lu'"):
        select_solver(np.eye(2), "lu")


CHAIN = np.array([[0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])
RHO = np.array([0.5, 2 / 3, 0.5])
EQ2 = np.array([16 / 15, 6 / 5, 16 / 15])  # test_interest.test_eq2_on_chain_by_hand, gamma 0.5


@pytest.mark.parametrize("method", ["direct", "iterative"])
@pytest.mark.parametrize("sparse", [False, True])
def test_eq2_every_path(method: str, sparse: bool) -> None:
    P = sp.csr_matrix(CHAIN) if sparse else CHAIN
    got = global_interest(P, RHO, 0.5, method=method)  # type: ignore[arg-type]
    np.testing.assert_allclose(got, EQ2, rtol=0, atol=1e-11)
    assert got.dtype == np.float64 and got.shape == (3,)
    # a row vector of rho is taken flat; gamma 0 gives rho itself
    np.testing.assert_allclose(global_interest(P, RHO.reshape(1, 3), 0.5, method=method), EQ2,
                               atol=1e-11)
    np.testing.assert_allclose(global_interest(P, RHO, 0.0, method=method), RHO, atol=1e-15)


def test_eq2_sparse_other_formats_and_one_state() -> None:
    np.testing.assert_allclose(global_interest(sp.coo_matrix(CHAIN), RHO, 0.5), EQ2, atol=1e-13)
    np.testing.assert_allclose(global_interest(sp.csc_array(CHAIN), RHO, 0.5, "iterative"), EQ2,
                               atol=1e-11)
    # one absorbing state: I = rho / (1 - gamma)
    for method in ("direct", "iterative"):
        np.testing.assert_allclose(global_interest(np.ones((1, 1)), [1.0], 0.75, method), [4.0],
                                   atol=1e-11)  # type: ignore[arg-type]


def test_iterative_tolerance_is_met() -> None:
    rng = np.random.default_rng(3)
    P = rng.random((30, 30))
    P /= P.sum(axis=1, keepdims=True)
    rho = rng.normal(size=30)
    exact = global_interest(P, rho, 0.95, method="direct")
    for tol in (1e-3, 1e-8):
        got = global_interest(P, rho, 0.95, method="iterative", tol=tol)
        assert np.max(np.abs(got - exact)) <= tol


def test_global_interest_argument_errors() -> None:
    with pytest.raises(ValueError, match=r"rho must have shape \(3,\) to match P, got \(2,\)"):
        global_interest(CHAIN, [1.0, 2.0])
    for tol in (0, -1e-3, True, "1e-9", None):
        with pytest.raises(ValueError, match="tol must be a positive number, got"):
            global_interest(CHAIN, RHO, tol=tol)  # type: ignore[arg-type]
    global_interest(CHAIN, RHO, tol=1)  # an int is a number
    global_interest(CHAIN, RHO, tol=np.float32(1e-6))
    with pytest.raises(ValueError, match="gamma"):
        global_interest(CHAIN, RHO, gamma=1.0)
    with pytest.raises(ValueError, match="method must be"):
        global_interest(CHAIN, RHO, method="lu")  # type: ignore[arg-type]


def test_iterative_gives_up_after_max_iter() -> None:
    P = np.roll(np.eye(40), 1, axis=1)  # a 40-cycle: Eq. 2 sweeps converge like 0.999**k
    rho = np.arange(40.0)
    with pytest.raises(RuntimeError, match="did not converge in max_iter=2 iterations"):
        global_interest(P, rho, 0.999, method="iterative", max_iter=2)


def test_bicgstab_solves_the_system_it_states() -> None:
    # (Id - gamma M) x = b to max-norm residual atol, from x0, without touching x0
    rng = np.random.default_rng(0)
    for n, sparse in ((12, False), (50, True)):
        M = rng.random((n, n)) * (rng.random((n, n)) < 0.4) + np.eye(n) * 0.1
        M /= M.sum(axis=1, keepdims=True)
        Mm = sp.csr_matrix(M) if sparse else M
        b = rng.normal(size=n)
        x0 = b.copy()
        x = mod._bicgstab(Mm, 0.9, b, x0, 1e-10, 1000)
        assert x is not None
        np.testing.assert_array_equal(x0, b)
        assert np.max(np.abs(x - 0.9 * (M @ x) - b)) <= 1e-10
    # BiCGSTAB's finite termination: an n-state system within n iterations (here 12)
    n = 12
    M = rng.random((n, n)) * (rng.random((n, n)) < 0.4) + np.eye(n) * 0.1
    M /= M.sum(axis=1, keepdims=True)
    b = rng.normal(size=n)
    x = mod._bicgstab(M, 0.9, b, b.copy(), 1e-10, n)
    assert x is not None and np.max(np.abs(x - 0.9 * (M @ x) - b)) <= 1e-10
    # already solved: returned as is
    x = mod._bicgstab(np.eye(2), 0.5, np.array([1.0, 2.0]), np.array([2.0, 4.0]), 1e-12, 10)
    assert x is not None and x.tolist() == [2.0, 4.0]


def test_bicgstab_breakdown_returns_none_or_a_finite_iterate() -> None:
    M = np.array([[0.0, 1.0], [1.0, 0.0]])
    with np.errstate(all="ignore"):
        out = mod._bicgstab(M, 1.0, np.array([1.0, -1.0]) * 1e308, np.array([1e308, 1e308]),
                            1e-12, 50)
    assert out is None or bool(np.all(np.isfinite(out)))


def test_max_abs_and_dot() -> None:
    scratch = np.empty(3)
    assert mod._max_abs(np.array([-3.0, 2.0, 1.0]), scratch) == 3.0
    assert mod._max_abs(np.zeros(0), np.zeros(0)) == 0.0
    assert mod._dot(np.array([1.0, 2.0]), np.array([3.0, -4.0])) == -5.0


# ------------------------------------------------------------------------------ subgoal choice
def test_choose_subgoal_prominence_by_hand() -> None:
    I_ = np.array([1.0, 3.0, 2.0])
    # |S| (1 - gamma) (max - median) = 3 * 0.5 * (3 - 2) = 1.5
    c = choose_subgoal(I_, gamma=0.5)
    assert c == SubgoalChoice(1, 1.5, "argmax")
    assert choose_subgoal(I_, gamma=0.5, min_prominence=1.5) == SubgoalChoice(None, 1.5, "flat")
    assert choose_subgoal(I_, gamma=0.5, min_prominence=1.49).subgoal == 1
    assert choose_subgoal(I_, gamma=0.9).prominence == pytest.approx(0.3)
    assert choose_subgoal(I_).prominence == pytest.approx(0.3)  # gamma defaults to 0.9


def test_choose_subgoal_candidates_exclude_ties() -> None:
    I_ = np.array([5.0, 1.0, 2.0])
    cand = np.array([False, True, True])
    c = choose_subgoal(I_, candidates=cand, gamma=0.5)
    # over the candidates [1, 2]: median 1.5, prominence 3 * 0.5 * 0.5 = 0.75
    assert c == SubgoalChoice(2, 0.75, "argmax")
    assert cand.tolist() == [False, True, True]
    assert choose_subgoal(I_, candidates=[0, 1, 1], gamma=0.5) == c  # a 0/1 mask works too
    # ids outside [0, n) in exclude are ignored
    assert choose_subgoal(I_, exclude=[0, -1, 3, 9]).subgoal == 2
    assert choose_subgoal(I_, exclude=[2]).subgoal == 0
    # one candidate left: its interest is constant, so flat
    assert choose_subgoal(I_, candidates=cand, exclude=[2]).reason == "flat"
    none = choose_subgoal(I_, candidates=cand, exclude=[1, 2])
    assert none == SubgoalChoice(None, 0.0, "no-candidates")
    assert choose_subgoal(np.array([0.0, 2.0, 2.0, 1.0]), gamma=0.5).subgoal == 1  # lowest id
    with pytest.raises(ValueError, match=r"candidates must have shape \(3,\), got \(2,\)"):
        choose_subgoal(I_, candidates=[True, False])


def test_choose_subgoal_flat_interest() -> None:
    flat = choose_subgoal(np.full(4, 2.5))
    assert flat == SubgoalChoice(None, 0.0, "flat")
    # min_prominence 0 reports flat only when I is exactly constant
    tiny = choose_subgoal(np.array([1.0, 1.0, 1.0 + 1e-12]))
    assert tiny.subgoal == 2 and tiny.reason == "argmax"
    # max equal to the median but not constant: argmax unless a positive threshold
    c = choose_subgoal(np.array([0.0, 1.0, 1.0]), min_prominence=0.0)
    assert c.subgoal == 1 and c.prominence == 0.0
    assert choose_subgoal(np.array([0.0, 1.0, 1.0]), min_prominence=1e-9).reason == "flat"
    assert choose_subgoal(np.array([[1.0, 2.0]])).subgoal == 1  # taken flat


def test_global_interest_default_gamma_is_0_9() -> None:
    # 2-cycle, rho = [1, 0]: I0 = 1 + 0.9 I1, I1 = 0.9 I0 -> I0 = 1 / 0.19
    P = np.array([[0.0, 1.0], [1.0, 0.0]])
    np.testing.assert_allclose(global_interest(P, [1, 0]), [1 / 0.19, 0.9 / 0.19], rtol=1e-13)
    # integer rho, either method
    np.testing.assert_allclose(global_interest(P, [1, 0], method="iterative"),
                               [1 / 0.19, 0.9 / 0.19], rtol=1e-11)


def test_iterative_no_states() -> None:
    got = global_interest(np.zeros((0, 0)), [], method="iterative")
    assert got.shape == (0,) and got.dtype == np.float64


def test_iterative_sweeps_stop_at_tol() -> None:
    # one absorbing state (no BiCGSTAB stage): x_k = 10 (1 - 0.9**(k+1)), change 0.9**k; the
    # sweeps stop at the first change <= tol (1 - gamma) = 1e-4 (k = 88, error 8.5e-4 <= tol),
    # well within 100 sweeps
    got = global_interest(np.ones((1, 1)), [1.0], 0.9, method="iterative", tol=1e-3, max_iter=100)
    assert abs(got[0] - 10.0) <= 1e-3
    assert abs(got[0] - 10.0 * (1 - 0.9**89)) <= 1e-12


def test_iterative_starts_with_bicgstab() -> None:
    # gamma 0.999 on a dense random walk: I is about 5e3, so Eq. 2 sweeps alone need about
    # 34,000 iterations to reach rounding level; the BiCGSTAB stage solves the system first and
    # the method converges within max_iter=50 iterations of each stage (the sweeps stop at
    # rounding level: tol (1 - gamma) = 1e-15 lies below it)
    rng = np.random.default_rng(0)
    P = rng.random((30, 30))
    P /= P.sum(axis=1, keepdims=True)
    rho = rng.normal(size=30) + 5.0
    exact = global_interest(P, rho, 0.999, method="direct")
    for M in (P, sp.csr_matrix(P)):
        got = global_interest(M, rho, 0.999, method="iterative", max_iter=50)
        np.testing.assert_allclose(got, exact, rtol=1e-12, atol=0)
    # two states too
    P2 = np.array([[0.25, 0.75], [0.5, 0.5]])
    exact2 = global_interest(P2, [1.0, 2.0], 0.999, method="direct")
    got2 = global_interest(P2, [1.0, 2.0], 0.999, method="iterative", max_iter=50)
    np.testing.assert_allclose(got2, exact2, rtol=1e-12, atol=0)


def test_wrap_passes_p_and_the_named_context() -> None:
    # what LOCAL_INTEREST's entries are made with (at import, before any test runs)
    def fn(P: object, a: object = "unset", b: object = "unset") -> np.ndarray:
        return np.array([P, a, b], dtype=object)

    measure = mod._wrap(fn, ("b", "a"))
    assert measure("P", a=1, b=2, c=3).tolist() == ["P", 2, 1]
    assert measure("P").tolist() == ["P", None, None]
    assert mod._wrap(fn)("P", a=1).tolist() == ["P", "unset", "unset"]
    assert measure.__name__ == "fn" and measure.__doc__ is None
    fn.__doc__ = "doc"
    assert mod._wrap(fn).__doc__ == "doc"
