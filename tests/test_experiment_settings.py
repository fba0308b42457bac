"""The experiments' settings (issue 24): each config field declared and documented once."""

from __future__ import annotations

import ast
import dataclasses
from collections import defaultdict
from pathlib import Path

import pytest

from smile_sb3.experiments.compare import CompareConfig
from smile_sb3.experiments.four_room import FourRoomConfig
from smile_sb3.experiments.generalize import GeneralizeConfig
from smile_sb3.experiments.playworld import PlayworldConfig
from smile_sb3.experiments.settings import (
    RunSettings,
    SkillSettings,
    dataclass_field_docs,
    option_termination_argument,
    results_config,
    with_defaults,
)
from smile_sb3.experiments.sweep import SweepConfig

ROOT = Path(__file__).resolve().parents[1] / "smile_sb3" / "experiments"
CONFIGS = (FourRoomConfig, CompareConfig, SweepConfig, PlayworldConfig, GeneralizeConfig)
NAMESAKES = {"skills", "max_skills", "learners"}
"""Fields of the same name with another type and meaning, each an experiment's own (``skills``:
options per set vs the sweep's list of skill counts; ``max_skills``: Playworld's cap or None vs
the sweep's cap of 'flat' development; ``learners``: compare's presets vs the sweep's factors)."""


def _declarations() -> dict[str, list[str]]:
    """Field name -> the dataclass bodies (module:class) that declare it."""
    where: dict[str, list[str]] = defaultdict(list)
    for path in sorted(ROOT.glob("*.py")):
        for node in ast.parse(path.read_text()).body:
            if not isinstance(node, ast.ClassDef) or not node.name.endswith(("Config", "Settings")):
                continue
            for st in node.body:
                if (
                    isinstance(st, ast.AnnAssign)
                    and isinstance(st.target, ast.Name)
                    and "ClassVar" not in ast.unparse(st.annotation)
                ):
                    where[st.target.id].append(f"{path.stem}:{node.name}")
    return where


def test_no_config_field_is_declared_twice() -> None:
    where = _declarations()
    assert {"goals", "seeds", "jobs", "engine", "babbling_episodes"} <= set(where)
    twice = {k: v for k, v in where.items() if len(v) > 1 and k not in NAMESAKES}
    assert not twice, f"declared in more than one settings / config class: {twice}"


@pytest.mark.parametrize("cls", CONFIGS)
def test_every_field_is_documented_and_ordered(cls: type) -> None:
    names = [f.name for f in dataclasses.fields(cls)]
    assert set(dataclass_field_docs(cls)) == set(names)
    assert sorted(cls.FIELD_ORDER) == sorted(names)  # type: ignore[attr-defined]


def test_an_experiment_sets_its_own_default_of_a_shared_field() -> None:
    assert PlayworldConfig().acquisition_episode_steps == 500
    assert FourRoomConfig().acquisition_episode_steps == SkillSettings().acquisition_episode_steps
    assert (SweepConfig().goals, FourRoomConfig().goals) == (100, 1000)
    assert {c().out for c in CONFIGS} == {
        "runs/four_room",
        "runs/compare",
        "runs/sweep",
        "runs/playworld",
        "runs/generalize",
    }
    # the doc stays the declaring class's
    docs = dataclass_field_docs(PlayworldConfig)
    assert (
        docs["acquisition_episode_steps"]
        == dataclass_field_docs(SkillSettings)["acquisition_episode_steps"]
    )
    with pytest.raises(TypeError, match="inherits no field 'nope'"):
        with_defaults(nope=1)(type("X", (RunSettings,), {}))


def test_results_config_keeps_the_field_order_and_drops_the_run_fields() -> None:
    cfg = FourRoomConfig()
    d = results_config(cfg, ("jobs", "out", "progress", "figures"))
    assert list(d)[:4] == ["goals", "seeds", "seed", "episodes"]
    assert "jobs" not in d and d["engine"] == "compiled" and list(d)[-1] == "engine"


def test_auto_option_termination_is_resolved_once() -> None:
    # 'auto' is the paper's 'subgoal' with paper_literal, else SMILe's own default (None)
    assert option_termination_argument("auto", True) == "subgoal"
    assert option_termination_argument("auto", False) is None
    assert option_termination_argument("learned", True) == "learned"
    assert FourRoomConfig().smile_arguments()["option_termination"] is None
    with pytest.raises(ValueError, match="option_termination must be"):
        option_termination_argument("never", False)
