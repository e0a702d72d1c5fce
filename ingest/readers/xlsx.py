"""Excel workbooks (``.xlsx``, through pandas + openpyxl), one test per sheet.

MTS and Instron exports saved as workbooks put a few header rows above the column-name row
(``Time (s)``, ``Load (N)``), sometimes a units row or rows such as a lone ``Area`` value, then
the data. A column is located by its header text, by its Excel letter (``I``) when the column has
no header, or as ``position N`` (1-based, A = 1). The sheet rows read are: ``header_rows`` rows
skipped, the column-name row (none when ``names_row`` is False), the units row (``units_row``),
``skip_rows`` rows skipped whatever they hold, then the data. Blank rows are skipped; each data
row keeps its Excel row number for error messages.
"""

from __future__ import annotations

import re
import warnings
import zipfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ingest.errors import DataFormatError
from ingest.locators import letter_position, position_of
from ingest.readers.base import RawFile, frozen

_UNIT = re.compile(r"\(([^()]*)\)\s*$")


def sheet_names(path: str | Path) -> list[str]:
    """The sheet names of a workbook, in order."""
    with _quiet():
        return list(pd.ExcelFile(path, engine="openpyxl").sheet_names)


def read_xlsx(
    path: str | Path,
    columns: Sequence[str],
    *,
    sheet: str | int = 0,
    header_rows: int = 0,
    units_row: bool = False,
    skip_rows: int = 0,
    names_row: bool = True,
) -> RawFile:
    """Read the named columns of one sheet.

    Parameters
    ----------
    sheet : sheet name, or 0-based position.
    header_rows : rows above the column-name row (its Excel row is ``header_rows + 1``).
    units_row : whether the row under the names holds units (``mm``, ``(N)``).
    skip_rows : sheet rows skipped after the names (and units) row, blank or not.
    names_row : False for a sheet without a column-name row (every column by position).

    Raises
    ------
    DataFormatError
        Naming the file, sheet, row and column: not a workbook, unknown sheet, missing
        column, text in a numeric cell.
    """
    path_text = str(path)
    try:
        with _quiet():
            frame = pd.read_excel(path, sheet_name=sheet, header=None, engine="openpyxl")
    except (zipfile.BadZipFile, OSError, ValueError, KeyError) as error:
        available = _safe_sheets(path)
        expected = f"; sheets: {', '.join(available)}" if available else " (expected an .xlsx)"
        raise DataFormatError(
            path_text, f"cannot read sheet {sheet!r}: {error}{expected}"
        ) from None
    if units_row and not names_row:
        raise ValueError("a units row goes under a column-name row; names_row is False")
    named = int(names_row) + int(units_row)
    first = header_rows + named + skip_rows  # 0-based frame row of the first data row
    if first >= len(frame):
        raise DataFormatError(
            path_text, f"sheet '{sheet}' ends before its data (expected from row {first + 1})"
        )
    names = _cells(frame.iloc[header_rows]) if names_row else [""] * frame.shape[1]
    unit_cells = _cells(frame.iloc[header_rows + 1]) if units_row else None
    body = frame.iloc[first:]
    body = body[~body.isna().all(axis=1)]
    excel_rows = body.index.to_numpy(dtype=np.int64) + 1
    values, units = {}, {}
    for column in columns:
        position = _position(column, names, path_text, sheet=sheet, row=header_rows + 1)
        cells = body.iloc[:, position]
        numbers = pd.to_numeric(cells, errors="coerce").to_numpy(dtype=np.float64)
        bad = np.isnan(numbers) & ~cells.isna().to_numpy()
        if np.any(bad):
            i = int(np.argmax(bad))
            raise DataFormatError(
                path_text,
                f"sheet '{sheet}': expected a number, found '{cells.iloc[i]}'",
                line=int(excel_rows[i]),
                field=column,
            )
        values[column] = frozen(numbers)
        if unit_cells is not None and unit_cells[position]:
            units[column] = unit_cells[position].strip("()[]").strip()
        elif match := _UNIT.search(names[position]):
            units[column] = match.group(1)
    return RawFile(
        path=path_text,
        columns=values,
        lines=frozen(excel_rows, np.int64),
        units=units,
        meta={"sheet": sheet},
    )


def _cells(row: pd.Series) -> list[str]:
    return ["" if pd.isna(v) else str(v).strip() for v in row]


def _position(column: str, names: list[str], path: str, *, sheet: object, row: int) -> int:
    """The 0-based column of a header text, an Excel letter or ``position N``."""
    place = position_of(column)
    if place is not None:
        if place > len(names):
            raise DataFormatError(
                path,
                f"sheet '{sheet}': expected a column position 1..{len(names)} "
                f"(the sheet's last column is {len(names)})",
                field=column,
            )
        return place - 1
    if column in names:
        return names.index(column)
    index = letter_position(column)
    if index is not None and index - 1 < len(names):
        return index - 1
    present = ", ".join(f"'{n}'" for n in names if n)
    raise DataFormatError(
        path,
        f"sheet '{sheet}': column not found in row {row}; expected a header "
        f"({present}) or a column letter",
        field=column,
    )


def _safe_sheets(path: str | Path) -> list[str]:
    try:
        return sheet_names(path)
    except (zipfile.BadZipFile, OSError, ValueError, KeyError):
        return []


class _quiet(warnings.catch_warnings):
    """openpyxl warns about unknown Excel extensions it drops on read; they hold no data."""

    def __enter__(self) -> None:
        super().__enter__()
        warnings.filterwarnings("ignore", message="Unknown extension", category=UserWarning)
