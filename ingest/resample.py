"""All channels of a Recording onto one common time base, with the method stated.

Method: the common grid runs from the latest first sample to the earliest last sample of the
channels, in steps of ``step_s``. Measured channels are interpolated linearly between their two
neighbouring samples (values and sigma alike, so the sigma of a sample between two clean ones
stays between theirs); drive channels (current, voltage, duty, command), which are piecewise
constant, hold their previous sample. NaN samples are left out of the interpolation.
"""

from __future__ import annotations

import math

import numpy as np

from ingest.errors import TraceError
from ingest.recording import Recording, Trace

HELD_CHANNELS = frozenset({"current", "voltage", "duty", "command"})
METHOD = (
    "common grid over the channels' overlap at {step:g} s; linear interpolation of values and "
    "sigma for measured channels, previous-sample hold for drive channels"
)


def common_time_base(traces: list[Trace], step_s: float) -> np.ndarray:
    """Grid [s] from the latest start to the earliest end of ``traces``, spaced ``step_s``."""
    if not (math.isfinite(step_s) and step_s > 0):
        raise TraceError(f"resample step_s: expected a positive time in s, found {step_s!r}")
    start = max(float(t.time[0]) for t in traces)
    end = min(float(t.time[-1]) for t in traces)
    if not end > start:
        raise TraceError(
            f"resample: the channels do not overlap in time (latest start {start!r} s, "
            f"earliest end {end!r} s)"
        )
    count = int(math.floor((end - start) / step_s * (1.0 + 1e-12))) + 1
    return start + step_s * np.arange(count)


def _hold(grid: np.ndarray, time: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Previous-sample hold of ``values`` at ``grid`` (grid within the trace's span)."""
    index = np.searchsorted(time, grid, side="right") - 1
    return values[np.clip(index, 0, time.size - 1)]


def resample_trace(trace: Trace, grid: np.ndarray) -> Trace:
    """``trace`` at the times ``grid`` [s] by the module's method."""
    finite = np.isfinite(trace.values)
    if finite.sum() < 2:
        raise TraceError(
            f"resample '{trace.channel}': expected 2 finite samples, found {finite.sum()}"
        )
    time, values = trace.time[finite], trace.values[finite]
    sigma = None if trace.sigma is None else trace.sigma[finite]
    if trace.channel in HELD_CHANNELS:
        new_values = _hold(grid, time, values)
        new_sigma = None if sigma is None else _hold(grid, time, sigma)
    else:
        new_values = np.interp(grid, time, values)
        new_sigma = None if sigma is None else np.interp(grid, time, sigma)
    return Trace(
        channel=trace.channel,
        unit=trace.unit,
        time=grid,
        values=new_values,
        provenance=trace.provenance,
        sigma=new_sigma,
    )


def resample_recording(recording: Recording, step_s: float) -> tuple[Recording, str]:
    """Every channel of ``recording`` on one grid; returns the new Recording and the method."""
    traces = list(recording.traces.values())
    if not traces:
        raise TraceError(f"resample: recording '{recording.session}' has no channels")
    grid = common_time_base(traces, step_s)
    resampled = {t.channel: resample_trace(t, grid) for t in traces}
    return Recording(recording.session, resampled, recording.meta), METHOD.format(step=step_s)
