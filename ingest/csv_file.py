"""Generic CSV/TSV reader: named numeric columns of a delimited text file, with line numbers.

Only reads; the raw file is opened read-only and never changed. Blank lines and lines that
start with the comment character are skipped wherever they are, and every data row keeps the
1-based line number it has in the file, so callers can point at the line of a bad sample.
"""

from __future__ import annotations

import csv
import difflib
import io
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd

from ingest.errors import DataFormatError

LINE_DTYPE = np.int32  # line numbers up to 2**31: half the memory of int64 for a long file
_PANDAS_FIELDS = re.compile(r"Expected (\d+) fields in line (\d+), saw (\d+)")


@dataclass(frozen=True)
class Table:
    """Numeric columns read from one file.

    Parameters
    ----------
    columns : mapping
        Column name -> float64 values (read-only); NaN marks a missing value.
    first_data_line : int
        1-based line number, in the file, of the first data row.
    path : str
        The file the columns were read from.
    lines : numpy.ndarray, optional
        1-based file line of every data row (int32); consecutive from ``first_data_line`` if
        omitted.
    units : mapping, optional
        Column name -> text of the units row, when the file has one.
    text : mapping, optional
        Column name -> the raw text cells (stripped) of columns read as text, e.g. clock times.
    """

    columns: Mapping[str, np.ndarray]
    first_data_line: int
    path: str
    lines: np.ndarray | None = None
    units: Mapping[str, str] = field(default_factory=dict)
    text: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n_rows = len(next(iter(self.columns.values()))) if self.columns else 0
        first = self.first_data_line
        if self.lines is None:
            lines = np.arange(first, first + n_rows, dtype=LINE_DTYPE)
        else:
            lines = np.array(self.lines, dtype=LINE_DTYPE)
        lines.flags.writeable = False
        object.__setattr__(self, "lines", lines)
        object.__setattr__(self, "columns", MappingProxyType(dict(self.columns)))
        object.__setattr__(self, "units", MappingProxyType(dict(self.units)))
        object.__setattr__(self, "text", MappingProxyType(dict(self.text)))

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.columns[column]
        except KeyError:
            raise KeyError(
                f"{self.path}: column '{column}' was not read; read: {', '.join(self.columns)}"
            ) from None

    def __len__(self) -> int:
        return len(self.lines)


def read_table_columns(
    path: str | Path,
    columns: Sequence[str],
    *,
    delimiter: str = ",",
    decimal: str = ".",
    header_rows: int = 0,
    units_row: bool = False,
    encoding: str = "utf-8",
    na_values: Sequence[str] = (),
    comment: str | None = None,
    text_columns: Sequence[str] = (),
    names: Sequence[str] | None = None,
) -> Table:
    """Read the named numeric ``columns`` of a delimited text file.

    Parameters
    ----------
    path : str or Path
        The file; it is only read.
    columns : sequence of str
        Column names as they appear in the column-name row (surrounding spaces ignored).
    delimiter, decimal : str
        Field separator (``"\\t"`` for TSV) and decimal mark (``","`` for e.g. German exports).
    header_rows : int
        Number of lines before the column-name row to skip (logger preambles).
    units_row : bool
        Whether the row right after the names holds units; it is skipped (and kept in ``units``).
    encoding : str
        Text encoding of the file; a leading byte-order mark is ignored.
    na_values : sequence of str
        Tokens that mean "missing" (e.g. ``"NA"``, ``"-9999"``); they and empty cells become NaN.
    comment : str, optional
        Lines starting with this character are skipped; text after it on a line is ignored.
    text_columns : sequence of str
        Columns kept as text (``Table.text``) instead of numbers, e.g. date-time stamps.
    names : sequence of str, optional
        Column names for a file without a column-name row (its first row is data).

    Returns
    -------
    Table
        The columns as float64 arrays, with the file line of every data row.

    Raises
    ------
    DataFormatError
        If the file is empty, binary or undecodable, has no data rows, lacks a requested column,
        has a row with too many fields, or holds text in a requested column.
    """
    if comment is None and not text_columns and names is None and decimal == ".":
        from ingest.csv_fast import read_numeric_table  # imports this module's helpers

        _check_options(delimiter, decimal, header_rows, comment)
        table = read_numeric_table(path, columns, delimiter, header_rows, units_row, encoding,
                                   na_values)  # fmt: skip
        if table is not None:
            return table
    # Anything the fast path does not take, or any problem it met, is parsed (and reported
    # with its line) here.
    return parse_table_columns(
        read_text(path, encoding), str(path), columns, delimiter=delimiter, decimal=decimal,
        header_rows=header_rows, units_row=units_row, na_values=na_values, comment=comment,
        text_columns=text_columns, names=names,
    )  # fmt: skip


