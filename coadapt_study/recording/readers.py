"""Read a participant folder back, checking every file against the column contract (``records.py``).

Each reader raises :class:`~coadapt_study.errors.RecordingError` naming the file when its columns or keys
differ from the contract. Every file is read by one rule
(:func:`~coadapt_study.recording.atomic.read_regular_bytes`): a regular file of bounded size, never a FIFO
or a device, read whole and strictly (UTF-8). A partial last line in ``events.jsonl`` or a CSV (a crash
mid-write) is not a committed record: it is skipped with a :class:`TruncatedRecordWarning` naming the
file.
"""

from __future__ import annotations

import csv
import io
import json
import warnings
from pathlib import Path
from typing import Any

import pandas as pd

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import MAX_RECORDED_BINARY_BYTES, read_regular_bytes
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EPISODE_DTYPES,
    EPISODES_FILE,
    EVENT_KEYS,
    EVENTS_FILE,
    MANIFEST_FILE,
    MANIFEST_STAMPED_KEYS,
    QUESTIONNAIRE_COLUMNS,
    QUESTIONNAIRES_FILE,
    STEP_COLUMNS,
    STEPS_DIR,
    committed_text,
    step_columns,
    steps_filename,
    vector_field_of,
)


class TruncatedRecordWarning(UserWarning):
    """A file ends in a partial line (a crash mid-write); the partial line was skipped."""


def column_difference(found: list[str], expected: list[str]) -> str:
    """A short description of how ``found`` differs from ``expected`` (for error messages)."""
    missing = [c for c in expected if c not in found]
    extra = [c for c in found if c not in expected]
    if not missing and not extra:
        return "same columns in a different order"
    return f"missing {missing}, unexpected {extra}"


def _committed_with_warning(path: Path) -> str:
    text, tail = committed_text(path)
    if tail:
        warnings.warn(
            f"{path}: skipped a truncated last line ({len(tail.encode())} bytes): {tail[:40]!r}",
            TruncatedRecordWarning,
            stacklevel=3,
        )
    return text


