"""The README's Python code blocks run as written, in order, in one namespace.

The working folder is a fresh temporary one in which the Set-up's main job
(``smile-sb3 develop``, which writes ``runs/develop/options.zip``) has been run at a small
budget first, as a new user would have run it. The only change to the blocks is the budget:
every ``20_000`` (timesteps) becomes :data:`SMALL_BUDGET`, so that the test stays fast.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import torch as th

from smile_sb3.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
SMALL_BUDGET = "300"
_BLOCK = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)


def readme_blocks(language: str) -> list[str]:
    """The README's fenced code blocks in ``language``, in order."""
    return [code for lang, code in _BLOCK.findall(README.read_text()) if lang == language]


def test_readme_has_python_and_bash_blocks() -> None:
    assert len(readme_blocks("python")) >= 2
    assert any("smile-sb3 develop" in b for b in readme_blocks("bash"))


def test_readme_python_blocks_run_in_order(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, request: pytest.FixtureRequest
) -> None:
    monkeypatch.chdir(tmp_path)
    threads = th.get_num_threads()
    th.set_num_threads(1)  # small networks: one thread is faster on a shared machine
    request.addfinalizer(lambda: th.set_num_threads(threads))
    # The Set-up's `smile-sb3 develop` (default env and --out), at a small budget.
    status = main(
        [
            "develop", "--skills", "2", "--babbling-episodes", "2",
            "--acquisition-episodes", "10", "--no-progress",
        ]
    )
    assert status == 0
    assert (tmp_path / "runs/develop/options.zip").is_file()
    namespace: dict[str, object] = {"__name__": "__readme__"}
    for i, block in enumerate(readme_blocks("python")):
        code = re.sub(r"\b20_000\b", SMALL_BUDGET, block)
        exec(compile(code, f"README.md python block {i + 1}", "exec"), namespace)
    # The files the blocks say they write.
    assert (tmp_path / "runs/frozenlake/options.zip").is_file()
    # tb_log_name="SMDPDQN" with tensorboard_log="runs/tb": SB3's run folder SMDPDQN_1.
    runs = sorted(p.name for p in (tmp_path / "runs/tb").iterdir())
    assert runs == ["SMDPDQN_1"]
    assert any((tmp_path / "runs/tb/SMDPDQN_1").iterdir())
