"""Crash-safe file primitives: write-once atomic files, fsync'd line appends, and the one rule for reading
a recorded file back.

A file written with :func:`atomic_write_bytes` appears complete or not at all: the data go to a temporary
file in the same folder (``.tmp-<random>-<name>``), which is fsync'd, then linked to the target name and
the folder fsync'd. Recorded data are never overwritten: the link fails if the target exists. Only
``replace=True`` swaps an existing file, and it is meant for two files that are state, not data: the
participant registry and the manifest's end-of-session rewrite (the manifest is written once at start;
what happens later is logged in ``events.jsonl``, which stays the authoritative record).

A line appended with :func:`append_line` is committed once its terminating newline is on disk; a crash
can leave at most one partial last line, which the readers skip and the recorder moves aside on resume.

A file written by a callback (a figure's ``savefig``, pandas' ``to_csv``) goes through
:func:`atomic_write_with`, which gives it the same guarantee: a full disk or a crash leaves no partial file.

Every recorded file read back (``events.jsonl``, the CSVs, a manifest, a steps file, a run's summary) goes
through :func:`read_regular_bytes`: the path must name a regular file (a FIFO, a device or a symlink to
``/dev/zero`` is refused without blocking: it is opened non-blocking and checked on the open descriptor),
of at most a bounded size, read whole.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from coadapt_study.errors import RecordingError

#: Prefix of temporary files; a file with this prefix left behind by a crash is an incomplete write.
TEMP_PREFIX = ".tmp-"

#: Largest recorded text file read back, bytes: a session's events.jsonl and CSVs are a few MB; a larger
#: file is not one the recorder wrote.
MAX_RECORDED_BYTES = 256 << 20
#: Largest recorded binary file read back (a steps Parquet file, an exported array), bytes.
MAX_RECORDED_BINARY_BYTES = 1 << 30

#: errno values meaning "this filesystem has no hard links": fall back to a checked rename.
_NO_LINK_ERRNOS = {errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK}


def fsync_dir(folder: str | Path) -> None:
    """fsync a folder so that a created, renamed or removed entry survives a power loss."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # platforms without directory descriptors (Windows)
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(fd)
    finally:
        os.close(fd)


def file_mode() -> int:
    """The mode a plain ``open()`` would give a new file: 0o666 minus the process umask (0o644 under
    umask 022). ``mkstemp`` creates 0o600 files; recorded files get this mode instead."""
    mask = os.umask(0o022)  # the umask can only be read by setting it; restored at once
    os.umask(mask)
    return 0o666 & ~mask


def temp_path_for(target: str | Path) -> Path:
    """A fresh, empty temporary file beside ``target`` that keeps its suffix (SB3 appends .zip otherwise);
    its mode follows the umask (:func:`file_mode`), so the committed file does too."""
    target = Path(target)
    try:
        fd, name = tempfile.mkstemp(dir=target.parent, prefix=TEMP_PREFIX, suffix=f"-{target.name}")
    except OSError as exc:
        raise RecordingError(f"{target.parent}: cannot create a temporary file: {exc.strerror}") from None
    try:
        with contextlib.suppress(OSError, AttributeError):  # fchmod: not on Windows
            os.fchmod(fd, file_mode())
    finally:
        os.close(fd)
    return Path(name)


def commit_file(tmp: str | Path, target: str | Path, *, replace: bool = False) -> Path:
    """Move a complete, fsync'd temporary file to ``target`` atomically and fsync the folder.

    Without ``replace`` the move refuses (RecordingError naming the target) if ``target`` exists; the check
    and the move are one step (a hard link), so a concurrent writer cannot slip in between.
    """
    tmp, target = Path(tmp), Path(target)
    try:
        if replace:
            os.replace(tmp, target)
        else:
            _move_no_replace(tmp, target)
    except FileExistsError:
        _remove_quietly(tmp)
        raise RecordingError(f"{target}: already exists; recorded data are never overwritten") from None
    except OSError as exc:
        _remove_quietly(tmp)
        raise RecordingError(f"{target}: cannot write: {exc.strerror}") from None
    fsync_dir(target.parent)
    return target


def rename_no_replace(src: str | Path, dst: str | Path) -> Path:
    """Rename ``src`` to ``dst``; RecordingError if ``dst`` exists (used to set orphan files aside)."""
    src, dst = Path(src), Path(dst)
    try:
        _move_no_replace(src, dst)
    except FileExistsError:
        raise RecordingError(f"{dst}: already exists; refusing to rename {src.name} onto it") from None
    except OSError as exc:
        raise RecordingError(f"{src}: cannot rename to {dst.name}: {exc.strerror}") from None
    fsync_dir(dst.parent)
    return dst


