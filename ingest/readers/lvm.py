"""LabVIEW "Write to Measurement File" text (``.lvm``), with or without its header.

With the header, the file opens with ``LabVIEW Measurement``, key/value lines up to
``***End_of_Header***`` (``Separator Tab``, ``Decimal_Separator ,``), a channel header block
(``Y_Unit_Label``, ``Delta_X``) up to a second ``***End_of_Header***``, then the names row
``X_Value<TAB>name...`` and data. Without the header the file is data only and its columns are
named by their 1-based position (``"1"``, ``"2"``, ...). With or without the header, a column
may also be named ``position N`` (`ingest.locators.position_key`), its N-th field counted from 1
(with the header, ``X_Value`` is field 1). Line endings may be CR only.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ingest.csv_file import parse_table_columns, read_text
from ingest.errors import DataFormatError
from ingest.locators import position_of
from ingest.readers.base import RawFile, from_table

MAGIC = "LabVIEW Measurement"
END_OF_HEADER = "***End_of_Header***"
SEPARATORS = {"Tab": "\t", "Comma": ",", "Semicolon": ";", "Space": " "}


def read_lvm(
    path: str | Path,
    columns: Sequence[str],
    *,
    encoding: str = "utf-8",
    delimiter: str = "\t",
    decimal: str = ".",
) -> RawFile:
    """Read the named columns of an LVM file.

    Parameters
    ----------
    columns : names from the names row (with header) or 1-based positions (without).
    delimiter, decimal : used only for a file without header; a header states its own.

    Raises
    ------
    DataFormatError
        Naming the file and line: header without end marker, missing column, bad number.
    """
    return parse_lvm(
        read_text(path, encoding), str(path), columns, delimiter=delimiter, decimal=decimal
    )


def parse_lvm(
    text: str, path: str, columns: Sequence[str], *, delimiter: str = "\t", decimal: str = "."
) -> RawFile:
    """Parse the text of an LVM file; see `read_lvm`."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if not lines[0].startswith(MAGIC):
        return _data_only(text, lines, path, columns=columns, delimiter=delimiter, decimal=decimal)
    header = _key_values(lines, path)
    separator = SEPARATORS.get(str(header.get("Separator", "Tab")), "\t")
    mark = str(header.get("Decimal_Separator", "."))
    ends = [i for i, line in enumerate(lines) if line.strip().startswith(END_OF_HEADER)]
    names_at = ends[-1] + 1
    while names_at < len(lines) and not lines[names_at].strip():
        names_at += 1
    table = parse_table_columns(
        text,
        path,
        columns,
        delimiter=separator,
        decimal=mark,
        header_rows=names_at,
        na_values=("NaN",),
    )
    labels = _channel_units(lines[ends[0] + 1 : ends[-1]], lines[names_at], separator)
    meta = {k: v for k, v in header.items() if k != "Separator"}
    # LabVIEW writes its default Y_Unit_Label "Volts" even for a temperature channel, so the
    # label is kept as information, not as a unit the manifest must agree with.
    meta["Y_Unit_Label"] = {name: labels[name] for name in columns if name in labels}
    return from_table(table, meta=meta)


def _data_only(
    text: str, lines: list[str], path: str, *, columns: Sequence[str], delimiter: str, decimal: str
) -> RawFile:
    first = next((line for line in lines if line.strip()), "")
    count = len(first.rstrip(delimiter).split(delimiter))
    # A trailing delimiter (LabVIEW writes one in some runs) is an unnamed empty field.
    trailing = len(first.split(delimiter)) - count
    names = [str(i) for i in range(1, count + 1)] + [f"_{i}" for i in range(trailing)]
    for column in columns:
        place = position_of(column)
        if column not in names[:count] and not (place is not None and place <= count):
            raise DataFormatError(
                path,
                f"expected a column position 1..{count} (file has no header)",
                field=column,
            )
    table = parse_table_columns(
        text, path, columns, delimiter=delimiter, decimal=decimal, names=names, na_values=("NaN",)
    )
    return from_table(table)


def _key_values(lines: list[str], path: str) -> dict[str, str]:
    """The file header's ``key<TAB>value`` lines, up to the first end marker."""
    header = {}
    for line in lines[1:]:
        if line.strip().startswith(END_OF_HEADER):
            return header
        parts = line.rstrip().split("\t")
        if len(parts) >= 2:
            header[parts[0].strip()] = parts[1].strip()
    raise DataFormatError(path, f"LVM header has no '{END_OF_HEADER}' line", line=1)


def _channel_units(block: list[str], names_line: str, separator: str) -> dict[str, str]:
    """Channel name -> ``Y_Unit_Label`` from the channel header block (X_Value excluded)."""
    names = [n.strip() for n in names_line.split(separator)][1:]
    for line in block:
        parts = line.split("\t")
        if parts[0].strip() == "Y_Unit_Label":
            return {name: unit.strip() for name, unit in zip(names, parts[1:], strict=False)}
    return {}
