"""Four-Room Table 1 experiment: tiny protocol run, --jobs invariance, exact diffusion times,
option models and bootstrap CIs on inputs small enough to check by hand."""

from __future__ import annotations

import dataclasses
import json
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from smile_sb3 import Option, OptionSet, OptionsWrapper
from smile_sb3.cli import main
from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments.analysis import (
    decision_model,
    diffusion_time,
    diffusion_times,
    exact_solve,
    mean_first_passage_times,
    option_models,
)
from smile_sb3.experiments.four_room import METHODS, FourRoomConfig, format_table, run
from smile_sb3.experiments.runner import run_tasks, task_seed
from smile_sb3.experiments.settings import dataclass_field_docs
from smile_sb3.experiments.stats import bootstrap_ci

TINY = [
    "--goals", "10", "--seeds", "1", "--episodes", "4", "--density-runs", "2",
    "--babbling-episodes", "4", "--acquisition-episodes", "15", "--step-cap", "3000",
    "--seed", "3",
]  # fmt: skip


# --- the protocol at a tiny scale ------------------------------------------------------------
@pytest.mark.filterwarnings("ignore:SMILe. the interest function is flat")  # tiny budgets
def test_tiny_protocol_files_table_and_jobs_invariance(tmp_path: Path, capsys) -> None:
    out1, out2 = tmp_path / "j1", tmp_path / "j2"
    assert main(["reproduce", "four-room", *TINY, "--jobs", "1", "--out", str(out1)]) == 0
    printed = capsys.readouterr().out
    assert "| SMILe |" in printed and "primitive steps" in printed
    assert main(
        ["reproduce", "four-room", *TINY, "--jobs", "2", "--out", str(out2), "--no-figures",
         "--no-progress"]
    ) == 0  # fmt: skip
    for name in ("results.json", "table.md", "fig3_subgoal_density.png", "learning_curves.png"):
        assert (out1 / name).stat().st_size > 0, name
    assert sorted(p.name for p in (out1 / "options").iterdir()) == [
        "random_dev0.zip",
        "smile_dev0.zip",
    ]
    out3 = tmp_path / "j2-again"
    assert main(
        ["reproduce", "four-room", *TINY, "--jobs", "2", "--out", str(out3), "--no-figures",
         "--no-progress"]
    ) == 0  # fmt: skip
    # the same bytes whatever --jobs is, and run to run: wall times live in timing.json
    assert (out1 / "results.json").read_bytes() == (out2 / "results.json").read_bytes()
    assert (out2 / "results.json").read_bytes() == (out3 / "results.json").read_bytes()
    r1 = json.loads((out1 / "results.json").read_text())
    assert "timing" not in r1
    timing = json.loads((out1 / "timing.json").read_text())
    assert timing["jobs"] == 1 and timing["wall_s"] > 0 and timing["task_primitive_steps"] > 0
    assert (out1 / "table.md").read_text() == (out2 / "table.md").read_text()
    # shapes
    assert len(r1["goals"]) == 10 and 0 not in r1["goals"]  # the start is not a goal
    for m in METHODS:
        t = np.asarray(r1["totals"][m])
        assert t.shape == (1, 10) and (t >= 4).all()
        assert len(r1["curves"][m]["mean"]) == 4
    assert np.asarray(r1["subgoal_density"]).shape == (4, 104)
    n_subgoals = sum(len(d["subgoals"]) for d in r1["development"]["smile"])
    assert 2 <= n_subgoals <= 2 * 4 and len(r1["development"]["smile"]) == 2
    assert np.asarray(r1["subgoal_density"]).sum() == n_subgoals
    # the table: three algorithm rows and two ratio rows with our numbers beside the paper's
    table = (out1 / "table.md").read_text().splitlines()
    headers = ("| Algorithm", "| Ratio", "| Option set")
    rows = [ln for ln in table if ln.startswith("| ") and not ln.startswith(headers)]
    names = [ln.split("|")[1].strip() for ln in rows]
    assert names[:5] == [
        "Q-Learning", "Random (options to random goals)", "SMILe",
        "SMILe / Q-Learning", "Random / Q-Learning",
    ]  # fmt: skip
    assert all(len(ln.split("|")) == 7 for ln in rows[:3])  # 5 columns
    assert "1.293e4" in rows[0] and "3.569e4" in rows[0] and "0.957e4" in rows[2]
    assert format_table(r1) == (out1 / "table.md").read_text()
    dt = r1["diffusion_time"]
    assert dt["q_learning"]["primitive"][0] == pytest.approx(dt["q_learning"]["decisions"][0])


