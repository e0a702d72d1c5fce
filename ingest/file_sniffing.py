"""Guess a raw file's manifest ``format`` and reading options from its extension and content.

The binary formats go by extension (``.mcap``, ``.tdms``, ``.xlsx``, videos). A text file is
told by the signatures its reader looks for (`ingest.readers`): LabVIEW's ``LabVIEW
Measurement`` first line, FlukeView's ``Reading,Sample,`` record row, Graphtec's ``NO.`` column
row, MTS's ``MTS Start`` / ``Test Method`` header; else it is a delimited table, whose field
separator (tab, ``;``, ``,`` or one space), decimal mark, preamble, column-name row and units
row are read off its lines. A table whose first row is data has no column names: its columns
are 1-based positions. Only reads; `read_guessed` reads every column found with the format's
own reader.
"""

from __future__ import annotations

import re
import warnings
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ingest.csv_file import read_table_columns, read_text
from ingest.errors import DataFormatError
from ingest.readers import fluke, graphtec, lvm, mts
from ingest.readers.base import RawFile, from_table
from ingest.readers.fluke import read_fluke
from ingest.readers.graphtec import read_graphtec
from ingest.readers.lvm import read_lvm
from ingest.readers.mts import read_mts
from ingest.readers.xlsx import read_xlsx, sheet_names
from ingest.units import normalize_unit

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".webm")
EXCEL_SUFFIXES = (".xlsx", ".xlsm")
DELIMITERS = ("\t", ";", ",", " ")  # in this order: a ',' after ';' or tab is a decimal mark
FALLBACK_ENCODING = "iso-8859-1"  # every byte decodes: FlukeView and other Windows exports
DATA_CHECK_ROWS = 5  # rows that must be numbers (after the header) for the data to start there
TAIL_ROWS = 50  # rows from the end (at most half the file) that decide the field separator
MISSING_TOKENS = frozenset({"", "nan", "NaN", "NA", "N/A", "****", "-"})
_NUMBER = re.compile(r"[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?")
_DECIMAL_COMMA = re.compile(r"[+-]?\d*,\d+([eE][+-]?\d+)?")
_MTS_HEADER = re.compile(r'^"?(MTS Start|Test Method)')


@dataclass(frozen=True, kw_only=True)
class FileGuess:
    """A file's guessed format and what its reader needs.

    Parameters
    ----------
    path : the file.
    format : a manifest format (``ingest.sensor_schema.SUPPORTED_FORMATS``).
    options : manifest reading options whose value differs from the default, in manifest
        spelling (``delimiter``, ``decimal``, ``header_rows``, ``units_row``, ``encoding``).
    columns : column locators in file order (header text, or ``"1"``, ``"2"``... without).
    positional : the file has no column names; ``columns`` are 1-based positions.
    reason : what gave the format away, for the report.
    sheets : an xlsx workbook's sheets (the first is read).
    """

    path: Path
    format: str
    options: Mapping[str, object] = field(default_factory=dict)
    columns: tuple[str, ...] = ()
    positional: bool = False
    reason: str = ""
    sheets: tuple[str, ...] = ()


