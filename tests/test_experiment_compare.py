"""reproduce compare: every subgoal rule through the same acquisition and the same task learner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from smile_sb3.discovery import four_room_hallways
from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments import compare, four_room

TINY = {
    "rules": "smile,betweenness,hallways",
    "maps": "10x10",
    "goals": 3,
    "seeds": 2,
    "episodes": 3,
    "skills": 2,
    "babbling_episodes": 2,
    "acquisition_episodes": 10,
    "playworld": False,
    "diffusion": True,
    "figures": False,
    "progress": False,
}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("compare")
    cfg = compare.CompareConfig(out=str(out), jobs=1, **{**TINY, "figures": True})
    return compare.run(cfg), out


def test_tables_and_files(tiny_run: tuple[dict, Path]) -> None:
    res, out = tiny_run
    for name in ("results.json", "table.md", "timing.json", "subgoals.png"):
        assert (out / name).exists(), name
    assert "timing" not in json.loads((out / "results.json").read_text())
    table = (out / "table.md").read_text()
    for label in ("SMILe (Eq. 1-2)", "Betweenness", "Hallways (oracle)", "Q-learning"):
        assert label in table
    assert set(res["four_room"]["10x10"]) == {"recommended", "paper-literal"}
    assert res["engines"]["tasks"]["10x10"]["used"] == "compiled"  # the default ran the tasks
    assert res["engines"]["development"]["used"] == "compiled"  # and the development


def test_summary_numbers_follow_from_the_totals(tiny_run: tuple[dict, Path]) -> None:
    res, _ = tiny_run
    for r in res["four_room"]["10x10"].values():
        q = np.asarray(r["totals"]["q_learning"], float)
        for rule in ("smile", "betweenness", "hallways"):
            t = np.asarray(r["totals"][rule], float)
            s = r["summary"][rule]
            assert s["mean"] == pytest.approx(t.mean(axis=1).mean())
            assert s["max"] == pytest.approx(t.max(axis=1).mean())
            assert s["ratio_mean"] == pytest.approx((t.mean(axis=1) / q.mean(axis=1)).mean())
            assert s["win_rate"] == pytest.approx(np.mean(t < q))
            assert s["mean_ci"][0] <= s["mean"] <= s["mean_ci"][1]


def test_smile_rule_is_table1s_smile_and_oracle_picks_doorways(tiny_run: tuple[dict, Path]) -> None:
    res, out = tiny_run
    cfg = compare.CompareConfig(**TINY).four_room("10x10", "paper-literal")
    for d in range(2):
        table1 = four_room.develop_smile(cfg, d)
        assert res["subgoals"]["10x10"]["smile"][d] == table1["subgoals"]
        assert (out / "options" / f"10x10_smile_dev{d}.zip").read_bytes() == bytes.fromhex(
            table1["options"]
        )
    doors = set(four_room_hallways(FourRoomEnv("10x10")))
    for sg in res["subgoals"]["10x10"]["hallways"]:
        assert set(sg) <= doors
    assert res["goals"]["10x10"] == four_room.draw_goals(cfg).tolist()
    assert len(res["diffusion_time"]["10x10"]["betweenness"]) == 2


def test_results_identical_for_any_jobs(tmp_path: Path, tiny_run: tuple[dict, Path]) -> None:
    _, out1 = tiny_run
    cfg = compare.CompareConfig(out=str(tmp_path), jobs=2, **{**TINY, "figures": True})
    compare.run(cfg)
    assert (tmp_path / "results.json").read_bytes() == (out1 / "results.json").read_bytes()


def test_playworld_part_and_bad_config(tmp_path: Path) -> None:
    cfg = compare.CompareConfig(
        out=str(tmp_path),
        **{**TINY, "rules": "smile,covering", "goals": 1, "seeds": 2, "playworld": True},
        playworld_task_episodes=2,
        playworld_kwargs={
            "max_skills": 1,
            "tasks": [1],
            "development_episode_steps": 60,
            "episode_step_cap": 60,
            "max_option_steps": 10,
        },
    )
    res = compare.run(cfg)
    pw = res["playworld"]
    assert set(pw) == {"recommended", "paper-literal"}
    assert set(pw["recommended"]) == {"smile", "covering"}
    st = pw["recommended"]["covering"]["final_ratio_q_over_smile"]
    assert len(st["per_seed"]) == 2 and st["mean"] > 0
    with pytest.raises(ValueError, match="rules must be"):
        compare.CompareConfig(rules="smile,bottleneck").validate()
    with pytest.raises(ValueError, match="learners must be"):
        compare.CompareConfig(learners="fast").validate()


def test_cli_registers_compare() -> None:
    from smile_sb3.cli import build_parser

    args = build_parser().parse_args(
        ["reproduce", "compare", "--rules", "smile,covering", "--goals", "7", "--no-playworld"]
    )
    assert args.rules == "smile,covering" and args.goals == 7 and args.playworld is False
