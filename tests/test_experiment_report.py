"""report.write_outputs / report.cli_runner: the one ending every Table 1 experiment shares."""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from smile_sb3.experiments.report import cli_runner, write_outputs
from smile_sb3.experiments.settings import RunSettings, add_config_parser


def test_write_outputs_keeps_wall_times_out_of_results_json(tmp_path: Path) -> None:
    results: dict[str, Any] = {"experiment": "demo", "x": [1, 2]}
    timing = {"jobs": 2, "wall_s": 1.25}
    back = write_outputs(tmp_path, results, timing, "| a |\n")
    assert back is results and back["timing"] == timing
    # results.json is written before the timing joins the dict: indent 1, no final newline
    assert (
        tmp_path / "results.json"
    ).read_text() == '{\n "experiment": "demo",\n "x": [\n  1,\n  2\n ]\n}'
    assert (tmp_path / "table.md").read_text() == "| a |\n"
    assert json.loads((tmp_path / "timing.json").read_text()) == timing
    assert not (tmp_path / "timing.json").read_text().endswith("\n")
    write_outputs(tmp_path / ".", {"y": 1}, timing, newline=True)
    assert (tmp_path / "timing.json").read_text().endswith("}\n")
    assert (tmp_path / "table.md").read_text() == "| a |\n"  # no tables: table.md left alone


@dataclass
class _Demo(RunSettings):
    goals: int = 3


def test_cli_runner_builds_the_config_runs_it_and_prints_the_ending(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    seen: list[_Demo] = []

    def run(cfg: _Demo) -> dict[str, Any]:
        seen.append(cfg)
        return {"n": cfg.goals, "timing": {"wall_s": 2.04, "jobs": cfg.jobs}}

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    func = cli_runner(_Demo, run, lambda r: f"n={r['n']}\n", " and table.md")
    add_config_parser(sub, _Demo, func, "demo")
    args = parser.parse_args(["demo", "--goals", "7", "--jobs", "2", "--out", str(tmp_path)])
    assert args.func(args) == 0
    assert seen == [_Demo(jobs=2, out=str(tmp_path), goals=7)]
    assert capsys.readouterr().out == (
        f"n=7\n\nwall time 2.0 s with 2 jobs\nwrote {tmp_path / 'results.json'} and table.md\n"
    )
