"""Atomic output files: a reader sees the old file or the new one, never half of one.

Data go to a temporary file in the target's directory, are flushed and fsynced, then renamed
over the target with ``os.replace`` (atomic on POSIX and Windows within one file system). On any
error, Ctrl-C included, the temporary file is removed and the target is left as it was. Shared
by every writer of the project (reports, MCAP export, track CSV, overlay video).

An existing file at the target is replaced (that is the atomic rename); an existing folder there,
a file where a parent folder should be, or a folder that refuses new files is an
``OutputPathError`` naming the path. ``check_output_file`` and ``check_output_folder`` say so
before a command starts its work, so a long fit does not end on an unwritable ``--out``.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ingest.errors import OutputPathError

# A new file gets this mode (a temporary file is created 0600); an existing one keeps its own.
NEW_FILE_MODE = 0o644


IS_A_FOLDER = "is a folder; expected a file name (an existing file is replaced)"
IS_A_FILE = "is a file; expected a folder (an existing folder is written into)"


def _nearest_existing(path: Path) -> Path:
    """PATH itself or its nearest existing ancestor (the folder a write would create things in)."""
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _cannot_write(target: Path, folder: Path, error: OSError | None) -> OutputPathError:
    """The error for TARGET, to be written in FOLDER (created if missing), that failed."""
    base = _nearest_existing(folder)
    if not base.is_dir():
        return OutputPathError(target, f"cannot be created: {base} is a file, not a folder")
    reason = error.strerror if error is not None and error.strerror else str(error)
    return OutputPathError(target, f"cannot write in folder {base}: {reason}")


def _check_can_create_in(folder: Path, target: Path) -> None:
    """Refuse TARGET when the nearest existing folder at or above FOLDER is a file or refuses
    new files. A probe file is created and removed there: permission bits do not tell (root,
    ACLs, read-only mounts), trying does."""
    base = _nearest_existing(folder)
    if not base.is_dir():
        raise _cannot_write(target, folder, None)
    try:
        handle, probe = tempfile.mkstemp(prefix=".smacal-probe.", dir=base)
    except OSError as error:
        raise _cannot_write(target, folder, error) from None
    os.close(handle)
    os.unlink(probe)


def check_output_file(path: str | os.PathLike[str]) -> Path:
    """Refuse, before any work, a file output that cannot be written: an existing folder at
    PATH, a file where one of its folders should be, or a folder that refuses new files. An
    existing file is fine: it is replaced atomically."""
    target = Path(path)
    if target.is_dir():
        raise OutputPathError(target, IS_A_FOLDER)
    _check_can_create_in(target.parent, target)
    return target


def check_output_folder(path: str | os.PathLike[str]) -> Path:
    """Refuse, before any work, a folder output that cannot be written: an existing file at
    PATH, or a folder (PATH or the nearest existing one above it) that refuses new files."""
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise OutputPathError(target, IS_A_FILE)
    _check_can_create_in(target, target)
    return target


def fsync_directory(directory: Path) -> None:
    """Make a rename or link in ``directory`` durable (POSIX only: a directory cannot be
    opened on Windows)."""
    if os.name != "posix":
        return
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    The caller writes the complete file to the yielded path (and closes it). The parent
    directory is created if missing. ``suffix`` lets writers that choose a format by extension
    (e.g. a video writer) see the right one.
    """
    target = Path(path)
    if target.is_dir():
        raise OutputPathError(target, IS_A_FOLDER)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    except OSError as error:
        raise _cannot_write(target, target.parent, error) from None
    os.close(handle)
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        mode = NEW_FILE_MODE
    temporary = Path(name)
    try:
        yield temporary
        with open(temporary, "rb+") as stream:
            os.fsync(stream.fileno())
        os.chmod(temporary, mode)
        try:
            os.replace(temporary, target)
        except IsADirectoryError:  # a folder made at the target meanwhile: bad input
            raise OutputPathError(target, IS_A_FOLDER) from None
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    fsync_directory(target.parent)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, creating the parent directory if missing."""
    with atomic_output(path) as temporary:
        temporary.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` as UTF-8 to ``path`` atomically.

    The text is encoded before any file is created, so an encoding error leaves nothing behind.
    """
    return atomic_write_bytes(path, text.encode("utf-8"))
