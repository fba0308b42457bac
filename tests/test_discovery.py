"""Subgoal rules (smile_sb3.discovery): each on a graph small enough to check by hand."""

from __future__ import annotations

import json

import gymnasium as gym
import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp

import smile_sb3  # noqa: F401  (registers the envs)
from smile_sb3 import SMILe
from smile_sb3.discovery import (
    SUBGOAL_RULES,
    DiscoveryContext,
    RuleResult,
    betweenness_scores,
    covering_rule,
    eigenoptions_rule,
    fiedler_vector,
    four_room_hallways,
    get_subgoal_rule,
    laplacian_eigenvectors,
    random_rule,
)
from smile_sb3.envs import FourRoomEnv
from smile_sb3.interest import SubgoalChoice


def _walk(A: np.ndarray) -> np.ndarray:
    """Random-walk transition matrix of an adjacency matrix."""
    return A / A.sum(axis=1, keepdims=True)


def _ctx(P: np.ndarray, known: tuple[int, ...] = (), **kw: object) -> DiscoveryContext:
    n = P.shape[0]
    return DiscoveryContext(
        P=sp.csr_matrix(P),
        counts=np.full(n, 10),
        candidates=np.ones(n, dtype=bool),
        known_subgoals=known,
        **kw,  # type: ignore[arg-type]
    )


def _line(n: int) -> np.ndarray:
    return _walk(np.diag(np.ones(n - 1), 1) + np.diag(np.ones(n - 1), -1))


# --- barbell: two 5-cliques joined by a 3-state path (states 5, 6, 7) -------------------------
BARBELL = _walk(nx.to_numpy_array(nx.barbell_graph(5, 3)))


def test_betweenness_of_a_path_by_hand() -> None:
    # 0 - 1 - 2 (directed both ways): only 1 lies between others, on both pairs (0,2), (2,0)
    assert betweenness_scores(_line(3)).tolist() == [0.0, 1.0, 0.0]


def test_betweenness_picks_the_middle_of_the_barbell_path() -> None:
    r = get_subgoal_rule("betweenness")(_ctx(BARBELL))
    assert r.subgoal == 6
    # excluded once known: the next are the path's other states, symmetric (lowest id first)
    assert get_subgoal_rule("betweenness")(_ctx(BARBELL, known=(6,))).subgoal == 5


def _given_rho(rho: list[float]):  # type: ignore[no-untyped-def]
    """A local interest measure that returns ``rho`` (with gamma = 0, Eq. 2 gives I = rho)."""
    return lambda P, **kw: np.array(rho)


def test_smile_betweenness_multiplies_the_two_scaled_scores_by_hand() -> None:
    # line 0 - 1 - 2 - 3 - 4: betweenness (normalised by (n-1)(n-2) = 12) is 6/12, 8/12, 6/12
    # at 1, 2, 3 and 0 at the ends; scaled by its max: [0, .75, 1, .75, 0]. With gamma = 0,
    # I = rho = [1, .8, .1, 0, 0], scaled min-max: the same. Product: [0, .6, .1, 0, 0].
    ctx = _ctx(_line(5), gamma=0.0, local_interest=_given_rho([1.0, 0.8, 0.1, 0.0, 0.0]))
    r = get_subgoal_rule("smile_betweenness")(ctx)
    assert r.scores is not None
    np.testing.assert_allclose(r.scores, [0.0, 0.6, 0.1, 0.0, 0.0], atol=1e-12)
    assert r.subgoal == 1  # the product's argmax: neither rule alone picks it
    assert get_subgoal_rule("smile")(ctx).subgoal == 0
    assert get_subgoal_rule("betweenness")(ctx).subgoal == 2
    np.testing.assert_allclose(r.local_interest, [1.0, 0.8, 0.1, 0.0, 0.0])  # type: ignore[arg-type]
    # a known subgoal is neither chosen nor in the min / max: without 1, the scaled interest
    # over {0, 2, 3, 4} is still [1, ., .1, 0, 0] and the betweenness max 8/12 is at 2
    r2 = get_subgoal_rule("smile_betweenness")(_ctx(_line(5), known=(1,), **_kw(ctx)))
    assert r2.subgoal == 2 and np.isnan(r2.scores[1])  # type: ignore[index]


def _kw(ctx: DiscoveryContext) -> dict[str, object]:
    return {"gamma": ctx.gamma, "local_interest": ctx.local_interest}


def test_smile_betweenness_keeps_smiles_flatness_rule() -> None:
    # a flat I means "babble again" for the SMILe rule, and for its betweenness weighting too
    flat = _ctx(_line(5), gamma=0.0, min_prominence=0.01, local_interest=_given_rho([0.5] * 5))
    assert get_subgoal_rule("smile")(flat).subgoal is None
    r = get_subgoal_rule("smile_betweenness")(flat)
    assert r.subgoal is None and r.choice.reason == "flat"


