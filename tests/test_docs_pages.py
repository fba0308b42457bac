"""The docs pages' code runs as written, page by page, at small budgets.

Each page runs in a fresh temporary folder in which the main job (``smile-sb3 develop``, which
writes ``runs/develop/options.zip``) has been run first, as a reader of Getting started would
have. Then the page's fenced blocks run in order, in one namespace:

- a ``python`` block with a ``title="NAME.py"`` is a file the reader saves: it is written to
  the folder (which is on ``sys.path``, as ``PYTHONPATH=.`` puts it);
- another ``python`` block is executed, unless its first line is ``# excerpt ...`` (a piece of a
  file shown for reading, e.g. of ``scripts/render_docs.py``);
- a ``bash`` block's ``smile-sb3 develop`` and ``smile-sb3 train`` lines run through
  :func:`smile_sb3.cli.main` and must exit 0; its other lines are each a command listed in
  :data:`NOT_RUN` (installs, the test suite, the long reproductions), or the test fails.

The only changes are the budgets: SMILe's episode defaults are made small
(:data:`SMALL_SMILE`, through the constructor's defaults, so a block that does not pass them
gets them), every ``N_000`` in Python (``20_000``, ``5_000``) and every ``--timesteps N`` becomes
:data:`SMALL_BUDGET`.
"""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

import pytest

from smile_sb3.cli import main
from smile_sb3.smile import SMILe

DOCS = Path(__file__).resolve().parents[1] / "docs"
SMALL_BUDGET = "300"
SMALL_SMILE = {"babbling_episodes": 3, "acquisition_episodes": 20}
#: commands the pages show that the test does not run (the prefix of the line)
NOT_RUN = (
    "pip install",
    "python -m pytest",
    "mkdocs ",
    "python scripts/render_docs.py",
    "smile-sb3 reproduce",
    "python benchmarks/",
    "python -m smile_sb3.zoo",
    "tensorboard ",
)
_BLOCK = re.compile(r"^```(\w*)([^\n]*)\n(.*?)^```", re.S | re.M)
_TITLE = re.compile(r'title="([^"]+)"')
_PAGES = sorted(
    p for p in DOCS.rglob("*.md") if "```python" in p.read_text() or "```bash" in p.read_text()
)


def blocks(page: Path) -> list[tuple[str, str, str]]:
    """``(language, title, code)`` of each fenced block of ``page``, in order."""
    out = []
    for lang, attrs, code in _BLOCK.findall(page.read_text()):
        title = _TITLE.search(attrs)
        out.append((lang, title.group(1) if title else "", code))
    return out


def _commands(code: str) -> list[str]:
    """The commands of a bash block (continuation lines joined, comments dropped)."""
    joined = code.replace("\\\n", " ")
    lines = (line.split(" #")[0].strip() for line in joined.splitlines())
    return [line for line in lines if line and not line.startswith("#")]


def _run_command(line: str) -> None:
    words = shlex.split(line)
    if words and words[0].startswith("PYTHONPATH="):
        words = words[1:]
    if words[:2] in (["smile-sb3", "develop"], ["smile-sb3", "train"]):
        words = [
            SMALL_BUDGET if i and words[i - 1] == "--timesteps" else w for i, w in enumerate(words)
        ]
        assert main([*words[1:], "--no-progress"]) == 0, line
        return
    assert line.startswith(NOT_RUN), f"a command the test does not know: {line!r}"


def test_pages_have_code() -> None:
    names = {p.name for p in _PAGES}
    assert {"getting-started.md", "environments.md", "options.md", "sb3.md"} <= names


@pytest.mark.slow
@pytest.mark.parametrize("page", _PAGES, ids=lambda p: p.name)
def test_page_code_runs(
    page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, request: pytest.FixtureRequest
) -> None:
    import torch as th

    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    defaults = dict(SMILe.__init__.__kwdefaults__ or {})
    monkeypatch.setattr(SMILe.__init__, "__kwdefaults__", {**defaults, **SMALL_SMILE})
    threads = th.get_num_threads()
    th.set_num_threads(1)
    request.addfinalizer(lambda: th.set_num_threads(threads))
    modules = set(sys.modules)
    page_blocks = blocks(page)
    runs_main_job = any(
        line == "smile-sb3 develop"
        for lang, _, code in page_blocks
        if lang == "bash"
        for line in _commands(code)
    )
    if not runs_main_job:  # Getting started's main job, which the pages' blocks may read
        assert main(["develop", "--skills", "2", "--no-progress"]) == 0
    namespace: dict[str, object] = {"__name__": f"__docs_{page.stem}__"}
    for i, (lang, title, code) in enumerate(page_blocks):
        if lang == "python" and title:
            (tmp_path / title).write_text(code)
        elif lang == "python" and code.startswith("# excerpt"):
            continue
        elif lang == "python":
            code = re.sub(r"\b\d+_000\b", SMALL_BUDGET, code)
            exec(compile(code, f"{page.name} block {i + 1}", "exec"), namespace)
        elif lang == "bash":
            for line in _commands(code):
                _run_command(line)
    # the modules the page wrote (my_envs.py) are not left imported for the next page
    for name in set(sys.modules) - modules:
        if getattr(sys.modules[name], "__file__", None) and str(tmp_path) in str(
            sys.modules[name].__file__
        ):
            del sys.modules[name]
