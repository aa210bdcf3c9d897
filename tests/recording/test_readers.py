"""Readers check files against the contract and tolerate a crash's partial last line."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.recording.readers import (
    TruncatedRecordWarning,
    read_episodes,
    read_events,
    read_json_object,
    read_manifest,
    read_questionnaires,
    read_steps,
)

EVENT = {"time": "2025-01-01T10:00:00.000+00:00", "participant": "P01", "session": 1, "event": "x"}


def test_truncated_last_event_line_is_skipped_and_reported(tmp_path: Path) -> None:
    (tmp_path / "events.jsonl").write_text(json.dumps(EVENT) + '\n{"time": "20')
    with pytest.warns(TruncatedRecordWarning, match="events.jsonl"):
        events = read_events(tmp_path)
    assert events == [EVENT]


def test_truncated_last_csv_row_is_skipped(tmp_path: Path) -> None:
    (tmp_path / "questionnaires.csv").write_text(
        "participant,questionnaire,item,value\nP01,pre,a,4\nP01,pre,b"
    )
    with pytest.warns(TruncatedRecordWarning, match="questionnaires.csv"):
        frame = read_questionnaires(tmp_path)
    assert frame["item"].tolist() == ["a"]


def test_text_answers_like_na_stay_text(tmp_path: Path) -> None:
    (tmp_path / "questionnaires.csv").write_text("participant,questionnaire,item,value\nP01,post,c,NA\n")
    assert read_questionnaires(tmp_path)["value"].tolist() == ["NA"]


def test_csv_with_other_columns_names_the_file(tmp_path: Path) -> None:
    (tmp_path / "episodes.csv").write_text("participant,episode\nP01,1\n")
    with pytest.raises(RecordingError, match=r"episodes\.csv.*missing"):
        read_episodes(tmp_path)


def test_missing_csv_reads_as_empty_frame_with_contract_columns(tmp_path: Path) -> None:
    assert read_episodes(tmp_path).empty
    assert read_events(tmp_path) == []


def test_malformed_middle_event_names_file_and_line(tmp_path: Path) -> None:
    (tmp_path / "events.jsonl").write_text("not json\n" + json.dumps(EVENT) + "\n")
    with pytest.raises(RecordingError, match=r"events\.jsonl:1"):
        read_events(tmp_path)


def test_event_without_stamp_is_refused(tmp_path: Path) -> None:
    (tmp_path / "events.jsonl").write_text(json.dumps({"event": "x"}) + "\n")
    with pytest.raises(RecordingError, match="participant"):
        read_events(tmp_path)


def test_manifest_without_required_key_names_the_file(tmp_path: Path) -> None:
    (tmp_path / "manifest.json").write_text(json.dumps({"participant": "P01"}))
    with pytest.raises(RecordingError, match=r"manifest\.json.*started_at"):
        read_manifest(tmp_path)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b'{"participant": "P0', "unreadable manifest (JSONDecodeError)"),
        (b"[]", "the manifest is not a JSON object"),
    ],
)
def test_a_torn_manifest_is_named_and_not_offered_to_be_redone(tmp_path: Path, content, message) -> None:
    (tmp_path / "manifest.json").write_bytes(content)
    with pytest.raises(RecordingError, match=r"manifest\.json: " + re.escape(message)) as caught:
        read_manifest(tmp_path)
    assert "redo" not in str(caught.value)  # a session's record is data: moving it aside would lose it


def test_steps_with_other_columns_name_the_file(tmp_path: Path) -> None:
    (tmp_path / "steps").mkdir()
    pd.DataFrame({"step": [0]}).to_parquet(tmp_path / "steps" / "task1_human_ep001.parquet")
    with pytest.raises(RecordingError, match=r"task1_human_ep001\.parquet"):
        read_steps(tmp_path, 1, "human", 1)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b'{"kind": "baseline", "ta', "unreadable run summary (JSONDecodeError)"),
        (b"\xff\xfe\x00binary", "unreadable run summary (UnicodeDecodeError)"),
        (b"[1, 2]", "the run summary is not a JSON object"),
    ],
)
def test_read_json_object_names_the_file_of_a_torn_or_foreign_object(tmp_path, content, message):
    path = tmp_path / "summary.json"
    path.write_bytes(content)
    with pytest.raises(RecordingError, match=r"^.*summary\.json: " + re.escape(message)):
        read_json_object(path, "run summary")
    path.write_text('{"kind": "baseline"}', encoding="utf-8")
    assert read_json_object(path, "run summary") == {"kind": "baseline"}
