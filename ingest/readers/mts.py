"""MTS TestSuite text exports (and Instron Bluehill CSV, which has the same shape).

An MTS export starts with a few quoted header lines (``"MTS Start (HH:MM:SS) 09:32:03``,
``"Test Method","3Point_Bending.msm"``), then the column row ``"Time (s)","Load (N)",...``
with the unit in brackets, a blank line and comma-separated data where ``****`` means missing.
Some exports wrap every line in quotes and double the inner quotes
(``"Time (h),""Load (N)"",...`` up to a closing quote); those lines are unwrapped first. Column locators are the full
header text (``Load (N)``); the unit in brackets is kept in ``units``.
"""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Sequence
from pathlib import Path

from ingest.csv_file import parse_table_columns, read_text
from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, from_table

MISSING_TOKENS = ("****",)
_START = re.compile(r"MTS Start \(HH:MM:SS\)\s*(\d{1,2}):(\d{2}):(\d{2})")
_UNIT = re.compile(r"\(([^()]*)\)\s*$")


def read_mts(
    path: str | Path,
    columns: Sequence[str],
    *,
    encoding: str = "utf-8",
    na_values: Sequence[str] = (),
) -> RawFile:
    """Read the named columns (full header text, e.g. ``"Load (N)"``) of an MTS export.

    Raises
    ------
    DataFormatError
        Naming the file and line: no column row, missing column, text in a numeric column.
    """
    return parse_mts(read_text(path, encoding), str(path), columns, na_values=na_values)


def parse_mts(
    text: str, path: str, columns: Sequence[str], *, na_values: Sequence[str] = ()
) -> RawFile:
    """Parse the text of an MTS export; see `read_mts`."""
    lines = [_unwrap(line) for line in text.replace("\r\n", "\n").replace("\r", "\n").split("\n")]
    names_at = _names_row(lines, columns, path)
    table = parse_table_columns(
        "\n".join(lines),
        path,
        columns,
        header_rows=names_at,
        na_values=(*MISSING_TOKENS, *na_values),
    )
    start = None
    for line in lines[:names_at]:
        match = _START.search(line)
        if match:
            start = dt.time(*(int(g) for g in match.groups()))
    raw = from_table(table, start=start, meta={"header": [ln for ln in lines[:names_at] if ln]})
    units = {name: m.group(1) for name in columns if (m := _UNIT.search(name))}
    return RawFile(
        path=raw.path, columns=raw.columns, lines=raw.lines, units=units, start=start, meta=raw.meta
    )


def _unwrap(line: str) -> str:
    """Unwrap a whole line in quotes whose inner quotes are doubled: ``"a,""b"" "`` style."""
    stripped = line.strip()
    if len(stripped) >= 2 and stripped[0] == stripped[-1] == '"':
        inner = stripped[1:-1]
        if '"' not in inner.replace('""', ""):
            return inner.replace('""', '"')
    return line


def _names_row(lines: list[str], columns: Sequence[str], path: str) -> int:
    """Index of the first line that holds the first requested column name as a field."""
    for index, line in enumerate(lines):
        fields = [f.strip().strip('"') for f in line.split(",")]
        if columns and columns[0] in fields:
            return index
    raise DataFormatError(
        path, "no column row holding this column (expected an MTS export)", field=columns[0]
    )
