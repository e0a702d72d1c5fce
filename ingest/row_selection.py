"""Choosing rows of a table as read: a block of data rows (``rows:``) and exact repeats
(``duplicates: drop``). Pure array work on a `ingest.readers.base.RawFile`."""

from __future__ import annotations

import dataclasses

import numpy as np

from ingest.readers.base import RawFile


def n_rows(raw: RawFile) -> int:
    """Number of data rows of a tabular RawFile (all its columns have one length)."""
    return len(next(iter(raw.columns.values()))) if raw.columns else 0


def keep_rows(raw: RawFile, keep: np.ndarray | slice) -> RawFile:
    """The RawFile with only the rows ``keep`` selects (columns, lines and flags alike)."""

    def take(values: np.ndarray) -> np.ndarray:
        kept = np.array(values[keep])  # a copy: a Trace that keeps it holds only these rows
        kept.flags.writeable = False
        return kept

    return dataclasses.replace(
        raw,
        columns={k: take(v) for k, v in raw.columns.items()},
        lines=None if raw.lines is None else take(raw.lines),
        flags={k: take(v) for k, v in raw.flags.items()},
    )


def repeated_rows(columns: list[np.ndarray]) -> np.ndarray:
    """Mask of rows equal to the row before them in every one of ``columns`` (NaN equals NaN).

    The first row is never a repeat.
    """
    size = len(columns[0]) if columns else 0
    same = np.zeros(size, dtype=bool)
    if size < 2:
        return same
    same[1:] = True
    for values in columns:
        a, b = values[1:], values[:-1]
        same[1:] &= (a == b) | (np.isnan(a) & np.isnan(b))
    return same
