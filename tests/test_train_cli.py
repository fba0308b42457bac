"""``smile-sb3 train``: every algorithm at a tiny budget, with and without options; errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import smile_sb3  # noqa: F401
from smile_sb3 import OptionQLearning
from smile_sb3.cli import main
from smile_sb3.train import ALGOS, DEFAULT_HYPERPARAMS, train

ENV = "smile_sb3/FourRoom-v0"
FAST = {
    "smdp-dqn": ["learning_starts=50"],
    "dqn": ["learning_starts=50"],
    "ppo": ["n_steps=64", "batch_size=32", "n_epochs=1"],
    "maskable-ppo": ["n_steps=64", "batch_size=32", "n_epochs=1"],
    "q": [],
}


def _load(algo: str, path: Path, env: Any = None) -> Any:
    if algo == "q":
        return OptionQLearning.load(path, env)
    if algo == "smdp-dqn":
        from smile_sb3.smdp_dqn import SMDPDQN

        return SMDPDQN.load(path)
    if algo == "dqn":
        from stable_baselines3 import DQN

        return DQN.load(path)
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import PPO

    from smile_sb3.smdp_ppo import SMDPPPO

    return {"SMDPPPO": SMDPPPO, "MaskablePPO": MaskablePPO, "PPO": PPO}[_saved_class(path)].load(
        path
    )


def _saved_class(path: Path) -> str:
    """Which PPO saved ``path``: SMDPPPO saves ``gae_lambda_per``, MaskablePPO a maskable policy."""
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(path, device="cpu")
    if "gae_lambda_per" in data:
        return "SMDPPPO"
    return "MaskablePPO" if "Maskable" in data["policy_class"].__name__ else "PPO"


@pytest.mark.parametrize("with_options", [False, True], ids=["primitives", "options"])
@pytest.mark.parametrize("algo", ALGOS)
def test_train_each_algo(
    algo: str,
    with_options: bool,
    options_file: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    args = ["train", "--algo", algo, "--env", ENV, "--timesteps", "150", "--seed", "1"]
    args += ["--env-kwargs", "goal=103", "--save", str(tmp_path / "model")]
    args += ["--tensorboard", str(tmp_path / "tb"), "--eval-episodes", "1"]
    if FAST[algo]:
        args += ["--hyperparams", *FAST[algo]]
    if with_options:
        args += ["--options", str(options_file)]
    if algo != "q":
        args.append("--no-progress")  # the q run keeps the default progress bar
    rc = main(args)
    out, err = capsys.readouterr()
    if algo == "dqn" and with_options:
        assert rc == 2
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1 and "use --algo smdp-dqn" in lines[0]
        return
    assert rc == 0, err
    assert f"{algo} on {ENV}:" in out and "primitive steps" in out
    assert "evaluation: mean return" in out
    saved = tmp_path / "model.zip"
    assert saved.exists()
    n_actions = 4 + (2 if with_options else 0)
    env = None
    if algo == "q":
        from smile_sb3.train import make_train_env

        env, _ = make_train_env(ENV, str(options_file) if with_options else None)
    model = _load(algo, saved, env)
    assert int(model.action_space.n if algo != "q" else model.n_actions) == n_actions
    assert any((tmp_path / "tb").iterdir()), "no TensorBoard run written"
    if algo in ("ppo", "maskable-ppo"):
        from sb3_contrib import MaskablePPO

        from smile_sb3.smdp_ppo import SMDPPPO

        # ppo: PPO, or SMDPPPO with options; maskable-ppo: MaskablePPO (not SMDPPPO) always
        expected = {
            ("ppo", False): "PPO",
            ("ppo", True): "SMDPPPO",
            ("maskable-ppo", False): "MaskablePPO",
            ("maskable-ppo", True): "MaskablePPO",
        }[algo, with_options]
        assert _saved_class(saved) == expected
        assert isinstance(model, MaskablePPO) == (algo == "maskable-ppo" or with_options)
        assert isinstance(model, SMDPPPO) == (algo == "ppo" and with_options)


def test_train_api_counts_primitive_steps(options_file: Path) -> None:
    result = train(
        "smdp-dqn", ENV, 100, options=str(options_file), hyperparams={"learning_starts": 20}
    )
    assert result.decisions == 100
    assert result.primitive_steps >= 100
    a = train("q", ENV, 500, seed=3, options=str(options_file)).model.q_table
    b = train("q", ENV, 500, seed=3, options=str(options_file)).model.q_table
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "extra",
    [
        ["--algo", "nope", "--timesteps", "10"],
        ["--algo", "q", "--timesteps", "0"],
        ["--algo", "q"],
        ["--algo", "q", "--timesteps", "10", "--hyperparams", "no_equals_sign"],
        ["--algo", "q", "--timesteps", "10", "--seed", "-1"],
    ],
    ids=["algo", "timesteps", "missing-timesteps", "hyperparams-syntax", "seed"],
)
def test_bad_arguments_exit_2(extra: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["train", *extra])
    assert exc.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("smile-sb3 train: error:")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--options", "does/not/exist.zip"], "not found"),
        (["--env", "NoSuchEnv-v0"], "cannot make env"),
        (["--env", "FrozenLake-v1", "--options", "{options}"], "do not fit this env"),
        (["--gamma", "1.5"], "gamma"),
        (["--hyperparams", "not_a_parameter=1"], "not_a_parameter"),
        (["--env-kwargs", "goal=1000"], "goal"),
        (["--hyperparams", "gamma=0.9"], "--gamma"),
    ],
    ids=[
        "options-missing",
        "env",
        "options-other-env",
        "gamma",
        "unknown-hyperparam",
        "env-kw",
        "reserved-hyperparam",
    ],
)
def test_user_errors_are_one_line(
    extra: list[str], message: str, options_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    extra = [e.replace("{options}", str(options_file)) for e in extra]
    rc = main(["train", "--algo", "q", "--timesteps", "10", "--no-progress", *extra])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == 2
    assert len(lines) == 1, err
    assert lines[0].startswith("smile-sb3: error:") and message in lines[0]


def test_defaults_match_the_zoo_yaml() -> None:
    yaml = pytest.importorskip("yaml", reason="PyYAML (installed with rl-zoo3) reads the files")
    from smile_sb3.zoo import hyperparams_path

    pairs = [("smdp-dqn", "smdp_dqn"), ("dqn", "dqn"), ("ppo", "ppo"), ("ppo", "smdp_ppo")]
    for algo, zoo_name in [*pairs, ("maskable-ppo", "ppo_mask")]:
        path = hyperparams_path(zoo_name)
        assert path is not None
        entry = yaml.safe_load(path.read_text())[ENV]
        for key, value in DEFAULT_HYPERPARAMS[algo].items():
            assert entry[key] == value, (algo, key)
        assert entry["gamma"] == 0.95


def test_ppo_with_options_is_smdp_ppo_and_maskable_ppo_stays(options_file: Path) -> None:
    from sb3_contrib import MaskablePPO

    from smile_sb3.smdp_ppo import SMDPPPO

    fast = {"n_steps": 32, "batch_size": 32, "n_epochs": 1}
    opts: dict[str, Any] = {"options": str(options_file), "env_kwargs": {"goal": 103}}
    ppo = train("ppo", ENV, 32, hyperparams=fast, **opts).model
    assert type(ppo) is SMDPPPO and ppo.gamma == 0.95
    step = train("ppo", ENV, 32, hyperparams={**fast, "gae_lambda_per": "step"}, **opts).model
    assert step.gae_lambda_per == "step" and step.rollout_buffer.gae_lambda_per == "step"
    old = train("maskable-ppo", ENV, 32, hyperparams=fast, **opts).model
    assert type(old) is MaskablePPO
    plain = train("maskable-ppo", ENV, 32, hyperparams=fast, env_kwargs={"goal": 103}).model
    assert type(plain) is MaskablePPO


def test_ppo_hyperparameters_of_smdp_ppo_only_need_options(
    capsys: pytest.CaptureFixture[str],
) -> None:
    rc = main(
        ["train", "--algo", "ppo", "--env", ENV, "--timesteps", "10", "--no-progress",
         "--hyperparams", "gae_lambda_per='step'"]
    )
    err = capsys.readouterr().err
    assert rc == 2
    assert "gae_lambda_per is SMDPPPO's, which --algo ppo builds with --options" in err
    rc = main(["train", "--algo", "maskable-ppo", "--env", "CartPole-v1", "--timesteps", "10"])
    err = capsys.readouterr().err
    assert rc == 2 and "needs action masks" in err and "use --algo ppo" in err
