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


def test_readme_cli_table_shows_the_goal() -> None:
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    row = next(line for line in readme.splitlines() if line.startswith("| `smile-sb3 train"))
    assert "--env-kwargs goal=103" in row
