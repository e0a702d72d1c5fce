"""The Kalman cleaning stage as calib runs it: settings from the session, and the switch.

A channel with ``sigma:`` in session.yaml is filtered with that measurement noise (reported as
"given in session.yaml"). Other channels take theirs from the quiet segment: the time before
the first change of the session's input (before the protocol's first step), half-open and
without the last sample before the change (`ingest.noise_tuning.quiet_samples`); when it holds
too few samples the noise is estimated from the whole channel instead (ingest.cleaning says
which in its report). A channel whose noise cannot be estimated (constant, e.g. a stress column
of exactly 100 MPa) needs its ``sigma:`` when it may be fitted, and is passed through
unchanged when it is not (an imposed input). Force channels are cleaned without the
drifting-bias state by default: that state is meant for piezoelectric load cells, and on
strain-gauge cells it absorbs slow creep of the signal itself.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, replace

import numpy as np

from ingest.cleaning import CleanedRecording, CleaningSettings, clean_recording
from ingest.errors import ManifestError, NoiseTuningError
from ingest.kalman import MODEL_OF_CHANNEL, ChannelSettings
from ingest.manifest import MANIFEST_NAME
from ingest.noise import noise_problem
from ingest.noise_tuning import quiet_samples
from ingest.sensor_schema import VIDEO
from ingest.session import ProtocolData, Session

MIN_QUIET_SAMPLES = 10  # fewer samples before the first step: no quiet segment
DEFAULT_CHANNELS = {"force": ChannelSettings(model="force", drift=False)}
MANIFEST_SOURCE = MANIFEST_NAME  # a sigma from the manifest is reported "given in session.yaml"


@dataclass(frozen=True)
class CleaningChoice:
    """Whether to clean, and whether to report how the fit moves with the cleaning settings."""

    enabled: bool = True
    sensitivity: bool = True


def _first_change(protocol: ProtocolData) -> float | None:
    changed = np.flatnonzero(protocol.values != protocol.values[0])
    return float(protocol.time[changed[0]]) if changed.size else None


def quiet_segment(session: Session) -> tuple[float, float] | None:
    """(start, first input change) [s] when every channel has enough quiet samples in it.

    The samples counted are those `ingest.noise_tuning.quiet_samples` uses: from the start up
    to, not including, the last sample before the change.
    """
    protocols = list(session.inputs_protocols.values())
    changes = [t for t in (_first_change(p) for p in protocols) if t is not None]
    if not changes:
        return None
    traces = list(session.recording.traces.values())
    start, end = min(float(t.time[0]) for t in traces), min(changes)
    counts = [np.count_nonzero(quiet_samples(t.time, start, end)) for t in traces]
    return (start, end) if end > start and min(counts) >= MIN_QUIET_SAMPLES else None


def channel_settings(session: Session) -> dict[str, ChannelSettings]:
    """The defaults, with the manifest's sigma as the measurement noise of every cleaned channel
    that has one."""
    channels = dict(DEFAULT_CHANNELS)
    for name, sigma in session.sigmas.items():
        base = channels.get(name)
        if base is None and name not in MODEL_OF_CHANNEL:
            continue  # not cleaned (a drive, a derived channel): its sigma is calib's business
        base = base or ChannelSettings(model=MODEL_OF_CHANNEL[name])
        channels[name] = replace(
            base, measurement_sigma=float(sigma), measurement_sigma_source=MANIFEST_SOURCE
        )
    return channels


def channel_key(session: Session, channel: str) -> str:
    """The manifest key of the sensor entry that records ``channel``."""
    for name, sensor in session.manifest.sensors.items():
        if channel in sensor.channel_names:
            where = "" if sensor.format == VIDEO else f".channels.{channel}"
            return f"sensors.{name}{where}"
    return "sensors"


def _without_noise(
    session: Session, channels: dict[str, ChannelSettings], fitted: Collection[str] | None
) -> frozenset[str]:
    """Channels that cannot be cleaned for want of a noise and are not fitted (passed through).

    Raises
    ------
    ManifestError
        For such a channel that may be fitted, naming the manifest and the channel's key.
    """
    imposed = {p.kind for p in session.inputs_protocols.values()}  # never fitted (calib.pipeline)
    skipped = set()
    for name, trace in session.recording.traces.items():
        chosen = channels.get(name)
        if chosen is None and name not in MODEL_OF_CHANNEL:
            continue  # not cleaned
        if trace.sigma is not None or (chosen is not None and chosen.measurement_sigma is not None):
            continue  # its noise is given
        problem = noise_problem(trace.values, trace.unit)
        if problem is None:
            continue
        if name in imposed or (fitted is not None and name not in fitted):
            skipped.add(name)
            continue
        raise no_noise_error(session, name, problem)
    return frozenset(skipped)


def no_noise_error(session: Session, channel: str, problem: str) -> ManifestError:
    """The error for a fitted channel whose noise cannot be estimated (e.g. a constant one)."""
    return ManifestError(
        session.manifest_path,
        channel_key(session, channel),
        f"{problem}, so its measurement noise cannot be estimated; give its 1-sigma noise "
        "as sigma: (in the column's unit)",
    )


def clean_session(
    session: Session, process_noise_factor: float = 1.0, fitted: Collection[str] | None = None
) -> CleanedRecording:
    """The session's Recording through the Kalman stage (fast path).

    ``fitted`` names the channels the fit may use (None: any). A channel whose noise cannot be
    estimated and that has no sigma is passed through unchanged when it is an imposed input of
    the session or not in ``fitted``.

    Raises
    ------
    ManifestError
        When a channel that may be fitted has no sigma and no noise to estimate (constant).
    """
    channels = channel_settings(session)
    settings = CleaningSettings(
        channels=channels,
        quiet_segment=quiet_segment(session),
        passthrough=_without_noise(session, channels, fitted),
        process_noise_factor=process_noise_factor,
    )
    try:
        return clean_recording(session.recording, settings)
    except NoiseTuningError:
        # the segment was too quiet for some channel: estimate that noise from the whole channel
        return clean_recording(session.recording, replace(settings, quiet_segment=None))