def test_smile_betweenness_falls_back_to_interest_where_betweenness_is_zero() -> None:
    # 0 <-> 1 only: no state lies between two others, b = 0 everywhere: the factor is 1
    ctx = _ctx(_line(2), gamma=0.0, local_interest=_given_rho([0.2, 0.7]))
    assert get_subgoal_rule("smile_betweenness")(ctx).subgoal == 1


def test_fiedler_extremes_lie_in_the_two_cliques() -> None:
    f, states = fiedler_vector(BARBELL)
    assert states.tolist() == list(range(13))
    hi, lo = int(states[np.argmax(f)]), int(states[np.argmin(f)])
    cliques = ({0, 1, 2, 3, 4}, {8, 9, 10, 11, 12})
    assert any(hi in c for c in cliques) and any(lo in c for c in cliques)
    assert not any(hi in c and lo in c for c in cliques)  # one in each
    first = covering_rule(_ctx(BARBELL)).subgoal
    second = covering_rule(_ctx(BARBELL, known=(int(first),))).subgoal  # type: ignore[arg-type]
    assert {first, second} <= set().union(*cliques)
    assert any(first in c for c in cliques) and any(second in c for c in cliques)


def test_line_graph_second_eigenvector_is_monotone() -> None:
    vals, vecs, states = laplacian_eigenvectors(_line(8), 2)
    assert states.tolist() == list(range(8))
    assert np.all(np.diff(vals) >= 0) and vals[0] > 1e-9
    d = np.diff(vecs[:, 0])
    assert np.all(d > 0) or np.all(d < 0)
    # eigenoptions: the two ends of the line first (argmax then argmin of e_1)
    first = eigenoptions_rule(_ctx(_line(8))).subgoal
    second = eigenoptions_rule(_ctx(_line(8), known=(int(first),))).subgoal  # type: ignore[arg-type]
    assert {first, second} == {0, 7}


def test_sparse_eigensolver_agrees_with_the_dense_one() -> None:
    n = 450  # above the dense threshold: scipy.sparse.linalg.eigsh
    vals, vecs, _ = laplacian_eigenvectors(_line(n), 2)
    # the line's normalized Laplacian has eigenvalues 1 - cos(pi j / (n - 1)) (path graph)
    expected = 1.0 - np.cos(np.pi * np.arange(1, 3) / (n - 1))
    np.testing.assert_allclose(vals, expected, rtol=1e-6, atol=1e-10)
    d = np.diff(vecs[:, 0])
    assert np.all(d > 0) or np.all(d < 0)