def sniff_file(path: str | Path) -> FileGuess:
    """Guess the format and options of ``path``.

    Raises
    ------
    DataFormatError
        If the file cannot be read, or is text in no layout a reader takes (one line saying
        what was expected).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".mcap", ".tdms"):
        return FileGuess(path=path, format=suffix[1:], reason=f"extension {suffix}")
    if suffix in VIDEO_SUFFIXES:
        return FileGuess(path=path, format="video", reason=f"extension {suffix}")
    if suffix in EXCEL_SUFFIXES:
        return _sniff_xlsx(path)
    text, encoding = _decoded(path)
    options: dict[str, object] = {} if encoding == "utf-8" else {"encoding": encoding}
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if lines[0].startswith(lvm.MAGIC):
        return _lvm_with_header(path, lines, options)
    if any(line.startswith(fluke.NAMES_ROW_START) for line in lines):
        options.pop("encoding", None)  # the fluke reader's default
        return FileGuess(path=path, format="fluke", options=options,
                         columns=(fluke.VALUE_COLUMN, fluke.TIME_COLUMN),
                         reason=f"a record row starting '{fluke.NAMES_ROW_START}' (FlukeView)")  # fmt: skip
    names_at = _graphtec_names(lines)
    if names_at is not None:
        names = [f.strip().strip('"') for f in lines[names_at].split(",")]
        return FileGuess(path=path, format="graphtec-gl", options=options,
                         columns=tuple(n for n in names[1:] if n and n != graphtec.MS_COLUMN),
                         reason="a column row starting 'NO.,Time,ms' (Graphtec GL)")  # fmt: skip
    unwrapped = [mts._unwrap(line) for line in lines]
    if any(_MTS_HEADER.match(line.strip()) for line in unwrapped[:20]):
        layout = table_layout(unwrapped, path=str(path), delimiters=(",",))
        if layout.names is None:
            raise DataFormatError(path, "MTS header without a column row before the data")
        return FileGuess(path=path, format="mts", options=options, columns=layout.names,
                         reason="an MTS TestSuite header ('MTS Start' or 'Test Method')")  # fmt: skip
    layout = table_layout(lines, path=str(path))
    if suffix == ".lvm":
        return _lvm_data_only(path, layout, options)
    fmt = "tsv" if layout.delimiter == "\t" else "csv"
    if layout.delimiter != ("\t" if fmt == "tsv" else ","):
        options["delimiter"] = layout.delimiter
    if layout.decimal != ".":
        options["decimal"] = layout.decimal
    if layout.header_rows:
        options["header_rows"] = layout.header_rows
    if layout.units_row:
        options["units_row"] = True
    named = layout.names is not None
    return FileGuess(
        path=path,
        format=fmt,
        options=options,
        columns=layout.names if named else tuple(str(i + 1) for i in range(layout.fields)),
        positional=not named,
        reason=f"a table separated by {_SEPARATOR_NAMES[layout.delimiter]}"
        + ("" if named else ", without a column-name row"),
    )


_SEPARATOR_NAMES = {"\t": "tabs", ";": "semicolons", ",": "commas", " ": "spaces"}


@dataclass(frozen=True, kw_only=True)
class TableLayout:
    """Where a delimited table's header and data are (line indices 0-based, physical)."""

    delimiter: str
    decimal: str
    fields: int
    names: tuple[str, ...] | None  # None: no column-name row
    header_rows: int  # lines before the column-name row (before the data when there is none)
    units_row: bool
    units: tuple[str, ...] = ()


