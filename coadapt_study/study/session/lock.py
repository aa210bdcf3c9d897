"""One session per participant at a time: a ``filelock`` lock held for a whole ``coadapt run``.

The lock file is ``<data>/.locks/<ID>.lock`` (outside the participant folder, so that taking it records
nothing before consent). A second session of the same participant is refused at once, in one line; the
lock is released when the session ends, however it ends (the OS drops it if the process dies).
"""

from __future__ import annotations

from pathlib import Path

from filelock import FileLock, Timeout

from coadapt_study.errors import ParticipantError, RecordingError
from coadapt_study.recording.recorder import participant_folder

#: Folder under the data root that holds the per-participant lock files.
LOCKS_DIR = ".locks"


def participant_lock_path(data: str | Path, participant: str) -> Path:
    """``<data>/.locks/<ID>.lock`` (the id is checked like every participant folder name)."""
    participant_folder(data, participant)  # refuses ids that are not plain folder names
    return Path(data) / LOCKS_DIR / f"{participant}.lock"


def _take(path: Path, participant: str) -> FileLock:
    """Take the lock at ``path`` without waiting; ParticipantError when another session holds it."""
    lock = FileLock(path, timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise ParticipantError(
            f"participant {participant} is in a session right now (lock {path}); wait for it to end"
        ) from None
    return lock


def acquire_participant_lock(data: str | Path, participant: str) -> FileLock:
    """Take the participant's lock without waiting; ParticipantError if another session holds it.

    The caller releases it (``lock.release()``, or use it as a context manager). RecordingError when the
    data folder cannot hold the lock file (not creatable, not writable, not a folder).
    """
    path = participant_lock_path(data, participant)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return _take(path, participant)
    except OSError as exc:
        raise RecordingError(f"{path}: cannot take the participant lock: {exc.strerror}") from None


def ensure_not_locked(data: str | Path, participant: str) -> None:
    """Refuse at once (ParticipantError) when another session holds the participant's lock; writes
    nothing. A quick check before the slow start-up work; :func:`acquire_participant_lock` decides."""
    path = participant_lock_path(data, participant)
    if not path.is_file():
        return
    try:
        _take(path, participant).release()
    except OSError:
        return  # not ours to judge here: acquire_participant_lock reports it
