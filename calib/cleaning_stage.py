"""The Kalman cleaning stage as calib runs it: settings from the session, and the switch.

The quiet segment for the measurement noise is the time before the first change of the
session's input (before the protocol's first step); when it holds too few samples the noise is
estimated from the whole channel instead (ingest.cleaning says which in its report). Force
channels are cleaned without the drifting-bias state by default: that state is meant for
piezoelectric load cells, and on strain-gauge cells it absorbs slow creep of the signal itself.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ingest.cleaning import CleanedRecording, CleaningSettings, clean_recording
from ingest.kalman import ChannelSettings
from ingest.noise_tuning import NoiseTuningError
from ingest.session import ProtocolData, Session

MIN_QUIET_SAMPLES = 10  # fewer samples before the first step: no quiet segment
DEFAULT_CHANNELS = {"force": ChannelSettings("force", drift=False)}


@dataclass(frozen=True)
class CleaningChoice:
    """Whether to clean, and whether to report how the fit moves with the cleaning settings."""

    enabled: bool = True
    sensitivity: bool = True


def _first_change(protocol: ProtocolData) -> float | None:
    changed = np.flatnonzero(protocol.values != protocol.values[0])
    return float(protocol.time[changed[0]]) if changed.size else None


def quiet_segment(session: Session) -> tuple[float, float] | None:
    """[start, first input change] [s] when every channel has enough samples in it."""
    protocols = list(session.inputs_protocols.values())
    changes = [t for t in (_first_change(p) for p in protocols) if t is not None]
    if not changes:
        return None
    traces = list(session.recording.traces.values())
    start, end = min(float(t.time[0]) for t in traces), min(changes)
    counts = [np.count_nonzero((t.time >= start) & (t.time <= end)) for t in traces]
    return (start, end) if end > start and min(counts) >= MIN_QUIET_SAMPLES else None


def clean_session(session: Session, process_noise_factor: float = 1.0) -> CleanedRecording:
    """The session's Recording through the Kalman stage (fast path)."""
    settings = CleaningSettings(
        channels=DEFAULT_CHANNELS,
        quiet_segment=quiet_segment(session),
        process_noise_factor=process_noise_factor,
    )
    try:
        return clean_recording(session.recording, settings)
    except NoiseTuningError:
        # the segment was too quiet for some channel: estimate that noise from the whole channel
        return clean_recording(session.recording, replace(settings, quiet_segment=None))
