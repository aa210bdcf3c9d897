"""Discover and read recorded study data, checking every file against the column contract.

This module reads (registry, manifests, episode rows, questionnaires, the step-file index, the baseline
and retraining runs) into :class:`~.study_data.StudyData`; the checks across what was read are
:mod:`.data_checks`.

Nothing in this module raises because one participant's or one run's data is incomplete: each problem
(a missing ``episodes.csv``, a step file an episode row refers to but that is not on disk, a task block
without a test episode, a column the contract requires but the file lacks, ...) becomes a
:class:`DataIssue` in :attr:`StudyData.issues`, and whatever *is* there is kept. Only a data root that
does not exist or a baseline folder that was asked for but is missing raises
:class:`~coadapt_study.errors.AnalysisError`.

The contract is :mod:`coadapt_study.recording.records`; this module never imports the simulator.
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from coadapt_study.analysis.data_checks import (
    STEP_STAMPS,
    check_blocks_done,
    check_episode_columns,
    check_finite_values,
    check_pre_answers,
    check_questionnaire_values,
    check_step_stamps,
    check_success_flags,
    check_task_blocks,
    note_events,
    note_set_aside_files,
    report_unparsed_numbers,
)
from coadapt_study.analysis.files import (
    DataIssue,
    as_float,
    as_int,
    committed_lines,
    dig,
    one_line,
)
from coadapt_study.analysis.runs import load_baseline, load_retrain
from coadapt_study.analysis.study_data import (
    REGISTRY_LABEL,
    ConditionInfo,
    ItemSpec,
    ParticipantData,
    StudyData,
    TaskBlockInfo,
    empty_episodes,
    is_post_questionnaire,
    type_episodes,
)
from coadapt_study.errors import AnalysisError, RecordingError
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.recording.atomic import read_regular_bytes
from coadapt_study.recording.readers import last_answers
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EPISODES_FILE,
    MANIFEST_FILE,
    MANIFEST_REQUIRED_KEYS,
    QUESTIONNAIRE_COLUMNS,
    QUESTIONNAIRES_FILE,
    REGISTRY_COLUMNS,
    REGISTRY_FILE,
    STEP_COLUMNS,
    STEPS_DIR,
    parse_steps_filename,
    steps_filename,
)


def load_study(data: Path, baseline: Path | None = None, *, check_step_schemas: bool = True) -> StudyData:
    """Load a participants data root and (optionally) a PPO-only baseline root.

    ``check_step_schemas`` reads every step file's parquet footer (not its rows) to check its columns.
    """
    data = Path(data)
    for folder, what, expected in (
        (data, "data", "participants/ with one folder each"),
        (baseline, "baseline", "runs/ with one folder per run"),
    ):
        if folder is not None and not Path(folder).is_dir():
            found = "is a file, not a folder" if Path(folder).exists() else "folder not found"
            raise AnalysisError(f"{folder}: {what} {found} (expected {expected})")
    issues: list[DataIssue] = []
    registry = _load_registry(data, issues)

    folders = sorted(p for p in data.iterdir() if p.is_dir() and not p.name.startswith((".", "_")))
    participants: list[ParticipantData] = []
    for folder in folders:
        loaded = _load_participant(folder, registry, issues, check_step_schemas)
        if loaded is not None:
            participants.append(loaded)
    blocks = _protocol_blocks(participants)
    check_blocks_done(participants, blocks, registry, issues)

    found_ids = {p.id for p in participants}
    if registry is not None:
        for pid, row in registry.items():
            if pid not in found_ids:
                status = row.get("status", "")
                issues.append(
                    DataIssue(
                        pid, None, f"listed in {REGISTRY_FILE} (status {status!r}) but has no data folder"
                    )
                )
        for pid in sorted(found_ids - set(registry)):
            issues.append(DataIssue(pid, None, f"data folder present but not listed in {REGISTRY_FILE}"))
    if not participants:
        issues.append(DataIssue(REGISTRY_LABEL, None, f"no participant folders found in {data}"))

    conditions = _collect_conditions(participants)
    items = _collect_items(participants, issues)
    check_questionnaire_values(participants, items, issues)
    for p in participants:
        check_pre_answers(p, issues)
    runs = load_baseline(Path(baseline), issues) if baseline is not None else []
    return StudyData(
        root=data,
        baseline_root=Path(baseline) if baseline is not None else None,
        participants=participants,
        baseline=runs,
        issues=issues,
        conditions=conditions,
        items=items,
        protocol_tasks=sorted(blocks),
        thresholds={p.id: p.threshold for p in participants},
        blocks=blocks,
    )


# --- participants -------------------------------------------------------------------------------------


def _load_registry(root: Path, issues: list[DataIssue]) -> dict[str, dict[str, Any]] | None:
    path = root / REGISTRY_FILE
    if not path.exists():
        issues.append(DataIssue(REGISTRY_LABEL, None, f"{REGISTRY_FILE} missing in {root}"))
        return None
    try:
        frame = pd.read_csv(io.BytesIO(read_regular_bytes(path)), dtype=str, keep_default_na=False)
    except (OSError, ValueError, RecordingError) as exc:
        issues.append(DataIssue(REGISTRY_LABEL, None, f"{REGISTRY_FILE} unreadable: {one_line(exc)}"))
        return None
    missing = [c for c in REGISTRY_COLUMNS if c not in frame.columns]
    if missing:
        issues.append(DataIssue(REGISTRY_LABEL, None, f"{REGISTRY_FILE} lacks columns {', '.join(missing)}"))
    if "participant" not in frame.columns:
        return None
    return {str(r["participant"]): dict(r) for r in frame.to_dict("records")}


def _load_participant(
    folder: Path,
    registry: dict[str, dict[str, Any]] | None,
    issues: list[DataIssue],
    check_step_schemas: bool,
) -> ParticipantData | None:
    pid = folder.name
    has_any = any(
        (folder / name).exists() for name in (MANIFEST_FILE, EPISODES_FILE, QUESTIONNAIRES_FILE, STEPS_DIR)
    )
    if not has_any:
        issues.append(
            DataIssue(
                pid, None, f"folder has none of {MANIFEST_FILE}, {EPISODES_FILE}, {STEPS_DIR}/; skipped"
            )
        )
        return None

    manifest = _load_manifest(folder, pid, issues)
    episodes = _load_episodes(folder, pid, issues)
    condition = _resolve_condition(pid, manifest, registry, episodes, issues)
    threshold = _manifest_evaluation(manifest, pid, issues, "success_threshold", lambda v: v > 0)
    sustain_tests = int(
        _manifest_evaluation(manifest, pid, issues, "sustain_tests", lambda v: v >= 0 and v.is_integer())
    )
    step_files = _index_steps(folder, pid, episodes, issues, check_step_schemas)
    check_task_blocks(pid, episodes, issues)
    check_success_flags(pid, episodes, threshold, issues)
    post_id = dig(manifest, "protocol", "study", "post_questionnaire", "id")
    post_id = str(post_id) if post_id else None
    questionnaires = _load_questionnaires(folder, pid, issues, post_id)
    retrain = load_retrain(folder, pid, issues)
    note_set_aside_files(folder, pid, issues)
    note_events(folder, pid, issues)
    return ParticipantData(
        id=pid,
        path=folder,
        condition=condition,
        manifest=manifest,
        threshold=threshold,
        sustain_tests=sustain_tests,
        episodes=episodes,
        questionnaires=questionnaires,
        step_files=step_files,
        retrain=retrain,
        post_questionnaire=post_id,
    )


def _load_manifest(folder: Path, pid: str, issues: list[DataIssue]) -> dict[str, Any]:
    path = folder / MANIFEST_FILE
    if not path.exists():
        issues.append(DataIssue(pid, None, f"{MANIFEST_FILE} missing"))
        return {}
    try:
        manifest = json.loads(read_regular_bytes(path).decode("utf-8"))
    except (OSError, ValueError, RecordingError) as exc:
        issues.append(DataIssue(pid, None, f"{MANIFEST_FILE} unreadable: {one_line(exc)}"))
        return {}
    if not isinstance(manifest, dict):
        issues.append(DataIssue(pid, None, f"{MANIFEST_FILE} is not a JSON object"))
        return {}
    missing = [k for k in MANIFEST_REQUIRED_KEYS if k not in manifest]
    if missing:
        issues.append(DataIssue(pid, None, f"{MANIFEST_FILE} lacks keys {', '.join(missing)}"))
    if manifest.get("participant") not in (None, pid):
        issues.append(
            DataIssue(
                pid, None, f"{MANIFEST_FILE} names participant {manifest['participant']!r}, folder is {pid!r}"
            )
        )
    return manifest


def _load_episodes(folder: Path, pid: str, issues: list[DataIssue]) -> pd.DataFrame:
    path = folder / EPISODES_FILE
    if not path.exists():
        issues.append(DataIssue(pid, None, f"{EPISODES_FILE} missing: no episode data for this participant"))
        return empty_episodes()
    try:
        frame = pd.read_csv(
            committed_lines(path, pid, issues), dtype={"participant": str, "condition": str, "phase": str}
        )
    except pd.errors.EmptyDataError:
        issues.append(DataIssue(pid, None, f"{EPISODES_FILE} is empty"))
        return empty_episodes()
    except (OSError, ValueError, RecordingError) as exc:
        issues.append(DataIssue(pid, None, f"{EPISODES_FILE} unreadable: {one_line(exc)}"))
        return empty_episodes()
    missing = [c for c in EPISODE_COLUMNS if c not in frame.columns]
    if missing:
        issues.append(
            DataIssue(pid, None, f"{EPISODES_FILE} lacks columns {', '.join(missing)} (left empty)")
        )
        for c in missing:
            frame[c] = np.nan
    check_episode_columns(pid, list(frame.columns), issues)
    raw = frame[EPISODE_COLUMNS].copy()
    frame = type_episodes(raw)
    report_unparsed_numbers(raw, frame, pid, issues)
    check_finite_values(pid, raw, issues)
    if frame.empty:
        issues.append(DataIssue(pid, None, f"{EPISODES_FILE} has no episode rows"))
        return frame

    bad = frame["task"].isna() | frame["episode"].isna() | frame["phase"].isna()
    if bad.any():
        issues.append(
            DataIssue(
                pid, None, f"{EPISODES_FILE}: {int(bad.sum())} row(s) without task/phase/episode ignored"
            )
        )
        frame = frame.loc[~bad]
    other = frame["participant"].notna() & (frame["participant"] != pid)
    if other.any():
        names = ", ".join(sorted(set(frame.loc[other, "participant"])))
        issues.append(
            DataIssue(
                pid, None, f"{EPISODES_FILE}: {int(other.sum())} row(s) stamped with participant {names}"
            )
        )
    dup = frame.duplicated(["task", "phase", "episode"], keep="last")
    if dup.any():
        for task, phase, ep in frame.loc[dup, ["task", "phase", "episode"]].itertuples(index=False):
            issues.append(
                DataIssue(pid, int(task), f"{phase} episode {int(ep)} recorded more than once; last row used")
            )
        frame = frame.loc[~dup]
    frame = frame.astype({"task": "int64", "episode": "int64"})
    return frame.sort_values(["task", "phase", "episode"], kind="stable").reset_index(drop=True)


def _resolve_condition(
    pid: str,
    manifest: dict[str, Any],
    registry: dict[str, dict[str, Any]] | None,
    episodes: pd.DataFrame,
    issues: list[DataIssue],
) -> str | None:
    from_manifest = manifest.get("condition") or None
    from_registry = (registry or {}).get(pid, {}).get("condition") or None
    from_episodes = sorted({str(c) for c in episodes["condition"].dropna().unique()})
    condition = from_manifest or from_registry or (from_episodes[0] if from_episodes else None)
    if condition is None:
        issues.append(
            DataIssue(pid, None, "feedback condition unknown (not in manifest, registry or episodes)")
        )
        return None
    if from_registry and from_registry != condition:
        issues.append(
            DataIssue(pid, None, f"registry condition {from_registry!r} differs from manifest {condition!r}")
        )
    stray = [c for c in from_episodes if c != condition]
    if stray:
        issues.append(
            DataIssue(pid, None, f"{EPISODES_FILE} condition {', '.join(stray)} differs from {condition!r}")
        )
    return str(condition)


def _manifest_evaluation(
    manifest: dict[str, Any], pid: str, issues: list[DataIssue], field: str, valid: Callable[[float], bool]
) -> float:
    """``protocol.learning.evaluation.<field>`` of the manifest, else the shipped protocol's (an issue):
    test records do not depend on ``sustain_tests``, so the endpoints of a session without it are kept."""
    value = as_float(dig(manifest, "protocol", "learning", "evaluation", field))
    if np.isfinite(value) and valid(value):
        return value
    fallback = getattr(shipped_protocol().learning.evaluation, field)
    if manifest:
        issues.append(
            DataIssue(
                pid,
                None,
                f"manifest has no protocol.learning.evaluation.{field}; "
                f"the shipped protocol's {fallback} used",
            )
        )
    return fallback


def _index_steps(
    folder: Path, pid: str, episodes: pd.DataFrame, issues: list[DataIssue], check_schemas: bool
) -> dict[tuple[int, str, int], Path]:
    steps_dir = folder / STEPS_DIR
    on_disk: dict[tuple[int, str, int], Path] = {}
    if steps_dir.is_dir():
        for entry in steps_dir.iterdir():
            key = parse_steps_filename(entry.name)
            if key is not None and not entry.is_file():  # a FIFO or device would block the reader
                issues.append(
                    DataIssue(pid, key[0], f"{STEPS_DIR}/{entry.name}: not a regular file; skipped")
                )
            elif key is not None:
                on_disk[key] = entry
    referenced = set()
    for task, phase, ep in episodes[["task", "phase", "episode"]].itertuples(index=False):
        key = (int(task), str(phase), int(ep))
        referenced.add(key)
        if key not in on_disk:
            issues.append(
                DataIssue(
                    pid,
                    key[0],
                    f"{STEPS_DIR}/{steps_filename(*key)} missing ({phase} episode {ep} has a row)",
                )
            )
    for key in sorted(set(on_disk) - referenced):
        issues.append(
            DataIssue(
                pid,
                key[0],
                f"{STEPS_DIR}/{steps_filename(*key)} has no row in {EPISODES_FILE} (episode not finished?)",
            )
        )
    if check_schemas:
        required = set(STEP_COLUMNS)
        for key, path in sorted(on_disk.items()):
            try:
                names = set(pq.read_schema(path).names)
                if set(STEP_STAMPS) <= names:
                    stamps = pq.read_table(path, columns=list(STEP_STAMPS)).to_pandas()
                    check_step_stamps(pid, key, stamps, path.name, issues)
            except (OSError, ValueError) as exc:
                issues.append(DataIssue(pid, key[0], f"{STEPS_DIR}/{path.name} unreadable: {one_line(exc)}"))
                continue
            missing = required - names
            if missing:
                issues.append(
                    DataIssue(
                        pid, key[0], f"{STEPS_DIR}/{path.name} lacks columns {', '.join(sorted(missing))}"
                    )
                )
    return on_disk


def _load_questionnaires(
    folder: Path, pid: str, issues: list[DataIssue], post_id: str | None
) -> pd.DataFrame:
    path = folder / QUESTIONNAIRES_FILE
    empty = pd.DataFrame({c: pd.Series(dtype=object) for c in QUESTIONNAIRE_COLUMNS})
    if not path.exists():
        issues.append(DataIssue(pid, None, f"{QUESTIONNAIRES_FILE} missing: no questionnaire answers"))
        return empty
    try:
        frame = pd.read_csv(committed_lines(path, pid, issues), dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        issues.append(DataIssue(pid, None, f"{QUESTIONNAIRES_FILE} is empty"))
        return empty
    except (OSError, ValueError, RecordingError) as exc:
        issues.append(DataIssue(pid, None, f"{QUESTIONNAIRES_FILE} unreadable: {one_line(exc)}"))
        return empty
    missing = [c for c in QUESTIONNAIRE_COLUMNS if c not in frame.columns]
    if missing:
        issues.append(
            DataIssue(pid, None, f"{QUESTIONNAIRES_FILE} lacks columns {', '.join(missing)}; ignored")
        )
        return empty
    frame = last_answers(frame[QUESTIONNAIRE_COLUMNS].astype(object))  # a changed answer supersedes
    other = frame["participant"] != pid
    if other.any():
        issues.append(
            DataIssue(
                pid,
                None,
                f"{QUESTIONNAIRES_FILE}: {int(other.sum())} row(s) stamped with another participant",
            )
        )
    is_post = (
        frame["questionnaire"] == post_id if post_id else frame["questionnaire"].map(is_post_questionnaire)
    )
    if not is_post.any():
        name = f"{post_id!r} " if post_id else ""
        issues.append(DataIssue(pid, None, f"{QUESTIONNAIRES_FILE} has no post-questionnaire {name}answers"))
    return frame.reset_index(drop=True)


# --- protocol lookups ---------------------------------------------------------------------------------


def _collect_conditions(participants: list[ParticipantData]) -> dict[str, ConditionInfo]:
    conditions: dict[str, ConditionInfo] = {}
    for p in participants:
        for entry in dig(p.manifest, "protocol", "study", "conditions") or []:
            if isinstance(entry, dict) and entry.get("id") and entry["id"] not in conditions:
                vib = entry.get("vibrotactile")
                conditions[str(entry["id"])] = ConditionInfo(
                    id=str(entry["id"]),
                    label=str(entry.get("label") or entry["id"]),
                    vibrotactile=bool(vib) if vib is not None else None,
                )
    for p in participants:
        if p.condition is not None and p.condition not in conditions:
            conditions[p.condition] = ConditionInfo(p.condition, p.condition, None)
    return conditions


def _collect_items(participants: list[ParticipantData], issues: list[DataIssue]) -> list[ItemSpec]:
    items: dict[str, ItemSpec] = {}
    for p in participants:
        for entry in dig(p.manifest, "protocol", "study", "post_questionnaire", "items") or []:
            if not isinstance(entry, dict) or not entry.get("id"):
                continue
            spec = ItemSpec(
                id=str(entry["id"]),
                text=str(entry.get("text") or entry["id"]),
                group=str(entry.get("group") or "other"),
                type=str(entry.get("type") or "likert"),
            )
            if spec.id not in items:
                items[spec.id] = spec
            elif items[spec.id] != spec:
                issues.append(
                    DataIssue(p.id, None, f"post-questionnaire item {spec.id!r} differs from other manifests")
                )
    if participants and not items:
        issues.append(
            DataIssue(REGISTRY_LABEL, None, "no manifest lists protocol.study.post_questionnaire.items")
        )
    return list(items.values())


def _protocol_blocks(participants: list[ParticipantData]) -> dict[int, TaskBlockInfo]:
    """Task blocks the protocols name (``study.blocks: [{task, max_episodes, selected_only}]``)."""
    blocks: dict[int, TaskBlockInfo] = {}
    for p in participants:
        for entry in dig(p.manifest, "protocol", "study", "blocks") or []:
            if not isinstance(entry, dict):
                continue
            task = as_int(entry.get("task"))
            if task is not None and task not in blocks:
                blocks[task] = TaskBlockInfo(
                    task, as_int(entry.get("max_episodes")), bool(entry.get("selected_only"))
                )
    return blocks
