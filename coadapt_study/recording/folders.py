"""Output folders and files given on the command line: created if missing, refused in one line if unusable
(:func:`check_output_path` checks without creating anything, for a command that may still be refused),
and held by one command at a time (:func:`output_lock`).

An output folder is locked as a session locks a participant (``study/session/lock.py``): a ``filelock`` lock
file ``<parent>/.locks/<name>.lock`` beside the folder, taken without waiting, so a second command writing the
same folder is refused at once in one line instead of interleaving its files with the first's. The lock is
held until the command ends, however it ends (the OS drops it if the process dies). Folders the lock had to
create (the parents of a new ``--out``) are removed again when the command fails and left them empty.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from filelock import FileLock, Timeout

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import TEMP_PREFIX, rename_no_replace
from coadapt_study.recording.records import RUN_CURVE_FILE, RUN_MODEL_FILE, RUN_SUMMARY_FILE, RUN_TRACE_FILE
from coadapt_study.recording.repair import utc_stamp

#: Folder beside an output folder that holds its lock file (the name the participant locks use too).
LOCKS_DIR = ".locks"


def output_folder(path: str | Path, option: str = "--out") -> Path:
    """Create ``path`` (and its parents) if needed and check that it is a writable folder.

    RecordingError naming the option and the path when it is a file, cannot be created, or is not
    writable; returns the path.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise RecordingError(f"{option} {p}: is a file, not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RecordingError(f"{option} {p}: cannot create the folder ({exc.strerror})") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise RecordingError(f"{option} {p}: the folder is not writable")
    return p


def check_output_path(option: str, path: str | Path, suffix: str | None) -> None:
    """RecordingError naming ``option`` unless ``path`` can be written: a file ending in ``suffix``
    (any case), or a folder when ``suffix`` is None; an existing path of the other kind, or a nearest
    existing ancestor that is a file or not writable, is refused."""
    path, folder = Path(path), suffix is None
    if suffix is not None and path.suffix.lower() != suffix:
        raise RecordingError(f"{option} {path}: the file name must end in {suffix}")
    if path.exists() and path.is_dir() != folder:
        kind, wanted = ("a file", "a folder") if folder else ("a folder", "a file")
        raise RecordingError(f"{option} {path}: is {kind}, not {wanted}")
    ancestor = path if folder else path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise RecordingError(f"{option} {path}: {ancestor} is a file, not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise RecordingError(f"{option} {path}: the folder {ancestor} is not writable")


def output_lock_path(path: str | Path) -> Path:
    """``<parent>/.locks/<name>.lock`` for the output folder or file ``path`` (made absolute and normal, so
    two spellings of one folder share a lock)."""
    p = Path(os.path.abspath(path))
    return p.parent / LOCKS_DIR / f"{p.name}.lock"


def _missing_ancestors(path: Path) -> list[Path]:
    """``path`` and its ancestors that do not exist yet, deepest first."""
    missing = []
    while not path.exists() and path != path.parent:
        missing.append(path)
        path = path.parent
    return missing


@contextlib.contextmanager
def output_lock(path: str | Path, option: str = "--out") -> Iterator[Path]:
    """Hold the lock of the output folder (or file) ``path`` for the ``with`` block.

    Raises:
        RecordingError: one line naming ``option`` and ``path`` when another command holds the lock, or the
            lock cannot be taken there (a parent that is a file, read-only, or cannot be created).
    """
    lock_path = output_lock_path(path)
    created = _missing_ancestors(lock_path.parent)
    new_out = not Path(path).exists()
    try:
        lock_path.parent.mkdir(parents=True, exist_ok=True)
        lock = FileLock(lock_path, timeout=0)
        lock.acquire()
    except Timeout:
        raise RecordingError(
            f"{option} {path}: another coadapt command is writing this folder right now (lock {lock_path}); "
            "wait for it to end"
        ) from None
    except OSError as exc:
        _remove_empty(created)
        raise RecordingError(f"{option} {path}: cannot take the output lock: {exc.strerror or exc}") from None
    failed = True
    try:
        yield Path(path)
        failed = False
    finally:
        if failed and new_out:
            _remove_empty([Path(os.path.abspath(path))])
        lock.release()
        if failed and created:
            with contextlib.suppress(OSError):
                lock_path.unlink()
            _remove_empty(created)


def _remove_empty(folders: list[Path]) -> None:
    """Remove each folder of ``folders`` that is empty (deepest first); others stay."""
    for folder in sorted(set(folders), key=lambda f: len(f.parts), reverse=True):
        with contextlib.suppress(OSError):
            folder.rmdir()


#: What a run folder (``coadapt baseline``'s, a retrain's) holds before its summary is written.
RUN_PARTIAL_FILES = (RUN_CURVE_FILE, RUN_MODEL_FILE, RUN_TRACE_FILE)


def set_aside_unfinished_run(folder: str | Path) -> Path | None:
    """A run folder a crash or a full disk left without its ``summary.json`` is renamed (never deleted) to
    ``<name>.incomplete-<stamp>`` so that the same command can run again; returns the new name.

    Only a folder holding nothing but a run's own files (:data:`RUN_PARTIAL_FILES` and temporary files)
    is renamed: a finished run, an empty or missing folder, or a folder with other files is left as it
    is (None), for the run to refuse.
    """
    folder = Path(folder)
    if not folder.is_dir() or (folder / RUN_SUMMARY_FILE).exists():
        return None
    names = [p.name for p in folder.iterdir()]
    if not names or any(n not in RUN_PARTIAL_FILES and not n.startswith(TEMP_PREFIX) for n in names):
        return None
    return rename_no_replace(folder, folder.with_name(f"{folder.name}.incomplete-{utc_stamp()}"))
