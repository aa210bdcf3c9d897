"""Participant ids, the registry (``participants/participants.csv``) and counterbalanced assignment.

The registry is state, not recorded data: it is rewritten whole and atomically (``replace=True``) on each
change. It is the one place that knows which condition a participant is in; assignment is stable (a
registered participant keeps their condition) and respects each condition's cap.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

from coadapt_study.errors import ParticipantError, RecordingError, shown
from coadapt_study.protocol.study import ConditionConfig, ParticipantIdConfig, id_matches
from coadapt_study.recording.atomic import TEMP_PREFIX, atomic_write_text
from coadapt_study.recording.readers import read_csv_checked, read_manifest
from coadapt_study.recording.recorder import csv_line, utc_now_iso
from coadapt_study.recording.records import MANIFEST_FILE, REGISTRY_COLUMNS, REGISTRY_FILE, REGISTRY_STATUSES

#: Registry statuses (their meanings: records.REGISTRY_STATUSES). Participants in FREED_STATUSES do not
#: count against a condition's cap.
STATUSES: tuple[str, ...] = tuple(REGISTRY_STATUSES)
FREED_STATUSES: frozenset[str] = frozenset({"withdrawn"})


#: The longest participant id, characters: an id names a folder and its lock file (``<id>.lock``), and
#: a file name may have at most 255 bytes; pseudonymous ids are short (P01).
MAX_PARTICIPANT_ID_LENGTH = 64


def validate_participant_id(participant: str, cfg: ParticipantIdConfig) -> str:
    """Return ``participant`` if it has at most :data:`MAX_PARTICIPANT_ID_LENGTH` characters (checked
    first) and the whole id matches ``cfg.pattern`` (on its automaton, :func:`id_matches`: no pattern can
    make the match backtrack); ParticipantError otherwise."""
    if isinstance(participant, str) and len(participant) > MAX_PARTICIPANT_ID_LENGTH:
        raise ParticipantError(
            f"participant id {shown(participant, 20)} has {len(participant)} characters, more than the "
            f"{MAX_PARTICIPANT_ID_LENGTH} an id (a folder name) may have"
        )
    if not isinstance(participant, str) or not id_matches(cfg.pattern, participant):
        raise ParticipantError(
            f"participant id {shown(participant)} does not match the pattern {cfg.pattern}"
        )
    return participant


@dataclass(frozen=True, slots=True)
class RegistryEntry:
    """One row of the registry."""

    participant: str
    condition: str
    status: str  # one of STATUSES
    sessions: int  # sessions started so far
    updated_at: str  # ISO-8601 UTC


class Registry:
    """The participant registry at ``<root>/participants.csv`` (``root`` = the data folder)."""

    def __init__(self, root: str | Path) -> None:
        self.path = Path(root) / REGISTRY_FILE
        self._depth = 0
        self._lock_fd: int | None = None

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold an exclusive lock (``participants.csv.lock``, flock) across a read-modify-write, so that
        parallel sessions (``coadapt simulate --workers N``) never lose each other's updates. Re-entrant."""
        if self._depth == 0:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._lock_fd = os.open(self.path.with_name(self.path.name + ".lock"), os.O_CREAT | os.O_RDWR)
            except OSError as exc:
                raise RecordingError(f"{self.path}: cannot lock the registry: {exc.strerror}") from None
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX)
            self._remove_stale_temps()
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
            if self._depth == 0 and self._lock_fd is not None:
                fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
                os.close(self._lock_fd)
                self._lock_fd = None

    def _remove_stale_temps(self) -> None:
        """Remove temporary files of the registry left by a killed writer. Every writer holds this lock
        while its temporary file exists, so under the lock any such file is stale."""
        for temp in self.path.parent.glob(f"{TEMP_PREFIX}*-{self.path.name}"):
            with contextlib.suppress(FileNotFoundError):
                temp.unlink()

    def entries(self) -> list[RegistryEntry]:
        """All rows in file order (empty when the registry does not exist yet)."""
        dtypes = {**dict.fromkeys(REGISTRY_COLUMNS, "str"), "sessions": "int64"}
        frame = read_csv_checked(self.path, REGISTRY_COLUMNS, dtypes, text_na=False)
        return [
            RegistryEntry(str(p), str(c), str(s), int(n), str(u))
            for p, c, s, n, u in frame[REGISTRY_COLUMNS].itertuples(index=False)
        ]

    def get(self, participant: str) -> RegistryEntry | None:
        """The participant's row, or None if unregistered."""
        return next((e for e in self.entries() if e.participant == participant), None)

    def upsert(self, entry: RegistryEntry) -> None:
        """Insert or replace the participant's row and rewrite the registry atomically."""
        if entry.status not in STATUSES:
            raise ParticipantError(
                f"{self.path}: status {entry.status!r} of {entry.participant} not in {STATUSES}"
            )
        with self.locked():
            self._upsert(entry)

    def _upsert(self, entry: RegistryEntry) -> None:
        rows = [e for e in self.entries() if e.participant != entry.participant]
        rows.append(entry)
        lines = [csv_line(REGISTRY_COLUMNS)]
        lines += [csv_line([e.participant, e.condition, e.status, e.sessions, e.updated_at]) for e in rows]
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise RecordingError(f"{self.path.parent}: cannot create: {exc.strerror}") from None
        atomic_write_text(self.path, "\n".join(lines) + "\n", replace=True)

    def update(
        self, participant: str, *, status: str | None = None, new_session: bool = False
    ) -> RegistryEntry:
        """Change a registered participant's status and/or count a new session; returns the new row."""
        with self.locked():
            return self._update(participant, status, new_session)

    def _update(self, participant: str, status: str | None, new_session: bool) -> RegistryEntry:
        entry = self.get(participant)
        if entry is None:
            raise ParticipantError(f"{self.path}: participant {participant} is not registered")
        entry = replace(
            entry,
            status=entry.status if status is None else status,
            sessions=entry.sessions + int(new_session),
            updated_at=utc_now_iso(),
        )
        self.upsert(entry)
        return entry

    def counts(self) -> dict[str, int]:
        """Participants per condition that count against its cap."""
        counts: dict[str, int] = {}
        for e in self.entries():
            if e.status not in FREED_STATUSES:
                counts[e.condition] = counts.get(e.condition, 0) + 1
        return counts


