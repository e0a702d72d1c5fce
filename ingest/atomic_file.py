"""Atomic output files: a reader sees the old file or the new one, never half of one.

Data go to a temporary file in the target's directory, are flushed and fsynced, then renamed
over the target with ``os.replace`` (atomic on POSIX and Windows within one file system). On any
error, Ctrl-C included, the temporary file is removed and the target is left as it was. Shared
by every writer of the project (reports, MCAP export, track CSV, overlay video).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

# A new file gets this mode (a temporary file is created 0600); an existing one keeps its own.
NEW_FILE_MODE = 0o644


def _fsync_directory(directory: Path) -> None:
    # makes the rename itself durable; POSIX only (a directory cannot be opened on Windows)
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
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        mode = NEW_FILE_MODE
    handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        with open(temporary, "rb+") as stream:
            os.fsync(stream.fileno())
        os.chmod(temporary, mode)
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    _fsync_directory(target.parent)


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
