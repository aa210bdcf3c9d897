"""The constraints file of tested versions: where it is and its sha256, for the session manifest.

``constraints.txt`` pins every distribution of a virtual environment in which the whole test suite
passed (``pip freeze``, less the project itself; torch as ``torch==2.13.0``). The README's commands and
``.ci/run`` install with ``pip install -c constraints.txt ...``, so a study's software can be installed
again as it was. Its one copy is package data, ``coadapt_study/data/constraints.txt`` (the repository
root's ``constraints.txt`` is a symbolic link to it), so an installed, non-editable package still finds
it; each session's ``manifest.json`` records its sha256 as ``constraints_sha256``, or ``"absent"`` when
the installed package does not have it.
"""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path

#: Where the file lives inside the package.
CONSTRAINTS_RESOURCE = ("data", "constraints.txt")
#: The manifest's value when the package has no constraints file.
ABSENT = "absent"


def constraints_path() -> Path | None:
    """The constraints file the installed package ships, or None if it is missing."""
    path = Path(str(resources.files("coadapt_study").joinpath(*CONSTRAINTS_RESOURCE)))
    return path if path.is_file() else None


def constraints_sha256(path: Path | None = None) -> str:
    """Hex sha256 of the constraints file's bytes (the shipped one by default), or :data:`ABSENT`."""
    path = constraints_path() if path is None else path
    if path is None or not path.is_file():
        return ABSENT
    return hashlib.sha256(path.read_bytes()).hexdigest()
