"""What a new user of the command line trips over (issue 14): each test one reported item."""

from __future__ import annotations

from pathlib import Path

import pytest

import smile_sb3  # noqa: F401
from smile_sb3.cli import main

FR = "smile_sb3/FourRoom-v0"


def _one_line_error(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("smile-sb3: error: "), err
    return lines[0]


# --- item 3: train without options takes any SB3 env -----------------------------------------
@pytest.mark.parametrize("algo", ["dqn", "smdp-dqn", "ppo"])
def test_train_without_options_on_a_box_env(
    algo: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fast = ["learning_starts=20"]
    if algo == "ppo":
        fast = ["n_steps=32", "batch_size=16", "n_epochs=1"]
    rc = main(
        ["train", "--algo", algo, "--env", "CartPole-v1", "--timesteps", "64", "--no-progress",
         "--eval-episodes", "1", "--save", str(tmp_path / "m"), "--hyperparams", *fast]
    )
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert f"{algo} on CartPole-v1:" in out and "evaluation: mean return" in out
    assert (tmp_path / "m.zip").is_file()


def test_train_with_options_needs_indexable_observations(
    options_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(
        ["train", "--algo", "smdp-dqn", "--env", "CartPole-v1", "--timesteps", "10",
         "--options", str(options_file), "--no-progress"]
    )
    assert rc == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "--options needs observations SMILe can index" in line and "CartPole-v1" in line


def test_tabular_q_on_a_box_env_says_why(capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["train", "--algo", "q", "--env", "CartPole-v1", "--timesteps", "10"])
    assert rc == 2
    assert "use an SB3 algorithm" in _one_line_error(capsys.readouterr().err)


# --- item 15: Tuple observations train through OneHotObservation ------------------------------
def test_train_smdp_dqn_on_blackjack(capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(
        ["train", "--algo", "smdp-dqn", "--env", "Blackjack-v1", "--timesteps", "60",
         "--no-progress", "--eval-episodes", "2", "--hyperparams", "learning_starts=20"]
    )
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "OneHotObservation" in out and "evaluation: mean return" in out


# --- item 4: a world without reward is said ---------------------------------------------------
def test_train_warns_on_four_room_without_goal(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--algo", "q", "--env", FR, "--timesteps", "50", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "smile-sb3: warning: smile_sb3/FourRoom-v0 has no goal" in err
    assert "--env-kwargs goal=103" in err
    args = ["train", "--algo", "q", "--env", FR, "--env-kwargs", "goal=103", "--timesteps", "50"]
    assert main([*args, "--no-progress"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_cli_page_shows_the_goal() -> None:
    page = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    section = page.split("## `smile-sb3 train`", 1)[1].split("\n## ", 1)[0]
    start = f"smile-sb3 train --algo smdp-dqn --env {FR}"
    command = next(line for line in section.splitlines() if line.startswith(start))
    assert "--env-kwargs goal=103" in command


# --- item 5: Ctrl-C says the truth and keeps what it says -------------------------------------
def _interrupt_after(monkeypatch: pytest.MonkeyPatch, n: int) -> None:
    """Make OptionStatsCallback raise KeyboardInterrupt (a Ctrl-C) at its n-th step."""
    from smile_sb3.callbacks.option_stats import OptionStatsCallback

    original = OptionStatsCallback._on_step
    calls = {"n": 0}

    def on_step(self: OptionStatsCallback) -> bool:
        calls["n"] += 1
        if calls["n"] == n:
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(OptionStatsCallback, "_on_step", on_step)


@pytest.mark.parametrize("algo", ["smdp-dqn", "q"])
def test_ctrl_c_during_train_saves_the_model(
    algo: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _interrupt_after(monkeypatch, 30)
    save = tmp_path / "model"
    args = ["train", "--algo", algo, "--env", "FrozenLake-v1", "--timesteps", "1000"]
    rc = main([*args, "--no-progress", "--save", str(save)])
    assert rc == 130
    err = capsys.readouterr().err.strip()
    saved = tmp_path / "model_interrupted.zip"
    assert err == (
        f"smile-sb3: interrupted after 29 of 1000 decisions; the model so far is saved to "
        f"{saved} ({save}.zip is not written)"
    )
    assert saved.is_file() and not (tmp_path / "model.zip").exists()
    if algo == "smdp-dqn":
        from smile_sb3.smdp_dqn import SMDPDQN

        assert SMDPDQN.load(saved).num_timesteps >= 29


def test_ctrl_c_during_train_without_save_says_nothing_is_saved(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _interrupt_after(monkeypatch, 5)
    rc = main(["train", "--algo", "q", "--env", "FrozenLake-v1", "--timesteps", "100"])
    assert rc == 130
    err = capsys.readouterr().err
    assert "nothing saved" in err and "checkpoint" not in err


def test_ctrl_c_during_develop_points_at_the_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from smile_sb3 import SMILe

    original = SMILe.acquire
    calls = {"n": 0}

    def acquire(self: SMILe, *args: object, **kwargs: object) -> object:
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(SMILe, "acquire", acquire)
    out = tmp_path / "dev"
    args = ["develop", "--env", "FrozenLake-v1", "--skills", "3", "--babbling-episodes", "2"]
    rc = main([*args, "--acquisition-episodes", "5", "--no-progress", "--out", str(out)])
    assert rc == 130
    err = capsys.readouterr().err.strip()
    assert err == (
        f"smile-sb3: interrupted; {out / 'checkpoint.zip'} keeps the skills developed so far: "
        f"continue with --resume --out {out}"
    )
    assert (out / "checkpoint.zip").is_file()


# --- item 6: one-line errors, exit status 2, before any work ---------------------------------
def _develop_must_not_run(monkeypatch: pytest.MonkeyPatch) -> None:
    from smile_sb3 import SMILe

    def develop(*args: object, **kwargs: object) -> None:
        raise AssertionError("develop ran before --out was checked")

    monkeypatch.setattr(SMILe, "develop", develop)


@pytest.mark.parametrize("kind", ["file", "below-a-file"])
def test_develop_out_is_checked_before_any_work(
    kind: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _develop_must_not_run(monkeypatch)
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" if kind == "file" else tmp_path / "file" / "sub"
    rc = main(["develop", "--env", "FrozenLake-v1", "--out", str(out), "--no-progress"])
    assert rc == 2
    line = _one_line_error(capsys.readouterr().err)
    assert f"--out {out}" in line
    assert ("is a file" if kind == "file" else "not a writable folder") in line


def test_train_save_folder_is_checked_before_training(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("x")
    rc = main(
        ["train", "--algo", "q", "--env", "FrozenLake-v1", "--timesteps", "10",
         "--save", str(tmp_path / "file" / "model"), "--no-progress"]
    )
    assert rc == 2
    out, err = capsys.readouterr()
    assert "--save's folder" in _one_line_error(err) and "decisions" not in out


def test_options_pointing_at_a_folder(
    options_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = options_file.parent
    args = ["train", "--algo", "q", "--env", FR, "--timesteps", "10", "--no-progress"]
    assert main([*args, "--options", str(folder)]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert line == (
        f"smile-sb3: error: {folder} is a folder, not an options file: pass {options_file}"
    )
    assert main([*args, "--options", str(tmp_path)]) == 2  # no options.zip in it: no hint
    assert _one_line_error(capsys.readouterr().err).endswith("is a folder, not an options file")


@pytest.mark.parametrize(
    ("hyperparam", "message"),
    [
        ("learning_rate=abc", "hyperparameter learning_rate='abc' of smdp-dqn must be a number"),
        ("tau=x", "hyperparameter tau='x' of smdp-dqn must be a number"),
        ("not_a_parameter=1", "unknown hyperparameter 'not_a_parameter' of smdp-dqn"),
    ],
)
def test_bad_hyperparameter_values(
    hyperparam: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(
        ["train", "--algo", "smdp-dqn", "--env", "FrozenLake-v1", "--timesteps", "10",
         "--no-progress", "--hyperparams", hyperparam]
    )
    assert rc == 2
    assert message in _one_line_error(capsys.readouterr().err)


def test_checkpoint_passed_as_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "dev"
    args = ["develop", "--env", "FrozenLake-v1", "--skills", "1", "--babbling-episodes", "2"]
    assert main([*args, "--acquisition-episodes", "5", "--no-progress", "--out", str(out)]) == 0
    capsys.readouterr()
    rc = main(
        ["train", "--algo", "q", "--env", "FrozenLake-v1", "--timesteps", "10", "--no-progress",
         "--options", str(out / "checkpoint.zip")]
    )
    assert rc == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "is a development checkpoint" in line and "corrupt" not in line
    assert "options.zip" in line and "--resume" in line


# --- item 7: --resume refuses what contradicts the checkpoint --------------------------------
DEV_FAST = ["--env", "FrozenLake-v1", "--babbling-episodes", "10", "--acquisition-episodes", "5"]


@pytest.fixture(scope="module")
def two_skill_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dev2")
    assert main(["develop", *DEV_FAST, "--skills", "2", "--seed", "4", "--no-progress",
                 "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--seed", "5", "--skills", "3"], "--seed 5 differs from the seed 4 of"),
        (["--skills", "1"], "--skills 1 is below the 2 skills"),
    ],
    ids=["seed", "skills"],
)
def test_resume_refuses_contradictions(
    extra: list[str], message: str, two_skill_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = (two_skill_run / "checkpoint.zip").read_bytes()
    capsys.readouterr()
    rc = main(["develop", *DEV_FAST, "--resume", "--no-progress", "--out", str(two_skill_run),
               *extra])
    assert rc == 2
    assert message in _one_line_error(capsys.readouterr().err)
    assert (two_skill_run / "checkpoint.zip").read_bytes() == before


def test_resume_with_the_same_seed_is_accepted(
    two_skill_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(["develop", *DEV_FAST, "--resume", "--no-progress", "--out", str(two_skill_run),
               "--seed", "4", "--skills", "2"])
    assert rc == 0
    assert "resuming from" in capsys.readouterr().out


# --- item 14: --local-interest lists its choices ---------------------------------------------
def test_local_interest_choices_in_help(capsys: pytest.CaptureFixture[str]) -> None:
    from smile_sb3.cli import LOCAL_INTEREST_CHOICES
    from smile_sb3.interest import LOCAL_INTEREST

    assert set(LOCAL_INTEREST_CHOICES) == set(LOCAL_INTEREST)
    with pytest.raises(SystemExit) as exc:
        main(["develop", "--help"])
    assert exc.value.code == 0
    assert "--local-interest {smile,entropy,controllability}" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["develop", "--local-interest", "novelty"])
    assert exc.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("smile-sb3 develop: error: argument --local-interest: invalid choice")


# --- item 10: develop --tensorboard DIR writes runs into DIR/NAME_i, like SB3 -----------------
def test_develop_tensorboard_runs_side_by_side(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tb = tmp_path / "tb"
    for i in (1, 2):
        out = tmp_path / f"dev{i}"
        rc = main(["develop", "--env", "FrozenLake-v1", "--skills", "1", "--babbling-episodes",
                   "2", "--acquisition-episodes", "5", "--no-progress", "--out", str(out),
                   "--tensorboard", str(tb)])
        assert rc == 0
        assert f"TensorBoard run: {tb / f'SMILe_FrozenLake-v1_s0_{i}'}" in capsys.readouterr().out
    assert sorted(p.name for p in tb.iterdir()) == ["SMILe_FrozenLake-v1_s0_1",
                                                     "SMILe_FrozenLake-v1_s0_2"]
    for run in tb.iterdir():
        assert any(f.name.startswith("events.out.tfevents") for f in run.iterdir())


# --- item 12: records.json documented; one numbering and one panel per iteration ------------
def test_docs_document_every_records_json_key() -> None:
    import dataclasses

    from smile_sb3.smile import IterationRecord

    page = (Path(__file__).resolve().parents[1] / "docs" / "development.md").read_text()
    section = page.split("## `records.json`", 1)[1].split("\n## ", 1)[0]
    for key in ["env", "env_kwargs", "seed", "config", "subgoals", "records"] + [
        f.name for f in dataclasses.fields(IterationRecord)
    ]:
        assert f"`{key}`" in section, key
    assert "`null`" in section and "known subgoals" in section


def test_interest_map_has_one_panel_per_iteration(tmp_path: Path) -> None:
    import gymnasium as gym

    from smile_sb3 import SMILe
    from smile_sb3.plotting import plot_interest_maps

    env = gym.make("FrozenLake-v1")
    agent = SMILe(env, seed=4, babbling_episodes=10, acquisition_episodes=5)
    agent.develop(2)
    assert [r.iteration for r in agent.records] == [0, 1]
    fig = plot_interest_maps(env, agent.records, tmp_path / "map.png")
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == [f"iteration {r.iteration}: subgoal {r.subgoal}" for r in agent.records]
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"


# --- item 13: reproduce four-room --seeds 1 develops 1 SMILe run, and says so -----------------
def test_density_runs_default_to_the_seeds(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from smile_sb3.experiments import four_room

    monkeypatch.chdir(tmp_path)  # the default --out runs/four_room: not in the checkout

    seen: list[four_room.FourRoomConfig] = []

    def fake_run(cfg: four_room.FourRoomConfig) -> dict[str, object]:
        seen.append(cfg)
        raise KeyboardInterrupt  # stop before any work

    monkeypatch.setattr(four_room, "run", fake_run)
    assert main(["reproduce", "four-room", "--seeds", "1", "--goals", "7"]) == 130
    out = capsys.readouterr().out
    assert seen[0].density_runs == 0
    assert out.splitlines()[:2] == [
        "development: 1 SMILe runs (Fig. 3: all 1; options: the first 1) + 1 Random runs",
        "tasks: 1 seeds x 7 goals x 3 methods = 21 learning runs of 100 episodes",
    ]
    main(["reproduce", "four-room", "--seeds", "2", "--density-runs", "100"])
    assert capsys.readouterr().out.startswith("development: 100 SMILe runs")


# --- item 8: python -m smile_sb3.zoo ---------------------------------------------------------
def test_zoo_help_exits_0_and_names_options(capsys: pytest.CaptureFixture[str]) -> None:
    from smile_sb3 import zoo

    assert zoo.main(["--help"]) == 0
    assert "--options FILE" in capsys.readouterr().out
    assert zoo.main(["train", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--conf-file" in out  # rl-zoo3's own help ...
    assert "--options FILE" in out and "defaults to 0 here" in out  # ... and ours


def test_zoo_arguments_seed_and_option_stats(options_file: Path) -> None:
    from smile_sb3.zoo import zoo_arguments

    base = ["train", "--algo", "smdp_dqn", "--env", FR]
    args, options = zoo_arguments(base)  # type: ignore[misc]
    assert options is None and args[args.index("--seed") + 1] == "0"
    assert not any(a.startswith("callback:") for a in args)  # no options: no option stats
    args, _ = zoo_arguments([*base, "--seed", "7"])  # type: ignore[misc]
    assert args.count("--seed") == 1 and args[args.index("--seed") + 1] == "7"
    args, options = zoo_arguments(  # type: ignore[misc]
        [*base, "--options", str(options_file), "-params", "learning_starts:50"]
    )
    assert options == str(options_file) and args.count("-params") == 1
    at = args.index("-params")
    assert args[at + 1 : at + 3] == [
        "callback:'smile_sb3.callbacks.OptionStatsCallback'",
        "learning_starts:50",
    ]


def test_zoo_tensorboard_has_option_scalars(options_file: Path, tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from smile_sb3 import zoo

    tb = tmp_path / "tb"
    args = ["train", "--algo", "smdp_dqn", "--env", FR, "-n", "200", "-f", str(tmp_path / "f")]
    args += ["-tb", str(tb), "--options", str(options_file), "-params", "learning_starts:50"]
    assert zoo.main(args) == 0
    events = sorted(tb.rglob("events.out.tfevents*"))
    assert events, "no TensorBoard run"
    acc = EventAccumulator(str(events[0].parent))
    acc.Reload()
    assert "options/primitive_steps" in acc.Tags()["scalars"]