def table_layout(
    lines: Sequence[str], *, path: str, delimiters: Sequence[str] = DELIMITERS
) -> TableLayout:
    """The layout of a delimited table: separator, decimal mark, names and units rows.

    Raises
    ------
    DataFormatError
        If no separator splits the last rows into the same number (2 or more) of numbers.
    """
    rows = [(i, line) for i, line in enumerate(lines) if line.strip()]
    if not rows:
        raise DataFormatError(path, "file is empty; expected a table")
    tail = [line for _, line in rows[-min(TAIL_ROWS, max(1, len(rows) // 2)) :]]
    for delimiter in delimiters:
        counts = {len(_split(line, delimiter)) for line in tail}
        if len(counts) != 1 or counts == {1}:
            continue
        decimal = "," if delimiter != "," and _has_decimal_comma(tail, delimiter) else "."
        if not all(_numeric_row(_split(line, delimiter), decimal) for line in tail):
            continue
        return _header(rows, delimiter=delimiter, decimal=decimal, fields=counts.pop())
    raise DataFormatError(
        path,
        "expected a table of numbers separated by tabs, ';', ',' or single spaces "
        "(or a LabVIEW, FlukeView, Graphtec or MTS export); no separator splits the last rows "
        "alike",
    )


def _header(
    rows: list[tuple[int, str]], *, delimiter: str, decimal: str, fields: int
) -> TableLayout:
    """Find the data's first row and the names (and units) rows just above it."""
    cells = [_split(line, delimiter) for _, line in rows]
    start = next(
        i
        for i in range(len(rows))
        if all(
            len(c) == fields and _numeric_row(c, decimal) for c in cells[i : i + DATA_CHECK_ROWS]
        )
    )
    above = [i for i in (start - 1, start - 2) if i >= 0 and len(cells[i]) == fields]
    if not above or above[0] != start - 1:
        return TableLayout(delimiter=delimiter, decimal=decimal, fields=fields, names=None,
                           header_rows=rows[start][0], units_row=False)  # fmt: skip
    units_row = (
        len(above) == 2
        and not _numeric_row(cells[start - 2], decimal)
        and any(_unit_like(c) for c in cells[start - 1])
    )
    names_at = start - 2 if units_row else start - 1
    return TableLayout(
        delimiter=delimiter,
        decimal=decimal,
        fields=fields,
        names=tuple(_bare(c) for c in cells[names_at]),
        header_rows=rows[names_at][0],
        units_row=units_row,
        units=tuple(_bare(c) for c in cells[start - 1]) if units_row else (),
    )


def _split(line: str, delimiter: str) -> list[str]:
    return line.strip("\r\n").split(delimiter) if delimiter != " " else line.strip().split(" ")


def _unit_like(cell: str) -> bool:
    """A units-row cell: a unit the table knows, or text in brackets (``(mm)``, ``[N]``)."""
    text = _bare(cell)
    return normalize_unit(text) is not None or (
        len(text) > 2 and text[0] + text[-1] in ("()", "[]")
    )


def _bare(cell: str) -> str:
    return cell.strip().strip('"').strip()


def _is_number(cell: str, decimal: str) -> bool:
    text = _bare(cell)
    if decimal == "." and "," in text:
        return False
    return bool(_NUMBER.fullmatch(text)) or text.lower() in ("nan", "inf", "-inf")


def _numeric_row(cells: Sequence[str], decimal: str) -> bool:
    """Every cell a number or a missing-value token, and at least one a number."""
    numbers = [_is_number(c, decimal) for c in cells]
    return any(numbers) and all(
        n or _bare(c) in MISSING_TOKENS for n, c in zip(numbers, cells, strict=True)
    )


def _has_decimal_comma(lines: Sequence[str], delimiter: str) -> bool:
    return any(
        _DECIMAL_COMMA.fullmatch(_bare(c)) for line in lines for c in _split(line, delimiter)
    )


def _decoded(path: Path) -> tuple[str, str]:
    """The file's text and its encoding: UTF-8, else ISO-8859-1 (which decodes any byte)."""
    try:
        return read_text(path, "utf-8"), "utf-8"
    except DataFormatError as error:
        if "cannot decode" not in error.problem:
            raise
    return read_text(path, FALLBACK_ENCODING), FALLBACK_ENCODING


def _graphtec_names(lines: Sequence[str]) -> int | None:
    for index, line in enumerate(lines):
        fields = [f.strip().strip('"') for f in line.split(",")]
        if fields[0].upper() == graphtec.NAMES_ROW_FIRST_FIELD and graphtec.TIME_COLUMN in fields:
            return index
    return None


def _lvm_with_header(path: Path, lines: list[str], options: dict) -> FileGuess:
    ends = [i for i, line in enumerate(lines) if line.strip().startswith(lvm.END_OF_HEADER)]
    separator = "\t"
    for line in lines[: ends[0] if ends else 0]:
        parts = line.rstrip().split("\t")
        if parts[0].strip() == "Separator" and len(parts) > 1:
            separator = lvm.SEPARATORS.get(parts[1].strip(), "\t")
    names_at = (ends[-1] + 1) if ends else 1
    while names_at < len(lines) and not lines[names_at].strip():
        names_at += 1
    names = [n.strip() for n in lines[names_at].split(separator)] if names_at < len(lines) else []
    first = next((line for line in lines[names_at + 1 :] if line.strip()), "")
    width = len(first.split(separator))  # a names-row cell past the data (LabVIEW's Comment)
    return FileGuess(path=path, format="lvm", options=options,
                     columns=tuple(n for n in names[:width] if n),
                     reason=f"first line '{lvm.MAGIC}'")  # fmt: skip


def _lvm_data_only(path: Path, layout: TableLayout, options: dict) -> FileGuess:
    if layout.delimiter != "\t":
        options["delimiter"] = layout.delimiter
    if layout.decimal != ".":
        options["decimal"] = layout.decimal
    return FileGuess(path=path, format="lvm", options=options,
                     columns=tuple(str(i + 1) for i in range(layout.fields)), positional=True,
                     reason="extension .lvm, data only (no LabVIEW header)")  # fmt: skip


def _sniff_xlsx(path: Path) -> FileGuess:
    try:
        sheets = tuple(sheet_names(path))
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Unknown extension", category=UserWarning)
            frame = pd.read_excel(path, sheet_name=0, header=None, engine="openpyxl")
    except (zipfile.BadZipFile, OSError, ValueError, KeyError) as error:
        raise DataFormatError(path, f"not a readable .xlsx workbook: {error}") from None
    numeric = frame.apply(pd.to_numeric, errors="coerce")
    filled = frame.notna()
    data_rows = np.flatnonzero((numeric.notna() == filled).all(axis=1) & filled.any(axis=1))
    start = int(data_rows[0]) if data_rows.size else len(frame)
    names_at = next((i for i in range(start - 1, -1, -1) if frame.iloc[i].notna().sum() >= 2), None)
    options: dict[str, object] = {}
    if names_at:
        options["header_rows"] = names_at
    header = frame.iloc[names_at] if names_at is not None else None
    columns = []
    for position in range(frame.shape[1]):
        if not numeric.iloc[start:, position].notna().any():
            continue  # an empty column (or only text): nothing to read
        name = (
            None
            if header is None or pd.isna(header.iloc[position])
            else str(header.iloc[position]).strip()
        )
        columns.append(name or _excel_letter(position))
    return FileGuess(path=path, format="xlsx", options=options, columns=tuple(columns),
                     reason=f"extension {path.suffix.lower()}", sheets=sheets)  # fmt: skip


def _excel_letter(position: int) -> str:
    letters = ""
    position += 1
    while position:
        position, rest = divmod(position - 1, 26)
        letters = chr(ord("A") + rest) + letters
    return letters


def read_guessed(guess: FileGuess, columns: Sequence[str] | None = None) -> RawFile:
    """Read ``columns`` (default: all the guess found) with the format's reader.

    Raises
    ------
    DataFormatError
        As the reader (one line naming the file, line and column).
    """
    wanted = list(guess.columns if columns is None else columns)
    o = guess.options
    path = guess.path
    encoding = str(o.get("encoding", "utf-8"))
    if guess.format in ("csv", "tsv"):
        table = read_table_columns(
            path,
            wanted,
            delimiter=str(o.get("delimiter", "\t" if guess.format == "tsv" else ",")),
            decimal=str(o.get("decimal", ".")),
            header_rows=int(o.get("header_rows", 0)),
            units_row=bool(o.get("units_row", False)),
            encoding=encoding,
            names=list(guess.columns) if guess.positional else None,
        )
        return from_table(table)
    if guess.format == "lvm":
        return read_lvm(path, wanted, encoding=encoding, delimiter=str(o.get("delimiter", "\t")),
                        decimal=str(o.get("decimal", ".")))  # fmt: skip
    if guess.format == "mts":
        return read_mts(path, wanted, encoding=encoding)
    if guess.format == "graphtec-gl":
        return read_graphtec(path, wanted, encoding=encoding)
    if guess.format == "fluke":
        return read_fluke(path, wanted, encoding=str(o.get("encoding", FALLBACK_ENCODING)))
    if guess.format == "xlsx":
        return read_xlsx(path, wanted, header_rows=int(o.get("header_rows", 0)))
    raise ValueError(f"read_guessed: no table reader for format '{guess.format}'")
