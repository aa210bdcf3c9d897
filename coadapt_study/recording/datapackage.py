"""Self-describing data: Frictionless Data Package descriptors generated from the column contract.

:func:`participant_package` describes one participant folder (``datapackage.json`` beside
``manifest.json``): ``episodes.csv``, ``questionnaires.csv`` and every steps Parquet file as tabular
resources whose fields carry the contract's type, unit and description
(:mod:`coadapt_study.recording.records`), plus ``manifest.json`` and ``events.jsonl`` as file resources.
:func:`table_package` describes a folder of CSV tables (the analysis output) the same way.

:func:`software_versions` lists the library versions a manifest records.
"""

from __future__ import annotations

import json
import platform
import re
from collections.abc import Callable, Iterable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq

from coadapt_study.errors import RecordingError
from coadapt_study.recording.columns import FieldDoc
from coadapt_study.recording.dictionary import (
    EPISODE_FIELD_DOCS,
    FILE_DESCRIPTIONS,
    QUESTIONNAIRE_FIELD_DOCS,
    step_field_doc,
)
from coadapt_study.recording.records import (
    EPISODES_FILE,
    EVENTS_FILE,
    MANIFEST_FILE,
    QUESTIONNAIRES_FILE,
    STEPS_DIR,
)

#: Distributions whose versions every manifest records (besides Python).
VERSIONED_DISTRIBUTIONS: tuple[str, ...] = (
    "numpy",
    "mujoco",
    "pin",
    "torch",
    "stable-baselines3",
    "gymnasium",
    "pygame-ce",
)

PROFILE = "data-package"
_ARROW_TO_TABLE = {
    "string": "string",
    "large_string": "string",
    "int64": "integer",
    "double": "number",
    "bool": "boolean",
    "float": "number",
    "int32": "integer",
}


def software_versions() -> dict[str, str | None]:
    """``{"python": "3.11.9", "numpy": "2.1.0", ...}``; None for a distribution that is not installed."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for dist in VERSIONED_DISTRIBUTIONS:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def resource_name(text: str) -> str:
    """A valid Frictionless resource name (lower case, ``[-a-z0-9._]``) from a file name."""
    return re.sub(r"[^-a-z0-9.]+", "-", text.lower()).strip("-") or "resource"


def field_descriptor(name: str, doc: FieldDoc) -> dict[str, Any]:
    """A Table Schema field with the contract's type, description and (custom property) unit."""
    field: dict[str, Any] = {"name": name, "type": doc.type, "description": doc.description}
    if doc.unit:
        field["unit"] = doc.unit
    return field


def tabular_resource(
    path: str, fmt: str, fields: Iterable[dict[str, Any]], description: str, name: str | None = None
) -> dict[str, Any]:
    """A tabular resource descriptor (``csv`` or ``parquet``)."""
    mediatype = {"csv": "text/csv", "parquet": "application/vnd.apache.parquet"}[fmt]
    return {
        "name": name or resource_name(Path(path).stem),
        "type": "table",
        "path": path,
        "format": fmt,
        "mediatype": mediatype,
        "encoding": "utf-8",
        "description": description,
        "schema": {"fields": list(fields)},
    }


def file_resource(path: str, fmt: str, mediatype: str, description: str) -> dict[str, Any]:
    """A non-tabular resource (JSON document, JSON lines)."""
    return {
        "name": resource_name(Path(path).stem),
        "type": "file",
        "path": path,
        "format": fmt,
        "mediatype": mediatype,
        "description": description,
    }


def _csv_header(path: Path) -> list[str]:
    with open(path, encoding="utf-8", newline="") as fh:
        line = fh.readline().rstrip("\r\n")
    return line.split(",") if line else []


def _documented(columns: list[str], docs: Callable[[str], FieldDoc], where: Path) -> list[dict[str, Any]]:
    fields = []
    for c in columns:
        try:
            fields.append(field_descriptor(c, docs(c)))
        except KeyError:
            raise RecordingError(
                f"{where}: column {c!r} is not in the contract (recording/records.py)"
            ) from None
    return fields


def _steps_resource(folder: Path, path: Path) -> dict[str, Any]:
    schema = pq.read_schema(path)
    fields = _documented(schema.names, step_field_doc, path)
    for field, arrow in zip(fields, schema, strict=True):
        expected = _ARROW_TO_TABLE.get(str(arrow.type))
        if expected is not None and expected != field["type"]:
            raise RecordingError(
                f"{path}: column {arrow.name} is {arrow.type}, contract says {field['type']}"
            )
    rel = path.relative_to(folder).as_posix()
    return tabular_resource(
        rel, "parquet", fields, f"agent ticks of {path.stem}", name=resource_name(f"steps-{path.stem}")
    )


def participant_package(folder: Path, manifest: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The Data Package descriptor of a participant folder, from the files present in it."""
    folder = Path(folder)
    manifest = manifest or {}
    pid = str(manifest.get("participant", folder.name))
    resources: list[dict[str, Any]] = []
    if (folder / MANIFEST_FILE).is_file():
        resources.append(
            file_resource(MANIFEST_FILE, "json", "application/json", FILE_DESCRIPTIONS[MANIFEST_FILE])
        )
    if (folder / EVENTS_FILE).is_file():
        resources.append(
            file_resource(EVENTS_FILE, "jsonl", "application/x-ndjson", FILE_DESCRIPTIONS[EVENTS_FILE])
        )
    for name, docs in ((EPISODES_FILE, EPISODE_FIELD_DOCS), (QUESTIONNAIRES_FILE, QUESTIONNAIRE_FIELD_DOCS)):
        path = folder / name
        if path.is_file():
            fields = _documented(_csv_header(path), docs.__getitem__, path)
            resources.append(tabular_resource(name, "csv", fields, FILE_DESCRIPTIONS[name]))
    for path in sorted((folder / STEPS_DIR).glob("*.parquet")):
        resources.append(_steps_resource(folder, path))
    return {
        "profile": PROFILE,
        "name": resource_name(f"coadapt-{pid}"),
        "title": f"Co-adaptation study: participant {pid}",
        "description": (
            "One participant's recorded session(s). Column types, units and meanings come from the "
            "column contract of coadapt_study.recording.records; models/ (SB3 checkpoints) is not listed."
        ),
        "version": str(manifest.get("package_version", "")) or None,
        "created": manifest.get("ended_at") or manifest.get("started_at"),
        "resources": resources,
    }


def table_package(
    folder: Path, tables: Mapping[str, Path], docs: Callable[[str], FieldDoc], title: str, description: str
) -> dict[str, Any]:
    """A Data Package of CSV ``tables`` (name -> path inside ``folder``), fields described by ``docs``."""
    resources = []
    for name, path in tables.items():
        fields = _documented(_csv_header(path), docs, path)
        rel = Path(path).relative_to(folder).as_posix()
        resources.append(tabular_resource(rel, "csv", fields, f"{name} table", name=resource_name(name)))
    return {
        "profile": PROFILE,
        "name": resource_name(title),
        "title": title,
        "description": description,
        "resources": resources,
    }


def package_json(descriptor: Mapping[str, Any]) -> str:
    """The descriptor as JSON text (keys with None values left out)."""
    return (
        json.dumps({k: v for k, v in descriptor.items() if v is not None}, indent=2, ensure_ascii=False)
        + "\n"
    )
