"""Reading helpers shared by the loaders: the issue record, tolerant value parsing, partial lines.

Nothing here raises for bad data: problems are appended to a list of :class:`DataIssue`.
"""

from __future__ import annotations

import io
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from coadapt_study.recording.records import committed_text

_BOOL_TRUE = {"true", "1", "yes", "y", "t"}
_BOOL_FALSE = {"false", "0", "no", "n", "f", ""}


@dataclass(frozen=True, slots=True)
class DataIssue:
    """One problem found in the data; ``participant`` is an id, ``baseline:<run>`` or ``registry``."""

    participant: str
    task: int | None
    reason: str


def load_trace(
    path: Path | None, columns: Iterable[str], issues: list[DataIssue], who: str, task: int | None
) -> pd.DataFrame | None:
    """Read only ``columns`` of a step/trace parquet file; a problem becomes an issue and returns None."""
    if path is None:
        return None
    wanted = list(columns)
    try:
        schema_names = set(pq.read_schema(path).names)
        missing = [c for c in wanted if c not in schema_names]
        if missing:
            issues.append(DataIssue(who, task, f"{short_path(path)} lacks columns {', '.join(missing)}"))
            return None
        table = pq.read_table(path, columns=wanted)
    except (OSError, ValueError) as exc:
        issues.append(DataIssue(who, task, f"{short_path(path)} unreadable: {one_line(exc)}"))
        return None
    return pd.DataFrame({c: table.column(c).to_numpy() for c in wanted})


def committed_lines(path: Path, who: str, issues: list[DataIssue]) -> io.StringIO:
    """The file's complete lines (:func:`~coadapt_study.recording.records.committed_text`, bad bytes
    replaced); a partial last line (a crash mid-write) is left out and reported as an issue."""
    text, tail = committed_text(path, errors="replace")
    if tail:
        issues.append(
            DataIssue(who, None, f"{path.name}: partial last line ignored (crash mid-write?): {tail[:40]!r}")
        )
    return io.StringIO(text)


def dig(mapping: Any, *keys: str) -> Any:
    for k in keys:
        if not isinstance(mapping, dict):
            return None
        mapping = mapping.get(k)
    return mapping


def as_bool(value: Any) -> bool | None:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return None
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | float | np.integer | np.floating):
        return bool(value)
    text = str(value).strip().lower()
    if text in _BOOL_TRUE:
        return True
    if text in _BOOL_FALSE:
        return False if text else None
    return None


def as_float(value: Any) -> float:
    try:
        return float(value) if value is not None else float("nan")
    except (TypeError, ValueError):
        return float("nan")


def as_int(value: Any) -> int | None:
    number = as_float(value)
    return int(number) if np.isfinite(number) else None


def short_path(path: Path) -> str:
    parts = path.parts
    return "/".join(parts[-3:]) if len(parts) >= 3 else str(path)


def one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:200]
