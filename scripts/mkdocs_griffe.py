"""Griffe extensions for the API reference (``mkdocs.yml``: mkdocstrings' ``extensions``).

- :class:`PackageDirs`: ``smile_sb3.envs`` and ``smile_sb3.callbacks`` live in ``envs/`` and
  ``callbacks/`` (``[tool.setuptools] package-dir`` in ``pyproject.toml``), not under
  ``smile_sb3/``, where Griffe's static loader looks for them. This attaches them to the
  ``smile_sb3`` package it loaded, read from their real folders.
- :class:`DocstringDialect`: the docstrings are Google style with a few reStructuredText
  habits that Markdown would mangle: ``Example:`` (Griffe knows ``Examples:``), Sphinx roles
  (``:class:`~smile_sb3.OptionSet```) and ``::`` before a literal block. Rewritten, for the
  docs only, to ``Examples:``, code spans and ``:``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

import griffe

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 (the docs extra installs tomli there)
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]

_ROLE = re.compile(r":(?:py:)?(?:class|meth|func|attr|data|mod|obj|exc|const):`~?([^`]+)`")
_EXAMPLE = re.compile(r"^(\s*)Example:\s*$", re.M)
_LITERAL = re.compile(r"(\S)::$", re.M)


class PackageDirs(griffe.Extension):
    """Attach the subpackages that ``package-dir`` maps outside their parent's folder."""

    def __init__(self, pyproject: str = "pyproject.toml") -> None:
        config = tomllib.loads((ROOT / pyproject).read_text())
        mapping = config["tool"]["setuptools"].get("package-dir", {})
        self.mapping = {name: ROOT / folder for name, folder in mapping.items() if "." in name}

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        for dotted, folder in self.mapping.items():
            parent_path, name = dotted.rsplit(".", 1)
            if parent_path.split(".")[0] != pkg.name:
                continue
            sub = griffe.load(
                folder,
                modules_collection=loader.modules_collection,
                lines_collection=loader.lines_collection,
                docstring_parser=loader.docstring_parser,
                docstring_options=loader.docstring_options,
                extensions=loader.extensions,
            )
            parent = (
                pkg if parent_path == pkg.name else pkg.get_member(parent_path.split(".", 1)[1])
            )
            parent.set_member(name, sub)
            # the folder's own top-level name is not an importable module: drop it
            if name in loader.modules_collection.members:
                del loader.modules_collection.members[name]


def rewrite_docstring(text: str) -> str:
    """The docstring ``text`` in the Markdown that mkdocstrings renders.

    Example:
        >>> rewrite_docstring("See :class:`~smile_sb3.OptionSet`::\\n\\nExample:\\n    >>> 1")
        'See `smile_sb3.OptionSet`:\\n\\nExamples:\\n    >>> 1'
    """
    text = _ROLE.sub(lambda m: f"`{m.group(1)}`", text)
    text = _EXAMPLE.sub(r"\1Examples:", text)
    return _LITERAL.sub(r"\1:", text)


class DocstringDialect(griffe.Extension):
    """Rewrite every docstring with :func:`rewrite_docstring` before it is parsed."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = rewrite_docstring(obj.docstring.value)
