"""Atomic write-once files and fsync'd appends."""

from __future__ import annotations

from pathlib import Path

import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import TEMP_PREFIX, append_line, atomic_write_bytes, atomic_write_text


def test_atomic_write_never_overwrites(tmp_path: Path) -> None:
    target = tmp_path / "manifest.json"
    atomic_write_text(target, "first")
    with pytest.raises(RecordingError, match=r"manifest\.json"):
        atomic_write_text(target, "second")
    assert target.read_text() == "first"
    assert not list(tmp_path.glob(f"{TEMP_PREFIX}*"))


def test_atomic_write_replace_swaps_content_explicitly(tmp_path: Path) -> None:
    target = tmp_path / "participants.csv"
    atomic_write_bytes(target, b"a\n")
    atomic_write_bytes(target, b"b\n", replace=True)
    assert target.read_bytes() == b"b\n"
    assert [p.name for p in tmp_path.iterdir()] == ["participants.csv"]


def test_atomic_write_into_missing_folder_names_the_folder(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="nowhere"):
        atomic_write_text(tmp_path / "nowhere" / "x.txt", "x")


def test_append_survives_reopen(tmp_path: Path) -> None:
    path = tmp_path / "events.jsonl"
    append_line(path, '{"n": 1}')
    append_line(path, '{"n": 2}')
    assert path.read_text().splitlines() == ['{"n": 1}', '{"n": 2}']


def test_append_creates_csv_with_header_once(tmp_path: Path) -> None:
    path = tmp_path / "q.csv"
    append_line(path, "1,2", header="a,b")
    append_line(path, "3,4", header="a,b")
    assert path.read_text() == "a,b\n1,2\n3,4\n"


def test_append_refuses_a_line_break(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="line break"):
        append_line(tmp_path / "x.csv", "one\ntwo")