def choose_condition(
    registry: Registry, conditions: Sequence[ConditionConfig], participant: str, seed: int
) -> ConditionConfig:
    """The condition ``participant`` has or would get, without writing anything (for start-up checks).

    Registered: their condition. New: the least-filled open condition (count / cap), ties broken by a
    permutation of the tied ids seeded with ``seed`` and the number of participants counted so far, so
    each round of assignments is a seeded random order (a permuted-block design for equal caps).
    ParticipantError when every condition is at its cap.
    """
    by_id = {c.id: c for c in conditions}
    entry = registry.get(participant)
    if entry is not None:
        if entry.condition not in by_id:
            raise ParticipantError(
                f"{registry.path}: {participant} is in condition {entry.condition!r}, not in the protocol's "
                f"{sorted(by_id)}"
            )
        return by_id[entry.condition]
    counts = registry.counts()
    open_conditions = [c for c in conditions if counts.get(c.id, 0) < c.cap]
    if not open_conditions:
        filled = ", ".join(f"{c.id} {counts.get(c.id, 0)}/{c.cap}" for c in conditions)
        raise ParticipantError(
            f"cannot assign {participant}: every condition is full ({filled}); raise study.conditions[].cap"
        )
    fill = {c.id: Fraction(counts.get(c.id, 0), c.cap) for c in open_conditions}
    lowest = min(fill.values())
    tied = sorted(cid for cid, f in fill.items() if f == lowest)
    rng = random.Random(f"{seed}:{sum(counts.values())}")
    rng.shuffle(tied)
    return by_id[tied[0]]


def assign_condition(
    registry: Registry, conditions: Sequence[ConditionConfig], participant: str, seed: int
) -> ConditionConfig:
    """Assign (and register, status ``assigned``) a condition; a registered participant keeps theirs."""
    with registry.locked():
        condition = choose_condition(registry, conditions, participant, seed)
        if registry.get(participant) is None:
            registry.upsert(RegistryEntry(participant, condition.id, "assigned", 0, utc_now_iso()))
    return condition


def _status_from_manifest(manifest: dict) -> str:
    """A registry status for a participant known only from their manifest."""
    statuses = {"completed": "completed", "partial": "in_progress"}
    return statuses.get(str(manifest.get("status")), "interrupted")


def reconcile_registry(registry: Registry) -> list[str]:
    """Make the registry agree with the participant folders' manifests (the manifests are the record).

    A participant with a ``manifest.json`` but no registry row (e.g. the registry was deleted) gets a
    row rebuilt from the manifest: its condition, its session count, and a status from the manifest's
    ``status`` (``completed``; ``partial`` -> ``in_progress``; none, i.e. a session that never finished
    -> ``interrupted``). A row whose condition contradicts the manifest is a ParticipantError. Returns
    the ids of the rebuilt rows.
    """
    root = registry.path.parent
    if not root.is_dir() or next(root.glob(f"*/{MANIFEST_FILE}"), None) is None:
        return []  # nothing to reconcile: not even the registry's lock file is written
    rebuilt: list[str] = []
    with registry.locked():
        known = {e.participant: e for e in registry.entries()}
        for manifest_path in sorted(root.glob(f"*/{MANIFEST_FILE}")):
            manifest = read_manifest(manifest_path.parent)
            pid = str(manifest["participant"])
            entry = known.get(pid)
            if entry is not None:
                if entry.condition != str(manifest["condition"]):
                    raise ParticipantError(
                        f"{registry.path}: {pid} is in condition {entry.condition!r} but {manifest_path} "
                        f"says {manifest['condition']!r}; fix the registry"
                    )
                continue
            sessions = int(manifest.get("last_session", manifest["session"]))
            registry.upsert(
                RegistryEntry(
                    pid, str(manifest["condition"]), _status_from_manifest(manifest), sessions, utc_now_iso()
                )
            )
            rebuilt.append(pid)
    return rebuilt
