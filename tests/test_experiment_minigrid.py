"""MiniGrid rows in the experiments (issue 20): ``minigrid:<env id>[@<seed>]`` maps in
``reproduce compare`` and ``--minigrid`` worlds in ``reproduce generalize``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("minigrid")

from smile_sb3.cli import main
from smile_sb3.engine import CompiledQLearning, EngineEnv
from smile_sb3.experiments import compare, protocol, worlds
from smile_sb3.experiments import generalize as gz
from smile_sb3.experiments.settings import ProtocolSettings
from smile_sb3.wrappers.minigrid import make_minigrid

FOUR_ROOMS = "minigrid:MiniGrid-FourRooms-v0"
EMPTY = "minigrid:MiniGrid-Empty-6x6-v0"
TINY = {
    "goals": 3,
    "seeds": 2,
    "episodes": 2,
    "skills": 1,
    "babbling_episodes": 2,
    "acquisition_episodes": 3,
    "learners": "recommended",
    "playworld": False,
    "progress": False,
}


# --- the map names -------------------------------------------------------------------------------
def test_map_names_read_the_env_id_and_the_layout_seed() -> None:
    assert worlds.minigrid_map(FOUR_ROOMS) == worlds.MiniGridWorld("MiniGrid-FourRooms-v0", 0)
    assert worlds.minigrid_map(FOUR_ROOMS + "@7") == worlds.MiniGridWorld(
        "MiniGrid-FourRooms-v0", 7
    )
    assert worlds.minigrid_map("13x13") is None and worlds.minigrid_map("rooms:3") is None
    # another layout seed, another world: its goal cells (and start) differ
    assert (
        worlds.minigrid_map(FOUR_ROOMS + "@1").goal_cells()  # type: ignore[union-attr]
        != worlds.minigrid_map(FOUR_ROOMS).goal_cells()  # type: ignore[union-attr]
    )


@pytest.mark.parametrize(
    ("name", "needle"),
    [
        ("minigrid:MiniGrid-FourRoom-v0", "not a registered MiniGrid env id.*did you mean"),
        ("minigrid:MiniGrid-FourRooms-v0@x", "layout seed after '@' must be an integer"),
        ("minigrid:MiniGrid-FourRooms-v0@-1", "layout seed after '@' must be an integer"),
        ("minigrid:", "names no MiniGrid env"),
        ("minigrid:CartPole-v1", "not a registered MiniGrid env id"),
    ],
)
def test_bad_map_names_are_refused_naming_the_map(name: str, needle: str) -> None:
    with pytest.raises(ValueError, match=needle) as info:
        worlds.minigrid_map(name)
    assert repr(name) in str(info.value)
    with pytest.raises(ValueError, match=needle):
        compare.CompareConfig(maps=f"10x10,{name}").validate()


def test_the_command_refuses_a_bad_minigrid_id(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["reproduce", "compare", "--maps", "minigrid:MiniGrid-Nope-v0", "--out", str(tmp_path)]
    assert main([*argv, "--no-playworld", "--no-progress"]) == 2
    assert "'MiniGrid-Nope-v0' is not a registered MiniGrid env id" in capsys.readouterr().err
    assert not (tmp_path / "results.json").exists()


def test_missing_extra_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "minigrid", None)  # import minigrid now fails
    worlds._parse.cache_clear()
    with pytest.raises(ImportError, match=r'pip install "smile-sb3\[minigrid\]"'):
        worlds.minigrid_map(FOUR_ROOMS)
    with pytest.raises(ImportError, match=r"smile-sb3\[minigrid\]"):
        compare.CompareConfig(maps=FOUR_ROOMS).validate()
    worlds._parse.cache_clear()


def test_settings_a_minigrid_world_cannot_take() -> None:
    for kw, needle in (
        ({"step_cap": 0}, "step_cap must be >= 1"),
        ({"goal_set": "all"}, "goal_set must be 'nonstart'"),
        ({"acquisition_start": "uniform"}, "acquisition_start must be 'reset'"),
        ({"subgoal_rule": "hallways"}, "oracle"),
    ):
        with pytest.raises(ValueError, match=needle):
            ProtocolSettings(map=FOUR_ROOMS, **kw).validate()  # type: ignore[arg-type]
    ProtocolSettings(map=FOUR_ROOMS).validate()
    with pytest.raises(ValueError, match="develop_random"):
        protocol.develop_random(ProtocolSettings(map=EMPTY), 0)
    # no rule left for a MiniGrid world
    with pytest.raises(ValueError, match="no rule of rules 'hallways' can run"):
        compare.CompareConfig(maps=EMPTY, rules="hallways").validate()


# --- goals and task worlds -----------------------------------------------------------------------
def test_goals_are_free_cells_drawn_with_the_protocols_seed() -> None:
    cfg = ProtocolSettings(map=FOUR_ROOMS, goals=50, seed=3)
    goals = protocol.draw_goals(cfg)
    cells = worlds.MiniGridWorld("MiniGrid-FourRooms-v0").goal_cells()
    assert goals.shape == (50, 2)
    assert {tuple(g) for g in goals.tolist()} <= set(cells)
    assert np.array_equal(goals, protocol.draw_goals(cfg))  # the same seed, the same goals
    assert not np.array_equal(goals, protocol.draw_goals(ProtocolSettings(map=FOUR_ROOMS, seed=4)))


@pytest.mark.parametrize("goal", [(3, 3), (1, 4), (4, 1)])
def test_a_patched_goal_world_learns_as_the_tabulated_goal_env(goal: tuple[int, int]) -> None:
    """The base world with the goal patched in is the goal's env tabulated: same rewards and
    terminations on every step the learner takes, so the same episode lengths, seed for seed."""
    cfg = ProtocolSettings(map=EMPTY, step_cap=60)
    w = worlds.minigrid_map(EMPTY)
    assert w is not None
    patched = w.goal_world(cfg, w.base_world(cfg), goal)
    tabulated = EngineEnv.of(make_minigrid("MiniGrid-Empty-6x6-v0", goal=goal, max_steps=60)).world
    assert patched.step_cap == tabulated.step_cap == 60
    assert sorted(set(patched.reward.tolist())) == sorted(set(tabulated.reward.tolist()))
    assert sorted(set(patched.reward.tolist())) == [0.0, 1.0 - 0.9 / 60]
    for seed in range(3):
        runs = []
        for world in (patched, tabulated):
            model = CompiledQLearning(world, None, seed=seed, step_cap=60, learning_rate=0.6)
            model.learn(8)
            runs.append(model.episode_lengths.tolist())
        assert runs[0] == runs[1]
        assert any(n < 60 for n in runs[0])  # the goal is reached: termination patched in


def test_both_engines_learn_a_minigrid_task() -> None:
    cfg = ProtocolSettings(map=EMPTY, episodes=5, step_cap=80)
    goal = (3, 3)
    py = protocol.learn_goal(cfg, None, goal, seed=0)
    world, arrays = protocol.compiled_task({}, cfg, "q", None, goal)
    cc = protocol.learn_goal_compiled(cfg, arrays, world, seed=0)
    for res in (py, cc):
        assert len(res["lengths"]) == 5 and res["steps"] == sum(res["lengths"])
        assert all(1 <= n <= 80 for n in res["lengths"])
        assert res["truncated"] == sum(n >= 80 for n in res["lengths"])


def test_diffusion_time_of_a_minigrid_world_by_hand() -> None:
    """Empty-5x5 without options: 36 states (3 x 3 cells x 4 directions), all reachable; the
    diffusion time over them is the exact mean first-passage time of its random walk, here
    checked against a direct solve of m[s, t] = 1 + sum_k M[s, k] m[k, t] for one target."""
    cfg = ProtocolSettings(map="minigrid:MiniGrid-Empty-5x5-v0", dev_episode_steps=50)
    P, states = worlds.MiniGridWorld("MiniGrid-Empty-5x5-v0").transition_tensor(cfg)
    assert P.shape == (36, 3, 36) and len(states) == 36
    assert np.allclose(P.sum(axis=2), 1.0)
    (dt,) = protocol.diffusion_of(cfg, [None])
    M = P.mean(axis=1)
    total = 0.0
    for t in range(36):
        keep = np.arange(36) != t
        m = np.linalg.solve(np.eye(35) - M[np.ix_(keep, keep)], np.ones(35))
        total += m.sum()
    assert dt["primitive"] == pytest.approx(total / (36 * 35))
    assert dt["decisions"] == pytest.approx(dt["primitive"])  # primitives only: 1 step each
    # FourRooms: the wall cells' ids are in the observation space but not among the states
    P, states = worlds.MiniGridWorld("MiniGrid-FourRooms-v0").transition_tensor(cfg)
    assert P.shape[0] == 17 * 17 * 4 and len(states) < P.shape[0]


# --- reproduce compare ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def four_rooms_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("compare_minigrid")
    cfg = compare.CompareConfig(
        out=str(out),
        maps=f"10x10,{FOUR_ROOMS}",
        rules="smile,random,hallways",
        diffusion=False,  # ~15 s per option set on FourRooms' 1,040 states: on Empty below
        **TINY,
    )
    return compare.run(cfg), out


def test_compare_has_a_minigrid_row(four_rooms_run: tuple[dict, Path]) -> None:
    res, out = four_rooms_run
    row = res["four_room"][FOUR_ROOMS]["recommended"]
    assert list(row["summary"]) == ["q_learning", "smile", "random"]  # hallways skipped
    for totals in row["totals"].values():
        assert np.asarray(totals).shape == (2, 3)  # seeds x goals
        assert all(2 <= t <= 2 * 1000 for t in np.ravel(totals))  # 2 episodes, cap 1000
    cells = set(worlds.MiniGridWorld("MiniGrid-FourRooms-v0").goal_cells())
    assert {tuple(g) for g in res["goals"][FOUR_ROOMS]} <= cells
    assert (
        res["goals"][FOUR_ROOMS]
        == protocol.draw_goals(
            compare.CompareConfig(maps=FOUR_ROOMS, **TINY).four_room(FOUR_ROOMS, "recommended")
        ).tolist()
    )
    assert set(res["skipped_rules"]) == {FOUR_ROOMS}
    assert "oracle" in res["skipped_rules"][FOUR_ROOMS]["hallways"]
    assert res["engines"]["tasks"][FOUR_ROOMS]["used"] == "compiled"
    assert res["engines"]["development"]["used"] == "compiled"
    assert (out / "options" / f"{FOUR_ROOMS}_smile_dev1.zip").exists()
    table = (out / "table.md").read_text()
    assert f"### {FOUR_ROOMS}, recommended learner" in table
    assert "Hallways (oracle): skipped (the hallways rule is an oracle" in table
    assert (out / "subgoals.png").stat().st_size > 0
    # the Four-Room map beside it keeps all three rules
    assert list(res["four_room"]["10x10"]["recommended"]["summary"]) == [
        "q_learning",
        "smile",
        "random",
        "hallways",
    ]


def test_a_four_room_only_run_has_no_minigrid_keys(tmp_path: Path) -> None:
    cfg = compare.CompareConfig(out=str(tmp_path), maps="10x10", rules="smile", **TINY)
    res = compare.run(cfg)
    assert "skipped_rules" not in res
    assert "MiniGrid" not in (tmp_path / "table.md").read_text()


def test_every_graph_rule_runs_on_a_minigrid_world(tmp_path: Path) -> None:
    rules = "smile,betweenness,eigenoptions,covering,random"
    cfg = compare.CompareConfig(
        out=str(tmp_path),
        maps=EMPTY,
        rules=rules,
        figures=False,
        engine="python",
        **{**TINY, "seeds": 1},
    )
    res = compare.run(cfg)
    assert list(res["four_room"][EMPTY]["recommended"]["summary"])[1:] == rules.split(",")
    assert "skipped_rules" not in res
    assert res["engines"]["tasks"][EMPTY]["used"] == "python"
    for rule, sets in res["subgoals"][EMPTY].items():
        assert len(sets) == 1 and all(len(s) == 1 for s in sets), rule
    dt = res["diffusion_time"][EMPTY]  # over the reachable states, as the hand check above
    assert list(dt) == ["q_learning", *rules.split(",")] and len(dt["smile"]) == 1
    assert all(v > 0 for vs in dt.values() for v in vs)


# --- reproduce generalize ------------------------------------------------------------------------
GEN = [
    *("--families", "open", "--maps-per-family", "1"),
    *("--selection-seeds", "0", "--evaluation-seeds", "100"),
    *("--rules", "smile,random", "--goals", "2", "--seeds", "1"),
    *("--episodes", "2", "--babbling-episodes", "2", "--acquisition-episodes", "3"),
    "--no-progress",
]


def test_generalize_reports_minigrid_worlds_as_their_own_rows(tmp_path: Path) -> None:
    out = tmp_path / "gen"
    argv = ["reproduce", "generalize", *GEN, "--minigrid", "MiniGrid-Empty-6x6-v0@1"]
    assert main([*argv, "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert [r["map"] for r in res["maps"]] == ["open:0", "open:100"]  # the families as before
    assert set(res["families"]) == {"open"} and set(res["verdicts"]) == {"open"}
    (rec,) = res["minigrid"]
    assert (rec["map"], rec["family"], rec["seed"], rec["set"]) == (
        "minigrid:MiniGrid-Empty-6x6-v0@1",
        "minigrid",
        1,
        "fixed",
    )
    assert rec["free_cells"] == len(worlds.MiniGridWorld("MiniGrid-Empty-6x6-v0", 1).goal_cells())
    assert set(rec["rules"]) == {"smile", "random"}
    r = rec["rules"]["smile"]
    assert r["steps_saved_per_task"] == pytest.approx(rec["q_learning"]["mean"] - r["mean"])
    assert res["config"]["minigrid"] == "MiniGrid-Empty-6x6-v0@1"
    assert res["config"]["minigrid_maps"] == {"minigrid:MiniGrid-Empty-6x6-v0@1": "fixed"}
    cmp = json.loads((out / "compare" / "results.json").read_text())
    summary = cmp["four_room"]["minigrid:MiniGrid-Empty-6x6-v0@1"][gz.LEARNER]["summary"]
    assert summary["smile"]["ratio_mean"] == r["ratio_mean"]
    table = (out / "table.md").read_text()
    assert "### MiniGrid worlds" in table and "selection / evaluation split does not apply" in table
    assert "| MiniGrid-Empty-6x6-v0@1 |" in table


def test_generalize_without_minigrid_keeps_its_config() -> None:
    d = gz.GeneralizeConfig().results_config()
    assert "minigrid" not in d and "minigrid_maps" not in d
    cfg = gz.GeneralizeConfig(minigrid="MiniGrid-FourRooms-v0, minigrid:MiniGrid-Empty-6x6-v0@2")
    assert cfg.minigrid_list() == (FOUR_ROOMS, "minigrid:MiniGrid-Empty-6x6-v0@2")
    assert cfg.compare().map_list()[-2:] == cfg.minigrid_list()
    with pytest.raises(ValueError, match="twice"):
        gz.GeneralizeConfig(
            minigrid="MiniGrid-FourRooms-v0,minigrid:MiniGrid-FourRooms-v0"
        ).validate()
    with pytest.raises(ValueError, match="not a registered MiniGrid env id"):
        gz.GeneralizeConfig(minigrid="MiniGrid-Nope-v0").validate()


def test_table1_experiments_refuse_a_minigrid_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """four-room and sweep run Table 1's Random baseline (goal states): Four-Room maps only."""
    from smile_sb3.experiments import sweep

    argv = ["reproduce", "four-room", "--map", FOUR_ROOMS, "--out", str(tmp_path / "fr")]
    assert main([*argv, "--no-progress"]) == 2
    assert "reproduce four-room runs Four-Room maps" in capsys.readouterr().err
    assert not (tmp_path / "fr").exists()
    with pytest.raises(ValueError, match="reproduce sweep runs Four-Room maps"):
        sweep.SweepConfig(maps=f"10x10,{FOUR_ROOMS}").validate()


def test_minigrid_results_identical_for_any_jobs(tmp_path: Path) -> None:
    outs = []
    for jobs in (1, 2):
        out = tmp_path / f"jobs{jobs}"
        cfg = compare.CompareConfig(
            out=str(out), maps=EMPTY, rules="smile,random", jobs=jobs, figures=False, **TINY
        )
        compare.run(cfg)
        outs.append((out / "results.json").read_bytes())
    assert outs[0] == outs[1]
