"""The data dictionary: every recorded column has a description and the unit its name and type imply,
and the derived views (STEP_FIELD_DOCS, Parquet metadata, data packages) come from the same metadata."""

from __future__ import annotations

import io
from dataclasses import dataclass, fields

import pyarrow.parquet as pq
import pytest

from coadapt_study.recording.columns import Column, column, record_columns
from coadapt_study.recording.dictionary import (
    EPISODE_FIELD_DOCS,
    RECORDED_FILES,
    REGISTRY_FIELD_DOCS,
    STEP_FIELD_DOCS,
    STEP_FILE_COLUMNS,
    VECTOR_DOCS,
    step_field_doc,
    undocumented,
)
from coadapt_study.recording.recorder import steps_parquet_bytes
from coadapt_study.recording.records import (
    ARM_CURVE_COLUMNS,
    EPISODE_COLUMNS,
    PHASE_MEANINGS,
    QUESTIONNAIRE_COLUMNS,
    REGISTRY_COLUMNS,
    REGISTRY_STATUSES,
    RUN_CURVE_COLUMNS,
    RUN_SUMMARY_KEYS,
    STEP_COLUMNS,
    VECTOR_FIELDS,
    EpisodeRecord,
    Phase,
    StepRecord,
)
from coadapt_study.study.participants import STATUSES


@pytest.mark.parametrize("recorded", RECORDED_FILES, ids=lambda f: f.path)
def test_every_recorded_column_has_a_description_and_its_unit(recorded):
    assert recorded.description
    assert undocumented(recorded.columns) == []


def test_every_field_of_the_records_is_declared_with_column():
    for record in (StepRecord, EpisodeRecord):
        for f in fields(record):
            assert {"unit", "description"} <= set(f.metadata), f"{record.__name__}.{f.name}"


def test_the_check_catches_a_missing_description_or_unit():
    @dataclass
    class Sloppy:
        force_n: float = column("", "a force without its unit")
        t_s: float = column("N", "a time in newtons")
        note: str = column("1", "text with a unit")
        bare: float = 0.0

    problems = undocumented(record_columns(Sloppy))
    assert any(p.startswith("force_n: a number without a unit") for p in problems)
    assert any(p.startswith("t_s: unit 'N', its name says 's'") for p in problems)
    assert any(p.startswith("note: a string with unit") for p in problems)
    assert "bare: no description" in problems
    assert undocumented((Column("stiffness_z", "number", "N/m", "x"),)) == [
        "stiffness_z: unit 'N/m', its name says '1/s^2'"
    ]


def test_the_dictionary_covers_every_column_the_files_have():
    by_name = {f.path.rsplit("/", 1)[-1]: [c.name for c in f.columns] for f in RECORDED_FILES}
    assert by_name["episodes.csv"] == EPISODE_COLUMNS
    assert by_name["questionnaires.csv"] == QUESTIONNAIRE_COLUMNS
    assert by_name["participants.csv"] == REGISTRY_COLUMNS
    assert by_name["summary.json"] == list(RUN_SUMMARY_KEYS)
    curves = [[c.name for c in f.columns] for f in RECORDED_FILES if f.path.endswith("learning_curve.csv")]
    assert curves == [RUN_CURVE_COLUMNS, ARM_CURVE_COLUMNS]
    steps = [c.name for c in STEP_FILE_COLUMNS]
    assert steps == [*STEP_COLUMNS, *(f"{v}_<i>" for v in VECTOR_FIELDS)]


def test_the_step_docs_are_derived_from_the_field_metadata():
    meta = {f.name: f.metadata for f in fields(StepRecord)}
    for name, doc in STEP_FIELD_DOCS.items():
        assert (doc.unit, doc.description) == (meta[name]["unit"], meta[name]["description"])
    assert VECTOR_DOCS["qd"] == (meta["qd"]["unit"], meta["qd"]["description"])
    assert step_field_doc("q_2").description == "position of joint 3 (panda_joint3) at the end of the tick"
    assert step_field_doc("obs_4").description.startswith("element 4 of the agent's")
    assert (
        EPISODE_FIELD_DOCS["return"].description
        == dict((f.name, f.metadata["description"]) for f in fields(EpisodeRecord))["episode_return"]
    )


def test_the_parquet_field_metadata_is_the_dictionary():
    row = dict.fromkeys(STEP_COLUMNS, 0.5)
    row.update(participant="P01", session=1, task=1, phase="human", episode=1, step=0, contact=False)
    data = steps_parquet_bytes([StepRecord(**row, obs=(0.1, 0.2), q=(0.0,) * 7)])
    schema = pq.read_schema(io.BytesIO(data))
    for name in schema.names:
        doc = step_field_doc(name)
        assert schema.field(name).metadata == {
            b"unit": doc.unit.encode(),
            b"description": doc.description.encode(),
        }


def test_the_phase_column_names_every_phase_and_the_registry_every_status():
    assert set(PHASE_MEANINGS) == set(Phase)
    for phase in Phase:
        assert f"{phase.value} (" in STEP_FIELD_DOCS["phase"].description
        assert f"{phase.value} (" in EPISODE_FIELD_DOCS["phase"].description
    assert "probe (" in STEP_FIELD_DOCS["phase"].description
    assert tuple(REGISTRY_STATUSES) == STATUSES
    for status in STATUSES:
        assert f"{status} (" in REGISTRY_FIELD_DOCS["status"].description
