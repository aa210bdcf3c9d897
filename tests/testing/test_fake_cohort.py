"""The fake cohort's files have exactly the layout of a real synthetic session's files.

A short real session (``coadapt run --device synthetic`` on the shortened protocol) is the reference:
the fake participant folder must hold the same files, the steps files the same Arrow schema (column
names, types and unit metadata) per task, ``episodes.csv`` and ``questionnaires.csv`` the same
columns and dtypes and the same questionnaire items, the manifest the same keys, the data package the
same kinds of resources, and the run folders' test traces the steps files' schema.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.protocol.loader import default_protocol_path, load_protocol
from coadapt_study.recording.readers import read_episodes, read_questionnaires
from coadapt_study.recording.records import (
    DATAPACKAGE_FILE,
    EPISODES_FILE,
    MANIFEST_FILE,
    QUESTIONNAIRES_FILE,
    REGISTRY_FILE,
    RUN_TRACE_FILE,
    STEPS_DIR,
    parse_steps_filename,
    steps_filename,
)
from coadapt_study.testing.fake_cohort import generate_cohort
from coadapt_study.testing.protocols import write_short_protocol


@pytest.fixture(scope="module")
def real_and_fake(tmp_path_factory) -> tuple[Path, Path]:
    """(participants/ of one real synthetic session of tasks 1-2, root of a fake cohort of 2 tasks)."""
    tmp = tmp_path_factory.mktemp("layout")
    protocol = write_short_protocol(tmp / "protocols", episodes=(2, 2, 2))
    data = tmp / "participants"
    res = CliRunner().invoke(
        app,
        [
            "run",
            "--participant",
            "P01",
            "--device",
            "synthetic",
            "--data",
            str(data),
            "--protocol",
            str(protocol),
            "--seed",
            "3",
        ],
    )
    assert res.exit_code == 0, res.output
    fake = generate_cohort(
        tmp / "fake",
        participants=2,
        tasks=2,
        episodes=2,
        steps=50,
        seed=1,
        baseline_seeds=1,
        baseline_episodes=6,
        end_early=False,
    )
    return data, fake.data.parent


def _steps_schemas(folder: Path) -> dict[tuple[int, str], object]:
    """The Arrow schema of each (task, phase)'s steps files (all equal within one)."""
    schemas: dict[tuple[int, str], object] = {}
    for path in sorted((folder / STEPS_DIR).iterdir()):
        key = parse_steps_filename(path.name)
        assert key is not None, path
        schema = pq.read_schema(path)
        previous = schemas.setdefault(key[:2], schema)
        assert previous.equals(schema, check_metadata=True), path
    return schemas


def test_the_participant_folders_hold_the_same_files(real_and_fake):
    real, fake = real_and_fake
    names = {p.name for p in (real / "P01").iterdir()}
    assert {MANIFEST_FILE, EPISODES_FILE, QUESTIONNAIRES_FILE, DATAPACKAGE_FILE, STEPS_DIR} <= names
    for pid in ("P01", "P02"):
        fake_names = {p.name for p in (fake / "participants" / pid).iterdir()} - {"retrain"}
        assert fake_names == names
    assert (fake / "participants" / REGISTRY_FILE).is_file() and (real / REGISTRY_FILE).is_file()
    assert pd.read_csv(fake / "participants" / REGISTRY_FILE).columns.tolist() == (
        pd.read_csv(real / REGISTRY_FILE).columns.tolist()
    )


def test_every_episode_row_has_its_steps_file_and_no_other(real_and_fake):
    real, fake = real_and_fake
    for folder in (real / "P01", fake / "participants" / "P01"):
        rows = read_episodes(folder)
        expected = {
            steps_filename(int(t), str(p), int(e)) for t, p, e in rows[["task", "phase", "episode"]].values
        }
        assert {p.name for p in (folder / STEPS_DIR).iterdir()} == expected


