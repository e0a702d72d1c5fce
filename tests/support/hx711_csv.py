"""Reader for an Arduino serial log of HX711 bridge-amplifier counts (I/O only, no cleaning).

The log is comma-separated text without a header, one row per loop of the sketch; the first
column is the Arduino's ``millis()``. Counts are returned raw (24-bit signed, as logged), with
their glitches (about -2^23) untouched: spotting those is the Kalman stage's job.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ingest.errors import DataFormatError
from ingest.hashing import sha256_file
from ingest.recording import Provenance

MILLIS_PER_SECOND = 1000.0


@dataclass(frozen=True)
class Hx711Log:
    """Raw counts of the chosen columns, with time [s] from ``millis()`` and provenance.

    Parameters
    ----------
    time : (N,) seconds since the Arduino started (millis / 1000), strictly increasing.
    counts : column name -> (N,) raw HX711 counts as float64.
    provenance : column name -> Provenance (path, sha256, "column K (1-based)").
    lines : (N,) 1-based line of each row in the file.
    """

    time: np.ndarray
    counts: Mapping[str, np.ndarray]
    provenance: Mapping[str, Provenance]
    lines: np.ndarray


def _parse(path: Path, n_columns: int) -> tuple[np.ndarray, np.ndarray]:
    """All numeric rows (rows x n_columns) and their 1-based line numbers; blank lines skipped."""
    rows, lines = [], []
    with open(path, encoding="ascii", errors="replace") as stream:
        for number, line in enumerate(stream, start=1):
            text = line.strip()
            if not text:
                continue
            fields = text.split(",")
            if len(fields) != n_columns:
                raise DataFormatError(
                    path, f"expected {n_columns} comma-separated fields, found {len(fields)}",
                    line=number,
                )  # fmt: skip
            try:
                rows.append([float(f) for f in fields])
            except ValueError:
                bad = next(f for f in fields if not _is_number(f))
                raise DataFormatError(
                    path, f"expected a number, found '{bad}'", line=number
                ) from None
            lines.append(number)
    if len(rows) < 2:
        raise DataFormatError(path, f"expected at least 2 data rows, found {len(rows)}")
    return np.array(rows, dtype=np.float64), np.array(lines, dtype=np.int64)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_hx711_log(
    path: str | Path, columns: Mapping[str, int], n_columns: int = 16, time_column: int = 1
) -> Hx711Log:
    """Read the count columns ``columns`` (name -> 1-based column) of an HX711 serial log.

    Raises
    ------
    DataFormatError
        For a row with the wrong number of fields or a non-numeric field, a column outside
        the row, or a ``millis()`` that does not increase (naming the line).
    """
    path = Path(path)
    table, lines = _parse(path, n_columns)
    for name, column in {"time": time_column, **columns}.items():
        if not 1 <= column <= n_columns:
            raise DataFormatError(
                path, f"expected a column in 1..{n_columns}, found {column}", field=name
            )
    time = table[:, time_column - 1] / MILLIS_PER_SECOND
    steps = np.diff(time)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise DataFormatError(
            path, f"millis must increase; found {table[i, time_column - 1]:.0f} after "
            f"{table[i - 1, time_column - 1]:.0f}", line=int(lines[i]), field="time",
        )  # fmt: skip
    digest = sha256_file(path)
    counts, provenance = {}, {}
    for name, column in columns.items():
        values = table[:, column - 1].copy()
        values.flags.writeable = False
        counts[name] = values
        provenance[name] = Provenance(str(path), digest, f"column {column} (1-based), HX711 counts")
    time.flags.writeable = False
    return Hx711Log(time, MappingProxyType(counts), MappingProxyType(provenance), lines)
