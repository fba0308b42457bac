"""What a new user still trips over (issue 22, part 4): each test one numbered defect."""

from __future__ import annotations

import json
import re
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


# --- 8: an options file records its env, and refuses another one ------------------------------
def _small_options(env_id: str, **kwargs: object) -> object:
    import gymnasium as gym

    from smile_sb3 import SMILe

    agent = SMILe(gym.make(env_id, **kwargs), seed=0, babbling_episodes=2,
                  acquisition_episodes=5, engine="python")
    return agent.develop(1)


def test_options_file_records_its_env_and_refuses_another(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import zipfile

    import gymnasium as gym

    from smile_sb3 import OptionSet, OptionsFileError

    path = _small_options("CliffWalking-v1").save(tmp_path / "cliff")
    manifest = json.loads(zipfile.ZipFile(path).read("manifest.json"))
    assert manifest["env"] == {"id": "CliffWalking-v1", "kwargs": {}}
    lake = gym.make("FrozenLake-v1", desc=["SFFFFFFF"] * 5 + ["FFFFFFFG"])  # 6x8: the same spaces
    with pytest.raises(OptionsFileError, match="developed on CliffWalking-v1; this env is "
                       "FrozenLake-v1"):
        OptionSet.load(path, lake)
    assert len(OptionSet.load(path, lake, match_env_id=False)) == 1
    assert OptionSet.load(path, gym.make("CliffWalking-v1")).env_id == "CliffWalking-v1"
    rc = main(["train", "--algo", "q", "--env", "FrozenLake-v1", "--env-kwargs",
               "desc=['SFFFFFFF','FFFFFFFF','FFFFFFFF','FFFFFFFF','FFFFFFFF','FFFFFFFG']",
               "--options", str(path), "--timesteps", "5", "--no-progress"])
    assert rc == 2
    assert "developed on CliffWalking-v1" in _one_line_error(capsys.readouterr().err)


def test_options_warn_on_other_env_kwargs_but_not_on_the_task(tmp_path: Path) -> None:
    import warnings

    import gymnasium as gym

    from smile_sb3 import OptionSet

    path = _small_options("FrozenLake-v1", is_slippery=False).save(tmp_path / "lake")
    with pytest.warns(UserWarning, match=r"with is_slippery=False; this env has "
                      r"is_slippery=\(default\)"):
        OptionSet.load(path, gym.make("FrozenLake-v1"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        OptionSet.load(path, gym.make("FrozenLake-v1", is_slippery=False))
        four = _small_options("smile_sb3/FourRoom-v0").save(tmp_path / "four")
        OptionSet.load(four, gym.make("smile_sb3/FourRoom-v0", goal=103))  # goal: the task
        # an env of one's own without task_kwargs: an argument only the task env has is the task
        lake = _small_options("FrozenLake-v1").save(tmp_path / "plain")
        OptionSet.load(lake, gym.make("FrozenLake-v1", is_slippery=False))


# --- 13: a useless skill is warned, recorded, and said by develop -----------------------------
def test_smile_warns_and_records_a_subgoal_never_reached() -> None:
    import gymnasium as gym

    from smile_sb3 import SMILe

    agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, babbling_episodes=3,
                  acquisition_episodes=2, acquisition_episode_steps=1, engine="python")
    with pytest.warns(UserWarning, match=r"skill 0 \(subgoal \d+\) may be useless: .*its subgoal "
                      r"was reached in 0 of 2 acquisition episodes"):
        agent.develop(1)
    assert agent.records[0].steps["acquisition_reached"] == 0
    assert "reached in 0 of 2" in agent.records[0].warnings[0]
    assert agent.get_config()["acquisition_episodes"] == 2


def test_develop_says_a_skill_with_an_empty_initiation_set(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import numpy as np

    from smile_sb3.smile import SMILe

    monkeypatch.setattr(SMILe, "_initiation_set",
                        lambda self, counts, subgoal: np.zeros(counts.shape, dtype=bool))
    out = tmp_path / "empty"
    assert _develop(out, "--env", FL, "--skills", "1") == 0
    captured = capsys.readouterr()
    assert "smile-sb3: warning: SMILe: skill 0" in captured.err
    assert "initiation set is empty" in captured.err
    assert "1 of them may be useless" in captured.out
    record = json.loads((out / "records.json").read_text())["records"][0]
    assert "initiation set is empty" in record["warnings"][0]


# --- 14: image-like integer Box observations are warned about ---------------------------------
def test_state_indexer_warns_on_image_like_box() -> None:
    import warnings

    import numpy as np
    from gymnasium import spaces

    from smile_sb3.spaces import StateIndexer

    view = spaces.Box(0, 10, shape=(7, 7, 3), dtype=np.uint8)  # MiniGrid's egocentric view
    rng = np.random.default_rng(0)
    ix = StateIndexer(view)
    with pytest.warns(UserWarning, match=r"more than 10,000 distinct states.*look like an image"
                      r".*MiniGridState") as caught:
        for _ in range(10_050):
            ix.index(rng.integers(0, 11, size=(7, 7, 3)))
    assert len([w for w in caught if "StateIndexer" in str(w.message)]) == 1  # once
    small = StateIndexer(spaces.Box(0, 3, shape=(2,), dtype=np.int64), warn_states=20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for v in range(16):
            small.index(np.array([v // 4, v % 4]))  # 16 states: below the bound, silent


# --- 15: the tests leave no runs/ folder behind --------------------------------------------------
def test_interrupted_reproduce_leaves_no_default_out_behind(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from smile_sb3.experiments import four_room

    def interrupted(cfg: object) -> dict[str, object]:
        raise KeyboardInterrupt

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(four_room, "run", interrupted)
    assert main(["reproduce", "four-room", "--seeds", "1", "--goals", "7"]) == 130
    assert not (tmp_path / "runs").exists()  # the default --out runs/four_room was removed


# --- 16: learning a tabular task does not import torch ---------------------------------------
def test_tabular_learning_does_not_import_torch() -> None:
    import subprocess
    import sys

    code = (
        "import sys, gymnasium as gym\n"
        "from smile_sb3 import SMILe, OptionsWrapper, OptionQLearning\n"
        "options = SMILe(gym.make('FrozenLake-v1'), seed=0, babbling_episodes=2,\n"
        "                acquisition_episodes=5, engine='python').develop(1)\n"
        "model = OptionQLearning(OptionsWrapper(gym.make('FrozenLake-v1'), options), seed=0)\n"
        "model.learn(3000, log_interval=10)\n"
        "assert model.num_episodes > 10\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('torch',\n"
        "      'stable_baselines3')))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


# --- 17: zip members are bounded in size and number -------------------------------------------
def _zip_with(path: Path, members: dict[str, bytes]) -> Path:
    import zipfile

    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return path


def test_options_file_inflating_past_the_limit_is_refused(tmp_path: Path) -> None:
    import zipfile

    from smile_sb3 import OptionSet, OptionsFileError

    bomb = tmp_path / "bomb.zip"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as zf:  # 300 MiB of spaces, ~0.3 MB
        with zf.open("manifest.json", "w", force_zip64=True) as fh:
            chunk = b" " * 2**20
            for _ in range(300):
                fh.write(chunk)
    assert bomb.stat().st_size < 2 * 2**20
    with pytest.raises(OptionsFileError) as info:
        OptionSet.load(bomb, None)
    message = str(info.value)
    assert "\n" not in message
    assert "member manifest.json inflates to 314,572,800 bytes (the limit is 268,435,456)" in (
        message
    )


@pytest.mark.parametrize("kind", ["options", "checkpoint", "tabular model"])
def test_zip_members_bounded_in_every_file_kind(
    kind: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import gymnasium as gym

    from smile_sb3 import OptionQLearning, OptionSet, OptionsFileError, SMILe
    from smile_sb3 import options as options_module

    monkeypatch.setattr(options_module, "ZIP_MAX_MEMBER_BYTES", 2**20)
    monkeypatch.setattr(options_module, "ZIP_MAX_MEMBERS", 50)
    member = {"options": "manifest.json", "checkpoint": "state.json",
              "tabular model": "data.json"}[kind]

    def read(path: Path) -> object:
        if kind == "options":
            return OptionSet.load(path, None)
        if kind == "checkpoint":
            return SMILe.resume(path, gym.make(FL))
        return OptionQLearning.load(path, gym.make(FL))

    big = _zip_with(tmp_path / "big.zip", {member: b"[" + b" " * (2**20 + 10)})
    with pytest.raises(OptionsFileError, match=f"member {member} inflates to 1,048,587 bytes "
                       r"\(the limit is 1,048,576\)"):
        read(big)
    many = _zip_with(tmp_path / "many.zip", {f"m{i}": b"" for i in range(51)} | {member: b"{}"})
    with pytest.raises(OptionsFileError, match=r"holds 52 members \(the limit is 50\)"):
        read(many)


# --- 6 and 9: the engine and SB3 examples of README.md and the docs, run as written -----------
ROOT = Path(__file__).resolve().parents[1]
_BLOCK = re.compile(r"^```python[^\n]*\n(.*?)^```", re.S | re.M)


def _python_blocks(needle: str) -> list[tuple[str, str]]:
    """``(page, code)`` of every python block of README.md and docs/ that contains ``needle``."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    return [
        (page.relative_to(ROOT).as_posix(), code)
        for page in pages
        for code in _BLOCK.findall(page.read_text())
        if needle in code and not code.startswith("# excerpt")
    ]


@pytest.fixture(scope="module")
def main_job_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder where the main job (``smile-sb3 develop``, its defaults) has run."""
    import os

    folder = tmp_path_factory.mktemp("main_job")
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        assert main(["develop", "--no-progress"]) == 0
    finally:
        os.chdir(cwd)
    return folder


def test_engine_examples_learn_the_task(
    main_job_folder: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    examples = _python_blocks("CompiledQLearning(")
    assert examples
    monkeypatch.chdir(main_job_folder)
    for page, code in examples:
        namespace: dict[str, object] = {}
        exec(compile(code, page, "exec"), namespace)
        model = next(v for v in namespace.values() if type(v).__name__ == "CompiledQLearning")
        lengths = list(model.episode_lengths)  # type: ignore[attr-defined]
        cap = model.step_cap  # type: ignore[attr-defined]
        at_cap = sum(n >= cap for n in lengths)
        assert at_cap <= len(lengths) // 10, f"{page}: {at_cap} of {len(lengths)} at the cap"
        assert max(lengths[-10:]) < cap, page


def test_sb3_examples_are_self_contained_and_log_option_scalars(
    main_job_folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import shutil

    import torch as th
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    examples = _python_blocks("SMDPDQN(")
    assert examples
    threads = th.get_num_threads()
    th.set_num_threads(1)
    try:
        for i, (page, code) in enumerate(examples):
            budgets = [int(n.replace("_", "")) for n in re.findall(r"learn\((\d[\d_]*)", code)]
            assert budgets and max(budgets) <= 5_000, f"{page}: budgets {budgets}"  # < 1 CPU min
            folder = tmp_path / str(i)
            shutil.copytree(main_job_folder / "runs", folder / "runs")
            monkeypatch.chdir(folder)
            small = re.sub(r"\b\d+_000\b", "300", code)  # the budgets, as test_docs_pages
            exec(compile(small, page, "exec"), {})  # a fresh namespace: its own imports
            runs = sorted((folder / "runs/tb").glob("SMDPDQN_*"))
            assert runs, page
            events = EventAccumulator(str(runs[0])).Reload()
            assert any(t.startswith("options/") for t in events.Tags()["scalars"]), page
    finally:
        th.set_num_threads(threads)


# --- the install split: `pip install -e .` is enough for the main job -------------------------
def test_extras_are_split_and_dev_holds_the_optional_parts() -> None:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    assert {"minigrid", "zoo", "ray", "docs", "dev"} <= set(extras)
    core = " ".join(project["dependencies"])
    for name in ("gymnasium", "stable-baselines3", "sb3-contrib", "torch", "numba"):
        assert name in core, name  # SB3 (and torch) are core: no [sb3] extra
    for optional in ("minigrid", "rl-zoo3", "ray", "mkdocs", "pytest", "mypy"):
        assert optional not in core, optional
    assert "smile-sb3[minigrid,zoo,ray]" in extras["dev"]


def test_main_job_runs_without_the_extras(tmp_path: Path) -> None:
    import subprocess
    import sys

    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('minigrid', 'rl_zoo3', 'ray', 'pytest', 'mkdocs'):\n"
        "            raise ModuleNotFoundError(f'No module named {name!r} (blocked)')\n"
        "sys.meta_path.insert(0, Block())\n"
        "from smile_sb3.cli import main\n"
        "sys.exit(main(['develop', '--skills', '1', '--babbling-episodes', '2',\n"
        "               '--acquisition-episodes', '5', '--no-progress']))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "runs/develop/options.zip").is_file()
