"""Trace and Recording: validated on construction, frozen, with errors that name the problem."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.errors import TraceError
from ingest.recording import Provenance, Recording, Trace

SOURCE = Provenance("/data/log.csv", "0" * 64, "column 'x_mm'")


def trace(
    time: list[float],
    values: list[float] | None = None,
    unit: str = "m",
    channel: str = "displacement",
) -> Trace:
    return Trace(
        channel=channel,
        unit=unit,
        time=np.array(time),
        values=np.array(values if values is not None else time),
        provenance=SOURCE,
    )


def test_time_must_increase_strictly_and_the_sample_is_named() -> None:
    with pytest.raises(TraceError, match=r"strictly increasing; sample 2 at 0.1 s follows 0.2 s"):
        trace([0.0, 0.2, 0.1])
    with pytest.raises(TraceError, match="strictly increasing"):
        trace([0.0, 0.1, 0.1])


def test_unit_must_be_the_channels_si_unit() -> None:
    with pytest.raises(TraceError, match="trace 'displacement': unit must be 'm', found 'mm'"):
        trace([0.0, 1.0], unit="mm")


def test_unknown_channel_and_length_mismatch() -> None:
    with pytest.raises(TraceError, match="'displacment' is not a canonical channel"):
        trace([0.0, 1.0], channel="displacment")
    with pytest.raises(TraceError, match="2 times but 3 values"):
        trace([0.0, 1.0], [1.0, 2.0, 3.0])
    with pytest.raises(TraceError, match="NaN or infinity"):
        trace([0.0, np.nan, 2.0])


def test_arrays_are_copied_and_read_only() -> None:
    time = np.array([0.0, 1.0, 2.0])
    t = Trace(channel="force", unit="N", time=time, values=time * 2.0, provenance=SOURCE)
    time[0] = -5.0
    assert t.time[0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        t.values[0] = 1.0


def test_sigma_must_be_positive_and_matching() -> None:
    t = trace([0.0, 1.0, 2.0])
    assert np.all(t.with_sigma(1e-5).sigma == 1e-5)
    with pytest.raises(TraceError, match="sigma must be positive"):
        t.with_sigma(0.0)


def test_recording_names_missing_channels_and_keys_must_match() -> None:
    rec = Recording("run-1", {"displacement": trace([0.0, 1.0])})
    with pytest.raises(KeyError, match="no channel 'force'; channels present: displacement"):
        rec["force"]
    with pytest.raises(TraceError, match="key 'force' holds a trace of channel 'displacement'"):
        Recording("run-1", {"force": trace([0.0, 1.0])})
    added = rec.with_trace(
        Trace(
            channel="force",
            unit="N",
            time=np.array([0.0, 1.0]),
            values=np.array([1.0, 2.0]),
            provenance=SOURCE,
        )
    )
    assert added.channels == ("displacement", "force") and rec.channels == ("displacement",)


def test_an_array_read_only_throughout_is_shared_and_a_read_only_view_is_copied() -> None:
    frozen = np.array([0.0, 1.0, 2.0])
    frozen.flags.writeable = False
    shared = Trace(channel="force", unit="N", time=frozen, values=frozen, provenance=SOURCE)
    assert shared.time is frozen and shared.values is frozen
    writeable = np.array([0.0, 1.0, 2.0])
    view = writeable.view()
    view.flags.writeable = False  # read-only, but its memory can still change
    copied = Trace(channel="force", unit="N", time=view, values=view, provenance=SOURCE)
    writeable[0] = -5.0
    assert copied.time[0] == 0.0 and copied.values[0] == 0.0


def test_shifted_time_is_new_and_read_only() -> None:
    t = trace([0.0, 1.0, 2.0]).shifted(0.5)
    np.testing.assert_array_equal(t.time, [0.5, 1.5, 2.5])
    with pytest.raises(ValueError, match="read-only"):
        t.time[0] = 0.0
