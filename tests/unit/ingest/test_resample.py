"""Resampling onto a common time base: the grid, linear interpolation, held drives."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.errors import TraceError
from ingest.recording import Provenance, Recording, Trace
from ingest.resample import common_time_base, resample_recording

SOURCE = Provenance("synthetic", "0" * 64, "known truth")
EXACT = 1e-12  # linear interpolation of a straight line is exact up to rounding


def test_grid_spans_the_overlap_and_lines_stay_exact() -> None:
    t_fast = np.arange(0.0, 10.0, 1e-3)
    t_slow = np.arange(0.5, 9.0, 0.04) + 0.013  # another logger, shifted and slower
    line = Trace(
        channel="strain",
        unit="1",
        time=t_fast,
        values=2.0 + 3.0 * t_fast,
        provenance=SOURCE,
        sigma=np.full(t_fast.size, 0.1),
    )
    other = Trace(
        channel="temperature", unit="degC", time=t_slow, values=20.0 + t_slow, provenance=SOURCE
    )
    recording = Recording("s", {"strain": line, "temperature": other})
    resampled, method = resample_recording(recording, 0.01)
    grid = resampled["strain"].time
    assert grid[0] == pytest.approx(t_slow[0], abs=EXACT) and grid[-1] <= t_slow[-1]
    assert grid[-1] > t_slow[-1] - 0.01
    np.testing.assert_allclose(resampled["strain"].values, 2.0 + 3.0 * grid, rtol=EXACT)
    np.testing.assert_allclose(resampled["temperature"].values, 20.0 + grid, rtol=EXACT)
    np.testing.assert_allclose(resampled["strain"].sigma, 0.1, rtol=EXACT)
    assert resampled["temperature"].sigma is None
    assert "linear interpolation" in method and "0.01 s" in method


def test_drive_channels_hold_their_previous_sample() -> None:
    t = np.arange(0.0, 4.0, 0.5)
    current = np.where(t >= 1.0, 0.45, 0.0)
    recording = Recording(
        "s",
        {"current": Trace(channel="current", unit="A", time=t, values=current, provenance=SOURCE)},
    )
    resampled, _ = resample_recording(recording, 0.1)
    grid = resampled["current"].time
    np.testing.assert_array_equal(
        resampled["current"].values, np.where(grid >= 1.0 - EXACT, 0.45, 0.0)
    )


def test_channels_that_do_not_overlap_raise() -> None:
    a = Trace(
        channel="strain", unit="1", time=np.array([0.0, 1.0]), values=np.zeros(2), provenance=SOURCE
    )
    b = Trace(
        channel="temperature",
        unit="degC",
        time=np.array([2.0, 3.0]),
        values=np.zeros(2),
        provenance=SOURCE,
    )
    with pytest.raises(TraceError, match="do not overlap"):
        common_time_base([a, b], 0.1)
    with pytest.raises(TraceError, match="step_s: expected a positive time in s, found 0.0"):
        common_time_base([a], 0.0)
