"""Repairing what a crash left in a participant folder, for the recorder (:mod:`.recorder`) and the session.

A crash leaves at most: a partial last line of an append-only file (moved to a ``.truncated-<stamp>``
sidecar), temporary files of incomplete atomic writes (removed), files of an episode that has no
``episodes.csv`` row (renamed ``.orphan-<stamp>``: never deleted), a torn checkpoint (recognised and passed
over), and, when it hit a session's start, a folder holding nothing but empty subfolders and temporary
files (cleared). Nothing recorded is ever deleted.
"""

from __future__ import annotations

import os
import zipfile
from datetime import UTC, datetime
from pathlib import Path

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import TEMP_PREFIX, atomic_write_bytes, fsync_dir, rename_no_replace
from coadapt_study.recording.records import (
    CHECKPOINT_PHASE,
    EPISODES_FILE,
    EVENTS_FILE,
    MANIFEST_FILE,
    MODELS_DIR,
    QUESTIONNAIRES_FILE,
    STEPS_DIR,
    committed_text,
    parse_model_filename,
    parse_steps_filename,
)
from coadapt_study.recording.state_codec import decode_state

#: The files a session appends to line by line (a crash can cut their last line).
APPEND_ONLY_FILES: tuple[str, ...] = (EVENTS_FILE, EPISODES_FILE, QUESTIONNAIRES_FILE)


def utc_stamp() -> str:
    """Current time for file names, e.g. ``20250301T140207Z``."""
    return datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")


def interrupted_create(folder: Path) -> bool:
    """Whether ``folder`` holds only what a :meth:`ParticipantRecorder.create` killed before its manifest
    was written leaves: the empty ``steps/`` and ``models/`` folders and temporary files, no data."""
    if not folder.is_dir() or (folder / MANIFEST_FILE).exists():
        return False
    for entry in folder.iterdir():
        if entry.name in (STEPS_DIR, MODELS_DIR) and entry.is_dir() and not entry.is_symlink():
            if any(not child.name.startswith(TEMP_PREFIX) for child in entry.iterdir()):
                return False
        elif not entry.name.startswith(TEMP_PREFIX) or not entry.is_file():
            return False
    return True


def clear_interrupted_create(folder: Path) -> None:
    """Remove what an interrupted create left in ``folder`` (see :func:`interrupted_create`: no data), so
    the participant can start; a folder holding anything else is left as it is."""
    if not interrupted_create(folder):
        return
    try:
        for sub in (folder / STEPS_DIR, folder / MODELS_DIR, folder):
            if sub.is_dir():
                for temp in sub.glob(f"{TEMP_PREFIX}*"):
                    temp.unlink()
        for sub in (folder / STEPS_DIR, folder / MODELS_DIR):
            if sub.is_dir():
                sub.rmdir()
        folder.rmdir()
    except OSError as exc:
        raise RecordingError(f"{folder}: cannot clear an interrupted start: {exc.strerror}") from None
    fsync_dir(folder.parent)


def move_partial_tails(folder: Path) -> list[Path]:
    """Cut a partial last line off each append-only file of ``folder``, keeping its bytes in a sidecar
    file ``<file>.truncated-<UTC stamp>``; returns the sidecars."""
    sidecars = []
    for name in APPEND_ONLY_FILES:
        path = folder / name
        if not path.exists():
            continue
        text, tail = committed_text(path)
        if not tail:
            continue
        sidecar = atomic_write_bytes(path.with_name(f"{name}.truncated-{utc_stamp()}"), tail.encode())
        try:
            os.truncate(path, len(text.encode("utf-8")))
            with open(path, "rb+") as fh:
                os.fsync(fh.fileno())
        except OSError as exc:
            raise RecordingError(f"{path}: cannot cut its partial last line: {exc.strerror}") from None
        sidecars.append(sidecar)
    return sidecars


def remove_temp_files(folder: Path) -> list[Path]:
    """Remove the temporary files of incomplete atomic writes in ``folder`` and its steps and models
    folders (the caller holds the participant's lock, so no writer is running); returns them."""
    removed = []
    for sub in (folder, folder / STEPS_DIR, folder / MODELS_DIR):
        for temp in sorted(sub.glob(f"{TEMP_PREFIX}*")):
            temp.unlink()
            removed.append(temp)
    return removed


def rename_orphans(folder: Path, completed: set[tuple[int, str, int]]) -> list[tuple[Path, Path]]:
    """Rename the steps and checkpoint files of episodes not in ``completed`` (no episodes.csv row) to
    ``<name>.orphan-<UTC stamp>``; returns (original, renamed) pairs."""
    orphans = []
    stamp = utc_stamp()
    for path in sorted((folder / STEPS_DIR).glob("*.parquet")):
        key = parse_steps_filename(path.name)
        if key is not None and key not in completed:
            orphans.append((path, set_aside(path, stamp)))
    for path in sorted((folder / MODELS_DIR).iterdir()):
        parsed = parse_model_filename(path.name)
        if parsed is not None and (parsed[0], CHECKPOINT_PHASE, parsed[1]) not in completed:
            orphans.append((path, set_aside(path, stamp)))
    return orphans


def set_aside(path: Path, stamp: str) -> Path:
    """Rename ``path`` to ``<name>.orphan-<stamp>`` (a numbered variant if taken), never overwriting."""
    target = path.with_name(f"{path.name}.orphan-{stamp}")
    n = 1
    while target.exists():
        n += 1
        target = path.with_name(f"{path.name}.orphan-{stamp}-{n}")
    return rename_no_replace(path, target)


#: Members every checkpoint zip holds (stable-baselines3's ``save``: the JSON ``data`` and the policy's
#: state). The policy members are themselves zip archives stored uncompressed, so a checkpoint cut in
#: the middle can still open as "a zip" (the inner archive's directory): their absence gives it away.
CHECKPOINT_MEMBERS: tuple[str, ...] = ("data", "policy.pth")


def torn_reason(model: Path, state: Path | None) -> str | None:
    """Why a checkpoint's files are not whole in form (a torn zip, a state file that does not decode), or
    None when they are. Read only as data (no pickle); the integrity record (:mod:`.integrity`) is what
    a loader checks, this tells what a cut left."""
    try:
        with zipfile.ZipFile(model) as zf:
            names = set(zf.namelist())
            bad = zf.testzip()
        missing = [m for m in CHECKPOINT_MEMBERS if m not in names]
        if missing:
            return f"{model.name}: lacks {', '.join(missing)} (cut short)"
        if bad is not None:
            return f"{model.name}: member {bad} fails its CRC check"
    except (OSError, zipfile.BadZipFile) as exc:
        return f"{model.name}: not a whole zip ({exc})"
    if state is not None:
        try:
            decode_state(state.read_bytes(), state.name)
        except (OSError, RecordingError) as exc:
            return f"{state.name}: does not decode ({exc})"
    return None
