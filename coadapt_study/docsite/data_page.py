"""The data reference page, generated from the data dictionary (:mod:`coadapt_study.recording.dictionary`):
every file a study writes, and every column with its type, unit and description."""

from __future__ import annotations

from collections.abc import Sequence

from coadapt_study.recording.dictionary import PLACEHOLDERS, RECORDED_FILES, RecordedFile
from coadapt_study.recording.records import PHASE_MEANINGS, VECTOR_FIELDS


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def file_section(recorded: RecordedFile) -> list[str]:
    """The Markdown lines of one file: its path, format and meaning, then its columns' table."""
    lines = [f"### `{recorded.path}`", "", f"{recorded.format}: {recorded.description}.", ""]
    if recorded.columns:
        lines += ["| column | type | unit | description |", "|---|---|---|---|"]
        for c in recorded.columns:
            vector = c.name.endswith("_<i>") and c.name[: -len("_<i>")] in VECTOR_FIELDS
            text = c.description.replace("{i}", "<i>").replace("{j}", "<i + 1>") if vector else c.description
            lines.append(f"| `{c.name}` | {c.type} | {_cell(c.unit)} | {_cell(text)} |")
        lines.append("")
    return lines


def data_page(files: Sequence[RecordedFile] = RECORDED_FILES) -> str:
    """The Markdown of the data reference."""
    out = [
        "# Data reference",
        "",
        "What a study writes, file by file, generated at build time from the column contract in "
        "`coadapt_study/recording/records.py` (each column's unit and description are written there once, "
        "as field metadata). The same descriptions are in every folder's `datapackage.json` (Frictionless) "
        "and in the Parquet files' field metadata. Units: `1` is dimensionless; an empty unit means the "
        "column is an id, a count, a flag or text. Forces are in N with +z up; `f_ai_n`, `f_human_n` and "
        "`f_press_n` are press magnitudes along -z.",
        "",
        "In the paths:",
        "",
        *(f"- `{k}`: {v}" for k, v in PLACEHOLDERS.items()),
        "",
        "Episode phases:",
        "",
        *(f"- `{phase.value}`: {meaning}" for phase, meaning in PHASE_MEANINGS.items()),
        "",
        "The numbered learning columns (`obs_<i>`, `action_ai_<i>`, `action_exec_<i>`, `q_<i>`, `qd_<i>`) "
        "hold one vector element each; the observation's layout is in the API reference "
        "(`coadapt_study.learning.observation`).",
        "",
        "## Files",
        "",
    ]
    for recorded in files:
        out += file_section(recorded)
    return "\n".join(out)
