"""The participant recorder: contract columns, write-once files, resume after a crash."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.recording.readers import (
    read_episodes,
    read_events,
    read_manifest,
    read_questionnaires,
    read_steps,
)
from coadapt_study.recording.recorder import ParticipantRecorder, participant_folder
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EVENT_KEYS,
    QUESTIONNAIRE_COLUMNS,
    STEP_COLUMNS,
    StepRecord,
)
from coadapt_study.testing.records import filled_episode_row, filled_step

PID, SESSION, CONDITION = "P03", 1, "visual"


def make_step(task: int, phase: str, episode: int, step: int) -> StepRecord:
    return filled_step(PID, SESSION, task, phase, episode, step)


def make_row(task: int, phase: str, episode: int, steps: int) -> dict:
    return filled_episode_row(PID, SESSION, CONDITION, task, phase, episode, steps, success=episode == 3)


def run_episode(rec: ParticipantRecorder, task: int, phase: str, episode: int, steps: int = 4) -> Path:
    for k in range(steps):
        rec.add_step(make_step(task, phase, episode, k))
    return rec.end_episode(make_row(task, phase, episode, steps))


@pytest.fixture
def recorder(tmp_path: Path) -> ParticipantRecorder:
    rec = ParticipantRecorder(tmp_path, PID, SESSION, CONDITION)
    rec.create({"protocol_sha256": "abc"})
    return rec


def reopen(root: Path) -> ParticipantRecorder:
    rec = ParticipantRecorder(root, PID, SESSION, CONDITION)
    rec.create({}, resume=True)
    return rec


def test_three_episodes_reread_match_contract_columns_and_types(recorder: ParticipantRecorder) -> None:
    for ep in (1, 2, 3):
        run_episode(recorder, 1, "human", ep)
    folder = recorder.folder
    episodes = pd.read_csv(folder / "episodes.csv")
    assert list(episodes.columns) == EPISODE_COLUMNS
    assert episodes["episode"].tolist() == [1, 2, 3]
    assert episodes["success"].dtype == bool
    assert episodes["return"].dtype == "float64"
    checked = read_episodes(folder)
    assert checked["session"].dtype == "int64" and checked["ended_early"].dtype == bool
    steps = pd.read_parquet(folder / "steps" / "task1_human_ep002.parquet")
    assert list(steps.columns) == STEP_COLUMNS
    assert steps["step"].tolist() == [0, 1, 2, 3]
    assert steps["contact"].dtype == bool and steps["f_meas_n"].dtype == "float64"
    assert steps["step"].dtype == "int64"
    assert set(steps["participant"]) == {PID}
    assert read_steps(folder, 1, "human", 3).shape == (4, len(STEP_COLUMNS))


def test_manifest_is_stamped_and_written_once(recorder: ParticipantRecorder, tmp_path: Path) -> None:
    manifest = read_manifest(recorder.folder)
    assert manifest["participant"] == PID and manifest["condition"] == CONDITION
    assert manifest["protocol_sha256"] == "abc" and "started_at" in manifest
    with pytest.raises(RecordingError, match="already has data"):
        ParticipantRecorder(tmp_path, PID, SESSION, CONDITION).create({})


def test_every_event_line_carries_time_participant_session_event(recorder: ParticipantRecorder) -> None:
    recorder.event("block_started", task=1)
    events = read_events(recorder.folder)
    assert [e["event"] for e in events] == ["session_started", "block_started"]
    for e in events:
        assert all(k in e for k in EVENT_KEYS) and e["participant"] == PID and e["session"] == SESSION
        assert e["time"].endswith("+00:00")
    with pytest.raises(RecordingError, match="reserved"):
        recorder.event("x", participant="P99")


@pytest.mark.parametrize("change", [{"drop": "dominance"}, {"add": "bogus"}])
def test_episode_row_with_missing_or_extra_key_is_refused(
    recorder: ParticipantRecorder, change: dict
) -> None:
    recorder.add_step(make_step(1, "human", 1, 0))
    row = make_row(1, "human", 1, 1)
    if "drop" in change:
        del row[change["drop"]]
    else:
        row[change["add"]] = 1
    with pytest.raises(RecordingError, match=next(iter(change.values()))):
        recorder.end_episode(row)
    assert not (recorder.folder / "episodes.csv").exists()


def test_episode_row_with_wrong_stamp_or_count_is_refused(recorder: ParticipantRecorder) -> None:
    recorder.add_step(make_step(1, "human", 1, 0))
    with pytest.raises(RecordingError, match="condition"):
        recorder.end_episode({**make_row(1, "human", 1, 1), "condition": "vibrotactile_visual"})
    with pytest.raises(RecordingError, match="steps"):
        recorder.end_episode(make_row(1, "human", 1, 5))
    with pytest.raises(RecordingError, match="success"):
        recorder.end_episode({**make_row(1, "human", 1, 1), "success": "yes"})


def test_completed_episode_cannot_be_recorded_again(recorder: ParticipantRecorder) -> None:
    run_episode(recorder, 1, "human", 1)
    with pytest.raises(RecordingError, match="already completed"):
        recorder.add_step(make_step(1, "human", 1, 0))


def test_steps_out_of_order_or_from_another_participant_are_refused(recorder: ParticipantRecorder) -> None:
    recorder.add_step(make_step(1, "human", 1, 0))
    with pytest.raises(RecordingError, match="out of order"):
        recorder.add_step(make_step(1, "human", 1, 2))
    other = make_step(1, "human", 1, 1)
    other.participant = "P04"
    with pytest.raises(RecordingError, match="P04"):
        recorder.add_step(other)


def test_resume_finds_completed_episodes_and_renames_orphan_parquet(
    recorder: ParticipantRecorder, tmp_path: Path
) -> None:
    run_episode(recorder, 1, "human", 1)
    run_episode(recorder, 1, "human", 2)
    run_episode(recorder, 1, "test", 1)
    # crash after the Parquet of episode 3 was written but before its episodes.csv row
    orphan = recorder.folder / "steps" / "task1_human_ep003.parquet"
    orphan.write_bytes((recorder.folder / "steps" / "task1_human_ep002.parquet").read_bytes())
    rec = ParticipantRecorder(tmp_path, PID, SESSION, CONDITION)
    report = rec.create({}, resume=True)
    assert report.resumed
    assert rec.completed_episodes(1, "human") == [1, 2]
    assert rec.completed_episodes(1, "test") == [1]
    assert not orphan.exists()
    (renamed,) = (recorder.folder / "steps").glob("task1_human_ep003.parquet.orphan-*")
    assert report.orphans == ((orphan, renamed),)
    assert any(e["event"] == "orphan_renamed" for e in read_events(rec.folder))
    run_episode(rec, 1, "human", 3)  # the episode is redone without touching the orphan
    assert read_episodes(rec.folder)["episode"].tolist() == [1, 2, 1, 3]
    assert renamed.exists()


def write_zip(path: Path, payload: bytes = b"policy") -> None:
    """A small but whole zip, standing in for an SB3 model archive."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("data", "{}")
        zf.writestr("policy.pth", payload * 200)