def test_step_cap_and_hyperparameters_are_used(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    base = dict(
        goals=3, seeds=1, episodes=3, density_runs=1, babbling_episodes=3,
        acquisition_episodes=10, diffusion=False, figures=False, progress=False,
    )  # fmt: skip
    # a cap of 30 binds (some totals reach 3 * 30) and leaves room for epsilon to matter (at 5,
    # every run ends the same way whatever epsilon: Q stays 0 until the goal is first reached)
    capped = run(FourRoomConfig(**base, step_cap=30, out=str(tmp_path / "a")))
    for m in METHODS:
        t = np.asarray(capped["totals"][m])
        assert (t <= 3 * 30).all()
    assert any((np.asarray(capped["totals"][m]) == 3 * 30).any() for m in METHODS)
    # the task learners (on either engine) get the configured hyperparameters
    import smile_sb3.engine as engine_mod
    import smile_sb3.experiments.protocol as protocol

    seen: list[tuple[str, float, float, float]] = []

    def spy(name: str, cls: Any) -> Any:
        def make(*args: Any, **kw: Any) -> Any:
            seen.append((name, kw["exploration_rate"], kw["learning_rate"], kw["gamma"]))
            return cls(*args, **kw)

        return make

    monkeypatch.setattr(protocol, "OptionQLearning", spy("python", protocol.OptionQLearning))
    monkeypatch.setattr(
        engine_mod, "CompiledQLearning", spy("compiled", engine_mod.CompiledQLearning)
    )
    cfg = FourRoomConfig(
        **base, step_cap=30, exploration_rate=1.0, learning_rate=0.3, gamma=0.9,
        out=str(tmp_path / "b"),
    )  # fmt: skip
    for engine in ("compiled", "python"):
        seen.clear()
        other = run(dataclasses.replace(cfg, engine=engine, out=str(tmp_path / engine)))
        assert other["config"]["exploration_rate"] == 1.0
        # one task learner per goal, seed and method, all on the engine asked for
        assert len(seen) == 3 * len(METHODS)
        assert {s for s in seen} == {(engine, 1.0, 0.3, 0.9)}


def test_bad_arguments_are_one_line_errors(tmp_path: Path, capsys) -> None:
    with pytest.raises(ValueError, match="goals"):
        FourRoomConfig(goals=0).validate()
    with pytest.raises(ValueError, match="goal_set"):
        FourRoomConfig(goal_set="far").validate()
    with pytest.raises(ValueError, match="gamma"):
        FourRoomConfig(gamma=1.0).validate()
    # a rule through smile_kwargs would silently replace every rule of a compare run
    with pytest.raises(ValueError, match="smile_kwargs must not set subgoal_rule.*--rules"):
        FourRoomConfig(smile_kwargs={"subgoal_rule": "betweenness"}).validate()
    assert main(["reproduce", "four-room", "--step-cap", "-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("smile-sb3: error:") and "step_cap" in err and "\n" not in err


def test_every_config_field_is_documented() -> None:
    docs = dataclass_field_docs(FourRoomConfig)
    assert {f.name for f in dataclasses.fields(FourRoomConfig)} == set(docs)


# --- seeds and pools -------------------------------------------------------------------------
def _square(x: int) -> int:
    return x * x


def test_task_seed_and_run_tasks_order() -> None:
    assert task_seed(1, 2, 3) == task_seed(1, 2, 3) != task_seed(1, 3, 2)
    with pytest.raises(ValueError):
        task_seed(-1)
    xs = list(range(20))
    assert run_tasks(_square, xs, 2, progress=False) == [x * x for x in xs]
    assert run_tasks(_square, xs, 1, progress=False) == [x * x for x in xs]


# --- bootstrap -------------------------------------------------------------------------------
def test_bootstrap_ci_trivial_inputs() -> None:
    assert bootstrap_ci([2.5]) == (2.5, 2.5)
    assert bootstrap_ci([4.0, 4.0, 4.0, 4.0]) == (4.0, 4.0)
    lo, hi = bootstrap_ci([0.0, 1.0], n_resamples=4000, seed=1)
    assert lo == 0.0 and hi == 1.0  # resamples of two values: means 0, 0.5 or 1
    lo, hi = bootstrap_ci(np.arange(100.0), seed=0)
    assert lo < 49.5 < hi and hi - lo < 25
    assert bootstrap_ci([1.0, 5.0], statistic=np.max, seed=0) == (1.0, 5.0)
    with pytest.raises(ValueError):
        bootstrap_ci([])
    with pytest.raises(ValueError):
        bootstrap_ci([1.0, 2.0], confidence=1.0)


# --- diffusion time and option models, by hand -----------------------------------------------
PATH3 = np.array([[[0.0, 1.0, 0.0]], [[0.5, 0.0, 0.5]], [[0.0, 1.0, 0.0]]])
"""A 3-state path 0 - 1 - 2 with one action: a uniform random step to a neighbour."""


def _option_0_to_2() -> OptionSet:
    # the only primitive everywhere, subgoal 2, may start in state 0 only
    opt = Option(np.zeros(3, dtype=np.int64), 2, np.array([True, False, False]), n_actions=1)
    return OptionSet(1, 3, None, [opt])


def test_diffusion_time_two_and_three_state_chains() -> None:
    swap = np.array([[[0.0, 1.0]], [[1.0, 0.0]]])
    assert diffusion_time(swap) == pytest.approx(1.0)
    # hitting times 0->1: 1, 2->1: 1, 1->0: 3, 1->2: 3, 0->2: 4, 2->0: 4
    assert diffusion_time(PATH3) == pytest.approx(16 / 6)
    assert diffusion_time(PATH3, unit="decisions") == pytest.approx(16 / 6)


def test_exact_solve_agrees_with_lapack_and_refuses_a_singular_matrix() -> None:
    rng = np.random.default_rng(0)
    A, B = rng.standard_normal((30, 30)), rng.standard_normal((30, 3))
    np.testing.assert_allclose(exact_solve(A, B), np.linalg.solve(A, B), rtol=1e-9, atol=1e-12)
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        exact_solve(np.array([[1.0, 2.0], [2.0, 4.0]]), np.eye(2))
    with pytest.raises(ValueError, match=r"B of shape \(n, k\), got A \(2, 2\) and B \(2,\)"):
        exact_solve(np.eye(2), np.ones(2))
    with pytest.raises(ValueError, match=r"got A \(2, 3\)"):
        exact_solve(np.ones((2, 3)), np.ones((2, 1)))


def test_diffusion_time_does_not_ask_lapack(monkeypatch) -> None:
    # LAPACK's last digits depend on the CPU's kernel and threads: the first-passage times
    # are solved by exact_solve, elementwise arithmetic only
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("LAPACK called")

    for name in ("solve", "inv", "lstsq", "pinv"):
        monkeypatch.setattr(np.linalg, name, refuse)
    assert diffusion_times(PATH3) == pytest.approx({"primitive": 16 / 6, "decisions": 16 / 6})
    with pytest.raises(ValueError, match="not irreducible"):  # 0 <-> 1, 2 alone
        mean_first_passage_times(np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, 1]]))
    with pytest.raises(ValueError, match="not irreducible"):  # 2 is left and never re-entered
        mean_first_passage_times(np.array([[0.0, 1, 0], [1, 0, 0], [0.5, 0.5, 0]]))


