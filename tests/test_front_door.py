"""What a new user still trips over (issue 22, part 4): each test one numbered defect."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import smile_sb3  # noqa: F401
from smile_sb3.cli import main

FL = "FrozenLake-v1"
#: a small, fast development (the Python path: no compile)
SMALL = [
    "--babbling-episodes", "2", "--acquisition-episodes", "5", "--engine", "python",
    "--no-progress",
]


def _one_line_error(err: str, prefix: str = "smile-sb3: error: ") -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith(prefix), err
    return lines[0]


def _develop(out: Path, *extra: str) -> int:
    return main(["develop", "--out", str(out), *SMALL, *extra])


# --- 1: an env id whose module does not exist is one line, in every command -------------------
def test_unknown_env_module_is_one_line_in_develop_train_and_zoo(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from smile_sb3 import zoo

    assert _develop(tmp_path / "d", "--env", "nosuchmod:X-v0") == 2
    assert "No module named 'nosuchmod'" in _one_line_error(capsys.readouterr().err)
    rc = main(["train", "--algo", "q", "--env", "nosuchmod:X-v0", "--timesteps", "5"])
    assert rc == 2
    assert "No module named 'nosuchmod'" in _one_line_error(capsys.readouterr().err)
    rc = zoo.main(["train", "--algo", "dqn", "--env", "nosuchmod:X-v0", "-n", "10",
                   "-f", str(tmp_path / "logs")])
    assert rc == 2
    err = _one_line_error(capsys.readouterr().err, "smile_sb3.zoo: error: ")
    assert "cannot make env 'nosuchmod:X-v0'" in err and "No module named 'nosuchmod'" in err


# --- 2: --resume continues the run it names: env, env kwargs, skills ---------------------------
def _interrupt_after_first_skill(monkeypatch: pytest.MonkeyPatch) -> None:
    from smile_sb3.smile import SMILe

    original = SMILe.save_checkpoint

    def save_then_interrupt(self: SMILe, directory: str) -> Path:
        original(self, directory)
        raise KeyboardInterrupt

    monkeypatch.setattr(SMILe, "save_checkpoint", save_then_interrupt)


def test_resume_as_the_hint_says_continues_the_same_env_and_skills(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "taxi"
    with monkeypatch.context() as m:
        _interrupt_after_first_skill(m)
        rc = _develop(out, "--env", "Taxi-v4", "--env-kwargs", "is_rainy=True", "--skills", "3")
    assert rc == 130
    hint = capsys.readouterr().err
    assert f"--resume --out {out}" in hint
    # run as the hint says: no --env, no --env-kwargs, no --skills
    assert main(["develop", "--resume", "--out", str(out), "--no-progress"]) == 0, (
        capsys.readouterr().err
    )
    records = json.loads((out / "records.json").read_text())
    assert records["env"] == "Taxi-v4"
    assert records["env_kwargs"] == {"is_rainy": True}
    assert len(records["subgoals"]) == 3


# --- 3: --resume refuses a changed setting ---------------------------------------------------
def test_resume_refuses_changed_settings(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fl"
    assert _develop(out, "--env", FL, "--skills", "1") == 0
    capsys.readouterr()
    before = (out / "records.json").read_bytes()
    for flag, value in [
        ("--babbling-episodes", "7"),
        ("--acquisition-episodes", "6"),
        ("--subgoal-rule", "random"),
        ("--env", "CliffWalking-v1"),
        ("--env-kwargs", "is_slippery=False"),
        ("--learner", "dqn"),
    ]:
        rc = main(["develop", "--resume", "--out", str(out), "--skills", "2", flag, value])
        assert rc == 2, flag
        err = _one_line_error(capsys.readouterr().err)
        assert f"{flag} {value}" in err and "differs" in err, err
    assert (out / "records.json").read_bytes() == before
    # the same values as the checkpoint's are accepted
    rc = main(["develop", "--resume", "--out", str(out), "--skills", "2",
               "--babbling-episodes", "2", "--env", FL, "--no-progress"])
    assert rc == 0
    records = json.loads((out / "records.json").read_text())
    assert records["config"]["babbling_episodes"] == 2 and len(records["subgoals"]) == 2


# --- 4: running the main job twice: --overwrite ----------------------------------------------
def test_second_run_into_the_same_out_needs_resume_or_overwrite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "twice"
    assert _develop(out, "--env", FL, "--skills", "1") == 0
    capsys.readouterr()
    assert _develop(out, "--env", FL, "--skills", "1") == 2
    assert "--overwrite" in _one_line_error(capsys.readouterr().err)
    assert _develop(out, "--env", FL, "--skills", "1", "--seed", "3", "--overwrite") == 0
    assert json.loads((out / "records.json").read_text())["seed"] == 3
    assert _develop(out, "--resume", "--overwrite") == 2
    assert "contradict" in _one_line_error(capsys.readouterr().err)


# --- 5: --tensorboard given a file, or a folder that cannot be made -----------------------------
@pytest.mark.parametrize(
    "command",
    [
        ["develop", *SMALL, "--env", FL, "--skills", "1"],
        ["train", "--algo", "q", "--env", FL, "--timesteps", "10", "--no-progress"],
        ["train", "--algo", "smdp-dqn", "--env", FL, "--timesteps", "10", "--no-progress"],
    ],
    ids=["develop", "train-q", "train-smdp-dqn"],
)
def test_bad_tensorboard_folder_is_one_line_naming_the_flag(
    command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    extra = ["--out", str(tmp_path / "out")] if command[0] == "develop" else []
    for tb in (a_file, a_file / "below"):
        assert main([*command, *extra, "--tensorboard", str(tb)]) == 2
        assert f"--tensorboard {tb}" in _one_line_error(capsys.readouterr().err)


# --- 7: develop takes --env-kwargs ------------------------------------------------------------
def test_develop_env_kwargs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "k"
    rc = _develop(out, "--env", FL, "--env-kwargs", "map_name=8x8", "is_slippery=False",
                  "--skills", "1")
    assert rc == 0, capsys.readouterr().err
    records = json.loads((out / "records.json").read_text())
    assert records["env_kwargs"] == {"map_name": "8x8", "is_slippery": False}
    assert records["records"][0]["n_states"] == 64  # the 8x8 map was made
    assert _develop(tmp_path / "bad", "--env", FL, "--env-kwargs", "no_such_kwarg=1") == 2
    assert "no_such_kwarg" in _one_line_error(capsys.readouterr().err)


# --- 10: the zoo warns about a world without reward, as train does ---------------------------
def test_zoo_warns_on_four_room_without_goal(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from smile_sb3 import zoo

    common = ["train", "--algo", "dqn", "--env", "smile_sb3/FourRoom-v0", "-n", "50",
              "--device", "cpu", "-f", str(tmp_path / "logs"),
              "--hyperparams", "learning_starts:10"]
    assert zoo.main(common) == 0
    err = capsys.readouterr().err
    assert "smile_sb3.zoo: warning: smile_sb3/FourRoom-v0 has no goal" in err
    assert "--env-kwargs goal:103" in err
    assert zoo.main([*common, "--env-kwargs", "goal:103"]) == 0
    assert "has no goal" not in capsys.readouterr().err


# --- 11: a failed develop leaves no empty --out behind ----------------------------------------
@pytest.mark.parametrize("env", ["nosuchmod:X-v0", "CartPole-v1"])
def test_failed_develop_leaves_no_out_folder(
    env: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "new" / "run"
    assert _develop(out, "--env", env) == 2
    _one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "new").exists()
    existing = tmp_path / "kept"
    existing.mkdir()
    assert _develop(existing, "--env", env) == 2
    assert existing.is_dir()  # a folder that was there stays


# --- 12: "options file not found" names the file once and says what makes one ----------------
@pytest.mark.parametrize("given", ["nosuchfile.zip", "nosuchfile"])
def test_options_file_not_found_message(
    given: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    import gymnasium as gym

    from smile_sb3 import OptionSet

    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError) as info:
        OptionSet.load(given, gym.make(FL))
    message = str(info.value)
    assert message.count("nosuchfile.zip") == 1, message
    assert "smile-sb3 develop" in message
    rc = main(["train", "--algo", "q", "--env", FL, "--options", given, "--timesteps", "5"])
    assert rc == 2
    assert _one_line_error(capsys.readouterr().err).count("nosuchfile.zip") == 1
