"""api_pages.py: every module of the package is on one API page."""

from __future__ import annotations

from pathlib import Path

import coadapt_study
from coadapt_study.docsite.api_pages import SKIPPED, index_page, modules_of, package_page, subpackages


def test_every_module_is_documented_once():
    root = Path(coadapt_study.__file__).parent
    on_disk = {
        "coadapt_study." + ".".join(p.relative_to(root).with_suffix("").parts)
        for p in root.rglob("*.py")
        if p.name != "__init__.py"
    }
    pages = index_page() + "".join(package_page(p) for p in subpackages())
    blocks = {line.removeprefix("::: ") for line in pages.splitlines() if line.startswith("::: ")}
    assert on_disk - SKIPPED <= blocks
    assert "coadapt_study.recording.records" in modules_of("coadapt_study.recording")
    assert "coadapt_study.human.devices.base" in modules_of("coadapt_study.human")
