"""MkDocs hooks (``mkdocs.yml``: ``hooks``): the committed results figures, and current numbers.

- The figures of ``benchmarks/results/`` (``*.png``) are served as ``figures/<run>/<file>``,
  so a page shows the committed figure itself rather than a copy that could drift.
- A page whose marked regions disagree with their results files (see
  ``scripts/render_docs.py``) is a build warning: an error under ``mkdocs build --strict``.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
sys.path.insert(0, str(Path(__file__).resolve().parent))

import render_docs  # noqa: E402

log = logging.getLogger("mkdocs.plugins.smile_sb3")


def on_files(files: Files, *, config: Any) -> Files:
    """Add every committed results figure as ``figures/<path under benchmarks/results>``."""
    for png in sorted(RESULTS.rglob("*.png")):
        uri = "figures/" + png.relative_to(RESULTS).as_posix()
        files.append(File.generated(config, uri, abs_src_path=str(png)))
    return files


def on_page_markdown(markdown: str, *, page: Any, config: Any, files: Files) -> str:
    """Warn about each region of the page that its results files no longer give."""
    name = f"docs/{page.file.src_uri}"
    try:
        bad = render_docs.check_text(markdown, name)
    except render_docs.RenderError as exc:
        log.warning(str(exc))
        return markdown
    for mismatch in bad:
        log.warning(
            f"{name}:{mismatch.line}: region {mismatch.spec!r} differs from its results "
            "files: run `python scripts/render_docs.py`"
        )
    return markdown
