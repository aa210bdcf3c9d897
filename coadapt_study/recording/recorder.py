"""The crash-safe recorder of one participant folder (``participants/<ID>/``), per the contract in records.py.

Write-once files: ``manifest.json`` (at start), ``steps/*.parquet`` (one per finished episode) and
``models/*`` (checkpoints). At :meth:`ParticipantRecorder.finish` the manifest is rewritten with the end
time and ``datapackage.json`` (the Frictionless descriptor of the folder, see :mod:`.datapackage`) is
(re)written. Every file's mode follows the umask (0o644 under umask 022). Append-only files, fsync'd
per line: ``events.jsonl``, ``episodes.csv``, ``questionnaires.csv``. Every row and event is stamped
with participant (and session where the contract has the column).

Granularity: an episode's agent ticks (at most ~1000 rows) are buffered in memory and written when the
episode ends, because an unfinished episode cannot be resumed anyway (PPO restarts it from the last
checkpoint). Everything else is on disk as soon as it happens.

**The resume rule.** An episode is *completed* exactly when its ``episodes.csv`` row exists. The row is
appended last: after the steps Parquet and after any checkpoint the runner saves for that episode (call
``save_model``/``save_state`` *before* ``end_episode``). So a crash leaves either a completed episode with
all its files, or files of an uncompleted episode (orphans). On resume (``create(..., resume=True)``)
orphans are renamed to ``<name>.orphan-<UTC stamp>`` and logged (never overwritten, never deleted), a
partial last line of an append-only file is moved to ``<file>.truncated-<UTC stamp>``, and stale
temporary files (incomplete atomic writes) are removed (:mod:`.repair`). The runner then continues with
episode ``max(completed_episodes(task, phase)) + 1`` from ``last_checkpoint(task)``.
"""

from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from numbers import Integral, Real
from pathlib import Path
from typing import Any

from coadapt_study.constraints import constraints_sha256
from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import (
    append_line,
    atomic_write_bytes,
    atomic_write_text,
    fsync_dir,
)
from coadapt_study.recording.checkpoints import CheckpointFiles
from coadapt_study.recording.datapackage import package_json, participant_package
from coadapt_study.recording.integrity import refuse_pickled_states
from coadapt_study.recording.readers import read_episodes, read_manifest, read_questionnaires
from coadapt_study.recording.records import (
    DATAPACKAGE_FILE,
    EPISODE_COLUMNS,
    EPISODE_DTYPES,
    EPISODES_FILE,
    EVENT_KEYS,
    EVENTS_FILE,
    MANIFEST_FILE,
    MODELS_DIR,
    QUESTIONNAIRE_COLUMNS,
    QUESTIONNAIRES_FILE,
    STEPS_DIR,
    EpisodeRecord,
    Phase,
    StepRecord,
    steps_filename,
)
from coadapt_study.recording.repair import (
    clear_interrupted_create,
    move_partial_tails,
    remove_temp_files,
    rename_orphans,
)
from coadapt_study.recording.steps_parquet import arrow_schema, step_values, steps_parquet_bytes

_SAFE_NAME = re.compile(r"\A[A-Za-z0-9][A-Za-z0-9_-]*\Z")


def utc_now_iso() -> str:
    """Current time, ISO-8601 UTC with milliseconds, e.g. ``2025-03-01T14:02:07.123+00:00``."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def participant_folder(root: str | Path, participant: str) -> Path:
    """``<root>/<participant>``: ``root`` is the data folder (``participants/`` by default).

    The id must be a plain name (letters, digits, ``_``, ``-``; no separator, no ``..``) and the folder
    must resolve inside ``root`` (a symlinked participant folder pointing elsewhere is refused):
    RecordingError naming the id otherwise. Every reader and writer of a participant folder comes here.
    """
    if not isinstance(participant, str) or not _SAFE_NAME.match(participant):
        raise RecordingError(
            f"participant id {participant!r}: only letters, digits, '_' and '-' (no path) are allowed"
        )
    folder = Path(root) / participant
    base = Path(root).resolve()
    if folder.resolve().parent != base:
        raise RecordingError(f"participant {participant}: {folder} resolves outside the data folder {base}")
    return folder


def csv_line(values: list[Any]) -> str:
    """One CSV record (no line terminator) with the csv module's minimal quoting."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue().removesuffix("\n")


