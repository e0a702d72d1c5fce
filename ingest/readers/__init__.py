"""One reader per raw file format, and the table that picks one from a manifest ``format``.

Every reader returns a `ingest.readers.base.RawFile`; `read_sensor_file` adapts a manifest
sensor's options to the reader's keywords.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from ingest.csv_file import read_table_columns
from ingest.manifest import Sensor
from ingest.readers.base import RawFile, from_table, parse_clock
from ingest.readers.fluke import read_fluke
from ingest.readers.graphtec import read_graphtec
from ingest.readers.lvm import read_lvm
from ingest.readers.mat_file import read_mat
from ingest.readers.mcap_file import read_mcap
from ingest.readers.mts import read_mts
from ingest.readers.tdms import read_tdms
from ingest.readers.xlsx import read_xlsx
from ingest.sensor_schema import DATETIME, TdmsColumn


def _csv(path: Path, s: Sensor, columns: Sequence[str]) -> RawFile:
    clock = s.time.locator if s.time is not None and s.time.unit == DATETIME else None
    table = read_table_columns(
        path,
        [c for c in columns if c != clock],
        delimiter=s.delimiter or ",",
        decimal=s.decimal,
        header_rows=s.header_rows,
        units_row=s.units_row,
        encoding=s.encoding,
        na_values=s.na_values,
        comment=s.comment,
        text_columns=[clock] if clock else (),
        names_row=not s.headerless,
    )
    if clock is None:
        return from_table(table)
    seconds, start = parse_clock(
        table.text[clock], table.lines, str(path), column=clock, fmt=s.time.format
    )
    raw = from_table(table, start=start)
    return RawFile(
        path=raw.path,
        columns={**raw.columns, clock: seconds},
        lines=raw.lines,
        units=raw.units,
        start=start,
    )


def _tdms_pairs(s: Sensor) -> dict[str, tuple[str, str]]:
    """The channels named ``{group, channel}``: their key and the (group, channel) pair."""
    return {
        spec.locator: (spec.column.group, spec.column.channel)
        for spec in s.channels.values()
        if isinstance(spec.column, TdmsColumn)
    }


READERS: dict[str, Callable[[Path, Sensor, Sequence[str]], RawFile]] = {
    "csv": _csv,
    "tsv": _csv,
    "graphtec-gl": lambda p, s, c: read_graphtec(p, c, encoding=s.encoding),
    "mts": lambda p, s, c: read_mts(p, c, encoding=s.encoding, na_values=s.na_values),
    "lvm": lambda p, s, c: read_lvm(
        p, c, encoding=s.encoding, delimiter=s.delimiter or "\t", decimal=s.decimal
    ),
    "fluke": lambda p, s, c: read_fluke(
        p, c, encoding=s.encoding if "encoding" in s.model_fields_set else "iso-8859-1"
    ),
    "xlsx": lambda p, s, c: read_xlsx(
        p,
        c,
        sheet=s.sheet if s.sheet is not None else 0,
        header_rows=s.header_rows,
        units_row=s.units_row,
        skip_rows=s.skip_rows,
        names_row=not s.headerless,
    ),
    "tdms": lambda p, s, c: read_tdms(p, c, channels=_tdms_pairs(s)),
    "mcap": lambda p, s, c: read_mcap(p, c),
    "mat": lambda p, s, c: read_mat(p, c),
}
"""Manifest format -> reader of the named columns of one file."""


def read_sensor_file(path: Path, sensor: Sensor, columns: Sequence[str]) -> RawFile:
    """Read ``columns`` of the sensor's file with the reader of its format."""
    return READERS[sensor.format](path, sensor, columns)
