"""The example notebooks: stored without outputs, in sync with their scripts, and runnable.

Each notebook's source is a jupytext percent-format script, ``notebooks/NN_name.py`` (``# %%``
cells), paired with ``NN_name.ipynb`` (``jupytext --sync notebooks/NN_name.py`` after an edit).

Each notebook is executed in memory with nbclient (nothing is written back to the repo), in its
own working directory (``tmp_path``: the files it writes land there), at the budget of its
parameter cell (``BUDGET = "small"``), with matplotlib's Agg backend. The kernel is this
interpreter (``sys.executable -m ipykernel_launcher``), whatever kernelspecs are installed.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
jupytext = pytest.importorskip("jupytext")
pytest.importorskip("ipykernel")

from jupyter_client.kernelspec import KernelSpecManager  # noqa: E402
from jupyter_client.manager import AsyncKernelManager  # noqa: E402

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(p.name for p in NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL_NAME = "smile-sb3-tests"
CELL_TIMEOUT_S = 300


def test_the_five_notebooks_exist() -> None:
    assert NOTEBOOKS == [
        "01_quickstart.ipynb",
        "02_four_room.ipynb",
        "03_playworld.ipynb",
        "04_sb3_dqn_tensorboard.ipynb",
        "05_minigrid.ipynb",
    ]


def _read(name: str) -> nbformat.NotebookNode:
    return nbformat.read(NOTEBOOK_DIR / name, as_version=4)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_stored_without_outputs(name: str) -> None:
    nb = _read(name)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{name} cell {i} has stored outputs"
            assert cell.execution_count is None, f"{name} cell {i} has an execution count"
        assert "execution" not in cell.metadata, f"{name} cell {i} stores execution timing"
        assert "attachments" not in cell or not cell.attachments, f"{name} cell {i} attachments"
    assert "widgets" not in nb.metadata, f"{name} stores widget state"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_parameter_cell_runs_the_small_budget(name: str) -> None:
    """The first code cell is the (papermill-tagged) parameter cell, set to the small budget."""
    nb = _read(name)
    first = next(c for c in nb.cells if c.cell_type == "code")
    assert "parameters" in first.metadata.get("tags", [])
    assert 'BUDGET = "small"' in first.source
    assert nb.cells[0].cell_type == "markdown"  # each notebook starts by saying what it does


def test_each_notebook_has_its_script() -> None:
    scripts = sorted(p.name for p in NOTEBOOK_DIR.glob("[0-9][0-9]_*.py"))
    assert scripts == [n.replace(".ipynb", ".py") for n in NOTEBOOKS]
    assert not (NOTEBOOK_DIR / "_make_notebooks.py").exists()


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_and_script_are_in_sync(name: str) -> None:
    """The ``.ipynb`` is the pairing of its script: same cells, both ways, text for text."""
    script = NOTEBOOK_DIR / name.replace(".ipynb", ".py")
    text = script.read_text(encoding="utf-8")
    assert text.startswith("# ---\n# jupyter:\n#   jupytext:\n#     formats: ipynb,py:percent\n")
    nb = _read(name)
    assert nb.metadata["jupytext"]["formats"] == "ipynb,py:percent"
    from_script = jupytext.reads(text, fmt="py:percent")
    assert len(from_script.cells) == len(nb.cells), f"{name}: run jupytext --sync {script.name}"
    for i, (mine, theirs) in enumerate(zip(from_script.cells, nb.cells)):
        assert (mine.cell_type, mine.source, dict(mine.metadata)) == (
            theirs.cell_type,
            theirs.source,
            dict(theirs.metadata),
        ), f"{name} cell {i} differs from {script.name}: run jupytext --sync {script.name}"
    assert jupytext.writes(nb, fmt="py:percent") == text, f"run jupytext --sync {script.name}"


def _listing() -> list[str]:
    return sorted(p.name for p in NOTEBOOK_DIR.iterdir() if p.name != "__pycache__")


@pytest.fixture(scope="session")
def kernel_specs(tmp_path_factory: pytest.TempPathFactory) -> KernelSpecManager:
    """A kernelspec that launches this interpreter (not whatever ``python`` is on PATH)."""
    root = tmp_path_factory.mktemp("kernels")
    spec_dir = root / KERNEL_NAME
    spec_dir.mkdir()
    spec = {
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "smile-sb3 tests",
        "language": "python",
        "env": {"MPLBACKEND": "Agg", "PYDEVD_DISABLE_FILE_VALIDATION": "1"},
    }
    (spec_dir / "kernel.json").write_text(json.dumps(spec), encoding="utf-8")
    return KernelSpecManager(kernel_dirs=[str(root)])


@pytest.mark.slow
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name: str, tmp_path: Path, kernel_specs: KernelSpecManager) -> None:
    nb = _read(name)
    before = _listing()
    km = AsyncKernelManager(kernel_name=KERNEL_NAME, kernel_spec_manager=kernel_specs)
    client = nbclient.NotebookClient(
        nb,
        km=km,
        timeout=CELL_TIMEOUT_S,
        kernel_name=KERNEL_NAME,
        resources={"metadata": {"path": str(tmp_path)}},
    )
    t0 = time.perf_counter()
    client.execute()  # raises CellExecutionError (with the traceback) on any cell error
    seconds = time.perf_counter() - t0
    print(f"{name}: executed in {seconds:.1f} s")
    errors = [
        out
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.outputs
        if out.get("output_type") == "error"
    ]
    assert not errors
    # the outputs stayed in memory and the files it wrote went to its own folder
    assert _listing() == before
    assert all(c.outputs == [] for c in _read(name).cells if c.cell_type == "code")
