"""Atomic write-once files and fsync'd appends."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import (
    TEMP_PREFIX,
    append_line,
    atomic_write_bytes,
    atomic_write_text,
    atomic_write_with,
    read_regular_bytes,
)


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


def test_a_writer_callback_that_fills_the_disk_leaves_no_file(tmp_path: Path) -> None:
    def full_disk(tmp: Path) -> None:
        tmp.write_bytes(b"half a figure")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(RecordingError, match=r"figure\.png: cannot write: No space left on device$"):
        atomic_write_with(tmp_path / "figure.png", full_disk)
    assert list(tmp_path.iterdir()) == []
    atomic_write_with(tmp_path / "figure.png", lambda tmp: tmp.write_bytes(b"png"))
    assert (tmp_path / "figure.png").read_bytes() == b"png"


def test_reading_refuses_fifos_devices_and_oversized_files_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "events.jsonl"
    os.mkfifo(fifo)  # opening it for reading would block until a writer came
    with pytest.raises(
        RecordingError, match=r"events\.jsonl: is a FIFO, device or socket, not a regular file"
    ):
        read_regular_bytes(fifo)
    (tmp_path / "episodes.csv").symlink_to("/dev/zero")  # read whole, it would never end
    with pytest.raises(RecordingError, match="not a regular file"):
        read_regular_bytes(tmp_path / "episodes.csv")
    (tmp_path / "big").write_bytes(b"x" * 11)
    with pytest.raises(RecordingError, match="11 bytes, over the 10-byte limit"):
        read_regular_bytes(tmp_path / "big", limit=10)
    assert read_regular_bytes(tmp_path / "big", limit=11) == b"x" * 11
    with pytest.raises(RecordingError, match="nope: not found"):
        read_regular_bytes(tmp_path / "nope")
