"""The ``smile-sb3`` command: develop, resume, help, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from smile_sb3.cli import main

FAST = ["--babbling-episodes", "5", "--acquisition-episodes", "30", "--no-progress"]


def test_develop_writes_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["develop", "--skills", "2", "--seed", "3", "--out", str(out), *FAST]) == 0
    for name in ("options.zip", "records.json", "checkpoint.zip", "interest_map.png"):
        assert (out / name).exists(), name
    rec = json.loads((out / "records.json").read_text())
    assert rec["env"] == "smile_sb3/FourRoom-v0" and rec["seed"] == 3
    assert len(rec["records"]) == 2 and len(rec["subgoals"]) == 2
    assert (out / "interest_map.png").read_bytes()[:4] == b"\x89PNG"
    assert "2 skills" in capsys.readouterr().out


def test_develop_option_termination_flag(tmp_path: Path) -> None:
    import gymnasium as gym

    from smile_sb3 import OptionSet

    for term in ("subgoal", "learned"):
        out = tmp_path / term
        argv = ["develop", "--skills", "1", "--seed", "0", "--out", str(out),
                "--option-termination", term, *FAST]  # fmt: skip
        assert main(argv) == 0
        opts = OptionSet.load(out / "options", gym.make("smile_sb3/FourRoom-v0"))
        assert (opts[0].termination is None) == (term == "subgoal"), term
    with pytest.raises(SystemExit):
        main(["develop", "--option-termination", "never", "--out", str(tmp_path / "x")])


def test_resume_continues_and_matches(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["develop", "--skills", "1", "--out", str(a), *FAST]) == 0
    assert main(["develop", "--skills", "1", "--out", str(a), *FAST]) == 2  # exists, no --resume
    assert main(["develop", "--skills", "3", "--out", str(a), "--resume", *FAST]) == 0
    assert main(["develop", "--skills", "3", "--out", str(b), *FAST]) == 0
    assert (a / "options.zip").read_bytes() == (b / "options.zip").read_bytes()


def test_corrupt_checkpoint_one_line_error_nothing_overwritten(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "checkpoint.zip").write_bytes(b"broken")
    assert main(["develop", "--out", str(tmp_path), "--resume", *FAST]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("smile-sb3: error:") and "corrupt" in err and "\n" not in err
    assert (tmp_path / "checkpoint.zip").read_bytes() == b"broken"
    assert not (tmp_path / "options.zip").exists()


@pytest.mark.parametrize("argv,needle", [
    (["develop", "--env", "CartPole-v1"], "not supported"),
    (["develop", "--env", "NoSuchEnv-v0"], "cannot make env"),
    (["develop", "--interest-gamma", "1.5"], "interest_gamma"),
])
def test_bad_arguments_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                argv: list[str], needle: str) -> None:
    assert main([*argv, "--out", str(tmp_path / "x"), *FAST]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("smile-sb3: error:") and needle in err and "\n" not in err
    assert "Traceback" not in err


def test_argparse_errors_and_help() -> None:
    with pytest.raises(SystemExit) as e:
        main(["develop", "--skills", "zero"])
    assert e.value.code == 2
    for argv in (["--help"], ["develop", "--help"], ["reproduce", "--help"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 0


def test_console_script_help() -> None:
    res = subprocess.run([sys.executable, "-m", "smile_sb3.cli", "develop", "--help"],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0 and "--resume" in res.stdout


def test_develop_with_dqn_learner_and_tensorboard(tmp_path: Path) -> None:
    out = tmp_path / "dqn"
    argv = ["develop", "--env", "FrozenLake-v1", "--skills", "1", "--out", str(out),
            "--learner", "dqn", "--dqn-timesteps", "600", "--tensorboard", str(tmp_path / "tb"),
            *FAST]
    assert main(argv) == 0
    assert (out / "options.zip").exists()
    assert list((tmp_path / "tb").rglob("events.out.tfevents*"))
    import gymnasium as gym

    from smile_sb3 import OptionSet

    opts = OptionSet.load(out / "options", gym.make("FrozenLake-v1"))
    assert opts[0].kind == "network"
