"""The pieces of a delimited table that both readers of a CSV share.

`ingest.csv_file` (the careful path, every line checked) and `ingest.csv_fast` (pandas' C parser
for a plain numeric table) both use them: the `Table` they return, the split into significant
rows and into text fields, finding the requested columns and the check of a truncated last row.
"""

from __future__ import annotations

import csv
import difflib
import io
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import pandas as pd

from ingest.errors import DataFormatError
from ingest.locators import position_key, position_of

LINE_DTYPE = np.int32  # line numbers up to 2**31: half the memory of int64 for a long file
_PANDAS_FIELDS = re.compile(r"Expected (\d+) fields in line (\d+), saw (\d+)")


@dataclass(frozen=True, kw_only=True)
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


def significant_rows(
    text: str, path: str, header_rows: int, *, comment: str | None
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


def split_rows(
    rows: list[tuple[int, str]], path: str, delimiter: str, *, comment: str | None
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


def check_last_row(
    row: tuple[int, str], delimiter: str, positions: dict[str, int], *, path: str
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


def positional_names(n_fields: int) -> list[str]:
    """The names of the fields of a table without a column-name row: ``position 1``, ..."""
    return [position_key(i) for i in range(1, n_fields + 1)]


# what a lone field must look like to be quoted back as a column name (a line of another kind of
# file, e.g. a system file named by mistake, is not repeated in the message)
COLUMN_NAME = re.compile(r"[\w .,;|\t()\[\]{}%/°+*#-]{1,60}")


def column_positions(
    names: list[str], wanted: list[str], path: str, *, names_line: int
) -> dict[str, int]:
    """Map each wanted column to its 0-based field, or raise naming what is there.

    A column is named by its text in the names row, or as ``position N`` (1-based) by its place.
    """
    by_place = {name: position_of(name) for name in wanted if position_of(name) is not None}
    outside = [name for name, place in by_place.items() if place > len(names)]
    if outside:
        raise DataFormatError(
            path,
            f"expected a column position 1..{len(names)} (the row has {len(names)} fields)",
            line=names_line or None,
            field=outside[0],
        )
    wanted_names = [name for name in wanted if name not in by_place]
    missing = [name for name in wanted_names if name not in names]
    if missing and len(names) == 1 and not COLUMN_NAME.fullmatch(names[0]):
        raise DataFormatError(  # not a names row (another file?): its text is not quoted
            path,
            "the column-name row is one field that does not look like a column name; expected "
            f"a row of column names holding {', '.join(repr(m) for m in missing)} (is this "
            "the table declared?)",
            line=names_line,
            field=missing[0],
        )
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
    positions = {name: by_place[name] - 1 for name in wanted if name in by_place}
    for name in wanted_names:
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
    return {name: positions[name] for name in wanted}
