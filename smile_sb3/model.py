"""Decision-level transition model estimated from babbling (Algorithm 1, line 7)."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

__all__ = ["TransitionModel"]


class TransitionModel:
    """Counts of decision-level transitions ``s -> s'`` (and ``(s, a) -> s'``), stored sparsely.

    Memory is proportional to the number of distinct transitions seen, not to ``n_states**2``.

    Args:
        n_states: number of states; ``None`` grows with the largest state id seen.

    Example:
        >>> m = TransitionModel(3)
        >>> m.update(0, 1); m.update(0, 1); m.update(0, 2); m.update(1, 0)
        >>> m.matrix().toarray().round(3).tolist()
        [[0.0, 0.667, 0.333], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """

    def __init__(self, n_states: int | None = None) -> None:
        if n_states is not None and int(n_states) < 0:
            raise ValueError(f"n_states must be >= 0 or None, got {n_states}")
        self._n_fixed = None if n_states is None else int(n_states)
        self._max_id = -1
        self.counts: dict[tuple[int, int], int] = {}
        self.action_counts: dict[tuple[int, int, int], int] = {}
        self.n_updates = 0

    @classmethod
    def from_decisions(
        cls,
        n_states: int | None,
        states: np.ndarray,
        actions: np.ndarray,
        next_states: np.ndarray,
    ) -> TransitionModel:
        """The model of the decisions ``states[i] --actions[i]--> next_states[i]``, as if each
        had been passed to :meth:`update` (the compiled engine's babbling log; the matrices do
        not depend on the order).

        Example:
            >>> m = TransitionModel.from_decisions(3, np.array([0, 0, 1]), np.array([1, 1, 0]),
            ...                                    np.array([1, 1, 2]))
            >>> m.counts, m.action_counts, m.n_updates
            ({(0, 1): 2, (1, 2): 1}, {(0, 1, 1): 2, (1, 0, 2): 1}, 3)
        """
        s = np.asarray(states, dtype=np.int64)
        a = np.asarray(actions, dtype=np.int64)
        s2 = np.asarray(next_states, dtype=np.int64)
        if not s.shape == a.shape == s2.shape or s.ndim != 1:
            raise ValueError(
                "states, actions and next_states must be 1-D arrays of one length, got shapes "
                f"{s.shape}, {a.shape} and {s2.shape}"
            )
        model = cls(n_states)
        if not s.size:
            return model
        top = int(max(s.max(), s2.max()))
        if min(int(s.min()), int(s2.min()), int(a.min())) < 0:
            raise ValueError("state and action ids must be >= 0")
        if model._n_fixed is not None and top >= model._n_fixed:
            raise ValueError(f"state id {top} is outside the model's n_states={model._n_fixed}")
        n_s, n_a = top + 1, int(a.max()) + 1
        span = n_s * n_a * n_s
        if span < 2**62:  # one int64 key per decision
            key = (s * n_a + a) * n_s + s2
            if span <= max(1 << 22, 8 * key.size):  # small key space: count by bincount
                counts = np.bincount(key, minlength=span)
                keys = np.flatnonzero(counts)
                counts = counts[keys]
            else:
                keys, counts = np.unique(key, return_counts=True)
            sa, sj_ = np.divmod(keys, n_s)
            triples = np.stack([sa // n_a, sa % n_a, sj_], axis=1)
        else:
            triples, counts = np.unique(np.stack([s, a, s2], axis=1), axis=0, return_counts=True)
        model.action_counts = dict(zip(map(tuple, triples.tolist()), counts.tolist()))
        if n_s * n_s < 2**62:  # one int64 key per (s, s') pair
            pair, pair_counts = np.unique(triples[:, 0] * n_s + triples[:, 2], return_inverse=True)
            si, sj = np.divmod(pair, n_s)
        else:  # ids near 2**31 and above: the key would overflow int64
            pairs, pair_counts = np.unique(triples[:, [0, 2]], axis=0, return_inverse=True)
            si, sj = pairs[:, 0], pairs[:, 1]
        totals = np.bincount(pair_counts.ravel(), weights=counts, minlength=si.size)
        model.counts = dict(zip(zip(si.tolist(), sj.tolist()), totals.astype(np.int64).tolist()))
        model.n_updates = int(s.size)
        model._max_id = top
        return model

    @property
    def n_states(self) -> int:
        """Number of states of the matrices returned."""
        return self._n_fixed if self._n_fixed is not None else self._max_id + 1

    def update(self, s: int, s_next: int, action: int | None = None) -> None:
        """Record one decision ``s --action--> s_next``."""
        key = (s, s_next)
        self.counts[key] = self.counts.get(key, 0) + 1
        if action is not None:
            akey = (s, action, s_next)
            self.action_counts[akey] = self.action_counts.get(akey, 0) + 1
        self.n_updates += 1
        if s > self._max_id or s_next > self._max_id:
            self._max_id = max(self._max_id, s, s_next)
            if self._n_fixed is not None and self._max_id >= self._n_fixed:
                raise ValueError(
                    f"state id {self._max_id} is outside the model's n_states={self._n_fixed}"
                )

    def states(self) -> np.ndarray:
        """Sorted ids of the states seen (left or entered at least once), shape ``(m,)``.

        Example:
            >>> m = TransitionModel(10 ** 7); m.update(7, 3); m.update(3, 7)
            >>> m.states().tolist(), m.matrix(m.states()).toarray().tolist()
            ([3, 7], [[0.0, 1.0], [1.0, 0.0]])
        """
        if not self.counts:
            return np.zeros(0, dtype=np.int64)
        return np.unique(self._keys(self.counts, 2))

    @staticmethod
    def _keys(counts: dict[Any, int], width: int) -> np.ndarray:
        return np.fromiter(
            (k for kk in counts for k in kk), dtype=np.int64, count=width * len(counts)
        ).reshape(-1, width)

    def _sparse(
        self, keys: np.ndarray, vals: np.ndarray, states: np.ndarray | None, normalise: bool
    ) -> sp.csr_matrix:
        """CSR of ``(row, col) -> val`` (rows / cols ``keys[:, 0]`` / ``keys[:, -1]``).

        ``normalise`` divides by the full row sums; ``states`` keeps those rows and columns only,
        renumbered ``0..m-1`` in that order (a sorted array of ids): no ``O(n_states)`` work.
        """
        rows, cols = keys[:, 0], keys[:, -1]
        if normalise and vals.size:
            uniq, inv = np.unique(rows, return_inverse=True)
            tot = np.bincount(inv, weights=vals, minlength=uniq.size)
            vals = vals * (1.0 / tot)[inv]
        n = self.n_states
        if states is not None:
            states = np.asarray(states, dtype=np.int64)
            n = states.size
            r, c = _positions(states, rows), _positions(states, cols)
            keep = (r >= 0) & (c >= 0)
            rows, cols, vals = r[keep], c[keep], vals[keep]
        m = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
        m.sum_duplicates()
        m.sort_indices()
        return m

    def count_matrix(self, states: np.ndarray | None = None) -> sp.csr_matrix:
        """Raw counts ``C[s, s']`` as a CSR matrix of shape ``(n_states, n_states)``.

        With ``states`` (sorted ids, e.g. :meth:`states`): only those rows and columns.
        """
        if not self.counts:
            n = self.n_states if states is None else len(states)
            return sp.csr_matrix((n, n), dtype=np.float64)
        vals = np.fromiter(self.counts.values(), dtype=np.float64, count=len(self.counts))
        return self._sparse(self._keys(self.counts, 2), vals, states, normalise=False)

    def out_counts(self, states: np.ndarray | None = None) -> np.ndarray:
        """Number of recorded decisions taken from each state, shape ``(n_states,)``.

        With ``states`` (sorted ids): for those states only, shape ``(len(states),)``.
        """
        if states is None:
            return np.asarray(self.count_matrix().sum(axis=1)).ravel()
        states = np.asarray(states, dtype=np.int64)
        out = np.zeros(states.size, dtype=np.float64)
        if self.counts:
            keys = self._keys(self.counts, 2)
            vals = np.fromiter(self.counts.values(), dtype=np.float64, count=len(self.counts))
            pos = _positions(states, keys[:, 0])
            np.add.at(out, pos[pos >= 0], vals[pos >= 0])
        return out

    def matrix(self, states: np.ndarray | None = None) -> sp.csr_matrix:
        """Row-normalised ``P[s, s']``; rows of states never left are all zero.

        With ``states`` (sorted ids): ``P`` restricted to those rows and columns (rows keep
        their full normalisation).
        """
        if not self.counts:
            return self.count_matrix(states)
        vals = np.fromiter(self.counts.values(), dtype=np.float64, count=len(self.counts))
        return self._sparse(self._keys(self.counts, 2), vals, states, normalise=True)

    def action_matrices(
        self, n_actions: int, states: np.ndarray | None = None
    ) -> list[sp.csr_matrix]:
        """Row-normalised ``P_a[s, s']`` for each action ``a`` (zero rows where untried).

        With ``states`` (sorted ids): restricted to those rows and columns, as :meth:`matrix`.
        """
        n = self.n_states if states is None else len(states)
        keys = self._keys(self.action_counts, 3) if self.action_counts else None
        vals = np.fromiter(
            self.action_counts.values(), dtype=np.float64, count=len(self.action_counts)
        )
        out = []
        for a in range(n_actions):
            if keys is None or not (sel := keys[:, 1] == a).any():
                out.append(sp.csr_matrix((n, n), dtype=np.float64))
                continue
            out.append(self._sparse(keys[sel], vals[sel], states, normalise=True))
        return out


def _positions(states: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Index of each of ``ids`` in the sorted ``states``, ``-1`` where absent."""
    if states.size == 0:
        return np.full(ids.shape, -1, dtype=np.int64)
    pos = np.minimum(np.searchsorted(states, ids), states.size - 1)
    return np.where(states[pos] == ids, pos, -1)