def test_option_model_and_diffusion_with_an_option_by_hand() -> None:
    os3 = _option_0_to_2()
    # from 0 the option walks 0 -> 1 -> (0 | 2) ...: D0 = 1 + D1, D1 = 1 + D0 / 2 -> D0 = 4
    (m,) = option_models(PATH3, os3, max_option_steps=None)
    assert m.duration[0] == pytest.approx(4.0)
    assert m.termination[0].tolist() == pytest.approx([0.0, 0.0, 1.0])
    assert m.termination[1].sum() == 0.0  # not in the initiation set
    (mc,) = option_models(PATH3, os3, max_option_steps=1000)
    assert mc.duration[0] == pytest.approx(4.0) and mc.interrupted[0] < 1e-12
    dm = decision_model(PATH3, os3, None)
    assert dm.transition[0].tolist() == pytest.approx([0.0, 0.5, 0.5])
    assert dm.duration.tolist() == pytest.approx([2.5, 1.0, 1.0])
    # primitive steps: h01 = 3, h02 = 4, h10 = 3, h12 = 3, h20 = 4, h21 = 1 -> 18 / 6
    # decisions:       h01 = 1.5, h02 = 2, h10 = 3, h12 = 2, h20 = 4, h21 = 1 -> 13.5 / 6
    assert diffusion_times(PATH3, os3, None) == pytest.approx({"primitive": 3.0, "decisions": 2.25})
    # capped after one primitive step, the option is a copy of the primitive from state 0
    (m1,) = option_models(PATH3, os3, max_option_steps=1)
    assert m1.duration[0] == 1.0 and m1.interrupted[0] == pytest.approx(1.0)
    assert m1.termination[0].tolist() == pytest.approx([0.0, 1.0, 0.0])
    assert diffusion_time(PATH3, os3, 1) == pytest.approx(16 / 6)


