"""Generic CSV/TSV reader: named numeric columns of a delimited text file, with line numbers.

Only reads; the raw file is opened read-only and never changed. Blank lines and lines that
start with the comment character are skipped wherever they are, and every data row keeps the
1-based line number it has in the file, so callers can point at the line of a bad sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ingest.csv_fast import read_numeric_table
from ingest.csv_table import (
    LINE_DTYPE,
    Table,
    check_last_row,
    column_positions,
    positional_names,
    significant_rows,
    split_rows,
)
from ingest.errors import DataFormatError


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
    names_row: bool = True,
) -> Table:
    """Read the named numeric ``columns`` of a delimited text file.

    Parameters
    ----------
    path : str or Path
        The file; it is only read.
    columns : sequence of str
        Column names as they appear in the column-name row (surrounding spaces ignored), or
        ``position N`` for the N-th field (1-based, `ingest.locators.position_key`).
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
    names_row : bool
        False for a file without a column-name row whose columns are all named by position:
        the first line after ``header_rows`` is data.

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
    if units_row and not names_row:
        raise ValueError("a units row goes under a column-name row; names_row is False")
    if comment is None and not text_columns and names is None and decimal == ".":
        _check_options(delimiter, decimal, header_rows, comment=comment)
        table = read_numeric_table(
            path,
            columns,
            delimiter,
            header_rows=header_rows,
            units_row=units_row,
            encoding=encoding,
            na_values=na_values,
            names_row=names_row,
        )
        if table is not None:
            return table
    # Anything the fast path does not take, or any problem it met, is parsed (and reported
    # with its line) here.
    return parse_table_columns(
        read_text(path, encoding),
        str(path),
        columns,
        delimiter=delimiter,
        decimal=decimal,
        header_rows=header_rows,
        units_row=units_row,
        na_values=na_values,
        comment=comment,
        text_columns=text_columns,
        names=names,
        names_row=names_row,
    )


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
    names_row: bool = True,
) -> Table:
    """Parse the decoded ``text`` of a delimited file; see `read_table_columns`.

    ``path`` only names the source in errors. Line numbers count the lines of ``text``.
    """
    if isinstance(columns, str):
        raise TypeError("columns must be a sequence of column names, not one string")
    _check_options(delimiter, decimal, header_rows, comment=comment)
    if units_row and not names_row:
        raise ValueError("a units row goes under a column-name row; names_row is False")
    path_text = str(path)
    rows = significant_rows(text, path_text, header_rows, comment=comment)
    if names is not None:
        rows = [(0, delimiter.join(names)), *rows]
    frame = split_rows(rows, path_text, delimiter, comment=comment)
    if names_row:
        names = [str(name).strip() for name in frame.iloc[0]]
        first = 2 if units_row else 1
    else:
        names, first = positional_names(frame.shape[1]), 0
    if len(rows) <= first:
        what = "the column-name and units rows" if units_row else "the column-name row"
        raise DataFormatError(path_text, f"no data rows after {what}", line=rows[-1][0])
    wanted = list(dict.fromkeys([*columns, *text_columns]))
    positions = column_positions(names, wanted, path_text, names_line=rows[0][0])
    check_last_row(rows[-1], delimiter, positions, path=path_text)
    lines = np.array([number for number, _ in rows[first:]], dtype=LINE_DTYPE)
    values = {}
    units = {}
    text = {}
    for name, position in positions.items():
        tokens = frame.iloc[first:, position].to_numpy(dtype=object)
        if name in text_columns:
            text[name] = np.char.strip(np.asarray(tokens, dtype=str))
        else:
            values[name] = _to_numbers(
                tokens, lines, path_text, column=name, decimal=decimal, na_values=na_values
            )
        if units_row:
            units[name] = str(frame.iat[1, position]).strip()
    return Table(
        columns=values,
        first_data_line=int(lines[0]),
        path=path_text,
        lines=lines,
        units=units,
        text=text,
    )


def _check_options(delimiter: str, decimal: str, header_rows: int, *, comment: str | None) -> None:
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
        raise DataFormatError(
            path,
            f"cannot decode as {encoding} ({error}); expected a text "
            "table (binary file, or set the encoding)",
        ) from None
    text = text.removeprefix("\ufeff")  # byte-order mark written by spreadsheet exports
    nul = text.find("\x00")
    if nul >= 0:
        line = text.count("\n", 0, nul) + 1
        raise DataFormatError(
            path, "found a NUL character; expected a text table, found binary data", line=line
        )
    return text


def _to_numbers(
    tokens: np.ndarray,
    lines: np.ndarray,
    path: str,
    *,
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
