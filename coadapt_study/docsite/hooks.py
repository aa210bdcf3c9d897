"""The mkdocs hook that adds the generated pages to the site (``hooks:`` in ``mkdocs.yml``).

The protocol, data, command-line and device references and the API pages are built from the code at every
``mkdocs build``; none is a file in ``docs/``. The API section of the nav lists the subpackages found.
"""

from __future__ import annotations

from typing import Any

from mkdocs.structure.files import File, Files

from coadapt_study.docsite.api_pages import index_page, package_page, page_path, subpackages
from coadapt_study.docsite.cli_page import cli_page
from coadapt_study.docsite.data_page import data_page
from coadapt_study.docsite.devices_page import devices_page
from coadapt_study.docsite.protocol_page import protocol_page


def generated_pages() -> dict[str, str]:
    """``{path under docs/: Markdown}`` of every generated page."""
    pages = {
        "reference/protocol.md": protocol_page(),
        "reference/data.md": data_page(),
        "reference/cli.md": cli_page(),
        "reference/devices.md": devices_page(),
        "api/index.md": index_page(),
    }
    pages |= {page_path(p): package_page(p) for p in subpackages()}
    return pages


#: The nav entry whose page becomes a section of the API pages, one per subpackage.
API_NAV_TITLE = "API reference"


def api_nav() -> list[Any]:
    """The API reference's nav section: the index, then a page per subpackage."""
    return [{"Overview": "api/index.md"}, *({p.rsplit(".", 1)[-1]: page_path(p)} for p in subpackages())]


def on_config(config: Any) -> Any:
    """Expand the ``API reference`` nav entry into the generated API pages."""
    for i, entry in enumerate(config["nav"] or []):
        if isinstance(entry, dict) and API_NAV_TITLE in entry:
            config["nav"][i] = {API_NAV_TITLE: api_nav()}
    return config


def on_files(files: Files, config: Any) -> Files:
    """Add the generated pages to the site's files."""
    for path, text in generated_pages().items():
        files.append(File.generated(config, path, content=text))
    return files