@dataclass(frozen=True, slots=True)
class ResumeReport:
    """What :meth:`ParticipantRecorder.create` found and repaired."""

    resumed: bool
    orphans: tuple[tuple[Path, Path], ...] = ()  # (original, renamed to)
    truncated: tuple[Path, ...] = ()  # sidecar files holding a partial last line
    temp_removed: tuple[Path, ...] = ()


class ParticipantRecorder(CheckpointFiles):
    """Writes one participant's folder ``<root>/<participant>/`` crash-safely (``root`` = the data folder).

    Call :meth:`create` first (it fails at start-up if the folder holds data, unless resuming).
    """

    def __init__(self, root: str | Path, participant: str, session: int, condition: str) -> None:
        if not _SAFE_NAME.match(participant):
            raise RecordingError(f"participant {participant!r}: not usable as a folder name")
        if isinstance(session, bool) or not isinstance(session, int) or session < 1:
            raise RecordingError(f"session {session!r}: must be an integer >= 1")
        if not _SAFE_NAME.match(condition):
            raise RecordingError(f"condition {condition!r}: not a valid condition id")
        self.root = Path(root)
        self.participant = participant
        self.session = session
        self.condition = condition
        self.folder = participant_folder(root, participant)
        self._open = False
        self._completed: set[tuple[int, str, int]] = set()
        self._answered: set[tuple[str, str]] = set()
        self._buffer: list[tuple] = []
        self._episode_key: tuple[int, str, int] | None = None
        self._schema = arrow_schema()
        self._fallbacks: set[tuple[int, int]] = set()

    def episode_identity(self, task: int, phase: str, episode: int) -> dict[str, Any]:
        """The fields that name an episode in ``episodes.csv`` (the first six of :class:`EpisodeRecord`)."""
        return {
            "participant": self.participant,
            "session": self.session,
            "condition": self.condition,
            "task": task,
            "phase": phase,
            "episode": episode,
        }

    # --- opening ---------------------------------------------------------------------------------------
    def create(self, manifest: Mapping[str, Any], *, resume: bool = False) -> ResumeReport:
        """Create the folder and write ``manifest.json`` once (participant, session, condition, started_at
        are stamped in). If the folder already has a manifest: RecordingError, or with ``resume=True``
        :meth:`open_existing`.
        """
        if (self.folder / MANIFEST_FILE).exists():
            if resume:
                return self.open_existing()
            raise RecordingError(
                f"{self.folder / MANIFEST_FILE}: participant {self.participant} already has data; "
                "resume it or choose another id"
            )
        clear_interrupted_create(self.folder)
        if self.folder.exists() and any(self.folder.iterdir()):
            raise RecordingError(f"{self.folder}: not empty but has no {MANIFEST_FILE}; refusing to mix data")
        for key in ("participant", "session", "condition"):
            if key in manifest and manifest[key] != getattr(self, key):
                raise RecordingError(
                    f"manifest {key}={manifest[key]!r} differs from the recorder's {getattr(self, key)!r}"
                )
        body = {
            **manifest,
            "participant": self.participant,
            "session": self.session,
            "condition": self.condition,
            "started_at": manifest.get("started_at", utc_now_iso()),
            "constraints_sha256": manifest.get("constraints_sha256", constraints_sha256()),
        }
        text = _to_json(body, where=str(self.folder / MANIFEST_FILE), indent=2)
        try:
            (self.folder / STEPS_DIR).mkdir(parents=True, exist_ok=True)
            (self.folder / MODELS_DIR).mkdir(exist_ok=True)
        except OSError as exc:
            raise RecordingError(f"{self.folder}: cannot create folder: {exc.strerror}") from None
        fsync_dir(self.folder.parent)
        atomic_write_text(self.folder / MANIFEST_FILE, text + "\n")
        self._open = True
        self.event("session_started", condition=self.condition)
        return ResumeReport(resumed=False)

    def open_existing(self) -> ResumeReport:
        """Reopen a folder written earlier: check its manifest, repair crash leftovers (see module doc)."""
        manifest = read_manifest(self.folder)
        for key in ("participant", "condition"):
            if manifest[key] != getattr(self, key):
                raise RecordingError(
                    f"{self.folder / MANIFEST_FILE}: {key} is {manifest[key]!r}, not {getattr(self, key)!r}"
                )
        refuse_pickled_states(self.folder / MODELS_DIR)
        for sub in (STEPS_DIR, MODELS_DIR):
            (self.folder / sub).mkdir(exist_ok=True)
        truncated = tuple(move_partial_tails(self.folder))
        temp_removed = tuple(remove_temp_files(self.folder))
        episodes = read_episodes(self.folder)
        stray = episodes.loc[episodes["participant"] != self.participant, "participant"]
        if len(stray):
            raise RecordingError(f"{self.folder / EPISODES_FILE}: rows of participant {stray.iloc[0]!r}")
        self._completed = {
            (int(t), str(p), int(e))
            for t, p, e in zip(episodes["task"], episodes["phase"], episodes["episode"], strict=True)
        }
        answers = read_questionnaires(self.folder)
        self._answered = set(zip(answers["questionnaire"], answers["item"], strict=True))
        orphans = tuple(rename_orphans(self.folder, self._completed))
        self._open = True
        for sidecar in truncated:
            self.event("truncated_record_moved", file=sidecar.name)
        for temp in temp_removed:
            self.event("stale_temp_removed", file=str(temp.relative_to(self.folder)))
        for old, new in orphans:
            self.event("orphan_renamed", file=str(old.relative_to(self.folder)), renamed_to=new.name)
        self.event("session_resumed", completed_episodes=len(self._completed))
        return ResumeReport(resumed=True, orphans=orphans, truncated=truncated, temp_removed=temp_removed)

    def _require_open(self) -> None:
        if not self._open:
            raise RecordingError(f"{self.folder}: recorder not opened; call create() first")

    # --- events ----------------------------------------------------------------------------------------
    def event(self, name: str, **fields: Any) -> None:
        """Append one event to ``events.jsonl`` (time, participant, session, event, then ``fields``)."""
        self._require_open()
        clash = [k for k in EVENT_KEYS if k in fields]
        if clash:
            raise RecordingError(f"event {name!r}: fields {clash} are reserved")
        body = {
            "time": utc_now_iso(),
            "participant": self.participant,
            "session": self.session,
            "event": name,
        }
        body.update(fields)
        append_line(self.folder / EVENTS_FILE, _to_json(body, where=f"event {name!r}"))

    # --- steps and episodes ----------------------------------------------------------------------------
    def add_step(self, step: StepRecord) -> None:
        """Buffer one agent tick of the open episode (the first tick opens it; checked at once)."""
        if not isinstance(step, StepRecord):
            raise RecordingError(f"add_step: expected a StepRecord, got {type(step).__name__}")
        if step.participant != self.participant or step.session != self.session:
            raise RecordingError(
                f"step stamped {step.participant}/session {step.session}, "
                f"recorder is {self.participant}/session {self.session}"
            )
        key = (step.task, step.phase, step.episode)
        if not self._buffer:
            self._check_new_episode(key)
            self._episode_key = key
        elif key != self._episode_key:
            raise RecordingError(f"step of {_key_name(key)} while {_key_name(self._episode_key)} is open")
        if step.step != len(self._buffer):
            raise RecordingError(
                f"{_key_name(key)}: step {step.step} out of order (expected {len(self._buffer)})"
            )
        self._buffer.append(step_values(step))

    def _check_new_episode(self, key: tuple[int, str, int]) -> None:
        self._require_open()
        task, phase, episode = key
        if phase not in set(Phase):
            raise RecordingError(f"step phase {phase!r}: must be one of {tuple(p.value for p in Phase)}")
        if episode < 1:
            raise RecordingError(f"{_key_name(key)}: episodes are 1-based")
        if key in self._completed:
            raise RecordingError(f"{_key_name(key)}: already completed for {self.participant}")
        path = self.folder / STEPS_DIR / steps_filename(task, phase, episode)
        if path.exists():
            raise RecordingError(f"{path}: already exists; recorded data are never overwritten")

    def end_episode(self, episode_row: EpisodeRecord | Mapping[str, Any]) -> Path:
        """Write the open episode's steps Parquet, then append its ``episodes.csv`` row (completing it).

        ``episode_row`` (an EpisodeRecord, or a mapping of its columns) must have exactly EPISODE_COLUMNS,
        stamps equal to the recorder's and the open episode's, and ``steps`` equal to the number of
        buffered ticks. Returns the Parquet path.
        """
        self._require_open()
        if not self._buffer or self._episode_key is None:
            raise RecordingError("end_episode: no open episode (add_step was never called)")
        if isinstance(episode_row, EpisodeRecord):
            episode_row = episode_row.row()
        line = self._episode_line(episode_row)
        task, phase, episode = self._episode_key
        path = atomic_write_bytes(
            self.folder / STEPS_DIR / steps_filename(task, phase, episode), steps_parquet_bytes(self._buffer)
        )
        append_line(self.folder / EPISODES_FILE, line, header=csv_line(EPISODE_COLUMNS))
        self._completed.add(self._episode_key)
        self._buffer = []
        self._episode_key = None
        return path

    def _episode_line(self, row: Mapping[str, Any]) -> str:
        missing = [c for c in EPISODE_COLUMNS if c not in row]
        extra = [c for c in row if c not in EPISODE_COLUMNS]
        if missing or extra:
            raise RecordingError(f"{EPISODES_FILE} row: missing columns {missing}, unexpected {extra}")
        task, phase, episode = self._episode_key  # type: ignore[misc]
        expected = {
            "participant": self.participant,
            "session": self.session,
            "condition": self.condition,
            "task": task,
            "phase": phase,
            "episode": episode,
            "steps": len(self._buffer),
        }
        for key, value in expected.items():
            if row[key] != value:
                raise RecordingError(f"{EPISODES_FILE} row: {key}={row[key]!r}, expected {value!r}")
        return csv_line([_csv_value(c, row[c]) for c in EPISODE_COLUMNS])

    # --- questionnaires --------------------------------------------------------------------------------
    def answer(self, questionnaire: str, item: str, value: Any, *, revised: bool = False) -> None:
        """Append one answer to ``questionnaires.csv`` now. ``None`` records a skipped optional item.

        Line breaks in text answers are replaced by spaces (one record is one line). Answering the same
        item twice is refused unless ``revised`` (the participant went back and changed it): the change is
        a new row that supersedes the earlier one, which stays in the file (the last row per item is the
        answer; nothing is overwritten).
        """
        self._require_open()
        if (questionnaire, item) in self._answered and not revised:
            raise RecordingError(f"{QUESTIONNAIRES_FILE}: {questionnaire}.{item} already answered")
        if revised and (questionnaire, item) not in self._answered:
            raise RecordingError(f"{QUESTIONNAIRES_FILE}: {questionnaire}.{item} revised before any answer")
        if value is None:
            text = ""
        elif isinstance(value, bool) or not isinstance(value, str | Integral):
            raise RecordingError(f"{questionnaire}.{item}: answer {value!r} must be text or an integer")
        else:
            text = " ".join(str(value).splitlines()) if isinstance(value, str) else str(int(value))
        line = csv_line([self.participant, questionnaire, item, text])
        append_line(self.folder / QUESTIONNAIRES_FILE, line, header=csv_line(QUESTIONNAIRE_COLUMNS))
        self._answered.add((questionnaire, item))

    def answered(self, questionnaire: str) -> set[str]:
        """Item ids of ``questionnaire`` already recorded (including skipped ones), for resuming it."""
        return {item for q, item in self._answered if q == questionnaire}

    # --- resume queries --------------------------------------------------------------------------------
    def completed_episodes(self, task: int, phase: str) -> list[int]:
        """Episode numbers of (task, phase) that have an ``episodes.csv`` row, ascending."""
        return sorted(e for t, p, e in self._completed if t == task and p == phase)

    # --- closing ---------------------------------------------------------------------------------------
    def finish(
        self, status: str = "completed", *, manifest_fields: Mapping[str, Any] | None = None, **fields: Any
    ) -> None:
        """Log ``session_ended`` and rewrite the manifest with ``ended_at`` and ``status`` (and
        ``manifest_fields``: what only the session's end knows, e.g. a web session's latency quantiles).

        This is the one rewrite of a recorded file (``replace=True``): the manifest's original keys are
        kept unchanged; the event log stays the authoritative record of what happened when.
        """
        self._require_open()
        if self._buffer:
            raise RecordingError(f"finish: {_key_name(self._episode_key)} is still open")
        self.event("session_ended", status=status, **fields)
        manifest = read_manifest(self.folder)
        manifest.update(
            {
                **(manifest_fields or {}),
                "ended_at": utc_now_iso(),
                "status": status,
                "last_session": self.session,
            }
        )
        text = _to_json(manifest, where=str(self.folder / MANIFEST_FILE), indent=2)
        atomic_write_text(self.folder / MANIFEST_FILE, text + "\n", replace=True)
        self.write_datapackage(manifest)

    def write_datapackage(self, manifest: Mapping[str, Any] | None = None) -> Path:
        """(Re)write ``datapackage.json``: the Frictionless descriptor of the files now in the folder.

        Like the manifest it is state, not data (it lists what is there), so it is replaced atomically.
        """
        manifest = manifest if manifest is not None else read_manifest(self.folder)
        text = package_json(participant_package(self.folder, manifest))
        return atomic_write_text(self.folder / DATAPACKAGE_FILE, text, replace=True)


