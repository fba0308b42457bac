"""benchmarks/playworld_budget.py (issue 21, part 3) on hand-made Playworld results."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str, folder: str) -> Any:
    spec = importlib.util.spec_from_file_location(name, ROOT / folder / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


budget = _load("playworld_budget", "benchmarks")
rd = sys.modules.get("render_docs") or _load("render_docs", "scripts")


def _run(
    root: Path, name: str, b: int, a: int, k: int, dev: float, two: float, q: list[float],
    ratio: float, base_seed: int = 1000,
) -> Path:  # fmt: skip
    folder = root / name
    folder.mkdir()
    res = {
        "config": {"babbling_episodes": b, "acquisition_episodes": a, "max_skills": k,
                   "base_seed": base_seed, "seeds": len(q)},
        "aggregate": {
            "development_steps": {"mean": dev},
            "n_skills": {"mean": float(k)},
            "smile_stage_two_total": {"mean": two},
            "q_total": {"mean": sum(q) / len(q), "per_seed": q},
            "final_ratio_q_over_smile": {"mean": ratio, "ci95": [ratio - 0.1, ratio + 0.1]},
        },
    }  # fmt: skip
    (folder / "results.json").write_text(json.dumps(res))
    return folder


def _main(monkeypatch: pytest.MonkeyPatch, *argv: str) -> None:
    monkeypatch.setattr(sys, "argv", ["playworld_budget.py", *argv])
    budget.main()


def test_the_best_selection_budget_is_chosen_and_rendered(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    q = [900.0, 1100.0]  # Q-learning's total: mean 1,000
    d = _run(tmp_path, "default", 50, 200, 6, dev=400.0, two=600.0, q=q, ratio=1.0)
    c = _run(tmp_path, "cheap", 10, 50, 6, dev=100.0, two=700.0, q=q, ratio=1.25)
    e = _run(tmp_path, "eval", 10, 50, 6, dev=90.0, two=800.0, q=[1000.0, 1000.0], ratio=1.1,
             base_seed=0)  # fmt: skip
    out = tmp_path / "out"
    _main(monkeypatch, "--selection", str(d), str(c), "--evaluation", str(e), "--out", str(out))
    res = json.loads((out / "results.json").read_text())
    # the criterion: the highest mean Q / SMILe with the development counted
    assert res["chosen"] == {"babbling_episodes": 10, "acquisition_episodes": 50, "max_skills": 6}
    rows = {r["folder"]: r for r in res["selection"]}
    # the ceiling with free development: Q's total over SMILe's stage two, 1,000 / 600
    assert rows["default"]["ratio_stage_two_only"] == pytest.approx(1000 / 600)
    assert rows["cheap"]["ratio_stage_two_only"] == pytest.approx(1000 / 700)
    assert [r["folder"] for r in res["selection"]] == ["default", "cheap"]  # budget, largest first
    assert "10 (chosen)" in capsys.readouterr().out
    assert "| 50 (default) | 200 | 6 | 400 | 600 |" in (out / "table.md").read_text()
    page = rd.RENDERERS["playworld.budget"].render(res)
    assert "| evaluation (base seed 0) | 10 / 50 / 6 (chosen) | 90 | 800 | 1,000 |" in page
    assert "**1.10** [1.00, 1.20] | 1.25 |" in page


def test_unpaired_runs_are_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    a = _run(tmp_path, "a", 50, 200, 6, dev=1.0, two=1.0, q=[1.0, 2.0], ratio=1.0)
    b = _run(tmp_path, "b", 10, 50, 6, dev=1.0, two=1.0, q=[1.0, 3.0], ratio=1.0)
    with pytest.raises(SystemExit, match="not paired"):
        _main(monkeypatch, "--selection", str(a), str(b), "--out", str(tmp_path / "o"))
    c = _run(tmp_path, "c", 10, 50, 6, dev=1.0, two=1.0, q=[1.0, 2.0], ratio=1.0, base_seed=0)
    with pytest.raises(SystemExit, match="different base seeds"):
        _main(monkeypatch, "--selection", str(a), str(c), "--out", str(tmp_path / "o"))
