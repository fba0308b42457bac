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
    assert len(readme_blocks("python")) >= 1
    assert any("smile-sb3 develop" in b for b in readme_blocks("bash"))


def test_readme_is_a_front_door() -> None:
    """At most about 200 lines: install, the main job, the tests, a quickstart, the tables."""
    text = README.read_text()
    assert len(text.splitlines()) <= 200
    headings = [line for line in text.splitlines() if line.startswith("## ")]
    for needed in ("## Install", "## The main job", "## The tests", "## Quickstart",
                   "## Use the options with SB3", "## Development"):
        assert needed in headings, needed
    assert len(readme_blocks("python")[0].strip().splitlines()) <= 15  # the quickstart
    # the results tables, rendered from their files: Table 1, the generated worlds and the
    # Playworld's development bill (issue 21: "in README with both tables"), the SB3 pairs
    # (issue 23)
    regions = re.findall(r"<!-- results:([\w.]+)", text)
    assert regions == [
        "four_room.table1", "value", "generalize.readme", "playworld.bill", "sb3.pairs"
    ]  # fmt: skip
    assert "benchmarks/results/four_room/fig3_subgoal_density.png" in text  # a committed figure


def test_readme_main_job_needs_no_extra_and_ci_runs_its_test_command() -> None:
    bash = [line for b in readme_blocks("bash") for line in b.splitlines()]
    setup = next(line for line in bash if line.endswith("smile-sb3 develop"))
    # torch's CPU wheel first, then the package without extras, then the main job
    assert setup == "pip install torch==2.13.0 && pip install -e . && smile-sb3 develop"
    assert "python -m pytest -n 2" in bash
    ci = (README.parent / ".ci" / "run").read_text().splitlines()
    assert "python -m pytest -n 2" in ci  # .ci/run runs the README's test command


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
    # The files the blocks say they write (the SB3 example is docs/sb3.md's, run by
    # tests/test_docs_pages.py and tests/test_front_door.py).
    assert (tmp_path / "runs/frozenlake/options.zip").is_file()
    task = namespace["task"]
    assert task.action_space.n == 4 + len(namespace["options"])  # type: ignore[attr-defined]
    assert namespace["model"].num_timesteps == int(SMALL_BUDGET)  # type: ignore[attr-defined]
