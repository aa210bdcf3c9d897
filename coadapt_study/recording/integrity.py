"""One integrity record for every checkpoint file, checked before any load, and no file read by pickle.

Every file of ``models/`` (the SB3 zip, the ``.state.npz`` random state, the synthetic participant's
state after the training page) is written whole first, then its record ``<file>.sha256`` (JSON: the file's
name, SHA-256 and size in bytes), atomically. The episode's ``episodes.csv`` row comes after both (the
recorder's resume rule), so a completed episode's files always have their records.

:func:`verified_bytes` is the only way a checkpoint file is read: it reads the file once, checks it
against its record and returns the bytes it checked, so the loader loads exactly what was checked.

- A file without a record, or one shorter than its record says that is not a whole archive (its zip
  directory unreadable, a member failing its CRC, or a member it must hold missing: what a cut leaves),
  is a torn checkpoint: :class:`TornCheckpointError`, and the caller falls back to the checkpoint before
  it, saying so.
- Any other mismatch (a whole archive with other bytes, a longer file, a record that is not one) means
  the file is not the one the study wrote: :class:`~coadapt_study.errors.RecordingError` naming it, and
  nothing is loaded.

An SB3 zip keeps some of its attributes cloudpickled; :func:`sb3_load_objects` gives every such entry
without unpickling code (the caller supplies the classes, spaces and schedules; arrays and deques are
read with an unpickler that resolves no other global), so loading a model zip runs nothing from the file.
"""

from __future__ import annotations

import base64
import collections
import hashlib
import io
import json
import pickle
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from coadapt_study.errors import RecordingError
from coadapt_study.recording.atomic import atomic_write_bytes, atomic_write_text
from coadapt_study.recording.records import PICKLED_STATE_GLOB, record_filename

#: The largest checkpoint file read, bytes (a model zip of the paper's 64x64 policy is ~100 kB).
MAX_CHECKPOINT_BYTES = 256 * 1024 * 1024
#: The largest integrity record read, bytes.
MAX_RECORD_BYTES = 4096


class TornCheckpointError(RecordingError):
    """A checkpoint file its write did not finish: no integrity record, or shorter than recorded."""


def record_path(path: Path) -> Path:
    """The integrity record of the checkpoint file ``path``."""
    return path.with_name(record_filename(path.name))


