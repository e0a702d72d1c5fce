"""Excel workbooks (``.xlsx``, through pandas + openpyxl), one test per sheet.

MTS and Instron exports saved as workbooks put a few header rows above the column-name row
(``Time (s)``, ``Load (N)``), sometimes a blank row, then the data. A column is located by
its header text, or by its Excel letter (``I``) when the column has no header. Blank rows are
skipped; each data row keeps its Excel row number for error messages.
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
from ingest.readers.base import RawFile, frozen

_LETTERS = re.compile(r"[A-Z]{1,3}")
_UNIT = re.compile(r"\(([^()]*)\)\s*$")


def sheet_names(path: str | Path) -> list[str]:
    """The sheet names of a workbook, in order."""
    with _quiet():
        return list(pd.ExcelFile(path, engine="openpyxl").sheet_names)


def read_xlsx(
    path: str | Path, columns: Sequence[str], *, sheet: str | int = 0, header_rows: int = 0
) -> RawFile:
    """Read the named columns of one sheet.

    Parameters
    ----------
    sheet : sheet name, or 0-based position.
    header_rows : rows above the column-name row (its Excel row is ``header_rows + 1``).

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
    if header_rows >= len(frame):
        raise DataFormatError(path_text, f"sheet {sheet!r} ends before row {header_rows + 1}")
    names = ["" if pd.isna(v) else str(v).strip() for v in frame.iloc[header_rows]]
    body = frame.iloc[header_rows + 1 :]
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
        if match := _UNIT.search(names[position]):
            units[column] = match.group(1)
    return RawFile(
        path=path_text,
        columns=values,
        lines=frozen(excel_rows, np.int64),
        units=units,
        meta={"sheet": sheet},
    )


def _position(column: str, names: list[str], path: str, *, sheet: object, row: int) -> int:
    if column in names:
        return names.index(column)
    if _LETTERS.fullmatch(column):
        index = 0
        for letter in column:
            index = index * 26 + ord(letter) - ord("A") + 1
        if index - 1 < len(names):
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