def parse_table_columns(
    text: str,
    path: str,
    columns: Sequence[str],
    *,
    delimiter: str = ",",
    decimal: str = ".",
    header_rows: int = 0,
    units_row: bool = False,
    na_values: Sequence[str] = (),
    comment: str | None = None,
    text_columns: Sequence[str] = (),
    names: Sequence[str] | None = None,
) -> Table:
    """Parse the decoded ``text`` of a delimited file; see `read_table_columns`.

    ``path`` only names the source in errors. Line numbers count the lines of ``text``.
    """
    if isinstance(columns, str):
        raise TypeError("columns must be a sequence of column names, not one string")
    _check_options(delimiter, decimal, header_rows, comment)
    path_text = str(path)
    rows = _significant_rows(text, path_text, header_rows, comment)
    if names is not None:
        rows = [(0, delimiter.join(names)), *rows]
    frame = _parse(rows, path_text, delimiter, comment)
    names = [str(name).strip() for name in frame.iloc[0]]
    first = 2 if units_row else 1
    if len(rows) <= first:
        what = "the column-name and units rows" if units_row else "the column-name row"
        raise DataFormatError(path_text, f"no data rows after {what}", line=rows[-1][0])
    wanted = list(dict.fromkeys([*columns, *text_columns]))
    positions = _column_positions(names, wanted, path_text, rows[0][0])
    _check_last_row(rows[-1], delimiter, positions, path_text)
    lines = np.array([number for number, _ in rows[first:]], dtype=LINE_DTYPE)
    values = {}
    units = {}
    text = {}
    for name, position in positions.items():
        tokens = frame.iloc[first:, position].to_numpy(dtype=object)
        if name in text_columns:
            text[name] = np.char.strip(np.asarray(tokens, dtype=str))
        else:
            values[name] = _to_numbers(tokens, lines, path_text, name, decimal, na_values)
        if units_row:
            units[name] = str(frame.iat[1, position]).strip()
    return Table(values, int(lines[0]), path_text, lines, units, text)


def _check_options(delimiter: str, decimal: str, header_rows: int, comment: str | None) -> None:
    """Reject option values no file could satisfy (programming or manifest errors)."""
    if len(delimiter) != 1 or len(decimal) != 1:
        raise ValueError(
            f"delimiter and decimal must be one character, found {delimiter!r}, {decimal!r}"
        )
    if delimiter == decimal:
        raise ValueError(f"delimiter and decimal mark must differ, both are {delimiter!r}")
    if header_rows < 0:
        raise ValueError(f"header_rows must be >= 0, found {header_rows}")
    if comment is not None and len(comment) != 1:
        raise ValueError(f"comment must be one character, found {comment!r}")