def test_option_model_respects_extra_termination_states() -> None:
    opt = Option(np.zeros(3, dtype=np.int64), 2, np.array([True, False, False]), n_actions=1)
    opt.set_termination([False, True, False])  # beta = 1 in state 1 too: a one-step option
    (m,) = option_models(PATH3, OptionSet(1, 3, None, [opt]), max_option_steps=None)
    assert m.duration[0] == pytest.approx(1.0)
    assert m.termination[0].tolist() == pytest.approx([0.0, 1.0, 0.0])


def test_option_that_loops_needs_a_cap() -> None:
    # states 0 <-> 1 swap, state 2 unreachable: the option to 2 never terminates
    P = np.array([[[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]]])
    opt = Option(np.zeros(3, dtype=np.int64), 2, np.array([True, True, False]), n_actions=1)
    os_ = OptionSet(1, 3, None, [opt])
    with pytest.raises(ValueError, match="loop forever"):
        option_models(P, os_, max_option_steps=None)
    (m,) = option_models(P, os_, max_option_steps=5)
    assert m.duration[0] == 5.0 and m.interrupted[0] == 1.0
    assert m.termination[0].tolist() == [0.0, 1.0, 0.0]  # 5 swaps: stopped in state 1


def test_mean_first_passage_times_match_direct_solves() -> None:
    rng = np.random.default_rng(0)
    M = rng.random((6, 6))
    M /= M.sum(axis=1, keepdims=True)
    d = rng.random(6) + 0.5
    m = mean_first_passage_times(M, d)
    for t in range(6):
        keep = np.arange(6) != t
        h = np.linalg.solve(np.eye(5) - M[np.ix_(keep, keep)], d[keep])
        assert m[keep, t] == pytest.approx(h)


def _towards(env: FourRoomEnv, target: int) -> np.ndarray:
    """Deterministic shortest-path primitive policy to ``target`` (BFS on the map)."""
    P = env.transition_matrix()
    succ = np.array([[int(np.argmax(P[s, a])) for a in range(4)] for s in range(env.n_states)])
    dist = np.full(env.n_states, 10**9)
    dist[target] = 0
    q = deque([target])
    while q:
        s = q.popleft()
        for s2 in range(env.n_states):
            if dist[s2] > dist[s] + 1 and s in succ[s2]:
                dist[s2] = dist[s] + 1
                q.append(s2)
    return np.array([int(np.argmin(dist[succ[s]])) for s in range(env.n_states)])


def test_option_models_match_monte_carlo_with_a_hierarchy() -> None:
    env = FourRoomEnv()
    o1 = Option(_towards(env, 25), 25, n_actions=4)  # to the top hallway
    pol2 = _towards(env, 62)  # to the right hallway, calling o1 in the top-left room
    top_left = [s for s in range(env.n_states) if env.cell(s)[0] < 6 and env.cell(s)[1] < 6]
    pol2[top_left] = 4
    o2 = Option(pol2, 62, n_actions=5)
    os_ = OptionSet(4, env.n_states, None, [o1, o2])
    m = option_models(env.transition_matrix(), os_, max_option_steps=1000)[1]
    wrapper = OptionsWrapper(env, os_, gamma=0.9)
    wrapper.reset(seed=0)
    steps = []
    for _ in range(1500):
        wrapper.reset()
        _, _, _, _, info = wrapper.step(5)
        steps.append(info["option_steps"])
        assert wrapper.state == 62
    se = np.std(steps) / np.sqrt(len(steps))
    assert abs(np.mean(steps) - m.duration[0]) < 4 * se
    assert m.termination[0, 62] == pytest.approx(1.0)


