"""The data dictionary: every file a study writes, with its documented columns.

Built from the column contract (:mod:`coadapt_study.recording.records`) and nothing else, so it cannot
drift from what the recorder writes: each file's columns with their types, units and descriptions
(:data:`STEP_FIELD_DOCS`, :data:`EPISODE_FIELD_DOCS`, ..., :func:`step_field_doc`) and the files'
descriptions (:data:`FILE_DESCRIPTIONS`); the documentation's data reference page is generated from
:data:`RECORDED_FILES`, and :func:`undocumented` is what the tests hold every column to.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from coadapt_study.recording.columns import Column, FieldDoc, record_columns
from coadapt_study.recording.records import (
    ARM_CURVE_FIELDS,
    ARM_CURVE_FILE,
    ARM_OUTCOME_FILE,
    ARM_RUNS_DIR,
    DATAPACKAGE_FILE,
    EPISODES_FILE,
    EVENT_KEYS,
    EVENTS_FILE,
    MANIFEST_FILE,
    MANIFEST_REQUIRED_KEYS,
    MODELS_DIR,
    QUESTIONNAIRE_FIELDS,
    QUESTIONNAIRES_FILE,
    REGISTRY_FIELDS,
    REGISTRY_FILE,
    RUN_CURVE_FIELDS,
    RUN_CURVE_FILE,
    RUN_MODEL_FILE,
    RUN_SUMMARY_FIELDS,
    RUN_SUMMARY_FILE,
    RUN_TRACE_FILE,
    STEPS_DIR,
    VECTOR_FIELDS,
    EpisodeRecord,
    StepRecord,
    vector_field_of,
)
from coadapt_study.recording.update_records import UPDATE_DIAGNOSTICS_FILE, UpdateDiagnostics

#: Every scalar steps column (the vector columns are described by VECTOR_DOCS).
STEP_FIELD_DOCS: dict[str, FieldDoc] = {
    c.name: c.doc for c in record_columns(StepRecord) if c.name not in VECTOR_FIELDS
}

#: The learning vectors: (unit, description) of each element ``<name>_<i>``.
VECTOR_DOCS: dict[str, tuple[str, str]] = {
    c.name: (c.unit, c.description) for c in record_columns(StepRecord) if c.name in VECTOR_FIELDS
}

#: Every episodes.csv column.
EPISODE_FIELD_DOCS: dict[str, FieldDoc] = {c.name: c.doc for c in record_columns(EpisodeRecord)}

#: Every questionnaires.csv column.
QUESTIONNAIRE_FIELD_DOCS: dict[str, FieldDoc] = {c.name: c.doc for c in QUESTIONNAIRE_FIELDS}

#: Every participants.csv (registry) column.
REGISTRY_FIELD_DOCS: dict[str, FieldDoc] = {c.name: c.doc for c in REGISTRY_FIELDS}


def step_field_doc(column: str) -> FieldDoc:
    """The FieldDoc of any steps column, scalar or numbered learning column (KeyError if unknown)."""
    if column in STEP_FIELD_DOCS:
        return STEP_FIELD_DOCS[column]
    vec = vector_field_of(column)
    if vec is None:
        raise KeyError(column)
    unit, text = VECTOR_DOCS[vec[0]]
    return FieldDoc("number", unit, text.format(i=vec[1], j=vec[1] + 1))


#: Descriptions of the files of a participant folder (for the data package).
FILE_DESCRIPTIONS: dict[str, str] = {
    MANIFEST_FILE: "session metadata: protocol, seeds, software versions, condition, start/end",
    EPISODES_FILE: "one row per finished episode",
    QUESTIONNAIRES_FILE: "questionnaire answers, long format: one row per answered item",
    EVENTS_FILE: "the session's event log, one JSON object per line (time, participant, session, event)",
    STEPS_DIR: "one Parquet file per finished episode, one row per agent tick",
}


@dataclass(frozen=True, slots=True)
class RecordedFile:
    """One kind of file a study writes: where it lies (a pattern relative to the data or output folder),
    its format, what it holds, and its documented columns or keys (empty for an opaque file)."""

    path: str
    format: str
    description: str
    columns: tuple[Column, ...] = ()


#: The steps columns: the scalars, then each vector field as ``<name>_<i>`` (its description has {i}).
STEP_FILE_COLUMNS: tuple[Column, ...] = tuple(
    Column(f"{c.name}_<i>", c.type, c.unit, c.description) if c.name in VECTOR_FIELDS else c
    for c in record_columns(StepRecord)
)

_PARTICIPANT = "participants/<ID>/"
_RUN = "<run>/"
_ARM = f"{ARM_RUNS_DIR}/T<T>-<arm>-<unit>/"

#: The placeholders of the paths in :data:`RECORDED_FILES`.
PLACEHOLDERS: dict[str, str] = {
    "<ID>": "a participant id (e.g. P07)",
    "<T>": "a task number, 1-3",
    "<phase>": "an episode phase (see the phase column)",
    "<NNN>": "an episode number, three digits (001)",
    "<run>": "an autonomous run folder: runs/T<T>-s<S>/ (a PPO-only baseline of seed <S>) or "
    "participants/<ID>/retrain/task<T>/s<S>/ (a retrain)",
    "<arm>, <unit>": "an ablation arm and the participant or seed it ran for (coadapt simulate --arms)",
}

#: Every file a session, a baseline, a retrain or a simulated study's arm run writes.
RECORDED_FILES: tuple[RecordedFile, ...] = (
    RecordedFile(
        f"participants/{REGISTRY_FILE}",
        "csv",
        "the participant registry, one row per participant (rewritten whole on each change)",
        REGISTRY_FIELDS,
    ),
    RecordedFile(
        _PARTICIPANT + MANIFEST_FILE,
        "json",
        FILE_DESCRIPTIONS[MANIFEST_FILE]
        + "; always holds "
        + ", ".join(f"`{k}`" for k in MANIFEST_REQUIRED_KEYS),
    ),
    RecordedFile(
        _PARTICIPANT + EVENTS_FILE,
        "jsonl",
        FILE_DESCRIPTIONS[EVENTS_FILE] + "; every line holds " + ", ".join(f"`{k}`" for k in EVENT_KEYS),
    ),
    RecordedFile(
        _PARTICIPANT + EPISODES_FILE, "csv", FILE_DESCRIPTIONS[EPISODES_FILE], record_columns(EpisodeRecord)
    ),
    RecordedFile(
        _PARTICIPANT + QUESTIONNAIRES_FILE,
        "csv",
        FILE_DESCRIPTIONS[QUESTIONNAIRES_FILE],
        QUESTIONNAIRE_FIELDS,
    ),
    RecordedFile(
        _PARTICIPANT + f"{STEPS_DIR}/task<T>_<phase>_ep<NNN>.parquet",
        "parquet",
        FILE_DESCRIPTIONS[STEPS_DIR] + "; every field carries its unit and description as "
        "Parquet field metadata",
        STEP_FILE_COLUMNS,
    ),
    RecordedFile(
        _PARTICIPANT + f"{MODELS_DIR}/task<T>_ep<NNN>.zip",
        "zip",
        "the policy after human episode "
        "<NNN> (stable-baselines3, `PPO.load`); `.state.npz` beside it: the RNG and learner state "
        "(JSON and arrays); each file's `.sha256` record: its SHA-256 and size",
    ),
    RecordedFile(
        _PARTICIPANT + DATAPACKAGE_FILE,
        "json",
        "Frictionless Data Package describing the folder's "
        "files with the columns' types, units and descriptions",
    ),
    RecordedFile(
        f"{_RUN}{RUN_CURVE_FILE}", "csv", "one row per autonomous training episode", RUN_CURVE_FIELDS
    ),
    RecordedFile(f"{_RUN}{RUN_SUMMARY_FILE}", "json", "the run's outcome", RUN_SUMMARY_FIELDS),
    RecordedFile(
        f"{_RUN}{RUN_TRACE_FILE}",
        "parquet",
        "the final test episode's agent ticks (the steps columns)",
        STEP_FILE_COLUMNS,
    ),
    RecordedFile(f"{_RUN}{RUN_MODEL_FILE}", "zip", "the final policy (stable-baselines3, `PPO.load`)"),
    RecordedFile(
        f"{_ARM}{ARM_CURVE_FILE}",
        "csv",
        "an ablation arm's run (`coadapt simulate --arms`), appended as each episode ends",
        ARM_CURVE_FIELDS,
    ),
    RecordedFile(
        f"{_ARM}{ARM_OUTCOME_FILE}",
        "json",
        "the arm run's outcome, written last: a folder without it is an unfinished run",
    ),
    RecordedFile(
        f"{_ARM}{UPDATE_DIAGNOSTICS_FILE}",
        "csv",
        "one row per PPO update of an arm run, appended as each update ends: how the update moved the "
        "policy on the human-moved ticks of its rollout",
        record_columns(UpdateDiagnostics),
    ),
)

#: A column name ending in one of these carries that unit.
UNIT_SUFFIXES: dict[str, str] = {"_n": "N", "_s": "s", "_m": "m"}
_STIFFNESS = re.compile(r"^stiffness_[xyz]")


def undocumented(columns: tuple[Column, ...]) -> list[str]:
    """What is missing from ``columns``' documentation, one line per problem (empty when complete):
    a column without a description, a number without a unit ('1' if dimensionless), a unit on a
    non-number, or a unit that contradicts the name's suffix (``_n`` N, ``_s`` s, ``_m`` m,
    ``stiffness_*`` 1/s^2)."""
    problems = []
    for c in columns:
        if not c.description.strip():
            problems.append(f"{c.name}: no description")
        if c.type == "number" and not c.unit:
            problems.append(f"{c.name}: a number without a unit")
        if c.type != "number" and c.unit:
            problems.append(f"{c.name}: a {c.type} with unit {c.unit!r}")
        expected = next((u for s, u in UNIT_SUFFIXES.items() if c.name.endswith(s)), None)
        if _STIFFNESS.match(c.name):
            expected = "1/s^2"
        if expected is not None and c.type == "number" and c.unit != expected:
            problems.append(f"{c.name}: unit {c.unit!r}, its name says {expected!r}")
    return problems
