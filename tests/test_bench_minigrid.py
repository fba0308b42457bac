"""benchmarks/bench_minigrid.py's FourRooms part on a tiny budget: the engine it ran on."""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("minigrid")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_minigrid  # noqa: E402


@pytest.fixture
def tiny(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench_minigrid, "SKILLS", 1)
    monkeypatch.setattr(bench_minigrid, "EPISODES", 2)
    small = functools.partial(bench_minigrid.SMILe, babbling_episodes=3, acquisition_episodes=5)
    monkeypatch.setattr(bench_minigrid, "SMILe", small)


def _run(tmp_path: Path, *extra: str) -> dict[str, Any]:
    out = tmp_path / "out"
    argv = ["--parts", "fourrooms", "--goals", "2", "--seeds", "1", "--out", str(out), *extra]
    assert bench_minigrid.main(argv) == 0
    fr: dict[str, Any] = json.loads((out / "results.json").read_text())["fourrooms"]
    assert len(fr["goals"]) == 2 and fr["dev_seeds"] == 1
    assert len(fr["tasks"]) == 2 * 3  # goals x methods
    assert [(t["goal"], t["method"]) for t in fr["tasks"]] == [
        (g, m) for g in fr["goals"] for m in bench_minigrid.METHODS
    ]
    assert all(0 < t["steps"] <= 2 * bench_minigrid.STEP_CAP for t in fr["tasks"])
    return fr


def test_fourrooms_runs_on_the_compiled_engine_by_default(tiny: None, tmp_path: Path) -> None:
    fr = _run(tmp_path)
    assert fr["engine"] == "compiled"
    assert fr["engines"] == {"development": ["compiled"], "tasks": ["compiled"]}
    assert fr["engine_fallback"] == {}
    table = (tmp_path / "out" / "table.md").read_text()
    assert "Engines (`--engine compiled`): development compiled, tasks compiled." in table


def test_a_goal_world_that_does_not_tabulate_falls_back_to_the_python_path(
    tiny: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = bench_minigrid._goal_world
    calls: list[tuple[int, int]] = []

    def first_fails(goal: tuple[int, int]) -> Any:
        calls.append(goal)
        return "TabulationError: too large" if len(calls) == 1 else real(goal)

    monkeypatch.setattr(bench_minigrid, "_goal_world", first_fails)
    fr = _run(tmp_path)
    first = fr["goals"][0]
    assert fr["engine_fallback"] == {str(first): "TabulationError: too large"}
    assert fr["engines"]["tasks"] == ["compiled", "python"]
    for t in fr["tasks"]:
        assert t["engine"] == ("python" if t["goal"] == first else "compiled")


def test_the_python_engine_runs_both_stages_on_the_wrappers(tiny: None, tmp_path: Path) -> None:
    fr = _run(tmp_path, "--engine", "python")
    assert fr["engines"] == {"development": ["python"], "tasks": ["python"]}


def test_engine_check_runs_the_same_tasks_on_both_engines(tiny: None, tmp_path: Path) -> None:
    out = tmp_path / "out"
    argv = ["--parts", "engine_check", "--check-goals", "2", "--check-seeds", "1",
            "--out", str(out)]  # fmt: skip
    assert bench_minigrid.main(argv) == 0
    ec = json.loads((out / "results.json").read_text())["engine_check"]
    keys = {e: [(t["goal"], t["method"]) for t in ec["tasks"][e]] for e in ("compiled", "python")}
    assert keys["compiled"] == keys["python"] and len(keys["compiled"]) == 6
    assert {t["engine"] for t in ec["tasks"]["compiled"]} == {"compiled"}
    assert {t["engine"] for t in ec["tasks"]["python"]} == {"python"}
    for row in ec["per_method"].values():
        ratio, lo, hi = row["compiled_over_python"]
        assert lo <= ratio <= hi and ratio > 0
    assert "The engines side by side" in (out / "table.md").read_text()


def test_events_parts_read_every_primitive_step_s_events(tiny: None, tmp_path: Path) -> None:
    out = tmp_path / "out"
    argv = ["--parts", "events", "--event-seeds", "1", "--out", str(out)]
    assert bench_minigrid.main(argv) == 0
    ev = json.loads((out / "results.json").read_text())["events"]
    assert [r["env"] for r in ev["runs"]] == list(bench_minigrid.EVENT_WORLDS)
    for r in ev["runs"]:
        for run in r["skill_runs"]:
            assert run["from_start"] or run["events"] == []
