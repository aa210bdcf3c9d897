"""The absolute imports a module of the package makes, read from its source (never by importing it)."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

#: The package whose modules the import tests read.
PACKAGE = Path(__file__).resolve().parents[2] / "coadapt_study"


def absolute_imports(path: Path) -> Iterator[tuple[str, list[str]]]:
    """``(module, names)`` for every absolute import anywhere in ``path`` (in functions too):
    ``import a.b`` gives ``("a.b", [])``, ``from a.b import c, d`` gives ``("a.b", ["c", "d"])``."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module, [alias.name for alias in node.names]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, []