def test_checkpoint_counts_only_for_completed_episodes(recorder: ParticipantRecorder, tmp_path: Path) -> None:
    for ep in (1, 2):
        recorder.save_model(1, ep, write_zip)
        recorder.save_state(1, ep, {"rng": ep})
        run_episode(recorder, 1, "human", ep)
    recorder.save_model(1, 3, write_zip)  # crash before episode 3's row
    cp = recorder.last_checkpoint(1)
    assert cp is not None and cp.episode == 2 and cp.model_path.name == "task1_ep002.zip"
    assert cp.state_path is not None and cp.state_path.name == "task1_ep002.state.npz"
    with pytest.raises(RecordingError, match=r"task1_ep002\.zip"):
        recorder.save_model(1, 2, lambda p: p.write_bytes(b"again"))
    rec = reopen(tmp_path)
    assert rec.last_checkpoint(1).episode == 2
    assert list((rec.folder / "models").glob("task1_ep003.zip.orphan-*"))
    assert rec.last_checkpoint(2) is None


def test_failed_model_writer_leaves_no_file(recorder: ParticipantRecorder) -> None:
    def broken(path: Path) -> None:
        path.write_bytes(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        recorder.save_model(1, 1, broken)
    assert list((recorder.folder / "models").iterdir()) == []


def test_answers_are_recorded_at_once_and_never_twice(recorder: ParticipantRecorder, tmp_path: Path) -> None:
    recorder.answer("pre", "prior_joystick_use", 4)
    recorder.answer("pre", "gender", None)
    recorder.answer("post_task2", "comments_improvements", "more\nbreaks")
    frame = read_questionnaires(recorder.folder)
    assert list(frame.columns) == QUESTIONNAIRE_COLUMNS
    assert frame["value"].tolist()[0] == "4" and pd.isna(frame["value"].tolist()[1])
    assert frame["value"].tolist()[2] == "more breaks"
    with pytest.raises(RecordingError, match="already answered"):
        recorder.answer("pre", "prior_joystick_use", 5)
    assert reopen(tmp_path).answered("pre") == {"prior_joystick_use", "gender"}


def test_resume_moves_a_partial_last_line_aside(recorder: ParticipantRecorder, tmp_path: Path) -> None:
    run_episode(recorder, 1, "human", 1)
    with open(recorder.folder / "episodes.csv", "a") as fh:
        fh.write("P03,1,visual,1,hum")  # crash mid-row
    with open(recorder.folder / "events.jsonl", "a") as fh:
        fh.write('{"time": "2025')
    rec = reopen(tmp_path)
    assert rec.completed_episodes(1, "human") == [1]
    assert len(list(rec.folder.glob("episodes.csv.truncated-*"))) == 1
    run_episode(rec, 1, "human", 2)
    assert read_episodes(rec.folder)["episode"].tolist() == [1, 2]
    assert read_events(rec.folder)[-1]["event"] == "session_resumed"


def test_resume_refuses_another_condition(recorder: ParticipantRecorder, tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="condition"):
        ParticipantRecorder(tmp_path, PID, SESSION, "vibrotactile_visual").create({}, resume=True)


def test_finish_rewrites_manifest_keeping_its_start(recorder: ParticipantRecorder) -> None:
    started = read_manifest(recorder.folder)["started_at"]
    recorder.finish("completed")
    manifest = json.loads((recorder.folder / "manifest.json").read_text())
    assert manifest["started_at"] == started and manifest["status"] == "completed" and "ended_at" in manifest
    assert read_events(recorder.folder)[-1]["event"] == "session_ended"


def test_unsafe_participant_name_is_refused(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="folder name"):
        ParticipantRecorder(tmp_path, "../P01", 1, CONDITION)
    assert participant_folder(tmp_path, PID) == tmp_path / PID


@pytest.mark.parametrize("torn", ["model", "state"])
def test_a_torn_last_checkpoint_falls_back_to_the_one_before_and_logs_it(
    recorder: ParticipantRecorder, tmp_path: Path, torn: str
) -> None:
    for ep in (1, 2, 3):
        recorder.save_model(1, ep, write_zip)
        recorder.save_state(1, ep, {"rng": ep})
        run_episode(recorder, 1, "human", ep)
    models = recorder.folder / "models"
    victim = models / ("task1_ep003.zip" if torn == "model" else "task1_ep003.state.npz")
    data = victim.read_bytes()
    victim.write_bytes(data[: len(data) // 2])  # a torn write (e.g. power loss on a bad disk)
    rec = reopen(tmp_path)
    cp = rec.last_checkpoint(1)
    assert cp is not None and cp.episode == 2
    assert rec.last_checkpoint(1).episode == 2
    fallbacks = [e for e in read_events(rec.folder) if e["event"] == "checkpoint_fallback"]
    assert len(fallbacks) == 1 and fallbacks[0]["episode"] == 3 and victim.name in fallbacks[0]["reason"]
    assert victim.exists()  # the torn file is kept, never deleted


def test_a_real_checkpoint_cut_anywhere_is_recognised_as_torn(tmp_path: Path) -> None:
    """An SB3 zip holds uncompressed inner zips: a cut can leave a file that opens as the inner zip."""
    from coadapt_study.ppo.training import EpisodeTrainer
    from coadapt_study.recording.repair import torn_reason

    model = tmp_path / "m.zip"
    EpisodeTrainer(shipped_protocol(), 1, seed=0).save(model)
    assert torn_reason(model, None) is None
    data = model.read_bytes()
    cut = tmp_path / "cut.zip"
    for size in (1, 1000, len(data) // 10, len(data) // 4, len(data) // 2, 2 * len(data) // 3, len(data) - 1):
        cut.write_bytes(data[:size])
        assert torn_reason(cut, None) is not None, size


def test_a_start_killed_before_its_manifest_is_cleared_and_anything_else_is_kept(tmp_path: Path) -> None:
    from coadapt_study.recording.repair import interrupted_create

    folder = tmp_path / PID
    (folder / "steps").mkdir(parents=True)
    (folder / "models").mkdir()
    (folder / ".tmp-abc-manifest.json").write_text("{")  # the atomic manifest write, cut by the kill
    assert interrupted_create(folder)
    rec = ParticipantRecorder(tmp_path, PID, SESSION, CONDITION)
    rec.create({})
    assert sorted(p.name for p in folder.iterdir()) == ["events.jsonl", "manifest.json", "models", "steps"]
    other = tmp_path / "P02"
    (other / "steps").mkdir(parents=True)
    (other / "notes.txt").write_text("data")
    assert not interrupted_create(other)
    with pytest.raises(RecordingError, match=r"not empty but has no manifest\.json"):
        ParticipantRecorder(tmp_path, "P02", SESSION, CONDITION).create({})
    assert (other / "notes.txt").read_text() == "data"
