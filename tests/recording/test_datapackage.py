"""Self-describing participant folders: a Frictionless Data Package from the column contract, Parquet
field metadata with units, file modes that follow the umask."""

from __future__ import annotations

import io
import json
import os
import stat
from pathlib import Path

import frictionless
import numpy as np
import pyarrow.parquet as pq
import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import atomic_write_text, file_mode
from coadapt_study.recording.datapackage import VERSIONED_DISTRIBUTIONS, software_versions
from coadapt_study.recording.dictionary import STEP_FIELD_DOCS
from coadapt_study.recording.recorder import ParticipantRecorder, steps_parquet_bytes
from coadapt_study.recording.records import (
    DATAPACKAGE_FILE,
    EPISODE_COLUMNS,
    StepRecord,
    step_columns,
)
from coadapt_study.testing.records import filled_episode_row, filled_step

PID, SESSION, CONDITION = "P03", 1, "visual"


def make_row(task: int, phase: str, episode: int, steps: int) -> dict:
    return filled_episode_row(PID, SESSION, CONDITION, task, phase, episode, steps)


def _step(task: int, phase: str, episode: int, k: int) -> StepRecord:
    return filled_step(
        PID,
        SESSION,
        task,
        phase,
        episode,
        k,
        contact=True,
        obs=np.arange(5.0) + k,
        action_ai=np.array([1.3, -0.2]),
        action_exec=np.array([1.0, 0.1]),
        q=np.linspace(0, 1, 7),
        qd=np.zeros(7),
    )


def _session(root: Path) -> ParticipantRecorder:
    rec = ParticipantRecorder(root, PID, SESSION, CONDITION)
    rec.create({"protocol_sha256": "abc", "package_version": "0.1.0"})
    for episode in (1, 2):
        for k in range(3):
            rec.add_step(_step(1, "human", episode, k))
        rec.end_episode(make_row(1, "human", episode, 3))
    rec.answer("post", "calm", 4)
    rec.finish()
    return rec


def test_finished_folder_has_a_datapackage_that_frictionless_validates(tmp_path):
    rec = _session(tmp_path)
    path = rec.folder / DATAPACKAGE_FILE
    report = frictionless.validate(str(path))
    assert report.valid, report.flatten(["rowNumber", "fieldName", "type", "note"])
    package = json.loads(path.read_text(encoding="utf-8"))
    by_path = {r["path"]: r for r in package["resources"]}
    assert {"manifest.json", "events.jsonl", "episodes.csv", "questionnaires.csv"} <= set(by_path)
    assert {"steps/task1_human_ep001.parquet", "steps/task1_human_ep002.parquet"} <= set(by_path)
    episodes = {f["name"]: f for f in by_path["episodes.csv"]["schema"]["fields"]}
    assert list(episodes) == EPISODE_COLUMNS
    assert episodes["force_mae_n"]["unit"] == "N" and episodes["force_mae_n"]["type"] == "number"
    assert episodes["success"]["type"] == "boolean" and episodes["success"]["description"]
    steps = {f["name"]: f for f in by_path["steps/task1_human_ep001.parquet"]["schema"]["fields"]}
    assert list(steps) == step_columns({"obs": 5, "action_ai": 2, "action_exec": 2, "q": 7, "qd": 7})
    assert steps["q_0"]["unit"] == "rad" and steps["qd_6"]["unit"] == "rad/s"
    assert steps["stiffness_z"]["unit"] == "1/s^2"
    assert all(f["description"] for f in steps.values())


def test_datapackage_catches_data_that_breaks_its_schema(tmp_path):
    rec = _session(tmp_path)
    with open(rec.folder / "episodes.csv", "a", encoding="utf-8") as fh:  # a corrupted row
        fh.write(",".join(["P03", "one", *["x"] * (len(EPISODE_COLUMNS) - 2)]) + "\n")
    assert not frictionless.validate(str(rec.folder / DATAPACKAGE_FILE)).valid


def test_parquet_fields_carry_units_and_descriptions():
    data = steps_parquet_bytes([_step(1, "test", 1, k) for k in range(2)])
    schema = pq.read_schema(io.BytesIO(data))
    assert schema.field("f_meas_n").metadata[b"unit"] == b"N"
    assert schema.field("t_s").metadata[b"description"].decode() == STEP_FIELD_DOCS["t_s"].description
    assert schema.field("obs_4").metadata[b"unit"] == b"1"
    assert schema.field("action_ai_0").type.bit_width == 64


def test_vectors_of_different_length_are_refused():
    a, b = _step(1, "test", 1, 0), _step(1, "test", 1, 1)
    b.obs = np.arange(4.0)
    with pytest.raises(RecordingError, match="obs"):
        steps_parquet_bytes([a, b])


def test_recorded_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        rec = _session(tmp_path)
        files = [p for p in rec.folder.rglob("*") if p.is_file()]
        assert len(files) >= 6
        for p in files:
            assert stat.S_IMODE(p.stat().st_mode) == 0o644, p
        os.umask(0o077)
        assert file_mode() == 0o600
        atomic_write_text(tmp_path / "private.txt", "x")
        assert stat.S_IMODE((tmp_path / "private.txt").stat().st_mode) == 0o600
    finally:
        os.umask(old)


def test_software_versions_name_every_library_of_the_manifest():
    versions = software_versions()
    assert list(versions) == ["python", *VERSIONED_DISTRIBUTIONS]
    assert {"mujoco", "pin", "torch", "stable-baselines3", "gymnasium", "pygame-ce", "numpy"} <= set(versions)
    assert all(isinstance(v, str) and v[0].isdigit() for v in versions.values())