def atomic_write_bytes(path: str | Path, data: bytes, *, replace: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically; refuse if ``path`` exists unless ``replace``."""
    path = Path(path)
    if not path.parent.is_dir():
        raise RecordingError(f"{path.parent}: folder does not exist (cannot write {path.name})")
    if not replace and path.exists():  # fail before doing any work; commit_file checks again atomically
        raise RecordingError(f"{path}: already exists; recorded data are never overwritten")
    tmp = temp_path_for(path)
    try:
        with open(tmp, "wb") as fh:  # the temporary file's mode (umask) carries over to the target
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        _remove_quietly(tmp)
        raise RecordingError(f"{path}: cannot write: {exc.strerror}") from None
    return commit_file(tmp, path, replace=replace)


def atomic_write_with(path: str | Path, write: Callable[[Path], object], *, replace: bool = False) -> Path:
    """Write ``path`` atomically through ``write(tmp)``, a callback that writes a whole file at the path it
    is given (``fig.savefig``, ``frame.to_csv``): the temporary file is fsync'd and committed as in
    :func:`atomic_write_bytes`; an OSError inside the callback (a full disk) removes it and is a
    RecordingError naming ``path``."""
    path = Path(path)
    if not path.parent.is_dir():
        raise RecordingError(f"{path.parent}: folder does not exist (cannot write {path.name})")
    if not replace and path.exists():
        raise RecordingError(f"{path}: already exists; recorded data are never overwritten")
    tmp = temp_path_for(path)
    try:
        write(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        _remove_quietly(tmp)
        raise RecordingError(f"{path}: cannot write: {exc.strerror or exc}") from None
    except BaseException:
        _remove_quietly(tmp)
        raise
    return commit_file(tmp, path, replace=replace)


def read_regular_bytes(path: str | Path, *, limit: int = MAX_RECORDED_BYTES) -> bytes:
    """The bytes of the regular file ``path`` (symlinks to regular files followed), at most ``limit``.

    Opened non-blocking, then checked on the descriptor, so a FIFO (which would block), a device
    (``/dev/zero`` never ends) or a folder is refused without waiting, and a file swapped in after a check
    cannot slip through.

    Raises:
        RecordingError: one line naming the file: not found, not a regular file, over ``limit``, unreadable.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise RecordingError(f"{path}: not found") from None
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO, device or socket"
            raise RecordingError(f"{path}: is {kind}, not a regular file (recorded files are regular files)")
        if st.st_size > limit:
            raise RecordingError(f"{path}: {st.st_size} bytes, over the {limit}-byte limit of recorded files")
        chunks, size = [], 0
        while chunk := os.read(fd, min(1 << 20, limit + 1 - size)):
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                raise RecordingError(f"{path}: grew past the limit of {limit} bytes while read")
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None
    finally:
        os.close(fd)
    return b"".join(chunks)


def atomic_write_text(path: str | Path, text: str, *, replace: bool = False, encoding: str = "utf-8") -> Path:
    """Text version of :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode(encoding), replace=replace)


def append_line(path: str | Path, line: str, *, header: str | None = None, encoding: str = "utf-8") -> None:
    """Append one line (newline added) and fsync it.

    ``line`` must not contain a line break: one record is one physical line, so a crash can only leave a
    partial *last* line. With ``header`` (a CSV header), a file that does not exist yet is created
    atomically holding the header and this first line.
    """
    path = Path(path)
    for name, text in (("line", line), ("header", header)):
        if text is not None and ("\n" in text or "\r" in text):
            raise RecordingError(f"{path}: {name} to append contains a line break: {text[:60]!r}")
    if header is not None and not path.exists():
        try:
            atomic_write_text(path, f"{header}\n{line}\n", encoding=encoding)
            return
        except RecordingError:
            if not path.exists():  # a real write failure, not a concurrent creation
                raise
    created = not path.exists()
    try:
        with open(path, "ab") as fh:
            fh.write(f"{line}\n".encode(encoding))
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise RecordingError(f"{path}: cannot append: {exc.strerror}") from None
    if created:
        fsync_dir(path.parent)


def _move_no_replace(src: Path, dst: Path) -> None:
    """Rename ``src`` to ``dst``, failing with FileExistsError if ``dst`` exists.

    A hard link is the atomic check-and-move; on filesystems without hard links, a checked rename (racy
    only against a concurrent writer, which a study session does not have).
    """
    try:
        os.link(src, dst)
    except FileExistsError:
        raise
    except OSError as exc:
        if exc.errno not in _NO_LINK_ERRNOS:
            raise
        if dst.exists():
            raise FileExistsError(errno.EEXIST, "exists", str(dst)) from None
        os.rename(src, dst)
        return
    os.unlink(src)


def _remove_quietly(path: Path) -> None:
    with contextlib.suppress(OSError):
        os.unlink(path)
