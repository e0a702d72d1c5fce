"""Time alignment of streams: offsets from absolute start times, a trigger edge, or
cross-correlation with the protocol. Pure numerics; the offsets are added to a stream's time.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping

import numpy as np


def offsets_from_starts(starts: Mapping[str, dt.datetime | dt.time]) -> dict[str, float]:
    """Offset [s] of each stream so that all share the earliest start as t = 0.

    Two loggers started at 09:27:54 and 09:32:03 get offsets 0 and 249 s. When any start is
    only a time of day (an MTS export), all are compared as times of day on the same date.
    A naive datetime is read as UTC. Loggers write their local clock (Graphtec, FlukeView, MTS)
    while MCAP and TDMS stamps are UTC: mixing the two needs the offset given in seconds.
    """
    if not starts:
        return {}
    only_clock = any(not isinstance(s, dt.datetime) for s in starts.values())
    seconds = {}
    for name, start in starts.items():
        if only_clock:
            clock = start.time() if isinstance(start, dt.datetime) else start
            seconds[name] = (
                clock.hour * 3600 + clock.minute * 60 + clock.second + clock.microsecond * 1e-6
            )
        else:
            aware = start if start.tzinfo else start.replace(tzinfo=dt.UTC)
            seconds[name] = aware.timestamp()
    first = min(seconds.values())
    return {name: value - first for name, value in seconds.items()}


def trigger_time(
    time: np.ndarray, values: np.ndarray, level: float, *, rising: bool = True
) -> float:
    """Time [s] of the first crossing of ``level``, linearly interpolated between samples.

    Raises
    ------
    ValueError
        If the signal never crosses ``level`` in that direction.
    """
    x = np.asarray(values, dtype=np.float64) - level
    crossing = (x[:-1] < 0) & (x[1:] >= 0) if rising else (x[:-1] > 0) & (x[1:] <= 0)
    if not np.any(crossing):
        raise ValueError(f"signal never crosses {level!r} {'upwards' if rising else 'downwards'}")
    i = int(np.argmax(crossing))
    return float(time[i] + (time[i + 1] - time[i]) * (-x[i]) / (x[i + 1] - x[i]))


def xcorr_offset(
    time: np.ndarray,
    values: np.ndarray,
    ref_time: np.ndarray,
    *,
    ref_values: np.ndarray,
    dt_s: float,
    max_lag_s: float,
) -> float:
    """Offset [s] to add to ``time`` so that ``values`` best matches the reference.

    Both are resampled on a grid of step ``dt_s`` (linear interpolation), mean-removed, and the
    lag of the cross-correlation peak within ``±max_lag_s`` is returned, refined to sub-sample
    precision by a parabola through the peak and its neighbours.
    """
    start = min(time[0], ref_time[0]) - max_lag_s
    stop = max(time[-1], ref_time[-1]) + max_lag_s
    grid = np.arange(start, stop, dt_s)
    a = np.interp(grid, time, values, left=values[0], right=values[-1])
    b = np.interp(grid, ref_time, ref_values, left=ref_values[0], right=ref_values[-1])
    a, b = a - a.mean(), b - b.mean()
    full = np.correlate(b, a, mode="full")
    lags = np.arange(-a.size + 1, a.size) * dt_s
    window = np.abs(lags) <= max_lag_s
    i = int(np.flatnonzero(window)[np.argmax(full[window])])
    shift = 0.0
    if 0 < i < full.size - 1:
        y0, y1, y2 = full[i - 1], full[i], full[i + 1]
        denominator = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / denominator if denominator != 0 else 0.0
    return float((lags[i] / dt_s + shift) * dt_s)