def test_steps_files_have_the_same_schema_per_task_and_phase(real_and_fake):
    real, fake = real_and_fake
    expected = _steps_schemas(real / "P01")
    assert set(expected) == {(1, "human"), (1, "test"), (2, "human"), (2, "test")}
    for pid in ("P01", "P02"):
        found = _steps_schemas(fake / "participants" / pid)
        assert set(found) == set(expected)
        for key, schema in expected.items():
            assert found[key].equals(schema, check_metadata=True), (pid, key, found[key], schema)


def test_run_test_traces_have_the_steps_schema(real_and_fake):
    real, fake = real_and_fake
    expected = _steps_schemas(real / "P01")
    for task in (1, 2):
        trace = pq.read_schema(fake / "runs" / f"T{task}-s0" / RUN_TRACE_FILE)
        assert trace.equals(expected[(task, "test")], check_metadata=True)


def test_episodes_and_questionnaires_have_the_same_columns_dtypes_and_items(real_and_fake):
    real, fake = real_and_fake
    folder = fake / "participants" / "P01"
    for name in (EPISODES_FILE, QUESTIONNAIRES_FILE):
        header = (real / "P01" / name).read_text(encoding="utf-8").splitlines()[0]
        assert (folder / name).read_text(encoding="utf-8").splitlines()[0] == header
    assert read_episodes(folder).dtypes.to_dict() == read_episodes(real / "P01").dtypes.to_dict()
    items = {(q, i) for q, i in read_questionnaires(real / "P01")[["questionnaire", "item"]].values}
    protocol = load_protocol(default_protocol_path())
    shipped = {
        (q.id, item.id)
        for q in (protocol.study.pre_questionnaire, protocol.study.post_questionnaire)
        for item in q.items
    }
    assert items == shipped
    for pid in ("P01", "P02"):
        answers = read_questionnaires(fake / "participants" / pid)
        assert {(q, i) for q, i in answers[["questionnaire", "item"]].values} == shipped


def test_manifest_keys_and_data_package_resources_are_the_same(real_and_fake):
    real, fake = real_and_fake
    folder = fake / "participants" / "P01"
    manifest = json.loads((real / "P01" / MANIFEST_FILE).read_text(encoding="utf-8"))
    fake_manifest = json.loads((folder / MANIFEST_FILE).read_text(encoding="utf-8"))
    assert set(fake_manifest) == set(manifest)
    assert set(fake_manifest["protocol"]) == set(manifest["protocol"])

    def kinds(path: Path) -> dict[str, dict]:
        package = json.loads(path.read_text(encoding="utf-8"))
        out = {}
        for resource in package["resources"]:
            kind = resource["name"].split("-", 1)[0]
            out.setdefault(
                kind, {k: v for k, v in resource.items() if k not in ("name", "path", "bytes", "hash")}
            )
        return out

    real_kinds, fake_kinds = kinds(real / "P01" / DATAPACKAGE_FILE), kinds(folder / DATAPACKAGE_FILE)
    assert set(fake_kinds) == set(real_kinds)
    for kind, resource in real_kinds.items():
        assert fake_kinds[kind].get("schema") == resource.get("schema"), kind


def test_the_cohort_is_built_from_the_shipped_protocol(real_and_fake):
    _, fake = real_and_fake
    protocol = load_protocol(default_protocol_path())
    folder = fake / "participants" / "P01"
    steps = pd.read_parquet(folder / STEPS_DIR / steps_filename(1, "human", 1))
    assert (steps["f_ref_n"] == protocol.tasks.get(1).reference_force_n).all()
    manifest = json.loads((folder / MANIFEST_FILE).read_text(encoding="utf-8"))
    assert manifest["condition"] in {c.id for c in protocol.study.conditions}
    assert manifest["protocol"]["learning"] == protocol.model_dump(mode="json")["learning"]
    assert [b["max_episodes"] for b in manifest["protocol"]["study"]["blocks"]] == [2, 2]
