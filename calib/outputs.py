"""The files of a fit (fit.json and report.html) and of a batch (index.html).

Rendering and writing are apart, so a batch worker can render and its coordinator write. Every
file is written atomically (ingest.atomic_file): a reader (a browser, a batch that checks for an
existing report, a crashed run resumed) sees either the old file or the new one, never half.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from calib.errors import CalibError
from calib.report_document import report_document
from calib.report_sessions import read_extras
from calib.result import FitResult
from ingest.atomic_file import atomic_write_text
from reports.document import IndexEntry
from reports.figures import FIGURE_FORMATS
from reports.html import render_index, render_report

FIT_JSON = "fit.json"
REPORT_HTML = "report.html"


def render_fit_report(result: FitResult, *, index_href: str | None = None) -> str:
    """The HTML report of ``result``, with the inputs and flagged samples read back from its
    session folders (calib.report_sessions); ``index_href`` links back to a batch index."""
    document = report_document(result, index_href=index_href, extras=read_extras(result))
    return render_report(document)


@dataclass(frozen=True)
class FitOutputs:
    """The texts of a fit's files: its fit.json and its HTML report."""

    fit_json: str
    report_html: str

    @classmethod
    def of(cls, result: FitResult, *, index_href: str | None = None) -> FitOutputs:
        return cls(result.to_json(), render_fit_report(result, index_href=index_href))


@dataclass(frozen=True)
class FitPaths:
    """Where a fit's files were written."""

    fit_json: Path
    report: Path


def write_fit_outputs(outputs: FitOutputs | FitResult, folder: str | os.PathLike[str]) -> FitPaths:
    """Write FOLDER/fit.json and FOLDER/report.html (rendered first when given a FitResult)."""
    if isinstance(outputs, FitResult):
        outputs = FitOutputs.of(outputs)
    folder = Path(folder)
    fit_json = atomic_write_text(folder / FIT_JSON, outputs.fit_json)
    report = atomic_write_text(folder / REPORT_HTML, outputs.report_html)
    return FitPaths(fit_json, report)


def write_report(result: FitResult, path: str | os.PathLike[str]) -> Path:
    """Render the HTML report of ``result`` and write it to ``path`` (``calib report``)."""
    return atomic_write_text(path, render_fit_report(result))


def write_index(entries: Sequence[IndexEntry], path: str | os.PathLike[str]) -> Path:
    """Render the batch index of ``entries`` and write it to ``path``."""
    return atomic_write_text(path, render_index(entries))


def figure_format(path: Path | None, flag: str) -> str | None:
    """A figure file's format from its suffix (`reports.figures.FIGURE_FORMATS`), None without a
    file; CalibError naming ``flag`` for another suffix (checked before the work starts)."""
    if path is None:
        return None
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FIGURE_FORMATS:
        raise CalibError(
            f"{flag} {path}: expected a name ending in "
            + ", ".join(f".{f}" for f in FIGURE_FORMATS)
        )
    return fmt