def read_text(path: str | Path, encoding: str = "utf-8") -> str:
    """Read and decode the whole file, refusing empty, undecodable and binary content.

    Raises
    ------
    DataFormatError
        If the file cannot be read, is empty, cannot be decoded or holds a NUL byte.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise DataFormatError(path, f"cannot read file: {error.strerror}") from None
    if not data.strip():
        raise DataFormatError(path, "file is empty; expected a column-name row and data rows")
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        raise DataFormatError(
            path,
            f"cannot decode byte 0x{data[error.start]:02x} at offset {error.start} as {encoding}; "
            "expected a text table (binary file, or set the encoding)",
            line=line,
        ) from None
    except LookupError:
        raise DataFormatError(path, f"unknown text encoding '{encoding}'") from None
    except UnicodeError as error:  # a codec's own check, e.g. a UTF-16 stream without a BOM
        raise DataFormatError(path, f"cannot decode as {encoding} ({error}); expected a text "
                              "table (binary file, or set the encoding)") from None  # fmt: skip
    text = text.removeprefix("\ufeff")  # byte-order mark written by spreadsheet exports
    nul = text.find("\x00")
    if nul >= 0:
        line = text.count("\n", 0, nul) + 1
        raise DataFormatError(
            path, "found a NUL character; expected a text table, found binary data", line=line
        )
    return text


def _significant_rows(
    text: str, path: str, header_rows: int, comment: str | None
) -> list[tuple[int, str]]:
    """Return ``(line number, text)`` of the names row and every data row after the preamble."""
    physical = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    rows = []
    for number, line in enumerate(physical[header_rows:], start=header_rows + 1):
        stripped = line.strip()
        if not stripped or (comment is not None and stripped.startswith(comment)):
            continue
        rows.append((number, line))
    if not rows:
        raise DataFormatError(
            path,
            f"file ends before the column-name row (expected after {header_rows} header lines)",
        )
    return rows


def _parse(
    rows: list[tuple[int, str]], path: str, delimiter: str, comment: str | None
) -> pd.DataFrame:
    """Split the rows into fields with pandas, every cell kept as text."""
    buffer = io.StringIO("\n".join(line for _, line in rows))
    try:
        frame = pd.read_csv(
            buffer,
            sep=delimiter,
            header=None,
            dtype=str,
            na_filter=False,
            skip_blank_lines=False,
            comment=comment,
            skipinitialspace=True,
            engine="c",
        )
    except pd.errors.ParserError as error:
        match = _PANDAS_FIELDS.search(str(error))
        if match is None:
            raise DataFormatError(path, f"cannot split into fields: {error}") from None
        expected, index, found = (int(g) for g in match.groups())
        raise DataFormatError(
            path,
            f"row has {found} fields, but the column-name row (line {rows[0][0]}) has {expected}"
            if rows[0][0]
            else f"row has {found} fields, expected {expected} (two rows joined?)",
            line=rows[index - 1][0],
        ) from None
    if len(frame) != len(rows):
        # Only a quoted field spanning lines changes the row count; line numbers would be lost.
        raise DataFormatError(
            path, "a quoted field spans several lines; expected one table row per line"
        )
    return frame


def _check_last_row(
    row: tuple[int, str], delimiter: str, positions: dict[str, int], path: str
) -> None:
    """A last row that stops before a requested column is a truncated file, not missing data."""
    fields = next(csv.reader([row[1]], delimiter=delimiter, skipinitialspace=True), [])
    short = [name for name, position in positions.items() if position >= len(fields)]
    if short:
        raise DataFormatError(
            path,
            f"row ends after {len(fields)} fields, before column '{short[0]}'; expected a "
            "complete row (truncated file?)",
            line=row[0],
        )


def _column_positions(
    names: list[str], wanted: list[str], path: str, names_line: int
) -> dict[str, int]:
    """Map each wanted column to its position in the names row, or raise naming what is there."""
    missing = [name for name in wanted if name not in names]
    if missing:
        present = ", ".join(f"'{name}'" for name in names)
        hint = difflib.get_close_matches(missing[0], names, n=1)
        problem = (
            f"column{'s' if len(missing) > 1 else ''} {', '.join(repr(m) for m in missing)} not "
            f"found in the column-name row; columns present: {present}"
        )
        if hint:
            problem += f" (did you mean '{hint[0]}'?)"
        elif len(names) == 1 and any(mark in names[0] for mark in ",;\t|"):
            problem += " (one field only: wrong delimiter?)"
        raise DataFormatError(path, problem, line=names_line, field=missing[0])
    positions = {}
    for name in wanted:
        found = [i for i, candidate in enumerate(names) if candidate == name]
        if len(found) > 1:
            places = ", ".join(str(i + 1) for i in found)
            raise DataFormatError(
                path,
                f"column name appears {len(found)} times (fields {places}); expected once",
                line=names_line,
                field=name,
            )
        positions[name] = found[0]
    return positions


def _to_numbers(
    tokens: np.ndarray,
    lines: np.ndarray,
    path: str,
    column: str,
    decimal: str,
    na_values: Sequence[str],
) -> np.ndarray:
    """Convert one column's text cells to float64; missing tokens become NaN."""
    text = np.char.strip(np.asarray(tokens, dtype=str))
    missing = (text == "") | np.isin(text, [token.strip() for token in na_values])
    if decimal != ".":
        # With a decimal comma a '.' is a thousands separator or an error, never a decimal mark.
        dotted = ~missing & (np.char.find(text, ".") >= 0)
        if np.any(dotted):
            i = int(np.argmax(dotted))
            raise DataFormatError(
                path,
                f"expected a number with decimal mark '{decimal}', found '{text[i]}'",
                line=int(lines[i]),
                field=column,
            )
        text = np.char.replace(text, decimal, ".")
    text = np.where(missing, "nan", text)
    try:
        values = text.astype(np.float64)
    except ValueError:
        for i, token in enumerate(text):
            try:
                float(token)
            except ValueError:
                raise DataFormatError(
                    path,
                    f"expected a number, found '{tokens[i].strip()}'",
                    line=int(lines[i]),
                    field=column,
                ) from None
        raise DataFormatError(path, "expected numbers", field=column) from None
    values.flags.writeable = False
    return values
