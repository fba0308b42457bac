"""benchmarks/bench_sb3.py on a tiny budget: per-run files, resume, summary, TensorBoard."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_sb3  # noqa: E402


def test_tiny_benchmark_writes_resumes_and_summarizes(
    options_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    work = tmp_path / "work"
    (work / "options").mkdir(parents=True)
    # the 2-skill options of the fixture stand in for the development (cached under its name)
    shutil.copy(options_file, work / "options" / "four_room_dev0_k2.zip")
    meta = {"world": "four_room", "path": str(work / "options" / "four_room_dev0_k2.zip"),
            "subgoals": [], "development_primitive_steps": 1234}
    (work / "options" / "four_room_dev0_k2.json").write_text(json.dumps(meta))
    out = tmp_path / "out"
    argv = ["--worlds", "four_room", "--methods", "dqn", "smdp_dqn", "--seeds", "0",
            "--budget", "300", "--eval-every", "150", "--eval-episodes", "2", "--skills", "2",
            "--jobs", "1", "--out", str(out), "--work", str(work),
            "--tensorboard", str(tmp_path / "tb")]
    summary = bench_sb3.main(argv)
    runs = sorted(p.name for p in (out / "runs" / "four_room").iterdir())
    assert runs == ["dqn_s0.json", "smdp_dqn_s0.json"]
    for name in runs:
        record = json.loads((out / "runs" / "four_room" / name).read_text())
        assert record["budget"] == 300
        # reached at an evaluation, or counted as the budget
        assert record["primitive_steps"] <= 300
        assert record["reached"] or record["primitive_steps"] == 300
        assert record["train_primitive_steps"] >= min(record["primitive_steps"], 300)
    methods = summary["four_room"]["methods"]
    assert set(methods) == {"dqn", "smdp_dqn"} and methods["dqn"]["n"] == 1
    pair = summary["four_room"]["pairs"][0]
    assert (pair["options"], pair["plain"]) == ("smdp_dqn", "dqn")
    saved = json.loads((out / "results.json").read_text())
    assert saved["development"]["four_room"]["development_primitive_steps"] == 1234
    assert "| four_room | smdp_dqn |" in (out / "results.md").read_text()
    tb = sorted(p.name for p in (tmp_path / "tb").iterdir())
    assert tb == ["four_room_dqn_s0_1", "four_room_smdp_dqn_s0_1"]
    capsys.readouterr()
    bench_sb3.main(argv)  # resumes: nothing left to run
    assert "2 runs already done, 0 to run" in capsys.readouterr().out
    # the docs' renderer reads the same file: one row per method, the pair's ratio beside it
    table = _render_docs().sb3_table(saved).splitlines()
    assert len(table) == 4 and table[2].startswith("| Four-Room 13x13 | dqn | ")
    ratio = f"{pair['ratio']:.2f}x dqn"
    assert table[3].startswith("| Four-Room 13x13 | smdp_dqn | ") and ratio in table[3]


def test_summarize_lists_the_missing_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    run = out / "runs" / "four_room" / "dqn_s0.json"
    run.parent.mkdir(parents=True)
    record = {"world": "four_room", "method": "dqn", "seed": 0, "reached": True,
              "primitive_steps": 1000, "budget": 30_000}
    run.write_text(json.dumps(record))
    summary = bench_sb3.main(["--worlds", "four_room", "--methods", "dqn", "--seeds", "0", "1",
                              "--summarize", "--out", str(out), "--work", str(tmp_path)])
    assert summary["four_room"]["methods"]["dqn"]["mean"] == 1000.0
    assert "missing (1): four_room/dqn_s1" in capsys.readouterr().out
    saved = json.loads((out / "results.json").read_text())
    assert saved["meta"]["missing_runs"] == ["four_room/dqn_s1"]
    assert "--summarize" not in saved["meta"]["command"]


def _render_docs() -> Any:
    import importlib.util

    spec = importlib.util.spec_from_file_location("render_docs", ROOT / "scripts/render_docs.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("render_docs", module)
    spec.loader.exec_module(module)
    return module


def test_unknown_method_is_refused() -> None:
    with pytest.raises(SystemExit):
        bench_sb3.main(["--methods", "smdp_dqn:nope"])


def test_ratio_ci_of_constant_samples_is_the_ratio() -> None:
    assert bench_sb3.ratio_ci([6.0, 6.0, 6.0], [4.0, 4.0]) == [1.5, 1.5]


def test_ratio_ci_brackets_the_ratio_and_widens_with_spread() -> None:
    a, b = [10.0, 20.0, 30.0], [20.0, 20.0, 20.0]
    lo, hi = bench_sb3.ratio_ci(a, b)
    # mean(a)/mean(b) = 1; resampled means of a lie in [10, 30], so the ratio in [0.5, 1.5]
    assert 0.5 <= lo < 1.0 < hi <= 1.5
    lo2, hi2 = bench_sb3.ratio_ci([5.0, 20.0, 35.0], b)
    assert lo2 < lo and hi2 > hi


def _row(world: str, method: str, seed: int, steps: int, reached: bool = True) -> dict[str, Any]:
    return {"world": world, "method": method, "seed": seed, "primitive_steps": steps,
            "reached": reached}


def test_goal_verdicts_on_hand_made_runs() -> None:
    cfg = bench_sb3.Config(methods=["dqn", "smdp_dqn"])
    rows = [
        # four_room: options at half DQN's steps, CI upper end 500 < 1000: holds (<= 0.75x)
        _row("four_room", "dqn", 0, 1000), _row("four_room", "dqn", 1, 1000),
        _row("four_room", "smdp_dqn", 0, 500), _row("four_room", "smdp_dqn", 1, 500),
        # nine_room: 0.45x but one option run missed the budget: ratio holds, every seed does not
        _row("nine_room", "dqn", 0, 2000), _row("nine_room", "dqn", 1, 2000),
        _row("nine_room", "smdp_dqn", 0, 800), _row("nine_room", "smdp_dqn", 1, 1000, False),
        # minigrid: 0.8x: above 0.75
        _row("minigrid", "dqn", 0, 1000), _row("minigrid", "smdp_dqn", 0, 800),
    ]
    s = bench_sb3.summarize(rows, {}, cfg)
    (fr,) = s["four_room"]["goals"]
    assert (fr["ratio"], fr["target"], fr["holds"], fr["every_seed_reached"]) == (
        0.5, 0.75, True, None)
    (nr,) = s["nine_room"]["goals"]
    assert (nr["ratio"], nr["target"], nr["holds"], nr["every_seed_reached"]) == (
        0.45, 0.5, True, False)
    (mg,) = s["minigrid"]["goals"]
    assert (mg["ratio"], mg["holds"]) == (0.8, False)
    text = bench_sb3.markdown(s, cfg)
    assert "four_room, smdp_dqn vs dqn: 0.50x [0.50, 0.50] (goal <= 0.75x" in text
    assert "every seed reached: 1/2 (does not hold; plain 2/2)" in text
