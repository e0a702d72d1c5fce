"""Checks of a time column: non-monotonic steps, duplicated stamps, dropped samples (gaps).

Pure numerics. A step is a gap (dropped samples) when it exceeds ``GAP_FACTOR`` times the
median step; the number of samples missing in it is ``round(step / median) - 1``.
`missing_samples` is the one count of a channel's missing samples (inspect and the cleaning
report both use it): samples dropped in gaps plus samples whose value is NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GAP_FACTOR = 1.5  # a step 1.5x the median is at least one dropped sample at a steady rate


@dataclass(frozen=True, kw_only=True)
class TimestampReport:
    """Problems of one time column; indices are 0-based rows, ``rate_hz`` is 1 / median step."""

    n_samples: int
    rate_hz: float
    duration_s: float
    backwards: tuple[int, ...]
    duplicates: tuple[int, ...]
    gaps: tuple[tuple[int, float, int], ...]  # (row after the gap, gap [s], samples dropped)

    @property
    def dropped(self) -> int:
        """Samples missing in the gaps (at the median step)."""
        return sum(g[2] for g in self.gaps)

    @property
    def ok(self) -> bool:
        return not (self.backwards or self.duplicates or self.gaps)

    def summary(self) -> str:
        """One line: counts of each problem, or ``ok``."""
        if self.ok:
            return "ok"
        dropped = self.dropped
        return (
            f"{len(self.backwards)} backwards, {len(self.duplicates)} duplicated, "
            f"{len(self.gaps)} gaps ({dropped} samples dropped)"
        )


def check_timestamps(time: np.ndarray) -> TimestampReport:
    """Find backward steps, repeated stamps and gaps in ``time`` [s] (NaN rows ignored)."""
    t = np.asarray(time, dtype=np.float64)
    t = t[np.isfinite(t)]
    if t.size < 2:
        return TimestampReport(
            n_samples=int(t.size),
            rate_hz=float("nan"),
            duration_s=0.0,
            backwards=(),
            duplicates=(),
            gaps=(),
        )
    steps = np.diff(t)
    forward = steps[steps > 0]
    median = float(np.median(forward)) if forward.size else float("nan")
    backwards = tuple(int(i) + 1 for i in np.flatnonzero(steps < 0))
    duplicates = tuple(int(i) + 1 for i in np.flatnonzero(steps == 0))
    gaps = (
        tuple(
            (int(i) + 1, float(steps[i]), int(round(steps[i] / median)) - 1)
            for i in np.flatnonzero(steps > GAP_FACTOR * median)
        )
        if forward.size
        else ()
    )
    return TimestampReport(
        n_samples=int(t.size),
        rate_hz=1.0 / median if median > 0 else float("nan"),
        duration_s=float(t.max() - t.min()),
        backwards=backwards,
        duplicates=duplicates,
        gaps=gaps,
    )


def missing_samples(time: np.ndarray, values: np.ndarray) -> int:
    """Samples a channel lacks on its own sampling: dropped in time gaps, or NaN-valued.

    Ingest drops the rows of empty cells, so inside a record those show as gaps; a filter
    given NaN samples keeps their stamps: both are counted once.
    """
    return check_timestamps(time).dropped + int(np.count_nonzero(np.isnan(values)))


# A stamp is on the rounding grid when it is within this fraction of a step of a multiple of it
# (the file's decimal text, read to float64, is off by ulps, never by a thousandth of a step).
GRID_TOLERANCE = 1e-3


def spread_rounded(time: np.ndarray, resolution: float) -> np.ndarray:
    """Times of samples whose stamps were rounded to ``resolution``, spread within each step.

    The true times inside one rounding step cannot be recovered from the file: the k samples
    that share a stamp t are placed evenly over [t - resolution/2, t + resolution/2) (rounding
    to the nearest step), at t + resolution * ((j + 1/2) / k - 1/2): each lies in the step of
    its true time (less than one resolution from it), and non-decreasing stamps become
    strictly increasing times. A lone sample keeps its stamp; a stamp smaller than the one
    before it (a restart) stays so, for the caller's time check to report. ``time`` and
    ``resolution`` are in one unit; NaN stamps stay NaN.

    Raises
    ------
    ValueError
        With ``(message, row)`` in ``args``: the 0-based row of the first stamp that is not a
        multiple of ``resolution``.
    """
    t = np.asarray(time, dtype=np.float64)
    finite = np.flatnonzero(np.isfinite(t))
    stamps = t[finite]
    steps = stamps / resolution
    off_grid = np.abs(steps - np.round(steps)) > GRID_TOLERANCE
    if np.any(off_grid):
        row = int(finite[np.argmax(off_grid)])
        raise ValueError(
            f"time stamp {float(t[row])!r} is not a multiple of the resolution {resolution!r}",
            row,
        )
    starts = np.flatnonzero(np.r_[True, np.diff(stamps) != 0])  # first sample of each stamp
    counts = np.diff(np.r_[starts, stamps.size])
    k = np.repeat(counts, counts)
    j = np.arange(stamps.size) - np.repeat(starts, counts)
    out = t.copy()
    out[finite] = stamps + resolution * ((j + 0.5) / k - 0.5)
    return out
