"""TransitionModel (Algorithm 1, line 7) on models small enough to write down: the behaviour its
docstrings state, found unchecked by mutation testing (benchmarks/mutation.py, module ``model``).

The running example: the decisions 0->1, 0->1, 0->2 (actions 1, 1, 0) and 1->0 (action 0), so
``C = [[0, 2, 1], [1, 0, 0], [0, 0, 0]]`` and ``P = [[0, 2/3, 1/3], [1, 0, 0], [0, 0, 0]]``.
"""

from __future__ import annotations

import numpy as np
import pytest

from smile_sb3.model import TransitionModel

S = np.array([0, 0, 0, 1])
A = np.array([1, 1, 0, 0])
S2 = np.array([1, 1, 2, 0])
C = np.array([[0.0, 2.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
P = np.array([[0.0, 2 / 3, 1 / 3], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


def _updated(n_states: int | None = 3) -> TransitionModel:
    m = TransitionModel(n_states)
    for s, a, s2 in zip(S, A, S2):
        m.update(int(s), int(s2), int(a))
    return m


def test_n_states_argument() -> None:
    with pytest.raises(ValueError, match="n_states must be >= 0 or None, got -1"):
        TransitionModel(-1)
    assert TransitionModel(0).n_states == 0
    assert TransitionModel(4).n_states == 4
    assert TransitionModel().n_states == 0  # grows from nothing


def test_update_counts_and_grows() -> None:
    m = TransitionModel()
    m.update(2, 5)
    assert m.n_states == 6  # the largest id seen + 1
    m.update(1, 0, action=3)
    assert m.n_states == 6
    assert m.counts == {(2, 5): 1, (1, 0): 1}
    assert m.action_counts == {(1, 3, 0): 1}  # only decisions with an action
    assert m.n_updates == 2
    m.update(2, 5)
    assert m.counts[(2, 5)] == 2 and m.n_updates == 3


@pytest.mark.parametrize("s, s_next", [(3, 0), (0, 3), (7, 1)])
def test_update_outside_fixed_n_states(s: int, s_next: int) -> None:
    m = TransitionModel(3)
    m.update(2, 2)  # the largest id allowed
    with pytest.raises(ValueError, match=r"outside the model's n_states=3"):
        m.update(s, s_next)


def test_update_running_example() -> None:
    m = _updated()
    assert m.counts == {(0, 1): 2, (0, 2): 1, (1, 0): 1}
    assert m.action_counts == {(0, 1, 1): 2, (0, 0, 2): 1, (1, 0, 0): 1}
    assert m.n_updates == 4
    np.testing.assert_array_equal(m.count_matrix().toarray(), C)
    np.testing.assert_allclose(m.matrix().toarray(), P, rtol=0, atol=1e-15)


@pytest.mark.parametrize("n_states", [3, 5, None])
def test_from_decisions_is_the_updates(n_states: int | None) -> None:
    m = TransitionModel.from_decisions(n_states, S, A, S2)
    ref = _updated(n_states)
    assert m.counts == ref.counts
    assert m.action_counts == ref.action_counts
    assert m.n_updates == ref.n_updates == 4
    assert m.n_states == ref.n_states == (3 if n_states is None else n_states)
    np.testing.assert_array_equal(m.matrix().toarray(), ref.matrix().toarray())
    for got, want in zip(m.action_matrices(2), ref.action_matrices(2)):
        np.testing.assert_array_equal(got.toarray(), want.toarray())


def test_from_decisions_large_ids_take_the_same_counts() -> None:
    # ids far apart: the key space is too large for a bincount (and, at 2**31, for one int64 key)
    for scale in (10_000, 2**31):
        s, a, s2 = S * scale, A, S2 * scale
        m = TransitionModel.from_decisions(None, s, a, s2)
        assert m.counts == {(0, scale): 2, (0, 2 * scale): 1, (scale, 0): 1}
        assert m.action_counts == {(0, 1, scale): 2, (0, 0, 2 * scale): 1, (scale, 0, 0): 1}
        assert m.n_updates == 4
        assert m.n_states == 2 * scale + 1


def test_from_decisions_counts_are_python_ints() -> None:
    m = TransitionModel.from_decisions(3, S, A, S2)
    assert all(type(k) is int and type(v) is int for kk, v in m.counts.items() for k in kk)
    assert all(type(k) is int and type(v) is int for kk, v in m.action_counts.items() for k in kk)


def test_from_decisions_empty() -> None:
    empty = np.zeros(0, dtype=np.int64)
    m = TransitionModel.from_decisions(4, empty, empty, empty)
    assert m.counts == {} and m.action_counts == {} and m.n_updates == 0 and m.n_states == 4
    assert TransitionModel.from_decisions(None, empty, empty, empty).n_states == 0


def test_from_decisions_bad_input() -> None:
    with pytest.raises(ValueError, match=r"1-D arrays of one length, got shapes \(2,\), \(3,\)"):
        TransitionModel.from_decisions(3, np.array([0, 1]), np.array([0, 1, 1]), np.array([1, 0]))
    with pytest.raises(ValueError, match="1-D arrays"):
        TransitionModel.from_decisions(3, S2.reshape(2, 2), A.reshape(2, 2), S.reshape(2, 2))
    for s, a, s2 in [([-1], [0], [0]), ([0], [-1], [0]), ([0], [0], [-1])]:
        with pytest.raises(ValueError, match="state and action ids must be >= 0"):
            TransitionModel.from_decisions(3, np.array(s), np.array(a), np.array(s2))
    with pytest.raises(ValueError, match=r"state id 3 is outside the model's n_states=3"):
        TransitionModel.from_decisions(3, np.array([0]), np.array([0]), np.array([3]))
    with pytest.raises(ValueError, match=r"state id 3 is outside"):
        TransitionModel.from_decisions(3, np.array([3]), np.array([0]), np.array([0]))
    # the largest allowed id
    top = TransitionModel.from_decisions(3, np.array([2]), np.array([0]), np.array([2]))
    assert top.counts == {(2, 2): 1}


def test_states_are_the_sorted_ids_seen() -> None:
    assert TransitionModel(5).states().tolist() == []
    assert TransitionModel(5).states().dtype == np.int64
    m = TransitionModel(10)
    m.update(7, 3)
    m.update(9, 7)
    assert m.states().tolist() == [3, 7, 9]  # 3 only entered, 9 only left


def test_count_matrix_empty_and_restricted() -> None:
    e = TransitionModel(3).count_matrix()
    assert e.shape == (3, 3) and e.nnz == 0
    assert TransitionModel(3).count_matrix(np.array([1, 2])).shape == (2, 2)
    assert TransitionModel(3).matrix().shape == (3, 3)
    m = _updated()
    # rows / columns 0 and 2, renumbered 0, 1
    np.testing.assert_array_equal(m.count_matrix(np.array([0, 2])).toarray(), [[0, 1], [0, 0]])
    np.testing.assert_array_equal(m.count_matrix(np.array([0, 1])).toarray(), [[0, 2], [1, 0]])


def test_matrix_restricted_keeps_full_row_normalisation() -> None:
    m = _updated()
    np.testing.assert_allclose(m.matrix(np.array([0, 1])).toarray(), [[0, 2 / 3], [1, 0]])
    np.testing.assert_allclose(m.matrix(np.array([0, 2])).toarray(), [[0, 1 / 3], [0, 0]])
    np.testing.assert_allclose(m.matrix(np.array([1])).toarray(), [[0.0]])


def test_out_counts() -> None:
    m = _updated()
    np.testing.assert_array_equal(m.out_counts(), [3, 1, 0])
    # decisions taken from those states, wherever they led
    np.testing.assert_array_equal(m.out_counts(np.array([0, 2])), [3, 0])
    np.testing.assert_array_equal(m.out_counts(np.array([1])), [1])
    np.testing.assert_array_equal(TransitionModel(3).out_counts(np.array([0, 1])), [0, 0])
    np.testing.assert_array_equal(TransitionModel(2).out_counts(), [0, 0])
    np.testing.assert_array_equal(m.out_counts(np.zeros(0, dtype=np.int64)), [])


def test_action_matrices() -> None:
    m = _updated()
    p0, p1, p2 = m.action_matrices(3)
    # action 0: 0->2 and 1->0; action 1: 0->1 twice; action 2 never tried
    np.testing.assert_array_equal(p0.toarray(), [[0, 0, 1], [1, 0, 0], [0, 0, 0]])
    np.testing.assert_array_equal(p1.toarray(), [[0, 1, 0], [0, 0, 0], [0, 0, 0]])
    assert p2.shape == (3, 3) and p2.nnz == 0
    q0, q1 = m.action_matrices(2, np.array([0, 1]))
    np.testing.assert_array_equal(q0.toarray(), [[0, 0], [1, 0]])
    np.testing.assert_array_equal(q1.toarray(), [[0, 1], [0, 0]])
    plain = TransitionModel(3)
    plain.update(0, 1)  # no action recorded
    mats = plain.action_matrices(2, np.array([0, 1]))
    assert [a.shape for a in mats] == [(2, 2), (2, 2)] and all(a.nnz == 0 for a in mats)
    assert [a.shape for a in plain.action_matrices(1)] == [(3, 3)]


def test_matrices_of_a_model_restricted_to_no_known_state() -> None:
    m = _updated()
    assert m.matrix(np.array([5])).shape == (1, 1) and m.matrix(np.array([5])).nnz == 0
    empty = np.zeros(0, dtype=np.int64)
    assert m.matrix(empty).shape == (0, 0)


def test_from_decisions_int32_ids_do_not_overflow() -> None:
    # the compiled engine's logs may be int32; (s * n_a + a) * n_s + s2 exceeds 2**31 here
    scale = 100_000
    s, a, s2 = (S * scale).astype(np.int32), A.astype(np.int32), (S2 * scale).astype(np.int32)
    m = TransitionModel.from_decisions(None, s, a, s2)
    assert m.counts == {(0, scale): 2, (0, 2 * scale): 1, (scale, 0): 1}
    assert m.action_counts == {(0, 1, scale): 2, (0, 0, 2 * scale): 1, (scale, 0, 0): 1}


def test_grows_with_the_state_left_too() -> None:
    m = TransitionModel()
    m.update(5, 1)
    assert m.n_states == 6 and m.states().tolist() == [1, 5]
    m.update(0, 7)
    assert m.n_states == 8


def test_matrices_are_float64() -> None:
    m = _updated()
    empty = TransitionModel(2).count_matrix()
    for M in (m.count_matrix(), m.matrix(), empty, *m.action_matrices(2)):
        assert M.dtype == np.float64
    assert m.out_counts().dtype == np.float64 and m.out_counts(np.array([0])).dtype == np.float64


def test_empty_model_restricted_matrices_have_the_states_shape() -> None:
    m = TransitionModel(5)
    assert m.matrix(np.array([1, 3])).shape == (2, 2)
    assert m.count_matrix(np.array([1, 3])).shape == (2, 2)
    assert [a.shape for a in m.action_matrices(2, np.array([1, 3]))] == [(2, 2), (2, 2)]