def seal(path: Path) -> Path:
    """Write the integrity record of the whole, committed file ``path`` (once; never replaced)."""
    data = _read_bounded(path, MAX_CHECKPOINT_BYTES)
    body = {"file": path.name, "sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
    return atomic_write_text(record_path(path), json.dumps(body) + "\n")


def write_sealed(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (never over an existing file), then its record."""
    atomic_write_bytes(path, data)
    seal(path)
    return path


def verified_bytes(path: Path) -> bytes:
    """The bytes of checkpoint file ``path``, checked against its integrity record (module docstring)."""
    rec_file = record_path(path)
    if not rec_file.is_file():
        raise TornCheckpointError(
            f"{path.name}: no integrity record {rec_file.name} (its write did not finish)"
        )
    try:
        record = json.loads(_read_bounded(rec_file, MAX_RECORD_BYTES))
        expected, size = record["sha256"], record["bytes"]
        ok = record["file"] == path.name and isinstance(expected, str) and type(size) is int
    except (ValueError, TypeError, KeyError):
        ok = False
    if not ok:
        raise RecordingError(f"{rec_file}: not an integrity record of {path.name}; refusing to load it")
    data = _read_bounded(path, MAX_CHECKPOINT_BYTES)
    if hashlib.sha256(data).hexdigest() == expected and len(data) == size:
        return data
    if len(data) < size and not _whole_archive(path.name, data):
        raise TornCheckpointError(f"{path.name}: cut short ({len(data)} of {size} bytes)")
    raise RecordingError(
        f"{path}: its SHA-256 does not match its integrity record {rec_file.name}; "
        "it is not the file the study wrote, and is not loaded"
    )


#: The members a whole checkpoint archive holds, by suffix: an SB3 zip's ``data`` and policy (its policy
#: members are zips stored uncompressed, so a cut zip can open as the inner one), a state file's JSON.
_MEMBERS = {".zip": ("data", "policy.pth"), ".npz": ("state.json",)}


def _whole_archive(name: str, data: bytes) -> bool:
    """Whether ``data`` is a whole zip archive with the members a checkpoint file ``name`` holds."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            names = set(zf.namelist())
            if zf.testzip() is not None:
                return False
    except (OSError, zipfile.BadZipFile, ValueError, EOFError):
        return False
    required = _MEMBERS.get(Path(name).suffix, ())
    return all(m in names or f"{m}.npy" in names for m in required)


def refuse_pickled_states(models: Path) -> None:
    """RecordingError naming a ``.state.pkl`` in ``models``: that format is never read (pickles run code)."""
    if not models.is_dir():
        return
    old = sorted(models.glob(PICKLED_STATE_GLOB))
    if old:
        raise RecordingError(
            f"{old[0]}: a pickled checkpoint state, a format this version no longer reads (a pickle can run "
            "code); record the participant again with this version"
        )


def _read_bounded(path: Path, limit: int) -> bytes:
    try:
        if not path.is_file():
            raise RecordingError(f"{path}: not a regular file")
        with open(path, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise RecordingError(f"{path}: cannot be read: {exc.strerror}") from None
    if len(data) > limit:
        raise RecordingError(f"{path}: larger than {limit} bytes; not a checkpoint file of this study")
    return data


# --- SB3 model zips ------------------------------------------------------------------------------------

#: The globals a cloudpickled SB3 attribute may name to be read here: NumPy arrays and dtypes (of plain
#: numbers) and deques (SB3's episode-info buffers). Nothing else resolves, so nothing else can run.
_SAFE_GLOBALS = {
    ("numpy._core.numeric", "_frombuffer"),
    ("numpy.core.numeric", "_frombuffer"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
    ("collections", "deque"),
}


class _DataUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) not in _SAFE_GLOBALS:
            raise pickle.UnpicklingError(f"{module}.{name}")
        return super().find_class(module, name)


def _plain(value: Any) -> bool:
    """Numbers, text and containers of them (what an array or deque of SB3's may hold)."""
    if isinstance(value, np.ndarray):
        return not value.dtype.hasobject
    if isinstance(value, dict):
        return all(_plain(k) and _plain(v) for k, v in value.items())
    if isinstance(value, list | tuple | collections.deque):
        return all(_plain(v) for v in value)
    return value is None or isinstance(value, bool | int | float | str | np.generic)


def sb3_load_objects(data: bytes, where: Path, supplied: Mapping[str, Any]) -> dict[str, Any]:
    """The ``custom_objects`` for SB3's ``load`` of the model zip ``data`` (from ``where``): every
    cloudpickled entry of its ``data`` member, from ``supplied`` or read as a plain array or deque, so
    SB3 unpickles none. RecordingError naming the zip and the entry when an entry is anything else."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            entries = json.loads(zf.read("data"))
    except (KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise RecordingError(f"{where}: not a model zip ({type(exc).__name__}: {exc})") from None
    if not isinstance(entries, dict):
        raise RecordingError(f"{where}: its data member is not a JSON object")
    objects: dict[str, Any] = {}
    for key, value in entries.items():
        if not (isinstance(value, dict) and ":serialized:" in value):
            continue
        if key in supplied:
            objects[key] = supplied[key]
            continue
        try:
            obj = _DataUnpickler(io.BytesIO(base64.b64decode(value[":serialized:"]))).load()
        except Exception as exc:  # whatever the bytes hold, they are refused by name
            raise RecordingError(
                f"{where}: its entry {key!r} holds a pickled object other than an array or a deque "
                f"({type(exc).__name__}: {exc}); refusing to load it"
            ) from None
        if not _plain(obj):
            raise RecordingError(f"{where}: its entry {key!r} holds objects, not numbers; not loaded")
        objects[key] = obj
    return objects
