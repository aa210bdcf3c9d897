"""Output folders and files given on the command line: created if missing, refused in one line if unusable
(:func:`check_output_path` checks without creating anything, for a command that may still be refused)."""

from __future__ import annotations

import os
from pathlib import Path

from coadapt_study.errors import RecordingError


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
