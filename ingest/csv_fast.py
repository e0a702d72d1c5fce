"""Fast path of `ingest.csv_file.read_table_columns` for a plain numeric table.

pandas' C parser reads the file straight to float64. It is used only when the result is
certain to equal the careful path's: no comment character, a '.' decimal mark,
no blank line (it would read as a row of NaN) or whitespace-only line (not a number), so that
row i is file line first + i; every cell a number or a missing token (else pandas raises), and
no row with extra fields. Line ends may be LF, CRLF or CR, as in the careful path. On anything
else it returns None and the careful path parses the file again and reports the line.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from itertools import islice
from pathlib import Path

import numpy as np
import pandas as pd

from ingest.csv_table import (
    Table,
    check_last_row,
    column_positions,
    positional_names,
    significant_rows,
    split_rows,
)
from ingest.errors import DataFormatError

_TAIL_BYTES = 1 << 16  # the last line of a table is far shorter than 64 KiB


def read_numeric_table(
    path: str | Path,
    columns: Sequence[str],
    delimiter: str,
    *,
    header_rows: int,
    units_row: bool,
    encoding: str,
    na_values: Sequence[str],
    names_row: bool = True,
) -> Table | None:
    """The table read by pandas' C parser, or None when the careful path must read it.

    Without a ``names_row`` the first line after ``header_rows`` is data, and its fields are
    named ``position 1``, ``position 2``, ... (it is read twice: once here for its width).
    """
    named_rows = (1 + int(units_row)) if names_row else 1
    head_count = header_rows + named_rows
    last_line = _last_line_if_clean(path)
    if last_line is None:
        return None
    try:
        with open(path, encoding=encoding, newline="") as stream:
            head = "".join(islice(stream, head_count)).removeprefix("\ufeff")
    except (OSError, UnicodeError, LookupError):  # UnicodeError: UTF-16 without a BOM
        return None
    path_text = str(path)
    try:
        rows = significant_rows(head, path_text, header_rows, comment=None)
    except DataFormatError:
        return None  # the careful path says what is wrong with the whole file
    if len(rows) != named_rows or rows[0][0] != header_rows + 1:
        return None
    frame_head = split_rows(rows, path_text, delimiter, comment=None)
    if names_row:
        names = [str(name).strip() for name in frame_head.iloc[0]]
    else:
        names = positional_names(frame_head.shape[1])
        head_count = header_rows  # the line read for its width is the first data row
    positions = column_positions(
        names, list(dict.fromkeys(columns)), path_text, names_line=rows[0][0]
    )
    frame = _read_floats(
        path, delimiter, head_count, n_columns=len(names), encoding=encoding, na_values=na_values
    )
    if frame is None or len(frame) == 0:
        return None
    if _has_blank_row(frame):
        return None
    first = head_count + 1
    check_last_row((first + len(frame) - 1, last_line), delimiter, positions, path=path_text)
    values = _frozen_columns(frame, positions)
    units = {}
    if units_row:
        units = {name: str(frame_head.iat[1, p]).strip() for name, p in positions.items()}
    return Table(columns=values, first_data_line=first, path=path_text, lines=None, units=units)


def _has_blank_row(frame: pd.DataFrame) -> bool:
    """Whether a row is NaN in every field: a blank line, which the careful path skips."""
    blank = np.isnan(frame.iloc[:, 0].to_numpy())
    for position in range(1, frame.shape[1]):
        if not blank.any():
            return False
        blank &= np.isnan(frame.iloc[:, position].to_numpy())
    return bool(blank.any())


def _frozen_columns(frame: pd.DataFrame, positions: dict[str, int]) -> dict[str, np.ndarray]:
    """The requested columns as float64 arrays that are read-only down to their memory.

    When the file holds only requested columns, they are views on pandas' block, which no one
    else holds once the frame is dropped: no copy, and a Trace can keep them as they are.
    Otherwise each is copied out, so that a kept column does not hold the others' memory.
    """
    share = len(positions) == frame.shape[1]
    values = {}
    for name, position in positions.items():
        column = frame.iloc[:, position].to_numpy(dtype=np.float64, copy=not share)
        array = column
        while isinstance(array, np.ndarray):
            array.flags.writeable = False
            array = array.base
        values[name] = column
    return values


def _last_line_if_clean(path: str | Path) -> str | None:
    """The file's last non-empty line (None for an empty file).

    A NUL byte needs no scan: pandas keeps it in the token, float conversion fails, and the
    careful path reports the binary content with its line.
    """
    try:
        with open(path, "rb") as stream:
            size = stream.seek(0, 2)
            stream.seek(max(0, size - _TAIL_BYTES))
            tail = stream.read().rstrip(b"\r\n")
    except OSError:
        return None
    if not tail.strip():
        return None
    return tail.replace(b"\r", b"\n").rsplit(b"\n", 1)[-1].decode("latin-1")


def _read_floats(
    path: str | Path,
    delimiter: str,
    skip: int,
    *,
    n_columns: int,
    encoding: str,
    na_values: Sequence[str],
) -> pd.DataFrame | None:
    try:
        frame = pd.read_csv(
            path,
            sep=delimiter,
            header=None,
            skiprows=skip,
            dtype=np.float64,
            engine="c",
            na_values=["", *[t.strip() for t in na_values]],
            keep_default_na=False,
            encoding=encoding,
            skip_blank_lines=False,
        )
    except (
        ValueError,
        pd.errors.ParserError,
        UnicodeDecodeError,
        OSError,
        io.UnsupportedOperation,
    ):
        return None
    if frame.shape[1] != n_columns:
        return None
    return frame
