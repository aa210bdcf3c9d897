"""A griffe extension for the API reference: Sphinx roles in docstrings read as code.

The docstrings cross-reference with Sphinx roles (``:class:`~pkg.Name```, ``:func:`name```,
``:data:`NAME```); mkdocstrings renders Markdown, where a role would show as literal ``:func:``. This
extension (``extensions:`` in ``mkdocs.yml``) rewrites each role to inline code of the name, the last
dotted part where the name starts with ``~``, as Sphinx shows it.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

#: ``:role:`target``` with an optional leading ``~`` (show only the last dotted part).
ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const):`(~?)([^`]+)`")


def strip_roles(text: str) -> str:
    """``:class:`~a.b.C``` -> ``C`` in backticks; ``:func:`f``` -> ``f`` in backticks."""
    return ROLE.sub(lambda m: f"`{m[2].rsplit('.', 1)[-1] if m[1] else m[2]}`", text)


class SphinxRolesAsCode(griffe.Extension):
    """Rewrite the Sphinx roles of every loaded docstring (see the module docstring)."""

    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = strip_roles(obj.docstring.value)
