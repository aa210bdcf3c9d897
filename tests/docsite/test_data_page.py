"""data_page.py: every recorded file and column, with the dictionary's type, unit and description."""

from __future__ import annotations

from coadapt_study.docsite.data_page import data_page
from coadapt_study.recording.dictionary import RECORDED_FILES
from coadapt_study.recording.records import Phase


def _sections(page: str) -> dict[str, list[str]]:
    sections: dict[str, list[str]] = {}
    current = None
    for line in page.splitlines():
        if line.startswith("### "):
            current = line[4:].strip("`")
            sections[current] = []
        elif current is not None:
            sections[current].append(line)
    return sections


def test_every_file_and_column_is_on_the_page_with_its_unit_and_description():
    sections = _sections(data_page())
    assert list(sections) == [f.path for f in RECORDED_FILES]
    for recorded in RECORDED_FILES:
        rows = [ln for ln in sections[recorded.path] if ln.startswith("| `")]
        assert len(rows) == len(recorded.columns)
        for c, row in zip(recorded.columns, rows, strict=True):
            text = " ".join(c.description.replace("{i}", "<i>").replace("{j}", "<i + 1>").split())
            assert row == f"| `{c.name}` | {c.type} | {c.unit} | {text.replace('|', chr(92) + '|')} |"


def test_the_page_lists_every_phase():
    page = data_page()
    for phase in Phase:
        assert f"- `{phase.value}`: " in page