def _key_name(key: tuple[int, str, int] | None) -> str:
    if key is None:
        return "no episode"
    task, phase, episode = key
    return f"task {task} {phase} episode {episode}"


def _csv_value(column: str, value: Any) -> str:
    """Format one episodes.csv cell, checking it against the column's type."""
    kind = EPISODE_DTYPES[column]
    ok = True
    if kind == "bool":
        ok = type(value).__name__ in ("bool", "bool_")
        text = str(bool(value))
    elif kind == "int64":
        ok = isinstance(value, Integral) and not isinstance(value, bool)
        text = str(int(value)) if ok else ""
    elif kind == "float64":
        if value is None:
            return ""
        ok = isinstance(value, Real) and not isinstance(value, bool)
        text = repr(float(value)) if ok else ""
    else:
        ok = isinstance(value, str)
        text = value if ok else ""
    if not ok:
        raise RecordingError(f"{EPISODES_FILE} row: {column}={value!r} is not a {kind} value")
    return text


def _json_default(obj: Any) -> Any:
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, datetime):
        return obj.isoformat()
    if hasattr(obj, "item"):  # numpy scalars
        return obj.item()
    if isinstance(obj, set | frozenset | tuple):
        return sorted(obj) if isinstance(obj, set | frozenset) else list(obj)
    raise TypeError(type(obj).__name__)


def _to_json(body: Mapping[str, Any], *, where: str, indent: int | None = None) -> str:
    try:
        return json.dumps(body, default=_json_default, ensure_ascii=False, indent=indent)
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"{where}: value not JSON-serialisable: {exc}") from None
