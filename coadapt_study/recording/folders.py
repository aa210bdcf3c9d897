"""Output folders given on the command line: created if missing, refused in one line if unusable."""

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
