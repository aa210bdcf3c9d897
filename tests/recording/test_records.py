"""records.py, the one home of the format: names built and parsed alike, the episode row and its types."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from coadapt_study.errors import RecordingError
from coadapt_study.recording.readers import read_episodes
from coadapt_study.recording.recorder import ParticipantRecorder
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EPISODE_DTYPES,
    MANIFEST_REQUIRED_KEYS,
    MANIFEST_STAMPED_KEYS,
    STEP_COLUMNS,
    TICK_FIELDS,
    EpisodeRecord,
    Phase,
    StepRecord,
    committed_text,
    model_filename,
    model_of_state,
    parse_model_filename,
    parse_steps_filename,
    state_filename,
    steps_filename,
)

tasks = st.integers(1, 99)
episodes = st.integers(1, 99_999)


@given(tasks, st.sampled_from(list(Phase)), episodes)
def test_a_steps_name_parses_back_to_its_key(task, phase, episode):
    assert parse_steps_filename(steps_filename(task, phase, episode)) == (task, phase, episode)


@given(tasks, episodes)
def test_checkpoint_and_state_names_parse_back_to_their_key(task, episode):
    assert parse_model_filename(model_filename(task, episode)) == (task, episode)
    assert parse_model_filename(state_filename(task, episode)) == (task, episode)
    state = Path("models") / state_filename(task, episode)
    assert model_of_state(state) == Path("models") / model_filename(task, episode)


@pytest.mark.parametrize(
    "name", ["task1_human_ep001.csv", "task1_Human_ep001.parquet", "x.parquet", "task1_ep001.zip.orphan-1"]
)
def test_other_names_are_not_steps_or_checkpoints(name):
    assert parse_steps_filename(name) is None
    assert parse_model_filename(name) is None


@pytest.mark.parametrize("name", ["task1_ep001.zip", "task1_epX.state.npz", "task1_ep001.state.npz.orphan-1"])
def test_a_name_that_is_not_a_state_file_has_no_model(name):
    assert model_of_state(Path(name)) is None


def test_phases_are_the_strings_of_the_files():
    assert [str(p) for p in Phase] == ["human", "test", "autonomous", "probe"]
    assert Phase.TEST == "test" and f"{Phase.HUMAN}" == "human"


def test_episode_columns_are_the_record_fields_with_return_for_episode_return():
    names = [f.name for f in dataclasses.fields(EpisodeRecord)]
    assert [("return" if n == "episode_return" else n) for n in names] == EPISODE_COLUMNS
    assert list(EPISODE_DTYPES) == EPISODE_COLUMNS
    assert EPISODE_DTYPES["success"] == "bool" and EPISODE_DTYPES["episode"] == "int64"
    assert EPISODE_DTYPES["return"] == "float64" and EPISODE_DTYPES["phase"] == "str"


def test_tick_fields_are_the_step_columns_after_the_stamp():
    assert TICK_FIELDS[0] == "step"
    assert [c for c in STEP_COLUMNS if c in TICK_FIELDS] == [c for c in TICK_FIELDS if c in STEP_COLUMNS]
    assert set(STEP_COLUMNS) - set(TICK_FIELDS) == {"participant", "session", "task", "phase", "episode"}


def test_the_manifest_keys_a_study_needs_include_those_the_recorder_stamps():
    assert MANIFEST_REQUIRED_KEYS[: len(MANIFEST_STAMPED_KEYS)] == MANIFEST_STAMPED_KEYS
    assert {"protocol", "seeds", "device"} <= set(MANIFEST_REQUIRED_KEYS)


def test_committed_text_keeps_whole_lines_and_returns_the_tail(tmp_path):
    path = tmp_path / "x.csv"
    path.write_bytes(b"a,b\n1,2\n3,")
    assert committed_text(path) == ("a,b\n1,2\n", "3,")
    path.write_bytes(b"a\n\xff\n")
    with pytest.raises(RecordingError, match=r"x\.csv: not UTF-8"):
        committed_text(path)
    assert committed_text(path, errors="replace") == ("a\n\ufffd\n", "")


def _episode(**values) -> EpisodeRecord:
    base = dict.fromkeys((f.name for f in dataclasses.fields(EpisodeRecord)), 0.0)
    base.update(
        participant="P01",
        session=1,
        condition="visual",
        task=1,
        phase=Phase.HUMAN,
        episode=1,
        steps=1,
        success=False,
        ended_early=True,
        started_at="a",
        ended_at="b",
    )
    base.update(values)
    return EpisodeRecord(**base)


def _recorder_with_one_step(folder) -> ParticipantRecorder:
    """P01's recorder with one agent tick of its first human episode recorded."""
    rec = ParticipantRecorder(folder, "P01", 1, "visual")
    rec.create({})
    step = dict.fromkeys(STEP_COLUMNS, 0.0)
    step.update(participant="P01", session=1, task=1, phase=Phase.HUMAN, episode=1, step=0, contact=True)
    rec.add_step(StepRecord(**step))
    return rec


def test_the_recorder_writes_an_episode_record_as_its_row(tmp_path):
    rec = _recorder_with_one_step(tmp_path)
    rec.end_episode(_episode(episode_return=2.5, r_band=0.5))
    row = read_episodes(tmp_path / "P01").iloc[0]
    assert (row["return"], row["r_band"], row["phase"], bool(row["ended_early"])) == (2.5, 0.5, "human", True)


def test_an_episode_record_of_the_wrong_episode_is_refused(tmp_path):
    rec = _recorder_with_one_step(tmp_path)
    with pytest.raises(RecordingError, match="episode=2, expected 1"):
        rec.end_episode(_episode(episode=2))
