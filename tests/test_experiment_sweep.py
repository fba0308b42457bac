"""``smile-sb3 reproduce sweep`` at tiny sizes: factors, shared development, summaries,
honest selection, determinism across --jobs and backends."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments import four_room as fr
from smile_sb3.experiments import protocol, sweep

TINY = dict(
    goals=3,
    seeds=2,
    episodes=10,
    maps="10x10",
    criterion_map="10x10",
    learners="smdp,both",
    epsilons="0.2",
    initiations="most_visited,all",
    terminations="subgoal",
    skills="2",
    babbling_episodes=5,
    acquisition_episodes=10,
    report_top=2,
    progress=False,
    figures=False,
)


def _cfg(tmp: Path, **kw: Any) -> sweep.SweepConfig:
    return sweep.SweepConfig(**{**TINY, "out": str(tmp), **kw})  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path, int]:
    """One tiny sweep (jobs=1), with the number of SMILe development runs it made."""
    out = tmp_path_factory.mktemp("sweep1")
    calls = []
    real = protocol.develop_smile

    def counting(cfg: fr.FourRoomConfig, dev: int, until_flat: bool = False) -> dict[str, Any]:
        calls.append((cfg.map, cfg.seed, dev))
        return real(cfg, dev, until_flat)

    mp = pytest.MonkeyPatch()
    mp.setattr(protocol, "develop_smile", counting)
    try:
        res = sweep.run(_cfg(out))
    finally:
        mp.undo()
    return res, out, len(calls)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("learners", "smdp,fast", "learners must be"),
        ("learners", "smdp,smdp", "learners must be"),
        ("epsilons", "0.1,x", "epsilons must be"),
        ("epsilons", "1.5", "epsilons must be"),
        ("initiations", "sometimes", "initiations must be"),
        ("terminations", "never", "terminations must be"),
        ("skills", "0", "skills must be"),
        ("skills", "4,flatter", "skills must be"),
        ("criterion_map", "13x13", "criterion_map must be one of the maps 10x10"),
        ("evaluation_seed", 1, "selection_seed and evaluation_seed must differ"),
        ("backend", "spark", "backend must be one of local, ray"),
        ("report_top", 0, "report_top must be an integer >= 1"),
        ("maps", "10x10,nomap", "map"),
    ],
)
def test_bad_factors_raise_naming_them(tmp_path: Path, field: str, value: Any, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        _cfg(tmp_path, **{field: value}).validate()


def test_configurations_are_the_factor_product() -> None:
    cfg = sweep.SweepConfig(
        learners="smdp,intra,both_primitives",
        epsilons="0.05,0.2",
        initiations="all",
        terminations="subgoal,learned",
        skills="4,flat",
    )
    cs = sweep.configurations(cfg)
    assert len(cs) == 3 * 2 * 1 * 2 * 2
    assert len({c["name"] for c in cs}) == len(cs)
    fc = cfg.four_room("10x10", 7, "flat", "learned", "intra", 0.05)
    assert (fc.interrupt, fc.intra_option, fc.tie_break) == (False, True, "random")
    assert fc.exploration_rate == 0.05 and fc.skills == cfg.max_skills and fc.seed == 7
    # development does not depend on the task learner's epsilon
    assert fc.smile_arguments()["exploration_rate"] == cfg.development_exploration_rate
    assert fc.smile_arguments()["option_termination"] == "learned"


def test_development_is_shared_between_learners(tiny: tuple[dict[str, Any], Path, int]) -> None:
    res, _, n_calls = tiny
    # one SMILe run per (phase, map, termination, skills, seed): not one per learner/initiation
    assert n_calls == 2 * 1 * 1 * 1 * TINY["seeds"]
    sel = res["selection"]
    assert list(sel["development"]) == ["10x10|term=subgoal|skills=2"]
    a = "smdp|eps=0.2|init=most_visited|term=subgoal|skills=2"
    b = "both|eps=0.2|init=most_visited|term=subgoal|skills=2"
    ta, tb = (
        sel["configurations"][a]["10x10"]["totals"],
        sel["configurations"][b]["10x10"]["totals"],
    )
    assert ta["smile"] != tb["smile"]  # the learner differs, the option bytes do not
    # the shared option set is exactly what develop_smile produces for that key
    cfg = _cfg(Path("."))
    fc = cfg.four_room("10x10", cfg.selection_seed, "2", "subgoal")
    assert (
        fr.develop_smile(fc, 0)["subgoals"]
        == sel["development"]["10x10|term=subgoal|skills=2"][0]["smile_subgoals"]
    )


def test_summaries_follow_from_the_totals(tiny: tuple[dict[str, Any], Path, int]) -> None:
    res, _, _ = tiny
    for name, per_map in res["selection"]["configurations"].items():
        r = per_map["10x10"]
        t = {m: np.array(v, dtype=float) for m, v in r["totals"].items()}
        assert t["smile"].shape == (TINY["seeds"], TINY["goals"])
        for m in ("smile", "random"):
            s = r["summary"][m]
            ratio_mean = (t[m].mean(axis=1) / t["q_learning"].mean(axis=1)).mean()
            ratio_max = (t[m].max(axis=1) / t["q_learning"].max(axis=1)).mean()
            assert s["ratio_mean"] == pytest.approx(ratio_mean, rel=1e-12), name
            assert s["ratio_max"] == pytest.approx(ratio_max, rel=1e-12), name
            assert s["win_rate"] == float(np.mean(t[m] < t["q_learning"]))
            assert s["ratio_mean_ci"][0] <= s["ratio_mean"] <= s["ratio_mean_ci"][1]
        # Q-learning does not depend on the option factors: the same tasks, the same totals
        same = [
            v["10x10"]["totals"]["q_learning"]
            for k, v in res["selection"]["configurations"].items()
            if k.split("|")[:2] == name.split("|")[:2]
        ]
        assert all(x == same[0] for x in same)


def test_curve_summary_by_hand() -> None:
    # two tasks of 10 episodes: (steps, ep1, eps 2-10, last 10)
    parts = np.array([[100, 19, 81, 90], [50, 11, 39, 40]])
    assert sweep.curve_summary(parts, 10) == {
        "episode_1": 15.0,
        "episodes_2_10": (81 + 39) / 2 / 9,
        "last_10": (90 + 40) / 2 / 10,
    }


def test_selection_picks_the_argmin_and_reports_on_the_evaluation_set(
    tiny: tuple[dict[str, Any], Path, int],
) -> None:
    res, out, _ = tiny
    sel, ev = res["selection"], res["evaluation"]
    crit = {
        n: (
            v["10x10"]["summary"]["smile"]["ratio_mean"],
            v["10x10"]["summary"]["smile"]["ratio_max"],
        )
        for n, v in sel["configurations"].items()
    }
    assert len(crit) == 4
    best = min(crit, key=lambda n: crit[n])
    assert sel["ranking"][0] == best
    assert [crit[n] for n in sel["ranking"]] == sorted(crit.values())
    assert sel["chosen"] == sel["ranking"][: TINY["report_top"]]
    assert list(ev["configurations"]) == sel["chosen"]
    assert sel["seed"] == 1 and ev["seed"] == 0
    cfg = _cfg(out)
    for seed, phase in ((1, sel), (0, ev)):
        goals = fr.draw_goals(dataclasses.replace(cfg.four_room("10x10", seed, "2"))).tolist()
        assert phase["goals"]["10x10"] == goals
    assert sel["goals"] != ev["goals"]
    table = (out / "table.md").read_text()
    assert "Evaluation set (base seed 0)" in table and "Selection set (base seed 1)" in table
    assert json.loads((out / "results.json").read_text())["selection"]["chosen"] == sel["chosen"]


def test_jobs_do_not_change_the_results(
    tiny: tuple[dict[str, Any], Path, int], tmp_path: Path
) -> None:
    _, out, _ = tiny
    sweep.run(_cfg(tmp_path, jobs=2))
    assert (tmp_path / "results.json").read_bytes() == (out / "results.json").read_bytes()


@pytest.mark.skipif(
    importlib.util.find_spec("ray") is None,
    reason="Ray is not installed (pip install 'smile-sb3[ray]'); the ray backend is untested here",
)
def test_ray_backend_equals_local(tiny: tuple[dict[str, Any], Path, int], tmp_path: Path) -> None:
    import ray

    _, out, _ = tiny
    ray.init(num_cpus=2, include_dashboard=False)
    try:
        res = sweep.run(_cfg(tmp_path, backend="ray"))
    finally:
        ray.shutdown()
    assert res["timing"]["backend"] == "ray"
    assert (tmp_path / "results.json").read_bytes() == (out / "results.json").read_bytes()


def test_ray_backend_without_ray_says_how_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import builtins

    real = builtins.__import__

    def no_ray(name: str, *a: Any, **k: Any) -> Any:
        if name == "ray":
            raise ImportError("No module named 'ray'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    with pytest.raises(RuntimeError, match=r"smile-sb3\[ray\]"):
        sweep.run(_cfg(tmp_path, backend="ray"))


def test_cli_registers_reproduce_sweep(capsys: pytest.CaptureFixture[str]) -> None:
    from smile_sb3.cli import build_parser

    with pytest.raises(SystemExit):
        build_parser().parse_args(["reproduce", "sweep", "--help"])
    text = capsys.readouterr().out
    for flag in ("--backend", "--address", "--selection-seed", "--evaluation-seed", "--skills"):
        assert flag in text


def test_shortest_paths_by_hand() -> None:
    d = sweep.shortest_paths("13x13")
    assert (d >= 0).all() and (d == d.T).all() and (np.diag(d) == 0).all()
    env = FourRoomEnv("13x13")
    # start (1, 1) to the top hallway (3, 6) inside the first room: 2 down + 5 right
    assert d[env.state(1, 1), 25] == 7 and env.cell(25) == (3, 6)
    # (1, 1) to its neighbour and across the top hallway to (3, 7)
    assert d[env.state(1, 1), env.state(1, 2)] == 1
    assert d[env.state(1, 1), env.state(3, 7)] == 8


def _hand_results() -> dict[str, Any]:
    """Two seeds, three goals on 13x13; seed 0's subgoal is the goal 25, seed 1's is state 0."""
    return {
        "configurations": [{"name": "c", "termination": "subgoal", "skills": "4"}],
        "evaluation": {
            "goals": {"13x13": [25, 0, 103]},
            "development": {
                "13x13|term=subgoal|skills=4": [{"smile_subgoals": [25]}, {"smile_subgoals": [0]}]
            },
            "configurations": {
                "c": {
                    "13x13": {
                        "totals": {
                            "q_learning": [[100, 200, 400], [100, 200, 400]],
                            "smile": [[50, 300, 900], [150, 100, 500]],
                            "random": [[1, 1, 1], [1, 1, 1]],
                        }
                    }
                }
            },
        },
    }


def test_goal_breakdown_pairs_tasks_by_distance_to_the_nearest_subgoal() -> None:
    res = _hand_results()
    d = sweep.shortest_paths("13x13")
    near = np.array([[d[g, s] for g in (25, 0, 103)] for s in (25, 0)])
    assert near[0, 0] == 0 and near[1, 1] == 0 and near[0, 2] >= 8 and near[1, 2] >= 8
    assert 3 <= near[1, 0] <= 7 and 3 <= near[0, 1] <= 7  # 7 both ways
    b = sweep.goal_breakdown(res, "evaluation", "c", edges=(0, 3, 8))["13x13"]
    rows = {r["distance"]: r for r in b["bins"]}
    assert list(rows) == ["0-2", "3-7", ">= 8"]
    # distance 0: (seed 0, goal 25) 50 vs 100 and (seed 1, goal 0) 100 vs 200
    assert rows["0-2"]["tasks"] == pytest.approx(2 / 6)
    assert rows["0-2"]["ratio"] == pytest.approx(150 / 300)
    assert rows["0-2"]["wins"] == 1.0
    assert rows["0-2"]["net"] == pytest.approx((-50 - 100) / 2)
    # distance 7: (seed 0, goal 0) 300 vs 200 and (seed 1, goal 25) 150 vs 100
    assert rows["3-7"]["ratio"] == pytest.approx(450 / 300) and rows["3-7"]["wins"] == 0.0
    assert rows[">= 8"]["ratio"] == pytest.approx(1400 / 800)
    assert b["net_per_seed"] == pytest.approx(sum(r["net"] for r in b["bins"]))
    assert b["max_goal_distance"] == [int(near[0, 2]), int(near[1, 2])]
    assert b["max_goal_q_ratio"] == [pytest.approx(900 / 400), pytest.approx(500 / 400)]
    text = sweep.format_breakdown(res, "evaluation", "c")
    assert "| 0 | 33.3% | 0.500 | 100.0% | -75 |" in text  # default bins: 0, 1-2, 3-4, 5-7, >= 8


def test_report_only_rewrites_the_reports_from_results_json(
    tiny: tuple[dict[str, Any], Path, int], tmp_path: Path
) -> None:
    _, out, _ = tiny
    assert (out / "breakdown.md").is_file() and not (out / "heatmap.png").exists()
    with pytest.raises(FileNotFoundError, match="report_only needs a finished sweep"):
        sweep.run(_cfg(tmp_path, report_only=True))
    (tmp_path / "results.json").write_bytes((out / "results.json").read_bytes())
    sweep.run(_cfg(tmp_path, report_only=True, figures=True))
    for name in ("table.md", "breakdown.md"):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name
    assert (tmp_path / "heatmap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (tmp_path / "timing.json").exists()  # nothing was run
