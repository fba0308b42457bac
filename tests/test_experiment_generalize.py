"""reproduce generalize (issue 21): compare's protocol on generated maps, selection / evaluation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from smile_sb3.cli import main
from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments import generalize as gz

TINY = [
    *("--families", "rooms,maze,open", "--maps-per-family", "1"),
    *("--selection-seeds", "0", "--evaluation-seeds", "100"),
    *("--rules", "smile,betweenness,random", "--goals", "2", "--seeds", "1"),
    *("--episodes", "3", "--babbling-episodes", "2", "--acquisition-episodes", "3"),
    "--no-progress",
]


def test_the_command_writes_both_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "gen"
    assert main(["reproduce", "generalize", *TINY, "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    table = (out / "table.md").read_text()
    assert "### Per family and set" in table and "### The development bill" in table
    assert "wall time" in capsys.readouterr().out
    maps = {r["map"]: r for r in res["maps"]}
    assert list(maps) == ["rooms:0", "rooms:100", "maze:0", "maze:100", "open:0", "open:100"]
    assert {m: r["set"] for m, r in maps.items() if r["seed"] == 100} == {
        "rooms:100": "evaluation",
        "maze:100": "evaluation",
        "open:100": "evaluation",
    }
    rec = maps["maze:100"]
    assert (rec["family"], rec["seed"]) == ("maze", 100)
    assert rec["free_cells"] == FourRoomEnv("maze:100").n_states
    assert set(rec["rules"]) == {"smile", "betweenness", "random"}
    r = rec["rules"]["smile"]
    assert r["steps_saved_per_task"] == pytest.approx(rec["q_learning"]["mean"] - r["mean"])
    assert r["break_even_tasks"] == gz.break_even(r["development_steps"], r["steps_saved_per_task"])
    assert r["development_steps"] > 0
    assert set(res["verdicts"]) == {"rooms", "maze", "open"}
    assert "verdicts_by_rule" not in res  # no SMILe variant run: the results keep their shape
    assert set(res["families"]["open"]) == {"selection", "evaluation"}
    assert res["config"]["maps"]["open:100"] == "evaluation"
    # compare's own outputs, on the same maps, with the same numbers
    cmp = json.loads((out / "compare" / "results.json").read_text())
    summary = cmp["four_room"]["maze:100"][gz.LEARNER]["summary"]
    assert summary["smile"]["ratio_mean"] == r["ratio_mean"]


@pytest.mark.parametrize(
    ("selection", "evaluation"), [("0-3", "3,10"), ("5", "5"), ("0,1,7", "6-8")]
)
def test_map_seeds_of_the_two_sets_never_overlap(selection: str, evaluation: str) -> None:
    cfg = gz.GeneralizeConfig(
        maps_per_family=1, selection_seeds=selection, evaluation_seeds=evaluation
    )
    with pytest.raises(ValueError, match="must not overlap"):
        cfg.validate()


def test_the_command_refuses_overlapping_seeds(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["reproduce", "generalize", *TINY, "--evaluation-seeds", "0", "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "must not overlap" in capsys.readouterr().err
    assert not (tmp_path / "results.json").exists()


def test_bad_seed_lists_are_refused() -> None:
    assert gz.parse_seeds("selection_seeds", "3-5, 9") == (3, 4, 5, 9)
    for text, what in (("", "at least one"), ("1,x", "integers"), ("5-2", "empty range")):
        with pytest.raises(ValueError, match=what):
            gz.parse_seeds("selection_seeds", text)
    with pytest.raises(ValueError, match="fewer than maps_per_family"):
        gz.GeneralizeConfig(maps_per_family=3, selection_seeds="0,1").validate()
    with pytest.raises(ValueError, match="families"):
        gz.GeneralizeConfig(families="rooms,caves").validate()


def test_maps_are_the_first_seeds_of_each_set() -> None:
    cfg = gz.GeneralizeConfig(
        families="maze,open", maps_per_family=2, selection_seeds="4-9", evaluation_seeds="20,10,30"
    )
    assert cfg.map_sets() == {
        "maze:4": "selection",
        "maze:5": "selection",
        "maze:20": "evaluation",
        "maze:10": "evaluation",
        "open:4": "selection",
        "open:5": "selection",
        "open:20": "evaluation",
        "open:10": "evaluation",
    }
    assert cfg.compare().maps == ",".join(cfg.map_sets())


def _rec(family: str, set_name: str, **ratios: tuple[float, float]) -> dict:
    rules = {k: {"ratio_mean": m, "ratio_max": x} for k, (m, x) in ratios.items()}
    return {"family": family, "set": set_name, "rules": rules}


def test_per_family_aggregation_by_hand() -> None:
    recs = [
        _rec("rooms", "evaluation", smile=(0.5, 0.8), random=(1.0, 1.2)),
        _rec("rooms", "selection", smile=(2.0, 2.0), random=(2.0, 2.0)),
        _rec("rooms", "evaluation", smile=(1.0, 0.8), random=(0.8, 1.0)),
        _rec("maze", "evaluation", smile=(0.6, 0.7), random=(0.9, 0.9)),
    ]
    agg = gz.aggregate(recs, seed=0)
    assert list(agg) == ["rooms", "maze"] and list(agg["rooms"]) == ["selection", "evaluation"]
    ev = agg["rooms"]["evaluation"]
    assert ev["smile"]["ratio_mean"] == pytest.approx(0.75)  # (0.5 + 1.0) / 2
    assert ev["random"]["ratio_mean"] == pytest.approx(0.9)  # (1.0 + 0.8) / 2
    assert ev["random"]["ratio_max"] == pytest.approx(1.1)
    assert ev["smile"]["maps"] == 2
    # two maps: the resampled means are 0.5, 0.75 and 1.0 (each >= 25%): the CI is [0.5, 1.0]
    assert ev["smile"]["ratio_mean_ci"] == [0.5, 1.0]
    assert ev["smile"]["ratio_max_ci"] == [0.8, 0.8]  # both maps 0.8
    assert agg["rooms"]["selection"]["smile"] == {
        "ratio_mean": 2.0,
        "ratio_mean_ci": [2.0, 2.0],
        "ratio_max": 2.0,
        "ratio_max_ci": [2.0, 2.0],
        "maps": 1,
    }
    v = gz.verdicts(agg)
    # rooms: mean 0.75 <= 0.75 holds; max 0.8 <= 0.9, CI [0.8, 0.8] < 1; 0.75 < 0.9
    assert v["rooms"] == {
        "mean": "holds",
        "max": "holds",
        "vs_betweenness": "not measured",
        "vs_random": "holds",
    }
    assert v["maze"]["mean"] == "holds" and v["maze"]["vs_random"] == "holds"


def test_verdicts_that_do_not_hold() -> None:
    fam = {
        "open": {
            "evaluation": {
                "smile": {"ratio_mean": 0.76, "ratio_max": 0.85, "ratio_max_ci": [0.7, 1.0]},
                "betweenness": {"ratio_mean": 0.70},
                "random": {"ratio_mean": 0.76},
            }
        },
        "maze": {"selection": {"smile": {"ratio_mean": 0.1}}},  # no evaluation maps
    }
    v = gz.verdicts(fam)
    assert v["open"] == {
        "mean": "does not hold",  # 0.76 > 0.75
        "max": "does not hold",  # 0.85 <= 0.9 but the CI reaches 1
        "vs_betweenness": "does not hold",  # 0.76 > 0.70
        "vs_random": "does not hold",  # not strictly better: 0.76 == 0.76
    }
    assert set(v["maze"].values()) == {"not measured"}


def test_verdicts_of_a_smile_variant_judge_its_column() -> None:
    fam = {
        "open": {
            "evaluation": {
                "smile": {"ratio_mean": 0.9, "ratio_max": 1.2, "ratio_max_ci": [1.0, 1.4]},
                "smile_betweenness": {
                    "ratio_mean": 0.7, "ratio_max": 0.8, "ratio_max_ci": [0.7, 0.95]
                },
                "betweenness": {"ratio_mean": 0.72},
                "random": {"ratio_mean": 0.9},
            }
        }
    }  # fmt: skip
    assert set(gz.verdicts(fam)["open"].values()) == {"does not hold"}  # 0.9 == random's
    assert set(gz.verdicts(fam, smile="smile_betweenness")["open"].values()) == {"holds"}
    assert gz.smile_variants(["smile", "random", "smile_betweenness"]) == ["smile_betweenness"]


def test_a_run_with_a_smile_variant_judges_it_too(tmp_path: Path) -> None:
    out = tmp_path / "gen"
    rules = ["--rules", "smile,smile_betweenness,betweenness,random"]
    assert main(["reproduce", "generalize", *TINY, *rules, "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert list(res["verdicts_by_rule"]) == ["smile_betweenness"]
    assert res["verdicts_by_rule"]["smile_betweenness"] == gz.verdicts(
        res["families"], smile="smile_betweenness"
    )
    assert "### The goals for smile_betweenness" in (out / "table.md").read_text()


def test_break_even_by_hand() -> None:
    # 12,000 development steps; Q-learning 2,000 steps per task, the rule 1,700: 300 saved
    rec = gz.map_record(
        "maze:3",
        "selection",
        {
            "q_learning": {"mean": 2000.0, "mean_ci": [0, 0], "max": 5000.0, "max_ci": [0, 0]},
            "smile": {
                **{"mean": 1700.0, "mean_ci": [0, 0], "max": 4000.0, "max_ci": [0, 0]},
                **{"ratio_mean": 0.85, "ratio_mean_ci": [0, 0], "ratio_max": 0.8},
                **{"ratio_max_ci": [0, 0], "win_rate": 0.5},
            },
            "random": {
                **{"mean": 2100.0, "mean_ci": [0, 0], "max": 4000.0, "max_ci": [0, 0]},
                **{"ratio_mean": 1.05, "ratio_mean_ci": [0, 0], "ratio_max": 0.8},
                **{"ratio_max_ci": [0, 0], "win_rate": 0.5},
            },
        },
        {"smile": [11000, 13000], "random": [500]},
    )
    s, r = rec["rules"]["smile"], rec["rules"]["random"]
    assert (s["development_steps"], s["steps_saved_per_task"]) == (12000.0, 300.0)
    assert s["break_even_tasks"] == pytest.approx(40.0)  # 12,000 / 300
    assert r["steps_saved_per_task"] == -100.0 and r["break_even_tasks"] == "never"
    assert (rec["family"], rec["seed"], rec["set"]) == ("maze", 3, "selection")
    assert gz.break_even(100, 0.0) == "never"
