"""What every reader returns: named raw series of one file, before units and calibration.

Readers only read and rename (STYLE.md): they return the numbers found in the file, the unit
text the file states, the file line of every row (text formats), a flag where an over-range or
error token became NaN, and the file's absolute start time when it has one. Conversion to the
channel's SI unit, calibration and alignment happen on these arrays afterwards.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd

from ingest.csv_file import Table
from ingest.errors import DataFormatError


def refuse_empty(path: str | Path, expected: str) -> None:
    """A file of 0 bytes is named as such (binary readers would report an empty reason, or
    nothing at all); a missing file is left to the reader."""
    if Path(path).is_file() and Path(path).stat().st_size == 0:
        raise DataFormatError(path, f"file is empty (0 bytes); expected {expected}")


def frozen(values: object, dtype: type = np.float64) -> np.ndarray:
    """A read-only copy of ``values`` as a 1-D array of ``dtype``."""
    array = np.array(values, dtype=dtype)
    array.flags.writeable = False
    return array


@dataclass(frozen=True, kw_only=True)
class RawFile:
    """The series read from one file, keyed by their locator (column name, topic field, ...).

    Parameters
    ----------
    path : the file read.
    columns : locator -> float64 values as found in the file; NaN marks a missing sample.
    lines : 1-based file line of every row for tabular text files (shared by all columns).
    units : locator -> unit text the file states for it (``"(mm)"`` becomes ``"mm"``).
    flags : locator -> bool mask of samples that were a token such as ``BURNOUT`` (now NaN).
    times : locator -> the series' own time axis [s from ``start``] (TDMS waveforms, MCAP
        topics); a tabular file leaves it empty and has a time column instead.
    start : absolute clock time of t = 0, when the file records one (a ``datetime``, or a
        ``time`` of day when the file gives no date).
    meta : other properties of the file (header fields), JSON-like.
    """

    path: str
    columns: Mapping[str, np.ndarray]
    lines: np.ndarray | None = None
    units: Mapping[str, str] = field(default_factory=dict)
    flags: Mapping[str, np.ndarray] = field(default_factory=dict)
    times: Mapping[str, np.ndarray] = field(default_factory=dict)
    start: dt.datetime | dt.time | None = None
    meta: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("columns", "units", "flags", "times", "meta"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    def column(self, locator: str) -> np.ndarray:
        """The values of ``locator``; a one-line DataFormatError lists what the file holds."""
        try:
            return self.columns[locator]
        except KeyError:
            present = ", ".join(f"'{name}'" for name in self.columns) or "none"
            raise DataFormatError(
                self.path, f"not found; expected one of: {present}", field=locator
            ) from None

    def line_of(self, index: int) -> int | None:
        """File line of row ``index``, or None for binary formats."""
        return None if self.lines is None else int(self.lines[index])


def from_table(table: Table, start: dt.datetime | dt.time | None = None, **extra) -> RawFile:
    """Wrap a `ingest.csv_file.Table` as a RawFile (units rows stripped of brackets)."""
    units = {name: text.strip().strip("()[]").strip() for name, text in table.units.items()}
    return RawFile(
        path=table.path,
        columns=dict(table.columns),
        lines=table.lines,
        units=units,
        start=start,
        **extra,
    )


def parse_clock(
    text: np.ndarray, lines: np.ndarray, path: str, *, column: str, fmt: str
) -> tuple[np.ndarray, dt.datetime]:
    """Clock-time cells -> seconds since the first row, and the first row's clock time.

    Raises
    ------
    DataFormatError
        Naming the line of the first cell that does not match ``fmt``.
    """
    stamps = pd.to_datetime(pd.Series(text), format=fmt, errors="coerce")
    bad = stamps.isna().to_numpy()
    if np.any(bad):
        i = int(np.argmax(bad))
        raise DataFormatError(
            path,
            f"expected a clock time in format '{fmt}', found '{text[i]}'",
            line=int(lines[i]),
            field=column,
        )
    clock = stamps.to_numpy(dtype="datetime64[ns]")
    seconds = frozen((clock - clock[0]) / np.timedelta64(1, "s"))
    return seconds, pd.Timestamp(clock[0]).to_pydatetime()
