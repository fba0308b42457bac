"""rl-zoo3 entry point (``python -m smile_sb3.zoo train``), in-process at tiny budgets."""

from __future__ import annotations

import os
from pathlib import Path

import gymnasium as gym
import pytest

pytest.importorskip("rl_zoo3", reason="rl-zoo3 is not installed (pip install 'smile-sb3[zoo]')")

import smile_sb3  # noqa: F401
from smile_sb3 import OptionsWrapper
from smile_sb3.smdp_dqn import SMDPDQN
from smile_sb3.zoo import (
    OPTIONS_ENV_VAR,
    hyperparams_path,
    main,
    options_wrapper,
    register_algos,
)

ENV = "smile_sb3/FourRoom-v0"


def _saved_model(log_folder: Path, algo: str) -> Path:
    runs = sorted((log_folder / algo).glob("smile_sb3-FourRoom-v0_*"))
    assert runs, f"no run folder in {log_folder / algo}"
    return runs[-1] / "smile_sb3-FourRoom-v0.zip"


@pytest.mark.parametrize("with_options", [False, True], ids=["primitives", "options"])
def test_zoo_trains_smdp_dqn(with_options: bool, options_file: Path, tmp_path: Path) -> None:
    args = ["train", "--algo", "smdp_dqn", "--env", ENV, "-n", "300", "-f", str(tmp_path)]
    args += ["--seed", "0", "--progress", "-params", "learning_starts:50"]
    if with_options:
        args += ["--options", str(options_file)]
    before = os.environ.get(OPTIONS_ENV_VAR)
    assert main(args) == 0
    assert os.environ.get(OPTIONS_ENV_VAR) == before  # restored
    model = SMDPDQN.load(_saved_model(tmp_path, "smdp_dqn"))
    assert int(model.action_space.n) == 4 + (2 if with_options else 0)  # type: ignore[attr-defined]
    assert model.gamma == 0.95
    assert model.num_timesteps == 300


def test_zoo_trains_maskable_ppo_with_options(options_file: Path, tmp_path: Path) -> None:
    from sb3_contrib import MaskablePPO

    args = ["train", "--algo", "ppo_mask", "--env", ENV, "-n", "64", "-f", str(tmp_path)]
    args += ["--seed", "0", "--options", str(options_file)]
    args += ["-params", "n_steps:64", "batch_size:32", "n_epochs:1"]
    assert main(args) == 0
    model = MaskablePPO.load(_saved_model(tmp_path, "ppo_mask"))
    assert int(model.action_space.n) == 6  # type: ignore[attr-defined]


def test_zoo_trains_smdp_ppo_with_options(options_file: Path, tmp_path: Path) -> None:
    from smile_sb3.smdp_ppo import SMDPPPO
    from smile_sb3.smdp_ppo.buffers import SMDPRolloutBuffer

    args = ["train", "--algo", "smdp_ppo", "--env", ENV, "-n", "64", "-f", str(tmp_path)]
    args += ["--seed", "0", "--options", str(options_file)]
    args += ["-params", "n_steps:64", "batch_size:32", "n_epochs:1", "gae_lambda_per:'step'"]
    assert main(args) == 0
    model = SMDPPPO.load(_saved_model(tmp_path, "smdp_ppo"))
    assert type(model) is SMDPPPO
    assert int(model.action_space.n) == 6  # type: ignore[attr-defined]
    assert model.gamma == 0.95 and model.gae_lambda_per == "step"
    assert model.rollout_buffer_class is SMDPRolloutBuffer


def test_registration_and_files() -> None:
    from smile_sb3.smdp_ppo import SMDPPPO

    algos = register_algos()
    assert algos["smdp_dqn"] is SMDPDQN
    assert algos["smdp_ppo"] is SMDPPPO
    assert "ppo_mask" in algos
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    assert HYPERPARAMS_SAMPLER["smdp_ppo"] is HYPERPARAMS_SAMPLER["ppo"]
    for algo in ("smdp_dqn", "smdp_ppo", "dqn", "ppo", "ppo_mask"):
        path = hyperparams_path(algo)
        assert path is not None and path.suffix == ".yml"
    assert hyperparams_path("sac") is None


def test_options_wrapper_reads_the_environment_variable(
    options_file: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    env = gym.make(ENV)
    assert options_wrapper(env).action_space.n == 4  # type: ignore[attr-defined]
    monkeypatch.setenv(OPTIONS_ENV_VAR, str(options_file))
    wrapped = options_wrapper(gym.make(ENV), gamma=0.9)
    assert isinstance(wrapped, OptionsWrapper)
    assert wrapped.action_space.n == 6 and wrapped.gamma == 0.9  # type: ignore[attr-defined]


def test_usage_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main([]) == 2
    assert main(["enjoy"]) == 2
    rc = main(["train", "--algo", "smdp_dqn", "--env", ENV, "--options", str(tmp_path / "x")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "only sub-command is 'train'" in err and "options file not found" in err