def test_random_baseline_options_and_initiation_override() -> None:
    from smile_sb3.experiments.four_room import develop_random

    cfg = FourRoomConfig(acquisition_episodes=5, skills=3)
    learned = develop_random(cfg, 0)
    assert len(set(learned["subgoals"])) == 3 and 0 not in learned["subgoals"]
    os_ = OptionSet.from_bytes(bytes.fromhex(learned["options"]))
    assert [o.n_actions for o in os_] == [4, 5, 6]  # later options may call earlier ones
    assert develop_random(cfg, 0)["options"] == learned["options"]  # seeded by (seed, dev)
    assert develop_random(cfg, 1)["subgoals"] != learned["subgoals"]
    every = develop_random(dataclasses.replace(cfg, initiation="all"), 0)
    assert every["subgoals"] == learned["subgoals"]
    assert every["initiation_sizes"] == [103, 103, 103]
    assert max(learned["initiation_sizes"]) < 103


def test_uniform_acquisition_start_keeps_subgoals_and_spreads_initiation() -> None:
    from smile_sb3.experiments.four_room import develop_random

    cfg = FourRoomConfig(acquisition_episodes=8, skills=2)
    base = develop_random(cfg, 0)
    uni = develop_random(dataclasses.replace(cfg, acquisition_start="uniform"), 0)
    assert uni["subgoals"] == base["subgoals"] and uni["options"] != base["options"]
    with pytest.raises(ValueError, match="acquisition_start"):
        FourRoomConfig(acquisition_start="corner").validate()


@pytest.mark.filterwarnings("ignore:SMILe. the interest function is flat")  # tiny budgets
def test_task_learner_flags_reach_the_tasks_not_the_development(tmp_path: Path) -> None:
    args = [*TINY, "--goals", "4", "--density-runs", "1", "--no-figures", "--no-diffusion",
            "--no-progress", "--option-termination", "learned"]  # fmt: skip
    flags = ["--interrupt", "--intra-option", "--tie-break", "primitives"]
    assert main(["reproduce", "four-room", *args, *flags, "--out", str(tmp_path / "f")]) == 0
    assert main(["reproduce", "four-room", *args, *flags, "--paper-literal",
                 "--out", str(tmp_path / "p")]) == 0  # fmt: skip
    f = json.loads((tmp_path / "f" / "results.json").read_text())
    p = json.loads((tmp_path / "p" / "results.json").read_text())
    cfg = f["config"]
    assert (cfg["interrupt"], cfg["intra_option"], cfg["tie_break"]) == (True, True, "primitives")
    assert cfg["paper_literal"] is False and p["config"]["paper_literal"] is True
    assert f["development"] == p["development"]  # the same options
    assert f["totals"]["smile"] != p["totals"]["smile"]  # learned differently
    with pytest.raises(ValueError, match="tie_break must be one of"):
        FourRoomConfig(tie_break="options").validate()
    with pytest.raises(SystemExit):
        main(["reproduce", "four-room", "--tie-break", "options"])


def test_option_termination_auto_is_learned_and_the_papers_with_paper_literal() -> None:
    with pytest.warns(DeprecationWarning, match="resolved_option_termination is deprecated"):
        assert FourRoomConfig().resolved_option_termination == "learned"
    with pytest.warns(DeprecationWarning, match="resolved_option_termination is deprecated"):
        assert FourRoomConfig(paper_literal=True).resolved_option_termination == "subgoal"
    explicit = FourRoomConfig(paper_literal=True, option_termination="learned")
    assert explicit.smile_arguments()["option_termination"] == "learned"
    # "auto" without paper_literal leaves the default to SMILe (resolved there alone)
    assert FourRoomConfig().smile_arguments()["option_termination"] is None
    with pytest.raises(ValueError, match="option_termination must be 'auto', 'subgoal'"):
        FourRoomConfig(option_termination="never").validate()
    with pytest.raises(SystemExit):
        main(["reproduce", "four-room", "--option-termination", "never"])
