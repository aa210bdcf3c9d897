"""griffe_roles.py: Sphinx roles in docstrings become inline code for the API pages."""

from __future__ import annotations

from pathlib import Path

import griffe

from coadapt_study.docsite.griffe_roles import SphinxRolesAsCode, strip_roles

REPO = Path(__file__).resolve().parents[2]


def test_roles_become_code_and_a_tilde_keeps_the_last_name():
    text = "See :class:`~coadapt_study.recording.records.StepRecord` and :func:`read_steps`, :data:`X`."
    assert strip_roles(text) == "See `StepRecord` and `read_steps`, `X`."
    assert strip_roles("plain ``code`` stays") == "plain ``code`` stays"


def test_the_extension_rewrites_loaded_docstrings():
    module = griffe.load(
        "coadapt_study.recording.readers",
        extensions=griffe.load_extensions(SphinxRolesAsCode),
        search_paths=[str(REPO)],
    )
    texts = [
        module.docstring.value,
        *(m.docstring.value for m in module.members.values() if not m.is_alias and m.docstring),
    ]
    assert not any(":func:`" in t or ":class:`" in t for t in texts)
    assert "`RecordingError`" in module.docstring.value
