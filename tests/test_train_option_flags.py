"""``--interrupt``, ``--intra-option`` and ``--tie-break`` on ``smile-sb3 train`` and the same
keys in the rl-zoo3 hyperparameters: they parse, reach the model, and are refused where they do
not apply."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

import smile_sb3  # noqa: F401
from smile_sb3.cli import main
from smile_sb3.smdp_dqn import SMDPDQN
from smile_sb3.train import LEARNER_FLAGS, make_train_env, train

ENV = "smile_sb3/FourRoom-v0"
BASE = ["train", "--env", ENV, "--timesteps", "120", "--no-progress"]


def test_smdp_dqn_flags_reach_the_model_and_its_file(
    options_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [*BASE, "--algo", "smdp-dqn", "--options", str(options_file), "--interrupt"]
    args += ["--intra-option", "--hyperparams", "learning_starts=40", "--eval-episodes", "1"]
    rc = main([*args, "--save", str(tmp_path / "model")])
    assert rc == 0, capsys.readouterr().err
    model = SMDPDQN.load(tmp_path / "model.zip", device="cpu")
    assert model.interrupt is True and model.intra_option is True
    result = train(
        "smdp-dqn",
        ENV,
        60,
        options=str(options_file),
        hyperparams={"learning_starts": 20},
        interrupt=False,
    )
    # --no-interrupt alone: intra_option keeps SMDPDQN's default, on for an env with options.
    assert result.model.interrupt is False and result.model.intra_option is True
    default = train(
        "smdp-dqn", ENV, 60, options=str(options_file), hyperparams={"learning_starts": 20}
    )
    assert default.model.interrupt is True and default.model.intra_option is True
    args = [*BASE, "--algo", "smdp-dqn", "--options", str(options_file), "--no-interrupt"]
    args += ["--no-intra-option", "--hyperparams", "learning_starts=40", "--eval-episodes", "1"]
    assert main([*args, "--save", str(tmp_path / "off")]) == 0, capsys.readouterr().err
    off = SMDPDQN.load(tmp_path / "off.zip", device="cpu")
    assert off.interrupt is False and off.intra_option is False


def test_q_flags_reach_the_model(options_file: Path) -> None:
    rc = main(
        [
            *BASE,
            "--algo",
            "q",
            "--options",
            str(options_file),
            "--interrupt",
            "--no-intra-option",
            "--tie-break",
            "first",
        ]
    )
    assert rc == 0
    model = train(
        "q",
        ENV,
        50,
        options=str(options_file),
        interrupt=True,
        intra_option=True,
        tie_break="primitives",
    ).model
    assert (model.interrupt, model.intra_option, model.tie_break) == (True, True, "primitives")


def test_cli_parses_the_flags() -> None:
    import argparse

    from smile_sb3.train import add_cli

    parser = argparse.ArgumentParser()
    add_cli(parser.add_subparsers())
    args = parser.parse_args(["train", "--algo", "q", "--timesteps", "5"])
    assert (args.interrupt, args.intra_option, args.tie_break) == (None, None, None)
    args = parser.parse_args(
        [
            "train",
            "--algo",
            "q",
            "--timesteps",
            "5",
            "--interrupt",
            "--no-intra-option",
            "--tie-break",
            "primitives",
        ]
    )
    assert (args.interrupt, args.intra_option, args.tie_break) == (True, False, "primitives")


@pytest.mark.parametrize(
    ("algo", "flag", "advice"),
    [
        ("dqn", "--interrupt", "use --algo q or smdp-dqn"),
        ("ppo", "--intra-option", "use --algo q or smdp-dqn"),
        ("smdp-dqn", "--tie-break=first", "use --algo q"),
        ("dqn", "--no-interrupt", "use --algo q or smdp-dqn"),
    ],
)
def test_a_flag_the_algo_lacks_is_a_one_line_error(
    algo: str, flag: str, advice: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main([*BASE, "--algo", algo, flag])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert rc == 2 and len(lines) == 1
    assert lines[0].startswith("smile-sb3: error:") and advice in lines[0]
    assert f"--algo {algo} has no {flag.split('=')[0].replace('no-', '')}" in lines[0]


def test_bad_tie_break_and_conflicting_hyperparams(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main([*BASE, "--algo", "q", "--tie-break", "last"])
    assert exc.value.code == 2
    assert "invalid choice: 'last'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="tie_break must be one of random, primitives, first"):
        train("q", ENV, 10, tie_break="last")
    with pytest.raises(ValueError, match="interrupt is set twice"):
        train("smdp-dqn", ENV, 10, interrupt=True, hyperparams={"interrupt": False})
    assert set(LEARNER_FLAGS) == {"q", "smdp-dqn", "dqn", "ppo", "maskable-ppo"}


def test_zoo_accepts_interrupt_and_intra_option(options_file: Path, tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    from smile_sb3.zoo import main as zoo_main

    args = ["train", "--algo", "smdp_dqn", "--env", ENV, "-n", "120", "--seed", "0"]
    args += ["--device", "cpu", "-f", str(tmp_path), "--options", str(options_file)]
    args += ["--hyperparams", "interrupt:True", "intra_option:True", "learning_starts:40"]
    with contextlib.redirect_stdout(io.StringIO()):
        assert zoo_main(args) == 0
    (saved,) = tmp_path.glob("smdp_dqn/*/*.zip")
    model = SMDPDQN.load(saved, device="cpu")
    assert model.interrupt is True and model.intra_option is True
    env, _ = make_train_env(ENV, str(options_file))
    assert model.action_space == env.action_space


def test_smdp_dqn_issue23_flags_reach_the_model_and_its_file(
    options_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [*BASE, "--algo", "smdp-dqn", "--options", str(options_file)]
    args += ["--interrupt-margin", "0.05", "--interrupt-start", "target_update"]
    args += ["--intra-option-values", "--exploration-option-prob", "0.3"]
    args += ["--hyperparams", "learning_starts=40"]
    rc = main([*args, "--save", str(tmp_path / "model")])
    assert rc == 0, capsys.readouterr().err
    model = SMDPDQN.load(tmp_path / "model.zip", device="cpu")
    assert model.interrupt_margin == 0.05 and model.interrupt_start == "target_update"
    assert model.intra_option_values is True and model.exploration_option_prob == 0.3
    counted = train(
        "smdp-dqn", ENV, 60, options=str(options_file), interrupt_start=25,
        hyperparams={"learning_starts": 20},
    )
    assert counted.model.interrupt_start == 25


def test_smdp_dqn_issue23_flags_refused_elsewhere_and_bad_values(options_file: Path) -> None:
    with pytest.raises(Exception, match="--interrupt-margin"):
        train("dqn", ENV, 10, interrupt_margin=0.1)
    with pytest.raises(ValueError, match="interrupt_start"):
        train("smdp-dqn", ENV, 10, options=str(options_file), interrupt_start="later")
    with pytest.raises(ValueError, match="exploration_option_prob"):
        train("smdp-dqn", ENV, 10, options=str(options_file), exploration_option_prob=2.0)
