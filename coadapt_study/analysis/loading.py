"""Discover and load recorded study data, checking every file against the column contract.

Nothing in this module raises because one participant's or one run's data is incomplete: each problem
(a missing ``episodes.csv``, a step file an episode row refers to but that is not on disk, a task block
without a test episode, a column the contract requires but the file lacks, ...) becomes a
:class:`DataIssue` in :attr:`StudyData.issues`, and whatever *is* there is kept. Only a data root that
does not exist or a baseline folder that was asked for but is missing raises
:class:`~coadapt_study.errors.AnalysisError`.

The contract is :mod:`coadapt_study.recording.records`; this module never imports the simulator.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from coadapt_study.analysis.files import (
    DataIssue,
    as_bool,
    as_float,
    as_int,
    committed_lines,
    dig,
    one_line,
)
from coadapt_study.analysis.runs import RunData, load_baseline, load_retrain
from coadapt_study.errors import AnalysisError, RecordingError
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.recording.readers import last_answers, read_events
from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EPISODE_DTYPES,
    EPISODES_FILE,
    EVENTS_FILE,
    MANIFEST_FILE,
    MANIFEST_REQUIRED_KEYS,
    QUESTIONNAIRE_COLUMNS,
    QUESTIONNAIRES_FILE,
    REGISTRY_COLUMNS,
    REGISTRY_FILE,
    STEP_COLUMNS,
    STEPS_DIR,
    Phase,
    parse_steps_filename,
    steps_filename,
)

#: Phases of ``episodes.csv`` rows the analysis reads (records.Phase).
HUMAN_PHASE = Phase.HUMAN
TEST_PHASE = Phase.TEST
PROBE_PHASE = Phase.PROBE

#: Label used in :class:`DataIssue.participant` for problems not tied to one participant.
REGISTRY_LABEL = "registry"

_INT_COLUMNS = tuple(c for c, t in EPISODE_DTYPES.items() if t == "int64")
_BOOL_EPISODE_COLUMNS = tuple(c for c, t in EPISODE_DTYPES.items() if t == "bool")


@dataclass(frozen=True, slots=True)
class ConditionInfo:
    """A feedback condition as the protocol declares it (``study.conditions``)."""

    id: str
    label: str
    vibrotactile: bool | None


@dataclass(frozen=True, slots=True)
class ItemSpec:
    """A questionnaire item (``study.post_questionnaire.items``); ``type`` is likert, free_text or choice."""

    id: str
    text: str
    group: str
    type: str


@dataclass(frozen=True, slots=True)
class TaskBlockInfo:
    """A task block of the protocol (``study.blocks``): its human-episode limit and whether it is
    run only for participants the experimenter selects (Task 3)."""

    task: int
    max_episodes: int | None
    selected_only: bool


@dataclass(slots=True)
class ParticipantData:
    """Everything recorded for one participant folder."""

    id: str
    path: Path
    condition: str | None
    manifest: dict[str, Any]
    threshold: float
    episodes: pd.DataFrame  # EPISODE_COLUMNS, typed (ints, bools, floats)
    questionnaires: pd.DataFrame  # QUESTIONNAIRE_COLUMNS, value kept as text
    step_files: dict[tuple[int, str, int], Path]
    retrain: list[RunData] = field(default_factory=list)
    post_questionnaire: str | None = None  # protocol.study.post_questionnaire.id

    @property
    def post_answers(self) -> pd.DataFrame:
        """Rows of the post-questionnaire (by the protocol's id; else any questionnaire named ``post*``)."""
        q = self.questionnaires
        if self.post_questionnaire:
            return q.loc[q["questionnaire"] == self.post_questionnaire]
        return q.loc[q["questionnaire"].map(is_post_questionnaire)]

    def step_path(self, task: int, phase: str, episode: int) -> Path | None:
        """Path of a step file if it exists on disk."""
        return self.step_files.get((task, phase, episode))


@dataclass(slots=True)
class StudyData:
    """A loaded data root (and optional baseline root) plus every problem found on the way."""

    root: Path
    baseline_root: Path | None
    participants: list[ParticipantData]
    baseline: list[RunData]
    issues: list[DataIssue]
    conditions: dict[str, ConditionInfo]
    items: list[ItemSpec]
    protocol_tasks: list[int]
    thresholds: dict[str, float]  # participant -> success threshold
    blocks: dict[int, TaskBlockInfo] = field(default_factory=dict)

    @property
    def episodes(self) -> pd.DataFrame:
        """All participants' episode rows, with the participant's condition in ``condition``."""
        frames = [p.episodes.assign(condition=p.condition) for p in self.participants if len(p.episodes)]
        if not frames:
            return _empty_episodes()
        return pd.concat(frames, ignore_index=True)

    @property
    def questionnaires(self) -> pd.DataFrame:
        """All participants' questionnaire answers, with a ``condition`` column."""
        frames = [p.questionnaires.assign(condition=p.condition) for p in self.participants]
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame(columns=[*QUESTIONNAIRE_COLUMNS, "condition"])
        return pd.concat(frames, ignore_index=True)

    @property
    def post_answers(self) -> pd.DataFrame:
        """All participants' post-questionnaire answers, with a ``condition`` column."""
        frames = [p.post_answers.assign(condition=p.condition) for p in self.participants]
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame(columns=[*QUESTIONNAIRE_COLUMNS, "condition"])
        return pd.concat(frames, ignore_index=True)

    @property
    def retrain_runs(self) -> list[RunData]:
        return [run for p in self.participants for run in p.retrain]

    @property
    def tasks(self) -> list[int]:
        """Tasks named by the protocol or present in any participant's or run's data, ascending."""
        found = set(self.protocol_tasks)
        for p in self.participants:
            found.update(int(t) for t in p.episodes["task"].dropna().unique())
        for run in [*self.baseline, *self.retrain_runs]:
            if run.task is not None:
                found.add(run.task)
        return sorted(found)

    def participant(self, pid: str) -> ParticipantData | None:
        return next((p for p in self.participants if p.id == pid), None)

    def condition_label(self, cid: str | None) -> str:
        if cid is None:
            return "unknown condition"
        info = self.conditions.get(cid)
        return info.label if info else cid


# --- public entry point -------------------------------------------------------------------------------


def load_study(data: Path, baseline: Path | None = None, *, check_step_schemas: bool = True) -> StudyData:
    """Load a participants data root and (optionally) a PPO-only baseline root.

    ``check_step_schemas`` reads every step file's parquet footer (not its rows) to check its columns.
    """
    data = Path(data)
    for folder, what, expected in ((data, "data", "participants/ with one folder each"),
                                   (baseline, "baseline", "runs/ with one folder per run")):  # fmt: skip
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
    _check_blocks_done(participants, blocks, registry, issues)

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
    _check_questionnaire_values(participants, items, issues)
    for p in participants:
        _check_pre_answers(p, issues)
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
    if not path.is_file():
        issues.append(DataIssue(REGISTRY_LABEL, None, f"{REGISTRY_FILE} missing in {root}"))
        return None
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (OSError, ValueError) as exc:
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
    threshold = _manifest_threshold(manifest, pid, issues)
    step_files = _index_steps(folder, pid, episodes, issues, check_step_schemas)
    _check_task_blocks(pid, episodes, issues)
    _check_success_flags(pid, episodes, threshold, issues)
    post_id = dig(manifest, "protocol", "study", "post_questionnaire", "id")
    post_id = str(post_id) if post_id else None
    questionnaires = _load_questionnaires(folder, pid, issues, post_id)
    retrain = load_retrain(folder, pid, issues)
    _note_set_aside_files(folder, pid, issues)
    _note_events(folder, pid, issues)
    return ParticipantData(
        id=pid,
        path=folder,
        condition=condition,
        manifest=manifest,
        threshold=threshold,
        episodes=episodes,
        questionnaires=questionnaires,
        step_files=step_files,
        retrain=retrain,
        post_questionnaire=post_id,
    )


#: Text columns of episodes.csv (every other column is a number or a flag).
_TEXT_EPISODE_COLUMNS = tuple(c for c, t in EPISODE_DTYPES.items() if t == "str")
#: Events of events.jsonl that a reader of the results must know about, with how to say them.
_NOTABLE_EVENTS = {
    "session_interrupted": "session {session} interrupted ({error}: {message})",
    "checkpoint_fallback": (
        "task {task}: checkpoint of episode {episode} torn ({reason}); resumed from the one before"
    ),
    "episode_diverged": "task {task} {phase} episode {episode}: the simulation diverged after {steps} ticks",
    "truncated_record_moved": "a partial last line of {file} was set aside on resume",
    "orphan_renamed": "{file} of an unfinished episode was set aside on resume",
}
#: A paced episode is reported when more than this fraction of its ticks were late.
LATE_FRACTION_REPORTED = 0.01


def _note_events(folder: Path, pid: str, issues: list[DataIssue]) -> None:
    """What ``events.jsonl`` says happened beside the data: interruptions, fallbacks, divergence, late
    ticks of paced episodes (each becomes a data issue of the report)."""
    if not (folder / EVENTS_FILE).is_file():
        issues.append(DataIssue(pid, None, f"{EVENTS_FILE} missing: the session's events are unknown"))
        return
    try:
        events = read_events(folder)
    except RecordingError as exc:
        issues.append(DataIssue(pid, None, f"{EVENTS_FILE} unreadable: {one_line(exc)}"))
        return
    for e in events:
        name = e.get("event")
        if name in _NOTABLE_EVENTS:
            try:
                text = _NOTABLE_EVENTS[name].format(**e)
            except (KeyError, IndexError, ValueError):
                text = f"event {name}"
            task = e.get("task")
            issues.append(DataIssue(pid, int(task) if isinstance(task, int) else None, text))
        elif name == "pacing" and float(e.get("late_fraction") or 0.0) > LATE_FRACTION_REPORTED:
            issues.append(
                DataIssue(
                    pid, e.get("task"), f"task {e.get('task')} episode {e.get('episode')}: "
                    f"{100 * float(e['late_fraction']):.1f} % of the paced ticks were late",
                )
            )  # fmt: skip


def _load_manifest(folder: Path, pid: str, issues: list[DataIssue]) -> dict[str, Any]:
    path = folder / MANIFEST_FILE
    if not path.is_file():
        issues.append(DataIssue(pid, None, f"{MANIFEST_FILE} missing"))
        return {}
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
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


def _empty_episodes() -> pd.DataFrame:
    return _type_episodes(pd.DataFrame({c: pd.Series(dtype=object) for c in EPISODE_COLUMNS}))


def _load_episodes(folder: Path, pid: str, issues: list[DataIssue]) -> pd.DataFrame:
    path = folder / EPISODES_FILE
    if not path.is_file():
        issues.append(DataIssue(pid, None, f"{EPISODES_FILE} missing: no episode data for this participant"))
        return _empty_episodes()
    try:
        frame = pd.read_csv(
            committed_lines(path, pid, issues), dtype={"participant": str, "condition": str, "phase": str}
        )
    except pd.errors.EmptyDataError:
        issues.append(DataIssue(pid, None, f"{EPISODES_FILE} is empty"))
        return _empty_episodes()
    except (OSError, ValueError, RecordingError) as exc:
        issues.append(DataIssue(pid, None, f"{EPISODES_FILE} unreadable: {one_line(exc)}"))
        return _empty_episodes()
    missing = [c for c in EPISODE_COLUMNS if c not in frame.columns]
    if missing:
        issues.append(
            DataIssue(pid, None, f"{EPISODES_FILE} lacks columns {', '.join(missing)} (left empty)")
        )
        for c in missing:
            frame[c] = np.nan
    raw = frame[EPISODE_COLUMNS].copy()
    frame = _type_episodes(raw)
    _report_unparsed_numbers(raw, frame, pid, issues)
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


def _report_unparsed_numbers(
    raw: pd.DataFrame, typed: pd.DataFrame, pid: str, issues: list[DataIssue]
) -> None:
    """A value in a numeric column that is not a number (typed as missing) is named, never silent."""
    for c in EPISODE_COLUMNS:
        if c in _TEXT_EPISODE_COLUMNS or c in _BOOL_EPISODE_COLUMNS:
            continue
        lost = raw[c].notna() & typed[c].isna() & (raw[c].astype(str).str.strip() != "")
        for row, value in raw.loc[lost, c].items():
            issues.append(
                DataIssue(
                    pid, None, f"{EPISODES_FILE} row {int(row) + 1}: {c} = {value!r} is not a number; "
                    "treated as missing"
                )
            )  # fmt: skip


def _type_episodes(frame: pd.DataFrame) -> pd.DataFrame:
    """Numbers as floats/ints, flags as booleans (pandas infers neither reliably from CSV with gaps)."""
    out = frame.copy()
    for c in EPISODE_COLUMNS:
        if c in _TEXT_EPISODE_COLUMNS:
            out[c] = out[c].astype(object).where(out[c].notna(), None)
        elif c in _BOOL_EPISODE_COLUMNS:
            out[c] = out[c].map(as_bool).astype(object)
        elif c in _INT_COLUMNS:
            out[c] = pd.to_numeric(out[c], errors="coerce").astype("Float64").astype("Int64")
        else:
            out[c] = pd.to_numeric(out[c], errors="coerce").astype(float)
    return out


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


def _manifest_threshold(manifest: dict[str, Any], pid: str, issues: list[DataIssue]) -> float:
    value = dig(manifest, "protocol", "learning", "evaluation", "success_threshold")
    threshold = as_float(value)
    if not np.isfinite(threshold) or threshold <= 0:
        fallback = shipped_protocol().learning.evaluation.success_threshold
        if manifest:
            issues.append(
                DataIssue(
                    pid,
                    None,
                    "manifest has no protocol.learning.evaluation.success_threshold; "
                    f"the shipped protocol's {fallback} used",
                )
            )
        return fallback
    return threshold


def _index_steps(
    folder: Path, pid: str, episodes: pd.DataFrame, issues: list[DataIssue], check_schemas: bool
) -> dict[tuple[int, str, int], Path]:
    steps_dir = folder / STEPS_DIR
    on_disk: dict[tuple[int, str, int], Path] = {}
    if steps_dir.is_dir():
        for entry in steps_dir.iterdir():
            key = parse_steps_filename(entry.name)
            if key is not None:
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


def _check_task_blocks(pid: str, episodes: pd.DataFrame, issues: list[DataIssue]) -> None:
    for task, block in episodes.groupby("task", sort=True):
        human = block.loc[block["phase"] == HUMAN_PHASE, "episode"].astype(int).tolist()
        tests = block.loc[block["phase"] == TEST_PHASE]
        if human:
            gaps = sorted(set(range(1, max(human) + 1)) - set(human))
            if gaps:
                issues.append(
                    DataIssue(
                        pid, int(task), f"human episode(s) {_ranges(gaps)} missing from {EPISODES_FILE}"
                    )
                )
        if tests.empty:
            issues.append(DataIssue(pid, int(task), f"{len(human)} human episode(s), no test episode"))
        elif not human:
            issues.append(DataIssue(pid, int(task), "test episode without any human-phase episode"))


def _check_success_flags(pid: str, episodes: pd.DataFrame, threshold: float, issues: list[DataIssue]) -> None:
    """The recorded ``success`` of a test episode must agree with force_mae_ratio <= threshold."""
    tests = episodes.loc[(episodes["phase"] == TEST_PHASE) & episodes["force_mae_ratio"].notna()]
    for row in tests.itertuples(index=False):
        expected = bool(row.force_mae_ratio <= threshold)
        if row.success is not None and bool(row.success) != expected:
            issues.append(
                DataIssue(
                    pid,
                    int(row.task),
                    f"test episode {row.episode}: recorded success={row.success} but MAE ratio "
                    f"{row.force_mae_ratio:.3f} vs threshold {threshold}; the ratio is used",
                )
            )


def _load_questionnaires(
    folder: Path, pid: str, issues: list[DataIssue], post_id: str | None
) -> pd.DataFrame:
    path = folder / QUESTIONNAIRES_FILE
    empty = pd.DataFrame({c: pd.Series(dtype=object) for c in QUESTIONNAIRE_COLUMNS})
    if not path.is_file():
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


def is_post_questionnaire(name: Any) -> bool:
    """``post``, ``post_questionnaire``, ``post-task2`` ...: the questionnaire the Likert analysis uses."""
    return str(name).strip().lower().startswith("post")


def _check_questionnaire_values(
    participants: list[ParticipantData], items: list[ItemSpec], issues: list[DataIssue]
) -> None:
    likert_ids = {i.id for i in items if i.type == "likert"}
    # An item nobody in a condition answered was evidently not asked there (e.g. vibrotactile items in a
    # visual-only condition); only items others in the same condition answered count as unanswered.
    asked: dict[str | None, set[str]] = {}
    for p in participants:
        answered_any = p.post_answers.loc[p.post_answers["value"].astype(str).str.strip() != "", "item"]
        asked.setdefault(p.condition, set()).update(set(answered_any) & likert_ids)
    for p in participants:
        post = p.post_answers
        if post.empty:
            continue
        unknown = sorted(set(post["item"]) - {i.id for i in items})
        if unknown and items:
            issues.append(
                DataIssue(
                    p.id, None, f"answers for item(s) not in the protocol ignored: {', '.join(unknown)}"
                )
            )
        sub = post.loc[post["item"].isin(likert_ids)]
        values = pd.to_numeric(sub["value"], errors="coerce")
        bad = ~values.isin([1, 2, 3, 4, 5]) & (sub["value"].astype(str).str.strip() != "")
        for item, value in sub.loc[bad, ["item", "value"]].itertuples(index=False):
            issues.append(
                DataIssue(p.id, None, f"Likert item {item!r} has value {value!r} (expected 1..5); ignored")
            )
        answered = set(sub.loc[~bad & values.notna(), "item"])
        unanswered = sorted(asked.get(p.condition, set()) - answered)
        if unanswered:
            issues.append(
                DataIssue(p.id, None, f"Likert item(s) unanswered or skipped: {', '.join(unanswered)}")
            )


def _check_pre_answers(p: ParticipantData, issues: list[DataIssue]) -> None:
    """The pre-questionnaire's answers against its items in the participant's own protocol: a Likert
    point outside 1..scale or a choice not among the options is reported (the analysis does not use them
    in any statistic, but a reader of the data must know)."""
    spec = dig(p.manifest, "protocol", "study", "pre_questionnaire") or {}
    qid = spec.get("id")
    if not qid:
        return
    answers = p.questionnaires.loc[p.questionnaires["questionnaire"] == qid]
    by_id = {str(i.get("id")): i for i in spec.get("items") or [] if isinstance(i, dict)}
    for item_id, value in answers[["item", "value"]].itertuples(index=False):
        item = by_id.get(str(item_id))
        text = str(value).strip()
        if item is None:
            issues.append(DataIssue(p.id, None, f"{qid} answer for an item not in the protocol: {item_id!r}"))
        elif not text:
            continue
        elif item.get("type") == "likert":
            scale = int(item.get("scale") or 5)
            if not (text.isdigit() and 1 <= int(text) <= scale):
                issues.append(
                    DataIssue(p.id, None, f"{qid} item {item_id!r} has value {value!r} (expected 1..{scale})")
                )
        elif item.get("type") == "choice" and text not in [str(o) for o in item.get("options") or []]:
            issues.append(
                DataIssue(p.id, None, f"{qid} item {item_id!r} has value {value!r}, not one of its options")
            )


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


def _check_blocks_done(
    participants: list[ParticipantData],
    blocks: dict[int, TaskBlockInfo],
    registry: dict[str, dict[str, Any]] | None,
    issues: list[DataIssue],
) -> None:
    """A block every participant runs but without rows, or stopped short of its limit without an early end."""
    for p in participants:
        if p.episodes.empty:
            continue  # already reported (missing or empty episodes.csv)
        status = (registry or {}).get(p.id, {}).get("status")
        status_note = f" (registry status {status!r})" if status else ""
        for task, block in sorted(blocks.items()):
            rows = p.episodes.loc[(p.episodes["task"] == task) & (p.episodes["phase"] == HUMAN_PHASE)]
            if rows.empty:
                if not block.selected_only:
                    issues.append(DataIssue(p.id, task, f"no episodes recorded for this task{status_note}"))
                continue
            ended_early = rows["ended_early"].map(lambda v: v is True).any()
            if block.max_episodes and len(rows) < block.max_episodes and not ended_early:
                issues.append(
                    DataIssue(
                        p.id,
                        task,
                        f"partial task: {len(rows)} of {block.max_episodes} human episodes, not ended early"
                        f"{status_note}",
                    )
                )


def _note_set_aside_files(folder: Path, pid: str, issues: list[DataIssue]) -> None:
    """Files the recorder set aside on resume: unfinished episodes (``*.orphan-*``), cut partial lines
    (``*.truncated-*``). Their data is not analysed, but it exists."""
    for sub in (folder, folder / STEPS_DIR):
        if not sub.is_dir():
            continue
        for entry in sorted(sub.iterdir()):
            if ".orphan-" in entry.name:
                key = parse_steps_filename(entry.name.split(".orphan-")[0])
                task = key[0] if key else None
                issues.append(
                    DataIssue(
                        pid,
                        task,
                        f"{entry.relative_to(folder).as_posix()}: unfinished episode set aside on resume;"
                        " not analysed",
                    )
                )
            elif ".truncated-" in entry.name:
                issues.append(
                    DataIssue(pid, None, f"{entry.name}: partial line set aside on resume; not analysed")
                )


def _ranges(numbers: list[int]) -> str:
    """[3, 4, 5, 9] -> '3-5, 9'."""
    parts, start, prev = [], numbers[0], numbers[0]
    for n in [*numbers[1:], None]:
        if n is not None and n == prev + 1:
            prev = n
            continue
        parts.append(f"{start}" if start == prev else f"{start}-{prev}")
        if n is not None:
            start = prev = n
    return ", ".join(parts)
