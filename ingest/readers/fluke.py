"""FlukeView Forms logging export of a Fluke 287/289 multimeter (CSV, ISO-8859-1).

A preamble (instrument, session start/stop, summary), then the record table
``Reading,Sample,,Start Time,Duration,...`` up to a blank line, then a second summary table
that is not read. Each record is one logging interval: ``Sample`` is its value, the unnamed
column after it its unit (``°C``), ``Start Time`` its US clock time ``m/d/yyyy h:mm:ss.s``.
Records are not evenly spaced. The time column ``Start Time`` becomes seconds since the first
record, and ``start`` is the first record's clock time.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ingest.csv_file import parse_table_columns, read_text
from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, parse_clock

NAMES_ROW_START = "Reading,Sample,"
TIME_COLUMN = "Start Time"
VALUE_COLUMN = "Sample"
CLOCK_FORMAT = "%m/%d/%Y %H:%M:%S.%f"


def read_fluke(
    path: str | Path, columns: Sequence[str] = (VALUE_COLUMN,), *, encoding: str = "iso-8859-1"
) -> RawFile:
    """Read the record table of a FlukeView export: ``Sample`` and ``Start Time`` [s].

    Raises
    ------
    DataFormatError
        Naming the file and line: no record table, bad clock time, text in ``Sample``.
    """
    return parse_fluke(read_text(path, encoding), str(path), columns)


def parse_fluke(text: str, path: str, columns: Sequence[str] = (VALUE_COLUMN,)) -> RawFile:
    """Parse the text of a FlukeView export; see `read_fluke`."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    names_at = next((i for i, ln in enumerate(lines) if ln.startswith(NAMES_ROW_START)), None)
    if names_at is None:
        raise DataFormatError(path, f"no record table row starting '{NAMES_ROW_START}'")
    end = next((i for i in range(names_at + 1, len(lines)) if not lines[i].strip()), len(lines))
    wanted = [c for c in columns if c != TIME_COLUMN]
    table = parse_table_columns(
        "\n".join(lines[:end]), path, wanted, header_rows=names_at, text_columns=[TIME_COLUMN]
    )
    seconds, start = parse_clock(
        table.text[TIME_COLUMN], table.lines, path, column=TIME_COLUMN, fmt=CLOCK_FORMAT
    )
    columns_out = {**table.columns, TIME_COLUMN: seconds}
    header = lines[names_at].split(",")
    units = {TIME_COLUMN: "s"}
    first_row = lines[names_at + 1].split(",")
    for name in wanted:
        position = header.index(name)
        if position + 1 < len(header) and not header[position + 1].strip():
            units[name] = first_row[position + 1].strip()  # the unnamed unit column after it
    return RawFile(
        path=path,
        columns=columns_out,
        lines=table.lines,
        units=units,
        start=start,
        meta={"instrument": lines[0].strip()},
    )
