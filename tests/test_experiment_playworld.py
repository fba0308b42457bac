"""``smile-sb3 reproduce playworld`` at a tiny scale: outputs, determinism over --jobs, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from smile_sb3.cli import main
from smile_sb3.envs.playworld import EVENT_NAMES
from smile_sb3.experiments.playworld import (
    STAGE_ONE_PYTHON,
    PlayworldConfig,
    _crossover,
    _EventLog,
    _smooth_blocks,
    run,
)

TINY = [
    "--seeds",
    "2",
    "--max-skills",
    "2",
    "--babbling-episodes",
    "2",
    "--acquisition-episodes",
    "4",
    "--task-episodes",
    "3",
    "--episode-step-cap",
    "300",
    "--max-option-steps",
    "50",
    "--no-progress",
]
FILES = (
    "results.json",
    "summary.md",
    "fig5_events.png",
    "fig5_timelines.json",
    "fig6_steps_per_episode.png",
    "fig7_cumulative_steps.png",
    "curves.npz",
    "timing.json",
    "seed_0/options.zip",
    "seed_1/options.zip",
)


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    base = tmp_path_factory.mktemp("playworld")
    a, b = base / "jobs1", base / "jobs2"
    assert main(["reproduce", "playworld", *TINY, "--jobs", "1", "--out", str(a)]) == 0
    assert main(["reproduce", "playworld", *TINY, "--jobs", "2", "--out", str(b)]) == 0
    return a, b


def test_outputs_exist_and_json_keys(tiny_runs: tuple[Path, Path]) -> None:
    out, _ = tiny_runs
    for name in FILES:
        assert (out / name).is_file(), name
    for png in ("fig5_events.png", "fig6_steps_per_episode.png", "fig7_cumulative_steps.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res = json.loads((out / "results.json").read_text())
    assert {"experiment", "paper", "config", "per_seed", "aggregate", "runs"} <= set(res)
    agg = res["aggregate"]
    for key in (
        "development_episodes",
        "development_steps",
        "n_skills",
        "q_total",
        "smile_total",
        "final_ratio_q_over_smile",
        "crossover_episode",
        "tasks",
        "babbling_event_counts",
    ):
        assert key in agg, key
    assert set(agg["tasks"]) == {"1", "2", "3", "4", "5"}
    assert len(res["per_seed"]) == 2
    for p, r in zip(res["per_seed"], res["runs"]):
        assert p["n_skills"] == len(r["development"]["skills"]) <= 2
        assert p["smile_total"] == p["development_steps"] + p["smile_stage_two_total"]
        assert p["final_ratio_q_over_smile"] == pytest.approx(p["q_total"] / p["smile_total"])
        for sk in r["development"]["skills"]:
            assert sk["description"].startswith("at (")
    timelines = json.loads((out / "fig5_timelines.json").read_text())
    assert set(timelines) == {"0", "1"}
    assert all(ev in EVENT_NAMES for _, ev in timelines["0"]["1"])
    curves = np.load(out / "curves.npz")
    assert curves["q_learning_steps"].shape == (2, 15)
    assert curves["smile_steps"].shape == (2, 15)
    assert curves["q_learning_steps"].max() <= 300
    assert "| self-development episodes | about 2,100 |" in (out / "summary.md").read_text()


def test_results_identical_whatever_jobs(tiny_runs: tuple[Path, Path]) -> None:
    a, b = tiny_runs
    assert (a / "results.json").read_bytes() == (b / "results.json").read_bytes()
    ca, cb = np.load(a / "curves.npz"), np.load(b / "curves.npz")
    assert sorted(ca.files) == sorted(cb.files)
    for k in ca.files:
        np.testing.assert_array_equal(ca[k], cb[k])
    assert (a / "seed_1/options.zip").read_bytes() == (b / "seed_1/options.zip").read_bytes()


def test_development_counts_match_records(tiny_runs: tuple[Path, Path]) -> None:
    res = json.loads((tiny_runs[0] / "results.json").read_text())
    cfg = res["config"]
    for r in res["runs"]:
        dev = r["development"]
        # every babbling episode runs to the development TimeLimit (no terminal state)
        for ph in dev["babbling_events"]:
            assert ph["primitive_steps"] == cfg["babbling_episodes"] * 500
        assert dev["episodes"] >= dev["babbling_phases"] * cfg["babbling_episodes"]


def test_event_log_cuts_phases() -> None:
    from gymnasium.wrappers import TimeLimit

    from smile_sb3.envs import PlayworldEnv

    log = _EventLog(PlayworldEnv())
    env = TimeLimit(log, max_episode_steps=7)
    env.reset(seed=0, options={"state": [0, 2, 3, 0, 0, 0]})  # facing the light panel, dark
    for _ in range(7):
        env.step(2)
    env.reset()
    env.step(0)
    phase = log.cut()
    assert phase["primitive_steps"] == 8
    assert phase["episode_lengths"] == [7, 1]
    assert all(ev in ("light_on", "light_off") for _, ev in phase["events"])
    assert log.cut() == {"primitive_steps": 0, "episode_lengths": [], "events": []}


def test_crossover_and_smoothing() -> None:
    assert _crossover(np.array([10, 11, 12]), np.array([5, 11, 20])) == 3
    assert _crossover(np.array([10, 11]), np.array([1, 2])) is None
    x = np.array([[2.0, 4.0, 6.0, 10.0, 20.0, 30.0]])
    sm = _smooth_blocks(x, window=2, block=3)
    np.testing.assert_allclose(sm, [[2.0, 3.0, 5.0, 10.0, 15.0, 25.0]])


@pytest.mark.parametrize(
    ("field", "value"),
    [("seeds", 0), ("task_episodes", 0), ("tasks", (1, 6)), ("max_skills", 0), ("jobs", "2")],
)
def test_invalid_config_is_a_clear_error(field: str, value: object, tmp_path: Path) -> None:
    cfg = PlayworldConfig(out=str(tmp_path), progress=False)
    setattr(cfg, field, value)
    with pytest.raises((ValueError, TypeError), match=field if field != "jobs" else "jobs"):
        run(cfg)


def test_cli_error_is_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["reproduce", "playworld", "--jobs", "-1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("smile-sb3: error: --jobs") and "\n" not in err


def test_learned_rule_uses_core_termination(tiny_runs: tuple[Path, Path]) -> None:
    """option_rule="learned" gives options that stop where they learned nothing, and keep it."""
    import gymnasium as gym

    from smile_sb3 import OptionSet
    from smile_sb3.envs.playworld import PlayworldEnv

    a, _ = tiny_runs
    opts = OptionSet.load(a / "seed_0" / "options.zip", gym.wrappers.TimeLimit(PlayworldEnv(), 9))
    assert len(opts) >= 1
    for o in opts:
        assert o.termination is not None
        assert not (o.initiation & o.termination).any()


def test_task_learner_flags_reach_stage_two_only(
    tiny_runs: tuple[Path, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import smile_sb3.experiments.playworld as pw
    import smile_sb3.skills.tabular as sm
    from smile_sb3 import OptionQLearning

    made: dict[str, list[tuple]] = {"stage_two": [], "development": []}

    def recorder(where: str):
        class Recording(OptionQLearning):
            def __init__(self, *a, **kw):
                super().__init__(*a, **kw)
                made[where].append((self.interrupt, self.intra_option, self.tie_break))

        return Recording

    monkeypatch.setattr(pw, "OptionQLearning", recorder("stage_two"))
    monkeypatch.setattr(sm, "OptionQLearning", recorder("development"))
    out = tmp_path / "flags"
    args = [*TINY, "--seeds", "1", "--interrupt", "--intra-option", "--tie-break", "first"]
    args += ["--engine", "python"]
    assert main(["reproduce", "playworld", *args, "--jobs", "1", "--out", str(out)]) == 0
    r = json.loads((out / "results.json").read_text())
    cfg = r["config"]
    assert (cfg["interrupt"], cfg["intra_option"], cfg["tie_break"]) == (True, True, "first")
    assert cfg["paper_literal"] is False
    assert made["stage_two"] == [(True, True, "first")] * 2  # Q-learning and SMILe learners
    assert made["development"] and set(made["development"]) == {(False, False, "random")}
    # the development (stage one) is the same as without the flags
    seed0 = tiny_runs[0] / "seed_0" / "options.zip"
    assert (out / "seed_0" / "options.zip").read_bytes() == seed0.read_bytes()
    made["stage_two"].clear()
    assert main(["reproduce", "playworld", *args, "--paper-literal", "--jobs", "1",
                 "--out", str(tmp_path / "p")]) == 0  # fmt: skip
    assert made["stage_two"] == [(False, False, "random")] * 2
    # the compiled engine gets the same flags
    import smile_sb3.engine as eng

    compiled: list[tuple] = []

    class RecordingCompiled(eng.CompiledQLearning):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            compiled.append((self.interrupt, self.intra_option, self.tie_break))

    monkeypatch.setattr(eng, "CompiledQLearning", RecordingCompiled)
    args[-1] = "compiled"
    assert main(["reproduce", "playworld", *args, "--jobs", "1", "--out", str(tmp_path / "c")]) == 0
    assert compiled == [(True, True, "first")] * 2
    engines = json.loads((tmp_path / "c" / "results.json").read_text())["runs"][0]["engines"]
    assert engines["tasks"] == {"requested": "compiled", "used": "compiled", "reason": None}
    # stage one stays on the Python path, and results.json says so and why
    assert engines["development"] == {
        "requested": "compiled",
        "used": "python",
        "phases": {"acquisition": "python", "babbling": "python"},
        "reason": STAGE_ONE_PYTHON,
    }
    with pytest.raises(ValueError, match="tie_break"):
        PlayworldConfig(tie_break="x").validate()