def _another_cpu(monkeypatch: pytest.MonkeyPatch, seed: int) -> None:
    """``np.linalg.eigh`` as another CPU's LAPACK kernel may answer: every eigenspace in another
    orthonormal basis (a simple eigenvector may flip its sign), every number off by ~1e-13."""
    real = np.linalg.eigh
    rng = np.random.default_rng(seed)

    def eigh(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w, v = real(a)
        v = v.copy()
        i = 0
        while i < w.size:
            j = i + 1
            while j < w.size and w[j] - w[j - 1] < 1e-10:
                j += 1
            q, _ = np.linalg.qr(rng.standard_normal((j - i, j - i)))
            v[:, i:j] = v[:, i:j] @ q
            i = j
        noise = rng.uniform(-1e-13, 1e-13, size=(w.size + 1, w.size))
        return w + noise[0], v + noise[1:]

    monkeypatch.setattr(np.linalg, "eigh", eigh)


def _cycle(n: int) -> np.ndarray:
    return _walk(np.roll(np.eye(n), 1, axis=1) + np.roll(np.eye(n), -1, axis=1))


@pytest.mark.parametrize("cpu", [None, 0, 1, 2])
def test_eigenoptions_on_a_cycle_do_not_depend_on_the_eigenbasis(cpu, monkeypatch) -> None:
    # the 8-cycle's eigenvalues 1 - cos(2 pi k / 8) are double: e_1, e_2 span cos and sin of
    # 2 pi s / 8. The canonical basis starts from the projector's column of state 0: cos, peak
    # at 0, trough at 4; then sin (column 1 minus its cos part), peak at 2, trough at 6
    if cpu is not None:
        _another_cpu(monkeypatch, cpu)
    vals, vecs, _ = laplacian_eigenvectors(_cycle(8), 2)
    np.testing.assert_allclose(vals, [1 - np.cos(np.pi / 4)] * 2, atol=1e-9)
    s = np.arange(8)
    np.testing.assert_allclose(vecs[:, 0], np.cos(2 * np.pi * s / 8), atol=1e-9)
    np.testing.assert_allclose(vecs[:, 1], np.sin(2 * np.pi * s / 8), atol=1e-9)
    known: tuple[int, ...] = ()
    for _ in range(4):
        known += (int(eigenoptions_rule(_ctx(_cycle(8), known=known)).subgoal),)  # type: ignore[arg-type]
    assert known == (0, 4, 2, 6)


@pytest.mark.parametrize("cpu", [None, 0, 1, 2, 3])
def test_covering_breaks_the_tie_of_a_symmetric_graph_by_state_id(cpu, monkeypatch) -> None:
    # the 5-line's Fiedler vector is antisymmetric: f[0] = -f[4], |f| ties at both ends. The
    # first extreme entry, state 0, is signed positive and comes first; state 4 next
    if cpu is not None:
        _another_cpu(monkeypatch, cpu)
    f, _ = fiedler_vector(_line(5))
    assert f[0] == pytest.approx(1.0) and f[4] == pytest.approx(-1.0)
    assert covering_rule(_ctx(_line(5))).subgoal == 0
    assert covering_rule(_ctx(_line(5), known=(0,))).subgoal == 4


def test_sparse_eigenspaces_get_the_canonical_basis_too() -> None:
    n = 450  # above the dense threshold: a double eigenvalue from ARPACK
    vals, vecs, _ = laplacian_eigenvectors(_cycle(n), 2)
    np.testing.assert_allclose(vals, [1 - np.cos(2 * np.pi / n)] * 2, atol=1e-9)
    np.testing.assert_allclose(vecs[:, 0], np.cos(2 * np.pi * np.arange(n) / n), atol=1e-6)
    assert eigenoptions_rule(_ctx(_cycle(n))).subgoal == 0
    assert eigenoptions_rule(_ctx(_cycle(n), known=(0,))).subgoal == n // 2


def test_disconnected_model_uses_the_largest_component() -> None:
    A = np.zeros((7, 7))
    A[:5, :5] = _line(5) > 0  # a 5-line ...
    A[5, 6] = A[6, 5] = 1.0  # ... and a separate pair
    f, states = fiedler_vector(_walk(A))
    assert states.tolist() == [0, 1, 2, 3, 4]
    assert {int(states[np.argmax(f)]), int(states[np.argmin(f)])} == {0, 4}


@pytest.mark.parametrize("name", ["13x13", "10x10"])
def test_four_room_hallways_are_the_betweenness_peaks_on_the_exact_model(name: str) -> None:
    env = FourRoomEnv(name)
    doors = four_room_hallways(env)
    assert len(doors) == 4
    for s in doors:  # a doorway: walls on both sides across its passage
        r, c = env.cell(s)
        assert (env.walls[r, c - 1] and env.walls[r, c + 1]) or (
            env.walls[r - 1, c] and env.walls[r + 1, c]
        )
    P = env.transition_matrix().mean(axis=1)  # the uniform policy's exact model
    b = betweenness_scores(P)
    top = set(np.argsort(-b, kind="stable")[:12].tolist())
    near = {
        s
        for s in range(env.n_states)
        if min(
            abs(env.cell(s)[0] - env.cell(d)[0]) + abs(env.cell(s)[1] - env.cell(d)[1])
            for d in doors
        )
        <= 1
    }
    # the 12 most central states are the 4 doorways and their 8 neighbours (each doorway's two
    # neighbours lie on every shortest path through it, so they tie or exceed it)
    assert top == near
    assert all(b[d] > np.median(b) * 2 for d in doors)


def test_hallways_rule_is_an_oracle_for_four_room_only() -> None:
    env = FourRoomEnv()
    doors = four_room_hallways(env)
    P = env.transition_matrix().mean(axis=1)
    r = get_subgoal_rule("hallways")(_ctx(P, env=env))
    assert r.subgoal == doors[0] and r.choice.reason == "oracle"
    r = get_subgoal_rule("hallways")(_ctx(P, known=tuple(doors[:3]), env=env))
    assert r.subgoal == doors[3]
    assert get_subgoal_rule("hallways")(_ctx(P, known=tuple(doors), env=env)).subgoal is None
    with pytest.raises(TypeError, match="oracle for FourRoomEnv"):
        get_subgoal_rule("hallways")(_ctx(P, env=gym.make("FrozenLake-v1")))


def test_random_rule_draws_only_eligible_states_reproducibly() -> None:
    P = _line(6)
    cand = np.array([True, True, False, True, False, True])
    ctx = DiscoveryContext(
        P=sp.csr_matrix(P), counts=np.full(6, 9), candidates=cand, known_subgoals=(0,)
    )
    draws = {
        random_rule(DiscoveryContext(**{**ctx.__dict__, "rng": np.random.default_rng(i)})).subgoal
        for i in range(60)
    }
    assert draws == {1, 3, 5}
    a = random_rule(DiscoveryContext(**{**ctx.__dict__, "rng": np.random.default_rng(4)}))
    b = random_rule(DiscoveryContext(**{**ctx.__dict__, "rng": np.random.default_rng(4)}))
    assert a.subgoal == b.subgoal


def test_rules_never_pick_non_candidates_or_known_subgoals() -> None:
    cand = np.ones(13, dtype=bool)
    cand[6] = False  # betweenness' favourite is not a candidate
    ctx = DiscoveryContext(
        P=sp.csr_matrix(BARBELL), counts=np.full(13, 9), candidates=cand, known_subgoals=(5,)
    )
    assert get_subgoal_rule("betweenness")(ctx).subgoal == 7
    for name in ("eigenoptions", "covering"):
        s = get_subgoal_rule(name)(ctx).subgoal
        assert s is not None and cand[s] and s != 5


def test_unknown_rule_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="subgoal_rule must be one of"):
        get_subgoal_rule("bottleneck")
    with pytest.raises(ValueError, match="subgoal_rule must be one of"):
        SMILe(gym.make("FrozenLake-v1"), seed=0, subgoal_rule="bottleneck")


