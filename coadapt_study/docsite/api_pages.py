"""The API reference: one page per subpackage of ``coadapt_study``, one mkdocstrings block per module.

The module list is read from the installed package at build time, so a new module appears without an
edit here.
"""

from __future__ import annotations

import ast
import pkgutil
from pathlib import Path

import coadapt_study

#: Modules left out of the reference: entry points and the site's own build hook.
SKIPPED: frozenset[str] = frozenset({"coadapt_study.__main__", "coadapt_study.docsite.hooks"})


def subpackages() -> list[str]:
    """``coadapt_study.analysis``, ``coadapt_study.bench``, ... in name order."""
    root = Path(coadapt_study.__file__).parent
    return sorted(f"coadapt_study.{m.name}" for m in pkgutil.iter_modules([str(root)]) if m.ispkg)


def modules_of(package: str) -> list[str]:
    """Every module under ``package`` (its subpackages included), in name order, less :data:`SKIPPED`."""
    path = Path(coadapt_study.__file__).parent.joinpath(*package.split(".")[1:])
    found = [m.name for m in pkgutil.walk_packages([str(path)], prefix=f"{package}.") if not m.ispkg]
    return sorted(m for m in found if m not in SKIPPED)


def _docstring(package: str) -> str | None:
    """The package's own docstring (read from its ``__init__.py``, without importing it)."""
    init = Path(coadapt_study.__file__).parent.joinpath(*package.split(".")[1:], "__init__.py")
    return ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))


def page_path(package: str) -> str:
    """``api/recording.md`` for ``coadapt_study.recording``."""
    return f"api/{package.rsplit('.', 1)[-1]}.md"


def package_page(package: str) -> str:
    """The Markdown of one package's page."""
    lines = [f"# `{package}`", ""]
    if _docstring(package):
        lines += [
            f"::: {package}",
            "    options:",
            "      members: false",
            "      show_root_heading: false",
            "",
        ]
    for module in modules_of(package):
        lines += [f"## `{module}`", "", f"::: {module}", "    options:", "      show_root_heading: false", ""]
    return "\n".join(lines)


def top_level_modules() -> list[str]:
    """``coadapt_study.constraints``, ``coadapt_study.errors``: the modules beside the subpackages."""
    root = Path(coadapt_study.__file__).parent
    found = (f"coadapt_study.{m.name}" for m in pkgutil.iter_modules([str(root)]) if not m.ispkg)
    return sorted(m for m in found if m not in SKIPPED)


def index_page() -> str:
    """The API reference's index: the top-level modules, then a link per subpackage."""
    lines = ["# API reference", "", "Generated from the docstrings at build time, one page per package.", ""]
    lines += [f"- [`{p}`]({page_path(p).removeprefix('api/')})" for p in subpackages()]
    lines += [""]
    for module in top_level_modules():
        lines += [f"## `{module}`", "", f"::: {module}", "    options:", "      show_root_heading: false", ""]
    return "\n".join(lines)
