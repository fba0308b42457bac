"""benchmarks/bench_sb3.py on a tiny budget: per-run files, resume, summary, TensorBoard."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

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


def test_unknown_method_is_refused() -> None:
    with pytest.raises(SystemExit):
        bench_sb3.main(["--methods", "smdp_dqn:nope"])