SMALL = {"babbling_episodes": 3, "acquisition_episodes": 15}


@pytest.mark.parametrize("rule", sorted(SUBGOAL_RULES))
def test_every_rule_develops_options_in_smile(rule: str) -> None:
    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=1, subgoal_rule=rule, **SMALL)
    options = agent.develop(2)
    assert len(options) == 2 and len(set(options.subgoals)) == 2
    assert [r.subgoal_rule for r in agent.records] == [rule, rule]
    assert [r.subgoal for r in agent.records] == options.subgoals
    if rule == "smile":
        assert agent.records[0].visited_interest and not agent.records[0].visited_rule_scores
    else:
        rec = agent.records[0]
        assert not rec.visited_interest
        if rule != "random":  # the random rule scores nothing
            assert len(rec.visited_rule_scores) == len(rec.visited_states) > 0
    if rule == "hallways":
        assert set(options.subgoals) <= set(four_room_hallways(FourRoomEnv()))
    again = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=1, subgoal_rule=rule, **SMALL)
    assert again.develop(2).to_bytes() == options.to_bytes()  # same seed, same bytes


def test_default_rule_is_smile_byte_for_byte() -> None:
    a = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=2, **SMALL).develop(2)
    b = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=2, subgoal_rule="smile", **SMALL)
    assert b.develop(2).to_bytes() == a.to_bytes()


def test_custom_rule_and_bad_answers() -> None:
    def last_state(ctx: DiscoveryContext) -> RuleResult:
        ok = np.flatnonzero(ctx.candidates)
        ok = [s for s in ok if s not in ctx.known_subgoals]
        return RuleResult(SubgoalChoice(int(ok[-1]), 1.0, "custom"))

    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, subgoal_rule=last_state, **SMALL)
    options = agent.develop(1)
    assert agent.records[0].subgoal_rule == "<custom callable>"
    counts = np.asarray(agent.records[0].babbling_counts)
    assert options.subgoals[0] == int(np.flatnonzero(counts >= agent.min_visits)[-1])

    def bad(ctx: DiscoveryContext) -> RuleResult:
        return RuleResult(SubgoalChoice(10_000, 1.0, "bad"))

    with pytest.raises(ValueError, match="returned subgoal 10000"):
        SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, subgoal_rule=bad, **SMALL).develop(1)


def test_rule_survives_checkpoint_and_resume(tmp_path: object) -> None:
    from pathlib import Path

    d = Path(str(tmp_path))
    env = gym.make("smile_sb3/FourRoom-v0")
    full = SMILe(env, seed=5, subgoal_rule="covering", **SMALL).develop(2)
    part = SMILe(env, seed=5, subgoal_rule="covering", checkpoint_dir=d, **SMALL)
    part.develop(1)
    resumed = SMILe.resume(d / "checkpoint.zip", env)
    assert resumed.subgoal_rule == "covering"
    assert resumed.develop(2).to_bytes() == full.to_bytes()


def test_cli_subgoal_rule_reaches_the_records(tmp_path: object) -> None:
    from pathlib import Path

    from smile_sb3.cli import main

    out = Path(str(tmp_path)) / "dev"
    rc = main(
        [
            "develop",
            "--skills",
            "1",
            "--babbling-episodes",
            "2",
            "--acquisition-episodes",
            "10",
            "--subgoal-rule",
            "betweenness",
            "--no-progress",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    records = json.loads((out / "records.json").read_text())["records"]
    assert records[0]["subgoal_rule"] == "betweenness"
    assert len(records[0]["visited_rule_scores"]) == len(records[0]["visited_states"]) > 0
