"""Graphtec GL-series data-logger CSV (GL220/GL240/GL840 "CSV" export).

Layout (from other people's parsers, see SOURCES.md: no real export was available): a header
block of per-channel amplifier settings, a marker row, then the column row ``NO.,Time,ms,CH1,...``,
a units row (``V``, ``degC``), and one data row per sample. ``Time`` is the clock time
``YYYY/MM/DD hh:mm:ss`` and ``ms`` the milliseconds within that second. Over-range and burn-out
cells (``BURNOUT``, ``+++++++``, ``-------``) and alarm strings become NaN with a quality flag.
The files are UTF-8 or Shift-JIS (``encoding: shift_jis`` in the manifest).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ingest.csv_file import parse_table_columns, read_text
from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, frozen

NAMES_ROW_FIRST_FIELD = "NO."
TIME_COLUMN = "Time"
MS_COLUMN = "ms"
CLOCK_FORMAT = "%Y/%m/%d %H:%M:%S"
# Cells the logger writes instead of a value: burn-out, over-range either way, alarm strings.
FLAG_TOKENS = re.compile(r"BURNOUT|\++|-{2,}|[LH]+|\*+", re.IGNORECASE)


def read_graphtec(path: str | Path, columns: Sequence[str], *, encoding: str = "utf-8") -> RawFile:
    """Read the named channel columns (e.g. ``CH1``) of a Graphtec GL CSV export.

    Returns
    -------
    RawFile
        The requested columns, plus ``Time`` in seconds since the first row (unit ``s``);
        ``start`` is the clock time of the first row; ``flags`` marks token cells.

    Raises
    ------
    DataFormatError
        Naming the file and line: no ``NO.`` row, missing column, bad clock time, text that is
        neither a number nor a logger token.
    """
    return parse_graphtec(read_text(path, encoding), str(path), columns)


def parse_graphtec(text: str, path: str, columns: Sequence[str]) -> RawFile:
    """Parse the text of a Graphtec GL CSV export; see `read_graphtec`."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    names_at = _names_row(lines, path)
    wanted = [c for c in columns if c not in (TIME_COLUMN, MS_COLUMN)]
    # Every cell is kept as text: logger tokens are mapped below, with their line numbers.
    table = parse_table_columns(
        text,
        path,
        [],
        header_rows=names_at,
        units_row=True,
        text_columns=[TIME_COLUMN, MS_COLUMN, *wanted],
    )
    clock = _clock(table.text[TIME_COLUMN], table.text[MS_COLUMN], table.lines, path=path)
    values, flags, units = {}, {}, {}
    for column in wanted:
        values[column], flags[column] = _numbers(
            table.text[column], table.lines, path, column=column
        )
        units[column] = table.units[column].strip('"')
    values[TIME_COLUMN] = frozen((clock - clock[0]) / np.timedelta64(1, "s"))
    units[TIME_COLUMN] = "s"
    start = pd.Timestamp(clock[0]).to_pydatetime()
    meta = {"names_line": names_at + 1, "marker": lines[names_at - 1].strip() if names_at else ""}
    return RawFile(
        path=path,
        columns=values,
        lines=table.lines,
        units=units,
        flags=flags,
        start=start,
        meta=meta,
    )


def _names_row(lines: list[str], path: str) -> int:
    """Index of the ``NO.,Time,ms,...`` row; the units row follows it."""
    for index, line in enumerate(lines):
        first = line.split(",", 1)[0].strip().strip('"').upper()
        if first == NAMES_ROW_FIRST_FIELD:
            if index + 1 >= len(lines):
                break
            return index
    raise DataFormatError(
        path, "no column row starting with 'NO.' (expected a Graphtec GL CSV export)"
    )


def _clock(time: np.ndarray, ms: np.ndarray, lines: np.ndarray, *, path: str) -> np.ndarray:
    """Absolute sample times: the clock column plus the ``ms`` column."""
    stamps = pd.to_datetime(pd.Series(time), format=CLOCK_FORMAT, errors="coerce")
    millis = pd.to_numeric(pd.Series(ms), errors="coerce")
    bad = stamps.isna().to_numpy() | millis.isna().to_numpy()
    if np.any(bad):
        i = int(np.argmax(bad))
        raise DataFormatError(
            path,
            f"expected a clock time '{CLOCK_FORMAT}' and milliseconds, found "
            f"'{time[i]}' and '{ms[i]}'",
            line=int(lines[i]),
            field=TIME_COLUMN,
        )
    return (stamps + pd.to_timedelta(millis, unit="ms")).to_numpy(dtype="datetime64[ns]")


def _numbers(
    tokens: np.ndarray, lines: np.ndarray, path: str, *, column: str
) -> tuple[np.ndarray, np.ndarray]:
    """Numbers of one channel column; logger tokens become NaN and are flagged."""
    text = np.char.strip(np.asarray(tokens, dtype=str))
    flagged = np.array([bool(FLAG_TOKENS.fullmatch(t)) for t in text], dtype=bool)
    numeric = pd.to_numeric(pd.Series(np.where(flagged, "nan", text)), errors="coerce")
    bad = numeric.isna().to_numpy() & ~flagged & (text != "")
    if np.any(bad):
        i = int(np.argmax(bad))
        raise DataFormatError(
            path,
            f"expected a number or a logger token (BURNOUT, +++++++, -------), found '{text[i]}'",
            line=int(lines[i]),
            field=column,
        )
    return frozen(numeric.to_numpy(dtype=np.float64)), frozen(flagged, bool)
