"""Writing reports and batch indexes, atomically (ingest.atomic_file).

A reader (a browser, a batch that checks for an existing report, a crashed run resumed) sees either
the old file or the new one, never half of it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from calib.result import FitResult
from ingest.atomic_file import atomic_write_bytes, atomic_write_text
from reports.html import IndexEntry, render_index, render_report

__all__ = ["atomic_write_bytes", "atomic_write_text", "write_index", "write_report"]


def write_report(result: FitResult, path: str | os.PathLike[str]) -> Path:
    """Render the HTML report of ``result`` and write it atomically to ``path``."""
    return atomic_write_text(path, render_report(result))


def write_index(entries: Sequence[IndexEntry], path: str | os.PathLike[str]) -> Path:
    """Render the batch index of ``entries`` and write it atomically to ``path``."""
    return atomic_write_text(path, render_index(entries))