def read_csv_checked(
    path: Path, columns: list[str], dtypes: dict[str, str], *, text_na: bool = True
) -> pd.DataFrame:
    """Read a contract CSV: the header must equal ``columns`` exactly; a missing file gives an empty frame.

    ``text_na=False`` keeps strings such as "NA" or "None" as text (free-text answers); only empty fields
    become missing.
    """
    if not path.exists():
        return pd.DataFrame({c: pd.Series(dtype=dtypes.get(c, "str")) for c in columns})
    text = _committed_with_warning(path)
    if not text:
        raise RecordingError(f"{path}: no header line")
    header = next(csv.reader([text.split("\n", 1)[0]]))
    if header != columns:
        difference = column_difference(header, columns)
        raise RecordingError(f"{path}: columns differ from the contract ({difference})")
    na = {} if text_na else {"keep_default_na": False, "na_values": [""]}
    try:
        return pd.read_csv(io.StringIO(text), dtype=dtypes, **na)
    except (ValueError, pd.errors.ParserError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise RecordingError(f"{path}: unreadable rows: {first}") from None


def read_episodes(folder: str | Path) -> pd.DataFrame:
    """``episodes.csv`` as a DataFrame with EPISODE_COLUMNS and EPISODE_DTYPES (empty if none yet)."""
    return read_csv_checked(Path(folder) / EPISODES_FILE, EPISODE_COLUMNS, EPISODE_DTYPES)


def read_questionnaires(folder: str | Path, *, history: bool = False) -> pd.DataFrame:
    """``questionnaires.csv``, long format; ``value`` is text (missing for a skipped optional item).

    A changed answer is a later row for the same (questionnaire, item): by default only the last row per
    item is returned (the answer that counts), in file order of those rows; ``history=True`` returns every
    row as written.
    """
    dtypes = dict.fromkeys(QUESTIONNAIRE_COLUMNS, "str")
    frame = read_csv_checked(Path(folder) / QUESTIONNAIRES_FILE, QUESTIONNAIRE_COLUMNS, dtypes, text_na=False)
    if history:
        return frame
    return last_answers(frame)


def last_answers(frame: pd.DataFrame) -> pd.DataFrame:
    """The last row per (participant, questionnaire, item): changed answers superseded by later rows."""
    keys = [c for c in ("participant", "questionnaire", "item") if c in frame.columns]
    return frame.drop_duplicates(keys, keep="last").reset_index(drop=True)


def read_events(folder: str | Path) -> list[dict[str, Any]]:
    """``events.jsonl`` as a list of dicts in file order (empty if the file does not exist)."""
    path = Path(folder) / EVENTS_FILE
    if not path.exists():
        return []
    events = []
    for number, line in enumerate(_committed_with_warning(path).splitlines(), start=1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError as exc:
            raise RecordingError(f"{path}:{number}: not a JSON line: {exc.msg}") from None
        if not isinstance(event, dict):
            raise RecordingError(f"{path}:{number}: not a JSON object")
        missing = [k for k in EVENT_KEYS if k not in event]
        if missing:
            raise RecordingError(f"{path}:{number}: event lacks keys {missing}")
        events.append(event)
    return events


#: What :func:`read_json_object` tells the user to do with an unreadable file that a rerun writes again.
REDO_REMEDY = "move it aside to redo it"


def read_json_object(
    path: str | Path, what: str = "JSON file", remedy: str | None = REDO_REMEDY
) -> dict[str, Any]:
    """A JSON object file (a run's summary, a comparison's settings, a pool's record, a manifest) as a
    dict. ``remedy`` ends the message of an unreadable file (None: the file is data, not to be redone).

    Raises:
        RecordingError: one line naming the file when it cannot be read, is not JSON (torn, binary) or
            holds something other than an object.
    """
    path = Path(path)
    try:
        data = json.loads(read_regular_bytes(path).decode("utf-8"))
    except RecordingError as exc:
        hint = f"; {remedy}" if remedy else ""
        raise RecordingError(f"{exc}{hint}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        hint = f"; {remedy}" if remedy else ""
        raise RecordingError(f"{path}: unreadable {what} ({type(exc).__name__}){hint}") from None
    if not isinstance(data, dict):
        raise RecordingError(f"{path}: the {what} is not a JSON object")
    return data


def read_manifest(folder: str | Path) -> dict[str, Any]:
    """``manifest.json`` as a dict; RecordingError if missing, not JSON, or lacking a key the recorder
    stamps in (records.MANIFEST_STAMPED_KEYS)."""
    path = Path(folder) / MANIFEST_FILE
    if not path.exists():
        raise RecordingError(f"{path}: manifest not found")
    manifest = read_json_object(path, "manifest", remedy=None)
    missing = [k for k in MANIFEST_STAMPED_KEYS if k not in manifest]
    if missing:
        raise RecordingError(f"{path}: manifest lacks keys {missing}")
    return manifest


def read_steps(folder: str | Path, task: int, phase: str, episode: int) -> pd.DataFrame:
    """One episode's agent ticks (``steps/task{T}_{phase}_ep{NNN}.parquet``): exactly STEP_COLUMNS, then
    the numbered learning columns (``obs_0 ..``, see records.step_columns) in the contract's order."""
    path = Path(folder) / STEPS_DIR / steps_filename(task, phase, episode)
    if not path.exists():
        raise RecordingError(f"{path}: steps file not found")
    data = read_regular_bytes(path, limit=MAX_RECORDED_BINARY_BYTES)
    try:
        frame = pd.read_parquet(io.BytesIO(data))
    except (OSError, ValueError) as exc:
        raise RecordingError(f"{path}: unreadable Parquet: {exc}") from None
    found = list(frame.columns)
    sizes: dict[str, int] = {}
    for column in found[len(STEP_COLUMNS) :]:
        vec = vector_field_of(column)
        if vec is not None:
            sizes[vec[0]] = max(sizes.get(vec[0], 0), vec[1] + 1)
    expected = step_columns(sizes)
    if found != expected:
        difference = column_difference(found, expected)
        raise RecordingError(f"{path}: columns differ from the contract ({difference})")
    return frame
