"""benchmarks/generalize_select.py (issue 21, part 2) on hand-made generalize / compare results."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "generalize_select.py"
MAPS = ["rooms:0", "maze:0", "maze:1"]


def _load() -> Any:
    spec = importlib.util.spec_from_file_location("generalize_select", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _generalize(root: Path, smile: dict[str, float], q: float = 100.0) -> Path:
    """A committed-style generalize folder: results.json only (no compare/)."""
    folder = root / "gen"
    folder.mkdir()
    recs = [
        {
            "map": m,
            "set": "selection",
            "q_learning": {"mean": q, "max": 2 * q},
            "rules": {"smile": {"ratio_mean": smile[m], "ratio_max": 1.0}},
        }
        for m in MAPS
    ] + [{"map": "rooms:100", "set": "evaluation", "q_learning": {}, "rules": {}}]
    (folder / "results.json").write_text(json.dumps({"maps": recs, "config": {"goals": 3}}))
    return folder


def _compare(
    root: Path, name: str, smile: dict[str, float], kwargs: Any, q: float = 100.0,
    rule: str = "smile", goals: int = 3,
) -> Path:  # fmt: skip
    folder = root / name
    folder.mkdir()
    four_room = {
        m: {
            "recommended": {
                "summary": {
                    rule: {"ratio_mean": smile[m], "ratio_max": 0.5},
                    "q_learning": {"mean": q, "max": 2 * q},
                }
            }
        }
        for m in MAPS
    }
    res = {"config": {"four_room_kwargs": kwargs, "goals": goals}, "four_room": four_room}
    (folder / "results.json").write_text(json.dumps(res))
    return folder


def _main(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *argv], capture_output=True, text=True, check=False
    )


def test_criterion_family_means_and_the_choice_by_hand(tmp_path: Path) -> None:
    gen = _generalize(tmp_path, {"rooms:0": 1.2, "maze:0": 1.0, "maze:1": 0.8})
    a = _compare(tmp_path, "a", {"rooms:0": 0.9, "maze:0": 1.1, "maze:1": 0.7}, {"x": 1})
    out = tmp_path / "out"
    p = _main("--generalize", str(gen), f"A={a}", "--out", str(out))
    assert p.returncode == 0, p.stderr
    res = json.loads((out / "results.json").read_text())
    ref, var = res["variants"]["subgoal (compare's)"], res["variants"]["A"]
    assert abs(ref["criterion"] - 1.0) < 1e-12  # (1.2 + 1.0 + 0.8) / 3
    assert abs(var["criterion"] - 0.9) < 1e-12  # (0.9 + 1.1 + 0.7) / 3
    assert abs(var["families"]["maze"]["ratio_mean"] - 0.9) < 1e-12  # (1.1 + 0.7) / 2
    assert var["kwargs"] == {"x": 1} and res["chosen"] == "A"
    assert res["selection_maps"] == MAPS  # the evaluation map is never read


def test_previous_variants_are_carried_over_and_compete(tmp_path: Path) -> None:
    gen = _generalize(tmp_path, {"rooms:0": 1.2, "maze:0": 1.0, "maze:1": 0.8})
    a = _compare(tmp_path, "a", {"rooms:0": 0.9, "maze:0": 1.1, "maze:1": 0.7}, {"x": 1})
    first = tmp_path / "first"
    assert _main("--generalize", str(gen), f"A={a}", "--out", str(first)).returncode == 0
    # a later variant may be another compare column (--rules smile_betweenness): --rule
    b = _compare(
        tmp_path, "b", {"rooms:0": 0.6, "maze:0": 0.9, "maze:1": 0.6}, {"y": 2},
        rule="smile_betweenness", goals=5,
    )  # fmt: skip
    second = tmp_path / "second"
    p = _main(
        "--generalize", str(gen), "--previous", str(first / "results.json"), f"B={b}",
        "--rule", "smile_betweenness", "--out", str(second),
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    res = json.loads((second / "results.json").read_text())
    assert list(res["variants"]) == ["subgoal (compare's)", "A", "B"]
    assert (
        res["variants"]["A"]["maps"]
        == json.loads((first / "results.json").read_text())["variants"]["A"]["maps"]
    )
    assert res["chosen"] == "B" and abs(res["variants"]["B"]["criterion"] - 0.7) < 1e-12
    assert [v["rule"] for v in res["variants"].values()] == ["smile", "smile", "smile_betweenness"]
    # a protocol setting the variant changed is recorded (the reference ran 3 goals)
    assert "flags" not in res["variants"]["A"] and res["variants"]["B"]["flags"] == {"goals": 5}


def test_unpaired_runs_and_duplicate_names_are_refused(tmp_path: Path) -> None:
    gen = _generalize(tmp_path, {"rooms:0": 1.2, "maze:0": 1.0, "maze:1": 0.8})
    other_q = _compare(tmp_path, "q", {m: 1.0 for m in MAPS}, {}, q=101.0)
    p = _main("--generalize", str(gen), f"Q={other_q}", "--out", str(tmp_path / "o"))
    assert p.returncode != 0 and "not paired" in p.stderr
    ok = _compare(tmp_path, "ok", {m: 1.0 for m in MAPS}, {})
    p = _main("--generalize", str(gen), f"A={ok}", f"A={ok}", "--out", str(tmp_path / "o2"))
    assert p.returncode != 0 and "distinct NAME=FOLDER" in p.stderr


def test_the_reference_prefers_the_run_folders_compare_results(tmp_path: Path) -> None:
    gen = _generalize(tmp_path, {m: 9.0 for m in MAPS})
    (gen / "compare").mkdir()
    full = _compare(tmp_path, "full", {"rooms:0": 1.5, "maze:0": 1.0, "maze:1": 0.5}, {})
    (gen / "compare" / "results.json").write_text((full / "results.json").read_text())
    ratios, q = _load()._reference(gen, MAPS)
    assert ratios["rooms:0"] == {"ratio_mean": 1.5, "ratio_max": 0.5}
    assert q["maze:1"] == (100.0, 200.0)
