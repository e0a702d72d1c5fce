"""Atomic file writes, and writing reports and batch indexes with them.

A reader (a browser, a batch that checks for an existing report, a crashed run resumed) sees either
the old file or the new one, never half of it: data goes to a temporary file in the target's
directory, is flushed and fsynced, then renamed over the target with ``os.replace`` (atomic on
POSIX and Windows within one file system).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Sequence
from pathlib import Path

from calib.result import FitResult
from reports.html import IndexEntry, render_index, render_report

#: Mode of a newly created file (a temporary file is created 0600; a report should be readable).
#: An existing file keeps its mode.
NEW_FILE_MODE = 0o644


def _fsync_directory(directory: Path) -> None:
    # Make the rename itself durable; POSIX only (a directory cannot be opened on Windows).
    if os.name != "posix":
        return
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, creating the parent directory if missing.

    Parameters
    ----------
    path : the target file; an existing file is replaced as a whole.
    data : the complete new content.

    Returns
    -------
    Path
        The target path.

    Raises
    ------
    OSError
        When the directory cannot be created or the file cannot be written; the target is then
        left as it was and the temporary file is removed.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        mode = NEW_FILE_MODE
    temporary = tempfile.NamedTemporaryFile(
        dir=target.parent, prefix=f".{target.name}.", suffix=".tmp", delete=False
    )
    try:
        with temporary:
            temporary.write(data)
            temporary.flush()
            os.fsync(temporary.fileno())
        os.chmod(temporary.name, mode)
        os.replace(temporary.name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary.name)
        raise
    _fsync_directory(target.parent)
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` as UTF-8 to ``path`` atomically (see ``atomic_write_bytes``).

    The text is encoded before any file is created, so an encoding error leaves nothing behind.
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_report(result: FitResult, path: str | os.PathLike[str]) -> Path:
    """Render the HTML report of ``result`` and write it atomically to ``path``."""
    return atomic_write_text(path, render_report(result))


def write_index(entries: Sequence[IndexEntry], path: str | os.PathLike[str]) -> Path:
    """Render the batch index of ``entries`` and write it atomically to ``path``."""
    return atomic_write_text(path, render_index(entries))
